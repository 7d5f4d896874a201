"""The Zhou impact at finer and finer lattices: prints a table (docs/validation.md).

    python docs/validation/zhou_resolution.py [--dx 0.02,0.0118,0.0059]
                                              [--runs runs/zhou_resolution] [--scheme implicit]
                                              [--end-time 1.0] [--workers 2]

Each dx is a normal ``sph run zhou_1999`` (regular lattice, one thread) in its own
folder, to t = 1.0 s (t sqrt(g/H) = 4.04: past the sensor's last window in the impact's
first half unit, centred on 3.4, and past the frictionless references' rise at 0.16 m,
3.50-3.54). A folder whose run completed at or
after that time is not run again; a shorter or interrupted one resumes. Columns, in
t sqrt(g/H) and rho g H, the record's values at both ends of its clock (t0 = 3.37 and
3.43 s) in the last rows: when the surge tip (the front probe) passes gauge H2 and comes
within dx of the wall, when gauge H2 wets (sph.validation.first_arrival: depth > 0.02 H,
held for 0.1), H1's depth just behind the tip (sph.validation.tip_depth), the wall
pressure's rise (p > 0.25 through the 0.1 sensor; "> T" where it has not risen by the
run's end T) and its mean over the impact's first half unit (2.9-3.4), first at the
literature's probe P1, 0.2 H above the bed, where the record is compared, then at the
wall point z = 0.16 m (probe P_point), where three frictionless SPH solutions at H/dx = 400
(sph.validation.ZHOU_REFERENCES, simulations, not measurements) give their rows, and
Marrone et al. (2011)'s delta-SPH at the probe it calls P1 (data/README.md) the last.
"""
import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from sph import validation as V  # noqa: E402
from sph.scene import parse_scene  # noqa: E402


def run_one(base, dx, scheme, end_time):
    out = base / f"{scheme}_dx{dx}"
    summary = out / "summary.json"
    if summary.exists():
        done = json.loads(summary.read_text())
        if done["status"] == "completed" and done["final_time"] >= end_time * (1 - 1e-9):
            return out
    cmd = [sys.executable, "-m", "sph.cli", "run", "zhou_1999", "--out", str(out), "--quiet",
           "--set", f"numerics.dx={dx}", "--set", f"numerics.scheme={scheme}", "--set", f"numerics.end_time={end_time}",
           "--set", "output.interval=0.05", "--set", "numerics.threads=1"]
    if (out / "checkpoint.npz").exists():
        cmd.append("--resume")
    if subprocess.run(cmd, cwd=ROOT, check=False).returncode:
        print(f"note: the run in {out} stopped with an error (its summary.json says why); "
              f"its row is what the folder holds", file=sys.stderr)
    return out


def row(out, dx):
    """The table's cells for one run folder."""
    summary = json.loads((out / "summary.json").read_text())
    scene = parse_scene(summary["scene"])
    p = V.read_probes(out / "probes.csv")
    g, H = scene.gravity_magnitude, scene.water_height
    T = p["time"] * np.sqrt(g / H)
    record_probe = "P1" if "P1" in p.dtype.names else "P"  # the probe at 0.2 H (the band in older runs)
    model = V.zhou_model(p["time"], p["H1"], p["H2"], p[record_probe], H=H, rho=scene.fluid.density, g=g)
    e = V.zhou_impact(model, V.zhou(V.ZHOU_T0_RANGE[0], H=H, rho=scene.fluid.density, g=g))
    passes, tip = V.front_arrivals(T, p["front"], scene.tank.length, dx)
    wets = V.first_arrival(*model["H2"])
    point = None
    if "P_point" in p.dtype.names:
        point = V.sensor_measures(*V.zhou_model(p["time"], p["H1"], p["H2"], p["P_point"], H=H,
                                                rho=scene.fluid.density, g=g)["P"])
    cells = [_rise(e["rise"][0], T[-1]), f"{e['impact'][0]:.2f}"]
    cells += ["", ""] if point is None else [_rise(point["rise"], T[-1]), f"{point['impact']:.2f}"]
    return (f"| {dx:g} | {summary['fluid_particles']} | {summary['status']} | {passes:.2f} | {tip:.2f} | {wets:.2f} | "
            f"{e['tip_depth'][0]:.3f} | {' | '.join(cells)} |"), e


def _rise(rise, end):
    """A rise time, or "> end" where the sensor has not risen by the run's end."""
    return f"{rise:.2f}" if np.isfinite(rise) else f"> {end:.2f}"


def record_rows():
    """One row per end of the record's clock (sph.validation.ZHOU_T0_RANGE): when H2
    wets, H1's depth just behind the tip, the pressure's rise and its impact mean."""
    rows = []
    for t0 in V.ZHOU_T0_RANGE:
        z = V.zhou(t0)
        e = V.zhou_impact(z, z)
        rows.append(f"| record (t0 = {t0} s) | | | | | {V.first_arrival(*z['H2']):.2f} | {e['tip_depth'][1]:.3f} | "
                    f"{e['rise'][1]:.2f} | {e['impact'][1]:.2f} | | |")
    return rows


def reference_rows():
    """One row per frictionless reference (sph.validation.ZHOU_REFERENCES): where its
    surge tip passes H2 and reaches the wall (where published), its rise and impact mean
    at z = 0.16 m, read through the model's sensor."""
    rows = []
    for label, ref in V.zhou_references().items():
        m = V.sensor_measures(*ref["P"])
        front = ["", ""]
        if "front" in ref:
            front = [f"{t:.2f}" for t in V.front_arrivals(*ref["front"], ref["tank"], ref["dx"])]
        rows.append(f"| {label} | | | {' | '.join(front)} | | | | | {m['rise']:.2f} | {m['impact']:.2f} |")
    m = V.sensor_measures(*V.zhou_marrone_2011())
    rows.append(f"| delta-SPH, H/dx = 320 (Marrone et al. 2011), at its probe P1 | | | | | | | | | "
                f"{m['rise']:.2f} | {m['impact']:.2f} |")
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", default="0.02,0.0118,0.0059")
    ap.add_argument("--runs", default=str(ROOT / "runs" / "zhou_resolution"))
    ap.add_argument("--scheme", default="implicit", choices=("implicit", "explicit"))
    ap.add_argument("--end-time", type=float, default=1.0)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    base = Path(args.runs)
    dxs = sorted((float(v) for v in args.dx.split(",")), reverse=True)
    with ThreadPoolExecutor(args.workers) as pool:
        outs = list(pool.map(lambda dx: run_one(base, dx, args.scheme, args.end_time), sorted(dxs)))
    outs = dict(zip(sorted(dxs), outs))
    print(f"{args.scheme} scheme, regular lattice, to t = {args.end_time:g} s")
    print("| dx [m] | fluid particles | status | tip passes H2 | tip at the wall | H2 wets | H1 behind the tip [H] "
          "| rise at P1 (0.2 H) | impact mean at P1 | rise at 0.16 m | impact mean at 0.16 m |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for dx in dxs:
        line, _ = row(outs[dx], dx)
        print(line, flush=True)
    for line in record_rows():
        print(line)
    for line in reference_rows():
        print(line)


if __name__ == "__main__":
    main()
