"""Initial particle sets: fluid at the centres of a dx grid, one wall layer at spacing dx.

Fluid particles sit at the centres of a dx grid filling each water rectangle (so
its area is exactly count x dx^2). Wall particles lie on the wall lines of the
tank at spacing dx, corners included, one layer, with the wall normal into the
fluid from the geometry (the diagonal at a corner).

With wall bodies of any shape (``[[walls]]``, sph.walls) a water region fills the
cells of its lattice whose centre lies in it, on the fluid side of every body and at
least dx/2 from its walls (a polygon's lattice is the one of cell centres
(i + 1/2) dx, (j + 1/2) dx; overlapping regions fill once). Each body adds its wall
particles; where a wall particle lies on another body's wall (a junction), its normal
is the sum of both walls' normals, and a wall particle whose side faces no fluid (a
body's face on the bed, the bed under a solid) is left out.
"""
import dataclasses
from dataclasses import dataclass

import numpy as np

from .walls import body_particles, inside_polygon, segments_of, signed_distance

FLUID, WALL = 0, 1
WALL_IDS = {"left": 0, "right": 1, "bottom": 2, "lid": 3}
FIRST_BODY = 4  # wall_id of the first [[walls]] body; body k has FIRST_BODY + k


@dataclass
class ParticleSet:
    positions: np.ndarray  # (N, 2)
    kind: np.ndarray  # (N,) int8: FLUID or WALL
    normals: np.ndarray  # (N, 2) wall normal into the fluid, 0 for fluid particles
    wall_id: np.ndarray  # (N,) int16: WALL_IDS value (FIRST_BODY + k for body k), -1 for fluid; corners
    # belong to the bottom/lid
    volumes: np.ndarray  # (N,)
    dx: float
    arc: np.ndarray | None = None  # (N,) body particles: arc length along their body (NaN elsewhere)

    @property
    def n(self):
        return self.positions.shape[0]

    @property
    def fluid(self):
        return self.kind == FLUID

    @property
    def wall(self):
        return self.kind == WALL


def whole_cells(extent, dx):
    """The number of dx cells a lattice puts across ``extent`` (the nearest whole number)."""
    return int(round(extent / dx))


def fill_rectangle(x, y, dx):
    """Centres of the dx cells covering [x0, x1] x [y0, y1] (whole cells only)."""
    nx = whole_cells(x[1] - x[0], dx)
    ny = whole_cells(y[1] - y[0], dx)
    cx = x[0] + (np.arange(nx) + 0.5) * dx
    cy = y[0] + (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(cx, cy)
    return np.c_[X.ravel(), Y.ravel()]


def lattice_shortfalls(water, dx, tolerance=0.01):
    """Where the dx lattice does not fill a rectangular water region (sph.scene.Water)
    to within ``tolerance`` of its width or height: (region index, "width" or
    "height", the filled extent, the region's), the filled extent a whole number of
    spacings (:func:`fill_rectangle`)."""
    out = []
    for k, w in enumerate(water):
        if w.points is not None:
            continue
        for name, (a, b) in (("width", w.x), ("height", w.y)):
            filled = whole_cells(b - a, dx) * dx
            if abs(filled - (b - a)) > tolerance * (b - a) * (1.0 + 1e-9):
                out.append((k, name, filled, b - a))
    return out


def tank_walls(length, height, dx, lid=False):
    """Wall particles of a tank [0, length] x [0, height]: positions, normals, wall ids."""
    nx = max(int(round(length / dx)), 1)
    ny = max(int(round(height / dx)), 1)
    xs = np.linspace(0.0, length, nx + 1)
    ys = np.linspace(0.0, height, ny + 1)
    s = 1.0 / np.sqrt(2.0)
    pos, nrm, ids = [], [], []

    def add(p, n, wid):
        pos.append(p)
        nrm.append(np.broadcast_to(n, p.shape))
        ids.append(np.full(len(p), wid))

    # bottom, corners included
    add(np.c_[xs, np.zeros_like(xs)], (0.0, 1.0), WALL_IDS["bottom"])
    nrm[-1] = nrm[-1].copy()
    nrm[-1][0] = (s, s)
    nrm[-1][-1] = (-s, s)
    top = ys[1:-1] if lid else ys[1:]
    add(np.c_[np.zeros_like(top), top], (1.0, 0.0), WALL_IDS["left"])
    add(np.c_[np.full_like(top, length), top], (-1.0, 0.0), WALL_IDS["right"])
    if lid:
        add(np.c_[xs, np.full_like(xs, height)], (0.0, -1.0), WALL_IDS["lid"])
        nrm[-1] = nrm[-1].copy()
        nrm[-1][0] = (s, -s)
        nrm[-1][-1] = (-s, -s)
    return np.vstack(pos), np.vstack(nrm), np.concatenate(ids)


def build_particles(length, height, water, dx, lid=False):
    """Particle set of a tank with water rectangles ``water = [((x0, x1), (y0, y1)), ...]``.

    Fluid particles come first, then wall particles.
    """
    fluid = np.vstack([fill_rectangle(x, y, dx) for x, y in water])
    return particle_set(fluid, *tank_walls(length, height, dx, lid), dx)


def particle_set(fluid, wall_positions, wall_normals, wall_ids, dx, wall_arc=None):
    """ParticleSet of fluid positions followed by wall particles (positions, normals
    into the fluid, wall ids, and for body particles their arc length)."""
    nf, nw = len(fluid), len(wall_positions)
    return ParticleSet(
        positions=np.vstack([fluid, wall_positions]),
        kind=np.r_[np.full(nf, FLUID, np.int8), np.full(nw, WALL, np.int8)],
        normals=np.vstack([np.zeros((nf, 2)), wall_normals]),
        wall_id=np.r_[np.full(nf, -1, np.int16), np.asarray(wall_ids).astype(np.int16)],
        volumes=np.full(nf + nw, dx * dx),
        dx=dx,
        arc=None if wall_arc is None else np.r_[np.full(nf, np.nan), wall_arc],
    )


def fill_water(water, dx, segments, tank=None):
    """Fluid positions of the water regions (sph.scene.Water) on the fluid side of
    ``segments`` (sph.walls.Segments), at least dx/2 from the nearest one, inside
    ``tank`` (a TankDomain, or None); where regions overlap, a point closer than dx/2
    to one of an earlier region is left out."""
    parts = []
    for w in water:
        if w.points is None:
            parts.append(fill_rectangle(w.x, w.y, dx))
            continue
        p = np.asarray(w.points)
        i = np.arange(np.floor(p[:, 0].min() / dx), np.ceil(p[:, 0].max() / dx) + 1)
        j = np.arange(np.floor(p[:, 1].min() / dx), np.ceil(p[:, 1].max() / dx) + 1)
        X, Y = np.meshgrid((i + 0.5) * dx, (j + 0.5) * dx)
        pts = np.c_[X.ravel(), Y.ravel()]
        parts.append(pts[inside_polygon(pts[:, 0], pts[:, 1], p)])
    pts = np.vstack(parts)
    keep = signed_distance(pts[:, 0], pts[:, 1], segments) >= 0.5 * dx * (1.0 - 1e-9)
    if tank is not None:
        keep &= tank.contains(pts[:, 0], pts[:, 1])
    pts = pts[keep]
    if len(parts) > 1:  # overlapping regions fill once, on whichever lattice filled first
        from scipy.spatial import cKDTree

        pairs = cKDTree(pts).query_pairs(0.5 * dx * (1.0 - 1e-9), output_type="ndarray")
        later = np.zeros(len(pts), dtype=bool)
        later[pairs.max(axis=1)] = True
        pts = pts[~later]
    return pts


def _tank_segments(tank):
    """The walls of a [tank] as segments (sph.walls.Segments), one body."""
    L, H = tank.length, tank.height
    bodies = [(((0.0, H), (0.0, 0.0), (L, 0.0), (L, H)), False)]
    if tank.lid:
        bodies = [(((0.0, H), (0.0, 0.0), (L, 0.0), (L, H), (0.0, H)), False)]
    return segments_of(bodies)


def _junction_normals(positions, normals, owner, segments, tol):
    """Normals with the normal of every other body's segment the particle lies on
    added (unit; zero where they cancel)."""
    out = normals.copy()
    for k in range(segments.n):
        a, b = segments.a[k], segments.b[k]
        e = b - a
        t = np.clip(((positions - a) @ e) / (e @ e), 0.0, 1.0)
        d = np.hypot(*(positions - (a + t[:, None] * e)).T)
        on = (d < tol) & (owner != segments.body[k])
        out[on] += segments.normal[k]
    norm = np.hypot(out[:, 0], out[:, 1])
    ok = norm > 0.1
    out[ok] /= norm[ok, None]
    out[~ok] = 0.0
    return out


COINCIDENT = 0.3  # wall particles closer than this fraction of dx are one (a body's vertex on another's wall)


def _first_apart(positions, order, distance):
    """The indices of ``order`` that lie at least ``distance`` from every earlier kept one."""
    from scipy.spatial import cKDTree

    if len(order) == 0:
        return order
    tree = cKDTree(positions[order])
    taken = np.zeros(len(order), dtype=bool)
    dropped = np.zeros(len(order), dtype=bool)
    for k in range(len(order)):
        if dropped[k]:
            continue
        taken[k] = True
        for m in tree.query_ball_point(positions[order[k]], distance):
            if m > k:
                dropped[m] = True
    return order[taken]


def _subset(segments, rows):
    return type(segments)(segments.a[rows], segments.b[rows], segments.normal[rows], segments.body[rows])


def build_scene_particles(tank, bodies, water, dx):
    """Particle set of a tank (a sph.scene.Tank, or None), wall bodies (sph.scene.Wall)
    and water regions (sph.scene.Water). Fluid particles come first, then the
    tank's wall particles, then the bodies'."""
    from .domain import TankDomain
    tank_domain = TankDomain.of(tank) if tank is not None else None
    segments = segments_of([(b.points, b.closed) for b in bodies])
    fluid = fill_water(water, dx, segments, tank_domain)
    bp = body_particles([(b.points, b.closed) for b in bodies], dx)
    pos, nrm, wid = [bp.positions], [bp.normals], [FIRST_BODY + bp.body]
    arc = [bp.arc]
    owner = [bp.body + 1]  # 0: the tank, k + 1: body k (the segments of ``every`` alike)
    every = type(segments)(segments.a, segments.b, segments.normal, segments.body + 1)
    if tank is not None:
        tpos, tnrm, tid = tank_walls(tank.length, tank.height, dx, tank.lid)
        tank_seg = _tank_segments(tank)
        every = type(segments)(np.vstack([tank_seg.a, every.a]), np.vstack([tank_seg.b, every.b]),
                               np.vstack([tank_seg.normal, every.normal]),
                               np.r_[np.zeros(tank_seg.n, dtype=np.int64), every.body])
        pos.insert(0, tpos)
        nrm.insert(0, tnrm)
        wid.insert(0, tid)
        arc.insert(0, np.full(len(tpos), np.nan))
        owner.insert(0, np.zeros(len(tpos), dtype=np.int64))
    wpos, wnrm, wid = np.vstack(pos), np.vstack(nrm), np.concatenate(wid)
    warc, owner = np.concatenate(arc), np.concatenate(owner)
    # the walls that stay put keep their particles where a moving body covers them at
    # t = 0 (it uncovers them as it moves; covered, they see no fluid and are dry) and
    # take no junction normal from it
    moves = np.array([False] + [b.motion is not None for b in bodies])  # by owner: 0 the tank, k + 1 body k
    on_fixed = ~moves[owner]
    fixed = every
    joined = _junction_normals(wpos, wnrm, owner, every, 1e-6 * dx)
    if moves.any():
        fixed = _subset(every, ~moves[every.body])
        joined = np.where(on_fixed[:, None], _junction_normals(wpos, wnrm, owner, fixed, 1e-6 * dx), joined)
    wnrm = joined
    probe = wpos + 0.5 * dx * wnrm
    keep = np.hypot(wnrm[:, 0], wnrm[:, 1]) > 0.0
    for walls, rows in ((fixed, on_fixed), (every, ~on_fixed)):
        keep[rows] &= ((signed_distance(probe[rows, 0], probe[rows, 1], walls) > 0.0)
                       & (signed_distance(wpos[rows, 0], wpos[rows, 1], walls) > -1e-6 * dx))  # not inside a body
    if tank_domain is not None:
        keep &= tank_domain.contains(probe[:, 0], probe[:, 1])
    # coincident particles are merged among the walls that stay put and among the moving
    # bodies, not across them: a moving body keeps its shape (its corner where it stands on
    # a fixed wall) and the fixed wall its own particles, which the body hides while it lies
    # on them (sph.domain.MovingWalls.hidden) and uncovers as it moves away
    candidates = np.flatnonzero(keep)
    kept = np.sort(np.concatenate([_first_apart(wpos, candidates[on_fixed[candidates]], COINCIDENT * dx),
                                   _first_apart(wpos, candidates[~on_fixed[candidates]], COINCIDENT * dx)]))
    return particle_set(fluid, wpos[kept], wnrm[kept], wid[kept], dx, warc[kept])


def disorder_lattice(particles, fraction, seed=0):
    """Move every fluid particle by a uniform random offset of up to ``fraction`` dx
    in x and in y (seeded): a disordered initial lattice, for stress tests."""
    if fraction == 0.0:
        return particles
    fluid = particles.kind == FLUID
    rng = np.random.default_rng(seed)
    pos = particles.positions.copy()
    pos[fluid] += rng.uniform(-fraction, fraction, (int(fluid.sum()), 2)) * particles.dx
    return dataclasses.replace(particles, positions=pos)


def scene_particles(scene):
    """Particle set of a validated :class:`sph.scene.Scene`."""
    n = scene.numerics
    if scene.walls or any(w.points is not None for w in scene.water):
        particles = build_scene_particles(scene.tank, scene.walls, scene.water, n.dx)
    else:
        particles = build_particles(
            scene.tank.length, scene.tank.height,
            [(w.x, w.y) for w in scene.water], n.dx, scene.tank.lid,
        )
    return disorder_lattice(particles, n.disorder, n.seed)
