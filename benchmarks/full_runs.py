"""Whole runs of one scene at several settings: wall-clock and CPU time beside the
errors against the experiment (the speed/accuracy trade of issue 8 in one table).

    python benchmarks/full_runs.py [--scene cases/zhou_1999.toml] [--set key=value ...]
                                   [--config "label: key=value key=value" ...]
                                   [--workers 1] [--out runs/full_runs]

Each configuration is one `sph run` in its own process (numba threads as the solver
chooses them, sph.threads, unless numerics.threads says otherwise; with --workers above 1 one thread unless a configuration sets numerics.threads, and
a batch whose threads at once would exceed the cores is refused: two Zhou runs
with two threads each on two cores took 10 times as long, docs/performance.md),
timed from outside: wall-clock, and the CPU
time of that process alone (os.wait4), which a shared machine inflates far less.
The runs of a batch start at different times, each importing sph afresh: a run does
not start if the sources under sph/ changed since the batch started, and is marked
if they changed while it ran.
The errors are sph.validation.scene_errors of its probes, those that hold over the
whole clock range of the scene's record (no "@" in their names: for Zhou, each
clock-dependent error's best over the range, docs/outputs.md). Without --config the
table is the default set below: the Zhou dam break at the source paper's 5,200 fluid
particles (dx = 0.0118 m) to t = 2 s with the paper's loop, Anderson mixing and
the explicit projection.
"""
import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from sph.scene import SceneError, load_scene
from sph.threads import threads_per_run

ROOT = Path(__file__).resolve().parents[1]
PAPER_RESOLUTION = ["numerics.dx=0.0118"]
CONFIGS = [
    "implicit (Anderson), C = 0.25:",
    "implicit, paper's relaxation, C = 0.25: numerics.acceleration=\"none\"",
    "explicit, C = 0.2: numerics.scheme=\"explicit\" numerics.courant=0.2 physics.shifting=0.10",
    "explicit, C = 0.3: numerics.scheme=\"explicit\" numerics.courant=0.3 physics.shifting=0.10",
]


def parse_config(text):
    label, _, sets = text.partition(":")
    return label.strip(), sets.split()


def pinned_threads(scene, sets, workers, cores=None):
    """The settings of one configuration run ``workers`` at once: numerics.threads as
    sph.threads.threads_per_run gives it (1 unless they set it; ValueError for more
    threads at once than cores). The scene is read with the settings, so a bad one
    stops the batch before any run (SceneError)."""
    if workers <= 1:
        return list(sets)
    requested = load_scene(scene, overrides=sets).numerics.threads
    return [*sets, f"numerics.threads={threads_per_run(requested, workers, cores)}"]


def source_hash(root=ROOT):
    """SHA-256 of the solver's sources (sph/**/*.py, paths and contents): the runs of a
    batch start at different times, and each imports sph afresh."""
    digest = hashlib.sha256()
    for path in sorted((Path(root) / "sph").rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


SOURCE_CHANGED = "not run: sph/ changed since the batch started"


def run_one(scene, out, sets, expected_source=None):
    """One `sph run`; returns (wall seconds, CPU seconds, summary dict). With
    ``expected_source`` (a :func:`source_hash`) a run whose sources changed since is
    not started, and one whose sources changed while it ran is marked."""
    if expected_source is not None and source_hash() != expected_source:
        return float("nan"), float("nan"), {"status": SOURCE_CHANGED}
    env = dict(os.environ)
    cmd = [sys.executable, "-m", "sph.cli", "run", str(scene), "--out", str(out), "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    out = Path(out)
    if out.exists():  # a run that stops before writing must not report an earlier one
        shutil.rmtree(out)
    out.mkdir(parents=True)
    with open(out / "stderr.txt", "w") as log:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=log)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
    err = (out / "stderr.txt").read_text(errors="replace").strip()
    summary_path = out / "summary.json"
    if summary_path.exists():
        summary = json.loads(summary_path.read_text())
    else:
        summary = {"status": f"exit {proc.returncode}, no summary: {err.splitlines()[-1] if err else ''}"}
    if expected_source is not None and source_hash() != expected_source:
        summary["status"] = f"{summary.get('status', '?')} (sph/ changed while it ran: not this batch's code)"
    return wall, usage.ru_utime + usage.ru_stime, summary


def errors(scene_path, sets, out):
    from sph.scene import load_scene
    from sph.validation import read_probes, scene_errors

    scene = load_scene(scene_path, overrides=sets)
    probes = Path(out) / "probes.csv"
    return scene_errors(scene, read_probes(probes)) if probes.exists() else {}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=str(ROOT / "cases" / "zhou_1999.toml"))
    ap.add_argument("--set", action="append", default=None,
                    help=f"override for every configuration (default: {' '.join(PAPER_RESOLUTION)})")
    ap.add_argument("--config", action="append", default=None, help='"label: key=value key=value"')
    ap.add_argument("--workers", type=int, default=1, choices=range(1, 65), metavar="N",
                    help="runs at once (1 for clean wall-clock times)")
    ap.add_argument("--out", default=str(ROOT / "runs" / "full_runs"))
    args = ap.parse_args()
    common = PAPER_RESOLUTION if args.set is None else args.set
    configs = [parse_config(c) for c in (args.config or CONFIGS)]
    jobs = []
    for i, (label, sets) in enumerate(configs):
        out = Path(args.out) / f"{i:02d}"
        try:
            jobs.append((label, pinned_threads(args.scene, [*common, *sets], args.workers), out))
        except (ValueError, SceneError) as exc:
            ap.error(f"--config {label!r}: {exc}")
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from timing import machine_line

    print(f"before the batch, {machine_line()}", flush=True)  # the machine's speed before and after it
    source = source_hash()  # every run checks that it runs this code (edits during a batch)
    with ThreadPoolExecutor(args.workers) as pool:
        results = list(pool.map(lambda j: run_one(args.scene, j[2], j[1], source), jobs))
    rows = []
    for (label, sets, out), (wall, cpu, summary) in zip(jobs, results):
        rows.append((label, wall, cpu, summary, errors(args.scene, sets, out)))
    measures = sorted({k for *_, e in rows for k in e if "@" not in k})
    print(f"`{Path(args.scene).name}` with {' '.join(common) or 'its own settings'}; "
          f"{args.workers} run(s) at once\n")
    head = ["settings", "status", "steps", "iterations/step", "wall-clock [s]", "CPU [s]", *measures]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for label, wall, cpu, s, e in rows:
        status = s.get("status", "?")
        if status != "completed" and "final_time" in s:
            status += f" at t = {s['final_time']:.3f} s"
        cells = [label, status, str(s.get("steps", "")), f"{s.get('iterations_mean', float('nan')):.2f}",
                 f"{wall:.0f}", f"{cpu:.0f}", *(f"{e[k]:.3f}" if k in e else "" for k in measures)]
        print("| " + " | ".join(cells) + " |", flush=True)
    print(f"\nafter the batch, {machine_line()}")


if __name__ == "__main__":
    main()
