"""Run the validation matrix and write docs/validation.md with plots.

    python docs/validation/run.py [--runs runs/validation] [--only CASE] [--resolution case|paper]
                                  [--report-only] [--workers 2]

Each run is a normal ``sph run`` (one thread) in its own folder; a folder whose
summary.json has a final status (completed or diverged) is not run again, so an
interrupted matrix resumes. The longest runs go first.
"""
import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
from cases import folder_name, runs  # noqa: E402


def run_one(base, case, label, scheme, seed, sets):
    out = base / folder_name(case, label, scheme, seed)
    summary = out / "summary.json"
    if summary.exists():
        status = json.loads(summary.read_text())["status"]
        if status == "completed" or status.startswith("diverged"):
            return out
    cmd = [sys.executable, "-m", "sph.cli", "run", str(ROOT / "cases" / f"{case}.toml"), "--out", str(out), "--quiet",
           "--set", "numerics.threads=1"]
    if (out / "checkpoint.npz").exists():
        cmd.append("--resume")
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, cwd=ROOT)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default=str(ROOT / "runs" / "validation"))
    ap.add_argument("--only", default=None)
    ap.add_argument("--resolution", default=None, choices=("case", "paper"))
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    base = Path(args.runs)
    todo = [r for r in runs() if (args.only is None or r[0] == args.only)
            and (args.resolution is None or r[1] == args.resolution)]
    cost = {"zhou_1999": 4, "martin_moyce_2to1": 2, "janosi_wet_bed": 2, "martin_moyce_square": 1}
    todo.sort(key=lambda r: -(cost[r[0]] * (8 if r[1] == "paper" else 1)))
    if not args.report_only:
        with ThreadPoolExecutor(args.workers) as pool:
            for out in pool.map(lambda r: run_one(base, *r), todo):
                print("done", out, flush=True)
    from report import write_report

    write_report(base, ROOT / "docs")


if __name__ == "__main__":
    main()
