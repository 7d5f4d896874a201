"""Cost of the time stepping, implicit against explicit, split by phase.

    python benchmarks/solver.py [--scene cases/zhou_1999.toml] [--warmup 100] [--steps 50]
                                [--set key=value ...] [--scaling 1e4,1e5,1e6]
                                [--compare "label: key=value ..." ... [--repeats 3]]
                                [--versions TREE_A TREE_B ... [--repeats 3]]

Table 1 (per scheme: the scene's own settings, Anderson mixing, and the explicit
projection at C = 0.1 and 0.2; SCHEMES below): it skips --warmup steps (so that the
flow has developed and the implicit loop does its usual number of passes), then
times --steps steps and prints particles, mean iterations per step and the time per
iteration split into neighbours (the search, or the kept candidates of the Verlet
list: the walls' rows, then the wet particles'), operators (B1, B2, psi, wall gradients),
surface detection, assembly, solve (preconditioner and BiCGSTAB/GMRES), and the
rest (predictor, corrector, viscous and shifting terms, bookkeeping), then
microseconds per particle and iteration (of the whole step, and of its implicit loop
alone: see Table 2) and the wall-clock per simulated second.

Table 2 (--scaling): a still tank of N particles (hydrostatic_tank.toml widened),
--steps implicit steps (default 5 here) after two, on every core (numerics.threads
set: the default's measured turns on one thread would fill so short a window), the cost per particle and
iteration of each phase: how the cost grows from 10^4 to 10^6 particles. A kept factor
is rebuilt now and then (the builds column): a build in the window costs the solve
column several times its application cost. Still water converges in one iteration a
step, so the total is a whole step's cost; "of which the loop" is the implicit loop
alone (its geometries and passes, StepReport.seconds, with the geometry a step is
handed where no shift came between): the iterations themselves. The rest of a step
comes once a step whatever its iterations: the divergence diagnostic, the shift and
the time step, and after the explicit projection the closing geometry at r^{n+1} (the
implicit step ends on its last pass's geometry).

Table 3 (--compare): settings side by side, each from the same developed state,
alternating, medians: how one change was measured (docs/performance.md).

Table 4 (--versions): the same, for source trees instead of settings (e.g. a clean
checkout of the last commit beside the working tree): each tree's `sph` runs in a
process of its own (PYTHONPATH), from a state that the first tree's warm-up saved,
so two versions of the code are timed on one state and their results compared.

The phases are timed by wrapping the functions that do them (no change to the
solver), so the numbers add up to the measured wall-clock of the steps.
"""
import argparse
import importlib
import json
import os
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

try:
    from sph.cli import BLAS_THREADS
except ImportError:  # an older tree under --versions
    BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

for _name in BLAS_THREADS:  # as `sph run` does (sph/cli.py): before numpy is imported
    os.environ.setdefault(_name, "1")

import numba
import numpy as np

from sph.particles import scene_particles
from sph.scene import load_scene
from sph.stepping import State, Stepper

ROOT = Path(__file__).resolve().parents[1]
PHASES = {  # phase: the functions that do it ("module:owner.function"), looked up when timed
    "neighbours": ["sph.neighbours:VerletList.search", "sph.geometry:restrict"],  # (restrict: older trees)
    "operators": ["sph.geometry:build_operators", "sph.geometry:quadratic_gradient", "sph.geometry:_kernel_arrays"],
    "surface": ["sph.geometry:free_surface", "sph.geometry:dry_walls"],
    "assembly": ["sph.pressure:assemble"],
    "solve": ["sph.pressure:solve_system"],
}


def _owner(target):
    """(object holding the function, its name) of a PHASES target."""
    module, _, path = target.partition(":")
    owner = importlib.import_module(module)
    *parents, name = path.split(".")
    for part in parents:
        owner = getattr(owner, part)
    return owner, name


@contextmanager
def phase_timers(stepper=None):
    """Wrap the phase functions, and ``stepper``'s neighbour search (a Stepper holds its
    search as an attribute, bound when it is built); yields the dict of accumulated
    seconds."""
    seconds = dict.fromkeys(PHASES, 0.0)
    saved = []
    depth = [0]  # only the outermost timed call counts (solve_system does not call others)

    def wrap(name, f):
        def timed(*a, **kw):
            if depth[0]:
                return f(*a, **kw)
            depth[0] += 1
            t0 = time.perf_counter()
            try:
                return f(*a, **kw)
            finally:
                seconds[name] += time.perf_counter() - t0
                depth[0] -= 1
        return timed

    for name, targets in PHASES.items():
        for target in targets:
            module, attr = _owner(target)
            f = getattr(module, attr, None)
            if f is None:  # not in this tree (--versions of another)
                continue
            saved.append((module, attr, f))
            setattr(module, attr, wrap(name, f))
    if stepper is not None and "search" in vars(stepper):
        saved.append((stepper, "search", stepper.search))
        stepper.search = wrap("neighbours", stepper.search)
    try:
        yield seconds
    finally:
        for module, attr, f in saved:
            setattr(module, attr, f)


def advance(st, s, steps, loop=None):
    """``steps`` steps as `sph run` takes them: a failed step retried with a halved dt
    (sph.simulation.step_with_retries), shifted after the step, or the step's geometry
    carried into the next one where that does not move the particles.
    loop: a list to which each step's seconds in its implicit loop (geometries and
    passes, StepReport.seconds) are appended; where the step was given the step
    before's closing geometry (explicit scheme, no shift after it), that geometry's
    time too, since its first pass ran on it."""
    its, sim = 0, 0.0
    geom = None
    carried = 0.0
    try:  # a step retried with a smaller dt where `sph run` retries it
        from sph.simulation import blow_up_speed, step_with_retries
    except ImportError:  # (older trees, --versions)
        blow_up_speed = step_with_retries = None
    limit = None if blow_up_speed is None else blow_up_speed(st.scene)
    for _ in range(steps):
        dt = st.time_step(s)
        if step_with_retries is None:
            s, rep = st.step(s, dt, geom)
        else:
            s, rep, dt, _ = step_with_retries(st, s, dt, geom, limit, st.scene.numerics.min_dt)
        if loop is not None and "closing" in rep.seconds:  # (older trees do not split it)
            loop.append(rep.seconds["geometry"] + rep.seconds["pass"] + (carried if geom is not None else 0.0))
            carried = rep.seconds["closing"]
        if hasattr(st, "after_step"):
            s, geom = st.after_step(s, rep, dt)
        else:  # older trees (--versions)
            s = st.shift(s, rep.geometry, dt)
            geom = None if getattr(st, "shifts_after_step", getattr(st, "shifts", True)) else rep.geometry
        its += rep.iterations
        sim += dt
    return s, its, sim


def measure(scene, steps, warmup=100):
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    s = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n))
    s, _, _ = advance(st, s, max(warmup, 2))
    builds = st.preconditioner.get("builds", 0)
    loop = []
    with phase_timers(st) as seconds:
        t0 = time.perf_counter()
        s, its, sim = advance(st, s, steps, loop)
        wall = time.perf_counter() - t0
    builds = st.preconditioner.get("builds", 0) - builds
    per_it = {k: 1e3 * v / its for k, v in seconds.items()}
    per_it["rest"] = 1e3 * wall / its - sum(per_it.values())
    return {"fluid": int(st.fluid.sum()), "all": ps.n, "steps": steps, "iterations": its / steps,
            "ms_per_iteration": per_it, "us_per_particle_iteration": 1e6 * wall / its / ps.n,
            # the implicit loop alone (its geometries and passes: the iterations themselves);
            # the rest of a step is its divergence, the shift, the time step and (explicit
            # scheme) the closing geometry at r^{n+1}
            "loop_us_per_particle_iteration": 1e6 * sum(loop) / its / ps.n if loop else float("nan"),
            "wall_per_sim_s": wall / sim, "threads": st.threads, "t_start": s.time - sim,
            "builds_per_step": builds / steps}


SCHEMES = (  # Table 1's rows: (label, overrides on the scene's own settings)
    ("implicit (Anderson, C = 0.25)", []),
    ("implicit, the paper's relaxation", ["numerics.acceleration=none"]),
    ("implicit, C = 0.12", ["numerics.courant=0.12"]),
    ("explicit (C = 0.1)", ["numerics.scheme=explicit"]),
    ("explicit, C = 0.2", ["numerics.scheme=explicit", "numerics.courant=0.2"]),
)


def table(rows):
    head = ("| scheme | fluid N | from t [s] | steps | iterations/step | " + " | ".join(f"{k} [ms/it]" for k in
            (*PHASES, "rest")) + " | us per particle-iteration | of which the loop | wall-clock per simulated s | threads | "
            "factor builds/step |")
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for name, r in rows:
        ph = " | ".join(f"{r['ms_per_iteration'][k]:.2f}" for k in (*PHASES, "rest"))
        print(f"| {name} | {r['fluid']} | {r['t_start']:.3f} | {r['steps']} | {r['iterations']:.1f} | {ph} | "
              f"{r['us_per_particle_iteration']:.2f} | {r['loop_us_per_particle_iteration']:.2f} | "
              f"{r['wall_per_sim_s']:.0f} s | {r['threads']} | "
              f"{r['builds_per_step']:.2f} |", flush=True)


def scaling(sizes, sets, steps=5):
    """Still tank of about N particles, implicit, ``steps`` steps after 2 warm-up steps."""
    print("\n| N particles | iterations/step | " + " | ".join(f"{k} [us/p/it]" for k in (*PHASES, "rest"))
          + " | total [us/p/it] | of which the loop [us/p/it] | threads | factor builds/step |")
    print("|" + "---|" * (len(PHASES) + 7))
    for n in sizes:
        height = 0.5
        dx = height / 40
        length = max(n / 40, 4) * dx  # 40 rows of fluid
        scene = load_scene(ROOT / "cases" / "hydrostatic_tank.toml", overrides=[
            f"tank.length={length}", f"water=[{{x = [0.0, {length}], y = [0.0, {height}]}}]",
            f"numerics.dx={dx}", "probes=[]", f"numerics.threads={numba.config.NUMBA_NUM_THREADS}", *sets])
        r = measure(scene, steps, warmup=2)
        per_p = {k: 1e3 * v / r["all"] for k, v in r["ms_per_iteration"].items()}
        print(f"| {r['all']:.3g} | {r['iterations']:.1f} | " + " | ".join(f"{per_p[k]:.2f}" for k in (*PHASES, "rest"))
              + f" | {r['us_per_particle_iteration']:.2f} | {r['loop_us_per_particle_iteration']:.2f} | {r['threads']} | "
              f"{r['builds_per_step']:.2f} |", flush=True)


def compare(scene_path, sets, configs, steps, warmup, repeats):
    """Table 3 (--compare): settings side by side on one saved state. The scene (with
    --set) runs --warmup steps once; every configuration then starts from that state
    with a Stepper of its own, takes one untimed step and times --steps; the
    configurations alternate --repeats times and the median is printed, with the
    largest differences of the final state from the first configuration's."""
    scene = load_scene(scene_path, overrides=sets)
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    start, _, _ = advance(st, State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n)), warmup)
    times = {label: [] for label, _ in configs}
    final = {}
    for _ in range(repeats):
        for label, extra in configs:
            st = Stepper(load_scene(scene_path, overrides=[*sets, *extra]), ps)
            s, _, _ = advance(st, start, 1)
            t0 = time.perf_counter()
            s, its, _ = advance(st, s, steps)
            times[label].append((1e3 * (time.perf_counter() - t0) / steps, its / steps))
            final[label] = s
    ref = final[configs[0][0]]
    print(f"\n{ps.n} particles from t = {start.time:.3f} s; median of {repeats} alternating repeats of {steps} steps\n")
    print("| settings | ms per step | passes per step | max dp from the first row [rho g H] | max dr [dx] |")
    print("|---|---|---|---|---|")
    for label, _ in configs:
        ms = float(np.median([t for t, _ in times[label]]))
        dp = np.max(np.abs(final[label].pressure - ref.pressure)) / scene.pressure_scale
        dr = np.max(np.abs(final[label].positions - ref.positions)) / scene.numerics.dx
        print(f"| {label} | {ms:.1f} | {times[label][0][1]:.2f} | {dp:.1e} | {dr:.1e} |", flush=True)


def _child(tree, args):
    """Run this script with the `sph` of source tree ``tree``; its last line (JSON).
    Raises if the tree holds no sph/ or the child imported sph from elsewhere (an
    installed copy would otherwise be timed against itself)."""
    root = Path(tree).resolve()
    if not (root / "sph" / "__init__.py").is_file():
        raise ValueError(f"--versions: {tree} holds no sph/__init__.py (give the folder that contains sph/)")
    path = os.pathsep.join(x for x in (str(root), os.environ.get("PYTHONPATH", "")) if x)
    done = subprocess.run([sys.executable, __file__, *args], env={**os.environ, "PYTHONPATH": path},
                          capture_output=True, text=True)
    if done.returncode:
        raise RuntimeError(f"{tree}: {done.stderr.strip()[-2000:]}")
    out = json.loads(done.stdout.strip().splitlines()[-1])
    if Path(out["sph"]).resolve().parent != root / "sph":
        raise RuntimeError(f"--versions: the run for {tree} imported sph from {out['sph']}")
    return out


def _child_main(args):
    """One tree's part of --versions: ``warmup`` saves the state after --warmup steps;
    ``time`` starts from it, takes one untimed step, times --steps and saves the final state."""
    import sph

    scene = load_scene(args.scene, overrides=args.set)
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    if args.child == "warmup":
        s, _, _ = advance(st, State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n)), args.warmup)
        np.savez(args.state, positions=s.positions, velocity=s.velocity, pressure=s.pressure, time=s.time, step=s.step)
        print(json.dumps({"time": s.time, "particles": ps.n, "sph": sph.__file__}))
        return
    d = np.load(args.state)
    s = State(d["positions"], d["velocity"], d["pressure"], float(d["time"]), int(d["step"]))
    s, _, _ = advance(st, s, 1)
    t0 = time.perf_counter()
    s, its, _ = advance(st, s, args.steps)
    ms = 1e3 * (time.perf_counter() - t0) / args.steps
    np.savez(args.final, positions=s.positions, pressure=s.pressure)
    print(json.dumps({"ms": ms, "passes": its / args.steps, "sph": sph.__file__, "dx": scene.numerics.dx,
                      "pressure_scale": scene.pressure_scale}))


def versions(scene_path, sets, trees, steps, warmup, repeats):
    """Table 4 (--versions): the scene in each source tree, from one saved state,
    alternating --repeats times; medians, and the largest differences of each
    final state from the first tree's (0 where a change keeps results bit for bit)."""
    common = ["--scene", str(Path(scene_path).resolve()), *(f"--set={x}" for x in sets)]
    times = [[] for _ in trees]
    with tempfile.TemporaryDirectory() as tmp:
        state = str(Path(tmp) / "start.npz")
        start = _child(trees[0], ["--child", "warmup", *common, "--warmup", str(warmup), "--state", state])
        final = [str(Path(tmp) / f"final_{k}.npz") for k in range(len(trees))]
        info = [None] * len(trees)
        for repeat in range(repeats):
            order = range(len(trees)) if repeat % 2 == 0 else reversed(range(len(trees)))  # no tree always first
            for k in order:
                info[k] = _child(trees[k], ["--child", "time", *common, "--steps", str(steps), "--state", state,
                                            "--final", final[k]])
                times[k].append(info[k]["ms"])
        ref = np.load(final[0])
        print(f"\n{start['particles']} particles from t = {start['time']:.3f} s; median of {repeats} alternating "
              f"repeats of {steps} steps\n")
        print("| source tree | sph imported from | ms per step (range) | passes per step | max dp from the first row [rho g H] | "
              "max dr [dx] |")
        print("|---|---|---|---|---|---|")
        for k, tree in enumerate(trees):
            f, r, t = np.load(final[k]), info[k], times[k]
            dp = np.max(np.abs(f["pressure"] - ref["pressure"])) / r["pressure_scale"]
            dr = np.max(np.abs(f["positions"] - ref["positions"])) / r["dx"]
            print(f"| {tree} | {Path(r['sph']).parent} | {np.median(t):.1f} ({min(t):.1f}-{max(t):.1f}) | {r['passes']:.2f} | {dp:.1e} | "
                  f"{dr:.1e} |", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=str(ROOT / "cases" / "zhou_1999.toml"))
    ap.add_argument("--steps", type=int, default=None, help="timed steps (default 50; 5 with --scaling)")
    ap.add_argument("--warmup", type=int, default=100)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--scaling", default=None, help="comma-separated particle counts, e.g. 1e4,1e5,1e6")
    ap.add_argument("--compare", action="append", default=None, metavar='"LABEL: key=value ..."',
                    help="settings to time side by side on one saved state (repeatable)")
    ap.add_argument("--versions", nargs="+", default=None, metavar="TREE",
                    help="source trees (folders holding sph/) to time side by side on one saved state")
    ap.add_argument("--repeats", type=int, default=3, help="alternating repeats of --compare or --versions")
    ap.add_argument("--child", choices=("warmup", "time"), help=argparse.SUPPRESS)
    ap.add_argument("--state", help=argparse.SUPPRESS)
    ap.add_argument("--final", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.steps is not None and args.steps < 1:
        ap.error(f"--steps: must be at least 1, got {args.steps}")
    if args.child:
        _child_main(args)
        return
    import sph

    print(_machine_line(), flush=True)
    here = Path(sph.__file__).resolve().parent
    if here != ROOT / "sph" and not args.versions:  # e.g. a copied tree timing the installed sph
        print(f"note: timing the sph in {here}, not {ROOT / 'sph'} beside this script "
              f"(PYTHONPATH={ROOT} times that one)", file=sys.stderr)
    steps = 50 if args.steps is None else args.steps
    if args.versions:
        versions(args.scene, args.set, args.versions, steps, args.warmup, args.repeats)
    elif args.compare:
        configs = [(label.strip(), extra.split()) for label, _, extra in (c.partition(":") for c in args.compare)]
        compare(args.scene, args.set, configs, steps, args.warmup, args.repeats)
    elif args.scaling:
        scaling([int(float(x)) for x in args.scaling.split(",")], args.set, 5 if args.steps is None else args.steps)
    else:
        table([(scheme, measure(load_scene(args.scene, overrides=[*args.set, *extra]), steps, args.warmup))
               for scheme, extra in SCHEMES])
    print(_machine_line())


def _machine_line():
    """benchmarks/timing.py's reference timings, measured now (the machine's speed
    varies by the hour: tables compare through it)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from timing import machine_line

    return machine_line()


if __name__ == "__main__":
    main()
