"""Zhou et al.'s dam break against a wall, in PySPH's SISPH and in this solver, side by
side in one run at one resolution, with the measures of docs/validation.md.

    pip install pysph        # optional, not in pyproject; 1.0b2 tested
    python benchmarks/pysph_zhou.py [--dx 0.02] [--tf 1.5] [--repeats 1] [--pysph-python PATH]
                                    [--pysph-scheme sisph|edac]
                                    [--set section.key=value ...] [--out runs/pysph_zhou]

The scene: cases/zhou_1999.toml, a column 1.2 m long and 0.6 m high at the left wall of
a tank 3.22 m long, at particle spacing --dx, to t = --tf (1.5 s: t sqrt(g/H) = 6.1,
the end of the gauges' comparison).
- PySPH: its example ``dam_break_2d`` with the SISPH scheme as it ships (its settings,
  time step 0.125 h / sqrt(2 g H), OpenMP on every core), or with --pysph-scheme edac its
  weakly compressible EDAC scheme (sound speed 10 sqrt(2 g H), time step 0.125 h / c0), on this geometry: the example's
  application with the column, the tank and the reference velocity replaced. The fluid
  fills the cells of the lattice of spacing dx, and four layers of wall particles sit
  outside at dx/2, 3dx/2, ... from the walls, so that each wall lies half-way between
  its first layer and the fluid. A frame every 5 ms.
- Ours: ``sph run zhou_1999 --set numerics.dx=DX --set numerics.end_time=TF`` at the
  defaults (probes every step).

Both codes' depths H1, H2 are the case file's gauges, this solver's "depth" probe
(sph.probes), evaluated on their particles; the wall pressure compared with the record
is the case file's probe P1, 0.2 H above the bed on the right wall (PySPH: its first
layer of wall particles, linear between the two around 0.12 m). The measures are
the case file's [[validation]] comparisons (sph.validation.scene_errors), as in
docs/validation.md, at both ends of the record's time offset, and the time each front reaches
the gauges and the wall, from each code's last run; the wall-clocks are medians over
--repeats alternating runs of each. Outputs under --out: one folder per code and results.json;
the table goes to stdout, with the machine's speed line (benchmarks/timing.py).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from datetime import date
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from pysph_dambreak import pysph_process  # noqa: E402  (a sibling script, as timing.py)

CASE = "zhou_1999"
FRAME_INTERVAL = 0.005  # s between PySPH's output files
PYSPH_SCHEMES = ("sisph", "edac")  # of the example's: incompressible, weakly compressible
LAYERS = 4  # PySPH's wall layers

# The PySPH application, written to the run folder and run by PySPH's interpreter:
# dam_break_2d's SISPH scheme on the geometry given by the environment.
PYSPH_APP = '''
import json, os
import numpy as np
import pysph.examples.dam_break_2d as example
from pysph.base.utils import get_particle_array

geo = json.loads(os.environ["ZHOU_GEOMETRY"])
dx, H, L, W, top, layers = (geo[k] for k in ("dx", "H", "L", "W", "top", "layers"))
blocks = geo.get("blocks", [])  # solid rectangles [x0, x1, y0, y1] on the bed, filled with wall particles
example.fluid_column_height, example.fluid_column_width = H, L
example.container_width, example.container_height = W, top
example.vref = np.sqrt(2 * 9.81 * H)
example.co = 10.0 * example.vref
example.B = example.co**2 * example.ro / example.gamma
example.dx, example.h, example.m = dx, example.hdx * dx, dx * dx * example.ro


def cells(x0, x1, y0, y1):
    x, y = np.meshgrid(np.arange(x0, x1 - 1e-9, dx) + dx / 2, np.arange(y0, y1 - 1e-9, dx) + dx / 2)
    return x.ravel(), y.ravel()


class Zhou(example.DamBreak2D):
    def create_particles(self):
        xf, yf = cells(0.0, L, 0.0, H)
        t = layers * dx
        walls = [cells(-t, 0.0, 0.0, top), cells(W, W + t, 0.0, top), cells(-t, W + t, -t, 0.0)]
        walls += [cells(*b) for b in blocks]
        xb, yb = np.concatenate([w[0] for w in walls]), np.concatenate([w[1] for w in walls])
        kw = dict(h=example.h, m=example.m, rho=example.ro)
        fluid = get_particle_array(name="fluid", x=xf, y=yf, **kw)
        boundary = get_particle_array(name="boundary", x=xb, y=yb, **kw)
        self.scheme.setup_properties([fluid, boundary])
        return [fluid, boundary]


if __name__ == "__main__":
    Zhou().run()
'''

# read in PySPH's interpreter: every output file's time, fluid positions and the
# boundary's positions and pressure, stacked into one npz
PYSPH_FRAMES = """
import sys, numpy as np
from pysph.solver.utils import get_files, iter_output
t, fx, fy, bp = [], [], [], []
for data, fluid, wall in iter_output(get_files(sys.argv[1], "zhou_pysph"), "fluid", "boundary"):
    t.append(float(data["t"]))  # get() returns views of buffers the next file reuses: copies
    fx.append(fluid.get("x").copy()); fy.append(fluid.get("y").copy()); bp.append(wall.get("p").copy())
    bx, by = wall.get("x").copy(), wall.get("y").copy()
np.savez(sys.argv[2], t=np.array(t), fx=np.array(fx), fy=np.array(fy), bp=np.array(bp), bx=bx, by=by)
"""


def wall_pressure(bx, by, bp, W, dx, band):
    """Mean pressure of PySPH's first wall layer on the right wall (x = W + dx/2) over
    y in ``band``, per frame (bp: frames x boundary particles)."""
    sel = (np.abs(bx - (W + 0.5 * dx)) < 1e-6 * dx) & (by >= band[0] - 1e-6 * dx) & (by <= band[1] + 1e-6 * dx)
    if not sel.any():
        raise ValueError(f"no wall particle of the first layer in {band}")
    return bp[:, sel].mean(axis=1)


def wall_point_pressure(bx, by, bp, W, dx, y):
    """Pressure of PySPH's first wall layer on the right wall (x = W + dx/2) at height
    ``y``, linear between the two particles of the layer around it, per frame (bp:
    frames x boundary particles): the case file's `pressure` probe on that wall."""
    sel = np.flatnonzero(np.abs(bx - (W + 0.5 * dx)) < 1e-6 * dx)
    sel = sel[np.argsort(by[sel])]
    if not sel.size or not by[sel[0]] <= y <= by[sel[-1]]:
        raise ValueError(f"y = {y} is not between two wall particles of the first layer")
    return np.array([np.interp(y, by[sel], frame[sel]) for frame in bp])


def depths(fx, fy, probe, dx, h):
    """A scene's gauge ``probe`` (sph.probes) over frames of fluid positions."""
    from sph.particles import FLUID
    from sph.probes import ProbeState, probe_value

    n = fx.shape[1]
    zeros = np.zeros(n)
    return np.array([probe_value(probe, ProbeState(np.column_stack([fx[k], fy[k]]), np.zeros((n, 2)), zeros,
                                                   np.full(n, FLUID), np.full(n, -1), np.zeros(n, bool), dx, h))
                     for k in range(fx.shape[0])])


def arrival(t, front, x):
    """First time the front reaches x (NaN if never)."""
    k = np.nonzero(np.asarray(front) >= x)[0]
    return float(t[k[0]]) if k.size else float("nan")


def measures(scene, t, H1, H2, P, front):
    """The docs/validation.md measures of one code's series (SI): the scene's
    [[validation]] comparisons of H1, H2 and the record probe (P, P1 at 0.2 H) in
    t sqrt(g/H) and rho g H (sph.validation.scene_errors), with the front's arrival at
    the gauges and the wall. The record at each end of its time offset: the gauges'
    RMS and the record's values, one per end."""
    from sph import validation as V

    probe = record_probe(scene)
    e = V.scene_errors(scene, V.as_probes({"time": t, "H1": H1, "H2": H2, probe.name: P}))
    (c,) = [c for c in scene.validation if c.probe == probe.name]
    ends, _ = V.clock_offsets(c.clock)

    def at_ends(key):
        return [e[V.clock_key(key, t0)] if len(ends) > 1 else e[key] for t0 in ends]

    p = c.name
    T = np.asarray(t) * np.sqrt(scene.gravity_magnitude / V.ZHOU_H)
    probe_x = {pr.name: pr.x for pr in scene.probes if pr.name in ("H1", "H2")}
    return {"H1_rms": at_ends("H1_rms"), "H2_rms": at_ends("H2_rms"),
            "rise": e[f"{p}_rise"], "impact": e[f"{p}_impact"], "peak": e[f"{p}_peak"],
            "plateau": e[f"{p}_plateau"], "second_peak_time": e[f"{p}_second_peak_time"],
            "front_H2": arrival(T, front, probe_x["H2"]), "front_H1": arrival(T, front, probe_x["H1"]),
            "front_wall": arrival(T, front, scene.tank.length - scene.numerics.dx), "clock_offset_s": list(ends),
            "experiment": {k: at_ends(f"{p}_{k}_record") for k in
                           ("rise", "impact", "peak", "plateau", "second_peak_time")}}


def record_probe(scene):
    """The scene's probe that [[validation]] compares with the pressure record: the
    first wall or point pressure probe compared with one data file."""
    kinds = {pr.name: pr for pr in scene.probes if pr.type in ("pressure", "wall_pressure")}
    return next(kinds[c.probe] for c in scene.validation if c.probe in kinds and len(c.data) == 1)


def span(values):
    """ "a-b" of a record's values at the ends of its clock (one number where they agree)."""
    lo, hi = f"{min(values):.2f}", f"{max(values):.2f}"
    return lo if lo == hi else f"{lo}-{hi}"


def pysph_frames(python, out, scene, tf, scheme="sisph", blocks=()):
    """One PySPH run (a process) of a scene's column and tank, with solid rectangles
    ``blocks`` ([x0, x1, y0, y1]) filled with wall particles: (its .info, the elapsed
    seconds, its frames: t, fluid positions fx, fy, wall positions bx, by and pressures bp)."""
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    dx = scene.numerics.dx
    (water,) = scene.water
    geometry = {"dx": dx, "H": water.y[1], "L": water.x[1], "W": scene.tank.length, "top": scene.tank.height,
                "layers": LAYERS, "blocks": [list(b) for b in blocks]}
    app = out / "zhou_pysph.py"
    app.write_text(PYSPH_APP)
    vref = np.sqrt(2 * 9.81 * water.y[1])
    dt = 0.125 * 1.3 * dx / (vref if scheme == "sisph" else 10 * vref)  # the example's time steps
    cmd = [python, str(app), "--scheme", scheme, "--openmp", "--tf", str(tf), "--dx", str(dx),
           "--pfreq", str(max(1, round(FRAME_INTERVAL / dt))), "-d", str(out)]
    info, elapsed = pysph_process(cmd, out, env={**os.environ, "ZHOU_GEOMETRY": json.dumps(geometry)})
    frames = out / "frames.npz"
    subprocess.run([python, "-c", PYSPH_FRAMES, str(out), str(frames)], check=True)
    return info, elapsed, np.load(frames)


def run_pysph(python, out, scene, tf, scheme="sisph"):
    """One PySPH run (a process) with one of its example's schemes: its timings and series."""
    info, elapsed, f = pysph_frames(python, out, scene, tf, scheme)
    dx = scene.numerics.dx
    probes = {pr.name: pr for pr in scene.probes}
    return {"stepping_s": float(info["cpu_time"]), "command_s": elapsed,
            "fluid": int(f["fx"].shape[1]), "t": f["t"],
            "H1": depths(f["fx"], f["fy"], probes["H1"], dx, scene.numerics.h),
            "H2": depths(f["fx"], f["fy"], probes["H2"], dx, scene.numerics.h),
            "P": wall_pressure(f["bx"], f["by"], f["bp"], scene.tank.length, dx, probes["P"].range),
            "P1": record_pressure(f, scene), "front": f["fx"].max(axis=1)}


def record_pressure(f, scene):
    """PySPH's pressure at the scene's record probe: a `pressure` probe on the right
    wall (P1 at 0.2 H) as wall_point_pressure reads it, a `wall_pressure` band as
    wall_pressure does."""
    pr, dx = record_probe(scene), scene.numerics.dx
    if pr.type == "wall_pressure":
        return wall_pressure(f["bx"], f["by"], f["bp"], scene.tank.length, dx, pr.range)
    return wall_point_pressure(f["bx"], f["by"], f["bp"], scene.tank.length, dx, pr.y)


def run_case(case, out, overrides, reuse=False):
    """One run of ours of a bundled case (a process, as a user runs it), or with
    ``reuse`` the one already in ``out``: (its summary.json, its probes, the command's
    seconds: NaN when reused)."""
    from sph.validation import read_probes

    elapsed = float("nan")
    if not reuse:
        shutil.rmtree(out, ignore_errors=True)
        cmd = [sys.executable, "-m", "sph.cli", "run", case, "--out", str(out), "--quiet"]
        cmd += [a for s in overrides for a in ("--set", s)]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, cwd=ROOT)
        elapsed = time.perf_counter() - t0
    s = json.loads((out / "summary.json").read_text())
    if s["status"] != "completed":
        raise SystemExit(f"our run in {out}: {s['status']} {s.get('message') or ''}")
    return s, read_probes(out / "probes.csv"), elapsed


def run_ours(out, overrides, record="P1"):
    """One run of ours: its timings and series, "P1" the probe ``record`` (the one
    compared with the pressure record)."""
    s, p, elapsed = run_case(CASE, out, overrides)
    return {"stepping_s": float(s["wall_clock_s"]), "command_s": elapsed, "fluid": s["fluid_particles"],
            "t": p["time"], "H1": p["H1"], "H2": p["H2"], "P": p["P"], "P1": p[record],
            "front": p["front"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, default=0.02, help="particle spacing, m (the case file's: 0.02)")
    ap.add_argument("--tf", type=float, default=1.5, help="end time, s")
    ap.add_argument("--repeats", type=int, default=1, help="runs of each code, alternating (median wall-clock)")
    ap.add_argument("--pysph-scheme", default="sisph", choices=PYSPH_SCHEMES,
                    help="PySPH's scheme: its incompressible SISPH or a weakly compressible one")
    ap.add_argument("--pysph-python", default=sys.executable,
                    help="the Python interpreter that has PySPH (default: this one)")
    ap.add_argument("--set", action="append", default=[], help="override of our scene (section.key=value)")
    ap.add_argument("--out", default=str(ROOT / "runs" / "pysph_zhou"))
    args = ap.parse_args()
    from sph.scene import load_scene
    from timing import machine_line

    out = Path(args.out)
    overrides = [f"numerics.dx={args.dx}", f"numerics.end_time={args.tf}", *args.set]
    scene = load_scene(CASE, overrides)
    speed_before = machine_line()
    peer = f"PySPH {args.pysph_scheme}"
    runs = {peer: [], "ours": []}
    for k in range(args.repeats):
        runs[peer].append(run_pysph(args.pysph_python, out / f"pysph_{k}", scene, args.tf, args.pysph_scheme))
        runs["ours"].append(run_ours(out / f"ours_{k}", overrides, record_probe(scene).name))
        print(f"  repeat {k + 1}: PySPH {runs[peer][-1]['stepping_s']:.1f} s, "
              f"ours {runs['ours'][-1]['stepping_s']:.1f} s", file=sys.stderr, flush=True)
    speed_after = machine_line()
    rows = {name: {**measures(scene, rs[-1]["t"], rs[-1]["H1"], rs[-1]["H2"], rs[-1]["P1"], rs[-1]["front"]),
                   "stepping_s": float(np.median([r["stepping_s"] for r in rs])),
                   "stepping_all_s": [r["stepping_s"] for r in rs],
                   "command_s": float(np.median([r["command_s"] for r in rs])), "fluid": rs[-1]["fluid"]}
            for name, rs in runs.items()}
    exp = {k: span(v) for k, v in rows["ours"]["experiment"].items()}
    ends = " and ".join(f"{t0:g}" for t0 in rows["ours"]["clock_offset_s"])
    print(f"\nZhou et al. 1999 (cases/zhou_1999.toml), dx = {args.dx} m, t = 0 to {args.tf} s; "
          f"{date.today()}, {os.cpu_count()} cores, medians of {args.repeats} alternating runs")
    print(f"before: {speed_before}\nafter:  {speed_after}\n")
    print(f"Times in t sqrt(g/H), pressures in rho g H at {record_probe(scene).name}, depths' RMS in H (up to "
          f"t sqrt(g/H) = 6); the record at t0 = {ends} s on its clock (one value, or a / b, in the cells; a range "
          f"in the headings).\n")
    print(f"| code | fluid particles | time stepping [s] | whole command [s] | front at H2 / H1 / wall | rise ({exp['rise']}) | "
          f"mean over 2.9-3.4 ({exp['impact']}) | first peak ({exp['peak']}) | plateau ({exp['plateau']}) | "
          f"second-peak time ({exp['second_peak_time']}) | H1 RMS | H2 RMS |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, r in rows.items():
        print(f"| {name} | {r['fluid']} | {r['stepping_s']:.1f} | {r['command_s']:.1f} | {r['front_H2']:.2f} / {r['front_H1']:.2f} / "
              f"{r['front_wall']:.2f} | {r['rise']:.2f} | {r['impact']:.2f} | {r['peak']:.2f} | {r['plateau']:.2f} | "
              f"{r['second_peak_time']:.2f} | {' / '.join(f'{x:.3f}' for x in r['H1_rms'])} | "
              f"{' / '.join(f'{x:.3f}' for x in r['H2_rms'])} |")
    print(f"\nours / PySPH, time stepping: {rows['ours']['stepping_s'] / rows[peer]['stepping_s']:.2f}")
    (out / "results.json").write_text(json.dumps({"date": str(date.today()), "dx": args.dx, "tf": args.tf,
                                                   "overrides": args.set, "machine": [speed_before, speed_after],
                                                   "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
