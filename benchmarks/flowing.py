"""What a step of a flowing scene costs as the scene grows: the Zhou dam break at several
dx, each a normal `sph run` to t = --until, its steps over [--start, --until] read from
its diagnostics.csv (`step_seconds`, `iterations`, `threads`).

    python benchmarks/flowing.py [--dx 0.02,0.0118,0.006,0.0035] [--start 0.3] [--until 0.4]
                                 [--threads 0] [--out runs/flowing]

The default stretch, t = 0.3-0.4 s, is the surge along the bed before it meets the far
wall: every run is in the same stage of the same flow, so the cost per particle and
step compares resolutions where a still tank (benchmarks/solver.py --scaling) cannot,
the neighbour lists, the free surface and the pressure system changing every step.
Columns: the fluid particles and all of them (the walls' too), the steps in the
stretch, passes per step, the median step, microseconds per particle and step (the
median step over all particles) and per particle and pass (the stretch's seconds over
its passes), the threads most of the stretch ran on, and the cost per particle and
step over the smallest row's. A run folder that already holds a completed run of the
same settings is read, not run again.
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent


def run(dx, until, threads, out):
    """The run at ``dx`` (its folder), made unless a completed one is there."""
    folder = out / f"zhou_dx{dx:g}_threads{threads}"
    summary = folder / "summary.json"
    if summary.exists() and json.loads(summary.read_text())["status"] == "completed":
        return folder
    cmd = [sys.executable, "-m", "sph.cli", "run", "zhou_1999", "--out", str(folder), "--quiet",
           "--set", f"numerics.dx={dx}", "--set", f"numerics.end_time={until}",
           "--set", f"output.interval={until}", "--set", f"numerics.threads={threads}"]
    if (folder / "checkpoint.npz").exists():
        cmd.append("--resume")
    subprocess.run(cmd, cwd=ROOT, check=True)
    return folder


def stretch(folder, start, until):
    """The row of one run: its steps with start < t <= until."""
    import pandas as pd

    d = pd.read_csv(folder / "diagnostics.csv")
    s = json.loads((folder / "summary.json").read_text())
    w = d[(d["time"] > start) & (d["time"] <= until + 1e-12)]
    n = s["fluid_particles"] + s["wall_particles"]
    passes = float(w["iterations"].sum())
    return {"fluid": s["fluid_particles"], "all": n, "steps": len(w), "passes": passes / len(w),
            "step_ms": 1e3 * float(w["step_seconds"].median()),
            "us_particle_step": 1e6 * float(w["step_seconds"].median()) / n,
            "us_particle_pass": 1e6 * float(w["step_seconds"].sum()) / passes / n,
            "threads": int(w["threads"].mode().iloc[0])}


def table(rows):
    """The Markdown table of the rows (dx, row), with each row's cost over the smallest."""
    base = min(r["us_particle_step"] for _, r in rows)
    lines = ["| dx (m) | fluid particles | all particles | steps | passes/step | median step [ms] | "
             "us per particle-step | us per particle-pass | threads | over the smallest |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for dx, r in rows:
        lines.append(f"| {dx:g} | {r['fluid']} | {r['all']} | {r['steps']} | {r['passes']:.2f} | {r['step_ms']:.1f} | "
                     f"{r['us_particle_step']:.2f} | {r['us_particle_pass']:.2f} | {r['threads']} | "
                     f"{r['us_particle_step'] / base:.2f} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", default="0.02,0.0118,0.006,0.0035")
    ap.add_argument("--start", type=float, default=0.3)
    ap.add_argument("--until", type=float, default=0.4)
    ap.add_argument("--threads", type=int, default=0, help="numerics.threads of every run (0: the solver's choice)")
    ap.add_argument("--out", default=str(ROOT / "runs" / "flowing"))
    args = ap.parse_args(argv)
    if not 0.0 <= args.start < args.until:
        ap.error(f"--start must lie in [0, --until); got {args.start} and {args.until}")
    sys.path.insert(0, str(HERE))
    from timing import machine_line

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(machine_line(), flush=True)
    rows = []
    for dx in (float(x) for x in args.dx.split(",")):
        rows.append((dx, stretch(run(dx, args.until, args.threads, out), args.start, args.until)))
        print(f"dx = {dx:g} m: {rows[-1][1]['us_particle_step']:.2f} us per particle-step", flush=True)
    print(f"\nThe Zhou dam break over t = {args.start:g}-{args.until:g} s, numerics.threads = {args.threads}\n")
    print(table(rows))
    print(machine_line(), flush=True)
    largest = max(r["us_particle_step"] for _, r in rows) / min(r["us_particle_step"] for _, r in rows)
    print(f"\nlargest over smallest per particle-step: {largest:.2f}")


if __name__ == "__main__":
    main()
