"""Wall bodies of any shape: their segments, their wall particles, and the geometry
questions the solver asks of them.

A body is a polyline (``closed = false``: the fluid on its left as one walks from its
first point to its last) or a polygon (``closed = true``: a solid, the fluid outside
it). Each segment carries a unit normal into the fluid.

* :func:`signed_distance`: per body, the distance of points to its nearest segment,
  positive on the fluid's side of it (at a vertex shared by two segments, the side of
  the segment whose line the point lies farther from: the side of the corner), and the
  smallest over the bodies: the fluid's region is on the fluid side of every body;
* :func:`hold_off_segments`: positions kept at least a margin from every segment on
  its fluid side, or no closer than they already were (the wall guard);
* :func:`visible_pairs`: neighbour pairs that see each other, not across a solid and
  not behind a wall particle's normal;
* :func:`body_particles`: the wall particles of the bodies, at spacing dx along each
  segment, each with its normal into the fluid and its arc length along its body.
"""
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .neighbours import INDEX, Neighbours, _fill_within


@dataclass(frozen=True)
class Segments:
    """The segments of a set of bodies: a -> b, unit normal into the fluid."""

    a: np.ndarray  # (S, 2)
    b: np.ndarray  # (S, 2)
    normal: np.ndarray  # (S, 2)
    body: np.ndarray  # (S,) index of the body

    @property
    def n(self):
        return self.a.shape[0]


def signed_area(points):
    """Signed area of a polygon (> 0: counter-clockwise)."""
    p = np.asarray(points, dtype=np.float64)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def body_segments(points, closed):
    """(a, b, normal) of one body's segments, normals into the fluid."""
    p = np.asarray(points, dtype=np.float64)
    a = p if closed else p[:-1]
    b = np.roll(p, -1, axis=0) if closed else p[1:]
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    left = np.c_[-d[:, 1], d[:, 0]] / length[:, None]
    # a polygon is a solid with the fluid outside: its outward normal, the right of a
    # counter-clockwise walk
    outward = closed and signed_area(p) > 0.0
    return a, b, -left if outward else left


def segments_of(bodies):
    """:class:`Segments` of ``bodies``, a sequence of (points, closed)."""
    parts = [body_segments(points, closed) for points, closed in bodies]
    if not parts:
        empty = np.zeros((0, 2))
        return Segments(empty, empty, empty, np.zeros(0, dtype=np.int64))
    return Segments(
        np.vstack([p[0] for p in parts]), np.vstack([p[1] for p in parts]),
        np.vstack([p[2] for p in parts]),
        np.concatenate([np.full(len(p[0]), k, dtype=np.int64) for k, p in enumerate(parts)]),
    )


# --------------------------------------------------------------------------- #
# Distance to the walls
# --------------------------------------------------------------------------- #


@njit(cache=True, parallel=True)
def _signed_distance(px, py, a, b, nrm, body, out):
    n = px.shape[0]
    s_count = a.shape[0]
    for i in prange(n):
        result = np.inf
        k = 0
        while k < s_count:  # the segments of one body are contiguous
            best = np.inf
            side = 0.0
            first = k
            while k < s_count and body[k] == body[first]:
                ex = b[k, 0] - a[k, 0]
                ey = b[k, 1] - a[k, 1]
                rx = px[i] - a[k, 0]
                ry = py[i] - a[k, 1]
                t = (rx * ex + ry * ey) / (ex * ex + ey * ey)
                t = min(max(t, 0.0), 1.0)
                fx = rx - t * ex
                fy = ry - t * ey
                d2 = fx * fx + fy * fy
                s = rx * nrm[k, 0] + ry * nrm[k, 1]  # the point's side of the segment's line
                tie = 1e-12 * (d2 + best) if best < np.inf else 0.0
                if d2 < best - tie:
                    best = d2
                    side = s
                elif d2 <= best + tie and abs(s) > abs(side):
                    side = s
                k += 1
            d = np.sqrt(best) if side > 0.0 else (-np.sqrt(best) if side < 0.0 else 0.0)
            result = min(result, d)
        out[i] = result


def signed_distance(x, y, segments):
    """The smallest over the bodies of the points' (x, y) signed distance to the
    body's nearest segment, positive on its fluid side: positive on the fluid's side
    of every body (+inf without segments)."""
    x = np.asarray(x, dtype=np.float64)
    shape = x.shape
    px = np.ascontiguousarray(x.ravel())
    py = np.ascontiguousarray(np.broadcast_to(np.asarray(y, dtype=np.float64), shape).ravel())
    out = np.empty(px.shape[0])
    if segments.n == 0:
        out[:] = np.inf
    else:
        _signed_distance(px, py, segments.a, segments.b, segments.normal, segments.body, out)
    return out.reshape(shape)


@njit(cache=True, parallel=True)
def _hold(old, new, a, b, nrm, margin, reach, out):
    n = new.shape[0]
    s_count = a.shape[0]
    for i in prange(n):
        x, y = new[i, 0], new[i, 1]
        for k in range(s_count):
            ex = b[k, 0] - a[k, 0]
            ey = b[k, 1] - a[k, 1]
            ee = ex * ex + ey * ey
            t_new = ((x - a[k, 0]) * ex + (y - a[k, 1]) * ey) / ee
            s_old = (old[i, 0] - a[k, 0]) * nrm[k, 0] + (old[i, 1] - a[k, 1]) * nrm[k, 1]
            # the segment holds a particle that comes over it from its fluid side
            if s_old < 0.0 or s_old > reach or t_new < 0.0 or t_new > 1.0:
                continue
            s_new = (x - a[k, 0]) * nrm[k, 0] + (y - a[k, 1]) * nrm[k, 1]
            need = min(s_old, margin)
            if s_new < need:
                x += (need - s_new) * nrm[k, 0]
                y += (need - s_new) * nrm[k, 1]
        # the ends of the segments (a convex corner, a wall's free end): no closer than
        # the margin, or than the particle was
        for k in range(s_count):
            for end in range(2):
                vx = a[k, 0] if end == 0 else b[k, 0]
                vy = a[k, 1] if end == 0 else b[k, 1]
                dx_new, dy_new = x - vx, y - vy
                d_new = np.sqrt(dx_new * dx_new + dy_new * dy_new)
                if d_new >= margin or d_new == 0.0:
                    continue
                dxo, dyo = old[i, 0] - vx, old[i, 1] - vy
                need = min(np.sqrt(dxo * dxo + dyo * dyo), margin)
                if d_new < need:
                    x = vx + dx_new * need / d_new
                    y = vy + dy_new * need / d_new
        out[i, 0] = x
        out[i, 1] = y


def hold_off_segments(old, new, segments, margin):
    """Positions ``new``, held at least ``margin`` from each segment they faced from its
    fluid side at ``old`` (and from each segment end), or no closer than they were."""
    out = np.empty_like(new)
    if segments.n == 0:
        out[:] = new
        return out
    _hold(np.ascontiguousarray(old, dtype=np.float64), np.ascontiguousarray(new, dtype=np.float64),
          segments.a, segments.b, segments.normal, float(margin), 4.0 * float(margin), out)
    return out


# --------------------------------------------------------------------------- #
# Visibility: the neighbour pairs that see each other
# --------------------------------------------------------------------------- #


@njit(cache=True)
def _crosses(x0, y0, x1, y1, a, b, k):
    """Whether the open segment (x0, y0) -> (x1, y1) crosses segment k (a point of it
    strictly between the pair's ends)."""
    ex, ey = x1 - x0, y1 - y0
    fx, fy = b[k, 0] - a[k, 0], b[k, 1] - a[k, 1]
    den = ex * fy - ey * fx
    if abs(den) <= 1e-9 * np.sqrt((ex * ex + ey * ey) * (fx * fx + fy * fy)):  # parallel
        return False
    gx, gy = a[k, 0] - x0, a[k, 1] - y0
    t = (gx * fy - gy * fx) / den  # along the pair
    u = (gx * ey - gy * ex) / den  # along the wall segment
    eps = 1e-9
    return (t > eps) and (t < 1.0 - eps) and (u >= -eps) and (u <= 1.0 + eps)


@njit(cache=True, parallel=True)
def _visible(offsets, indices, pos, normals, is_wall, a, b, lo, hi, tol, keep):
    n = offsets.shape[0] - 1
    s_count = a.shape[0]
    counts = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        m = 0
        xi, yi = pos[i, 0], pos[i, 1]
        for q in range(offsets[i], offsets[i + 1]):
            j = indices[q]
            xj, yj = pos[j, 0], pos[j, 1]
            ok = True
            if is_wall[i] and normals[i, 0] * (xj - xi) + normals[i, 1] * (yj - yi) < -tol:
                ok = False
            if ok and is_wall[j] and normals[j, 0] * (xi - xj) + normals[j, 1] * (yi - yj) < -tol:
                ok = False
            if ok:
                bx0, bx1 = min(xi, xj), max(xi, xj)
                by0, by1 = min(yi, yj), max(yi, yj)
                for k in range(s_count):
                    if hi[k, 0] < bx0 or lo[k, 0] > bx1 or hi[k, 1] < by0 or lo[k, 1] > by1:
                        continue
                    # (from the lower index to the higher: the same round-off both ways)
                    crossed = (_crosses(xi, yi, xj, yj, a, b, k) if i < j
                               else _crosses(xj, yj, xi, yi, a, b, k))
                    if crossed:
                        ok = False
                        break
            keep[q] = ok
            m += ok
        counts[i] = m
    return counts


def visible_pairs(nb, positions, normals, is_wall, segments, dx):
    """The pairs of ``nb`` that see each other: the line between them crosses no
    segment of ``segments``, and neither is a wall particle whose normal points away
    from the other (by more than 1e-6 dx). The rule is symmetric, so a symmetric
    pattern stays symmetric."""
    if segments.n == 0:
        return nb
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    lo = np.minimum(segments.a, segments.b)
    hi = np.maximum(segments.a, segments.b)
    keep = np.empty(nb.n_pairs, dtype=np.bool_)
    counts = _visible(nb.offsets, nb.indices, pos, np.ascontiguousarray(normals, dtype=np.float64),
                      np.ascontiguousarray(is_wall, dtype=np.bool_), segments.a, segments.b, lo, hi,
                      1e-6 * dx, keep)
    if keep.all():
        return nb
    offsets = np.zeros(nb.n + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    m = int(offsets[-1])
    indices = np.empty(m, dtype=INDEX)
    r = np.empty(m)
    e = np.empty((m, 2))
    # (the Verlet list's fill of flagged candidates: r_ij and e_ij as every search writes them)
    _fill_within(nb.offsets, nb.indices, pos, keep, np.ones(nb.n, dtype=np.bool_), offsets, indices, r, e)
    return Neighbours(offsets, indices, r, e, nb.h)


# --------------------------------------------------------------------------- #
# Wall particles
# --------------------------------------------------------------------------- #


@dataclass(frozen=True)
class BodyParticles:
    positions: np.ndarray  # (M, 2)
    normals: np.ndarray  # (M, 2) unit, into the fluid
    body: np.ndarray  # (M,) index of the body
    arc: np.ndarray  # (M,) arc length along the body from its first point


def _unit(v):
    return v / np.hypot(v[..., 0], v[..., 1])[..., None]


def one_body_particles(points, closed, dx):
    """(positions, normals, arc) of one body's wall particles: at spacing
    L / round(L / dx) along each segment of length L, its vertices included, the
    normal at a vertex the bisector of its two segments' normals."""
    p = np.asarray(points, dtype=np.float64)
    a, b, nrm = body_segments(p, closed)
    length = np.hypot(*(b - a).T)
    count = np.maximum(np.rint(length / dx).astype(np.int64), 1)
    s_count = len(a)
    pos, nor, arc = [], [], []
    start = 0.0
    for k in range(s_count):
        f = np.arange(count[k]) / count[k]
        pos.append(a[k] + f[:, None] * (b[k] - a[k]))
        nk = np.repeat(nrm[k][None, :], count[k], axis=0)
        # the vertex at the segment's start: shared with the previous segment
        prev = (k - 1) % s_count if closed else k - 1
        if prev >= 0:
            nk[0] = _unit(nrm[prev] + nrm[k])
        nor.append(nk)
        arc.append(start + f * length[k])
        start += length[k]
    if not closed:  # the last point
        pos.append(b[-1][None, :])
        nor.append(nrm[-1][None, :])
        arc.append(np.array([start]))
    return np.vstack(pos), np.vstack(nor), np.concatenate(arc)


def body_particles(bodies, dx):
    """:class:`BodyParticles` of ``bodies``, a sequence of (points, closed)."""
    parts = [one_body_particles(points, closed, dx) for points, closed in bodies]
    if not parts:
        z = np.zeros((0, 2))
        return BodyParticles(z, z, np.zeros(0, dtype=np.int64), np.zeros(0))
    return BodyParticles(
        np.vstack([q[0] for q in parts]), np.vstack([q[1] for q in parts]),
        np.concatenate([np.full(len(q[0]), k, dtype=np.int64) for k, q in enumerate(parts)]),
        np.concatenate([q[2] for q in parts]),
    )


# --------------------------------------------------------------------------- #
# Polygon tests
# --------------------------------------------------------------------------- #


def inside_polygon(x, y, points):
    """Mask of the points (x, y) inside the polygon ``points`` (even-odd rule)."""
    p = np.asarray(points, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    inside = np.zeros(np.broadcast(x, y).shape, dtype=bool)
    q = np.roll(p, -1, axis=0)
    for (x0, y0), (x1, y1) in zip(p, q):
        if y0 == y1:
            continue
        straddles = (y0 > y) != (y1 > y)
        cross = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= straddles & (x < cross)
    return inside


def _segments_intersect(p0, p1, q0, q1):
    """Whether the closed segments p0-p1 and q0-q1 share a point."""
    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return 0 if v == 0 else (1 if v > 0 else -1)

    def on(a, b, c):  # c on segment a-b, given collinear
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    o1, o2 = orient(p0, p1, q0), orient(p0, p1, q1)
    o3, o4 = orient(q0, q1, p0), orient(q0, q1, p1)
    if o1 != o2 and o3 != o4:
        return True
    return ((o1 == 0 and on(p0, p1, q0)) or (o2 == 0 and on(p0, p1, q1))
            or (o3 == 0 and on(q0, q1, p0)) or (o4 == 0 and on(q0, q1, p1)))


def crossing_pairs(a0, a1, b0, b1):
    """(i, j) of the segments a0[i]-a1[i] and b0[j]-b1[j] that cross each other: each
    one's ends strictly on either side of the other's line (touching is not crossing)."""
    def side(p, q, r):  # (m, n) orientation of r[n] about p[m]-q[m]
        return np.sign((q[:, None, 0] - p[:, None, 0]) * (r[None, :, 1] - p[:, None, 1])
                       - (q[:, None, 1] - p[:, None, 1]) * (r[None, :, 0] - p[:, None, 0]))
    cross = (side(a0, a1, b0) * side(a0, a1, b1) < 0) & (side(b0, b1, a0).T * side(b0, b1, a1).T < 0)
    return np.argwhere(cross)


def self_intersection(points, closed):
    """(i, j) of the first two non-adjacent segments (segment i runs from vertex i to
    vertex i + 1) that meet, or None: a simple polyline or polygon."""
    p = [tuple(map(float, v)) for v in points]
    n = len(p)
    s = n if closed else n - 1
    for i in range(s):
        for j in range(i + 1, s):
            adjacent = j == i + 1 or (closed and i == 0 and j == s - 1)
            a0, a1 = p[i], p[(i + 1) % n]
            b0, b1 = p[j], p[(j + 1) % n]
            if adjacent:
                # adjacent segments share one vertex; they meet elsewhere only when
                # they fold back onto each other
                shared = a1 if j == i + 1 else a0
                other_a = a0 if j == i + 1 else a1
                other_b = b1 if j == i + 1 else b0
                u = (other_a[0] - shared[0], other_a[1] - shared[1])
                v = (other_b[0] - shared[0], other_b[1] - shared[1])
                if u[0] * v[1] - u[1] * v[0] == 0 and u[0] * v[0] + u[1] * v[1] > 0:
                    return (i, j)
                continue
            if _segments_intersect(a0, a1, b0, b1):
                return (i, j)
    return None
