"""Initial particle sets: fluid at the centres of a dx grid, one wall layer at spacing dx.

Fluid particles sit at the centres of a dx grid filling each water rectangle (so
its area is exactly count x dx^2). Wall particles lie on the wall lines of the
tank at spacing dx, corners included, one layer, with the wall normal into the
fluid from the geometry (the diagonal at a corner).
"""
import dataclasses
from dataclasses import dataclass

import numpy as np

FLUID, WALL = 0, 1
WALL_IDS = {"left": 0, "right": 1, "bottom": 2, "lid": 3}


@dataclass
class ParticleSet:
    positions: np.ndarray  # (N, 2)
    kind: np.ndarray  # (N,) int8: FLUID or WALL
    normals: np.ndarray  # (N, 2) wall normal into the fluid, 0 for fluid particles
    wall_id: np.ndarray  # (N,) int8: WALL_IDS value, -1 for fluid; corners belong to the bottom/lid
    volumes: np.ndarray  # (N,)
    dx: float

    @property
    def n(self):
        return self.positions.shape[0]

    @property
    def fluid(self):
        return self.kind == FLUID

    @property
    def wall(self):
        return self.kind == WALL


def fill_rectangle(x, y, dx):
    """Centres of the dx cells covering [x0, x1] x [y0, y1] (whole cells only)."""
    nx = int(round((x[1] - x[0]) / dx))
    ny = int(round((y[1] - y[0]) / dx))
    cx = x[0] + (np.arange(nx) + 0.5) * dx
    cy = y[0] + (np.arange(ny) + 0.5) * dx
    X, Y = np.meshgrid(cx, cy)
    return np.c_[X.ravel(), Y.ravel()]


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
    wpos, wnrm, wid = tank_walls(length, height, dx, lid)
    nf, nw = len(fluid), len(wpos)
    return ParticleSet(
        positions=np.vstack([fluid, wpos]),
        kind=np.r_[np.full(nf, FLUID, np.int8), np.full(nw, WALL, np.int8)],
        normals=np.vstack([np.zeros((nf, 2)), wnrm]),
        wall_id=np.r_[np.full(nf, -1, np.int8), wid.astype(np.int8)],
        volumes=np.full(nf + nw, dx * dx),
        dx=dx,
    )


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
    particles = build_particles(
        scene.tank.length, scene.tank.height,
        [(w.x, w.y) for w in scene.water], n.dx, scene.tank.lid,
    )
    return disorder_lattice(particles, n.disorder, n.seed)
