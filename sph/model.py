"""The model a scene runs: one unit for each momentum term, pressure condition and
stabiliser, built once from the scene by :func:`build_model`.

A unit names the particle kinds it couples, as ``target <- sources``: the viscous
term of a free-surface scene is ``fluid, wall <- fluid`` (a wall neighbour adds
nothing, so no term acts as a bed friction), that of a closed cavity
``fluid, wall <- fluid, wall`` (no-slip walls). A term the scene does not ask for
is not in the list: gravity is absent without gravity, the viscous term without
viscosity, SPS without turbulence = "sps". ``sph run`` prints the list before the
first step and summary.json records it under "model".

The momentum terms of the predictor (:class:`Stepper._pass <sph.stepping.Stepper>`):

    u* = u^n + dt sum(explicit accelerations)     Gravity, Viscosity, SPS
    u* = implicit terms(u*)                        ImplicitViscosity (backward Euler)
"""
from dataclasses import dataclass

import numpy as np

from .physics import (
    effective_viscosity,
    implicit_viscous_predictor,
    pair_viscosity,
    sps_acceleration,
    viscous_acceleration,
    viscous_laplacian_coefficients,
)
from .shifting import free_slip_wall_velocity


@dataclass(frozen=True)
class Unit:
    """What a unit is, for the printed list: its role, name, couplings and settings."""
    role: str  # "momentum" | "pressure" | "wall" | "stabiliser"
    name: str
    couples: str  # "targets <- sources"
    detail: str

    def line(self):
        return f"{self.role:<10} {self.name:<20} {self.couples:<27} {self.detail}"

    def as_dict(self):
        return {"role": self.role, "name": self.name, "couples": self.couples, "detail": self.detail}


@dataclass(frozen=True)
class Pass:
    """What a momentum term reads in one pass of the implicit loop."""
    geom: object  # the geometry at r^k
    u_k: np.ndarray  # the velocity iterate
    p_k: np.ndarray  # the pressure iterate (None before the first solve)
    dt: float
    r_k: np.ndarray = None  # the positions of the geometry
    time: float = 0.0  # when the body forces act (the step's middle)


class Gravity:
    """g on every fluid and wall particle (the walls' predictor enters their rows)."""

    def __init__(self, g):
        self.g = np.asarray(g, dtype=float)
        self.unit = Unit("momentum", "gravity", "fluid, wall", f"g = ({self.g[0]:g}, {self.g[1]:g}) m/s^2")

    def acceleration(self, ps):
        return np.broadcast_to(self.g, ps.u_k.shape)


class TankFrame:
    """Gravity and the apparent accelerations of a moving tank's frame, on every fluid
    and wall particle (sph.motion.frame_acceleration): R(-theta)(g - d'') - alpha k x r
    + omega^2 r - 2 omega k x u, at the step's middle."""

    def __init__(self, g, motion, tank, end_time):
        from .motion import extremes
        self.g = np.asarray(g, dtype=float)
        self.motion = motion
        corners = np.array([[0.0, 0.0], [tank.length, 0.0], [tank.length, tank.height], [0.0, tank.height]])
        speed, accel = extremes(motion, corners, end_time)
        self.unit = Unit("momentum", "tank frame", "fluid, wall",
                         f"g = ({self.g[0]:g}, {self.g[1]:g}) m/s^2 in the frame of the tank's {motion.type} motion "
                         f"(its corners' largest speed {speed:.3g} m/s, acceleration {accel:.3g} m/s^2)")

    def acceleration(self, ps):
        from .motion import frame_acceleration, kinematics
        return frame_acceleration(kinematics(self.motion, ps.time), self.g, ps.r_k, ps.u_k)


class Viscosity:
    """nu_eff,i L_i(u) with nu_eff = nu0 + c_a dx |u_i| (physical plus artificial), the
    artificial part between fluid particles only.

    The Laplacian's coefficients (sph.physics.viscous_laplacian_coefficients) see the
    fluid only for free-slip walls, every neighbour for no-slip walls. ``implicit``:
    the term is taken at u* by :class:`ImplicitViscosity`, which carries this unit."""

    def __init__(self, nu0, c_a, dx, volumes, sources, walls, fluid, implicit=False):
        self.nu0, self.c_a, self.dx, self.volumes, self.sources = nu0, c_a, dx, volumes, sources
        self.fluid = fluid
        self.wall_rows = ~fluid
        self.implicit = implicit
        self._last = (None, None)  # (geometry, coefficients): a pass asks for them more than once
        src = "fluid" if sources is not None else "fluid, wall"
        art = f" + {c_a:g} dx |u|" if c_a > 0 else ""
        self.unit = Unit("momentum", "viscosity" + (" (implicit)" if implicit else ""), f"fluid, wall <- {src}",
                         f"nu = {nu0:g} m^2/s{art}; {walls} walls")

    def coefficients(self, geom):
        if self._last[0] is not geom:
            self._last = (geom, viscous_laplacian_coefficients(geom, self.volumes, self.sources, self.wall_rows))
        return self._last[1]

    def nu(self, u):
        return effective_viscosity(u, self.nu0, self.c_a, self.dx)

    def terms(self, geom, u):
        """(coefficients, nu): the viscous term is nu_i sum_j coefficients_ij (u_j - u_i),
        with the artificial viscosity between fluid particles only (a wall particle's
        own row, and a no-slip wall's pairs, take nu0)."""
        psi = self.coefficients(geom)
        if self.c_a == 0.0:
            return psi, np.full(len(u), self.nu0)
        nu = np.where(self.fluid, self.nu(u), self.nu0)
        if self.sources is not None:  # free-slip: the walls are not in the sums
            return psi, nu
        return pair_viscosity(geom, psi, nu, self.nu0, self.fluid), np.ones(len(u))

    def acceleration(self, ps):
        coefficients, nu = self.terms(ps.geom, ps.u_k)
        return viscous_acceleration(ps.geom, coefficients, ps.u_k, nu)

    def largest_nu(self, u):
        return float(np.max(self.nu(u), initial=0.0))


class SPS:
    """(1/rho) div tau of the SPS turbulence model (Lo & Shao 2002). ``free_slip``:
    (fluid mask, wall normals, wall velocity) of a free-slip scene, whose walls carry
    the fluid's tangential velocity in the velocity gradient
    (sph.shifting.free_slip_wall_velocity), so a frictionless wall makes no shear;
    None: no-slip walls, whose own velocity enters it."""

    def __init__(self, dx, c_s, c_v, free_slip=None):
        self.dx, self.c_s, self.c_v = dx, c_s, c_v
        self.free_slip = free_slip
        walls = "free-slip walls carry the fluid's tangential u" if free_slip is not None else "no-slip walls"
        self.unit = Unit("momentum", "sps turbulence", "fluid, wall <- fluid, wall",
                         f"C_s = {c_s:g}, C_v = {c_v:g}; {walls}")

    def acceleration(self, ps):
        u = ps.u_k
        if self.free_slip is not None:
            u = free_slip_wall_velocity(ps.geom, u, *self.free_slip)
        return sps_acceleration(ps.geom, u, self.dx, self.c_s, self.c_v)


class ImplicitViscosity:
    """Backward-Euler viscous predictor: u*_i - dt nu_eff,i L_i(u*) = u_explicit_i at
    fluid particles, the walls keeping their velocity. ``pressure_force``: the same
    for w = u* - (dt/rho) G(p^k), the velocity after the last pressure force, so that
    a steady state satisfies nu L(u) = G(p)/rho - g whatever dt."""

    def __init__(self, viscosity, fluid, rho, pressure_force):
        self.viscosity, self.fluid, self.rho = viscosity, fluid, rho
        self.pressure_force = pressure_force
        self.unit = viscosity.unit

    def predict(self, ps, u_star, u_wall):
        """u* from the explicit u* (``u_star``); the walls keep ``u_wall``."""
        geom, dt = ps.geom, ps.dt
        psi, nu = self.viscosity.terms(geom, ps.u_k)
        dt_nu = dt * nu
        known = u_wall.copy()
        if self.pressure_force and ps.p_k is not None:
            force = geom.pressure_force(ps.p_k)
            force[~np.isfinite(force) | ~self.fluid[:, None]] = 0.0
            force *= dt / self.rho
            return implicit_viscous_predictor(geom, psi, dt_nu, self.fluid, u_star - force, known) + force
        return implicit_viscous_predictor(geom, psi, dt_nu, self.fluid, u_star, known)


def _wall_rows(scene):
    if scene.numerics.wall_condition == "momentum":
        return "n.G(p) = rho n.(g + viscous terms)"
    return "n.G(p) = rho g.n"


def describe(scene, terms):
    """The Units of a scene's model: its momentum terms (explicit and implicit), then
    the pressure, wall and stabiliser units the stepper applies (sph.stepping)."""
    n, ph, s = scene.numerics, scene.physics, scene.surface
    units = [t.unit for t in terms]
    if n.scheme == "implicit":
        loop = ("Anderson mixing of r, u" if n.acceleration == "anderson"
                else f"relaxation p {n.relaxation.pressure:g}, u {n.relaxation.velocity:g}, r {n.relaxation.position:g}")
        units.append(Unit("pressure", "implicit projection", "fluid, wall <- fluid, wall",
                          f"D(u) = 0 at r^(n+1): {loop}, tolerance {n.tolerance:g} rho g H"))
    else:
        units.append(Unit("pressure", "projection", "fluid, wall <- fluid, wall", "D(u*) = 0 at r^n"))
    if n.projections > 1:
        units.append(Unit("pressure", "extra projections", "fluid, wall <- fluid, wall", f"{n.projections - 1} a pass"))
    if s.free_surface:
        cond = ("p = 0 at dx/2 outside the surface particle" if s.condition == "extrapolated"
                else "p = 0 at the surface particle")
        units.append(Unit("pressure", "free surface", "fluid", cond))
    units.append(Unit("wall", "wall rows", "wall <- fluid, wall", _wall_rows(scene)))
    if s.free_surface and s.contact_fraction > 0:
        units.append(Unit("wall", "contact-line rows", "wall <- fluid",
                          "p = kernel mean of the fluid's p + rho g.(r_w - r_f)"))
    for w in scene.walls:
        if w.motion is not None:
            from .motion import extremes
            speed, accel = extremes(w.motion, np.asarray(w.points, dtype=float), scene.numerics.end_time)
            units.append(Unit("wall", f"moving body {w.name}", "wall",
                              f"{w.motion.type} motion: largest speed {speed:.3g} m/s, acceleration {accel:.3g} m/s^2"))
    if ph.wall_guard:
        units.append(Unit("wall", "wall guard", "fluid <- wall", "no fluid particle closer than dx/2 to a wall"))
    if ph.shifting > 0:
        units.append(Unit("stabiliser", "particle shifting", "fluid <- fluid, wall",
                          f"beta = {ph.shifting:g}, tangential at the surface but between pairs closer than dx/2"))
    return units


def build_model(scene, particles, fluid, wall_velocity):
    """(explicit momentum terms, implicit momentum terms, the viscous term or None)
    of a validated scene: only the terms the scene asks for. wall_velocity: (N, 2),
    the walls' velocity (sph.stepping.wall_velocity)."""
    f, ph, n = scene.fluid, scene.physics, scene.numerics
    terms, implicit = [], []
    motion = scene.tank.motion if scene.tank is not None else None
    if motion is not None:
        terms.append(TankFrame(f.gravity, motion, scene.tank, n.end_time))
    elif np.any(np.asarray(f.gravity) != 0.0):
        terms.append(Gravity(f.gravity))
    viscosity = None
    if f.viscosity > 0.0 or ph.artificial_viscosity > 0.0:
        implicit_step = n.viscous_step in ("implicit", "implicit-pressure")
        viscosity = Viscosity(f.viscosity, ph.artificial_viscosity, n.dx, particles.volumes,
                              fluid if ph.walls == "free-slip" else None, ph.walls, fluid, implicit=implicit_step)
        if not implicit_step:
            terms.append(viscosity)
        else:
            implicit.append(ImplicitViscosity(viscosity, fluid, f.density,
                                              pressure_force=n.viscous_step == "implicit-pressure"))
    if ph.turbulence == "sps":
        free_slip = (fluid, particles.normals, wall_velocity) if ph.walls == "free-slip" else None
        terms.append(SPS(n.dx, ph.smagorinsky, ph.blending, free_slip))
    return terms, implicit, viscosity
