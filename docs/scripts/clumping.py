"""Particle clumping in a run's frames, and the compression-source experiment (a
pressure source that pushes compressed fluid apart).

    python docs/scripts/clumping.py stats RUN_DIR [RUN_DIR ...] [--dx DX] [--times 1.0 1.5 2.0]
    python docs/scripts/clumping.py run OUT --alpha A [--dead D] [--smooth] [--walls]
                                        [--set key=value ...]

stats: for the frames nearest the given times (from the run's particles.pvd), the largest
neighbour count of a fluid particle (within h = 2.5 dx), how many have more than 30
(a lattice's interior particle has 20), and the closest pair in dx (--dx, default
0.0118 m).

run: the Zhou case (cases/zhou_1999.toml with the --set overrides) with a
compression source in the pressure equation, a prototype that is not part of the
solver: the right-hand side of every interior fluid row gets

    - alpha (rho / dt^2) max(kappa_i - dead, 0),   kappa_i = k_i / k_0 - 1,

k_i the kernel sum of particle i over its fluid neighbours and itself (--walls: all
neighbours), k_0 the median of the interior fluid's k at the first use (the first
step, before the flow has moved), --smooth: kappa
Shepard-averaged over the fluid neighbours first. The run's errors against Zhou et
al. are printed at the end (for runs that reach t = 1 s). With numerics.projections > 1
the source would be added to every projection's right-hand side: use 1.
"""
import argparse
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from numba import njit

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import sph.stepping as stepping  # noqa: E402
from sph.neighbours import find_neighbours  # noqa: E402
from sph.particles import FLUID, scene_particles  # noqa: E402
from sph.scene import load_scene  # noqa: E402
from sph.simulation import run  # noqa: E402
from sph.surface import kernel_moments, self_weight  # noqa: E402
from sph.validation import read_probes, scene_errors  # noqa: E402


def clumps(positions, fluid, dx, h_over_dx=2.5):
    nb = find_neighbours(positions, h_over_dx * dx)
    counts = nb.counts()[fluid]
    return int(counts.max()), int((counts > 30).sum()), float(nb.r.min() / dx)


def stats(args):
    import pyvista as pv

    for folder in args.runs:
        sets = ET.parse(Path(folder) / "particles.pvd").getroot().iter("DataSet")
        frames = sorted((float(d.get("timestep")), d.get("file")) for d in sets)
        times = np.array([t for t, _ in frames])
        out = []
        for t in args.times:
            k = int(np.argmin(np.abs(times - t)))
            if abs(times[k] - t) > 0.5 * (np.median(np.diff(times)) if len(times) > 1 else 0.0) + 1e-9:
                out.append(f"t = {t:g}: no frame")
                continue
            mesh = pv.read(Path(folder) / frames[k][1])
            fluid = np.asarray(mesh.point_data["kind"]) == FLUID
            top, many, closest = clumps(np.asarray(mesh.points)[:, :2], fluid, args.dx)
            out.append(f"t = {t:g}: max {top}, > 30: {many}, closest {closest:.3f} dx")
        print(folder, " | ".join(out))


@njit(cache=True)
def _shepard(offsets, indices, w, volumes, f, w0):
    n = offsets.shape[0] - 1
    out = np.zeros(n)
    for i in range(n):
        a, b = volumes[i] * w0 * f[i], volumes[i] * w0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            a += volumes[j] * w[k] * f[j]
            b += volumes[j] * w[k]
        out[i] = a / b if b > 0.0 else 0.0
    return out


def experiment(args):
    scene = load_scene(ROOT / "cases" / "zhou_1999.toml", overrides=args.set)
    ps = scene_particles(scene)
    volumes = ps.volumes if args.walls else ps.volumes * (ps.kind == FLUID)
    plain = stepping.pressure_rhs
    reference = {}

    def rhs(geom, kind, normals, u_star, u_wall, rho, dt, gravity):
        b = plain(geom, kind, normals, u_star, u_wall, rho, dt, gravity)
        w0 = self_weight(geom.nb.h, scene.numerics.kernel)
        k, _, _ = kernel_moments(geom.nb.offsets, geom.nb.indices, geom.w, geom.nb.e, volumes, w0)
        rows = (kind == FLUID) & ~geom.free_surface
        reference.setdefault("k0", float(np.median(k[rows])))
        kappa = k / reference["k0"] - 1.0
        if args.smooth:
            kappa = _shepard(geom.nb.offsets, geom.nb.indices, geom.w, volumes, kappa, w0)
        return np.where(rows, b - args.alpha * rho / dt**2 * np.maximum(kappa - args.dead, 0.0), b)

    stepping.pressure_rhs = rhs
    try:
        summary = run(scene, args.out, quiet=True)
    finally:
        stepping.pressure_rhs = plain
    print(summary["status"], summary["final_time"], f"{summary['wall_clock_s']:.0f} s", summary["message"])
    if summary["final_time"] >= 1.0:  # the errors need the impact (t = 0.7-0.9 s) and after
        errors = scene_errors(scene, read_probes(Path(args.out) / "probes.csv"))
        print({k: round(float(v), 3) for k, v in errors.items()})
    return summary


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("stats")
    s.add_argument("runs", nargs="+")
    s.add_argument("--dx", type=float, default=0.0118)
    s.add_argument("--times", type=float, nargs="+", default=[1.0, 1.5, 2.0])
    r = sub.add_parser("run")
    r.add_argument("out")
    r.add_argument("--alpha", type=float, required=True, help="compression source coefficient")
    r.add_argument("--dead", type=float, default=0.0)
    r.add_argument("--smooth", action="store_true")
    r.add_argument("--walls", action="store_true", help="wall particles in the kernel sum too")
    r.add_argument("--set", action="append", default=[])
    args = ap.parse_args(argv)
    return stats(args) if args.command == "stats" else experiment(args)


if __name__ == "__main__":
    main()
