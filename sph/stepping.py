"""Time stepping (docs/method.md section 6): one predictor, one pressure solve, one
corrector, used by both schemes.

The explicit projection is the implicit iteration with one pass and no
relaxation. One pass at positions r^k, velocities u^k:

    geometry at r^k (neighbours, B1, B2, free surface, dry walls)
    u*  = u^n + dt (g + nu_eff L_k(u^k) + D_k(tau^k)/rho)
          (numerics.viscous_step = "implicit": u* - dt nu_eff L_k(u*) = u^n + dt (g + D_k(tau^k)/rho),
           walls Dirichlet, one sparse LU for both components; no viscous time-step limit;
           "implicit-pressure": the same for w = u* - (dt/rho) G_k(p^k), u* = w + (dt/rho) G_k(p^k))
    L_k(p~) = (rho/dt) D_k(u*)               (wall rows: n . G_k(p~) = (rho/dt) n . (u* - u_wall))
    u~  = u* - (dt/rho) G_k(p~)
    (numerics.projections > 1: L_k(phi) = (rho/dt) D_k(u~), u~ -= (dt/rho) G_k(phi), p~ += phi, repeated)
    r~  = r^n + (dt/2)(u^n + u~)

A closed tank full of fluid has no Dirichlet particle: the pressure is pinned at one
particle, and the discrete right-hand side, not exactly compatible with the Neumann
rows, is spread as a uniform divergence over the fluid instead of draining through it
(``Stepper._solve``).

The implicit scheme repeats it, under-relaxing p, u and r (or Anderson-mixing r and
u), until max|p^{k+1} - p^k| < tolerance * rho g H. The step ends on the iterate the
loop has reached, or, where it stops at its first pass, on that pass's r~, u~, p~.
"""
import time
from dataclasses import dataclass

import numpy as np

from .acceleration import AndersonMixer
from .domain import MovingWalls, WallsDomain, scene_domain
from .geometry import build_geometry, geometry_params
from .memory import keep_freed_memory
from .motion import kinematics, largest_frame_gravity, rotation
from .neighbours import VerletList
from .particles import COINCIDENT, FLUID, WALL, WALL_IDS
from .model import Pass, build_model, describe
from .physics import viscous_acceleration
from .pressure import new_step, pressure_rhs, restore_reuse, reuse_state, solve_pressure
from .shifting import free_slip_wall_velocity, limit_to_walls, shift_vectors, taylor_correct
from .walls import visible_pairs
from .surface import submerged_counts
from .threads import ThreadChoice
from .vectors import lengths

ANDERSON_DEPTH = 3  # iterates kept by numerics.acceleration = "anderson"


class IterationError(RuntimeError):
    """The implicit loop did not converge within max_iterations."""


@dataclass
class State:
    positions: np.ndarray
    velocity: np.ndarray
    pressure: np.ndarray
    time: float = 0.0
    step: int = 0

    def copy(self):
        return State(self.positions.copy(), self.velocity.copy(), self.pressure.copy(), self.time, self.step)


@dataclass
class StepReport:
    dt: float
    iterations: int
    pressure_change: float  # last max|p^{k+1} - p^k| / (rho g H)
    gmres_iterations: int  # summed over the passes
    divergence: np.ndarray  # D(u^{n+1}) with ``geometry``, before shifting
    geometry: object  # at r^{n+1} (implicit: the last pass's, converged onto it)
    seconds: dict  # the loop's "geometry" and the rest of it ("pass": passes, mixing, tests); "closing": the
    # divergence, and for the explicit scheme the geometry at r^{n+1}
    acceleration: np.ndarray = None  # (u^{n+1} - u^n)/dt of the fluid (0 on the walls); implicit scheme only
    wall_viscous: float = 0.0  # largest |n . nu L(u)| of a wall row over the passes, in g (0: not in the rows)


def wall_velocity(particles, lid_velocity):
    """Velocity of every wall particle (the lid's, except at its two corners; 0 elsewhere)."""
    u = np.zeros((particles.n, 2))
    if lid_velocity:
        lid = np.nonzero(particles.wall_id == WALL_IDS["lid"])[0]
        inner = lid[(particles.normals[lid, 0] == 0.0)]
        u[inner, 0] = lid_velocity
    return u


@dataclass(frozen=True)
class _Classification:
    """The classification build_geometry keeps when given one (its ``frozen``)."""
    dry: np.ndarray
    contact: np.ndarray
    weak: np.ndarray
    free_surface: np.ndarray
    surface_normal: np.ndarray



class Stepper:
    """Advances a :class:`State` by one time step for a validated scene."""

    def __init__(self, scene, particles):
        self.thread_choice = ThreadChoice(scene.numerics.threads)
        self.thread_choice.begin()
        keep_freed_memory()
        self.scene = scene
        self.particles = particles
        n, ph, f = scene.numerics, scene.physics, scene.fluid
        self.params = geometry_params(scene)
        # the fluid's region (its walls' geometry) and the contact-line reference of each
        # wall particle: its fluid neighbours under still water, from the part of its
        # support inside that region
        self.walls = scene_domain(scene)
        self.submerged = submerged_counts(particles.positions, particles.kind == WALL, self.walls, n.h, n.h_over_dx)
        self.kind = particles.kind
        self.fluid = particles.kind == FLUID
        # the fluid rows as indices: np.take(a, rows, axis=0) copies them 5-10x faster than
        # a[mask] (5 us against 60 us at 5,646 particles, 0.14 against 1.1 ms at 10^5), and
        # the flat indices of their (x, y) entries write them back as fast
        self.fluid_rows = np.flatnonzero(self.fluid)
        self.fluid_entries = (2 * self.fluid_rows[:, None] + np.arange(2)).ravel()
        self.wall = particles.kind == WALL
        self.wall_id = particles.wall_id
        self.normals = particles.normals
        self.volumes = particles.volumes
        if any(w.motion for w in scene.walls):  # (the moving bodies' normals turn: a copy of the particles')
            self.normals = particles.normals.copy()
        self.rho = f.density
        self.g = np.asarray(f.gravity, dtype=float)
        self.dx = n.dx
        self.u_wall = wall_velocity(particles, scene.lid_velocity)
        # a moving tank: the fluid is followed in the tank's frame (sph.motion)
        self.tank_motion = scene.tank.motion if scene.tank is not None else None
        # wall bodies that move: placed at each step's end time (their particles' positions,
        # velocities and normals, the region and the guard against them)
        self.moving_walls = MovingWalls(scene, particles) if any(w.motion for w in scene.walls) else None
        self.start_positions = particles.positions  # the particles at t = 0
        self.hidden = None  # the fixed walls' particles a moving body lies on (MovingWalls.hidden)
        self._walls_next = None  # every particle's position at the step's end, where walls move
        # a free-slip body's velocity along its own wall, which the fluid does not feel: taken
        # out of the velocities the pressure equation reads (0 unless a free-slip body moves)
        self._slide = None
        self._times = (0.0, 0.0)  # the step's start and end
        self.implicit = n.scheme == "implicit"
        self.pressure_scale = scene.pressure_scale
        self.margin = 0.5 * n.dx
        g_abs = self.g_abs = float(np.linalg.norm(self.g))
        g_frame = g_abs if self.tank_motion is None else largest_frame_gravity(
            self.tank_motion, self.g, float(np.hypot(scene.tank.length, scene.tank.height)), n.end_time)
        self.startup_speed = np.sqrt(2.0 * g_frame * scene.startup_length) if g_frame > 0 else 0.0
        self.surface_distance = (scene.surface.distance * n.dx
                                 if scene.surface.condition == "extrapolated" else None)
        # the momentum terms the scene asks for, each one unit (sph.model)
        self.terms, self.implicit_terms, self.viscosity = build_model(scene, particles, self.fluid, self.u_wall)
        self.units = describe(scene, self.terms + self.implicit_terms)
        self.freeze = True  # classification of the first pass kept over the iterations
        # wall rows: n . G(p) = rho n . (g + viscous terms), or rho g . n (the paper's form):
        # the viscous term at a moving lid's corners is singular and blew the cavity up
        self.wall_viscous_rhs = n.wall_condition == "momentum"
        self._wall_viscous = 0.0  # the step's largest wall-row viscous term (StepReport.wall_viscous)
        # surface.free_surface = false (a closed tank full of fluid): one classification for
        # every geometry, nothing free-surface, contact-line or dry
        self.closed_classification = None
        if not scene.surface.free_surface:
            none = np.zeros(particles.n, dtype=bool)
            self.closed_classification = _Classification(none, none, none, none, np.zeros((particles.n, 2)))
        self._uniform_response = None  # Stepper._solve: (geometry, dt, response to a uniform source)
        # the pressure preconditioner kept over passes and steps (sph.pressure.solve_system; in checkpoints)
        self.preconditioner = {}
        # candidate neighbour pairs kept over passes and steps (the same lists as a search)
        self.neighbours = VerletList(n.neighbour_skin * n.dx)
        self.search = self.neighbours.search
        if isinstance(self.walls, WallsDomain):  # wall bodies: no pair across a solid or behind a wall
            self.search = self._visible_search
        # particles are shifted after a step (the paper's shifting), with the step's
        # geometry (StepReport.geometry; Stepper.after_step)
        self.shifts = ph.shifting > 0.0
        self.free_slip = ph.walls == "free-slip"
        if self.moving_walls is not None:
            self.start_positions = particles.positions.copy()
            self.place_walls(0.0, self.start_positions)
        # (step, a): the fluid's acceleration over the last accepted step, where the
        # next step's implicit loop starts from (Stepper._predicted_positions)
        self.last_acceleration = None

    def place_walls(self, t, positions):
        """The moving bodies at time t: the region, the walls' velocity and normals, and
        their particles' positions written into ``positions``."""
        self.walls = self.moving_walls.domain(t)
        self.moving_walls.place(t, positions, self.u_wall, self.normals)
        self.hidden = self.moving_walls.hidden(positions, COINCIDENT * self.dx)
        if self.free_slip:
            normal = np.einsum("ij,ij->i", self.u_wall, self.normals)
            self._slide = np.where(self.wall[:, None], self.u_wall - normal[:, None] * self.normals, 0.0)

    def _felt(self, u):
        """(u, the walls' velocity) as the pressure equation reads them: a free-slip
        body's motion along its own wall taken out of both (the fluid does not feel a
        frictionless wall slide), so the wall rows keep n . (u - u_wall)."""
        if self._slide is None:
            return u, self.u_wall
        return u - self._slide, self.u_wall - self._slide

    def _limit(self, old, new):
        """Positions ``new`` (at the step's end) held off the walls from ``old`` (at its
        start): sph.domain's hold, against moving bodies as they carried ``old``."""
        if self.moving_walls is None:
            return limit_to_walls(old, new, self.walls, self.margin)
        return self.moving_walls.hold(old, new, self.margin, *self._times)

    def _visible_search(self, positions, h, active=None, rows=None):
        """The neighbour search, with the pairs that do not see each other taken out
        (sph.walls.visible_pairs)."""
        nb = self.neighbours.search(positions, h, active, rows)
        return visible_pairs(nb, positions, self.normals, self.wall, self.walls.segments, self.dx)

    # --- time step -------------------------------------------------------------
    def time_step(self, state):
        """dt = C dx / max(U_max, sqrt(2 g L)) (eqs. 40-41: the start-up speed while
        the flow is slower), within the viscous limit dt <= dx^2 / (8 nu_eff) unless
        the viscous step is implicit, and within the scene's bounds."""
        n = self.scene.numerics
        u_max = float(np.max(lengths(state.velocity), where=self.fluid, initial=0.0))
        u_lid = abs(self.scene.lid_velocity)
        u_body = self.moving_walls.largest_speed(state.time) if self.moving_walls is not None else 0.0
        speed = max(u_max, self.startup_speed, u_lid, u_body)
        dt = n.courant * self.dx / speed if speed > 0 else np.inf
        if self.viscosity is not None and not self.viscosity.implicit:  # the implicit step has no limit
            nu_max = self.viscosity.largest_nu(np.take(state.velocity, self.fluid_rows, axis=0))
            if nu_max > 0:
                dt = min(dt, 0.125 * self.dx**2 / nu_max)
        if n.max_dt is not None:
            dt = min(dt, n.max_dt)
        return dt

    # --- one pass of the predictor, pressure solve and corrector ------------------
    def _pass(self, geom, r_n, u_n, u_k, p_k, dt, reuse=None, guess=None, r_k=None, t=0.0):
        sc = self.scene
        ps = Pass(geom, u_k, p_k, dt, r_n if r_k is None else r_k, t)
        gravity = self.gravity_at(t)
        acc = np.zeros_like(u_k)
        viscous = None
        for term in self.terms:  # the explicit momentum terms (sph.model)
            a = term.acceleration(ps)
            acc += a
            if term is self.viscosity:
                viscous = a
        u_star = u_n + dt * acc
        for term in self.implicit_terms:  # the backward-Euler viscous step (walls keep u_wall)
            u_star = term.predict(ps, u_star, self.u_wall)
        if self.implicit_terms and self.wall_viscous_rhs:  # wall rows: the viscous term at u*
            v = self.viscosity
            coefficients, nu = v.terms(geom, u_k)
            viscous = viscous_acceleration(geom, coefficients, u_star, nu)
            u_star[self.wall] = (u_n + dt * (acc + viscous))[self.wall]
        if viscous is not None and self.wall_viscous_rhs:
            self._wall_viscous = max(self._wall_viscous, self._wall_row_viscous(geom, viscous))
        if not self.wall_viscous_rhs:
            u_star[self.wall] = self.u_wall[self.wall] + dt * gravity
        u_star[geom.dry] = self.u_wall[geom.dry]
        rhs = pressure_rhs(geom, self.kind, self.normals, *self._felt(u_star), self.rho, dt, gravity)
        # the solve starts from the last pass's fresh pressure (p_k lags it when relaxed)
        p, info = self._solve(geom, rhs, p_k if guess is None else guess, dt, reuse)
        grad_p = geom.pressure_force(p)
        grad_p[~np.isfinite(grad_p)] = 0.0  # isolated particles fly ballistically
        u = u_star - (dt / self.rho) * grad_p
        u[self.wall] = self.u_wall[self.wall]
        # extra projections (numerics.projections): the explicit projection leaves
        # D(u) = (dt/rho)(L - D G)(p), which is large where p is singular (a lid's corners)
        # and there acts as a source and a sink; projecting u again with the same matrix
        # (preconditioner reused) takes most of it out.
        for _ in range(sc.numerics.projections - 1):
            rhs = pressure_rhs(geom, self.kind, self.normals, *self._felt(u), self.rho, dt, gravity, correction=True)
            phi, more = self._solve(geom, rhs, None, dt, reuse)
            info.iterations += more.iterations
            grad_phi = geom.pressure_force(phi)
            grad_phi[~np.isfinite(grad_phi)] = 0.0
            u = u - (dt / self.rho) * grad_phi
            u[self.wall] = self.u_wall[self.wall]
            p = p + phi
        held = None
        if sc.physics.wall_guard:
            u, held, target = self._guard(r_n, u_n, u, dt)
        # (np.where, not r[fluid] = ...: selecting most rows of an (N, 2) array by a mask
        # costs 5x the arithmetic, 7.5 ms a pass at 10^5 particles)
        r = np.where(self.fluid[:, None], r_n + 0.5 * dt * (u_n + u), r_n if self._walls_next is None else self._walls_next)
        if held is not None:
            r[held] = target[held]
        return p, u, r, info

    def gravity_at(self, t):
        """The uniform gravity of the fluid's frame at time t: g, or in a moving tank's
        frame R(-theta)(g - d'') (sph.motion.frame_acceleration: the contact-line rows'
        hydrostatic differences and the paper's wall rows)."""
        if self.tank_motion is None:
            return self.g
        k = kinematics(self.tank_motion, t)
        return rotation(-k.theta) @ (self.g - k.a)

    def _wall_row_viscous(self, geom, viscous):
        """Largest |n_i . nu L_i(u)| over the wall rows (wet, not contact-line) in g."""
        rows = self.wall & ~geom.dry & ~geom.contact
        if not rows.any() or self.g_abs == 0.0:
            return 0.0
        normal = np.einsum("ij,ij->i", self.normals[rows], viscous[rows])
        return float(np.max(np.abs(normal))) / self.g_abs

    def _solve(self, geom, rhs, x0, dt, reuse):
        """The pressure for the right-hand side ``rhs``; in a closed tank full of fluid,
        made compatible with its Neumann rows.

        Without a Dirichlet particle sph.pressure.assemble pins p = 0 at the first
        fluid unknown, and the part of the right-hand side the Neumann problem cannot
        satisfy (the discrete operators are not conservative) goes into that
        particle's row: a point sink (or source) that drew the cavity's flow into its
        bottom-left corner at ~0.15 U (docs/cavity.md). With q the response to a
        uniform source c = rho/dt in the fluid rows, p - lam q (lam from the pinned
        row) satisfies every row of L(p) = rhs - lam c: the mismatch becomes a uniform
        divergence lam of the velocity."""
        kw = {"preconditioner": self.scene.numerics.preconditioner, "rtol": self.scene.numerics.solver_tolerance,
              "surface_distance": self.surface_distance, "reuse": reuse}
        p, info = solve_pressure(geom, self.kind, self.normals, rhs, x0=x0, **kw)
        pin = self._pinned_particle(geom)
        if pin < 0:
            return p, info
        c = np.where(self.fluid, self.rho / dt, 0.0)
        cached = self._uniform_response
        if cached is not None and cached[0] is geom and cached[1] == dt:
            q = cached[2]  # the extra projections of a pass share it
        else:
            q, more = solve_pressure(geom, self.kind, self.normals, c,
                                     x0=None if cached is None else cached[2], **kw)
            info.iterations += more.iterations
            self._uniform_response = (geom, dt, q)
        lap_p, lap_q = geom.ops.laplacian(p)[pin], geom.ops.laplacian(q)[pin]
        lam = (lap_p - rhs[pin]) / (lap_q - c[pin])
        if np.isfinite(lam):
            p = p - lam * q
        return p, info

    def solver_state(self):
        """What a checkpoint needs so that a resumed run repeats this one's arithmetic:
        the kept preconditioner (sph.pressure.reuse_state), the acceleration the next
        implicit loop starts from and, in a closed tank, the last response to a uniform
        source (the next one starts from it). References, not copies: none is changed
        in place."""
        state = reuse_state(self.preconditioner)
        if self._uniform_response is not None:
            state["uniform_response"] = self._uniform_response[2]
        if self.last_acceleration is not None:
            state["loop_acceleration_step"] = int(self.last_acceleration[0])
            state["loop_acceleration"] = self.last_acceleration[1]
        return state

    def restore_solver_state(self, state):
        """The inverse of :meth:`solver_state` (from a checkpoint's entries)."""
        self.preconditioner = restore_reuse(state)
        if "uniform_response" in state:
            self._uniform_response = (None, None, np.asarray(state["uniform_response"]))
        if "loop_acceleration" in state:
            self.last_acceleration = (int(state["loop_acceleration_step"]), np.asarray(state["loop_acceleration"]))

    def _pinned_particle(self, geom):
        """The particle sph.pressure.assemble pins (p = 0) when no particle has a known
        pressure (its test, repeated here), or -1."""
        if (geom.free_surface & ~geom.dry).any():
            return -1
        defined = np.where(self.fluid, geom.ops.valid, geom.ops.valid_gradient)
        if (~defined & ~geom.dry).any():
            return -1
        candidates = np.nonzero(self.fluid & ~geom.dry & defined)[0]
        return int(candidates[0]) if candidates.size else -1

    def _guard(self, r_n, u_n, u, dt):
        """Kinematic wall guard (docs/method.md section 8): no fluid particle
        comes closer to a wall than dx/2 (or than it already is) in this step. A held
        particle is put on that line. Its velocity component becomes the one that
        lands it there where that has the sign of u_n (a particle that was moving into
        the wall slows down to land), and zero otherwise (an inelastic contact: no
        reversal). Returns (u, held, target): the position of the held (particle,
        component) pairs is target.

        The velocity that lands the trapezoidal update r_n + dt/2 (u_n + u) on the line,
        2 (target - r_n)/dt - u_n, is -u_n for a particle already on it: a mirror
        reflection, which flipped the wall-normal velocity of a particle held in the
        bed-wall corner every step and grew (+-6 m/s, +-5e5 Pa in the coarse Zhou run
        at c_a = 0.05)."""
        free = r_n + 0.5 * dt * (u_n + u)
        target = self._limit(r_n, free)
        held = (target != free) & self.fluid[:, None]
        u = u.copy()
        landing = 2.0 * (target - r_n) / dt - u_n
        # the landing velocity where it keeps the sign of u_n, else none: no reflection
        u[held] = np.where(landing * u_n >= 0.0, landing, 0.0)[held]
        return u, held, target

    def geometry(self, positions, frozen=None):
        if self.closed_classification is not None:
            frozen = self.closed_classification
        return build_geometry(positions, self.kind, self.volumes, self.normals, self.params, frozen,
                              self.submerged, self.search, self.hidden)

    # --- the step ---------------------------------------------------------------
    def _pack(self, r, u, dt):
        """Fluid positions and velocities as one vector, in units of dx (u by dt/dx)."""
        rows = self.fluid_rows
        return np.concatenate([(np.take(r, rows, axis=0) / self.dx).ravel(),
                               (np.take(u, rows, axis=0) * (dt / self.dx)).ravel()])

    def _unpack(self, x, r_like, u_like, dt):
        entries = self.fluid_entries
        m = entries.size
        r, u = r_like.copy(), u_like.copy()
        r.reshape(-1)[entries] = x[:m] * self.dx
        u.reshape(-1)[entries] = x[m:] * (self.dx / dt)
        return r, u

    def _predicted_positions(self, r_n, u_n, dt, a=None):
        """Where the implicit loop starts: the Taylor positions r^n + dt u^n + dt^2 a / 2
        of the fluid, kept dx/2 off the walls, with a the acceleration over the last
        step (an O(dt^3) guess of r^{n+1}; O(dt^2) with a = None, the first step). The
        first pass's classification (free surface, dry and contact walls), kept over
        the loop, is then the one at about the new positions."""
        step = dt * u_n if a is None else dt * u_n + (0.5 * dt * dt) * a
        free = np.where(self.fluid[:, None], r_n + step, r_n if self._walls_next is None else self._walls_next)
        # the walls where they are placed: only the fluid is held off them
        return np.where(self.fluid[:, None], self._limit(r_n, free), free)

    def _loop_acceleration(self, state):
        """The acceleration the implicit loop of the step from ``state`` starts from:
        the one over the step that ended at it, if that step was accepted."""
        last = self.last_acceleration
        return last[1] if last is not None and last[0] == state.step else None

    def step(self, state, dt, geom=None):
        """Advance ``state`` by dt; ``geom`` is the geometry at state.positions if known.

        Returns the new state (not shifted: :meth:`after_step`) and a StepReport.
        Raises IterationError when the implicit loop does not converge.
        """
        threads = self.thread_choice.begin()
        t_step = time.perf_counter()
        n = self.scene.numerics
        relax = n.relaxation
        r_n, u_n, p_n = state.positions, state.velocity, state.pressure
        if self.moving_walls is not None:  # the moving bodies where the step ends
            self._times = (state.time, state.time + dt)
            self._walls_next = r_n.copy()
            self.place_walls(state.time + dt, self._walls_next)
        r_k, u_k, p_k = r_n, u_n, p_n
        if self.implicit:  # (``geom``, at r^n, does not serve the first pass)
            r_k, geom = self._predicted_positions(r_n, u_n, dt, self._loop_acceleration(state)), None
        guess = p_n
        t_geom = 0.0
        gmres = 0
        change = 0.0
        max_passes = n.max_iterations if self.implicit else 1
        first = None
        # the pressure systems have one row per particle (sph.pressure.assemble, full):
        # the preconditioner of one pass serves the next passes and steps
        reuse = self.preconditioner
        new_step(reuse)
        self._wall_viscous = 0.0
        mixer = (AndersonMixer(ANDERSON_DEPTH, relax.position)
                 if self.implicit and n.acceleration == "anderson" else None)
        t_loop = time.perf_counter()
        for k in range(1, max_passes + 1):
            t0 = time.perf_counter()
            if geom is None:
                last = None  # (the last pass's geometry is not held while the next is built)
                geom = self.geometry(r_k, first if self.freeze else None)
            first = first or geom
            t1 = time.perf_counter()
            p_t, u_t, r_t, info = self._pass(geom, r_n, u_n, u_k, p_k, dt, reuse, guess, r_k, state.time + 0.5 * dt)
            guess = p_t
            t_geom += t1 - t0
            gmres += info.iterations
            last, geom = geom, None
            if not self.implicit:
                break
            if mixer is None:  # the paper's constant under-relaxation
                p_next = p_k + relax.pressure * (p_t - p_k)
                u_k = u_k + relax.velocity * (u_t - u_k)
                r_k = r_k + relax.position * (r_t - r_k)
            else:  # Anderson mixing of (r, u), both in units of dx; p only tests convergence
                p_next = p_t
                r_k, u_k = self._unpack(mixer.update(self._pack(r_k, u_k, dt), self._pack(r_t, u_t, dt)),
                                        r_k, u_k, dt)
            change = float(np.max(np.abs(p_next - p_k), initial=0.0)) / self.pressure_scale
            p_k = p_next
            if not (np.isfinite(change) and np.isfinite(r_k).all()):  # the step is retried with dt/2
                raise IterationError(f"implicit loop: a non-finite iterate at pass {k}")
            if change < n.tolerance:
                break
        else:
            raise IterationError(
                f"implicit loop did not converge in {n.max_iterations} iterations "
                f"(max|p(k+1) - p(k)| = {change:.3e} rho g H > tolerance {n.tolerance:g})")
        t_loop = time.perf_counter() - t_loop  # the passes with their mixing and convergence tests
        if k == 1:  # one pass (the explicit projection; an implicit loop in a slow flow): its
            # output, not the relaxed iterate after it, which would carry only
            # relaxation.position of the step's acceleration
            r_k, u_k, p_k = r_t, u_t, p_t
        new = State(r_k, u_k, p_k, state.time + dt, state.step + 1)
        t0 = time.perf_counter()
        # the step's geometry: for the implicit loop its last pass's, at the positions
        # that pass started from, which the loop has converged onto r^{n+1}, with the
        # classification of its first pass; after the explicit projection, one at r^{n+1}
        geom_new = last if self.implicit else self.geometry(new.positions)
        div = geom_new.ops.divergence(new.velocity)
        # seconds: the loop's geometries and the rest of its iterations (the passes,
        # their mixing and convergence tests), and the closing geometry at r^{n+1}
        # (explicit scheme) with the divergence (once a step)
        a = np.where(self.fluid[:, None], (u_k - u_n) / dt, 0.0) if self.implicit else None
        report = StepReport(dt, k, change, gmres, div, geom_new,
                            {"geometry": t_geom, "pass": t_loop - t_geom, "closing": time.perf_counter() - t0}, a,
                            self._wall_viscous)
        self.thread_choice.record(threads, time.perf_counter() - t_step, k)
        return new, report

    @property
    def threads(self):
        """numba's thread count of most steps so far (sph.threads.ThreadChoice)."""
        return self.thread_choice.most_used()

    def after_step(self, state, report, dt):
        """(the state after the step's shift, the geometry the next step can start
        from): the explicit step's own geometry at r^{n+1}, unless the shift moved
        the particles after it was built; None otherwise (the next step builds one;
        an implicit step starts from the predicted positions). The step is accepted:
        its acceleration starts the next step's implicit loop."""
        if report.acceleration is not None:
            self.last_acceleration = (state.step, report.acceleration)
        if self.shifts:
            return self._shifted(state, report.geometry, dt), None
        return state, None if self.implicit else report.geometry

    def _shifted(self, state, geom, dt):
        """The shift dr_i (sph.shifting), its Taylor corrections of u and p and the
        wall margins, from ``geom``, the step's geometry (at state.positions; for the
        implicit step, converged onto them)."""
        ph = self.scene.physics
        dr = shift_vectors(geom, state.velocity, self.fluid, dt, ph.shifting, self.dx)
        r = limit_to_walls(state.positions, state.positions + dr, self.walls, self.margin)
        dr = r - state.positions
        u = state.velocity
        if self.free_slip:  # the walls' velocity as a frictionless wall carries it: no shear at the wall
            u = free_slip_wall_velocity(geom, u, self.fluid, self.normals, self.u_wall)
        up = taylor_correct(geom, np.column_stack([u, state.pressure]), dr)  # one sweep
        u = np.ascontiguousarray(up[:, :2])
        u[self.wall] = self.u_wall[self.wall]
        p = np.ascontiguousarray(up[:, 2])
        return State(r, u, p, state.time, state.step)
