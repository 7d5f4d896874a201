"""The pressure solves of a run, captured once and replayed under several solve policies.

    python benchmarks/solve_replay.py capture [--scene cases/zhou_1999.toml] [--set key=value ...]
                                              [--warmup 1200] [--steps 200] --out systems.npz
    python benchmarks/solve_replay.py replay systems.npz [--policy "label: key=value ..." ...]
                                             [--repeats 3]
    python benchmarks/solve_replay.py factor systems.npz [--index 0] [--preconditioner lu ilu ...]
                                             [--repeats 3]

capture: runs the scene (sph.stepping.Stepper, shifting as `sph run` does) for
--warmup steps, then records every call of sph.pressure.solve_system of the next
--steps steps: the row-scaled matrix, right-hand side, first guess, tolerance and
preconditioner kind (full systems: one row per particle, so a kept preconditioner
serves the next ones, as in the run), and which solves open a time step (each step
builds its own changed-row correction, sph.pressure.new_step).

replay: solves the captured sequence once per policy, each with a reuse dict of its
own (as a run carries it from solve to solve), alternating the policies over
--repeats, and prints per policy the median seconds per solve (preconditioner
builds included), applications and builds per solve, failures (PressureSolveError;
the reuse dict keeps the fresh factor the failed solve built, as in a run) and the
largest difference of the solutions from the first policy's, relative to max|x|. The
captured sequence is fixed: a policy's solutions are not fed back into the flow,
so this measures the solve alone, on the systems one run met.

factor: one captured system (--index), one fresh preconditioner of each kind: the
median build time, the fill (nonzeros of L + U over those of A, for the SuperLU
factors), the median time of one application (timed over 20), and the applications BiCGSTAB takes
from the captured first guess to the captured tolerance.

Policy keys (unset keys keep the solver's defaults):
    preconditioner=K   the kind instead of the captured one (sph.pressure.PRECONDITIONERS)
    rebuild=N          sph.pressure.REBUILD_APPLICATIONS
    drop_tol=X         spilu drop tolerance (default 1e-4; these three for "ilu" only)
    fill_factor=X      spilu fill factor (default 10)
    permc=NAME         spilu column ordering (default MMD_AT_PLUS_A)
    correct=0|1        the changed-row correction of a kept factor (default 1, as the solver's)
    changed_max=N      sph.pressure.CHANGED_ROWS_MAX
    changed_tol=X      sph.pressure.CHANGED_ROW_TOLERANCE
    rtol=X             the relative tolerance instead of the captured one
    precision=32|64    the LU and ILU factors' precision (sph.pressure.FACTOR_DTYPE: 32)
"""
import argparse
import importlib.util
import os
import sys
import time
from contextlib import contextmanager
from pathlib import Path

for _name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import sph.pressure as pressure

ILU_DEFAULTS = {"drop_tol": 1e-4, "fill_factor": 10.0, "permc": "MMD_AT_PLUS_A"}
KEYS = {"preconditioner": str, "rebuild": int, "drop_tol": float, "fill_factor": float, "permc": str, "correct": int,
        "changed_max": int, "changed_tol": float, "rtol": float, "precision": int}


ORDERINGS = ("NATURAL", "MMD_ATA", "MMD_AT_PLUS_A", "COLAMD")  # SuperLU's permc_spec


def parse_policy(text):
    label, _, rest = text.partition(":")
    settings = {}
    for item in rest.split():
        key, sep, value = item.partition("=")
        if not sep or key not in KEYS:
            raise SystemExit(f"--policy {text!r}: {item!r} is not key=value with key one of {', '.join(KEYS)}")
        try:
            settings[key] = KEYS[key](value)
        except ValueError:
            raise SystemExit(f"--policy {text!r}: {key} must be a{'n' if KEYS[key] is int else ''} "
                             f"{KEYS[key].__name__}, got {value!r}") from None
        if key == "permc" and value not in ORDERINGS:
            raise SystemExit(f"--policy {text!r}: permc must be one of {', '.join(ORDERINGS)}, got {value!r}")
        if key == "preconditioner" and value not in pressure.PRECONDITIONERS:
            raise SystemExit(f"--policy {text!r}: preconditioner must be one of "
                             f"{', '.join(pressure.PRECONDITIONERS)}, got {value!r}")
    return label.strip(), settings


def _solver_benchmark():
    """benchmarks/solver.py (beside this script) as a module."""
    spec = importlib.util.spec_from_file_location("solver_benchmark", Path(__file__).with_name("solver.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def capture(args):
    from sph.particles import scene_particles
    from sph.scene import load_scene
    from sph.stepping import State, Stepper

    scene = load_scene(args.scene, overrides=args.set or [])
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    s = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n))

    advance = _solver_benchmark().advance  # steps as `sph run` takes them

    s = advance(st, s, args.warmup)[0]
    t0 = s.time
    systems = []
    original = pressure.solve_system

    def recording(A, b, x0=None, preconditioner="lu", rtol=1e-10, maxiter=500, reuse=None,
                  correct_changed_rows=True):
        A = A.tocsr()
        # a solve without a kept correction opens a time step (sph.pressure.new_step)
        opens = reuse is None or reuse.get("corrected") is None
        systems.append((A.indptr.copy(), A.indices.copy(), A.data.copy(), np.array(b),
                        None if x0 is None else np.array(x0), rtol, preconditioner, opens))
        return original(A, b, x0, preconditioner, rtol, maxiter, reuse, correct_changed_rows)

    pressure.solve_system = recording
    try:
        s = advance(st, s, args.steps)[0]
    finally:
        pressure.solve_system = original
    n = len(systems)
    out = {"count": n, "t_start": t0, "t_end": s.time, "scene": str(args.scene),
           "sets": np.array(args.set or [], dtype=str)}
    for k, (indptr, indices, data, b, x0, rtol, kind, opens) in enumerate(systems):
        out[f"indptr{k}"], out[f"indices{k}"], out[f"data{k}"], out[f"b{k}"] = indptr, indices, data, b
        out[f"x0{k}"] = np.array([]) if x0 is None else x0
        out[f"rtol{k}"], out[f"kind{k}"], out[f"opens{k}"] = rtol, kind, opens
    np.savez(args.out, **out)
    print(f"{n} systems of {systems[0][3].size if n else 0} rows from t = {t0:.3f} to {s.time:.3f} s -> {args.out}")


def load_systems(path):
    z = np.load(path)
    systems = []
    for k in range(int(z["count"])):
        indptr = z[f"indptr{k}"]
        n = indptr.size - 1
        A = sp.csr_matrix((z[f"data{k}"], z[f"indices{k}"], indptr), shape=(n, n))
        x0 = z[f"x0{k}"]
        opens = bool(z[f"opens{k}"]) if f"opens{k}" in z else True
        systems.append((A, z[f"b{k}"], x0 if x0.size else None, float(z[f"rtol{k}"]), str(z[f"kind{k}"]), opens))
    return systems, float(z["t_start"]), float(z["t_end"])


@contextmanager
def policy_in_force(settings):
    """Set the rebuild threshold, the ILU options and the changed-row selection of a
    policy in sph.pressure; restore them after, whatever happens."""
    saved = {name: getattr(pressure, name)
             for name in ("REBUILD_APPLICATIONS", "_preconditioner", "changed_rows", "FACTOR_DTYPE")}
    ilu = {k: settings.get(k, v) for k, v in ILU_DEFAULTS.items()}
    original, original_rows = saved["_preconditioner"], saved["changed_rows"]
    tolerance = settings.get("changed_tol", pressure.CHANGED_ROW_TOLERANCE)
    most = settings.get("changed_max", pressure.CHANGED_ROWS_MAX)

    def preconditioner(A, kind):
        if kind != "ilu":
            return original(A, kind)
        f = spla.spilu(A.astype(pressure.FACTOR_DTYPE).tocsc(), drop_tol=ilu["drop_tol"],
                       fill_factor=ilu["fill_factor"], permc_spec=ilu["permc"])
        return pressure._factor_operator(f)

    try:
        pressure._preconditioner = preconditioner
        pressure.changed_rows = lambda A0, A: original_rows(A0, A, tolerance=tolerance, most=most)
        if "precision" in settings:
            pressure.FACTOR_DTYPE = {32: np.float32, 64: np.float64}[settings["precision"]]
        if "rebuild" in settings:
            pressure.REBUILD_APPLICATIONS = settings["rebuild"]
        yield
    finally:
        for name, value in saved.items():
            setattr(pressure, name, value)


def replay_once(systems, settings):
    """(seconds, applications, builds, failures, solutions) of one pass over the systems."""
    reuse = {}
    apps = builds = failures = 0
    solutions = []
    with policy_in_force(settings):
        t0 = time.perf_counter()
        for A, b, x0, rtol, kind, opens in systems:
            if opens:  # the first solve of a time step: its own changed-row correction
                pressure.new_step(reuse)
            rtol = settings.get("rtol", rtol)
            kind = settings.get("preconditioner", kind)
            before = reuse.get("builds", 0)
            try:
                x, info = pressure.solve_system(A, b, x0, kind, rtol, reuse=reuse,
                                                correct_changed_rows=bool(settings.get("correct", 1)))
                apps += info.iterations
            except pressure.PressureSolveError:
                failures += 1
                x = np.full(b.shape, np.nan)
            builds += reuse.get("builds", 0) - before
            solutions.append(x)
        seconds = time.perf_counter() - t0
    return seconds, apps, builds, failures, solutions


def replay(args):
    systems, t0, t1 = load_systems(args.systems)
    policies = [parse_policy(p) for p in (args.policy or ["default:"])]
    times = {label: [] for label, _ in policies}
    results = {}
    for repeat in range(args.repeats):
        order = policies if repeat % 2 == 0 else policies[::-1]
        for label, settings in order:
            seconds, apps, builds, failures, x = replay_once(systems, settings)
            times[label].append(seconds)
            results[label] = (apps, builds, failures, x)
    m = len(systems)
    print(f"\n{m} captured solves of {systems[0][1].size} rows (t = {t0:.3f}-{t1:.3f} s); "
          f"medians of {args.repeats} alternating repeats\n")
    print("| policy | ms per solve | range [ms] | applications per solve | builds per solve | failures "
          "| max dx from the first policy |")
    print("|---|---|---|---|---|---|---|")
    ref = results[policies[0][0]][3]
    for label, _ in policies:
        apps, builds, failures, x = results[label]
        ts = 1e3 * np.array(times[label]) / m
        diff = max((float(np.max(np.abs(a - r))) / max(float(np.max(np.abs(r))), 1e-300)
                    for a, r in zip(x, ref) if np.all(np.isfinite(a)) and np.all(np.isfinite(r))), default=np.nan)
        print(f"| {label} | {np.median(ts):.2f} | {ts.min():.2f}-{ts.max():.2f} | {apps / m:.2f} | "
              f"{builds / m:.3f} | {failures} | {diff:.1e} |")


def factor(args):
    systems, _, _ = load_systems(args.systems)
    if not 0 <= args.index < len(systems):
        raise SystemExit(f"--index: {args.index} is not one of the {len(systems)} captured systems (0-{len(systems) - 1})")
    A, b, x0, rtol, *_ = systems[args.index]
    print(f"\nsystem {args.index} of {args.systems}: {A.shape[0]} rows, {A.nnz} nonzeros; medians of {args.repeats}\n")
    print("| preconditioner | build [ms] | nonzeros of L + U / of A | application [ms] | applications |")
    print("|---|---|---|---|---|")
    for kind in args.preconditioner:
        if kind not in pressure.PRECONDITIONERS:
            raise SystemExit(f"--preconditioner: {kind!r} is not one of {', '.join(pressure.PRECONDITIONERS)}")
        builds, applications = [], []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            M = pressure._preconditioner(A, kind)
            builds.append(time.perf_counter() - t0)
            if M is not None:  # 20 applications after a first one (warm caches)
                M.matvec(b)
                t0 = time.perf_counter()
                for _ in range(20):
                    M.matvec(b)
                applications.append((time.perf_counter() - t0) / 20)
        f = getattr(M, "factor", None)
        fill = (f.L.nnz + f.U.nnz) / A.nnz if f is not None else float("nan")
        _, count, _ = pressure._krylov(A, b, x0, M, rtol, 500)
        apply_ms = 1e3 * float(np.median(applications)) if applications else float("nan")
        print(f"| {kind} | {1e3 * float(np.median(builds)):.1f} | {fill:.2f} | {apply_ms:.3f} | {count} |", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    c = sub.add_parser("capture")
    c.add_argument("--scene", default=os.path.join(os.path.dirname(__file__), "..", "cases", "zhou_1999.toml"))
    c.add_argument("--set", action="append")
    c.add_argument("--warmup", type=int, default=1200)
    c.add_argument("--steps", type=int, default=200)
    c.add_argument("--out", required=True)
    r = sub.add_parser("replay")
    r.add_argument("systems")
    r.add_argument("--policy", action="append", help='"label: key=value ..." (keys: see the module docstring)')
    r.add_argument("--repeats", type=int, default=3)
    f = sub.add_parser("factor")
    f.add_argument("systems")
    f.add_argument("--index", type=int, default=0)
    f.add_argument("--preconditioner", nargs="+", default=["ilu", "lu"])
    f.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    {"capture": capture, "replay": replay, "factor": factor}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
