"""The region the fluid may occupy, and the geometry questions the solver asks of it.

Three questions are asked of the walls, each in one place:

* ``contains(points)``: is a point on the fluid's side of every wall (the contact-line
  reference of a wall particle is the part of its support that satisfies it);
* ``hold(old, new, margin)``: positions kept at least ``margin`` from every wall, or no
  closer than they already were (the wall guard and the shift);
* ``outside(points)``: points that have left the region (a blow-up).

A rectangular tank [0, length] x [0, height] has a bed and two side walls, and a lid at
y = height only when the scene has one: an open tank's region extends upwards without
bound, so a jet may rise above its side walls. Wall bodies of any shape (sph.walls)
bound it by the fluid's side of every body (the side of the body's nearest segment),
inside the tank when the scene has one as well. ``scene_domain(scene)`` gives a
scene's.
"""
from dataclasses import dataclass

import numpy as np

from .motion import kinematics, rotation
from .walls import Segments, hold_off_segments, segments_of, signed_distance


@dataclass(frozen=True)
class TankDomain:
    length: float
    height: float
    lid: bool

    @classmethod
    def of(cls, tank):
        """The domain of a scene's ``[tank]``."""
        return cls(float(tank.length), float(tank.height), bool(tank.lid))

    def contains(self, x, y):
        """Mask of the points (x, y) strictly inside the walls."""
        x, y = np.asarray(x), np.asarray(y)
        inside = (x > 0.0) & (x < self.length) & (y > 0.0)
        return inside & (y < self.height) if self.lid else inside

    def outside(self, points):
        """Mask of the points beyond a wall line (on it counts as inside)."""
        x, y = points[:, 0], points[:, 1]
        out = (x < 0.0) | (x > self.length) | (y < 0.0)
        return out | (y > self.height) if self.lid else out

    def hold(self, old, new, margin):
        """Positions ``new``, held at least ``margin`` from each wall line, or no closer
        than ``old`` was."""
        out = new.copy()
        out[:, 0] = np.maximum(out[:, 0], np.minimum(old[:, 0], margin))
        out[:, 0] = np.minimum(out[:, 0], np.maximum(old[:, 0], self.length - margin))
        out[:, 1] = np.maximum(out[:, 1], np.minimum(old[:, 1], margin))
        if self.lid:
            out[:, 1] = np.minimum(out[:, 1], np.maximum(old[:, 1], self.height - margin))
        return out


@dataclass(frozen=True)
class WallsDomain:
    """The region of a tank (or None) and wall bodies (:class:`sph.walls.Segments`): a
    point is in it when it is in the tank and on the fluid's side of every body."""
    tank: TankDomain | None
    segments: Segments

    def contains(self, x, y):
        inside = signed_distance(x, y, self.segments) > 0.0
        return inside & self.tank.contains(x, y) if self.tank is not None else inside

    def outside(self, points):
        out = signed_distance(points[:, 0], points[:, 1], self.segments) < 0.0
        return out | self.tank.outside(points) if self.tank is not None else out

    def hold(self, old, new, margin):
        held = self.tank.hold(old, new, margin) if self.tank is not None else new
        return hold_off_segments(old, held, self.segments, margin)


def scene_domain(scene):
    """The region of a scene: its [tank]'s (TankDomain), or with [[walls]] bodies a
    WallsDomain."""
    tank = TankDomain.of(scene.tank) if scene.tank is not None else None
    if not scene.walls:
        return tank
    return WallsDomain(tank, segments_of([(w.points, w.closed) for w in scene.walls]))


@dataclass(frozen=True)
class MovingBody:
    """A wall body that moves (sph.motion): its particle rows with their scene positions
    and normals, and its scene outline."""
    index: int  # its place in scene.walls
    motion: object  # sph.scene.Motion
    rows: np.ndarray
    x0: np.ndarray
    n0: np.ndarray
    points: np.ndarray
    closed: bool


class MovingWalls:
    """The region of a scene whose wall bodies move, at any time: every body placed by
    its motion (the others where the scene draws them), the moving bodies' particles
    and normals, and the wall guard against walls that move."""

    def __init__(self, scene, particles):
        from .particles import FIRST_BODY, WALL
        self.tank = TankDomain.of(scene.tank) if scene.tank is not None else None
        self.outlines = [(np.asarray(w.points, dtype=float), w.closed, w.motion) for w in scene.walls]
        self.moving = [MovingBody(k, w.motion, rows, particles.positions[rows].copy(), particles.normals[rows].copy(),
                                  np.asarray(w.points, dtype=float), w.closed)
                       for k, w in enumerate(scene.walls) if w.motion is not None
                       for rows in [np.flatnonzero(particles.wall_id == FIRST_BODY + k)]]
        fixed = [(p, c) for p, c, m in self.outlines if m is None]
        self.fixed = WallsDomain(self.tank, segments_of(fixed)) if fixed else self.tank
        moving = np.concatenate([b.rows for b in self.moving])
        self.moving_rows = moving
        self.fixed_wall_rows = np.setdiff1d(np.flatnonzero(particles.kind == WALL), moving)

    def domain(self, t):
        """The region at time t (a WallsDomain)."""
        placed = [(p if m is None else kinematics(m, t).position(p), c) for p, c, m in self.outlines]
        return WallsDomain(self.tank, segments_of(placed))

    def place(self, t, positions, velocity, normals):
        """Write the moving bodies' particles' positions, velocities and normals at time t
        into those arrays (their rows)."""
        for b in self.moving:
            k = kinematics(b.motion, t)
            positions[b.rows] = k.position(b.x0)
            velocity[b.rows] = k.velocity(b.x0)
            normals[b.rows] = b.n0 @ rotation(k.theta).T

    def hidden(self, positions, distance):
        """(N,) the particles of the walls that stay put within ``distance`` of a moving
        body's particle at ``positions``: one wall where the body lies on theirs (its
        corner standing on the bed), counted once, as the body's."""
        from scipy.spatial import cKDTree

        out = np.zeros(len(positions), dtype=bool)
        body = positions[self.moving_rows]
        lo, hi = body.min(axis=0) - distance, body.max(axis=0) + distance
        fixed = positions[self.fixed_wall_rows]
        near = np.flatnonzero(np.all((fixed >= lo) & (fixed <= hi), axis=1))
        if near.size:
            d, _ = cKDTree(body).query(fixed[near], distance_upper_bound=distance)
            out[self.fixed_wall_rows[near[d < distance]]] = True
        return out

    def largest_speed(self, t):
        """The moving bodies' largest particle speed at time t (m/s)."""
        speeds = [np.max(np.hypot(*kinematics(b.motion, t).velocity(b.x0).T), initial=0.0) for b in self.moving]
        return float(max(speeds, default=0.0))

    def hold(self, old, new, margin, t_old, t_new):
        """Positions ``new`` (at t_new) held at least ``margin`` from every wall, or no
        closer than ``old`` (at t_old) was: against a moving body, ``old`` as the body
        carried it, so that a wall that advances pushes the fluid ahead of it."""
        out = self.fixed.hold(old, new, margin) if self.fixed is not None else new.copy()
        for b in self.moving:
            k0, k1 = kinematics(b.motion, t_old), kinematics(b.motion, t_new)
            carried = k1.position(k0.to_scene(old))
            segments = segments_of([(k1.position(b.points), b.closed)])
            out = hold_off_segments(carried, out, segments, margin)
        return out
