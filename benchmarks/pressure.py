"""Assembly and solve time of the first pressure solve of a wide dam break.

    python benchmarks/pressure.py [--sizes 1e4 1e5] [--repeats 3]

Column of water 2 H wide and H high (N fluid particles) at the back wall of a
tank 4 H long; consistent operators, paper weight, h = 2.5 dx. Medians of
repeats; the geometry (neighbours, B1, B2, surface flags) is timed on its own.
"""
import argparse

import numpy as np
from timing import median_time

from sph.geometry import GeometryParams, build_geometry
from sph.particles import build_particles
from sph.pressure import PRECONDITIONERS, assemble, pressure_rhs, solve_system

RHO, G = 1000.0, 9.81


def case(n_fluid):
    ny = int(round(np.sqrt(n_fluid / 2)))
    H = 1.0
    dx = H / ny
    ps = build_particles(4 * H, 1.5 * H, [((0.0, 2 * H), (0.0, H))], dx)
    return ps, GeometryParams(h=2.5 * dx, h_over_dx=2.5)




def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=float, nargs="+", default=[1e4, 1e5])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--preconditioners", nargs="+", default=list(PRECONDITIONERS))
    args = ap.parse_args()
    case(1000)  # compile / load the numba cache outside the timings
    print("| fluid N | unknowns | geometry [s] | assembly [s] | preconditioner | setup [s] | solve [s] | preconditioner applications |")
    print("|---|---|---|---|---|---|---|---|")
    for size in args.sizes:
        ps, params = case(int(size))
        t_geom, geom = median_time(lambda: build_geometry(ps.positions, ps.kind, ps.volumes, ps.normals, params), args.repeats)
        dt = 1e-3
        u_star = np.where(geom.dry[:, None], 0.0, dt * np.array([0.0, -G]))
        rhs = pressure_rhs(geom, ps.kind, ps.normals, u_star, np.zeros_like(u_star), RHO, dt, (0.0, -G))
        t_asm, (A, b, _) = median_time(lambda: assemble(geom, ps.kind, ps.normals, rhs), args.repeats)
        for pre in args.preconditioners:
            if pre == "jacobi" and A.shape[0] > 20_000:
                print(f"| {ps.fluid.sum()} | {A.shape[0]} | | | jacobi | | | skipped above 20,000 unknowns |")
                continue
            infos = [solve_system(A, b, preconditioner=pre)[1] for _ in range(args.repeats)]
            setup = np.median([i.seconds_setup for i in infos])
            solve = np.median([i.seconds_solve for i in infos])
            print(f"| {ps.fluid.sum()} | {A.shape[0]} | {t_geom:.3f} | {t_asm:.3f} | {pre} | {setup:.3f} | "
                  f"{solve:.3f} | {infos[0].iterations} |", flush=True)


if __name__ == "__main__":
    main()
