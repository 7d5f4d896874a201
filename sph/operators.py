"""SPH derivative operators (docs/method.md section 3): consistent and standard.

Every operator is a sum over the pairs of a particle's row with per-pair
coefficients, so that the operator and the pressure matrix built from it are
one and the same thing:

    G_i(f) = sum_j g_ij (f_j - f_i)            gradient, (N, 2)
    D_i(u) = sum_j g_ij . (u_j - u_i)          divergence, trace of G(u)
    L_i(f) = sum_j psi_ij (f_j - f_i)          Laplacian

Consistent scheme, pair weight phi_ij (``weight="paper"``: W_ij / r_ij;
``weight="fm11"``: dW/dr(r_ij)):

    B1_i   = -[ sum_j V_j phi_ij r_ij e_ij (x) e_ij ]^-1
    g_ij   = V_j phi_ij B1_i . e_ij
    B2_i   solves B2_i : M_i = I over symmetric pairs, with
             M_abcd = sum_j V_j phi_ij [ r_ij e_a e_b e_c e_d + e_a e_b e_k B1_kl T_lcd ]
             T_lcd  = sum_j V_j phi_ij r_ij^2 e_l e_c e_d
    s_ij   = 2 V_j phi_ij (e_ij . B2_i . e_ij),   a_i = sum_j s_ij e_ij
    psi_ij = s_ij / r_ij + V_j phi_ij (a_i . B1_i . e_ij)

G is exact for linear fields and L for quadratic ones. Where B1 or B2 is
singular (too few or collinear neighbours) the particle is not ``valid`` and
every operator returns NaN there.

Standard scheme (the inconsistent baseline): g_ij = V_j grad_i W_ij and the
Brookshaw/Morris Laplacian psi_ij = -2 V_j W'(r_ij) / r_ij.

Pairs at zero distance have no direction and carry no weight.
"""
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .kernel import _kernel_arrays, kernel_code
from .neighbours import Neighbours, find_neighbours

SCHEMES = ("consistent", "standard")
WEIGHTS = ("paper", "fm11")

# relative determinants below these make B1 / B2 singular (a particle whose
# neighbours are collinear reaches ~1e-16; an isotropic one 1)
B1_TOLERANCE = 1e-8
B2_TOLERANCE = 1e-8
# the quadratic-exact gradient needs a well-spread support: Jacobi-scaled 5x5
# moment determinant (1 for an orthogonal design) above this, else the rows keep G
QUADRATIC_FIT_TOLERANCE = 1e-6
QUADRATIC_FIT_NEIGHBOURS = 8  # and at least this many neighbours (5 unknowns)


def _check_choice(name, value, allowed):
    if value not in allowed:
        raise ValueError(
            f"{name}: {value!r} is not one of {', '.join(map(repr, allowed))}"
        )


@dataclass(frozen=True)
class Operators:
    """Per-pair operator coefficients on a neighbour list.

    ``valid`` is False where the operators are undefined (NaN results);
    ``B1`` and ``B2`` are (N, 2, 2) for the consistent scheme, None otherwise.
    """

    nb: Neighbours
    g: np.ndarray  # (M, 2)
    psi: np.ndarray  # (M,)
    valid: np.ndarray  # (N,) bool: every operator defined (B1 and B2 regular)
    valid_gradient: np.ndarray  # (N,) bool: G and D defined (B1 regular)
    B1: np.ndarray | None = None
    B2: np.ndarray | None = None

    def gradient(self, f):
        """G_i(f), (N, 2), of a scalar field f (N,)."""
        f = np.ascontiguousarray(f, dtype=np.float64)
        out = _apply_gradient(self.nb.offsets, self.nb.indices, self.g, f)
        out[~self.valid_gradient] = np.nan
        return out

    def divergence(self, u):
        """D_i(u), (N,), of a vector field u (N, 2)."""
        u = np.ascontiguousarray(u, dtype=np.float64)
        out = _apply_divergence(self.nb.offsets, self.nb.indices, self.g, u)
        out[~self.valid_gradient] = np.nan
        return out

    def laplacian(self, f):
        """L_i(f) of a scalar (N,) or, component-wise, a vector (N, k) field."""
        f = np.asarray(f, dtype=np.float64)
        f2 = np.ascontiguousarray(f.reshape(f.shape[0], -1))
        out = _apply_laplacian(self.nb.offsets, self.nb.indices, self.psi, f2)
        out[~self.valid] = np.nan
        return out.reshape(f.shape)


def pair_weights(nb, kernel="quadratic", weight="paper", kernel_values=None):
    """(W_ij, dW/dr_ij, phi_ij) for every pair of ``nb``; kernel_values: (W, dW/dr)
    of the pairs if already computed."""
    _check_choice("weight", weight, WEIGHTS)
    w, dw = _kernel_arrays(nb.r, nb.h, kernel_code(kernel)) if kernel_values is None else kernel_values
    if weight == "fm11":
        return w, dw, dw
    return w, dw, _paper_weight(w, nb.r)


@njit(cache=True, inline="always")
def _phi(kw, r, k, per_r):
    """phi_ij of pair k (the one definition): W_ij / r_ij (0 at r = 0) from kw = W with
    per_r (the paper's weight), else kw = dW/dr itself (fm11)."""
    if not per_r:
        return kw[k]
    return kw[k] / r[k] if r[k] > 0.0 else 0.0


@njit(cache=True, parallel=True)
def _paper_weight(w, r):
    """phi_ij = W_ij / r_ij (0 at r = 0) of every pair (_phi)."""
    phi = np.empty_like(w)
    for k in prange(w.shape[0]):
        phi[k] = _phi(w, r, k, True)
    return phi


def build_operators(nb, volumes, scheme="consistent", weight="paper", kernel="quadratic", kernel_values=None):
    """Operator coefficients for neighbour lists ``nb`` and particle volumes
    (kernel_values: see :func:`pair_weights`)."""
    _check_choice("scheme", scheme, SCHEMES)
    volumes = np.ascontiguousarray(volumes, dtype=np.float64)
    _check_choice("weight", weight, WEIGHTS)
    w, dw = _kernel_arrays(nb.r, nb.h, kernel_code(kernel)) if kernel_values is None else kernel_values
    m, n = nb.n_pairs, nb.n
    g = np.empty((m, 2))
    psi = np.empty(m)
    if scheme == "standard":
        _standard_gradient(nb.indices, nb.e, volumes, dw, g)
        everywhere = np.ones(n, dtype=np.bool_)
        standard_laplacian_rows(nb, dw, volumes, everywhere, psi)
        return Operators(nb, g, psi, everywhere, everywhere)
    B1 = np.empty((n, 2, 2))
    B2 = np.empty((n, 2, 2))
    valid = np.empty(n, dtype=np.bool_)
    valid_gradient = np.empty(n, dtype=np.bool_)
    # phi_ij from W_ij or dW/dr in the sweeps themselves (_phi): one array fewer to write and read
    _consistent_coefficients(
        nb.offsets, nb.indices, nb.r, nb.e, volumes, w if weight == "paper" else dw, weight == "paper",
        B1_TOLERANCE, B2_TOLERANCE, B1, B2, g, psi, valid, valid_gradient,
    )
    return Operators(nb, g, psi, valid, valid_gradient, B1, B2)


@njit(cache=True, parallel=True)
def _standard_gradient(indices, e, volumes, dw, g):
    for k in prange(indices.shape[0]):
        vw = volumes[indices[k]] * dw[k]
        g[k, 0] = vw * e[k, 0]
        g[k, 1] = vw * e[k, 1]


@njit(cache=True, parallel=True)
def _standard_laplacian_rows(offsets, r, dw, volumes, indices, rows, psi):
    n = offsets.shape[0] - 1
    for i in prange(n):
        if rows[i]:
            for k in range(offsets[i], offsets[i + 1]):
                psi[k] = -2.0 * volumes[indices[k]] * dw[k] / r[k] if r[k] > 0.0 else 0.0


def standard_laplacian_rows(nb, dw, volumes, rows, psi):
    """Put the standard (Morris) Laplacian's coefficients -2 V_j W'(r_ij) / r_ij into
    ``psi`` on ``rows``, in place: non-negative on any support, so the row's diagonal
    -sum_j psi_ij is negative wherever the particle has a neighbour."""
    _standard_laplacian_rows(nb.offsets, nb.r, dw, np.ascontiguousarray(volumes, dtype=np.float64), nb.indices,
                             np.ascontiguousarray(rows, dtype=np.bool_), psi)


@njit(cache=True, parallel=True)
def _row_sums(offsets, values, out):
    for i in prange(offsets.shape[0] - 1):
        s = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            s += values[k]
        out[i] = s


def row_sums(nb, values):
    """sum_j values_ij per particle, (N,), of a per-pair array."""
    out = np.zeros(nb.n)
    _row_sums(nb.offsets, np.ascontiguousarray(values, dtype=np.float64), out)
    return out


@njit(cache=True, inline="always")
def _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22):
    return (a00 * (a11 * a22 - a12 * a21)
            - a01 * (a10 * a22 - a12 * a20)
            + a02 * (a10 * a21 - a11 * a20))


@njit(cache=True, parallel=True)
def _consistent_coefficients(offsets, indices, r, e, volumes, kw, per_r, tol1, tol2,
                             B1, B2, g, psi, valid, valid_gradient):
    # One sweep of a row's pairs gathers every sum; a second writes g and psi. With
    # w = V_j phi_ij, q = (ex ex, ex ey, ey ey) and c = (ex^3, ex^2 ey, ex ey^2, ey^3):
    #   A = sum w r e e (a: xx, xy, yy),  T[l, cd] = sum w r^2 e_l q_cd (t: c),
    #   S[ab, m] = sum w q_ab e_m (s: c),  R[ab, cd] = sum w r q_ab q_cd (u: quartics),
    # and M[ab, cd] = R[ab, cd] + sum_l (B1 S[ab, :])_l T[l, cd], a = 2 sum w (e.B2.e) e
    # = 2 B2 : S: M and a without the sweeps over the pairs that need B1 and B2 first.
    # Scalars only inside the particle loop: a small array allocated per particle in a
    # parallel loop costs as much as the arithmetic. A pair at zero distance has e = 0
    # and adds nothing.
    n = offsets.shape[0] - 1
    for i in prange(n):
        lo, hi = offsets[i], offsets[i + 1]
        a0 = a1 = a2 = 0.0
        t0 = t1 = t2 = t3 = 0.0
        s0 = s1 = s2 = s3 = 0.0
        u0 = u1 = u2 = u3 = u4 = 0.0
        for k in range(lo, hi):
            w = volumes[indices[k]] * _phi(kw, r, k, per_r)
            g[k, 0] = w  # kept for the second sweep (in the cache: a row's pairs are few)
            ex, ey = e[k, 0], e[k, 1]
            wr = w * r[k]
            wrr = wr * r[k]
            xx, xy, yy = ex * ex, ex * ey, ey * ey
            c0, c1, c2, c3 = xx * ex, xx * ey, xy * ey, yy * ey
            a0 += wr * xx
            a1 += wr * xy
            a2 += wr * yy
            t0 += wrr * c0
            t1 += wrr * c1
            t2 += wrr * c2
            t3 += wrr * c3
            s0 += w * c0
            s1 += w * c1
            s2 += w * c2
            s3 += w * c3
            u0 += wr * xx * xx
            u1 += wr * xx * xy
            u2 += wr * xx * yy
            u3 += wr * xy * yy
            u4 += wr * yy * yy
        det_a = a0 * a2 - a1 * a1
        half_trace = 0.5 * (a0 + a2)
        ok = abs(det_a) > tol1 * half_trace * half_trace and half_trace != 0.0
        b00 = b01 = b11 = np.nan
        valid_gradient[i] = ok
        m00 = m01 = m02 = m10 = m11 = m12 = m20 = m21 = m22 = 0.0
        if ok:
            b00, b01, b11 = -a2 / det_a, a1 / det_a, -a0 / det_a
            # T[x, :] = (t0, t1, t2), T[y, :] = (t1, t2, t3); S[xx, :] = (s0, s1),
            # S[xy, :] = (s1, s2), S[yy, :] = (s2, s3); P[ab, l] = (B1 S[ab, :])_l
            p00, p01 = b00 * s0 + b01 * s1, b01 * s0 + b11 * s1
            p10, p11 = b00 * s1 + b01 * s2, b01 * s1 + b11 * s2
            p20, p21 = b00 * s2 + b01 * s3, b01 * s2 + b11 * s3
            m00 = u0 + p00 * t0 + p01 * t1
            m01 = u1 + p00 * t1 + p01 * t2
            m02 = u2 + p00 * t2 + p01 * t3
            m10 = u1 + p10 * t0 + p11 * t1
            m11 = u2 + p10 * t1 + p11 * t2
            m12 = u3 + p10 * t2 + p11 * t3
            m20 = u2 + p20 * t0 + p21 * t1
            m21 = u3 + p20 * t1 + p21 * t2
            m22 = u4 + p20 * t2 + p21 * t3
        # B2_xx M[xx,cd] + 2 B2_xy M[xy,cd] + B2_yy M[yy,cd] = delta_cd, cd = xx, xy, yy:
        # the 3 x 3 system C b2 = (1, 0, 1), row cd = (M[xx,cd], 2 M[xy,cd], M[yy,cd])
        det_c = _det3(m00, 2.0 * m10, m20, m01, 2.0 * m11, m21, m02, 2.0 * m12, m22)
        scale = np.sqrt((m00**2 + 4.0 * m10**2 + m20**2 + m01**2 + 4.0 * m11**2 + m21**2
                         + m02**2 + 4.0 * m12**2 + m22**2) / 3.0)
        ok = ok and abs(det_c) > tol2 * scale**3
        c00 = c01 = c11 = np.nan
        if ok:  # Cramer's rule
            c00 = _det3(1.0, 2.0 * m10, m20, 0.0, 2.0 * m11, m21, 1.0, 2.0 * m12, m22) / det_c
            c01 = _det3(m00, 1.0, m20, m01, 0.0, m21, m02, 1.0, m22) / det_c
            c11 = _det3(m00, 2.0 * m10, 1.0, m01, 2.0 * m11, 0.0, m02, 2.0 * m12, 1.0) / det_c
        valid[i] = ok
        B1[i, 0, 0], B1[i, 0, 1], B1[i, 1, 0], B1[i, 1, 1] = b00, b01, b01, b11
        B2[i, 0, 0], B2[i, 0, 1], B2[i, 1, 0], B2[i, 1, 1] = c00, c01, c01, c11
        # g = V phi B1 e;  s = 2 V phi e.B2.e;  a = sum s e;  psi = s/r + V phi a.B1.e
        ax = 2.0 * (c00 * s0 + 2.0 * c01 * s1 + c11 * s2)
        ay = 2.0 * (c00 * s1 + 2.0 * c01 * s2 + c11 * s3)
        for k in range(lo, hi):
            if r[k] == 0.0:
                g[k, 0] = g[k, 1] = psi[k] = 0.0
                continue
            w = g[k, 0]  # V_j phi_ij, from the first sweep
            ex, ey = e[k, 0], e[k, 1]
            v0 = b00 * ex + b01 * ey
            v1 = b01 * ex + b11 * ey
            g[k, 0] = w * v0
            g[k, 1] = w * v1
            s = 2.0 * w * (c00 * ex * ex + 2.0 * c01 * ex * ey + c11 * ey * ey)
            psi[k] = s / r[k] + w * (ax * v0 + ay * v1)  # NaN where B2 is singular


@njit(cache=True, parallel=True)
def _apply_gradient(offsets, indices, g, f):
    n = offsets.shape[0] - 1
    out = np.zeros((n, 2))
    for i in prange(n):
        gx = gy = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            df = f[indices[k]] - f[i]
            gx += g[k, 0] * df
            gy += g[k, 1] * df
        out[i, 0] = gx
        out[i, 1] = gy
    return out


@njit(cache=True, parallel=True)
def _apply_divergence(offsets, indices, g, u):
    n = offsets.shape[0] - 1
    out = np.zeros(n)
    for i in prange(n):
        d = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            d += g[k, 0] * (u[j, 0] - u[i, 0]) + g[k, 1] * (u[j, 1] - u[i, 1])
        out[i] = d
    return out


@njit(cache=True, parallel=True)
def _apply_laplacian(offsets, indices, psi, f):
    n, c = f.shape
    out = np.zeros((n, c))
    for i in prange(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            for a in range(c):
                out[i, a] += psi[k] * (f[j, a] - f[i, a])
    return out


# --- the public, self-contained interface ------------------------------------

def _prepare(positions, volumes, h, scheme, weight, kernel):
    _check_choice("scheme", scheme, SCHEMES)
    _check_choice("weight", weight, WEIGHTS)
    kernel_code(kernel)
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 2:
        raise ValueError(f"positions: expected shape (N, 2), got {pos.shape}")
    vol = np.asarray(volumes, dtype=np.float64)
    if vol.shape != (pos.shape[0],):
        raise ValueError(f"volumes: expected shape ({pos.shape[0]},), got {vol.shape}")
    if not np.all(np.isfinite(vol) & (vol > 0)):
        raise ValueError("volumes: must be positive and finite")
    if not (isinstance(h, (int, float, np.floating, np.integer)) and np.isfinite(h) and h > 0):
        raise ValueError(f"h: must be a positive number, got {h!r}")
    return build_operators(find_neighbours(pos, float(h)), vol, scheme, weight, kernel)


def _field(name, values, shape):
    a = np.asarray(values, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
    return a


def gradient(positions, volumes, h, values, scheme="consistent", weight="paper",
             kernel="quadratic"):
    """Gradient (N, 2) of a scalar field at every particle (NaN where undefined)."""
    ops = _prepare(positions, volumes, h, scheme, weight, kernel)
    return ops.gradient(_field("values", values, (ops.nb.n,)))


def divergence(positions, volumes, h, vectors, scheme="consistent", weight="paper",
               kernel="quadratic"):
    """Divergence (N,) of a vector field (N, 2) at every particle."""
    ops = _prepare(positions, volumes, h, scheme, weight, kernel)
    return ops.divergence(_field("vectors", vectors, (ops.nb.n, 2)))


def laplacian(positions, volumes, h, values, scheme="consistent", weight="paper",
              kernel="quadratic"):
    """Laplacian (N,) of a scalar field at every particle."""
    ops = _prepare(positions, volumes, h, scheme, weight, kernel)
    return ops.laplacian(_field("values", values, (ops.nb.n,)))


@njit(cache=True, parallel=True)
def _quadratic_gradient(offsets, indices, r, e, volumes, w, rows, g, valid):
    n = offsets.shape[0] - 1
    for i in prange(n):
        lo, hi = offsets[i], offsets[i + 1]
        if not rows[i]:
            continue
        m = np.zeros((5, 5))
        p = np.empty(5)
        for k in range(lo, hi):
            dx, dy = -r[k] * e[k, 0], -r[k] * e[k, 1]  # r_j - r_i
            p[0], p[1], p[2], p[3], p[4] = dx, dy, 0.5 * dx * dx, dx * dy, 0.5 * dy * dy
            wk = volumes[indices[k]] * w[k]
            for a in range(5):
                for b in range(5):
                    m[a, b] += wk * p[a] * p[b]
        scale = 0.0
        for a in range(5):
            scale = max(scale, m[a, a])
        ok = hi - lo >= QUADRATIC_FIT_NEIGHBOURS and scale > 0.0
        if ok:
            d = np.empty(5)  # Jacobi-scale so the determinant test is dimensionless
            for a in range(5):
                d[a] = 1.0 / np.sqrt(m[a, a]) if m[a, a] > 0.0 else 0.0
            ms = np.empty((5, 5))
            for a in range(5):
                for b in range(5):
                    ms[a, b] = d[a] * m[a, b] * d[b]
            ok = abs(np.linalg.det(ms)) > QUADRATIC_FIT_TOLERANCE
        if not ok:
            valid[i] = False
            for k in range(lo, hi):
                g[k, 0] = g[k, 1] = np.nan
            continue
        minv = np.linalg.inv(ms)
        for k in range(lo, hi):
            dx, dy = -r[k] * e[k, 0], -r[k] * e[k, 1]
            p[0], p[1], p[2], p[3], p[4] = dx, dy, 0.5 * dx * dx, dx * dy, 0.5 * dy * dy
            wk = volumes[indices[k]] * w[k]
            gx = gy = 0.0
            for b in range(5):
                gx += d[0] * minv[0, b] * d[b] * p[b]
                gy += d[1] * minv[1, b] * d[b] * p[b]
            g[k, 0] = wk * gx
            g[k, 1] = wk * gy


def quadratic_gradient(nb, volumes, w, rows, base=None):
    """Gradient coefficients exact for quadratic fields on the given rows.

    The weighted least-squares fit of f_j - f_i = d.grad f + (1/2) d d : H over
    a particle's neighbours (weights V_j W_ij, d = r_j - r_i) gives
    G_i(f) = sum_j g_ij (f_j - f_i) exact to second order even in a truncated,
    one-sided support: a wall gradient that a Neumann row needs for a
    second-order pressure (the linear-exact G leaves an O(dx) error in n.grad p).
    Rows outside ``rows`` keep the coefficients of ``base`` (an (M, 2) array).
    Returns (g, valid); g is NaN on rows where the fit is singular.
    """
    g = np.zeros((nb.n_pairs, 2)) if base is None else np.array(base, dtype=np.float64)
    valid = np.ones(nb.n, dtype=np.bool_)
    _quadratic_gradient(nb.offsets, nb.indices, nb.r, nb.e, np.ascontiguousarray(volumes, dtype=np.float64),
                        np.ascontiguousarray(w), np.ascontiguousarray(rows, dtype=np.bool_), g, valid)
    return g, valid


@njit(cache=True, parallel=True)
def _fluid_side_gradient(offsets, indices, r, e, volumes, kw, per_r, column, rows, base, share, g):
    """g = (1 - share) base + share Gf, Gf_ij = V_j phi_ij B1f_i . e_ij over the pairs
    whose column j has column[j], 0 on the others, with B1f_i = -[sum over those pairs of
    V_j phi_ij r_ij e e]^-1, on the ``rows`` that have a pair outside ``column``; every
    other row, and a row whose B1f is singular, has Gf = base (the same sums in the same
    order as the consistent G)."""
    n = offsets.shape[0] - 1
    keep = 1.0 - share
    for i in prange(n):
        lo, hi = offsets[i], offsets[i + 1]
        for k in range(lo, hi):
            g[k, 0] = keep * base[k, 0] + share * base[k, 0]
            g[k, 1] = keep * base[k, 1] + share * base[k, 1]
        if not rows[i]:
            continue
        other = False
        for k in range(lo, hi):
            if not column[indices[k]]:
                other = True
        if not other:
            continue
        a0 = a1 = a2 = 0.0
        for k in range(lo, hi):
            if column[indices[k]]:
                w = volumes[indices[k]] * _phi(kw, r, k, per_r)
                ex, ey = e[k, 0], e[k, 1]
                wr = w * r[k]
                a0 += wr * (ex * ex)
                a1 += wr * (ex * ey)
                a2 += wr * (ey * ey)
        det_a = a0 * a2 - a1 * a1
        half_trace = 0.5 * (a0 + a2)
        if not (half_trace != 0.0 and abs(det_a) > B1_TOLERANCE * half_trace * half_trace):
            continue
        b00, b01, b11 = -a2 / det_a, a1 / det_a, -a0 / det_a
        for k in range(lo, hi):
            gx = gy = 0.0
            if column[indices[k]]:
                w = volumes[indices[k]] * _phi(kw, r, k, per_r)
                gx = w * (b00 * e[k, 0] + b01 * e[k, 1])
                gy = w * (b01 * e[k, 0] + b11 * e[k, 1])
            g[k, 0] = keep * base[k, 0] + share * gx
            g[k, 1] = keep * base[k, 1] + share * gy


def fluid_side_gradient(nb, volumes, w, dw, weight, column, rows, base, share=1.0):
    """Gradient coefficients of ``rows`` from the pairs whose neighbour is in ``column``
    only, exact for linear fields on that one-sided support (_fluid_side_gradient); a
    row with no other pair keeps ``base``. With ``share`` < 1: (1 - share) base + share
    times that gradient, in one pass over the pairs."""
    g = np.empty_like(base)
    _fluid_side_gradient(nb.offsets, nb.indices, nb.r, nb.e, np.ascontiguousarray(volumes, dtype=np.float64),
                         w if weight == "paper" else dw, weight == "paper",
                         np.ascontiguousarray(column, dtype=np.bool_), np.ascontiguousarray(rows, dtype=np.bool_),
                         base, float(share), g)
    return g
