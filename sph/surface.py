"""Free-surface and dry-wall detection (docs/method.md section 5, paper eq. 35).

Fluid particles are free-surface particles if any of
  (a) kernel sum  sum_j V_j W_ij (self included) < kernel_sum,
  (b) lopsidedness |sum_j V_j W_ij e_ij| / max(kernel sum, 1) > lopsided (relative to
      a full support: in a compressed support the absolute moment grows with the packing),
  (c) |B2_xx| + |B2_yy| + |B2_xy| > b2_norm, with B2 of the paper's weight
      phi = W/r whatever weight the equations use: the threshold is the paper's,
      tuned for that weight (scaling it for phi = W' flags wall-corner particles),
or their operators are undefined (an isolated particle or a splash).
Wall particles only by (d): the relative determinant of sum_j V_j W_ij e_ij e_ij
below b1_det (neighbours on a line: the wall above the water, the dry bed), or no
fluid particle in their support. Dry wall particles are outside the fluid: p = 0,
and out of every neighbour sum.
Wet wall particles with fewer fluid neighbours than ``contact_fraction`` of a bed
particle's under still water sit at a contact line (the bed under the tip of a
surge, the wall at the water line): their Neumann row, on one or two fluid
neighbours, is ill-conditioned. They take the hydrostatic extrapolation of their
fluid neighbours' pressure instead (sph.pressure) and stay in the neighbour sums,
where they keep the support of the fluid particles' operators.
"""
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .kernel import kernel_code, kernel_value
from .neighbours import count_in
from .vectors import lengths


@dataclass(frozen=True)
class SurfaceThresholds:
    kernel_sum: float = 0.80
    lopsided: float = 0.25
    b2_norm: float = 14.0
    b1_det: float = 1e-6
    contact_fraction: float = 0.5  # wet walls with fewer fluid neighbours than this fraction of a
    # wall's under still water are contact-line particles: p = 0, kept in the sums


@njit(cache=True, parallel=True)
def _moments(offsets, indices, w, e, volumes, w0, rows):
    n = offsets.shape[0] - 1
    ksum = np.zeros(n)
    lop = np.zeros((n, 2))
    rel_det = np.zeros(n)
    for i in prange(n):
        if not rows[i]:
            continue
        s = volumes[i] * w0
        lx = ly = m00 = m01 = m11 = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            vw = volumes[indices[k]] * w[k]
            s += vw
            lx += vw * e[k, 0]
            ly += vw * e[k, 1]
            m00 += vw * e[k, 0] * e[k, 0]
            m01 += vw * e[k, 0] * e[k, 1]
            m11 += vw * e[k, 1] * e[k, 1]
        ksum[i] = s
        lop[i, 0] = lx
        lop[i, 1] = ly
        half_trace = 0.5 * (m00 + m11)
        if half_trace > 0.0:
            rel_det[i] = (m00 * m11 - m01 * m01) / (half_trace * half_trace)
    return ksum, lop, rel_det


def kernel_moments(offsets, indices, w, e, volumes, w0, rows=None):
    """Per particle: kernel sum (self included, self weight w0), lopsidedness
    vector sum_j V_j W_ij e_ij, and relative determinant of sum_j V_j W_ij e e;
    only in ``rows`` (a mask; all by default), zero elsewhere."""
    n = offsets.shape[0] - 1
    rows = np.ones(n, dtype=np.bool_) if rows is None else np.ascontiguousarray(rows, np.bool_)
    if rows.shape != (n,):
        raise ValueError(f"rows: expected a mask of shape ({n},), got {rows.shape}")
    return _moments(offsets, indices, w, e, volumes, w0, rows)


def self_weight(h, kernel="quadratic"):
    return kernel_value(0.0, h, kernel_code(kernel))


def bed_fluid_count(h_over_dx):
    """Fluid particles in the support of a wall particle under still water: the
    wall particles sit at the cell corners (i dx, 0), the fluid at the cell centres
    ((i + 1/2) dx, (j + 1/2) dx), j >= 0. (Counting the fluid at (i dx, (j + 1/2) dx)
    instead gives the same 8 at h/dx = 2.5 but 13 instead of 16 at h/dx = 3.)"""
    m = int(np.ceil(h_over_dx)) + 1
    i, j = np.meshgrid(np.arange(-m, m), np.arange(m + 1))
    return int(np.sum((i + 0.5) ** 2 + (j + 0.5) ** 2 < h_over_dx**2))


def corner_fluid_count(h_over_dx):
    """Fluid particles in the support of a corner wall particle under still water."""
    m = int(np.ceil(h_over_dx)) + 1
    i, j = np.meshgrid(np.arange(m + 1), np.arange(m + 1))
    return int(np.sum((i + 0.5) ** 2 + (j + 0.5) ** 2 < h_over_dx**2))


def submerged_counts(positions, is_wall, domain, h, h_over_dx, resolution=16):
    """Per wall particle: the fluid neighbours it would have under still water,
    as the bed count (bed_fluid_count) scaled by the part of its support inside the
    fluid's region (``domain.contains``, sph.domain: an open tank has no top) relative
    to a bed particle's half disc; 0 for
    fluid particles. A corner particle gets a quarter-disc's worth, a wall particle
    within h of a corner the part the other wall leaves. By area, not by lattice
    sites, so that a lattice that does not fit the tank does not raise it."""
    t = (np.arange(2 * resolution) + 0.5) / resolution - 1.0  # points in [-1, 1]^2 (units of h)
    px, py = np.meshgrid(t, t)
    disc = px**2 + py**2 < 1.0
    half = np.count_nonzero(disc & (py > 0))
    out = np.zeros(len(positions))
    for k in np.nonzero(is_wall)[0]:
        x, y = positions[k, 0] + h * px, positions[k, 1] + h * py
        inside = disc & domain.contains(x, y)
        out[k] = bed_fluid_count(h_over_dx) * np.count_nonzero(inside) / half
    return out


def dry_walls(nb, volumes, w, is_wall, normals, thresholds, h, dx, kernel="quadratic", submerged=None):
    """Criterion (d): wall particles outside the fluid (dry), and wet wall
    particles at a contact line (contact): (dry, contact) masks.

    submerged: per wall particle, its fluid neighbours under still water
    (:func:`submerged_counts`); without it a wall particle is compared with a bed
    particle, and a corner particle (diagonal normal) with a corner's quarter."""
    _, _, rel_det = kernel_moments(nb.offsets, nb.indices, w, nb.e, volumes, self_weight(h, kernel), is_wall)
    fluid_neighbours = count_in(nb.offsets, nb.indices, ~is_wall, is_wall)
    dry = is_wall & ((rel_det < thresholds.b1_det) | (fluid_neighbours == 0))
    # under water a corner particle (diagonal normal) has a quarter of the fluid
    # support, a wall particle half of it: the contact test compares with its own
    if submerged is None:
        corner = (normals[:, 0] != 0.0) & (normals[:, 1] != 0.0)
        submerged = np.where(corner, corner_fluid_count(h / dx), bed_fluid_count(h / dx))
    contact = is_wall & ~dry & (fluid_neighbours < thresholds.contact_fraction * submerged)
    return dry, contact


def free_surface(nb, detector, valid, volumes, w, is_fluid, thresholds, h, kernel):
    """Criteria (a)-(c) for fluid particles; returns (flags, outward unit normals).

    detector: consistent operators with the paper's weight (their B2 for (c));
    valid: (N,) where the equations' operators are defined (elsewhere: free surface).
    """
    ksum, lop, _ = kernel_moments(nb.offsets, nb.indices, w, nb.e, volumes, self_weight(h, kernel))
    lop_norm = lengths(lop)
    B2 = detector.B2
    b2 = np.abs(B2[:, 0, 0]) + np.abs(B2[:, 1, 1]) + np.abs(B2[:, 0, 1])
    # (b) relative to a full support: in an overfull (compressed) support the absolute
    # moment grows with the packing. Unscaled it flagged a pile of particles compressed
    # into the bed-wall corner at the impact (kernel sums 2-4.8) as free surface, p = 0,
    # which let the pile grow (coarse Zhou, c_a = 0.05). Unchanged where the sum is <= 1.
    lop_relative = lop_norm / np.maximum(ksum, 1.0)
    flags = ((ksum < thresholds.kernel_sum) | (lop_relative > thresholds.lopsided)
             | ~(b2 <= thresholds.b2_norm) | ~valid)  # NaN B2 counts as flagged
    normals = np.divide(lop, lop_norm[:, None], out=np.zeros_like(lop), where=lop_norm[:, None] > 0)
    return flags & is_fluid, normals


@njit(cache=True, parallel=True)
def _normals_out_of_walls(offsets, indices, is_wall, wall_normals, flags, normals, contact_cosine):
    n = offsets.shape[0] - 1
    for i in prange(n):
        if not flags[i]:
            continue
        nx, ny = normals[i, 0], normals[i, 1]
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if not is_wall[j]:
                continue
            wx, wy = wall_normals[j, 0], wall_normals[j, 1]
            d = nx * wx + ny * wy
            if abs(d) < contact_cosine:
                nx -= d * wx
                ny -= d * wy
        norm = np.sqrt(nx * nx + ny * ny)
        if norm > 0.0:
            normals[i, 0] = nx / norm
            normals[i, 1] = ny / norm


SURFACE_MEETS_WALL = 0.5  # |n_s . n_w| below this (60-120 degrees): the surface meets the wall


def normals_out_of_walls(nb, is_wall, wall_normals, flags, normals):
    """The outward surface normals of the flagged particles, tangent to the walls
    their surface meets. A free surface meets a free-slip wall at a right angle (its
    mirror image across the wall continues it smoothly), but the kernel's normal of a
    particle there is tilted by the wall layer, which sits dx/2 away where the next
    fluid column would sit dx away. Where a neighbouring wall's normal n_w is within
    60 degrees of perpendicular to the particle's normal, its n_w part is removed; a
    surface along a wall (a thin layer on the bed, a jet up a wall) keeps its normal.
    Returns a new array."""
    out = np.array(normals, dtype=np.float64)
    _normals_out_of_walls(nb.offsets, nb.indices, is_wall, np.ascontiguousarray(wall_normals, dtype=np.float64),
                          flags, out, SURFACE_MEETS_WALL)
    return out
