"""A dam released by a lifted gate against the instant release: prints two tables and
draws docs/validation/figures/dam_break_gate.png.

    python docs/validation/gate.py [--dx 0.02] [--end 1.0] [--runs runs/dam_break_gate]

Zhou: cases/zhou_1999.toml (the column let go at t = 0) and cases/dam_break_gate.toml (the
same column behind a gate 0.03 m thick lifted at 3.5 m/s), at --dx to t = --end, kept under
--runs and reused. Columns: when the surge tip (the front probe) passes H2 (x = 2.228 m), H1
(2.725 m) and comes within dx of the far wall, in t sqrt(g/H), for each release and the
gate's delay; the fluid particles above the column's height (0.6 m + dx) within two
spacings of the gate's place in the last frame: water the gate lifted with it.

Martin & Moyce: cases/martin_moyce_square.toml at its dx, instantly and behind a gate
(3 mm thick at the column's face, lifted at the same 3.5 m/s), and the case file's measures
(sph.validation.scene_errors): the front's largest relative error without a delay, the best
start delay and the error left after it.
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from study import ROOT, arguments, save  # noqa: E402

from sph import validation as V  # noqa: E402
from sph.cli import main as sph  # noqa: E402
from sph.output import read_pvd  # noqa: E402
from sph.scene import load_scene  # noqa: E402

FIGURE = ROOT / "docs" / "validation" / "figures" / "dam_break_gate.png"
GAUGES = (("H2", 2.228), ("H1", 2.725))
MM_GATE = ("walls=[{name = 'gate', points = [[0.057, 0.0], [0.060, 0.0], [0.060, 0.1], [0.057, 0.1]], "
           "closed = true, motion = {type = 'velocity', velocity = [0.0, 3.5], ramp = 0.001, stop = 1.0}}]")


def run(case, folder, sets):
    """``sph run CASE`` with ``sets`` in ``folder`` unless a completed run is there."""
    import json
    summary = folder / "summary.json"
    if not summary.exists() or json.loads(summary.read_text())["status"] != "completed":
        args = ["run", case, "--out", str(folder), "--quiet"]
        for s in sets:
            args += ["--set", s]
        assert sph(args) == 0
    return V.read_probes(folder / "probes.csv")


def arrivals(p, tank, dx, H=0.6, g=9.81):
    """When the front passes each gauge and comes within dx of the wall, in t sqrt(g/H)."""
    T = p["time"] * np.sqrt(g / H)
    marks = [x for _, x in GAUGES] + [tank - dx]
    return [V.first_rise(T, p["front"], x) for x in marks]


def lifted(folder, top, x0, x1):
    """Fluid particles above ``top`` over x0 < x < x1 (the gate's place) in the run's last frame."""
    import pyvista as pv
    _, name = read_pvd(folder / "particles.pvd")[-1]
    frame = pv.read(folder / name)
    x, y = frame.points[:, 0], frame.points[:, 1]
    return int(np.sum((frame.point_data["kind"] == 0) & (y > top) & (x > x0) & (x < x1)))


def figure(series):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for label, p in series:
        ax.plot(p["time"] * np.sqrt(9.81 / 0.6), p["front"], label=label)
    for name, x in GAUGES:
        ax.axhline(x, color="0.6", lw=0.8)
        ax.text(0.05, x + 0.02, name, fontsize=8)
    ax.set(xlabel="t sqrt(g/H)", ylabel="surge tip x (m)", title="Zhou's column: instant release and a lifted gate")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, FIGURE, dpi=100)


def main():
    args = arguments(__doc__, "dam_break_gate", "0.02", 1.0)
    dx = args.dx[0]
    base = Path(args.runs)
    sets = [f"numerics.dx={dx}", f"numerics.end_time={args.end}"]
    instant = run("zhou_1999", base / f"instant_dx{dx:g}", sets)
    gated = run("dam_break_gate", base / f"gate_dx{dx:g}", sets)
    tank = load_scene("zhou_1999").tank.length
    a, b = arrivals(instant, tank, dx), arrivals(gated, tank, dx)
    print(f"Zhou at dx = {dx:g} m: when the surge tip passes H2, H1 and reaches the wall (t sqrt(g/H)); fluid "
          "particles above 0.6 m + dx at the end")
    print("| release | at H2 | at H1 | at the wall | lifted with the gate |")
    print("|---|---|---|---|---|")
    near = (1.2 - 2 * dx, 1.23 + 2 * dx)  # the gate's place, two spacings either side
    print(f"| instant | {a[0]:.3f} | {a[1]:.3f} | {a[2]:.3f} | {lifted(base / f'instant_dx{dx:g}', 0.6 + dx, *near)} |")
    print(f"| gate at 3.5 m/s | {b[0]:.3f} | {b[1]:.3f} | {b[2]:.3f} | "
          f"{lifted(base / f'gate_dx{dx:g}', 0.6 + dx, *near)} |")
    print(f"| delay | {b[0] - a[0]:.3f} | {b[1] - a[1]:.3f} | {b[2] - a[2]:.3f} | |")
    figure([("instant release", instant), ("gate lifted at 3.5 m/s", gated)])
    mm_sets = ["numerics.end_time=0.25"]
    scene = load_scene("martin_moyce_square", mm_sets)
    print()
    print(f"Martin & Moyce, square column at dx = {scene.numerics.dx:g} m (the case file's), the front against "
          "the measurements up to T = 3")
    print("| release | largest relative error, no delay | best start delay [T] | error after it |")
    print("|---|---|---|---|")
    for label, folder, extra in (("instant", "mm_instant", []), ("gate at 3.5 m/s", "mm_gate", [MM_GATE])):
        e = V.scene_errors(load_scene("martin_moyce_square", mm_sets + extra), run("martin_moyce_square",
                                                                                    base / folder, mm_sets + extra))
        print(f"| {label} | {e['front_max_relative']:.1%} | {e['front_delay']:.2f} | "
              f"{e['front_delayed_max_relative']:.1%} |")


if __name__ == "__main__":
    main()
