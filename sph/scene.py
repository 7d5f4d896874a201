"""Scene files: TOML text -> validated, frozen dataclasses.

Every check on a scene and every error message about one lives in this module, so
the solver, the command line and the post-processing tools can trust a
:class:`Scene` without re-checking it.

Public API::

    from sph.scene import load_scene, parse_scene, apply_overrides, SceneError, Scene

    scene = load_scene("cases/zhou_1999.toml", overrides=("numerics.dx=0.005",))
    scene = parse_scene(raw_dict)            # validate a dict (e.g. from tomllib)
    raw = apply_overrides(raw_dict, ["numerics.scheme=explicit"])   # new dict
    raw = scene.to_dict()                    # parse_scene(scene.to_dict()) == scene

Every problem raises :class:`SceneError` (a ``ValueError``) whose message starts
with the full dotted key (``numerics.scheme``, ``water[1].x``, ``probes[0].wall``)
and says what is allowed; the key is also available as ``SceneError.key``.

Scene file layout and defaults (``required`` keys have no default)::

    name = "zhou_1999"                  # required; non-empty, no path separators
    description = ""
    [fluid]
    density = <required>                # kg/m^3, > 0
    viscosity = 1.0e-6                  # kinematic m^2/s, >= 0 (water)
    gravity = [0.0, -9.81]              # exactly two numbers
    [tank]                              # a rectangular tank, lower-left inner corner at (0, 0);
                                        # required unless the scene has [[walls]]
    length = <required>                 # > 0
    height = <required>                 # > 0 (side walls)
    lid = false
    lid_velocity = 0.0                  # nonzero only with lid = true (and no [[walls]])
    [tank.motion]                       # optional: the tank (with its walls and bodies) moves
                                        # rigidly from its scene position; the fluid is followed
                                        # in its frame, so probes are read in the tank's frame
                                        # (as gauges fixed to it) and frames in the lab's (sph.motion)
    type = <required>                   # "table" | "harmonic" | "velocity"
    file = <required>                   # table: a .csv beside the scene file, rows t [s], x [m],
                                        # y [m], angle [deg] (after header lines; >= 2 rows, times
                                        # increasing), a cubic spline through them, held at the
                                        # first row before it and at the last after it
    pivot = [0.0, 0.0]                  # table, harmonic: the rotation's centre (m, scene
                                        # coordinates); the angle counter-clockwise
    amplitude = [0.0, 0.0]              # harmonic: d = r(t) amplitude sin(2 pi t / period + phase)
    angle_amplitude = 0.0               # harmonic: the angle's amplitude (deg), the same law
    period = <required>                 # harmonic: > 0 (s)
    phase = 0.0                         # harmonic: deg
    ramp = <by type>                    # harmonic: >= 0 periods (default 0) over which r(t) rises
                                        # smoothly from 0 to 1; velocity: > 0 s (required), the
                                        # time over which the speed rises and falls
    velocity = <required>               # velocity: [vx, vy] (m/s), reached over ramp after start,
    start = 0.0                         # velocity: >= 0 (s)
    stop = <required>                   # velocity: the time the tank is at rest again (s),
                                        # >= start + 2 ramp
    [[walls]]                           # optional, any number of wall bodies (in a [tank] or alone)
    name = <required>                   # unique, non-empty, not a [tank] wall's name ("left",
                                        # "right", "bottom", "lid"); probes name it
    points = <required>                 # [[x, y], ...] (m): no two segments crossing, none
                                        # shorter than dx / 2
    closed = false                      # false: a polyline (>= 2 points), the fluid on its left
                                        # from the first point to the last, the solid on its
                                        # right; true: a polygon (>= 3 points), a solid at least
                                        # dx thick, the fluid outside it
    [walls.motion]                      # optional: the body above it moves rigidly from where
                                        # it is drawn, with the keys of [tank.motion] below (a
                                        # table's rows its displacement and angle); its particles
                                        # carry the motion's velocity into the wall rows and the
                                        # wall guard keeps the fluid ahead of it
    motion = {type = "velocity", ...}   # the same table inline in the [[walls]] entry; a motion
                                        # that puts the body outside the tank at t = 0, or takes
                                        # it through another body or the tank's walls before
                                        # end_time, is refused (touching is allowed)
    [[water]]                           # at least one: x and y, or points
    x = <required>                      # x0 < x1, inside the tank, >= 4 dx wide
    y = <required>                      # y0 < y1, inside the tank, >= 4 dx tall
    points = <absent>                   # [[x, y], ...]: a polygon of water, any vertex order
                                        # (regions may overlap: they fill once). With [[walls]]
                                        # every region is trimmed to the fluid's side of every
                                        # body, at least dx / 2 from the walls; one that keeps
                                        # no particle is refused
    [numerics]
    dx = <required>                     # > 0: particle spacing (m)
    end_time = <required>               # > 0 (s)
    h_over_dx = 2.5                     # [1.2, 5.0]: kernel support radius h / dx
    scheme = "implicit"                 # "implicit" (divergence-free at the new positions) |
                                        # "explicit" (one projection a step)
    operators = "consistent"            # "consistent" | "standard" (classical SPH, for comparison)
    weight = "paper"                    # pair weight: "paper" (W/r) | "fm11" (dW/dr)
    kernel = "quadratic"                # "quadratic" (the paper's) | "wendland"
    courant = 0.25 implicit / 0.1 explicit    # (0, 2.0]: C of dt = C dx / U
    tolerance = 1.0e-3                  # > 0: the implicit loop stops when p changes by less
                                        # than this x rho g H between passes
    max_iterations = 50                 # integer >= 1: passes of the implicit loop
    acceleration = "anderson"           # implicit loop: "anderson" (Anderson mixing of r and u,
                                        # depth 3, damped by relaxation.position; about 3 passes)
                                        # | "none" (the paper's constant under-relaxation)
    relaxation = { pressure = 0.3, velocity = 0.4, position = 0.4 }  # each in (0, 1]
    startup_length = <absent>           # > 0: L of the start-up speed sqrt(2 g L) that bounds
                                        # dt while the flow is slower; absent: the water height
    max_dt = <absent>                   # > 0; absent: no cap
    min_dt = 1.0e-8                     # > 0, <= max_dt: a run whose dt falls below stops
    threads = 0                         # integer >= 0: numba threads; 0: the faster of one thread
                                        # and every core, as the run measures it
    neighbour_skin = 1.0                # [0, 5] dx: Verlet-list skin (the same lists at any
                                        # value)
    solver_tolerance = <by scheme>      # (0, 1e-3]: relative residual of every pressure solve;
                                        # absent: 1e-3 x numerics.tolerance (1e-6) implicit,
                                        # 1e-6 explicit
    wall_gradient = "linear"            # wall rows' gradient: "linear" (B1) | "quadratic" (exact
                                        # for quadratics: a more accurate first solve, less
                                        # robust at impacts)
    preconditioner = "lu"               # "lu" (complete factor, kept over passes and steps) |
                                        # "ilu" | "amg" | "jacobi" | "direct"
    wall_condition = "momentum"         # wall rows n.G(p) = rho n.(g + viscous terms) | "gravity":
                                        # rho g.n (the paper's; needed at a moving lid's corners)
    disorder = 0.0                      # [0, 0.45]: initial fluid lattice moved by up to this
                                        # fraction of dx in x and y (uniform, seeded)
    seed = 0                            # integer >= 0: the disorder's random seed
    projections = 1                     # integer >= 1: projections a pass; each one after the
                                        # first projects the corrected velocity again
    viscous_step = "explicit"           # the viscous term: "explicit" (at u^k; dt <= dx^2 /
                                        # (8 nu_eff)) | "implicit" (backward Euler at u*: no
                                        # viscous time-step limit) | "implicit-pressure" (the
                                        # same for the velocity after the last pressure force:
                                        # a steady state independent of dt). SPS stays explicit
    [physics]
    artificial_viscosity = 0.2          # c_a >= 0: nu_a = c_a dx |u| between fluid particles
    walls = <by scene>                  # "free-slip" | "no-slip": whether the viscous terms see
                                        # the walls' velocity. Absent: "free-slip" in a free-
                                        # surface scene (frictionless bed and walls), "no-slip"
                                        # in a closed tank or under a moving lid
    turbulence = "none"                 # "none" | "sps"
    smagorinsky = 0.10                  # C_s >= 0 (SPS)
    blending = 0.08                     # C_v > 0 (SPS)
    shifting = 0.08 implicit / 0.10 explicit  # beta in [0, 0.5] of the particle shift
    wall_guard = true                   # no fluid particle comes closer than dx/2 to a wall
    [surface]                           # free-surface detection (criteria a-d), all > 0
    kernel_sum = 0.80                   # (a) kernel sum below this
    lopsided = 0.25                     # (b) |sum_j V_j W_ij e_ij| / max(kernel sum, 1) above this
    b2_norm = 14.0                      # (c) |B2_xx| + |B2_yy| + |B2_xy| above this
    b1_det = 1.0e-6                     # (d) walls: dry below this det(B1^-1) (scaled)
    condition = "extrapolated"          # "extrapolated": p = 0 at distance delta outside the
                                        # surface particle | "dirichlet": p = 0 at the particle
    distance = 0.5                      # delta / dx, in (0, 2]
    contact_fraction = 0.5              # [0, 1]: wet walls with fewer fluid neighbours than this
                                        # fraction of their count under still water are
                                        # contact-line walls (hydrostatic rows); 0 = none
    free_surface = true                 # false: a closed tank full of fluid (needs tank.lid = true
                                        # and water covering the tank): no particle is ever a
                                        # free-surface, contact-line or dry particle
    [output]
    interval = end_time / 100           # > 0: a frame (and a checkpoint) every interval
    checkpoint_steps = 500              # integer >= 0: also a checkpoint every N steps; 0 = off
    checkpoint_seconds = 600.0          # >= 0: also one every N seconds of wall-clock; 0 = off
    frames = []                         # extra frame times >= 0 (stored sorted, unique)
    [[probes]]                          # optional, any number
    type = "front" | "height" | "depth" | "pressure" | "wall_pressure" | "force" | "divergence"
    name = <the type>                   # unique, non-empty, not "time", no , " or
                                        # control characters (a probes.csv column); a
                                        # "force" probe's: WALL_force
    x = ...                             # "height": 0 < x < tank.length; "depth": h <= x <=
                                        # tank.length - h; "pressure": in the tank (with
                                        # [[walls]]: within the walls' and the tank's bounds)
    y = ...                             # "pressure": in the tank (or those bounds)
    wall = "left" | "right" | "bottom"  # "wall_pressure": a [tank] wall or a [[walls]] body's
                                        # name; "force": a body's name (columns NAME_fx, NAME_fy,
                                        # NAME_mz)
    range = [a, b]                      # "wall_pressure": 0 <= a < b <= wall length (m; along
                                        # a body, the arc length from its first point)
    [[validation]]                      # optional, any number: a probe against a data file
    probe = "H1"                        # required: a probes.csv column of this scene ("front"
                                        # probes are read at their cell's leading edge, x + dx/2)
    data = "zhou_1999/depth_H1_x2.725m.csv"   # required: a .csv relative to data/ (two header
                                        # lines, then t, value), or a table, or an array of
                                        # tables (a band of references):
                                        #   {file = "...", time_scale = 1.0, time_offset = 0.0,
                                        #    value_scale = 1.0, sensor = 0.0}:
                                        #   t [s] = time_scale * column 1 - time_offset, the value
                                        #   = value_scale * column 2 in the probe's unit; time_offset
                                        #   is one number >= 0 or a range [a, b], 0 <= a <= b (one
                                        #   file only: each measure at both ends and at its best);
                                        #   sensor: the data read through a box mean of that width
    name = <probe>                      # the prefix of the measures' keys (letters, digits, _)
    label = ""                          # what the data is, for the printed table
    time_unit = 1.0                     # s: the measures' times are t / time_unit
    value_unit = 1.0                    # the probe's unit: the measures' values are v / value_unit
                                        # (a unit or scale: a number > 0 or an expression of H,
                                        # g, rho, dx with + - * / ** sqrt(), e.g. "sqrt(H/g)")
    sensor = 0.0                        # >= 0, in time units: the model read as a box-mean
                                        # sensor of this resolution (every measure but noise)
    measures = [{type = "rms", upto = 6.0}, {type = "arrival", level = 0.02, hold = 0.1}]
                                        # required: the measures, each a table of these keys
                                        # (sph.validation; the columns in docs/outputs.md):
      type = "rms"                      # "rms" | "max_relative" | "lead" (at the data's points),
                                        # "window_rms", "best_delay", "arrival", "mean", "peak",
                                        # "noise"; against a band: arrival, mean, peak, noise
      key = <type>                      # the columns NAME_KEY... (letters, digits, _)
      upto = ...                        # rms, max_relative, lead, best_delay: up to this time
      window = [a, b]                   # window_rms, mean, peak (required), a < b
      step = 0.01                       # window_rms: the reading interval; best_delay: between
                                        # the delays tried
      delays = [a, b]                   # best_delay (required): the delays tried, a <= b
      level = ...                       # arrival (required): the level it rises above
      hold = 0.0                        # arrival: how long it stays above, >= 0
      after = ...                       # arrival: from this time on
      baseline = [a, b]                 # arrival: the level above the series' mean over [a, b]
      from_level = ...                  # peak: the window from the series' own crossing of it
      width = 0.2                       # noise: the box mean the raw model's noise is taken
                                        # around, > 0

Numbers: an integer is accepted where a float is expected; booleans and strings
never are; NaN and infinities are rejected.  Integers must be integers.  A key whose
value is ``None`` (JSON null) counts as absent only for the optional keys without a
default (``numerics.startup_length``, ``numerics.max_dt``, the probe keys and
``validation``).
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import math
import os
from pathlib import Path
import re
import tomllib
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

__all__ = [
    "SceneError",
    "Scene",
    "Fluid",
    "Tank",
    "Water",
    "Relaxation",
    "Numerics",
    "Physics",
    "Surface",
    "Output",
    "Probe",
    "load_scene",
    "parse_scene",
    "apply_overrides",
    "SCHEMES",
    "OPERATORS",
    "WEIGHTS",
    "KERNELS",
    "TURBULENCE_MODELS",
    "WALL_MODES",
    "PROBE_TYPES",
    "WALLS",
]


# --------------------------------------------------------------------------- #
# Error type
# --------------------------------------------------------------------------- #


class SceneError(ValueError):
    """An invalid scene file, scene dict or override.

    ``key`` is the full dotted key of the offending entry (``"numerics.scheme"``,
    ``"water[1].x"``), or ``""`` for the document as a whole; ``problem`` is the
    message without the key; ``source`` is the file name when known.
    """

    def __init__(self, key: str, problem: str, source: str | None = None) -> None:
        self.key = key
        self.problem = problem
        self.source = source
        parts = [p for p in (source, key) if p]
        super().__init__(": ".join(parts + [problem]))

    def __reduce__(self):  # keep picklable (multiprocessing) despite the signature
        return (type(self), (self.key, self.problem, self.source))


# --------------------------------------------------------------------------- #
# Allowed values and defaults
# --------------------------------------------------------------------------- #

SCHEMES = ("implicit", "explicit")
OPERATORS = ("consistent", "standard")
WEIGHTS = ("paper", "fm11")
KERNELS = ("quadratic", "wendland")
WALL_GRADIENTS = ("quadratic", "linear")
PRECONDITIONERS = ("ilu", "lu", "amg", "jacobi", "direct")
WALL_CONDITIONS = ("momentum", "gravity")
SURFACE_CONDITIONS = ("extrapolated", "dirichlet")
TURBULENCE_MODELS = ("none", "sps")
WALL_MODES = ("free-slip", "no-slip")
ACCELERATIONS = ("none", "anderson")
VISCOUS_STEPS = ("explicit", "implicit", "implicit-pressure")
PROBE_TYPES = ("front", "height", "depth", "pressure", "wall_pressure", "force", "divergence")
WALLS = ("left", "right", "bottom")
TANK_WALLS = ("left", "right", "bottom", "lid")  # names a [[walls]] body may not take

#: Courant numbers: the largest at which every run of the validation ensembles completes
#: (docs/performance.md); the paper's shifting factors (docs/method.md section 7).
DEFAULT_COURANT = {"implicit": 0.25, "explicit": 0.1}
DEFAULT_SHIFTING = {"implicit": 0.08, "explicit": 0.10}
#: The pressure solves' relative residual, absent numerics.solver_tolerance: in the implicit
#: scheme this fraction of its loop's tolerance (the solve's error in p is then about 1e-6 of
#: the largest p, a thousandth of what the loop tolerates between passes); in the explicit
#: projection, whose solve error no later pass corrects, EXPLICIT_SOLVER_TOLERANCE: an error
#: in p of about 1e-6 of the largest p, far below the discretisation's (docs/pressure.md).
SOLVE_OF_LOOP_TOLERANCE = 1.0e-3
EXPLICIT_SOLVER_TOLERANCE = 1.0e-6
#: Verlet skin [dx], both schemes: the candidates serve until a particle has moved dx/2,
#: about two steps of the fastest particle at C = 0.25 (benchmarks/solver.py --compare:
#: 0-4.5% faster per step than 0.5 on the Zhou, Koshizuka & Oka and still-tank scenes)
NEIGHBOUR_SKIN = 1.0
#: Default output interval as a fraction of numerics.end_time.
DEFAULT_OUTPUTS_PER_RUN = 100
#: Fewest particles across each side of a water rectangle.
MIN_PARTICLES_ACROSS = 4
#: Relative tolerance of the geometric checks (rectangles and probes in the tank).
GEOMETRY_RTOL = 1e-12

# Probe keys beyond type and name, per probe type (all required for that type).
_PROBE_EXTRA_KEYS = {
    "front": (),
    "height": ("x",),
    "depth": ("x",),
    "pressure": ("x", "y"),
    "wall_pressure": ("wall", "range"),
    "force": ("wall",),
    "divergence": (),
}

#: Prescribed motions (sph.motion) and the keys of each type beyond ``type``.
MOTION_TYPES = ("table", "harmonic", "velocity")
MOTION_TYPE_KEYS = {
    "table": ("file", "pivot"),
    "harmonic": ("amplitude", "angle_amplitude", "period", "phase", "ramp", "pivot"),
    "velocity": ("velocity", "start", "stop", "ramp"),
}
MOTION_KEYS = ("type", "file", "pivot", "amplitude", "angle_amplitude", "period", "phase", "ramp", "velocity",
               "start", "stop")

# Known keys of every table, by schema path ("[]" marks an array of tables).
_KNOWN_KEYS: dict[str, tuple[str, ...]] = {
    "": ("name", "description", "fluid", "tank", "walls", "water", "numerics", "physics",
         "surface", "output", "probes", "validation"),
    "fluid": ("density", "viscosity", "gravity"),
    "tank": ("length", "height", "lid", "lid_velocity", "motion"),
    "tank.motion": MOTION_KEYS,
    "walls[]": ("name", "points", "closed", "motion"),
    "walls[].motion": MOTION_KEYS,
    "water[]": ("x", "y", "points"),
    "numerics": ("dx", "h_over_dx", "scheme", "operators", "weight", "kernel",
                 "courant", "end_time", "tolerance", "max_iterations", "relaxation",
                 "startup_length", "max_dt", "min_dt", "threads", "wall_gradient",
                 "preconditioner", "wall_condition", "disorder", "seed", "acceleration", "projections",
                 "viscous_step", "neighbour_skin", "solver_tolerance"),
    "numerics.relaxation": ("pressure", "velocity", "position"),
    "physics": ("artificial_viscosity", "turbulence", "shifting", "smagorinsky",
                "blending", "wall_guard", "walls"),
    "surface": ("kernel_sum", "lopsided", "b2_norm", "b1_det", "condition", "distance",
                "contact_fraction", "free_surface"),
    "output": ("interval", "checkpoint_steps", "checkpoint_seconds", "frames"),
    "probes[]": ("type", "name", "x", "y", "wall", "range"),
    "validation[]": ("probe", "data", "measures", "name", "label", "time_unit", "value_unit", "sensor"),
    "validation[].data[]": ("file", "time_scale", "time_offset", "value_scale", "sensor"),
    "validation[].measures[]": ("type", "key", "upto", "window", "step", "delays", "level", "hold", "after",
                                "baseline", "from_level", "width"),
}


# --------------------------------------------------------------------------- #
# Dataclasses
# --------------------------------------------------------------------------- #


@dataclass(frozen=True, kw_only=True)
class Fluid:
    density: float
    viscosity: float = 1.0e-6
    gravity: tuple[float, float] = (0.0, -9.81)


@dataclass(frozen=True, kw_only=True)
class Motion:
    """A prescribed rigid motion (sph.motion); the keys that do not apply to its type
    are None."""

    type: str
    file: str | None = None  # table: the file's absolute path
    pivot: tuple[float, float] | None = None  # table, harmonic (m)
    amplitude: tuple[float, float] | None = None  # harmonic (m)
    angle_amplitude: float | None = None  # harmonic (deg)
    period: float | None = None  # harmonic (s)
    phase: float | None = None  # harmonic (deg)
    ramp: float | None = None  # harmonic (periods), velocity (s)
    velocity: tuple[float, float] | None = None  # velocity (m/s)
    start: float | None = None  # velocity (s)
    stop: float | None = None  # velocity (s)


@dataclass(frozen=True, kw_only=True)
class Tank:
    length: float
    height: float
    lid: bool = False
    lid_velocity: float = 0.0
    motion: Motion | None = None


@dataclass(frozen=True, kw_only=True)
class Wall:
    """A wall body: a polyline (the fluid on its left from the first point to the
    last) or, closed, a polygon (a solid, the fluid outside it)."""

    name: str
    points: tuple[tuple[float, float], ...]
    closed: bool = False
    motion: Motion | None = None

    @property
    def length(self) -> float:
        """Arc length from the first point to the last (around, when closed)."""
        p = list(self.points) + ([self.points[0]] if self.closed else [])
        return sum(math.dist(p[k], p[k + 1]) for k in range(len(p) - 1))


@dataclass(frozen=True)
class Water:
    """A region of water: a rectangle x = (x0, x1), y = (y0, y1), or a polygon."""

    x: tuple[float, float] | None = None
    y: tuple[float, float] | None = None
    points: tuple[tuple[float, float], ...] | None = None

    @property
    def polygon(self) -> tuple[tuple[float, float], ...]:
        """The region's vertices (a rectangle's counter-clockwise from (x0, y0))."""
        if self.points is not None:
            return self.points
        (x0, x1), (y0, y1) = self.x, self.y
        return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))

    @property
    def top(self) -> float:
        return max(v[1] for v in self.polygon)

    @property
    def width(self) -> float:
        xs = [v[0] for v in self.polygon]
        return max(xs) - min(xs)

    @property
    def height(self) -> float:
        ys = [v[1] for v in self.polygon]
        return max(ys) - min(ys)

    @property
    def area(self) -> float:
        p = self.polygon
        return 0.5 * abs(sum(p[k][0] * p[k - 1][1] - p[k - 1][0] * p[k][1] for k in range(len(p))))


@dataclass(frozen=True, kw_only=True)
class Relaxation:
    pressure: float = 0.3
    velocity: float = 0.4
    position: float = 0.4


@dataclass(frozen=True, kw_only=True)
class Numerics:
    dx: float
    end_time: float
    h_over_dx: float = 2.5
    scheme: str = "implicit"
    operators: str = "consistent"
    weight: str = "paper"
    kernel: str = "quadratic"
    courant: float = DEFAULT_COURANT["implicit"]
    tolerance: float = 1.0e-3
    max_iterations: int = 50
    relaxation: Relaxation = field(default_factory=Relaxation)
    startup_length: float | None = None
    max_dt: float | None = None
    min_dt: float = 1.0e-8
    threads: int = 0
    wall_gradient: str = "linear"
    preconditioner: str = "lu"
    wall_condition: str = "momentum"
    disorder: float = 0.0
    seed: int = 0
    acceleration: str = "anderson"
    projections: int = 1
    viscous_step: str = "explicit"
    neighbour_skin: float = NEIGHBOUR_SKIN
    solver_tolerance: float = 1.0e-6

    @property
    def h(self) -> float:
        """Kernel support radius h = dx * h_over_dx."""
        return self.dx * self.h_over_dx


@dataclass(frozen=True, kw_only=True)
class Physics:
    artificial_viscosity: float = 0.2
    turbulence: str = "none"
    shifting: float = DEFAULT_SHIFTING["implicit"]
    smagorinsky: float = 0.10
    blending: float = 0.08
    wall_guard: bool = True
    walls: str = "free-slip"


@dataclass(frozen=True, kw_only=True)
class Surface:
    kernel_sum: float = 0.80
    lopsided: float = 0.25
    b2_norm: float = 14.0
    b1_det: float = 1.0e-6
    condition: str = "extrapolated"
    distance: float = 0.5
    contact_fraction: float = 0.5
    free_surface: bool = True


@dataclass(frozen=True, kw_only=True)
class Output:
    interval: float = 0.02
    checkpoint_steps: int = 500
    checkpoint_seconds: float = 600.0
    frames: tuple[float, ...] = ()


@dataclass(frozen=True)
class Probe:
    """A time-series probe; the keys that do not apply to its type are None."""

    type: str
    name: str
    x: float | None = None
    y: float | None = None
    wall: str | None = None
    range: tuple[float, float] | None = None


@dataclass(frozen=True, kw_only=True)
class Scene:
    name: str
    description: str = ""
    fluid: Fluid
    tank: Tank | None
    water: tuple[Water, ...]
    numerics: Numerics
    physics: Physics = field(default_factory=Physics)
    surface: Surface = field(default_factory=Surface)
    output: Output = field(default_factory=Output)
    probes: tuple[Probe, ...] = ()
    walls: tuple[Wall, ...] = ()
    validation: tuple["Comparison", ...] = ()

    @property
    def water_height(self) -> float:
        """Highest water level at t = 0: the top of the highest water region."""
        return max(w.top for w in self.water)

    @property
    def gravity_magnitude(self) -> float:
        return math.hypot(*self.fluid.gravity)

    @property
    def pressure_scale(self) -> float:
        """rho |g| water_height (Pa), the scale of the implicit-loop tolerance.

        Falls back to rho U_lid^2 when gravity is zero (cavity flows), and to rho
        (a unit velocity scale) when both are zero, so it is always > 0.
        """
        rho = self.fluid.density
        scale = rho * self.gravity_magnitude * self.water_height
        if scale > 0.0:
            return scale
        u = self.lid_velocity
        scale = rho * u * u
        return scale if scale > 0.0 else rho

    @property
    def lid_velocity(self) -> float:
        """The lid's velocity (0 without a tank or a moving lid)."""
        return self.tank.lid_velocity if self.tank is not None else 0.0

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x0, x1, y0, y1) of the tank and the wall bodies together."""
        pts = [v for w in self.walls for v in w.points]
        if self.tank is not None:
            pts += [(0.0, 0.0), (self.tank.length, self.tank.height)]
        xs, ys = [v[0] for v in pts], [v[1] for v in pts]
        return min(xs), max(xs), min(ys), max(ys)

    def body(self, name: str) -> Wall | None:
        """The [[walls]] body named ``name`` (None if there is none)."""
        return next((w for w in self.walls if w.name == name), None)

    @property
    def startup_length(self) -> float:
        """Length L of the start-up step dt = C dx / sqrt(2 g L).

        ``numerics.startup_length`` when given, else ``water_height``.
        """
        if self.numerics.startup_length is not None:
            return self.numerics.startup_length
        return self.water_height

    def to_dict(self) -> dict:
        """Plain dict (lists, no tuples; None-valued keys left out) that
        round-trips: ``parse_scene(scene.to_dict()) == scene``."""
        return _plain(self)


def _plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {}
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if value is not None:
                out[f.name] = _plain(value)
        return out
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    return obj


# --------------------------------------------------------------------------- #
# Value readers
# --------------------------------------------------------------------------- #

_MISSING: Any = object()


def _describe(value: Any) -> str:
    """Human description of a value, in TOML terms."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"boolean {'true' if value else 'false'}"
    if isinstance(value, int):
        if abs(value) < 10**30:
            return f"integer {value}"
        # str() of a huge int can itself fail (sys.get_int_max_str_digits)
        digits = int(abs(value).bit_length() * math.log10(2)) + 1
        return f"integer of about {digits} digits"
    if isinstance(value, float):
        return f"float {value!r}"
    if isinstance(value, str):
        text = repr(value)
        if len(text) > 60:
            text = text[:57] + "..."
        return f"string {text}"
    if isinstance(value, (list, tuple)):
        return f"array of length {len(value)}"
    if isinstance(value, dict):
        return "table"
    return type(value).__name__


def _fmt(x: float) -> str:
    return f"{x:g}"


def _quote_list(options: Iterable[str]) -> str:
    return ", ".join(repr(o) for o in options)


def _number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(key, f"expected a number, got {_describe(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise SceneError(key, f"number too large, got {_describe(value)}") from None
    if not math.isfinite(x):
        raise SceneError(key, f"expected a finite number, got {_describe(value)}")
    return x


def _integer(key: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SceneError(key, f"expected an integer, got {_describe(value)}")
    return int(value)


def _string(key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise SceneError(key, f"expected a string, got {_describe(value)}")
    return value


def _boolean(key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise SceneError(key, f"expected a boolean (true or false), got {_describe(value)}")
    return value


def _choice(key: str, value: Any, options: tuple[str, ...]) -> str:
    if not isinstance(value, str):
        raise SceneError(
            key, f"expected one of {_quote_list(options)}, got {_describe(value)}")
    if value not in options:
        hint = difflib.get_close_matches(value, options, n=1, cutoff=0.6)
        extra = f" (did you mean {hint[0]!r}?)" if hint else ""
        raise SceneError(key, f"{value!r} is not one of {_quote_list(options)}{extra}")
    return value


def _check_range(key: str, x: float, lo: float | None = None, hi: float | None = None,
                 lo_open: bool = False, hi_open: bool = False) -> float:
    bad = ((lo is not None and (x <= lo if lo_open else x < lo))
           or (hi is not None and (x >= hi if hi_open else x > hi)))
    if not bad:
        return x
    if lo is not None and hi is not None:
        interval = f"{'(' if lo_open else '['}{_fmt(lo)}, {_fmt(hi)}{')' if hi_open else ']'}"
        raise SceneError(key, f"must be in {interval}, got {_fmt(x)}")
    if lo is not None:
        raise SceneError(key, f"must be {'>' if lo_open else '>='} {_fmt(lo)}, got {_fmt(x)}")
    raise SceneError(key, f"must be {'<' if hi_open else '<='} {_fmt(hi)}, got {_fmt(x)}")


def _pair(key: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)):
        raise SceneError(key, f"expected an array of two numbers, got {_describe(value)}")
    if len(value) != 2:
        raise SceneError(
            key, f"expected an array of exactly two numbers, got {len(value)} element(s)")
    return (_number(f"{key}[0]", value[0]), _number(f"{key}[1]", value[1]))


def _interval(key: str, value: Any, lo_name: str = "a", hi_name: str = "b"
              ) -> tuple[float, float]:
    a, b = _pair(key, value)
    if not a < b:
        raise SceneError(
            key, f"expected [{lo_name}, {hi_name}] with {lo_name} < {hi_name}, "
                 f"got [{_fmt(a)}, {_fmt(b)}]")
    return a, b


class _Table:
    """One table of the scene: checks its type and its keys, then reads values."""

    def __init__(self, data: Any, key: str, schema: str) -> None:
        if not isinstance(data, dict):
            problem = f"expected a table, got {_describe(data)}"
            raise SceneError(key, problem if key else f"scene: {problem}")
        self.data = data
        self.key = key
        self.schema = schema
        known = _KNOWN_KEYS[schema]
        for k in data:
            if k not in known:
                raise SceneError(self.sub(str(k)), _unknown_key_problem(str(k), schema))

    def sub(self, name: str) -> str:
        return f"{self.key}.{name}" if self.key else name

    def raw(self, name: str, default: Any = _MISSING, nullable: bool = False) -> Any:
        value = self.data.get(name, _MISSING)
        if nullable and value is None:
            value = _MISSING
        if value is _MISSING:
            if default is _MISSING:
                raise SceneError(self.sub(name), "required key is missing")
            return default
        return value

    def number(self, name: str, default: Any = _MISSING, *, nullable: bool = False,
               lo: float | None = None, hi: float | None = None,
               lo_open: bool = False, hi_open: bool = False) -> Any:
        value = self.raw(name, default, nullable)
        if value is None and nullable:
            return None
        x = _number(self.sub(name), value)
        return _check_range(self.sub(name), x, lo, hi, lo_open, hi_open)

    def integer(self, name: str, default: Any = _MISSING, *, lo: int | None = None) -> int:
        n = _integer(self.sub(name), self.raw(name, default))
        if lo is not None and n < lo:
            shown = str(n) if abs(n) < 10**30 else ("a huge negative number" if n < 0 else "a huge number")
            raise SceneError(self.sub(name), f"must be an integer >= {lo}, got {shown}")
        return n

    def string(self, name: str, default: Any = _MISSING) -> str:
        return _string(self.sub(name), self.raw(name, default))

    def boolean(self, name: str, default: Any = _MISSING) -> bool:
        return _boolean(self.sub(name), self.raw(name, default))

    def choice(self, name: str, options: tuple[str, ...], default: Any = _MISSING) -> str:
        return _choice(self.sub(name), self.raw(name, default), options)

    def table(self, name: str, schema: str) -> "_Table":
        return _Table(self.raw(name, {}), self.sub(name), schema)


def _unknown_key_problem(name: str, schema: str) -> str:
    known = _KNOWN_KEYS[schema]
    elsewhere = [_display_path(s, name) for s, keys in _KNOWN_KEYS.items()
                 if s != schema and "[]" not in s and name in keys]
    if elsewhere:
        return f"unknown key here (did you mean {elsewhere[0]!r}?)"
    hint = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
    if hint:
        return f"unknown key (did you mean {_display_path(schema, hint[0])!r}?)"
    return f"unknown key; allowed keys: {', '.join(known)}"


def _display_path(schema: str, name: str) -> str:
    prefix = schema.replace("[]", "[i]")
    return f"{prefix}.{name}" if prefix else name


# --------------------------------------------------------------------------- #
# parse_scene
# --------------------------------------------------------------------------- #


def parse_scene(raw: Mapping[str, Any], base: str | os.PathLike | None = None) -> Scene:
    """Validate a scene dict (as read from TOML, or from ``Scene.to_dict()``); a motion
    table's file is found relative to ``base`` (the scene file's folder; None: the
    working directory).

    Raises :class:`SceneError` naming the first offending key.
    """
    try:
        return _parse(raw, Path(base) if base is not None else Path.cwd())
    except RecursionError:
        raise SceneError("", "scene is nested too deeply") from None


def _parse(raw: Any, base: Path) -> Scene:
    top = _Table(raw, "", "")

    name = top.string("name")
    if not name.strip():
        raise SceneError("name", "must be a non-empty string")
    if any(c in name for c in "/\\") or any(ord(c) < 32 for c in name):
        raise SceneError("name", f"must not contain path separators or control "
                                 f"characters, got {name!r}")
    description = top.string("description", "")

    fluid = _parse_fluid(top.table("fluid", "fluid"))
    numerics = _parse_numerics(top.table("numerics", "numerics"))
    walls = _parse_walls(top.raw("walls", []), numerics.dx, base)
    if "tank" in top.data or not walls:
        tank = _parse_tank(top.table("tank", "tank"), base)
    else:
        tank = None
    if walls and tank is not None and tank.lid_velocity != 0.0:
        raise SceneError("walls", "a moving lid's tank takes no [[walls]] bodies")
    if any(w.motion is not None for w in walls):
        _check_motion_paths(tank, walls, numerics.end_time)
    water = _parse_water(top.raw("water", None), tank, numerics.dx)
    _check_size(tank, walls, water, numerics)
    if walls or any(w.points is not None for w in water):
        _check_water_fits(tank, walls, water, numerics.dx)
    surface = _parse_surface(top.table("surface", "surface"))
    # a moving lid drives the fluid through the viscous terms: its walls are no-slip
    free_slip = surface.free_surface and (tank is None or tank.lid_velocity == 0.0)
    physics = _parse_physics(top.table("physics", "physics"), numerics.scheme, free_slip)
    if not surface.free_surface:
        _check_closed_full(tank, water)
    output = _parse_output(top.table("output", "output"), numerics.end_time)
    probes = _parse_probes(top.raw("probes", []), tank, walls, numerics.h)
    names = _scale_values(water, fluid, numerics)
    validation = _parse_validation(top.raw("validation", None, nullable=True), probes, names)

    return Scene(name=name, description=description, fluid=fluid, tank=tank,
                 water=water, numerics=numerics, physics=physics, surface=surface,
                 output=output, probes=probes, walls=walls, validation=validation)


def _parse_fluid(t: _Table) -> Fluid:
    return Fluid(
        density=t.number("density", lo=0.0, lo_open=True),
        viscosity=t.number("viscosity", 1.0e-6, lo=0.0),
        gravity=_pair(t.sub("gravity"), t.raw("gravity", [0.0, -9.81])),
    )


def _parse_tank(t: _Table, base: Path) -> Tank:
    length = t.number("length", lo=0.0, lo_open=True)
    height = t.number("height", lo=0.0, lo_open=True)
    lid = t.boolean("lid", False)
    lid_velocity = t.number("lid_velocity", 0.0)
    if lid_velocity != 0.0 and not lid:
        raise SceneError(t.sub("lid_velocity"),
                         f"{_fmt(lid_velocity)} needs a lid: set tank.lid = true "
                         f"or tank.lid_velocity = 0")
    motion = _parse_motion(t.table("motion", "tank.motion"), base) if "motion" in t.data else None
    return Tank(length=length, height=height, lid=lid, lid_velocity=lid_velocity, motion=motion)


def _points(key: str, value: Any, closed: bool, dx: float, what: str) -> tuple[tuple[float, float], ...]:
    """The vertices of a polyline or polygon: each a pair of finite numbers, at least
    2 (3 when closed), no segment shorter than dx / 2, no two segments crossing."""
    if not isinstance(value, (list, tuple)):
        raise SceneError(key, f"expected an array of [x, y] points, got {_describe(value)}")
    least = 3 if closed else 2
    if len(value) < least:
        raise SceneError(key, f"{what} needs at least {least} points, got {len(value)}")
    pts = tuple(_pair(f"{key}[{k}]", v) for k, v in enumerate(value))
    count = len(pts) if closed else len(pts) - 1
    for k in range(count):
        a, b = pts[k], pts[(k + 1) % len(pts)]
        if math.dist(a, b) < 0.5 * dx * (1.0 - 1e-9):
            raise SceneError(f"{key}[{k}]", f"the segment from point {k} ({_fmt(a[0])}, {_fmt(a[1])}) to point "
                                            f"{(k + 1) % len(pts)} ({_fmt(b[0])}, {_fmt(b[1])}) is "
                                            f"{_fmt(math.dist(a, b))} m long, shorter than numerics.dx / 2 = "
                                            f"{_fmt(0.5 * dx)} m")
    from .walls import self_intersection
    crossing = self_intersection(pts, closed)
    if crossing is not None:
        i, j = crossing
        raise SceneError(f"{key}[{j}]", f"the {what} crosses itself: the segment from point {j} to point "
                                        f"{(j + 1) % len(pts)} meets the segment from point {i} to point "
                                        f"{(i + 1) % len(pts)}")
    return pts


def _parse_walls(value: Any, dx: float, base: Path) -> tuple[Wall, ...]:
    if not isinstance(value, (list, tuple)):
        raise SceneError("walls", f"expected an array of tables ([[walls]] with name and points), "
                                  f"got {_describe(value)}")
    walls: list[Wall] = []
    names: dict[str, int] = {}
    for i, item in enumerate(value):
        t = _Table(item, f"walls[{i}]", "walls[]")
        name = t.string("name")
        if not name.strip() or any(c in ',"' or ord(c) < 32 or ord(c) == 127 for c in name):
            raise SceneError(t.sub("name"), f"{name!r} must be a non-empty string without commas, double quotes or "
                                            f"control characters (it names probes.csv columns)")
        if name in TANK_WALLS:
            raise SceneError(t.sub("name"), f"{name!r} names a wall of [tank]; a body takes another name")
        if name in names:
            raise SceneError(t.sub("name"), f"{name!r} is already the name of walls[{names[name]}]; names must be "
                                            f"unique")
        names[name] = i
        closed = t.boolean("closed", False)
        what = "polygon" if closed else "polyline"
        points = _points(t.sub("points"), t.raw("points"), closed, dx, what)
        if closed:
            _check_solid_thickness(t.sub("points"), points, dx)
        motion = _parse_motion(t.table("motion", "walls[].motion"), base) if "motion" in t.data else None
        walls.append(Wall(name=name, points=points, closed=closed, motion=motion))
    return tuple(walls)


def _parse_motion(t: _Table, base: Path) -> Motion:
    """A ``motion`` table: its type's keys checked, a table file read and checked."""
    mtype = t.choice("type", MOTION_TYPES)
    allowed = MOTION_TYPE_KEYS[mtype]
    for k in t.data:
        if k != "type" and k not in allowed:
            raise SceneError(t.sub(k), f"not a key of a {mtype!r} motion; its keys: {', '.join(allowed)}")
    if mtype == "table":
        return Motion(type=mtype, file=_motion_table(t, base), pivot=_pair(t.sub("pivot"), t.raw("pivot", [0.0, 0.0])))
    if mtype == "harmonic":
        return Motion(type=mtype, amplitude=_pair(t.sub("amplitude"), t.raw("amplitude", [0.0, 0.0])),
                      angle_amplitude=t.number("angle_amplitude", 0.0),
                      period=t.number("period", lo=0.0, lo_open=True), phase=t.number("phase", 0.0),
                      ramp=t.number("ramp", 0.0, lo=0.0), pivot=_pair(t.sub("pivot"), t.raw("pivot", [0.0, 0.0])))
    start = t.number("start", 0.0, lo=0.0)
    ramp = t.number("ramp", lo=0.0, lo_open=True)
    stop = t.number("stop")
    if stop < start + 2.0 * ramp:
        raise SceneError(t.sub("stop"), f"must be >= start + 2 ramp = {_fmt(start + 2.0 * ramp)} (the speed "
                                        f"rises over one ramp and falls over another), got {_fmt(stop)}")
    return Motion(type=mtype, velocity=_pair(t.sub("velocity"), t.raw("velocity")), start=start, stop=stop,
                  ramp=ramp)


def _check_motion_paths(tank: Tank | None, walls: tuple[Wall, ...], end_time: float, samples: int = 201) -> None:
    """A moving body must start inside the tank (where its motion puts it at t = 0) and
    not pass through another body or the tank's walls: its segments, placed by its
    motion at ``samples`` times over [0, end_time], cross no other wall's segment
    (touching, as a gate standing on the bed, is allowed)."""
    import numpy as np

    from .motion import kinematics
    from .walls import crossing_pairs

    def edges(points, closed):
        p = np.asarray(points, dtype=float)
        q = np.roll(p, -1, axis=0) if closed else p[1:]
        return (p if closed else p[:-1]), q

    fixed = []
    if tank is not None:
        corners = [(0.0, tank.height), (0.0, 0.0), (tank.length, 0.0), (tank.length, tank.height)]
        fixed.append(("the tank", *edges(corners + ([(0.0, tank.height)] if tank.lid else []), False)))
    if tank is not None:  # where the motion puts a body at t = 0
        tol = GEOMETRY_RTOL * max(tank.length, tank.height)
        for i, w in enumerate(walls):
            if w.motion is None:
                continue
            p = kinematics(w.motion, 0.0).position(np.asarray(w.points, dtype=float))
            top = tank.height if tank.lid else np.inf
            if not np.all((p[:, 0] >= -tol) & (p[:, 0] <= tank.length + tol) & (p[:, 1] >= -tol) & (p[:, 1] <= top + tol)):
                raise SceneError(f"walls[{i}].motion", f"puts {w.name!r} outside the tank at t = 0")
    for t in np.linspace(0.0, end_time, samples):
        placed = [(w.name, *edges(w.points if w.motion is None else kinematics(w.motion, t).position(np.asarray(
            w.points, dtype=float)), w.closed)) for w in walls]
        for i, w in enumerate(walls):
            if w.motion is None:
                continue
            _, a0, a1 = placed[i]
            for name, b0, b1 in fixed + [pl for j, pl in enumerate(placed) if j != i]:
                if len(crossing_pairs(a0, a1, b0, b1)):
                    raise SceneError(f"walls[{i}].motion", f"moves {w.name!r} through "
                                     f"{'the tank' if name == 'the tank' else repr(name)} at t = {t:.4g} s "
                                     f"(before end_time = {_fmt(end_time)})")


def _motion_table(t: _Table, base: Path) -> str:
    """The absolute path of a motion table (relative to the scene file's folder),
    checked: readable, at least 2 rows of 4 finite numbers, times increasing."""
    import numpy as np

    from .motion import TABLE_COLUMNS, read_table

    key = t.sub("file")
    name = _string(key, t.raw("file"))
    path = (base / name).resolve()
    try:
        rows = read_table(path)
    except OSError as exc:
        raise SceneError(key, f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise SceneError(key, f"{str(path)!r}: {exc}") from None
    if rows.shape[0] < 2:
        raise SceneError(key, f"{str(path)!r} has {rows.shape[0]} row(s) of numbers; a motion table needs at least "
                              f"2 ({', '.join(TABLE_COLUMNS)})")
    bad = ~np.isfinite(rows).all(axis=1)
    if bad.any():
        raise SceneError(key, f"{str(path)!r}: row {int(np.argmax(bad)) + 1} is not finite (NaN or infinite)")
    back = np.flatnonzero(np.diff(rows[:, 0]) <= 0.0)
    if back.size:
        i = int(back[0]) + 1
        raise SceneError(key, f"{str(path)!r}: the times must increase; row {i + 1} (t = {_fmt(rows[i, 0])}) "
                              f"does not follow row {i} (t = {_fmt(rows[i - 1, 0])})")
    return str(path)


def _check_solid_thickness(key: str, points: tuple[tuple[float, float], ...], dx: float) -> None:
    """A solid needs room for its wall layer: no vertex closer than dx to a segment of
    the polygon that does not end at it."""
    n = len(points)
    for k, v in enumerate(points):
        for s in range(n):
            if s == k or (s + 1) % n == k:
                continue
            a, b = points[s], points[(s + 1) % n]
            ex, ey = b[0] - a[0], b[1] - a[1]
            t = ((v[0] - a[0]) * ex + (v[1] - a[1]) * ey) / (ex * ex + ey * ey)
            t = min(max(t, 0.0), 1.0)
            d = math.dist(v, (a[0] + t * ex, a[1] + t * ey))
            if d < dx * (1.0 - 1e-9):
                raise SceneError(f"{key}[{k}]", f"the solid is thinner than numerics.dx = {_fmt(dx)} m at point {k} "
                                                f"({_fmt(v[0])}, {_fmt(v[1])}): {_fmt(d)} m from the segment from "
                                                f"point {s} to point {(s + 1) % n}, no wall layer fits")


def _check_water_fits(tank: Tank | None, walls: tuple[Wall, ...], water: tuple[Water, ...], dx: float) -> None:
    """Each water region must put fluid particles on the fluid side of the walls."""
    from .particles import fill_water
    from .walls import segments_of
    from .domain import TankDomain
    segments = segments_of([(w.points, w.closed) for w in walls])
    domain = TankDomain.of(tank) if tank is not None else None
    for i, w in enumerate(water):
        if len(fill_water([w], dx, segments, domain)) == 0:
            raise SceneError(f"water[{i}]", "holds no fluid particle: it lies outside the walls or inside a solid "
                                            "(fluid fills the water's lattice cells on the fluid side of every "
                                            "body, at least numerics.dx / 2 from the walls)")
    if tank is None:
        _check_closed_below(walls, water, fill_water(water, dx, segments, None), segments, dx)


def _check_closed_below(walls: tuple[Wall, ...], water: tuple[Water, ...], fluid, segments, dx: float) -> None:
    """Without a [tank] the bodies must hold the water: on a grid of spacing dx/2, the
    cells clear of every wall (more than dx/2 from each segment) reached from the water
    without rising above its top must not reach the sides or the bottom of a box around
    the walls (water that rises over a rim spills: that is not a leak)."""
    import numpy as np
    from scipy import ndimage

    pts = np.array([v for w in walls for v in w.points])
    step = 0.5 * dx
    lo = pts.min(axis=0) - 4 * step
    hi = np.array([pts[:, 0].max() + 4 * step, max(w.top for w in water) + dx])
    nx, ny = (np.floor((hi - lo) / step).astype(int) + 1)
    if nx * ny > 4e7:
        return  # (a grid this fine costs more than the run's first steps: left to the run's blow-up test)
    X, Y = np.meshgrid(lo[0] + step * np.arange(nx), lo[1] + step * np.arange(ny), indexing="ij")
    near = np.zeros(X.shape, dtype=bool)
    for a, b in zip(segments.a, segments.b):
        e = b - a
        t = np.clip(((X - a[0]) * e[0] + (Y - a[1]) * e[1]) / (e @ e), 0.0, 1.0)
        near |= np.hypot(X - a[0] - t * e[0], Y - a[1] - t * e[1]) <= 0.5 * dx
    labels, _ = ndimage.label(~near)
    cells = np.rint((fluid - lo) / step).astype(int)
    inside = (cells[:, 0] >= 0) & (cells[:, 0] < nx) & (cells[:, 1] >= 0) & (cells[:, 1] < ny)
    wet = np.unique(labels[cells[inside, 0], cells[inside, 1]])
    wet = wet[wet > 0]
    border = np.zeros(X.shape, dtype=bool)
    border[0, :] = border[-1, :] = border[:, 0] = True
    leak = np.isin(labels, wet) & border
    if leak.any():
        i, j = np.argwhere(leak)[0]
        raise SceneError("walls", f"the fluid can leak out between the bodies: from the water a path clear of "
                                  f"every wall, never above the water's top, reaches ({_fmt(X[i, j])}, "
                                  f"{_fmt(Y[i, j])}), outside them; the bodies must meet (or add a [tank])")


def _default_solver_tolerance(scheme, tolerance):
    if scheme == "explicit":
        return EXPLICIT_SOLVER_TOLERANCE
    return min(SOLVE_OF_LOOP_TOLERANCE * tolerance, 1.0e-3)  # (the key's upper bound)


def _parse_numerics(t: _Table) -> Numerics:
    dx = t.number("dx", lo=0.0, lo_open=True)
    end_time = t.number("end_time", lo=0.0, lo_open=True)
    h_over_dx = t.number("h_over_dx", 2.5, lo=1.2, hi=5.0)
    scheme = t.choice("scheme", SCHEMES, "implicit")
    operators = t.choice("operators", OPERATORS, "consistent")
    weight = t.choice("weight", WEIGHTS, "paper")
    kernel = t.choice("kernel", KERNELS, "quadratic")
    courant = t.number("courant", DEFAULT_COURANT[scheme], lo=0.0, hi=2.0, lo_open=True)
    tolerance = t.number("tolerance", 1.0e-3, lo=0.0, lo_open=True)
    max_iterations = t.integer("max_iterations", 50, lo=1)

    r = t.table("relaxation", "numerics.relaxation")
    relaxation = Relaxation(
        pressure=r.number("pressure", 0.3, lo=0.0, hi=1.0, lo_open=True),
        velocity=r.number("velocity", 0.4, lo=0.0, hi=1.0, lo_open=True),
        position=r.number("position", 0.4, lo=0.0, hi=1.0, lo_open=True),
    )

    startup_length = t.number("startup_length", None, nullable=True, lo=0.0, lo_open=True)
    max_dt = t.number("max_dt", None, nullable=True, lo=0.0, lo_open=True)
    min_dt = t.number("min_dt", 1.0e-8, lo=0.0, lo_open=True)
    if max_dt is not None and min_dt > max_dt:
        raise SceneError(t.sub("min_dt"), f"{_fmt(min_dt)} must be <= numerics.max_dt "
                                          f"= {_fmt(max_dt)}")
    threads = t.integer("threads", 0, lo=0)
    wall_gradient = t.choice("wall_gradient", WALL_GRADIENTS, "linear")
    preconditioner = t.choice("preconditioner", PRECONDITIONERS, "lu")
    wall_condition = t.choice("wall_condition", WALL_CONDITIONS, "momentum")
    disorder = t.number("disorder", 0.0, lo=0.0, hi=0.45)
    seed = t.integer("seed", 0, lo=0)
    acceleration = t.choice("acceleration", ACCELERATIONS, "anderson")
    projections = t.integer("projections", 1, lo=1)
    viscous_step = t.choice("viscous_step", VISCOUS_STEPS, "explicit")
    neighbour_skin = t.number("neighbour_skin", NEIGHBOUR_SKIN, lo=0.0, hi=5.0)
    solver_tolerance = t.number("solver_tolerance", _default_solver_tolerance(scheme, tolerance),
                                lo=0.0, hi=1.0e-3, lo_open=True)
    return Numerics(dx=dx, end_time=end_time, h_over_dx=h_over_dx, scheme=scheme,
                    operators=operators, weight=weight, kernel=kernel, courant=courant,
                    tolerance=tolerance, max_iterations=max_iterations,
                    relaxation=relaxation, startup_length=startup_length,
                    max_dt=max_dt, min_dt=min_dt, threads=threads,
                    wall_gradient=wall_gradient, preconditioner=preconditioner,
                    wall_condition=wall_condition, disorder=disorder, seed=seed,
                    acceleration=acceleration,
                    projections=projections, viscous_step=viscous_step,
                    neighbour_skin=neighbour_skin, solver_tolerance=solver_tolerance)


def _parse_water(value: Any, tank: Tank | None, dx: float) -> tuple[Water, ...]:
    if value is None:
        raise SceneError("water", "at least one [[water]] region is required")
    if not isinstance(value, (list, tuple)):
        raise SceneError("water", f"expected an array of tables ([[water]] with x and y, or points), "
                                  f"got {_describe(value)}")
    if len(value) == 0:
        raise SceneError("water", "at least one [[water]] region is required")
    rects: list[Water] = []
    for i, item in enumerate(value):
        t = _Table(item, f"water[{i}]", "water[]")
        if t.data.get("points") is not None:
            for k in ("x", "y"):
                if t.data.get(k) is not None:
                    raise SceneError(t.sub(k), "a water region takes points or x and y, not both")
            rects.append(Water(points=_points(t.sub("points"), t.data["points"], True, dx, "polygon")))
            continue
        x = _interval(t.sub("x"), t.raw("x"), "x0", "x1")
        y = _interval(t.sub("y"), t.raw("y"), "y0", "y1")
        rect = Water(x=x, y=y)
        if tank is None:
            rects.append(rect)
            continue
        tol_x = GEOMETRY_RTOL * tank.length
        tol_y = GEOMETRY_RTOL * tank.height
        if x[0] < -tol_x or x[1] > tank.length + tol_x:
            raise SceneError(t.sub("x"), f"[{_fmt(x[0])}, {_fmt(x[1])}] is outside the tank: "
                                         f"need 0 <= x0 < x1 <= tank.length = "
                                         f"{_fmt(tank.length)}")
        if y[0] < -tol_y or y[1] > tank.height + tol_y:
            raise SceneError(t.sub("y"), f"[{_fmt(y[0])}, {_fmt(y[1])}] is outside the tank: "
                                         f"need 0 <= y0 < y1 <= tank.height = "
                                         f"{_fmt(tank.height)}")
        for side, lo_hi in (("x", x), ("y", y)):
            count = (lo_hi[1] - lo_hi[0]) / dx
            if count < MIN_PARTICLES_ACROSS * (1.0 - 1e-9):
                raise SceneError(
                    "numerics.dx",
                    f"{_fmt(dx)} gives only {count:.3g} particles across water[{i}].{side} "
                    f"= [{_fmt(lo_hi[0])}, {_fmt(lo_hi[1])}]; need at least "
                    f"{MIN_PARTICLES_ACROSS} (dx <= {_fmt((lo_hi[1] - lo_hi[0]) / MIN_PARTICLES_ACROSS)})")
        for j, other in enumerate(rects):
            if other.points is not None:
                continue
            ox = min(x[1], other.x[1]) - max(x[0], other.x[0])
            oy = min(y[1], other.y[1]) - max(y[0], other.y[0])
            if ox > tol_x and oy > tol_y:
                raise SceneError(f"water[{i}]", f"overlaps water[{j}] (overlap "
                                                f"{_fmt(ox)} m x {_fmt(oy)} m)")
        rects.append(rect)
    return tuple(rects)


def _parse_physics(t: _Table, scheme: str, free_slip: bool) -> Physics:
    return Physics(
        artificial_viscosity=t.number("artificial_viscosity", 0.2, lo=0.0),
        turbulence=t.choice("turbulence", TURBULENCE_MODELS, "none"),
        shifting=t.number("shifting", DEFAULT_SHIFTING[scheme], lo=0.0, hi=0.5),
        smagorinsky=t.number("smagorinsky", 0.10, lo=0.0),
        blending=t.number("blending", 0.08, lo=0.0, lo_open=True),
        wall_guard=t.boolean("wall_guard", True),
        walls=t.choice("walls", WALL_MODES, "free-slip" if free_slip else "no-slip"),
    )


def _parse_surface(t: _Table) -> Surface:
    return Surface(
        kernel_sum=t.number("kernel_sum", 0.80, lo=0.0, lo_open=True),
        lopsided=t.number("lopsided", 0.25, lo=0.0, lo_open=True),
        b2_norm=t.number("b2_norm", 14.0, lo=0.0, lo_open=True),
        b1_det=t.number("b1_det", 1.0e-6, lo=0.0, lo_open=True),
        condition=t.choice("condition", SURFACE_CONDITIONS, "extrapolated"),
        distance=t.number("distance", 0.5, lo=0.0, hi=2.0, lo_open=True),
        contact_fraction=t.number("contact_fraction", 0.5, lo=0.0, hi=1.0),
        free_surface=t.boolean("free_surface", True),
    )


def _check_closed_full(tank: Tank, water: tuple[Water, ...]) -> None:
    """surface.free_surface = false needs a closed tank that the water fills."""
    if tank is None or not tank.lid:
        raise SceneError("surface.free_surface", "false needs a closed tank: set tank.lid = true "
                                                 "(an open tank has a free surface)")
    area = sum(w.area for w in water)
    if abs(area - tank.length * tank.height) > 1e-9 * tank.length * tank.height:
        raise SceneError("surface.free_surface",
                         f"false needs the water to fill the tank: the [[water]] rectangles cover "
                         f"{_fmt(area)} m^2 of {_fmt(tank.length * tank.height)} m^2")


def _parse_output(t: _Table, end_time: float) -> Output:
    interval = t.number("interval", end_time / DEFAULT_OUTPUTS_PER_RUN, lo=0.0, lo_open=True)
    checkpoint_steps = t.integer("checkpoint_steps", 500, lo=0)
    checkpoint_seconds = t.number("checkpoint_seconds", 600.0, lo=0.0)
    frames_raw = t.raw("frames", [])
    if not isinstance(frames_raw, (list, tuple)):
        raise SceneError(t.sub("frames"), f"expected an array of times, got "
                                          f"{_describe(frames_raw)}")
    frames = []
    for j, v in enumerate(frames_raw):
        key = f"{t.sub('frames')}[{j}]"
        frames.append(_check_range(key, _number(key, v), lo=0.0))
    return Output(interval=interval, checkpoint_steps=checkpoint_steps,
                  checkpoint_seconds=checkpoint_seconds,
                  frames=tuple(sorted(set(frames))))


def _wall_length(wall: str, tank: Tank) -> float:
    return tank.length if wall == "bottom" else tank.height


def probe_columns(probe: Probe) -> tuple[str, ...]:
    """The probes.csv columns of a probe: its name, or NAME_fx, NAME_fy and NAME_mz of
    the body a force probe reads."""
    if probe.type == "force":
        return tuple(f"{probe.wall}_{c}" for c in ("fx", "fy", "mz"))
    return (probe.name,)


def _parse_probes(value: Any, tank: Tank | None, walls: tuple[Wall, ...], h: float) -> tuple[Probe, ...]:
    if not isinstance(value, (list, tuple)):
        raise SceneError("probes", f"expected an array of tables ([[probes]]), got "
                                   f"{_describe(value)}")
    pts = [v for w in walls for v in w.points]
    if tank is not None:
        pts += [(0.0, 0.0), (tank.length, tank.height)]
    x_lo, x_hi = min(v[0] for v in pts), max(v[0] for v in pts)
    y_lo, y_hi = min(v[1] for v in pts), max(v[1] for v in pts)
    tol_x = GEOMETRY_RTOL * (x_hi - x_lo)
    tol_y = GEOMETRY_RTOL * (y_hi - y_lo)
    bodies = {w.name: w for w in walls}
    region = ("the tank" if not walls else "the walls' bounds")
    columns: dict[str, int] = {}
    probes: list[Probe] = []
    names: dict[str, int] = {}
    for i, item in enumerate(value):
        t = _Table(item, f"probes[{i}]", "probes[]")
        ptype = t.choice("type", PROBE_TYPES)
        # a force probe's columns carry its body's name; so does its default name
        wall_name = t.data.get("wall")
        default = f"{wall_name}_force" if ptype == "force" and isinstance(wall_name, str) else ptype
        name = t.string("name", default)
        if not name.strip():
            raise SceneError(t.sub("name"), "must be a non-empty string")
        if any(c in ',"' or ord(c) < 32 or ord(c) == 127 for c in name):
            raise SceneError(t.sub("name"), f"{name!r} must not contain commas, double "
                                            f"quotes or control characters (it is a CSV "
                                            f"column name)")
        if name.strip().lower() == "time":
            raise SceneError(t.sub("name"), f"{name!r} is reserved for the time column")
        if name in names:
            raise SceneError(t.sub("name"), f"{name!r} is already the name of "
                                            f"probes[{names[name]}]; names must be unique")
        names[name] = i

        wanted = _PROBE_EXTRA_KEYS[ptype]
        for k in ("x", "y", "wall", "range"):
            if k not in wanted and t.data.get(k) is not None:
                takes = ", ".join(("type", "name") + wanted)
                raise SceneError(t.sub(k), f"not used by a {ptype!r} probe "
                                           f"(its keys: {takes})")
        x = y = wall = rng = None
        if ptype == "height":
            x = t.number("x", nullable=True)
            if not x_lo < x < x_hi:
                bound = f"{_fmt(x_lo)} < x < {_fmt(x_hi)}" if walls else f"0 < x < tank.length = {_fmt(x_hi)}"
                raise SceneError(t.sub("x"), f"{_fmt(x)} is outside {region}: need {bound}")
        elif ptype == "depth" and tank is None:
            x = t.number("x", nullable=True)
            if not x_lo <= x <= x_hi:
                raise SceneError(t.sub("x"), f"{_fmt(x)} is outside {region}: need "
                                             f"{_fmt(x_lo)} <= x <= {_fmt(x_hi)}")
        elif ptype == "depth":  # the kernel's whole support on the fluid's side of the walls
            x = t.number("x", nullable=True)
            if not h - tol_x <= x <= tank.length - h + tol_x:
                raise SceneError(t.sub("x"), f"{_fmt(x)} is within the kernel's support of a side wall: "
                                             f"need h <= x <= tank.length - h, {_fmt(h)} <= x <= "
                                             f"{_fmt(tank.length - h)} (h = numerics.dx * numerics.h_over_dx)")
        elif ptype == "pressure":
            x = t.number("x", nullable=True)
            y = t.number("y", nullable=True)
            if not x_lo - tol_x <= x <= x_hi + tol_x:
                bound = f"{_fmt(x_lo)} <= x <= {_fmt(x_hi)}" if walls else f"0 <= x <= tank.length = {_fmt(x_hi)}"
                raise SceneError(t.sub("x"), f"{_fmt(x)} is outside {region}: need {bound}")
            if not y_lo - tol_y <= y <= y_hi + tol_y:
                bound = f"{_fmt(y_lo)} <= y <= {_fmt(y_hi)}" if walls else f"0 <= y <= tank.height = {_fmt(y_hi)}"
                raise SceneError(t.sub("y"), f"{_fmt(y)} is outside {region}: need {bound}")
        elif ptype == "wall_pressure":
            options = (WALLS if tank is not None else ()) + tuple(bodies)
            wall = _choice(t.sub("wall"), t.raw("wall", nullable=True), options)
            rng = _interval(t.sub("range"), t.raw("range", nullable=True))
            if wall in bodies:
                length, what = bodies[wall].length, f"the length of body {wall!r}"
            else:
                length = _wall_length(wall, tank)
                what = "tank.length" if wall == "bottom" else "tank.height"
            tol = GEOMETRY_RTOL * length
            if rng[0] < -tol or rng[1] > length + tol:
                raise SceneError(
                    t.sub("range"),
                    f"[{_fmt(rng[0])}, {_fmt(rng[1])}] is outside the {wall} wall: need "
                    f"0 <= a < b <= {what} = {_fmt(length)} (m along the wall)")
        elif ptype == "force":
            if not bodies:
                raise SceneError(t.sub("wall"), "a force probe reads a [[walls]] body, and the scene has none")
            wall = _choice(t.sub("wall"), t.raw("wall", nullable=True), tuple(bodies))
        probe = Probe(ptype, name, x=x, y=y, wall=wall, range=rng)
        for column in probe_columns(probe):
            if column.strip().lower() == "time" or column in columns:
                raise SceneError(t.sub("name"), f"probes.csv column {column!r} is already taken (by "
                                                f"probes[{columns.get(column, i)}] or the time column)")
            columns[column] = i
        probes.append(probe)
    return tuple(probes)


# [[validation]]: comparisons of the scene's probes with data files (relative to the
# repository's data/ folder, or $SPH_DATA), each with its scales and the measures wanted
# (computed by sph.validation).  A measure type's options: (name, kind, default), kind
# "number" (any), "positive", "interval" ([a, b], a < b) or "span" ([a, b], a <= b),
# default _MISSING for a required option and None for an optional one.
MEASURE_TYPES: dict[str, tuple[tuple[str, str, Any], ...]] = {
    "rms": (("upto", "number", None),),
    "max_relative": (("upto", "number", None),),
    "window_rms": (("window", "interval", _MISSING), ("step", "positive", 0.01)),
    "lead": (("upto", "number", None),),
    "best_delay": (("upto", "number", None), ("delays", "span", _MISSING), ("step", "positive", 0.01)),
    "arrival": (("level", "number", _MISSING), ("hold", "nonnegative", 0.0), ("after", "number", None),
                ("baseline", "interval", None)),
    "mean": (("window", "interval", _MISSING),),
    "peak": (("window", "interval", _MISSING), ("from_level", "number", None)),
    "noise": (("width", "positive", 0.2),),
}
#: the measure types that compare with a band of several data files (the others need one)
BAND_MEASURES = ("arrival", "mean", "peak", "noise")
#: the names a scale expression may use: the scene's water height H (m), |g| (m/s^2),
#: the density rho (kg/m^3) and the particle spacing dx (m)
SCALE_NAMES = ("H", "g", "rho", "dx")


@dataclass(frozen=True, kw_only=True)
class DataSeries:
    """A data file and how to read it: t = time_scale * (its first column) - time_offset
    [s], the value = value_scale * (its second column) in the probe's SI unit; read
    through a box-mean sensor of time resolution ``sensor`` (in the comparison's time
    unit, 0: as it is)."""

    file: str
    time_scale: float | str = 1.0
    time_offset: float | tuple[float, float] = 0.0
    value_scale: float | str = 1.0
    sensor: float = 0.0


@dataclass(frozen=True, kw_only=True)
class Measure:
    """One measure of a comparison (MEASURE_TYPES); the options that do not apply are None."""

    type: str
    key: str
    upto: float | None = None
    window: tuple[float, float] | None = None
    step: float | None = None
    delays: tuple[float, float] | None = None
    level: float | None = None
    hold: float | None = None
    after: float | None = None
    baseline: tuple[float, float] | None = None
    from_level: float | None = None
    width: float | None = None


@dataclass(frozen=True, kw_only=True)
class Comparison:
    """A probes.csv column against one data file, or against the band of several."""

    probe: str
    data: tuple[DataSeries, ...]
    measures: tuple[Measure, ...]
    name: str = ""
    label: str = ""
    time_unit: float | str = 1.0
    value_unit: float | str = 1.0
    sensor: float = 0.0

    @property
    def clock(self) -> float | tuple[float, float]:
        """The data's time offset (one number, or a range [a, b])."""
        return self.data[0].time_offset if len(self.data) == 1 else 0.0


def measure_outputs(m: Measure, band: bool = False) -> tuple[str, ...]:
    """The suffixes of the keys a measure writes (NAME_SUFFIX; docs/outputs.md): its
    value, and for the measures of an event or a level the record's value (one data
    file) and the error; ``band``: against a band of several data files."""
    k = m.key
    if m.type == "best_delay":
        return k, "delayed_max_relative"
    if m.type == "arrival":
        return (k, f"{k}_error") if band else (k, f"{k}_record", f"{k}_lead", f"{k}_error")
    if m.type == "mean":
        return (k, f"{k}_error") if band else (k, f"{k}_record", f"{k}_error")
    if m.type == "peak":
        if band:
            return k, f"{k}_error", f"{k}_time", f"{k}_time_error"
        return k, f"{k}_record", f"{k}_error", f"{k}_time", f"{k}_time_record", f"{k}_time_error"
    return (k,)


def data_folder() -> Path:
    """Where [[validation]] data files are found: ``$SPH_DATA`` or the repository's data/."""
    env = os.environ.get("SPH_DATA")
    return Path(env) if env else Path(__file__).resolve().parents[1] / "data"


def scale_value(key: str, value: Any, names: Mapping[str, float]) -> float:
    """A scale: a number > 0, or an arithmetic expression (+ - * / **, sqrt, numbers)
    of SCALE_NAMES evaluated with ``names``; it must come out finite and > 0."""
    if isinstance(value, str):
        x = _expression(key, value, names)
    else:
        x = _number(key, value)
    if not (math.isfinite(x) and x > 0.0):
        raise SceneError(key, f"must be > 0, got {_fmt(x)}" + (f" from {value!r}" if isinstance(value, str) else ""))
    return x


def _expression(key: str, text: str, names: Mapping[str, float]) -> float:
    import ast

    allowed = f"numbers, {', '.join(SCALE_NAMES)}, + - * / ** and sqrt( )"
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise SceneError(key, f"{text!r} is not an expression of {allowed}") from None
    ops = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
           ast.Div: lambda a, b: a / b if b != 0.0 else math.inf, ast.Pow: lambda a, b: a ** b}

    def value(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in SCALE_NAMES:
            return float(names[node.id])
        if isinstance(node, ast.BinOp) and type(node.op) in ops:
            return ops[type(node.op)](value(node.left), value(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            x = value(node.operand)
            return -x if isinstance(node.op, ast.USub) else x
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "sqrt"
                and len(node.args) == 1 and not node.keywords):
            x = value(node.args[0])
            return math.sqrt(x) if x >= 0.0 else math.nan
        raise SceneError(key, f"{text!r}: {ast.unparse(node)!r} is not allowed (allowed: {allowed})")

    try:
        return value(tree.body)
    except SceneError:
        raise
    except (OverflowError, ValueError):
        raise SceneError(key, f"{text!r} does not evaluate to a finite number") from None


def scale_names(scene: "Scene") -> dict[str, float]:
    """The values of SCALE_NAMES in ``scene``."""
    return _scale_values(scene.water, scene.fluid, scene.numerics)


def _scale_values(water, fluid, numerics) -> dict[str, float]:
    """H (the highest water's top, Scene.water_height), |g|, rho and dx."""
    return {"H": max(w.top for w in water), "g": math.hypot(*fluid.gravity), "rho": fluid.density,
            "dx": numerics.dx}


def _data_file(key: str, value: Any) -> str:
    path = _string(key, value)
    if os.path.isabs(path) or ".." in Path(path).parts or not path.endswith(".csv"):
        raise SceneError(key, f"must be a .csv file relative to the data folder, got {path!r}")
    return path


def _parse_data(key: str, value: Any, names: Mapping[str, float]) -> tuple[DataSeries, ...]:
    if isinstance(value, str):
        return (DataSeries(file=_data_file(key, value)),)
    if isinstance(value, dict):
        value = [value]
    if not isinstance(value, (list, tuple)) or not value:
        raise SceneError(key, f"expected a data file (a string), a table {{file = ...}} or an array of "
                              f"such tables, got {_describe(value)}")
    out = []
    for j, item in enumerate(value):
        t = _Table(item, f"{key}[{j}]" if len(value) > 1 else key, "validation[].data[]")
        scales = {}
        for name in ("time_scale", "value_scale"):
            raw = t.raw(name, 1.0)
            scale_value(t.sub(name), raw, names)
            scales[name] = raw if isinstance(raw, str) else float(raw)
        out.append(DataSeries(file=_data_file(t.sub("file"), t.raw("file")),
                              time_offset=_clock(t.sub("time_offset"), t.raw("time_offset", 0.0)),
                              sensor=t.number("sensor", 0.0, lo=0.0), **scales))
    if len(out) > 1:
        ranged = [j for j, d in enumerate(out) if isinstance(d.time_offset, tuple)]
        if ranged:
            raise SceneError(f"{key}[{ranged[0]}].time_offset",
                             "a range of offsets takes one data file, not a band of several")
    return tuple(out)


def _parse_measure(key: str, item: Any) -> Measure:
    t = _Table(item, key, "validation[].measures[]")
    mtype = t.choice("type", tuple(MEASURE_TYPES))
    options = MEASURE_TYPES[mtype]
    names = {name for name, _, _ in options}
    for k in t.data:
        if k not in ("type", "key") and k not in names:
            raise SceneError(t.sub(k), f"not an option of a {mtype!r} measure; its options: "
                                       f"{', '.join(sorted(names)) or 'none'}")
    values = {}
    for name, kind, default in options:
        raw = t.raw(name, default, nullable=True)  # (null counts as absent)
        if raw is None:
            continue
        if kind in ("interval", "span"):
            a, b = _pair(t.sub(name), raw)
            if not (a < b if kind == "interval" else a <= b):
                raise SceneError(t.sub(name), f"expected [a, b] with a {'<' if kind == 'interval' else '<='} b, "
                                              f"got [{_fmt(a)}, {_fmt(b)}]")
            values[name] = (a, b)
        else:
            x = _number(t.sub(name), raw)
            if kind == "positive":
                x = _check_range(t.sub(name), x, 0.0, None, True)
            elif kind == "nonnegative":
                x = _check_range(t.sub(name), x, 0.0)
            values[name] = x
    mkey = t.string("key", mtype)
    if not re.fullmatch(r"[A-Za-z0-9_]+", mkey):
        raise SceneError(t.sub("key"), f"letters, digits and _ only, got {mkey!r}")
    return Measure(type=mtype, key=mkey, **values)


def _parse_validation(value: Any, probes: tuple["Probe", ...], names: Mapping[str, float]
                      ) -> tuple[Comparison, ...]:
    if value is None:
        return ()
    if isinstance(value, dict):
        raise SceneError("validation", "expected an array of tables ([[validation]], one per probe and data "
                                       "file: probe, data, measures), got a table")
    if not isinstance(value, (list, tuple)):
        raise SceneError("validation", f"expected an array of tables ([[validation]]), got {_describe(value)}")
    columns = [c for p in probes for c in probe_columns(p)]
    out, keys = [], {}
    for i, item in enumerate(value):
        t = _Table(item, f"validation[{i}]", "validation[]")
        probe = t.string("probe")
        if probe not in columns:
            raise SceneError(t.sub("probe"), f"{probe!r} is not a probes.csv column of this scene; its columns: "
                                             f"{', '.join(columns) or 'none (no [[probes]])'}")
        name = t.string("name", probe)
        if not re.fullmatch(r"[A-Za-z0-9_]+", name):
            raise SceneError(t.sub("name"), f"letters, digits and _ only, got {name!r}")
        units = {}
        for unit in ("time_unit", "value_unit"):
            raw = t.raw(unit, 1.0)
            scale_value(t.sub(unit), raw, names)
            units[unit] = raw if isinstance(raw, str) else float(raw)
        data = _parse_data(t.sub("data"), t.raw("data"), names)
        raw_measures = t.raw("measures")
        if not isinstance(raw_measures, (list, tuple)) or not raw_measures:
            raise SceneError(t.sub("measures"), f"expected a non-empty array of tables {{type = ...}} (types: "
                                                f"{', '.join(MEASURE_TYPES)}), got {_describe(raw_measures)}")
        measures = tuple(_parse_measure(f"{t.sub('measures')}[{j}]", m) for j, m in enumerate(raw_measures))
        for j, m in enumerate(measures):
            where = f"{t.sub('measures')}[{j}]"
            if len(data) > 1 and m.type not in BAND_MEASURES:
                raise SceneError(f"{where}.type", f"a {m.type!r} measure takes one data file; against a band of "
                                                  f"{len(data)} the types are {', '.join(BAND_MEASURES)}")
            for suffix in measure_outputs(m, len(data) > 1):
                full = f"{name}_{suffix}"
                if full in keys:
                    raise SceneError(f"{where}.key", f"the measure {full!r} is already taken (by {keys[full]})")
                keys[full] = where
        out.append(Comparison(probe=probe, name=name, label=t.string("label", ""), data=data, measures=measures,
                              sensor=t.number("sensor", 0.0, lo=0.0), **units))
    return tuple(out)


def _clock(key: str, value: Any) -> float | tuple[float, float]:
    """A clock offset: one number >= 0, or a range [a, b] with 0 <= a <= b."""

    allowed = "one number >= 0 or a range [a, b] with 0 <= a <= b"
    if not isinstance(value, (list, tuple)):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(key, f"expected {allowed}, got {_describe(value)}")
        return _check_range(key, _number(key, value), 0.0)
    if len(value) != 2:
        raise SceneError(key, f"expected {allowed}, got an {_describe(value)}")
    try:
        a, b = (_number(key, x) for x in value)
    except SceneError as err:
        raise SceneError(key, f"expected {allowed}; {err.problem}") from None
    if not 0.0 <= a <= b:
        raise SceneError(key, f"expected {allowed}, got [{_fmt(a)}, {_fmt(b)}]")
    return a, b


# --------------------------------------------------------------------------- #
# Overrides
# --------------------------------------------------------------------------- #

_SEGMENT = re.compile(r"([A-Za-z0-9_-]+)((?:\[[0-9]+\])*)")


def _override_path(key: str, text: str) -> list[str | int]:
    path: list[str | int] = []
    for seg in key.split("."):
        seg = seg.strip()
        m = _SEGMENT.fullmatch(seg)
        if not m:
            raise SceneError(key, f"malformed override {text!r}: bad key segment {seg!r} "
                                  f"(expected e.g. numerics.dx=0.005 or water[0].x=[0, 0.1])")
        path.append(m.group(1))
        path.extend(int(i) for i in re.findall(r"[0-9]+", m.group(2)))
    return path


def _override_value(text: str) -> Any:
    """A TOML value if ``text`` is one, else the text itself as a string."""
    try:
        parsed = tomllib.loads(f"v = {text}")
    except (ValueError, RecursionError):  # TOMLDecodeError is a ValueError
        return text
    if list(parsed) != ["v"]:
        return text
    return parsed["v"]


def apply_overrides(raw: Mapping[str, Any], overrides: Iterable[str] = ()) -> dict:
    """Return a deep copy of ``raw`` with ``key=value`` overrides applied in order.

    ``key`` is a dotted path (``numerics.dx``, ``numerics.relaxation.pressure``) and
    may index arrays of tables (``water[0].x``, ``probes[1].name``; index = length
    appends a new table).  ``value`` is read as a TOML value; when that fails it is
    taken as a plain string, so ``numerics.scheme=explicit`` and
    ``numerics.scheme="explicit"`` are the same.  Missing tables are created.
    """
    if not isinstance(raw, Mapping):
        raise SceneError("", f"scene: expected a table, got {_describe(raw)}")
    try:
        result = copy.deepcopy(dict(raw))
    except RecursionError:
        raise SceneError("", "scene is nested too deeply") from None
    if isinstance(overrides, str):
        overrides = (overrides,)
    for text in overrides:
        if not isinstance(text, str):
            raise SceneError("", f"override must be a string 'key=value', got "
                                 f"{_describe(text)}")
        if "=" not in text:
            raise SceneError(text.strip(), f"malformed override {text!r}: expected key=value")
        key, _, value = text.partition("=")
        key = key.strip()
        if not key:
            raise SceneError("", f"malformed override {text!r}: empty key")
        path = _override_path(key, text)
        _set_path(result, path, _override_value(value.strip()), key, text)
    return result


def _container_for(next_seg: str | int) -> Any:
    return [] if isinstance(next_seg, int) else {}


def _set_path(root: dict, path: list[str | int], value: Any, key: str, text: str) -> None:
    node: Any = root
    walked = ""
    for i, seg in enumerate(path):
        last = i == len(path) - 1
        if isinstance(seg, str):
            if not isinstance(node, dict):
                raise SceneError(key, f"cannot apply override {text!r}: "
                                      f"{walked or 'scene'} is not a table")
            if last:
                node[seg] = value
                return
            if node.get(seg) is None:
                node[seg] = _container_for(path[i + 1])
            node = node[seg]
            walked = f"{walked}.{seg}" if walked else seg
        else:
            if not isinstance(node, list):
                raise SceneError(key, f"cannot apply override {text!r}: "
                                      f"{walked} is not an array")
            if seg > len(node):
                raise SceneError(key, f"cannot apply override {text!r}: index {seg} is out "
                                      f"of range ({walked} has {len(node)} element(s))")
            if last:
                if seg == len(node):
                    node.append(value)
                else:
                    node[seg] = value
                return
            if seg == len(node):
                node.append(_container_for(path[i + 1]))
            node = node[seg]
            walked = f"{walked}[{seg}]"


# --------------------------------------------------------------------------- #
# load_scene
# --------------------------------------------------------------------------- #


# a lower bound of a run's peak memory a particle (8.8 kB measured at 8 x 10^4 particles,
# 10.2 kB at 3.2 x 10^5): a scene refused by it cannot fit; one it passes may still not
BYTES_PER_PARTICLE = 6_000
BYTES_BASE = 300e6  # the interpreter, numba, VTK
MAX_SPACINGS = 1e7  # particle spacings along a tank side


def machine_memory() -> float:
    """This machine's physical memory in bytes (inf where it cannot be read)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return float("inf")


def _check_size(tank: Tank | None, bodies: tuple[Wall, ...], water: tuple[Water, ...],
                numerics: Numerics) -> None:
    """Refuse, before anything is allocated, a scene whose particles cannot be
    counted or would not fit in this machine's memory, naming the key to change."""
    dx = numerics.dx
    sides = [("tank.length", tank.length), ("tank.height", tank.height)] if tank is not None else []
    sides += [(f"walls[{i}].points", b.length) for i, b in enumerate(bodies)]
    for key, side in sides:
        spacings = side / dx
        if not math.isfinite(spacings) or spacings > MAX_SPACINGS:
            raise SceneError(key, f"{_fmt(side)} m is {spacings:.3g} particle spacings of numerics.dx = {_fmt(dx)} m; "
                                  f"at most {MAX_SPACINGS:.0e}")
    walls = (2.0 * (tank.length + tank.height) if tank is not None else 0.0) / dx
    walls += sum(b.length for b in bodies) / dx
    fluid = sum(w.width * w.height for w in water) / dx**2  # (a polygon fills its bounding box's lattice first)
    available = machine_memory()
    need = BYTES_BASE + BYTES_PER_PARTICLE * (walls + fluid)
    if need > available:
        key = ("numerics.dx" if fluid >= walls or tank is None
               else ("tank.length" if tank.length >= tank.height else "tank.height"))
        raise SceneError(key, f"{fluid:.3g} fluid and {walls:.3g} wall particles need at least {need / 2**30:.3g} GiB, "
                              f"more than this machine's {available / 2**30:.3g} GiB: a larger numerics.dx, or a "
                              f"smaller tank or water region")


CASES_DIR = Path(__file__).resolve().parents[1] / "cases"


def bundled_cases() -> dict[str, tuple[Path, str]]:
    """{name: (path, description)} of the scene files in the repository's cases/."""
    out = {}
    for path in sorted(CASES_DIR.glob("*.toml")):
        try:
            raw = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            continue
        out[path.stem] = (path, str(raw.get("description", "")))
    return out


def resolve_scene(name_or_path: str | os.PathLike) -> str:
    """The file of a scene given as a path or as the name of a bundled case
    (``zhou_1999`` for cases/zhou_1999.toml): an existing path wins."""
    source = os.fspath(name_or_path)
    if isinstance(source, bytes):
        source = os.fsdecode(source)
    if os.path.exists(source) or os.sep in source or "/" in source or source.endswith(".toml"):
        return source
    bundled = CASES_DIR / f"{source}.toml"
    if bundled.is_file():
        return str(bundled)
    names = ", ".join(bundled_cases()) or "none"
    raise SceneError("", f"no scene file or bundled case named {source!r} (bundled cases: {names})",
                     source=source)


def load_scene(path: str | os.PathLike, overrides: Iterable[str] = ()) -> Scene:
    """Read a TOML scene file (or a bundled case by name, :func:`resolve_scene`),
    apply ``overrides`` and validate.

    Every problem, including an unreadable file, text that is not UTF-8 and a TOML
    syntax error (with its line and column), is a :class:`SceneError` whose
    message starts with the file name.
    """
    source = resolve_scene(path)
    try:
        with open(source, "rb") as f:
            data = f.read()
    except OSError as exc:
        raise SceneError("", f"cannot read scene file: {exc.strerror or exc}",
                         source=source) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError("", f"not valid UTF-8 text (byte {exc.start})",
                         source=source) from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError("", f"TOML syntax error: {exc}", source=source) from None
    except (ValueError, RecursionError) as exc:
        raise SceneError("", f"cannot read TOML: {exc}", source=source) from None
    try:
        return parse_scene(apply_overrides(raw, overrides), base=Path(source).parent)
    except SceneError as exc:
        raise SceneError(exc.key, exc.problem, source=source) from None
