"""What the per-case study scripts of docs/validation/ share: their command line, their
runs (kept and reused) and their figure files."""
import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def arguments(doc, case, dx, end, extra=()):
    """--dx (comma-separated), --end (s) and --runs (the runs' folder) of a study, and
    its ``extra`` options, (flag, type, default) each."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--dx", default=dx)
    ap.add_argument("--end", type=float, default=end)
    ap.add_argument("--runs", default=str(ROOT / "runs" / case))
    for flag, kind, default in extra:
        ap.add_argument(flag, type=kind, default=default)
    args = ap.parse_args()
    args.dx = [float(v) for v in args.dx.split(",")]
    return args


def completed_run(case, folder, dx, end):
    """``sph run CASE`` at dx to t = end in ``folder`` (resumed from its checkpoint where
    a run was interrupted), unless a completed run is there: its summary.json."""
    summary = folder / "summary.json"
    if not summary.exists() or json.loads(summary.read_text())["status"] != "completed":
        resume = ["--resume"] if (folder / "checkpoint.npz").exists() else []  # an interrupted run goes on
        subprocess.run([sys.executable, "-m", "sph.cli", "run", case, "--out", str(folder), "--quiet", *resume,
                        "--set", f"numerics.dx={dx}", "--set", f"numerics.end_time={end}"], check=True, cwd=ROOT)
    return json.loads(summary.read_text())


def runs_by_dx(case, args):
    """One completed run of ``case`` per --dx to --end under --runs (kept and reused):
    [(dx, its summary.json, its probes, the case file's [[validation]] measures)]."""
    from sph import validation as V
    from sph.scene import load_scene

    out = []
    for dx in args.dx:
        folder = Path(args.runs) / f"dx{dx:g}"
        summary = completed_run(case, folder, dx, args.end)
        probes = V.read_probes(folder / "probes.csv")
        scene = load_scene(case, [f"numerics.dx={dx}", f"numerics.end_time={args.end}"])
        out.append((dx, summary, probes, V.scene_errors(scene, probes)))
    return out


def save(fig, path, dpi=110):
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    print(f"wrote {path.relative_to(ROOT)}")
