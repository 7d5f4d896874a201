"""``sph sweep``: a scene over the Cartesian product of overrides, on Dask workers.

    sph sweep SCENE --grid numerics.dx=0.0057,0.0038 --grid numerics.scheme=implicit,explicit --out DIR

Each combination is a normal ``sph run`` (:func:`sph.simulation.run`, one numba
thread unless the grid sets ``numerics.threads``; on the local cluster a grid whose
runs at once would take more threads than cores is refused before any run:
:func:`sph.threads.threads_per_run`) in ``DIR/<run name>``, the name
made from the overrides (``numerics.dx=0.0057__numerics.scheme=explicit``).
``DIR/sweep.csv`` gets one row per run as it finishes: the run name, one column per
grid key, status, wall_clock_s, steps, iterations_per_step, final_time, the error
measures of a completed run and a message. Error columns: ``exp_*`` against the
data files of the scene's [[validation]] comparisons (:func:`sph.validation.scene_errors`),
``fem_*`` against the Stokes reference for a closed (lid-driven) tank
(:func:`sph.femcheck.compare_steady`, a second SPH run to steady state).
A comparison whose data's time offset is a range gets each offset-dependent measure at
both ends (``exp_<measure>@<t0>``) and each such error also at its best over the range
(``exp_<measure>``).
``DIR/pareto.png`` plots up to four error measures (over the whole clock range), each
against wall-clock time in its own panel with its Pareto front, and rings the runs that
no run beats in all of them at once.

Values are read as ``sph run --set`` reads them (TOML, else a bare string); a value
list splits on the commas outside brackets, braces and quotes, so
``water[0].x=[0,0.05],[0,0.1]`` and ``numerics.scheme="implicit",explicit`` are two
values each. Every combination's scene is validated before any work starts.

The runs go to a ``distributed.LocalCluster`` (one single-threaded worker process
per core, or ``--workers``) or to the scheduler at ``--scheduler ADDRESS``, whose
workers need this package and, for the run folders, the same file system path.
A sweep started again with the same DIR skips the runs sweep.csv records with a
final status (completed, stopped, diverged, failed) and re-runs the others, from
their checkpoint when the run folder has one (the scene must not have changed).
"""
import csv
import hashlib
import io
import json
import math
import os
import re
import time
from itertools import product
from pathlib import Path

from .output import CHECKPOINT_NAME, PROBES_NAME, atomic_write_text
from .scene import SceneError, _override_value, load_scene

CSV_NAME = "sweep.csv"
PARETO_NAME = "pareto.png"
RUN_COLUMNS = ("status", "wall_clock_s", "steps", "iterations_per_step", "final_time")
FINAL_STATUSES = ("completed", "stopped", "failed")  # and "diverged: <cause>"
MAX_NAME = 200  # characters of a run folder name
_UNSAFE = re.compile(r"[^A-Za-z0-9.+=-]+")  # runs of these (and of "_") become one "_"


class SweepError(ValueError):
    """A bad ``sph sweep`` argument (a malformed --grid, a bad combination, an
    unreachable --scheduler): the command exits with status 2."""


# --------------------------------------------------------------------------- #
# Grid, combinations, names
# --------------------------------------------------------------------------- #


def split_values(text):
    """Split ``v1,v2,...`` on the commas outside brackets, braces and quotes."""
    pieces, current, depth, quote, escaped = [], [], 0, None, False
    for c in text:
        if quote:
            if escaped:
                escaped = False
            elif c == "\\" and quote == '"':
                escaped = True
            elif c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif c in "[{":
            depth += 1
        elif c in "]}":
            depth -= 1
        elif c == "," and depth == 0:
            pieces.append("".join(current).strip())
            current = []
            continue
        current.append(c)
    pieces.append("".join(current).strip())
    return pieces


def value_label(text):
    """A value as the sweep writes it: strings bare, numbers and arrays as TOML would."""
    value = _override_value(text)
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    return json.dumps(value, default=str)


def _safe(text):
    return _UNSAFE.sub("_", text).strip("_") or "_"


def parse_grid(texts):
    """``["key=v1,v2", ...]`` -> ``[(key, [v1 text, v2 text]), ...]``, in order."""
    if not texts:
        raise SweepError("--grid: at least one KEY=V1,V2,... is required")
    grid = []
    for text in texts:
        key, eq, values = text.partition("=")
        key = key.strip()
        if not eq or not key:
            raise SweepError(f"--grid {text!r}: expected KEY=V1,V2,... (e.g. numerics.dx=0.004,0.002)")
        if any(k == key for k, _ in grid):
            raise SweepError(f"--grid {key}: the key is given twice")
        pieces = split_values(values)
        if not values.strip() or "" in pieces:
            raise SweepError(f"--grid {text!r}: empty value (expected KEY=V1,V2,...)")
        names = [_safe(value_label(p)) for p in pieces]
        for i, name in enumerate(names):
            if name in names[:i]:
                raise SweepError(f"--grid {key}: values {pieces[names.index(name)]!r} and {pieces[i]!r} "
                                f"are the same (run name {name!r})")
        grid.append((key, pieces))
    return grid


def combinations(grid):
    """Every combination of the grid's values: tuples of (key, value text), the
    last key varying fastest."""
    keys = [k for k, _ in grid]
    return [tuple(zip(keys, values)) for values in product(*(v for _, v in grid))]


def overrides(combo):
    return [f"{k}={v}" for k, v in combo]


def run_name(combo):
    """Folder name of a run: ``key=value`` pairs joined by ``__``, sanitised."""
    name = "__".join(f"{_safe(k)}={_safe(value_label(v))}" for k, v in combo)
    if len(name) > MAX_NAME:
        digest = hashlib.sha1(repr(combo).encode()).hexdigest()[:10]
        name = f"{name[:MAX_NAME - 11]}-{digest}"
    return name


def validate(scene_path, combos):
    """Each combination's validated scene, in order; one numba thread per run
    unless the grid sets numerics.threads. A bad combination is a SweepError
    naming the --grid value."""
    load_scene(scene_path)  # a bad scene file is its own error, not a --grid one
    scenes = []
    for combo in combos:
        extra = [] if any(k == "numerics.threads" for k, _ in combo) else ["numerics.threads=1"]
        try:
            scenes.append(load_scene(scene_path, overrides=overrides(combo) + extra))
        except SceneError as exc:
            named = [f"{k}={v}" for k, v in combo if k == exc.key] or overrides(combo)
            raise SweepError(f"--grid {', '.join(named)}: {exc}") from None
    return scenes


# --------------------------------------------------------------------------- #
# sweep.csv
# --------------------------------------------------------------------------- #


def is_final(status):
    return status in FINAL_STATUSES or status.startswith("diverged")


def read_rows(path):
    """Rows of an existing sweep.csv by run name ({} when there is none)."""
    path = Path(path)
    if not path.exists():
        return {}
    with open(path, newline="") as f:
        return {row["run"]: row for row in csv.DictReader(f) if row.get("run")}


def runs_to_do(names, recorded):
    """The names whose run sweep.csv does not record with a final status."""
    return [n for n in names if not is_final(recorded.get(n, {}).get("status") or "")]


def columns(rows, keys):
    """run, the grid keys, the run's numbers, the error measures (as first met), message."""
    fixed = ["run", *keys, *RUN_COLUMNS]
    extra = []
    for row in rows:
        extra += [c for c in row if c not in fixed and c != "message" and c not in extra]
    return fixed + extra + ["message"]


def write_csv(path, rows, keys):
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns(rows, keys), restval="", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(path, buf.getvalue())


# --------------------------------------------------------------------------- #
# One run (on a worker)
# --------------------------------------------------------------------------- #


def error_measures(scene, run_dir):
    """``exp_*`` errors of a completed run's probes against the scene's experiment,
    ``fem_*`` against the Stokes reference for a viscous-steady (closed) tank."""
    from .validation import read_probes, scene_errors

    errors = {}
    probes = Path(run_dir) / PROBES_NAME
    if scene.validation and probes.exists():
        errors.update({f"exp_{k}": v for k, v in scene_errors(scene, read_probes(probes)).items()})
    from .femcheck import compare_steady, is_viscous_steady

    if is_viscous_steady(scene):
        e = compare_steady(scene, Path(run_dir) / "fem")["errors"]
        errors.update(fem_velocity_l2=e["velocity_l2"], fem_pressure_l2=e["pressure_l2"])
    return errors


def run_one(scene, run_dir):
    """Run one scene into ``run_dir`` (continuing its checkpoint if it has one) and
    return its sweep.csv columns. Never raises: a failure is status "failed"."""
    from .simulation import run

    start = time.perf_counter()
    run_dir = Path(run_dir)
    try:
        resume = (run_dir / CHECKPOINT_NAME).exists()
        result = run(scene, run_dir, quiet=True, resume=resume)
    except Exception as exc:  # noqa: BLE001 - any failure is a row, never a crashed sweep
        return {"status": "failed", "wall_clock_s": time.perf_counter() - start,
                "message": f"{type(exc).__name__}: {exc}"}
    row = {"status": result["status"], "wall_clock_s": result["wall_clock_s"], "steps": result["steps"],
           "iterations_per_step": result["iterations_mean"], "final_time": float(result["final_time"]),
           "message": result["message"]}
    if result["status"] == "completed":
        try:
            row.update(error_measures(scene, run_dir))
        except Exception as exc:  # noqa: BLE001 - the run stands without its errors
            row["message"] = f"no error measures: {type(exc).__name__}: {exc}"
    return row


# --------------------------------------------------------------------------- #
# Pareto front and plot
# --------------------------------------------------------------------------- #


def _float(value):
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def pareto_front(costs, errors):
    """Indices of the points no other point beats in both cost and error (lower is
    better), by increasing cost; points with a non-finite coordinate are left out,
    and of equal points only the first is kept."""
    points = sorted((c, e, i) for i, (c, e) in enumerate(zip(costs, errors))
                    if math.isfinite(c) and math.isfinite(e))
    front, best = [], math.inf
    for c, e, i in points:
        if e < best:
            front.append(i)
            best = e
    return front


ERROR_SUFFIXES = ("_rms", "_max_relative", "_error", "_l2")  # the measures that are errors (lower is better)
PARETO_PANELS = 4  # error measures pareto.png draws, each in its own panel


def _finite_columns(rows):
    return [name for name in columns(rows, []) if name.startswith(("exp_", "fem_"))
            and any(math.isfinite(_float(r.get(name))) for r in rows)]


def error_column(rows):
    """The first error measure (exp_*, then fem_*) any row has a finite value of, one
    that holds for the whole clock range (no ``@t0`` in its name) before one at an end
    of it."""
    names = _finite_columns(rows)
    return next((name for name in names if "@" not in name), names[0] if names else None)


def error_columns(rows, most=PARETO_PANELS):
    """Up to ``most`` error measures (names ending in ERROR_SUFFIXES) over the whole
    clock range that some row has a finite value of, in sweep.csv's order; else
    [error_column(rows)] (or [] without any measure)."""
    names = [n for n in _finite_columns(rows) if "@" not in n and n.endswith(ERROR_SUFFIXES)]
    if not names:
        first = error_column(rows)
        return [first] if first else []
    return names[:most]


def joint_front(costs, errors):
    """Indices of the runs no other run beats: none is at most as costly and at most as
    far off in every measure of ``errors`` (a list of per-run lists), and better in one;
    a run with a non-finite value is left out."""
    ok = [i for i in range(len(costs)) if math.isfinite(costs[i]) and all(math.isfinite(e[i]) for e in errors)]
    out = []
    for i in ok:
        beaten = any(costs[j] <= costs[i] and all(e[j] <= e[i] for e in errors)
                     and (costs[j] < costs[i] or any(e[j] < e[i] for e in errors)) for j in ok if j != i)
        if not beaten:
            out.append(i)
    return sorted(out, key=lambda i: costs[i])


def _log_if_wide(axis_set, values):
    if values and min(values) > 0 and max(values) >= 10 * min(values):
        axis_set("log")


def point_label(row, keys):
    """``dx=0.004, scheme=explicit``: the grid values of a row, keys by their last part."""
    parts = [f"{k.rsplit('.', 1)[-1]}={row[k]}" for k in keys if row.get(k) not in (None, "")]
    label = ", ".join(parts) or row.get("run", "")
    return label if row.get("status") == "completed" else f"{label} ({row.get('status')})"


def write_pareto(rows, path, keys=(), title=""):
    """Each error measure (error_columns, up to PARETO_PANELS; else steps) against
    wall-clock time in its own panel, each point labelled by its grid values, with the
    measure's Pareto front, and the runs on the front of all plotted measures at once
    (joint_front) ringed in every panel."""
    from matplotlib.figure import Figure  # Agg canvas, no pyplot state

    measures = error_columns(rows)
    x = [_float(r.get("wall_clock_s")) for r in rows]
    values = {m: [_float(r.get(m)) for r in rows] for m in (measures or ["steps"])}
    joint = joint_front(x, list(values.values())) if measures else []
    fig = Figure(figsize=(9, 4.5 * len(values)))
    for k, (what, y) in enumerate(values.items()):
        ax = fig.add_subplot(len(values), 1, k + 1)
        shown = [i for i in range(len(rows)) if math.isfinite(x[i]) and math.isfinite(y[i])]
        xs = [x[i] for i in shown]
        ax.scatter(xs, [y[i] for i in shown], color="C0", zorder=2, label="runs")
        if measures:  # a front of steps against time would mean nothing
            front = pareto_front(x, y)
            ax.plot([x[i] for i in front], [y[i] for i in front], "-", color="C3", zorder=3,
                    label="Pareto front of this measure")
            ax.scatter([x[i] for i in joint], [y[i] for i in joint], s=160, facecolors="none", edgecolors="C2",
                       zorder=4, label="no run is faster and at least as accurate in every measure shown")
        for i in shown:
            right = len(xs) > 1 and x[i] > 0.5 * (min(xs) + max(xs))  # labels of the right half to the left
            ax.annotate(point_label(rows[i], keys), (x[i], y[i]), xytext=(-5 if right else 5, 5),
                        textcoords="offset points", ha="right" if right else "left", fontsize=7)
        _log_if_wide(ax.set_xscale, xs)
        _log_if_wide(ax.set_yscale, [y[i] for i in shown])
        ax.margins(0.08, 0.12)
        if not measures:
            ylabel, heading = "steps", "no run has an error measure: steps against wall-clock"
        else:
            ref = "against the experiment" if what.startswith("exp_") else "against the FEM reference"
            ylabel, heading = f"{what}\n({ref})", f"{what} against wall-clock"
        ax.set(xlabel="wall-clock time of the run [s]", ylabel=ylabel,
               title=f"{title + ': ' if title else ''}{heading} ({len(shown)} of {len(rows)} runs)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


# --------------------------------------------------------------------------- #
# The sweep
# --------------------------------------------------------------------------- #


def _local_workers(workers, n_runs):
    """The local cluster's size: --workers (default one per core), at most one per run."""
    return min(workers or os.cpu_count() or 1, n_runs)


def _client(workers, scheduler, n_runs):
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler), None
        except OSError as exc:  # refused, unknown host, timed out
            raise SweepError(f"--scheduler {scheduler}: cannot connect: {exc}") from None
    n = _local_workers(workers, n_runs)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster


def _say(text):
    print(text, flush=True)


def sweep(scene_path, grid_texts, out_dir, workers=None, scheduler=None, log=_say):
    """Run the sweep; returns the rows of sweep.csv (dicts, by run name)."""
    from distributed import as_completed

    if workers is not None and workers < 1:
        raise SweepError(f"--workers: {workers} must be at least 1")
    grid = parse_grid(grid_texts)
    keys = [k for k, _ in grid]
    combos = combinations(grid)
    scenes = validate(scene_path, combos)
    names = [run_name(c) for c in combos]
    out = Path(out_dir).resolve()
    rows = read_rows(out / CSV_NAME)
    pending = set(runs_to_do(names, rows))
    todo = [i for i, n in enumerate(names) if n in pending]
    log(f"{scenes[0].name}: {len(names)} runs, {len(names) - len(todo)} already done, {len(todo)} to run")
    if todo and scheduler is None:  # the runs at once share this machine's cores
        from .threads import threads_per_run

        for i in todo:
            try:
                threads_per_run(scenes[i].numerics.threads, _local_workers(workers, len(todo)))
            except ValueError as exc:
                raise SweepError(f"--grid {', '.join(overrides(combos[i]))}: {exc}") from None
    out.mkdir(parents=True, exist_ok=True)
    if todo:
        client, cluster = _client(workers, scheduler, len(todo))
        try:
            if cluster is not None:
                log(f"local Dask cluster: {len(cluster.workers)} single-threaded workers")
            futures = {client.submit(run_one, scenes[i], str(out / names[i]), pure=False): i for i in todo}
            for k, future in enumerate(as_completed(futures), start=1):
                i = futures[future]
                try:
                    result = future.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker, a broken pickle, ...
                    result = {"status": "failed", "message": f"{type(exc).__name__}: {exc}"}
                rows[names[i]] = {"run": names[i], **{key: value_label(v) for key, v in combos[i]}, **result}
                write_csv(out / CSV_NAME, list(rows.values()), keys)
                seconds = _float(result.get("wall_clock_s"))
                why = f" ({result['message']})" if result["status"] != "completed" and result.get("message") else ""
                log(f"[{k}/{len(todo)}] {names[i]}: {result['status']}, {seconds:.1f} s{why}")
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    write_pareto(list(rows.values()), out / PARETO_NAME, keys, title=scenes[0].name)
    done = [r.get("status", "") for r in rows.values()]
    log(f"{done.count('completed')} of {len(done)} runs completed; wrote {out / CSV_NAME} and {out / PARETO_NAME}")
    return rows
