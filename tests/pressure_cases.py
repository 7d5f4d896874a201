"""First pressure solves shared by the pressure tests and the docs script."""
import numpy as np

from sph.geometry import GeometryParams, build_geometry
from sph.particles import FLUID, build_particles
from sph.pressure import pressure_rhs, solve_pressure

RHO, G = 1000.0, 9.81


def first_step_rhs(ps, geom, dt=1e-3):
    """The pressure right-hand side of a first step from rest: u* = g dt at every fluid
    and wet wall particle."""
    u_star = np.where(geom.dry[:, None], 0.0, dt * np.array([0.0, -G]))
    return pressure_rhs(geom, ps.kind, ps.normals, u_star, np.zeros_like(u_star), RHO, dt, (0.0, -G))


def first_step(length, height, water, dx, h_over_dx=2.5, scheme="consistent", weight="paper",
               surface_distance=None, boundary_gradient="quadratic", preconditioner="lu", dt=1e-3):
    """Particles, geometry, pressure and solve info of a first step from rest:
    u* = g dt at every fluid and wet wall particle."""
    ps = build_particles(length, height, water, dx)
    params = GeometryParams(h=h_over_dx * dx, h_over_dx=h_over_dx, scheme=scheme, weight=weight,
                            boundary_gradient=boundary_gradient)
    geom = build_geometry(ps.positions, ps.kind, ps.volumes, ps.normals, params)
    rhs = first_step_rhs(ps, geom, dt)
    p, info = solve_pressure(geom, ps.kind, ps.normals, rhs, preconditioner=preconditioner,
                             surface_distance=None if surface_distance is None else surface_distance * dx)
    return ps, geom, p, info


def dam_break_error(H, L, n, reference, **kw):
    """Relative L2 error (scaled by rho g H) of the SPH first-step pressure at the
    fluid particles of a column H x L at the back wall of a tank 4 L long."""
    from fem_reference.compare import relative_errors

    ps, geom, p, info = first_step(4 * L, 2 * H, [((0.0, L), (0.0, H))], H / n, **kw)
    f = ps.kind == FLUID
    return relative_errors(p[f], reference.sample(ps.positions[f]), RHO * G * H), info
