"""Against PySPH: the square Martin & Moyce dam break in PySPH's incompressible
schemes and in ours, same column, particle count and physical time.

    pip install pysph        # optional benchmark dependency (not in pyproject); 1.0b2 tested
    python benchmarks/pysph_dambreak.py [--quick] [--per-column N] [--out runs/pysph_dambreak]
                                        [--pysph sisph,iisph] [--ours implicit,explicit,relaxation]
                                        [--repeats R] [--fresh-compile]

Geometry (both codes): a square column a = 0.057 m (a x a) at the left wall of a
tank 0.306 m long (cases/martin_moyce_square.toml), fluid particles at the centres
of a dx = a/N grid (N = 30, 900 fluid particles; --quick: N = 20, 400), run to
t = 0.23 s (t sqrt(g/a) = 3.02). Our runs are that scene at the solver's defaults
(one thread) but for the scheme: "implicit" (Anderson mixing, C = 0.12), "explicit"
(C = 0.05) and "relaxation" (the implicit loop with the paper's constant
relaxation); --set adds overrides.
PySPH's runs are built here with its API (its dam-break example, dam_break_2d.py,
is a 1 x 2 column in a 4 x 4 tank and its --dx option leaves the particles' h and m
at the default dx): four layers of boundary particles on the dx lattice outside the
walls (their kernel's support is 3h = 3.9 dx), quintic spline, h = 1.3 dx,
nu = 0, and the example's scheme parameters:
- sisph: SISPHScheme(alpha=0.05, c0 = 10 vref, pref = rho c0^2, hg_correction,
  gtvf, symmetric), dt = 0.125 h / vref with vref = sqrt(2 g a), fixed (the example
  computes this dt but then rebuilds its solver without it, running at the
  default 1e-3 s);
- iisph: IISPHScheme, the same fixed dt (the example's dt = 1.25 h / c0 is the
  same number; with the example's adaptive time step its first step here was the
  whole run, dt = tf, for tf = 0.01, 0.05 and 0.3 s), fluid moved dx/4 off the
  back wall as in the example.

Wall-clock is the time-stepping loop only, on one core: numba, OpenMP and BLAS
threads are set to 1 below, and PySPH runs without OpenMP. PySPH generates and
compiles Cython on the first use of a set of equations; each PySPH scheme is first
run for 3 steps in a separate process (which compiles, or loads PySPH's cache in
~/.pysph; with --fresh-compile it compiles from scratch in an empty temporary
HOME, and its setup time is reported as the one-off cost), then timed in further
processes; our scheme gets a 2-step warm-up run (numba cache) in this process
before its timed runs. With --repeats R each scheme is timed R times and the
fastest is reported (the runs are deterministic; only the timing varies on a
shared machine). PySPH's wall-clock is Application.solve() (time stepping and
output files), ours the run loop (time stepping, probes and frames).

The front is max x of the fluid particles (PySPH: from its output files, every
~2 ms of simulated time; ours: the "front" probe, every step), scaled as Martin & Moyce's
Z = (x + dx/2)/a against T = t sqrt(g/a) (sph.validation), and compared with the
square-column data at the experimental points up to T = 3.

Outputs under --out (default runs/pysph_dambreak/): one folder per run and
results.json; the markdown table goes to stdout.
"""
import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core for every code (set before numpy / numba load)

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

A = 0.057  # m, column width and height
TANK_LENGTH = 0.306  # m
TANK_HEIGHT = 0.114  # m
G = 9.81
RHO = 1000.0
END_TIME = 0.23  # s: t sqrt(g/a) = 3.02
UPTO = 3.0  # compare the front at the experimental points with T <= 3
HDX = 1.3  # PySPH: h = 1.3 dx (its example's value)
LAYERS = 4  # PySPH boundary layers: 4 dx >= 3h, the quintic spline's support
OUTPUT_EVERY = 0.002  # s of simulated time between PySPH output files
VREF = float(np.sqrt(2 * G * A))
# c_a = 0.2, the setting of docs/validation.md under which both of our schemes reach
# T = 3 at a/20 and a/30; the case file's c_a = 0.05 (commit a498753) diverged before
# T = 3 at a/30 when this benchmark was written (implicit at t = 0.208 s, explicit at
# 0.154 s). --set physics.artificial_viscosity=... overrides it.
OUR_DEFAULTS = ()
# our schemes (--ours), each at the solver's defaults but for the scheme: the implicit
# loop (Anderson mixing, C = 0.12), the explicit projection (C = 0.05), and the
# implicit loop with the paper's constant relaxation
OUR_SCHEMES = {
    "implicit": ("numerics.scheme=implicit",),
    "explicit": ("numerics.scheme=explicit",),
    "relaxation": ("numerics.scheme=implicit", 'numerics.acceleration="none"'),
}


# --------------------------------------------------------------------------- #
# PySPH side (runs in a child process: python pysph_dambreak.py pysph-worker ...)
# --------------------------------------------------------------------------- #

def pysph_dt(dx):
    return 0.125 * HDX * dx / VREF


def lattice_walls(dx, length, height, layers):
    """Boundary particles: ``layers`` rows of the dx lattice outside the left, bottom
    and right walls of [0, L] x [0, height] (L = length rounded to whole cells),
    corners filled; the wall lines lie half a spacing outside the fluid lattice."""
    nx = int(round(length / dx))
    ny = int(round(height / dx))
    i = np.arange(-layers, nx + layers)
    j = np.arange(-layers, ny)
    X, Y = np.meshgrid((i + 0.5) * dx, (j + 0.5) * dx)
    solid = (X < 0) | (X > nx * dx) | (Y < 0)
    return X[solid], Y[solid]


def pysph_worker(argv):
    ap = argparse.ArgumentParser()
    ap.add_argument("--scheme", required=True, choices=("sisph", "iisph"))
    ap.add_argument("--n", type=int, required=True)
    ap.add_argument("--tf", type=float, required=True)
    ap.add_argument("--max-steps", type=int, default=None)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)

    from pysph.base.kernels import QuinticSpline
    from pysph.base.utils import get_particle_array
    from pysph.solver.application import Application

    dx = A / args.n
    h = HDX * dx
    dt = pysph_dt(dx)
    c0 = 10.0 * VREF

    class SquareDamBreak(Application):
        def create_scheme(self):
            if args.scheme == "sisph":
                from pysph.sph.isph.sisph import SISPHScheme
                return SISPHScheme(fluids=["fluid"], solids=["boundary"], dim=2, nu=0.0, c0=c0, rho0=RHO,
                                   alpha=0.05, gy=-G, pref=RHO * c0**2, internal_flow=False,
                                   hg_correction=True, gtvf=True, symmetric=True)
            from pysph.sph.iisph import IISPHScheme
            return IISPHScheme(fluids=["fluid"], solids=["boundary"], dim=2, nu=0.0, rho0=RHO, gy=-G)

        def configure_scheme(self):
            self.scheme.configure_solver(kernel=QuinticSpline(dim=2), dt=dt, tf=args.tf,
                                         adaptive_timestep=False,
                                         pfreq=max(int(round(OUTPUT_EVERY / dt)), 1))

        def create_particles(self):
            g = (np.arange(args.n) + 0.5) * dx
            xf, yf = (c.ravel() for c in np.meshgrid(g, g))
            if args.scheme == "iisph":
                xf = xf + dx / 4  # as PySPH's example: keeps the fluid from being pushed off the wall
            xb, yb = lattice_walls(dx, TANK_LENGTH, TANK_HEIGHT, LAYERS)
            fluid = get_particle_array(name="fluid", x=xf, y=yf, h=h, m=RHO * dx * dx, rho=RHO)
            boundary = get_particle_array(name="boundary", x=xb, y=yb, h=h, m=RHO * dx * dx, rho=RHO)
            self.scheme.setup_properties([fluid, boundary])
            return [fluid, boundary]

        def post_step(self, solver):
            if args.scheme == "sisph":  # Jacobi sweeps of this step's pressure solve
                iterations.append(float(self.particles[0].iters[0]))

    iterations = []
    out = Path(args.out)
    app = SquareDamBreak(fname="dambreak", output_dir=str(out))
    pysph_args = ["-d", str(out), "--no-openmp", "--quiet"]
    if args.max_steps:
        pysph_args += ["--max-steps", str(args.max_steps)]
    t0 = time.perf_counter()
    app.setup(pysph_args)
    t1 = time.perf_counter()
    app.solve()
    t2 = time.perf_counter()
    s = app.solver
    result = {"setup_s": t1 - t0, "solve_s": t2 - t1, "steps": int(s.count), "time": float(s.t), "dt": dt,
              "fluid": int(app.particles[0].get_number_of_particles()),
              "boundary": int(app.particles[1].get_number_of_particles()),
              "iterations_mean": float(np.mean(iterations)) if iterations else None}
    (out / "timing.json").write_text(json.dumps(result, indent=1))


def pysph_front(out):
    from pysph.solver.utils import get_files, iter_output

    t, x = [], []
    for solver_data, fluid in iter_output(get_files(str(out), "dambreak"), "fluid"):
        t.append(float(solver_data["t"]))
        x.append(float(fluid.get("x").max()))
    return np.array(t), np.array(x)


def run_pysph(scheme, n, out, log, repeats=1, fresh_compile=False):
    """A warm-up process of 3 steps (compiles PySPH's generated code, or loads it from
    ~/.pysph; with ``fresh_compile`` in an empty temporary HOME, so that its setup
    time is the full compilation), then ``repeats`` timed processes (their setup
    loads the compiled module). Returns a result dict; wall-clock is the fastest
    timed run's time stepping."""
    me = [sys.executable, str(Path(__file__).resolve()), "pysph-worker", "--scheme", scheme, "--n", str(n)]
    runs = []
    for k in range(1 + repeats):
        label = "warmup" if k == 0 else "timed"
        extra = ["--tf", str(END_TIME)] + (["--max-steps", "3"] if k == 0 else [])
        d = out / f"pysph_{scheme}_{label}"
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir(parents=True)
        env = dict(os.environ)
        home = None
        if k == 0 and fresh_compile:
            home = tempfile.mkdtemp(prefix="pysph_home_")
            env["HOME"] = home
        t0 = time.perf_counter()
        p = subprocess.run([*me, *extra, "--out", str(d)], capture_output=True, text=True, env=env)
        elapsed = time.perf_counter() - t0
        if home:
            shutil.rmtree(home, ignore_errors=True)
        (d / "stdout.txt").write_text(p.stdout)
        (d / "stderr.txt").write_text(p.stderr)
        if p.returncode != 0 or not (d / "timing.json").exists():
            tail = [l for l in p.stderr.strip().splitlines() if l.strip()][-3:]
            return {"failed": f"{label} run exit {p.returncode}: " + " | ".join(tail)}
        runs.append({**json.loads((d / "timing.json").read_text()), "process_s": elapsed})
        print(f"  pysph {scheme} {label}: setup {runs[-1]['setup_s']:.1f} s, solve {runs[-1]['solve_s']:.1f} s",
              file=log, flush=True)
    r = runs[-1]
    t, x = pysph_front(out / f"pysph_{scheme}_timed")
    return {"code": "PySPH", "scheme": scheme, "fluid": r["fluid"], "wall": r["boundary"], "steps": r["steps"],
            "sim_time": r["time"], "wall_clock_s": min(q["solve_s"] for q in runs[1:]),
            "wall_clock_all_s": [q["solve_s"] for q in runs[1:]], "iterations_mean": r["iterations_mean"],
            "compile_setup_s": runs[0]["setup_s"], "fresh_compile": fresh_compile,
            "cached_setup_s": r["setup_s"], "dt": r["dt"], "t": t, "front": x}


# --------------------------------------------------------------------------- #
# Our side
# --------------------------------------------------------------------------- #

def our_scene(scheme, n, overrides=()):
    from sph.scene import load_scene

    if scheme not in OUR_SCHEMES:
        raise SystemExit(f"--ours: {scheme!r} is not one of {', '.join(map(repr, OUR_SCHEMES))}")
    return load_scene(ROOT / "cases" / "martin_moyce_square.toml",
                      overrides=[f"numerics.dx={A / n!r}", f"numerics.end_time={END_TIME}", "numerics.threads=1",
                                 *OUR_SCHEMES[scheme], *OUR_DEFAULTS, *overrides])


def run_ours(scheme, n, out, log, repeats=1, overrides=()):
    from sph.simulation import run

    scene = our_scene(scheme, n, overrides)
    d = out / f"ours_{scheme}"
    shutil.rmtree(out / f"ours_{scheme}_warmup", ignore_errors=True)
    run(scene, out / f"ours_{scheme}_warmup", max_steps=2, quiet=True)  # load numba's cache
    walls = []
    for _ in range(repeats):
        shutil.rmtree(d, ignore_errors=True)
        s = run(scene, d, quiet=True)
        if s["status"] != "completed":
            return {"failed": s["message"] or s["status"]}
        walls.append(s["wall_clock_s"])
        print(f"  ours {scheme}: {s['wall_clock_s']:.1f} s", file=log, flush=True)
    probes = np.genfromtxt(d / "probes.csv", delimiter=",", names=True)
    return {"code": "ours", "scheme": scheme, "fluid": s["fluid_particles"], "wall": s["wall_particles"],
            "steps": s["steps"], "sim_time": s["final_time"], "wall_clock_s": min(walls), "wall_clock_all_s": walls,
            "iterations_mean": s["iterations_mean"], "dt": s["final_time"] / s["steps"],
            "t": np.r_[0.0, probes["time"]], "front": np.r_[A - 0.5 * A / n, probes["front"]]}


# --------------------------------------------------------------------------- #

def front_error(r, n):
    from sph.validation import compare, martin_moyce, martin_moyce_model

    dx = A / n
    model = martin_moyce_model(r["t"], r["front"], np.zeros_like(r["t"]), A, 1.0, dx)["front"]
    te, ze = martin_moyce("square")["front"]
    last = np.nonzero(te <= UPTO + 1e-12)[0][-1]  # the last experimental point compared
    return {**compare(model, (te, ze), upto=UPTO), "T_last": float(te[last]), "Z_last_experiment": float(ze[last]),
            "Z_last": float(np.interp(te[last], *model))}


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "pysph-worker":
        return pysph_worker(sys.argv[2:])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a/20 (400 fluid particles) instead of a/30 (900)")
    ap.add_argument("--per-column", type=int, default=None, help="particles per column side (overrides --quick)")
    ap.add_argument("--out", default=str(ROOT / "runs" / "pysph_dambreak"))
    ap.add_argument("--pysph", default="sisph,iisph", help="PySPH schemes, comma-separated ('' for none)")
    ap.add_argument("--ours", default="implicit,explicit,relaxation",
                    help=f"our schemes, comma-separated ('' for none): {', '.join(OUR_SCHEMES)}")
    ap.add_argument("--set", action="append", default=[], help="override of our scenes (section.key=value)")
    ap.add_argument("--repeats", type=int, default=1, help="timed runs per scheme; the fastest is reported")
    ap.add_argument("--fresh-compile", action="store_true",
                    help="compile PySPH's code in an empty temporary HOME in the warm-up, to time the compilation")
    args = ap.parse_args()
    n = args.per_column or (20 if args.quick else 30)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log = sys.stderr
    try:
        import pysph
        version = pysph.__version__
    except ImportError as e:
        version = None
        print(f"PySPH not importable ({e}); running ours only", file=log)

    results = []
    for scheme in filter(None, args.pysph.split(",")):
        if version is None:
            results.append({"code": "PySPH", "scheme": scheme, "failed": "pysph not importable"})
            continue
        results.append({"code": "PySPH", "scheme": scheme,
                        **run_pysph(scheme, n, out, log, args.repeats, args.fresh_compile)})
    for scheme in filter(None, args.ours.split(",")):
        results.append({"code": "ours", "scheme": scheme, **run_ours(scheme, n, out, log, args.repeats, args.set)})
    load = os.getloadavg()

    print(f"\nSquare dam break a = {A} m, dx = a/{n}, t = 0 to {END_TIME} s (T = t sqrt(g/a) = "
          f"{END_TIME * np.sqrt(G / A):.2f}); {date.today()}, PySPH {version}, one thread each\n")
    print("| code / scheme | fluid particles | wall particles | steps | mean dt [ms] | wall-clock [s] | "
          "wall-clock per simulated s [s] | front RMS error [Z] | front max error [Z] | front max relative error | "
          "front Z at the last point |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    saved = []
    for r in results:
        name = f"{r['code']} {r['scheme']}"
        if "failed" in r:
            print(f"| {name} | failed: {r['failed']} | | | | | | | | | |")
            saved.append(r)
            continue
        e = front_error(r, n)
        r["front_error"] = e
        print(f"| {name} | {r['fluid']} | {r['wall']} | {r['steps']} | {1e3 * r['sim_time'] / r['steps']:.3f} | "
              f"{r['wall_clock_s']:.1f} | {r['wall_clock_s'] / r['sim_time']:.0f} | {e['rms']:.3f} | {e['max']:.3f} | "
              f"{100 * e['max_relative']:.1f}% ({e['n']} points) | {e['Z_last']:.2f} at T = {e['T_last']:.2f} "
              f"(exp. {e['Z_last_experiment']:.2f}) |")
        saved.append({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in r.items()})
    ok = [r for r in results if "failed" not in r]
    notes = [f"PySPH {r['scheme']}: warm-up setup {r['compile_setup_s']:.1f} s "
             f"({'code generation and Cython compilation from scratch' if r['fresh_compile'] else 'compiled module, or its cache'})"
             f", timed setup {r['cached_setup_s']:.1f} s" for r in ok if r["code"] == "PySPH"]
    notes += [f"{r['code']} {r['scheme']}: {r['iterations_mean']:.1f} "
              + ("Jacobi sweeps of the pressure equation" if r["code"] == "PySPH" else
                 "passes (pressure solve and correction)") + " per step"
              for r in ok if r.get("iterations_mean") is not None]
    notes += [f"{r['code']} {r['scheme']}: timed runs " + ", ".join(f"{w:.1f}" for w in r["wall_clock_all_s"]) + " s"
              for r in ok if len(r["wall_clock_all_s"]) > 1]
    notes.append(f"load average (1, 5, 15 min) at the end: {load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f} on "
                 f"{os.cpu_count()} cores")
    print("\n" + "\n".join(f"- {s}" for s in notes))
    (out / "results.json").write_text(json.dumps({"n": n, "end_time": END_TIME, "pysph": version,
                                                   "date": str(date.today()), "load_average": load,
                                                   "runs": saved}, indent=1))


if __name__ == "__main__":
    main()
