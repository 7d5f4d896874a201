"""Time-series probes, evaluated from the particle state once per time step.

Public API::

    from sph.probes import probe_values, ProbeState

    state = ProbeState(positions, velocity, pressure, kind, wall_id, free_surface,
                       dx, h, divergence=None, kernel="quadratic", interior=None)
    values = probe_values(scene.probes, state)   # list of floats, SI units

The values follow ``scene.probes`` in order, one per probe and three for a ``force``
probe (its columns, sph.scene.probe_columns; see :class:`sph.scene.Probe` and the
``[[probes]]`` table of a scene file).  Probe types:

``front``
    x of the fluid particle farthest from the back wall (the left wall, x = 0):
    max x over the fluid particles (Martin & Moyce's surge front).  NaN if there is no fluid particle.
``height``
    Water-surface height at ``probe.x``: the top of the highest fluid particle's
    cell in the band |x_i - x| <= dx/2 (ends included, to within
    :data:`BAND_TOLERANCE` dx), i.e. max (y_i + dx/2), so a column of height H
    filled at cell centres reads H exactly; 0.0 when the band holds no fluid.  Isolated spray is ignored: only fluid particles with at least
    :data:`HEIGHT_MIN_NEIGHBOURS` other fluid particles within h (r < h, the
    neighbour-search cut-off) count.
``depth``
    Water depth at ``probe.x`` as a wave gauge reads it: the wetted length of the
    vertical line x = probe.x, the line integral of a kernel estimate of the
    fluid's volume fraction, sum_j V_j Wbar(x_j - x) / S, with Wbar(xi) the
    kernel's integral along a line at distance xi from its centre
    (:func:`kernel_line_integral`) and S = dx sum_k Wbar((k + 1/2) dx - x) the same
    sum over the columns of a lattice from the left wall (x = 0), so that water
    filling that lattice's cells to height H reads H exactly. Water above an air gap
    adds its own thickness, not the gap's; spray adds its volume. The gauge's kernel
    is the Wendland C2 of support h, whatever the scene's: its line integral is
    smooth, so S lies within 0.6% of 1 at any offset of a lattice (the quadratic
    kernel's within 1.4%), and water on another lattice, or disordered, reads its
    height to about that. The scene keeps the gauge at least h from
    the side walls, where the kernel's support is whole.
``wall_pressure``
    Mean pressure of the wall particles of ``probe.wall`` ("left", "right",
    "bottom" of the tank, or the name of a ``[[walls]]`` body) whose coordinate along
    that wall (y for left/right, x for the bottom, the arc length from the body's
    first point) lies in ``probe.range = [a, b]``, ends included (to within
    :data:`BAND_TOLERANCE` dx, so round-off in the wall positions cannot drop a
    particle that sits on an end).  Corner particles belong to the bottom wall
    (:mod:`sph.particles`), so a left/right band never contains y = 0.  Dry wall
    particles (p = 0) are part of the mean: they are the part of the sensor above
    the water.  NaN if no wall particle lies in the band; the scene validates
    0 <= a < b <= wall length but not b - a >= dx, so a band narrower than the
    wall spacing can be empty.
``force``
    The force of the fluid on the body ``probe.wall`` (a ``[[walls]]`` body), per
    metre of span: (fx, fy) = sum_k (-p_k A_k + mu tau_k |A_k|), the trapezoidal rule
    along each of its wetted segments over the wall particles on it
    (:func:`surface_quadrature`), with A_k the segment's normal into the fluid times
    the length the particle stands for, and tau_k the shear du/dn along the wall
    (:func:`wall_shear`) where the walls are no-slip (mu = rho nu; 0 for free-slip
    walls); and the moment about the body's centroid, mz = sum_k (r_k - c) x f_k.
    Three values, in the columns NAME_fx (N/m), NAME_fy (N/m) and NAME_mz (N m/m).
    Exact for a pressure linear along each segment and a shear flow.
``pressure``
    Pressure at the point (x, y) by Shepard interpolation over the fluid and
    wall particles within h: sum_j p_j W(r_j) / sum_j W(r_j) with the scene's
    kernel (:mod:`sph.kernel`).  Exact for a constant field; exact for a linear
    field at a lattice-symmetric point with a full support; O(dx) off the
    lattice symmetry.  NaN if no particle lies within h.
``divergence``
    Mean |div u| over the interior fluid particles (:func:`divergence_classes`:
    no wall or free-surface particle within h, divergence finite): ``state.interior``,
    or found from the positions when that is None.  NaN if ``state.divergence`` is
    None or no particle qualifies.

All probes are O(N) numpy masks (the height probe adds a local neighbour count
over the particles near its band, the depth probe a line integral per particle
near its line), well under a millisecond each at N = 1e4.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any, Iterable

import numpy as np

from .kernel import W, kernel_code
from .neighbours import count_in, find_neighbours
from .particles import FLUID, WALL, WALL_IDS

__all__ = [
    "ProbeState",
    "kernel_line_integral",
    "probe_values",
    "probe_value",
    "PROBE_FUNCTIONS",
    "HEIGHT_MIN_NEIGHBOURS",
    "GAUGE_KERNEL",
    "BAND_TOLERANCE",
]

#: A fluid particle counts for the "height" probe only with at least this many
#: other fluid particles within h (r < h); fewer marks isolated spray.
HEIGHT_MIN_NEIGHBOURS = 3

#: Slack, in units of dx, on the ends (inclusive) of a "wall_pressure" band and of
#: the |x_i - x| <= dx/2 band of a "height" probe, so that round-off in lattice
#: positions cannot drop a particle that sits exactly on an end.
BAND_TOLERANCE = 1e-6

# candidates of the height probe tested per numpy batch (highest first)
_HEIGHT_BATCH = 32

#: The "depth" probe's kernel (see the module's docstring).
GAUGE_KERNEL = "wendland"

# Gauss-Legendre nodes of the kernel's line integral on [0, 1] (the integrand is
# smooth up to the support's edge, where both kernels vanish with their slope)
_LINE_NODES, _LINE_WEIGHTS = np.polynomial.legendre.leggauss(48)
_LINE_NODES, _LINE_WEIGHTS = 0.5 * (_LINE_NODES + 1.0), 0.5 * _LINE_WEIGHTS


@dataclass(frozen=True)
class BodyLayout:
    """Where the probes find the [[walls]] bodies among the particles."""

    ids: dict  # body name -> its wall_id
    arc: np.ndarray  # (N,) arc length of a body particle along its body (NaN elsewhere)
    surface: dict  # body name -> (particle indices (M,), area vectors (M, 2)): the quadrature of
    # its wetted surface, sum over k of A_k p_k = the integral of p n ds
    centroids: dict  # body name -> (x, y): a solid's centroid, a polyline's arc-length mean
    lengths: dict = field(default_factory=dict)  # closed body name -> its perimeter
    viscosity: float = 0.0  # the dynamic viscosity (Pa s) of the walls' shear: 0 where they are free-slip

    @classmethod
    def of(cls, scene, particles):
        """The layout of a scene's bodies in its particle set (None without bodies)."""
        if not scene.walls:
            return None
        from .domain import scene_domain
        from .particles import FIRST_BODY
        ids = {w.name: FIRST_BODY + k for k, w in enumerate(scene.walls)}
        domain = scene_domain(scene)
        surface = {w.name: surface_quadrature(w.points, w.closed, particles.positions, particles.kind == WALL,
                                              domain, particles.dx) for w in scene.walls}
        mu = scene.fluid.density * scene.fluid.viscosity if scene.physics.walls == "no-slip" else 0.0
        return cls(ids, particles.arc, surface, {w.name: body_centroid(w.points, w.closed) for w in scene.walls},
                   {w.name: w.length for w in scene.walls if w.closed}, mu)


def moved_layout(layout, scene, t):
    """``layout`` with the bodies that move (sph.motion) placed at time t: their area
    vectors turned with them, their centroids carried."""
    if layout is None or not any(w.motion for w in scene.walls):
        return layout
    from .motion import kinematics, rotation
    surface, centroids = dict(layout.surface), dict(layout.centroids)
    for w in scene.walls:
        if w.motion is not None:
            k = kinematics(w.motion, t)
            index, area = layout.surface[w.name]
            surface[w.name] = (index, area @ rotation(k.theta).T)
            centroids[w.name] = tuple(k.position(np.asarray([layout.centroids[w.name]]))[0])
    return replace(layout, surface=surface, centroids=centroids)


def surface_quadrature(points, closed, positions, is_wall, domain, dx):
    """(indices, area vectors) of the trapezoidal rule along the wetted parts of a body's
    segments: the wall particles on a segment (any body's: a junction particle belongs
    to the wall it was merged into; one within COINCIDENT dx of a segment end stands at
    that end) in order along it; each interval between two of them that is wetted (the
    point dx/2 off its middle along the normal lies in the fluid's region: the base of
    a block on the bed is not) gives half its length to each end, times the segment's
    normal."""
    from .particles import COINCIDENT
    from .walls import body_segments
    a, b, normal = body_segments(np.asarray(points, dtype=np.float64), closed)
    walls = np.flatnonzero(is_wall)
    index, area = [], []
    for k in range(len(a)):
        e = b[k] - a[k]
        length = float(np.hypot(*e))
        rel = positions[walls] - a[k]
        t = rel @ e / length**2
        off = np.abs(rel @ normal[k])
        ends = np.minimum(np.hypot(*rel.T), np.hypot(*(positions[walls] - b[k]).T))
        on = np.flatnonzero(((off < 1e-6 * dx) & (t > -1e-9) & (t < 1.0 + 1e-9)) | (ends < COINCIDENT * dx))
        if on.size < 2:
            continue
        on = on[np.argsort(t[on])]
        s = np.clip(t[on], 0.0, 1.0) * length
        middle = a[k] + (0.5 * (s[1:] + s[:-1]) / length)[:, None] * e + 0.5 * dx * normal[k]
        wet = domain.contains(middle[:, 0], middle[:, 1]) & (np.diff(s) > 0.0)
        weight = np.zeros(on.size)
        weight[:-1] += np.where(wet, 0.5 * np.diff(s), 0.0)
        weight[1:] += np.where(wet, 0.5 * np.diff(s), 0.0)
        if not weight.any():
            continue
        index.append(walls[on])
        area.append(weight[:, None] * normal[k][None, :])
    if not index:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 2))
    return np.concatenate(index), np.vstack(area)


def body_centroid(points, closed):
    """A polygon's area centroid, or a polyline's arc-length centroid."""
    p = np.asarray(points, dtype=np.float64)
    if closed:
        q = np.roll(p, -1, axis=0)
        cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
        area = 0.5 * cross.sum()
        return tuple(((p + q) * cross[:, None]).sum(axis=0) / (6.0 * area))
    mid = 0.5 * (p[1:] + p[:-1])
    length = np.hypot(*(p[1:] - p[:-1]).T)
    return tuple((mid * length[:, None]).sum(axis=0) / length.sum())


@dataclass(frozen=True)
class ProbeState:
    """The particle state the probes read (arrays are not copied).

    positions (N, 2), velocity (N, 2), pressure (N,), kind (N,) (FLUID 0 /
    WALL 1), wall_id (N,) (-1 for fluid; corners belong to the bottom wall or
    lid), free_surface (N,) bool, dx, h (support radius), divergence (N,) or None
    (velocity divergence at the particles, NaN where undefined), kernel name.
    """

    positions: np.ndarray
    velocity: np.ndarray
    pressure: np.ndarray
    kind: np.ndarray
    wall_id: np.ndarray
    free_surface: np.ndarray
    dx: float
    h: float
    divergence: np.ndarray | None = None
    kernel: str = "quadratic"
    interior: np.ndarray | None = None  # the interior fluid of divergence_classes (None: found from positions)
    bodies: "BodyLayout | None" = None  # the [[walls]] bodies (wall_pressure and force on them)
    # derived once per state
    is_fluid: np.ndarray = field(init=False, repr=False, compare=False)
    fluid_positions: np.ndarray = field(init=False, repr=False, compare=False)  # front, height (np.take: 10x a[mask])

    def __post_init__(self):
        put = object.__setattr__
        pos = np.asarray(self.positions, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 2:
            raise ValueError(f"positions: expected shape (N, 2), got {pos.shape}")
        n = pos.shape[0]
        put(self, "positions", pos)
        for name, dtype, shape in (
            ("velocity", np.float64, (n, 2)),
            ("pressure", np.float64, (n,)),
            ("kind", None, (n,)),
            ("wall_id", None, (n,)),
            ("free_surface", bool, (n,)),
        ):
            a = np.asarray(getattr(self, name), dtype=dtype)
            if a.shape != shape:
                raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
            put(self, name, a)
        if self.divergence is not None:
            d = np.asarray(self.divergence, dtype=np.float64)
            if d.shape != (n,):
                raise ValueError(f"divergence: expected shape {(n,)}, got {d.shape}")
            put(self, "divergence", d)
        dx, h = float(self.dx), float(self.h)
        if not (dx > 0.0 and h > 0.0 and np.isfinite(dx) and np.isfinite(h)):
            raise ValueError(f"dx and h must be positive and finite, got dx={dx}, h={h}")
        put(self, "dx", dx)
        put(self, "h", h)
        kernel_code(self.kernel)  # ValueError naming the allowed kernels
        put(self, "is_fluid", self.kind == FLUID)
        put(self, "fluid_positions", np.take(pos, np.flatnonzero(self.is_fluid), axis=0))


# --------------------------------------------------------------------------- #
# The probes
# --------------------------------------------------------------------------- #


def _front(probe, s: ProbeState) -> float:
    x = s.fluid_positions[:, 0]
    return float(x.max()) if x.size else float("nan")


def _height(probe, s: ProbeState) -> float:
    return surface_height(s.fluid_positions, _required(probe, "x"), s.dx, s.h)


def surface_height(fluid_positions, x0, dx, h):
    """The free surface's elevation over x = x0: the highest fluid particle within dx/2
    of the vertical that has at least HEIGHT_MIN_NEIGHBOURS other fluid particles
    within h (spray does not count), plus dx/2; 0 where no fluid is over x0."""
    fpos = fluid_positions
    half = 0.5 * dx
    dist = np.abs(fpos[:, 0] - x0)
    cand = fpos[dist <= half + BAND_TOLERANCE * dx]
    if cand.size == 0:
        return 0.0
    # every fluid neighbour (r < h) of a candidate lies in the wider band
    near = fpos[dist < half + h]
    cand = cand[np.argsort(-cand[:, 1], kind="stable")]  # highest first
    h2 = h * h
    for start in range(0, cand.shape[0], _HEIGHT_BATCH):
        c = cand[start:start + _HEIGHT_BATCH]
        lo, hi = c[:, 1].min() - h, c[:, 1].max() + h
        nb = near[(near[:, 1] > lo) & (near[:, 1] < hi)]
        d = c[:, None, :] - nb[None, :, :]
        count = np.count_nonzero(np.einsum("ijk,ijk->ij", d, d) < h2, axis=1) - 1
        ok = np.flatnonzero(count >= HEIGHT_MIN_NEIGHBOURS)  # (self removed above)
        if ok.size:
            return float(c[ok[0], 1] + half)
    return 0.0


def kernel_line_integral(xi, h, kernel="quadratic"):
    """Wbar(xi) = the integral of W(sqrt(xi^2 + eta^2)) over eta: the kernel
    integrated along a line at distance |xi| from its centre (0 for |xi| >= h).
    Its integral over xi is the kernel's over the plane, 1."""
    xi = np.abs(np.asarray(xi, dtype=np.float64))
    half = np.sqrt(np.maximum(h * h - xi * xi, 0.0))  # the line's half chord in the support
    eta = half[..., None] * _LINE_NODES
    r = np.sqrt(xi[..., None] ** 2 + eta**2)
    return 2.0 * half * (W(r, h, kernel) @ _LINE_WEIGHTS)


@lru_cache(maxsize=16)
def _line_table(h, kernel):
    """Wbar on 4,097 points of |xi| in [0, h] (linear interpolation between them errs
    by about 1e-7 of Wbar(0)): the gauge reads a table, not a quadrature per particle."""
    q = np.linspace(0.0, 1.0, 4097)
    return q * h, kernel_line_integral(q * h, h, kernel)


def _line_integral(xi, h, kernel):
    """Wbar(xi) from :func:`_line_table` (0 for |xi| >= h)."""
    at, values = _line_table(h, kernel)
    return np.interp(np.abs(xi), at, values, right=0.0)


@lru_cache(maxsize=64)
def _lattice_line_sum(offset, dx, h, kernel):
    """dx sum_k Wbar((k + 1/2) dx - x) over every k, for x = offset (mod dx)."""
    k = np.arange(-int(h / dx) - 2, int(h / dx) + 3)
    return float(dx * _line_integral((k + 0.5) * dx - offset, h, kernel).sum())


def _depth(probe, s: ProbeState) -> float:
    x0 = float(_required(probe, "x"))
    fx = s.fluid_positions[:, 0]
    xi = fx[np.abs(fx - x0) < s.h] - x0
    if xi.size == 0:
        return 0.0
    volume = s.dx * s.dx  # a fluid particle's (sph.particles)
    lattice = _lattice_line_sum(round(x0 % s.dx, 12), s.dx, s.h, GAUGE_KERNEL)
    return float(volume * _line_integral(xi, s.h, GAUGE_KERNEL).sum() / lattice)


def _body(probe, s: ProbeState):
    """The wall particles of the body a probe names (mask), and its wall_id."""
    wall = _required(probe, "wall")
    if s.bodies is None or wall not in s.bodies.ids:
        known = ", ".join(map(repr, s.bodies.ids)) if s.bodies is not None else "none"
        raise ValueError(f"probe {probe.name!r}: wall {wall!r} is not a [[walls]] body (bodies: {known})")
    return (s.kind == WALL) & (s.wall_id == s.bodies.ids[wall]), wall


def wall_shear(index, normals, s: ProbeState) -> np.ndarray:
    """(M, 2) du/dn at the wall particles ``index`` (unit ``normals`` into the fluid),
    its part along the wall: the kernel-weighted least-squares slope of u_j - u_w
    against the distance d_j = (x_j - x_w) . n of the fluid particles within h on the
    fluid's side, sum w_j d_j (u_j - u_w) / sum w_j d_j^2 with w_j = (1 - r_j/h)^2,
    exact for a velocity that grows linearly from the wall's (a shear flow); 0 where no
    fluid particle is in reach."""
    from scipy.spatial import cKDTree

    out = np.zeros((len(index), 2))
    fluid = np.flatnonzero(s.is_fluid)
    if fluid.size == 0 or len(index) == 0:
        return out
    tree = cKDTree(s.positions[fluid])
    for k, (i, near) in enumerate(zip(index, tree.query_ball_point(s.positions[index], s.h))):
        j = fluid[np.asarray(near, dtype=np.int64)]
        r = s.positions[j] - s.positions[i]
        d = r @ normals[k]
        w = np.where(d > 0.0, (1.0 - np.minimum(np.hypot(*r.T) / s.h, 1.0)) ** 2, 0.0)
        if not np.any(w * d * d > 0.0):
            continue
        g = (w * d) @ (s.velocity[j] - s.velocity[i]) / np.sum(w * d * d)
        out[k] = g - (g @ normals[k]) * normals[k]
    return out


def _force(probe, s: ProbeState) -> tuple[float, float, float]:
    _, wall = _body(probe, s)
    index, area = s.bodies.surface[wall]
    f = -s.pressure[index, None] * area
    if s.bodies.viscosity > 0.0 and len(index):
        ds = np.hypot(*area.T)
        normals = area / np.where(ds > 0.0, ds, 1.0)[:, None]
        f = f + s.bodies.viscosity * wall_shear(index, normals, s) * ds[:, None]
    c = np.asarray(s.bodies.centroids[wall])
    r = s.positions[index] - c
    mz = float(np.sum(r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]))
    return float(f[:, 0].sum()), float(f[:, 1].sum()), mz


def _wall_pressure(probe, s: ProbeState) -> float:
    p = s.pressure[wall_band(probe, s)]
    return float(p.mean()) if p.size else float("nan")


def wall_band(probe, s: ProbeState) -> np.ndarray:
    """The wall particles a ``wall_pressure`` probe averages (mask): those of its wall
    within its range (arc length along a [[walls]] body; y on a tank's side wall, x on
    its bed)."""
    wall = _required(probe, "wall")
    a, b = map(float, _required(probe, "range"))
    tol = BAND_TOLERANCE * s.dx
    if s.bodies is not None and wall in s.bodies.ids:
        sel, _ = _body(probe, s)
        arc = s.bodies.arc
        around = s.bodies.lengths.get(wall)  # a polygon's first point is also at arc = its length
        in_band = (arc >= a - tol) & (arc <= b + tol)
        if around is not None:
            in_band |= (arc + around >= a - tol) & (arc + around <= b + tol)
        return sel & in_band
    if wall not in ("left", "right", "bottom"):
        raise ValueError(f"probe {probe.name!r}: wall {wall!r} is not one of "
                         f"'left', 'right', 'bottom'")
    coord = s.positions[:, 0 if wall == "bottom" else 1]
    return (s.kind == WALL) & (s.wall_id == WALL_IDS[wall]) & (coord >= a - tol) & (coord <= b + tol)


def unreadable(probes, s: ProbeState, domain):
    """(index, key, problem) of the first probe that can never read anything, or None: a
    ``wall_pressure`` range that holds no wall particle (they lie every dx along the
    wall), or a ``pressure`` point beyond the walls and farther than h from every wall
    particle (a point or gauge outside the tank or the walls' bounds is refused with
    the scene). ``s`` is the state at t = 0 and ``domain`` the scene's (sph.domain)."""
    for i, probe in enumerate(probes):
        if probe.type == "wall_pressure" and not wall_band(probe, s).any():
            a, b = map(float, probe.range)
            return i, "range", (f"probe {probe.name!r}: the range [{a:g}, {b:g}] m on wall {probe.wall!r} holds no wall "
                                f"particle (they lie every dx = {s.dx:g} m); widen it to at least dx or move it")
        if probe.type == "pressure":
            point = np.array([[float(probe.x), float(probe.y)]])
            walls = s.positions[s.kind == WALL]
            near = np.einsum("ij,ij->i", walls - point, walls - point).min(initial=np.inf) < s.h * s.h
            if domain.outside(point)[0] and not near:
                return i, "x", (f"probe {probe.name!r}: the point ({probe.x:g}, {probe.y:g}) m lies beyond the walls, "
                                f"farther than h = {s.h:g} m from any wall particle: no fluid can reach it")
    return None


def _pressure(probe, s: ProbeState) -> float:
    x0, y0 = float(_required(probe, "x")), float(_required(probe, "y"))
    d = s.positions - np.array([x0, y0])
    r2 = np.einsum("ij,ij->i", d, d)
    sel = r2 < s.h * s.h  # fluid and wall particles alike
    if not sel.any():
        return 0.0  # in air: the gauge pressure of the air
    w = W(np.sqrt(r2[sel]), s.h, s.kernel)
    total = w.sum()
    if not total > 0.0:
        return 0.0
    return float(np.dot(w, s.pressure[sel]) / total)


def divergence_classes(nb, kind, free_surface, divergence):
    """The fluid particles each divergence measure averages over, as masks
    (interior, near_wall, near_surface, all) (docs/outputs.md):

    all:          fluid particles that are not free-surface particles (p = 0 there, and
                  D(u) is not controlled), with a finite D(u);
    near_wall:    of those, the ones with a wall particle within h (nb: the neighbour
                  lists, dry walls taken out);
    near_surface: of those, the ones with a free-surface particle and no wall particle
                  within h;
    interior:     the rest: neither a wall nor a free-surface particle within h."""
    fluid = kind == FLUID
    near_wall = count_in(nb.offsets, nb.indices, kind == WALL) > 0
    near_surface = count_in(nb.offsets, nb.indices, free_surface & fluid) > 0
    base = fluid & ~free_surface & np.isfinite(divergence)
    return (base & ~near_wall & ~near_surface, base & near_wall, base & near_surface & ~near_wall, base)


def _divergence(probe, s: ProbeState) -> float:
    if s.divergence is None:
        return float("nan")
    interior = s.interior
    if interior is None:
        nb = find_neighbours(np.asarray(s.positions, dtype=np.float64), s.h)
        interior = divergence_classes(nb, s.kind, s.free_surface, s.divergence)[0]
    if not interior.any():
        return float("nan")
    return float(np.abs(s.divergence[interior]).mean())


#: Probe type -> function(probe, state) -> float.
PROBE_FUNCTIONS = {
    "front": _front,
    "height": _height,
    "depth": _depth,
    "wall_pressure": _wall_pressure,
    "force": _force,
    "pressure": _pressure,
    "divergence": _divergence,
}


def _required(probe, key: str) -> Any:
    value = getattr(probe, key, None)
    if value is None:
        raise ValueError(f"probe {getattr(probe, 'name', '?')!r}: a {probe.type!r} "
                         f"probe needs {key!r}")
    return value


def probe_value(probe, state: ProbeState) -> float:
    """The value of one probe (anything with the attributes of
    :class:`sph.scene.Probe`); ValueError for an unknown ``probe.type``."""
    ptype = getattr(probe, "type", None)
    try:
        fn = PROBE_FUNCTIONS[ptype]
    except (KeyError, TypeError):
        raise ValueError(
            f"probe {getattr(probe, 'name', '?')!r}: unknown probe type {ptype!r}; "
            f"expected one of {', '.join(map(repr, PROBE_FUNCTIONS))}") from None
    return fn(probe, state)


def probe_values(probes: Iterable, state: ProbeState) -> list[float]:
    """Values of ``probes`` (e.g. ``scene.probes``), in their order, SI units: one
    per probe, three for a force probe (sph.scene.probe_columns)."""
    out = []
    for p in probes:
        v = probe_value(p, state)
        out.extend(v if isinstance(v, tuple) else (v,))
    return out
