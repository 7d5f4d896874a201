"""Command line: ``sph run``, ``sph fem``, ``sph sweep``, ``sph list``, ``sph demo``."""
import argparse
import os
import sys

# The solver's parallel loops are numba's (numerics.threads). Its dense linear algebra
# is tiny (Anderson mixing's N x 3 least squares), and there OpenBLAS's threads only
# spin: a 2-core machine showed 158% CPU for the same wall-clock as one thread
# (docs/performance.md). Set before numpy is imported; an explicit setting wins.
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _list(args):
    from .scene import bundled_cases

    cases = bundled_cases()
    width = max(len(name) for name in cases)
    for name, (path, description) in cases.items():
        print(f"{name:<{width}}  {description}")
    return 0


def _demo(args):
    from .demo import operator_demo

    operator_demo(args.out, n=args.n)
    return 0


def _fem(args):
    from .femcheck import compare_first_step, compare_steady, is_viscous_steady
    from .scene import load_scene

    from .simulation import RunDiverged

    scene = load_scene(args.scene, overrides=args.set)
    out = args.out or f"runs/{scene.name}/fem"
    try:
        report = (compare_steady if is_viscous_steady(scene) else compare_first_step)(scene, out)
    except RunDiverged as exc:
        print(f"sph fem: the SPH run diverged: {exc}", file=sys.stderr)
        return 1
    e = report["errors"]
    if report["problem"] == "poisson":
        print(f"{scene.name}: the first pressure solve against the finite-element solution of the same Poisson "
              f"problem on the same water region (P2, {report['mesh']['ndofs']} dofs), at the "
              f"{report['particles']['fluid']} fluid particles: RMS difference {e['l2']:.2e} rho g H, largest "
              f"{e['max']:.2e} rho g H (rho g H = {report['pressure_scale_Pa']:.4g} Pa). The bundled dam breaks read "
              f"an RMS of 4e-4 to 7e-4 rho g H at 80-40 particles across the column, the largest at the corners "
              f"where the free surface meets a wall (docs/pressure.md)")
        print(f"wrote {out}/fem.vtu, {out}/sph_first_step.vtu, {out}/fem_comparison.json")
    else:
        print(f"{scene.name}: SPH at t = {report['sph_time']:.4g} s ({'steady' if report['steady'] else 'not steady'})"
              f" against the finite-element {report['problem']} solution (Taylor-Hood, Re = {report['reynolds']:.3g}): "
              f"RMS velocity difference {e['velocity_l2']:.2e} U, RMS pressure difference {e['pressure_l2']:.2e} "
              f"rho nu U/L away from the lid corners (docs/cavity.md gives the cavity's at each resolution)")
        print(f"wrote {out}/fem.vtu, {out}/sph_steady.vtu, {out}/fem_comparison.json")
    return 0


def _run(args):
    from .api import load_scene, run

    scene = load_scene(args.scene, overrides=args.set)
    out = args.out or f"runs/{scene.name}"
    result = run(scene, out, progress=not args.quiet, resume=args.resume, max_steps=args.steps).summary
    status = result["status"]
    line = (f"{scene.name}: {status} at t = {result['final_time']:.6g} s after {result['steps']} steps, "
            f"{result['iterations_mean']:.1f} iterations per step, {result['wall_clock_s']:.1f} s; outputs in {out}")
    if status in ("completed", "stopped"):
        if not args.quiet:
            print(line)
        return 0
    print(f"sph run: {result['message']}", file=sys.stderr)
    return 130 if status == "interrupted" else 1


def _plot(args):
    from .plot import plot_run

    for path in plot_run(args.run_dir, args.out):
        print(f"wrote {path}")
    return 0


def _sweep(args):
    from .sweep import sweep

    sweep(args.scene, args.grid, args.out, workers=args.workers, scheduler=args.scheduler)
    return 0


def _scene_command(sub, name, help, default_out, func):
    cmd = sub.add_parser(name, help=help)
    cmd.add_argument("scene", help="scene file (TOML) or the name of a bundled case (sph list)")
    cmd.add_argument("--out", default=None, help=f"output folder (default {default_out})")
    cmd.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override a scene key, value read as TOML (repeatable)")
    cmd.set_defaults(func=func)
    return cmd


def build_parser():
    parser = argparse.ArgumentParser(prog="sph", description="Consistent implicit ISPH (2-D)")
    sub = parser.add_subparsers(dest="command", required=True)
    listing = sub.add_parser("list", help="the bundled cases, with what each reproduces")
    listing.set_defaults(func=_list)
    plot = sub.add_parser("plot", help="PNG plots of a run's probes against time (over its data, where compared)")
    plot.add_argument("run_dir", help="a run folder (sph run's --out)")
    plot.add_argument("--out", default=None, help="folder of the PNG files (default RUN_DIR/plots)")
    plot.set_defaults(func=_plot)
    demo = sub.add_parser("demo", help="consistent vs standard Laplacian on a particle block, to VTU")
    demo.add_argument("--out", default="runs/demo", help="output folder (default runs/demo)")
    demo.add_argument("--n", type=int, default=60, help="particles per side (default 60)")
    demo.set_defaults(func=_demo)
    _scene_command(sub, "fem", "SPH against the FEM reference: first pressure solve, or the steady "
                   "flow of a closed tank", "runs/<name>/fem", _fem)
    run = _scene_command(sub, "run", "run a scene: frames (PVD/VTU), probes.csv, summary.json",
                         "runs/<name>", _run)
    run.add_argument("--steps", type=int, default=None, help="stop after N time steps")
    run.add_argument("--resume", action="store_true", help="continue from the last checkpoint in --out")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.set_defaults(func=_run)
    sweep = sub.add_parser("sweep", help="run a scene over a grid of overrides on Dask workers: "
                           "sweep.csv (cost, status, errors) and pareto.png")
    sweep.add_argument("scene", help="scene file (TOML) or the name of a bundled case (sph list)")
    sweep.add_argument("--grid", action="append", required=True, metavar="SECTION.KEY=V1,V2,...",
                       help="a key and its values, read as --set reads them (repeatable: the "
                            "sweep runs every combination)")
    sweep.add_argument("--workers", type=int, default=None,
                       help="worker processes of the local Dask cluster (default one per core; "
                            "not used with --scheduler)")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="an existing Dask scheduler (e.g. tcp://host:8786) instead of a local cluster")
    sweep.add_argument("--out", required=True, help="sweep folder: one run folder per combination, "
                       "sweep.csv, pareto.png; an existing one is resumed")
    sweep.set_defaults(func=_sweep)
    return parser


def main(argv=None):
    from .scene import SceneError

    args = build_parser().parse_args(argv)
    if args.command in ("run", "sweep") and "numpy" not in sys.modules:
        for name in BLAS_THREADS:
            os.environ.setdefault(name, "1")
    try:
        return args.func(args)
    except (SceneError, FileNotFoundError, ValueError) as e:  # bad input: one line, status 2
        print(f"sph {args.command}: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
