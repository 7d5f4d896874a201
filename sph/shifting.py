"""Particle shifting with Taylor corrections (docs/method.md section 7, paper eqs. 28-32).

    rbar_i = (1/N_i) sum_j r_ij,   R_i = sum_j (rbar_i / r_ij)^3 e_ij
    dr_i   = beta dt |u_i| R_i
    u_i   += dr_i . G_i(u),   p_i += dr_i . G_i(p)

At free-surface particles the surface-normal part of dr_i is removed: the shift
is tangential there, but for the terms of neighbours closer than dx/2, which keep
their direction (where two free surfaces meet, a jet landing on the water under it,
p = 0 on both sides and nothing else pushes the pair apart). A shift never takes a
particle closer to a wall than the wall margin (or than it already is).

The Taylor-corrected value is held within the range of the particle's own and
its neighbours' values (a min-max limiter): the correction interpolates the field
to a point at most 0.2 dx away, inside the support, so it cannot make a new
extremum. Without the bound a particle whose value is already an outlier is
amplified: G_i(f) = sum_j g_ij f_j - f_i sum_j g_ij, and at a lopsided support
(a free-surface particle of a thin surge tongue) the shift points away from the
neighbours while sum_j g_ij points towards them, so f_i gains the factor
1 - dr_i . sum_j g_ij > 1 every step (measured 1.2-1.25 at the tip of the coarse
Zhou surge at c_a = 0.05: 5 to 41 m/s in 16 steps, the particle held in place by
a shift as long as its own advection). With dt = C dx / U_max the factor does not
shrink as the particle speeds up.
"""
import numpy as np
from numba import njit, prange

from .kernel import kernel_code, kernel_value
from .surface import kernel_moments, self_weight
from .vectors import lengths

MAX_SHIFT = 0.2  # |dr_i| at most this fraction of dx
CLOSE_PAIR = 0.5  # neighbours closer than this fraction of dx push apart at the free surface too


@njit(cache=True, parallel=True)
def _shift_directions(offsets, r, e, movable, close):
    """R_i, and the part of it from the neighbours closer than ``close``."""
    n = offsets.shape[0] - 1
    out = np.zeros((n, 2))
    near = np.zeros((n, 2))
    for i in prange(n):
        lo, hi = offsets[i], offsets[i + 1]
        if not movable[i] or hi == lo:
            continue
        rbar = 0.0
        for k in range(lo, hi):
            rbar += r[k]
        rbar /= hi - lo
        sx = sy = 0.0
        cx = cy = 0.0
        for k in range(lo, hi):
            if r[k] > 0.0:
                q = rbar / r[k]
                w = q * q * q
                sx += w * e[k, 0]
                sy += w * e[k, 1]
                if r[k] < close:
                    cx += w * e[k, 0]
                    cy += w * e[k, 1]
        out[i, 0] = sx
        out[i, 1] = sy
        near[i, 0] = cx
        near[i, 1] = cy
    return out, near


def shift_vectors(geom, velocity, fluid, dt, beta, dx):
    """dr_i for every particle: zero for walls; at free-surface particles tangential,
    but for the part from neighbours closer than CLOSE_PAIR dx, which pushes a pair
    apart along any direction (two free surfaces that meet, where p = 0 on both
    sides and no pressure separates them)."""
    R, near = _shift_directions(geom.nb.offsets, geom.nb.r, geom.nb.e, fluid, CLOSE_PAIR * dx)
    scale = beta * dt * lengths(velocity)[:, None]
    fs = geom.free_surface
    far = R[fs] - near[fs]
    n = geom.surface_normal[fs]
    R[fs] = far - np.einsum("ij,ij->i", far, n)[:, None] * n + near[fs]
    return cap_shift(scale * R, dx)


def cap_shift(dr, dx):
    """dr with every |dr_i| cut to MAX_SHIFT dx (a copy where needed)."""
    size = lengths(dr)
    too_big = size > MAX_SHIFT * dx
    if too_big.any():
        dr = dr.copy()
        dr[too_big] *= (MAX_SHIFT * dx / size[too_big])[:, None]
    return dr


def limit_to_walls(old, new, domain, margin):
    """Positions ``new``, held at least ``margin`` from each wall of ``domain``
    (sph.domain), or no closer than ``old`` was."""
    return domain.hold(old, new, margin)


@njit(cache=True, parallel=True)
def _taylor_sweep(offsets, indices, g, valid_gradient, f, dr, bounded, out):
    """out[i, c] = f[i, c] + dr_i . G_i(f[:, c]), G_i = sum_j g_ij (f_j - f_i) taken
    as 0 where it is undefined or not finite (per component); with ``bounded``
    clipped to [min, max] of f[:, c] over particle i and its neighbours. One sweep of
    the pairs for every component (the row stays in cache between them)."""
    n, m = f.shape
    for i in prange(n):
        for c in range(m):
            fi = f[i, c]
            gx = gy = 0.0
            lo = hi = fi
            for k in range(offsets[i], offsets[i + 1]):
                v = f[indices[k], c]
                df = v - fi
                gx += g[k, 0] * df
                gy += g[k, 1] * df
                lo = min(lo, v)
                hi = max(hi, v)
            if not valid_gradient[i] or not np.isfinite(gx):
                gx = 0.0
            if not valid_gradient[i] or not np.isfinite(gy):
                gy = 0.0
            corrected = fi + (dr[i, 0] * gx + dr[i, 1] * gy)
            out[i, c] = min(max(corrected, lo), hi) if bounded else corrected


@njit(cache=True, parallel=True)
def _free_slip_values(offsets, indices, w, fluid, normals, wall_velocity, velocity, out):
    n = offsets.shape[0] - 1
    for i in prange(n):
        if fluid[i]:
            continue
        ux = uy = s = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if fluid[j]:
                ux += w[k] * velocity[j, 0]
                uy += w[k] * velocity[j, 1]
                s += w[k]
        if s > 0.0:
            nx, ny = normals[i, 0], normals[i, 1]
            ux, uy = ux / s, uy / s
            # the fluid's tangential velocity, the wall's own normal velocity
            un = (wall_velocity[i, 0] - ux) * nx + (wall_velocity[i, 1] - uy) * ny
            out[i, 0] = ux + un * nx
            out[i, 1] = uy + un * ny


def free_slip_wall_velocity(geom, velocity, fluid, normals, wall_velocity):
    """The velocity field with every wall particle's value replaced by what a
    frictionless wall carries: the kernel-weighted mean of its fluid neighbours'
    velocity with the normal component set to the wall's own (walls without fluid
    neighbours keep theirs). A gradient of this field sees no shear at a free-slip
    wall: with the wall's velocity itself, G_i(u) next to a frictionless bed holds a
    spurious du/dn of order |u| / dx."""
    out = np.array(velocity, dtype=np.float64)
    _free_slip_values(geom.nb.offsets, geom.nb.indices, geom.w, np.ascontiguousarray(fluid, dtype=np.bool_),
                      np.ascontiguousarray(normals, dtype=np.float64),
                      np.ascontiguousarray(wall_velocity, dtype=np.float64), np.ascontiguousarray(velocity), out)
    return out


def taylor_correct(geom, field, dr, bounded=True):
    """field_i + dr_i . G_i(field) for a scalar (N,) or, component-wise, a vector
    (N, k) field (within the neighbour range when ``bounded``)."""
    f = np.ascontiguousarray(field, dtype=np.float64)
    f2 = f.reshape(f.shape[0], -1)
    out = np.empty_like(f2)
    _taylor_sweep(geom.nb.offsets, geom.nb.indices, geom.ops.g, geom.ops.valid_gradient, f2,
                  np.ascontiguousarray(dr, dtype=np.float64), bool(bounded), out)
    return out.reshape(f.shape)
