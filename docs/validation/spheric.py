"""SPHERIC benchmark 10, lateral water (cases/sloshing_spheric_tc10.toml): the pressure at
sensor 1 against the record, and the tank's first natural period; prints two tables and
draws docs/validation/figures/sloshing_spheric_tc10.png.

    python docs/validation/spheric.py [--dx 0.009,0.0045,0.003] [--end 8.3] [--periods 3]
                                      [--period-dx 0.003,0.00186] [--runs runs/sloshing_spheric_tc10]

One run per dx of the case (the defaults otherwise) to t = --end, kept under --runs and
reused. Its measures are the case file's [[validation]] comparisons
(sph.validation.scene_errors): the RMS of model - record (mbar) before the first impact
(t = 0.3-2.3 s) and between the first two (2.6-3.9 s), the model read through a 10 ms
sensor, the record's samples 1 ms means; each impact's peak and its time, the model
through a 3 ms sensor, the record's 1 ms means, with the spread of about 100 repeats
of the experiment (data/README.md: two standard deviations).

The free oscillation: the same tank at rest, its water started from the first mode's
velocity at a flat surface (sph.validation.sloshing_velocity, 5 mm/s at the surface at
mid-tank), run for --periods periods on one thread at each --dx and --period-dx (the
free oscillation alone; --periods 0: none); the period is twice the mean interval
between the zero crossings of the depth-mean horizontal velocity at mid-tank, against
linear theory, omega^2 = g k tanh(k h), k = pi / L, in the depth h the particles fill
(whole spacings: 93 mm at dx = 3 mm and 1.86 mm, 94.5 mm at 4.5 mm, 90 mm at 9 mm) and
in the benchmark's 93 mm.
"""
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from standing_wave import filled_depth, free_oscillation  # noqa: E402
from study import ROOT, arguments, runs_by_dx, save  # noqa: E402

from sph import validation as V  # noqa: E402
from sph.particles import FLUID, scene_particles  # noqa: E402
from sph.scene import load_scene, parse_scene  # noqa: E402

CASE = "sloshing_spheric_tc10"
FIGURE = ROOT / "docs" / "validation" / "figures" / f"{CASE}.png"
IMPACTS = ("1", "2", "3", "4")
#: the repeats' first-peak pressures, mean and standard deviation (mbar; data/README.md)
REPEATS = {"1": (37.0, 7.0), "2": (48.0, 15.0), "3": (47.0, 17.0), "4": (46.0, 13.0)}
SURFACE_SPEED = 0.005  # m/s: the free oscillation's surface velocity at mid-tank


def at_rest(dx):
    """The case's tank at rest (its motion taken out), at dx, on one thread."""
    raw = load_scene(CASE, [f"numerics.dx={dx}", "numerics.threads=1"]).to_dict()
    del raw["tank"]["motion"]
    return parse_scene(raw)


def water_depth(dx):
    """The depth of water the case's particles fill at dx (whole spacings)."""
    ps = scene_particles(load_scene(CASE, [f"numerics.dx={dx}"]))
    return filled_depth(ps.positions[ps.kind == FLUID], dx)


def free_period(dx, periods):
    """(the water depth the particles fill, the measured period of the first mode, linear
    theory's in that depth, the wall-clock)."""
    t0 = time.perf_counter()
    depth = water_depth(dx)
    t, u, _, theory = free_oscillation(at_rest(dx), periods, SURFACE_SPEED, band=0.05)
    return depth, 2.0 * float(np.mean(np.diff(V.zero_crossings(t, u)))), theory, time.perf_counter() - t0


def figure(series, end):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    record = V.load("spheric_tc10_lateral_water/sensor1_roll_10ms.csv")
    impacts = V.load("spheric_tc10_lateral_water/sensor1_impacts_1ms.csv")
    fig = plt.figure(figsize=(10, 7))
    top = fig.add_subplot(2, 1, 1)
    top.plot(*record, "k.", ms=2, label="record (1 ms means, every 10 ms)")
    for dx, p in series:
        top.plot(*V.moving_average(p["time"], p["sensor1"] / 100.0, 0.01), lw=0.8, label=f"dx = {dx:g} m, 10 ms sensor")
    top.set(xlim=(0, end), xlabel="t (s)", ylabel="sensor 1 (mbar)",
            title="SPHERIC benchmark 10, lateral water, 93 mm: the pressure at sensor 1")
    top.legend(fontsize=8)
    windows = ((2.30, 2.50), (3.98, 4.18), (5.60, 5.82), (7.22, 7.42))
    for k, (a, b) in enumerate(windows):
        ax = fig.add_subplot(2, 4, 5 + k)
        keep = (impacts[0] >= a) & (impacts[0] <= b)
        ax.plot(impacts[0][keep], impacts[1][keep], "k.", ms=2)
        for dx, p in series:
            ax.plot(*V.moving_average(p["time"], p["sensor1"] / 100.0, 0.003), lw=0.8)
        ax.set(xlim=(a, b), xlabel="t (s)", title=f"impact {k + 1}")
        if k == 0:
            ax.set_ylabel("mbar (3 ms sensor)")
    save(fig, FIGURE, dpi=100)


def main():
    args = arguments(__doc__, CASE, "0.009,0.0045,0.003", 8.3,
                     extra=(("--periods", float, 3.0), ("--period-dx", str, "0.003,0.00186")))
    rows = runs_by_dx(CASE, args)
    series = [(dx, probes) for dx, _, probes, _ in rows]
    e = rows[0][3]
    print("Sensor 1 (mbar): the RMS before the first impact and between the first two; each impact's peak "
          "and time (s), the record's and the repeats' mean +- 2 standard deviations in the heading")
    head = " | ".join(f"impact {k} peak ({e[f'impact_{k}_record']:.0f}; {REPEATS[k][0]:.0f} +- "
                      f"{2 * REPEATS[k][1]:.0f}) | time ({e[f'impact_{k}_time_record']:.3f})" for k in IMPACTS)
    print(f"| dx (m) | water depth (m) | fluid particles | wall-clock (s) | RMS 0.3-2.3 s | RMS 2.6-3.9 s | {head} |")
    print("|---|---|---|---|---|---|" + "---|---|" * len(IMPACTS))
    for dx, s, _, m in rows:
        cells = " | ".join(f"{m[f'impact_{k}']:.1f} | {m[f'impact_{k}_time']:.3f}" for k in IMPACTS)
        print(f"| {dx:g} | {water_depth(dx):.4f} | {s['fluid_particles']} | {s['wall_clock_s']:.0f} | "
              f"{m['quiet_rms_before']:.2f} | {m['quiet_rms_between']:.2f} | {cells} |")
    figure(series, args.end)
    if args.periods <= 0:  # the roll runs only
        return
    print()
    case = load_scene(CASE)
    depth = case.water_height
    scene_theory = V.sloshing_mode(case.tank.length, depth, case.gravity_magnitude)[2]
    print(f"The first natural period: the free oscillation over {args.periods:g} periods")
    print(f"| dx (m) | water depth (m) | period (s) | linear theory in that depth (s) | relative | "
          f"against {scene_theory:.4f} s in {depth * 1000:g} mm | wall-clock (s) |")
    print("|---|---|---|---|---|---|---|")
    for dx in sorted(set(args.dx + [float(v) for v in args.period_dx.split(",") if v]), reverse=True):
        filled, period, theory, seconds = free_period(dx, args.periods)
        print(f"| {dx:g} | {filled:.4f} | {period:.4f} | {theory:.4f} | {period / theory - 1:+.2%} | "
              f"{period / scene_theory - 1:+.2%} | {seconds:.0f} |", flush=True)


if __name__ == "__main__":
    main()
