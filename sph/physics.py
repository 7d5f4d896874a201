"""The momentum terms of docs/method.md section 1, one function per physical term.

Each term is computed only when the scene asks for it: the stepping calls a term
only if its coefficient is non-zero (viscosity, artificial viscosity c_a,
turbulence "sps").
"""
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit, prange

from .operators import standard_laplacian_rows
from .pressure import _row_lengths
from .vectors import lengths


def effective_viscosity(velocity, nu0, c_a, dx):
    """nu_eff,i = nu0 + c_a dx |u_i| (physical plus artificial viscosity, eq. 3)."""
    if c_a == 0.0:
        return np.full(velocity.shape[0], nu0)
    return nu0 + c_a * dx * lengths(velocity)


@njit(cache=True, parallel=True)
def _drop_pairs(offsets, indices, sources, psi):
    n = offsets.shape[0] - 1
    for i in prange(n):
        for k in range(offsets[i], offsets[i + 1]):
            if not sources[indices[k]]:
                psi[k] = 0.0


def viscous_laplacian_coefficients(geom, volumes, sources=None, walls=None):
    """Laplacian coefficients of the viscous term: the scene's operator inside the
    fluid; the standard (Morris) Laplacian at free-surface particles and at wall
    particles, whose supports are one-sided: there the consistent B2 is near
    singular (10^5 at the surface, 10^6-10^8 at a wall with a thin fluid layer, where
    the interior has about 2.6) and turns the velocity's noise into accelerations of
    hundreds of g. The Morris form is bounded by the velocity differences on any
    support. Rows where the operator is undefined (isolated particles) get 0.

    ``sources``: the particles whose velocity the term sees (None: every
    neighbour). Fluid only gives free-slip walls: a wall neighbour neither drags
    nor pushes, so no viscous term acts as a bed friction; every neighbour gives
    no-slip walls (the wall's own velocity enters the sum). ``walls``: (N,) mask of
    the wall particles (None: no wall rows)."""
    psi = geom.ops.psi.copy()
    rows = geom.free_surface | ~geom.ops.valid
    if walls is not None:
        rows = rows | walls
    if rows.any():
        standard_laplacian_rows(geom.nb, geom.dw, volumes, rows, psi)
    if sources is not None:
        _drop_pairs(geom.nb.offsets, geom.nb.indices, np.ascontiguousarray(sources, dtype=np.bool_), psi)
    return psi


@njit(cache=True, parallel=True)
def _pair_viscosity(offsets, indices, psi, nu, nu0, fluid, out):
    n = offsets.shape[0] - 1
    for i in prange(n):
        for k in range(offsets[i], offsets[i + 1]):
            out[k] = psi[k] * (nu[i] if fluid[i] and fluid[indices[k]] else nu0)


def pair_viscosity(geom, psi, nu, nu0, fluid):
    """psi_ij nu_ij with nu_ij = nu_eff,i between fluid particles and nu0 where either
    is a wall particle: the artificial part acts between fluid particles only, so a
    no-slip wall drags with the physical viscosity alone. Used as the coefficients
    of :func:`viscous_acceleration` with nu = 1."""
    out = np.empty_like(psi)
    _pair_viscosity(geom.nb.offsets, geom.nb.indices, psi, np.ascontiguousarray(nu, dtype=np.float64), float(nu0),
                    np.ascontiguousarray(fluid, dtype=np.bool_), out)
    return out


@njit(cache=True, parallel=True)
def _viscous(offsets, indices, psi, u, nu):
    n = u.shape[0]
    out = np.zeros((n, 2))
    for i in prange(n):
        ax = ay = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            ax += psi[k] * (u[j, 0] - u[i, 0])
            ay += psi[k] * (u[j, 1] - u[i, 1])
        out[i, 0] = nu[i] * ax
        out[i, 1] = nu[i] * ay
    return out


def viscous_acceleration(geom, psi, velocity, nu_eff):
    """nu_eff,i sum_j psi_ij (u_j - u_i): the viscous acceleration with the
    coefficients of :func:`viscous_laplacian_coefficients`."""
    return _viscous(geom.nb.offsets, geom.nb.indices, psi, np.ascontiguousarray(velocity),
                    np.ascontiguousarray(nu_eff, dtype=np.float64))


def sps_acceleration(geom, velocity, dx, c_s, c_v):
    """(1/rho) div tau of the SPS model (Lo & Shao 2002):
    tau/rho = 2 nu_t S - (2/3) k I, nu_t = (C_s dx)^2 |S|, k = (nu_t / (C_v dx))^2."""
    ops = geom.ops
    gu = ops.gradient(velocity[:, 0])
    gv = ops.gradient(velocity[:, 1])
    gu[~np.isfinite(gu)] = 0.0
    gv[~np.isfinite(gv)] = 0.0
    sxx, syy, sxy = gu[:, 0], gv[:, 1], 0.5 * (gu[:, 1] + gv[:, 0])
    s_norm = np.sqrt(2.0 * (sxx**2 + syy**2 + 2.0 * sxy**2))
    nu_t = (c_s * dx) ** 2 * s_norm
    k = (nu_t / (c_v * dx)) ** 2
    txx = 2.0 * nu_t * sxx - (2.0 / 3.0) * k
    tyy = 2.0 * nu_t * syy - (2.0 / 3.0) * k
    txy = 2.0 * nu_t * sxy
    d_xx, d_xy, d_yy = ops.gradient(txx), ops.gradient(txy), ops.gradient(tyy)
    out = np.c_[d_xx[:, 0] + d_xy[:, 1], d_xy[:, 0] + d_yy[:, 1]]
    out[~np.isfinite(out)] = 0.0
    return out


# --- the implicit (backward-Euler) viscous step: numerics.viscous_step = "implicit" ---

class ViscousSolveError(RuntimeError):
    """The implicit viscous system could not be solved (singular or non-finite)."""


@njit(cache=True, parallel=True)
def _implicit_viscous_rows(offsets, indices, psi, dt_nu, unknown, known_u, rhs, indptr, cols, vals, b):
    """Row of particle i: u_i - dt nu_i sum_j psi_ij (u_j - u_i) = rhs_i; known u_j
    (the walls') move to the right-hand side. Diagonal first in each row."""
    n = offsets.shape[0] - 1
    for i in prange(n):
        row = unknown[i]
        if row < 0:
            continue
        pos = indptr[row] + 1
        c_i = dt_nu[i]
        diag = 1.0
        bx = rhs[i, 0]
        by = rhs[i, 1]
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            c = c_i * psi[k]
            diag += c
            if unknown[j] >= 0:
                cols[pos] = unknown[j]
                vals[pos] = -c
                pos += 1
            else:
                bx += c * known_u[j, 0]
                by += c * known_u[j, 1]
        cols[indptr[row]] = row
        vals[indptr[row]] = diag
        b[row, 0] = bx
        b[row, 1] = by


def implicit_viscous_system(geom, psi, dt_nu, unknown_mask, known_velocity, rhs):
    """CSR matrix A = I - dt nu_eff L over the particles of ``unknown_mask``, the
    right-hand sides (M, 2) with the known particles' velocities moved over, and
    the particle -> unknown map. L is the viscous Laplacian of
    ``viscous_laplacian_coefficients`` (psi), dt_nu = dt nu_eff,i per particle."""
    nb = geom.nb
    unknown = np.full(len(unknown_mask), -1, dtype=np.int64)
    unknown[unknown_mask] = np.arange(int(unknown_mask.sum()))
    m = int(unknown_mask.sum())
    lengths = _row_lengths(nb.offsets, nb.indices, unknown, unknown, m)  # the PPE's row counter
    indptr = np.zeros(m + 1, dtype=np.int64)
    np.cumsum(lengths, out=indptr[1:])
    cols = np.empty(indptr[-1], dtype=np.int64)
    vals = np.empty(indptr[-1])
    b = np.empty((m, 2))
    _implicit_viscous_rows(nb.offsets, nb.indices, psi, np.ascontiguousarray(dt_nu, dtype=np.float64),
                           unknown, np.ascontiguousarray(known_velocity, dtype=np.float64),
                           np.ascontiguousarray(rhs, dtype=np.float64), indptr, cols, vals, b)
    return sp.csr_matrix((vals, cols, indptr), shape=(m, m)), b, unknown


def implicit_viscous_predictor(geom, psi, dt_nu, fluid, u_explicit, u_known):
    """Backward-Euler viscous predictor: the fluid velocities u* with

        u*_i - dt nu_eff,i L_i(u*) = u_explicit_i     (fluid i)

    where u_explicit = u^n + dt (g + the explicit terms) and the other particles
    (walls, dry walls) keep their known velocity ``u_known`` (Dirichlet: those
    neighbours move to the right-hand side). Both components share one sparse LU
    factorisation. Returns the (N, 2) field: u* at fluid particles, u_known elsewhere."""
    A, b, unknown = implicit_viscous_system(geom, psi, dt_nu, fluid, u_known, u_explicit)
    out = np.array(u_known, dtype=np.float64)
    if A.shape[0]:
        try:
            lu = spla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A")
        except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
            raise ViscousSolveError(f"implicit viscous step: {exc} ({A.shape[0]} unknowns)") from None
        x = lu.solve(b)
        if not np.all(np.isfinite(x)):
            raise ViscousSolveError(f"implicit viscous step: non-finite velocity ({A.shape[0]} unknowns)")
        out[unknown >= 0] = x
    return out
