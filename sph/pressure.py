"""The pressure Poisson equation (docs/method.md section 4): CSR assembly and solve.

Unknowns are the interior fluid particles and the wet wall particles; free-surface
particles carry a known (Dirichlet) pressure, 0 in a flow, and dry wall particles
are outside the fluid. Rows, in terms of the operator coefficients of
:mod:`sph.operators`:

    interior fluid i:    L_i(p) = sum_j psi_ij (p_j - p_i) = (rho/dt) D_i(u*)
    wall i:              n_i . G_i(p) = sum_j (n_i . g_ij)(p_j - p_i) = (rho/dt) n_i . (u*_i - u_wall,i)
    contact-line wall i: p_i - sum_f c_if p_f = rho sum_f c_if g . (r_i - r_f),  c_if = W_if / sum_f W_if

The wall right-hand side is the wall-normal momentum balance: with the wall's
predictor u*_i = dt (g + viscous terms) it is rho g . n_i plus the viscous part,
and it makes the wall-normal part of the corrected velocity vanish. A wall
particle at a contact line (the bed under a surge tip, a side wall at the water
line) has too few fluid neighbours for a well-conditioned gradient row; it takes
the kernel average of its fluid neighbours' pressure plus the hydrostatic
difference (sums over fluid neighbours f), which is exact in still water.
Each row is divided by its diagonal before the solve.
"""
import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import get_num_threads, njit, prange

from .particles import FLUID
from .scene import PRECONDITIONERS  # (one list: the scene module imports no SciPy)


class PressureSolveError(RuntimeError):
    """The pressure system could not be solved to the requested tolerance."""


@dataclass
class SolveInfo:
    iterations: int
    residual: float  # ||b - A x|| / ||b|| of the row-scaled system
    seconds_assembly: float
    seconds_setup: float
    seconds_solve: float
    unknowns: int
    preconditioner: str


@njit(cache=True, parallel=True)
def _row_lengths(offsets, indices, unknown, row_of, n_rows):
    n = offsets.shape[0] - 1
    lengths = np.zeros(n_rows, dtype=np.int64)
    for i in prange(n):  # (row_of: distinct rows, so no two particles write one entry)
        if row_of[i] < 0:
            continue
        c = 1
        if unknown[i] >= 0:  # a known particle's row (full systems) is the identity
            for k in range(offsets[i], offsets[i + 1]):
                if unknown[indices[k]] >= 0:
                    c += 1
        lengths[row_of[i]] = c
    return lengths


LAPLACE_ROW, NEUMANN_ROW, SURFACE_ROW, CONTACT_ROW = 0, 1, 2, 3


@njit(cache=True, parallel=True)
def _fill_rows(offsets, indices, psi, g, w, is_fluid, row_vector, row_type, unknown, row_of, known_p, rhs,
               indptr, cols, vals, b, diagonals):
    n = offsets.shape[0] - 1
    for i in prange(n):
        row = row_of[i]
        if row < 0:
            continue
        if unknown[i] < 0:  # known particle in a full system: p_i = known_p,i
            cols[indptr[row]] = row
            vals[indptr[row]] = 1.0
            b[row] = known_p[i]
            continue
        pos = indptr[row] + 1
        diag = 1.0 if row_type[i] == SURFACE_ROW else 0.0
        bi = rhs[i]
        w_sum = 0.0
        if row_type[i] == CONTACT_ROW:
            diag = 1.0
            for k in range(offsets[i], offsets[i + 1]):
                if is_fluid[indices[k]]:
                    w_sum += w[k]
        for k in range(offsets[i], offsets[i + 1]):
            if row_type[i] == LAPLACE_ROW:
                c = psi[k]
            elif row_type[i] == CONTACT_ROW:
                c = -w[k] / w_sum if is_fluid[indices[k]] and w_sum > 0.0 else 0.0
            else:
                c = row_vector[i, 0] * g[k, 0] + row_vector[i, 1] * g[k, 1]
            if row_type[i] != CONTACT_ROW:
                diag -= c
            j = indices[k]
            if unknown[j] >= 0:
                cols[pos] = unknown[j]
                vals[pos] = c
                pos += 1
            else:
                bi -= c * known_p[j]
        diagonals[row] = diag
        scale = 1.0 / diag if diag != 0.0 else 1.0
        cols[indptr[row]] = row
        vals[indptr[row]] = 1.0
        for s in range(indptr[row] + 1, indptr[row + 1]):
            vals[s] *= scale
        b[row] = bi * scale


def assemble(geom, kind, normals, rhs, known_p=None, surface_distance=None, full=False):
    """Row-scaled CSR matrix, right-hand side and the particle -> unknown map.

    rhs: (N,) right-hand side of each particle's row (fluid and wall alike);
    known_p: (N,) pressure of the particles that are not unknowns (default 0).
    surface_distance: None for p = 0 (or known_p) at free-surface particles, or
    delta > 0 for the extrapolated condition p_i + delta n_s . G_i(p) = 0, which
    puts p = 0 at distance delta outside the particle along its outward normal
    n_s (the outermost particles of a lattice lie dx/2 inside the surface).
    full: one row per particle, in particle order, a known particle's row being
    p_i = known_p,i (the unknowns are then numbered like the particles): the size
    of the system does not change when the classification does, so a
    preconditioner built at one time step serves the next ones.
    """
    n = kind.shape[0]
    row_type = np.where(kind == FLUID, LAPLACE_ROW, NEUMANN_ROW).astype(np.int8)
    row_vector = np.array(normals, dtype=np.float64)
    # fluid rows need the Laplacian (B1 and B2), wall rows only the gradient (B1)
    defined = np.where(kind == FLUID, geom.ops.valid, geom.ops.valid_gradient)
    is_unknown = ~geom.dry & ~geom.free_surface & (defined | geom.contact)
    row_type[geom.contact & ~geom.dry] = CONTACT_ROW
    if surface_distance is not None:
        robin = geom.free_surface & geom.ops.valid_gradient & (kind == FLUID)
        row_type[robin] = SURFACE_ROW
        row_vector[robin] = surface_distance * geom.surface_normal[robin]
        rhs = np.where(robin, 0.0, rhs)
        is_unknown |= robin
    if not (geom.free_surface & ~geom.dry).any() and not (~is_unknown & ~geom.dry).any():
        # no free surface (a closed, full tank): the pressure is fixed up to a
        # constant; pin it at the first fluid unknown (p = known_p there, 0 by default)
        candidates = np.nonzero(is_unknown & (kind == FLUID))[0]
        if candidates.size:
            is_unknown[candidates[0]] = False
    unknown = np.full(n, -1, dtype=np.int64)
    unknown[is_unknown] = np.nonzero(is_unknown)[0] if full else np.arange(is_unknown.sum())
    row_of = np.arange(n) if full else unknown
    known_p = np.zeros(n) if known_p is None else np.ascontiguousarray(known_p, dtype=np.float64)
    nb = geom.nb
    lengths = _row_lengths(nb.offsets, nb.indices, unknown, row_of, n if full else int(is_unknown.sum()))
    # 32-bit indices where they fit, as SciPy keeps them (it would copy 64-bit ones down)
    index = np.int32 if lengths.sum() < np.iinfo(np.int32).max and n < np.iinfo(np.int32).max else np.int64
    indptr = np.zeros(len(lengths) + 1, dtype=index)
    np.cumsum(lengths, out=indptr[1:])
    cols = np.empty(indptr[-1], dtype=index)
    vals = np.empty(indptr[-1])
    b = np.empty(len(lengths))
    diagonals = np.zeros(len(lengths))
    _fill_rows(nb.offsets, nb.indices, geom.ops.psi, geom.boundary_g, geom.w, kind == FLUID, row_vector,
               row_type, unknown, row_of, known_p, np.ascontiguousarray(rhs, dtype=np.float64),
               indptr, cols, vals, b, diagonals)
    if CHECK_DIAGONALS:
        check_diagonals(diagonals, row_type, unknown, row_of)
    A = sp.csr_matrix((vals, cols, indptr), shape=(len(lengths), len(lengths)))
    return A, b, unknown


# the test suite sets this: every assembled system is checked for unsound rows
CHECK_DIAGONALS = False


def check_diagonals(diagonals, row_type, unknown, row_of):
    """Raise AssertionError if a Laplacian or wall-gradient row of an unknown has a
    diagonal that is not negative (its sum over the neighbours, before the row is
    scaled): such a row amplifies or inverts its right-hand side. Wall rows whose
    diagonal is weak take the contact-line form (sph.geometry.WEAK_DIAGONAL)."""
    rows = (unknown >= 0) & ((row_type == LAPLACE_ROW) | (row_type == NEUMANN_ROW))
    d = diagonals[row_of[rows]]
    bad = ~(d < 0.0)
    if bad.any():
        k = np.flatnonzero(rows)[bad]
        raise AssertionError(f"pressure rows with a non-negative diagonal: particles {k[:10].tolist()} "
                             f"(row types {row_type[k[:10]].tolist()}, diagonals {d[bad][:10].tolist()})")


# a kept preconditioner is rebuilt once the extra applications it has cost add up to
# this: at 5,600 unknowns an LU build costs about 40 applications (an ILU build 55-75);
# for the LU on captured Zhou systems 20 or 80 is no better
REBUILD_APPLICATIONS = 40


# A kept preconditioner is corrected, solve by solve, on the rows of the matrix that
# changed most since it was built. On the explicit Zhou impact a complete factor one step old needs 23
# applications where a fresh one needs 1; the change is concentrated in a few rows,
# and corrected on them it needs 8
CHANGED_ROW_TOLERANCE = 0.05  # a row whose 2-norm changed by more than this fraction
CHANGED_ROWS_MAX = 400  # at most this many rows, the largest changes (400 against 200: -15% per solve)


@njit(cache=True, inline="always")
def _ordered(indptr, indices, i):
    """Whether row i is the assembly's kind: a first column, then increasing ones
    other than it (no column twice)."""
    a, b = indptr[i], indptr[i + 1]
    for k in range(a + 1, b):
        if indices[k] == indices[a] or (k > a + 1 and indices[k] <= indices[k - 1]):
            return False
    return True


@njit(cache=True, parallel=True)
def _row_changes(indptr0, indices0, data0, indptr, indices, data, blocks=1):
    """Per row: ||(A - A0)_i||^2 and ||A_i||^2 (CSR arrays, float64 data, any column order,
    duplicate entries summed), the sums over A's columns in its order, then over
    A0's columns not in A. A row with A0's columns in the same order, no column
    twice (the assembly's rows: :func:`_ordered`) is two streams; any other row goes
    through a scatter row (one per block of rows; ``blocks``: the threads). The sums
    are kept in scalars: accumulated into the output arrays they are a store and a
    load per entry, as the compiler cannot tell those arrays from the scatter row."""
    n = indptr.shape[0] - 1
    change = np.zeros(n)
    size = np.zeros(n)
    blocks = max(min(blocks, n), 1)
    for t in prange(blocks):
        work = np.zeros(n)
        for i in range(t * n // blocks, (t + 1) * n // blocks):
            a, b, a0, b0 = indptr[i], indptr[i + 1], indptr0[i], indptr0[i + 1]
            same = b - a == b0 - a0
            for q in range(b - a):
                if not same:
                    break
                same = indices[a + q] == indices0[a0 + q]
            s = 0.0
            c = 0.0
            if same and _ordered(indptr, indices, i):
                for k in range(b - a):
                    v = data[a + k]
                    d = v - data0[a0 + k]
                    s += v * v
                    c += d * d
            else:
                for k in range(a, b):  # A's row, duplicates summed
                    work[indices[k]] += data[k]
                for k in range(a, b):  # (a column counted once: zeroed after it is read)
                    j = indices[k]
                    v = work[j]
                    s += v * v
                    work[j] = 0.0
                for k in range(a, b):  # A - A0 on the union of their columns
                    work[indices[k]] += data[k]
                for k in range(a0, b0):
                    work[indices0[k]] -= data0[k]
                for k in range(a, b):
                    j = indices[k]
                    v = work[j]
                    c += v * v
                    work[j] = 0.0
                for k in range(a0, b0):
                    j = indices0[k]
                    v = work[j]
                    c += v * v
                    work[j] = 0.0
            size[i] = s
            change[i] = c
    return change, size


def changed_rows(A0, A, tolerance=CHANGED_ROW_TOLERANCE, most=CHANGED_ROWS_MAX):
    """Indices (sorted) of the rows of A that differ from A0 by more than
    ``tolerance`` of their norm; the ``most`` largest changes if there are more."""
    A0, A = A0.tocsr(), A.tocsr()
    change, size = _row_changes(A0.indptr, A0.indices, A0.data.astype(np.float64, copy=False), A.indptr, A.indices,
                                A.data.astype(np.float64, copy=False), get_num_threads())
    rel = np.sqrt(change) / np.maximum(np.sqrt(size), np.finfo(float).tiny)
    rows = np.flatnonzero(rel > tolerance)
    if rows.size > most:
        rows = np.sort(np.argsort(-rel, kind="stable")[:most])
    return rows


def corrected(M, A, rows):
    """M followed by an exact solve on ``rows`` (one multiplicative Schwarz step on
    them): y = M v, then y_K += A_KK^-1 (v - A y)_K. M itself where there are no rows,
    no M (Jacobi) or A_KK is singular."""
    if M is None or rows.size == 0:
        return M
    A_K = A.tocsr()[rows]
    try:
        lu = spla.splu(A_K[:, rows].tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1,
                       options={"SymmetricMode": True})  # (the rows are scaled: a unit diagonal)
    except RuntimeError:  # exactly singular
        return M

    def apply(v):
        y = np.array(M.matvec(v), dtype=np.float64)
        y[rows] += lu.solve(v[rows] - A_K @ y)
        return y

    return spla.LinearOperator(A.shape, apply, dtype=np.float64)


# The LU and ILU factors are built and applied in single precision, the Krylov
# iteration runs in double. A preconditioner needs no more: on captured Zhou systems
# (5,646 unknowns) a kept single-precision factor takes the applications a double one
# takes to any tolerance from 1e-6 to 1e-12 (a fresh one one or two more below 1e-7,
# where its round-off shows), and it builds in 0.8 and applies in 0.65 of the time.
FACTOR_DTYPE = np.float32


def _factor_operator(f):
    """A SuperLU factor as a preconditioner in double precision (the factor's own
    precision inside), the factor kept as ``.factor`` (its fill for
    benchmarks/solve_replay.py)."""
    dtype = f.L.dtype  # (once: SuperLU builds L anew, a copy of the factor, at every access)

    def apply(v):
        return f.solve(np.asarray(v, dtype=dtype)).astype(np.float64)

    op = spla.LinearOperator(f.shape, apply, dtype=np.float64)  # (no dtype: SciPy probes with a solve)
    op.factor = f
    return op


def _preconditioner(A, kind):
    if kind == "ilu":
        # minimum degree on A^T + A: 2-3 times cheaper to factor than COLAMD here, and
        # a better preconditioner (benchmarks/pressure.py)
        ilu = spla.spilu(A.astype(FACTOR_DTYPE).tocsc(), drop_tol=1e-4, fill_factor=10, permc_spec="MMD_AT_PLUS_A")
        return _factor_operator(ilu)
    if kind == "lu":
        # the complete factor, in SuperLU's symmetric mode: the minimum-degree order of
        # A^T + A on rows and columns alike, a row exchange only where the diagonal is
        # below 0.1 of its column (the rows are scaled by their diagonal, so rarely).
        # The symmetric structure makes it 2.6x cheaper to build than with partial
        # pivoting, 1.6x cheaper than the ILU above on the Zhou and strip-tank systems
        # (not in square domains, where it also takes twice the ILU's memory), and a
        # fresh factor solves to single-precision round-off in one application
        try:
            lu = spla.splu(A.astype(FACTOR_DTYPE).tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1,
                           options={"SymmetricMode": True})
        except MemoryError:
            warnings.warn(f"no memory for the complete LU factor of {A.shape[0]} unknowns: this "
                          f"build is an ILU (set numerics.preconditioner = \"ilu\" for such domains)",
                          RuntimeWarning, stacklevel=2)
            return _preconditioner(A, "ilu")
        return _factor_operator(lu)
    if kind == "amg":
        import pyamg

        ml = pyamg.smoothed_aggregation_solver(A, symmetry="nonsymmetric", max_coarse=500)
        return ml.aspreconditioner(cycle="V")
    if kind == "jacobi":
        return None  # rows are already scaled by their diagonal
    raise ValueError(f"preconditioner: {kind!r} is not one of {', '.join(map(repr, PRECONDITIONERS))}")


def _bicgstab(A, b, x, apply, tolerance, most):
    """Right-preconditioned BiCGSTAB (van der Vorst 1992) on a CSR matrix, x updated in
    place, until ||r|| <= ``tolerance`` (the recursive residual) or ``most``
    preconditioner applications; returns the applications. The arithmetic of SciPy's
    ``bicgstab`` without its operator wrappers, which cost about a sixth of the
    applications' time at 5,646 unknowns. Stops where a denominator vanishes (a breakdown):
    :func:`_krylov` then goes on with GMRES."""
    r = b - A @ x
    if np.linalg.norm(r) <= tolerance:
        return 0
    r_hat = r.copy()
    count = 0
    rho_old = alpha = omega = 1.0
    p = v = None
    while count < most:
        rho = r_hat @ r
        if rho == 0.0:
            break
        p = r.copy() if p is None else r + ((rho / rho_old) * (alpha / omega)) * (p - omega * v)
        p_hat = apply(p)
        count += 1
        v = A @ p_hat
        denominator = r_hat @ v
        if denominator == 0.0:
            break
        alpha = rho / denominator
        s = r - alpha * v
        if np.linalg.norm(s) <= tolerance:
            x += alpha * p_hat
            break
        s_hat = apply(s)
        count += 1
        t = A @ s_hat
        tt = t @ t
        if tt == 0.0:
            break
        omega = (t @ s) / tt
        x += alpha * p_hat + omega * s_hat
        r = s - omega * t
        if np.linalg.norm(r) <= tolerance or omega == 0.0:
            break
        rho_old = rho
    return count


def _krylov(A, b, x0, M, rtol, maxiter):
    """BiCGSTAB, then GMRES from where it stopped if it did not reach ``rtol``
    (BiCGSTAB can break down; GMRES cannot), each within ``maxiter`` preconditioner
    applications (two per BiCGSTAB iteration, one per GMRES one; GMRES in whole
    restarts), so a solve that fails costs up to about 2 maxiter. Returns x, the
    number of applications and ||b - A x||."""
    A = A.tocsr()
    apply = (lambda v: v) if M is None else M.matvec
    norm_b = np.linalg.norm(b)
    x = np.zeros_like(b, dtype=np.float64) if x0 is None else np.array(x0, dtype=np.float64)
    count = _bicgstab(A, b, x, apply, rtol * norm_b, max(maxiter, 1))
    residual = np.linalg.norm(b - A @ x)
    if np.all(np.isfinite(x)) and residual <= rtol * norm_b:
        return x, count, residual
    start = x0  # GMRES from the better of BiCGSTAB's result and the initial guess
    if np.all(np.isfinite(x)):
        r0 = norm_b if x0 is None else np.linalg.norm(b - A @ x0)
        if residual < r0:
            start = x
    calls = [0]

    def counted(v):
        calls[0] += 1
        return apply(v)

    P = spla.LinearOperator(A.shape, counted, dtype=np.float64)  # a dtype, or SciPy probes (and counts) one call
    restart = min(60, maxiter)
    x, _ = spla.gmres(A, b, x0=start, rtol=rtol, atol=0.0, restart=restart, maxiter=-(-maxiter // restart), M=P)
    return x, count + calls[0], np.linalg.norm(b - A @ x)


def solve_system(A, b, x0=None, preconditioner="lu", rtol=1e-10, maxiter=500, reuse=None,
                 correct_changed_rows=True):
    """Solve A x = b with BiCGSTAB (GMRES where it falls short) or a direct solve;
    returns x and SolveInfo (its ``iterations``: preconditioner applications).

    reuse: a dict carried between solves of systems of the same size (the passes of
    an implicit step and the steps after it: full systems, see :func:`assemble`):
    its preconditioner, built for an earlier matrix, is used again; with
    ``correct_changed_rows`` corrected on the rows that changed most since
    (:func:`changed_rows`, :func:`corrected`: a function of the two matrices, so a
    resumed run repeats itself). The correction is built at the first solve after
    :func:`new_step` (the stepper calls it once per time step) or after the factor
    changes, and serves the solves that follow it. A kept factor
    costs more applications per solve than a fresh one; it is rebuilt before the
    next solve once those extra applications add up to REBUILD_APPLICATIONS (about
    what a rebuild costs: the rent-or-buy rule, never more than twice the best
    policy's work), and at once when a solve with it fails within
    REBUILD_APPLICATIONS more applications than a fresh one took (per Krylov method:
    BiCGSTAB, then GMRES; :func:`_krylov`). Counts, not
    timings, decide, so a run repeats itself exactly.
    Raises PressureSolveError when the residual does not reach ``rtol``.
    """
    t0 = time.perf_counter()
    norm_b = float(np.linalg.norm(b))
    if A.shape[0] == 0 or norm_b == 0.0:
        return np.zeros(A.shape[0]), SolveInfo(0, 0.0, 0.0, 0.0, 0.0, A.shape[0], preconditioner)
    iterations = 0
    accept = max(10 * rtol, 1e-8) * norm_b  # the largest ||b - A x|| accepted
    if preconditioner == "direct":
        t1 = time.perf_counter()
        x = spla.spsolve(A.tocsc(), b)
        residual = np.linalg.norm(b - A @ x)
    else:
        x = None
        if (reuse is not None and reuse.get("shape") == A.shape and reuse.get("kind") == preconditioner
                and not reuse.get("stale")):
            t1 = time.perf_counter()
            fresh = reuse["fresh_iterations"]
            M = reuse["M"]
            if correct_changed_rows:  # one correction of this factor serves until new_step(reuse)
                kept = reuse.get("corrected")
                if kept is None or kept[0] is not M:
                    kept = reuse["corrected"] = (M, corrected(M, A, changed_rows(reuse["matrix"], A)))
                M = kept[1]
            x, iterations, residual = _krylov(A, b, x0, M, rtol, fresh + REBUILD_APPLICATIONS)
            if not residual <= accept:
                x = None
            else:
                reuse["excess"] = reuse.get("excess", 0) + max(iterations - fresh, 0)
                reuse["stale"] = reuse["excess"] >= REBUILD_APPLICATIONS
        if x is None:
            try:
                M = _preconditioner(A, preconditioner)
            except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
                raise PressureSolveError(f"pressure preconditioner failed: {exc} "
                                         f"({preconditioner}, {A.shape[0]} unknowns)") from None
            t1 = time.perf_counter()
            x, fresh, residual = _krylov(A, b, x0, M, rtol, maxiter)
            iterations += fresh
            if reuse is not None:
                reuse.update(shape=A.shape, kind=preconditioner, M=M, matrix=A, fresh_iterations=max(fresh, 2),
                             stale=False, excess=0, builds=reuse.get("builds", 0) + 1)
    t2 = time.perf_counter()
    residual = float(residual) / norm_b
    info = SolveInfo(iterations, residual, 0.0, t1 - t0, t2 - t1, A.shape[0], preconditioner)
    if not np.isfinite(residual) or residual > max(10 * rtol, 1e-8):
        raise PressureSolveError(
            f"pressure solve did not converge: relative residual {residual:.3e} after "
            f"{iterations} Krylov iterations ({preconditioner} preconditioner, {A.shape[0]} unknowns)")
    return x, info


def new_step(reuse):
    """Drop the kept factor's changed-row correction: the next solve builds it anew
    for its matrix. Called once per time step, so the passes of a step share one
    correction, built at its first solve (the rows change little between passes)."""
    reuse.pop("corrected", None)


def reuse_state(reuse):
    """What rebuilds a kept preconditioner exactly (for a checkpoint): the matrix it
    was built from and the reuse counters; {} when there is none."""
    if not reuse or "matrix" not in reuse:
        return {}
    A = reuse["matrix"]
    return {"preconditioner_indptr": A.indptr, "preconditioner_indices": A.indices,
            "preconditioner_data": A.data,
            "preconditioner_reuse": {"kind": reuse["kind"], "fresh_iterations": int(reuse["fresh_iterations"]),
                                     "stale": bool(reuse["stale"]), "excess": int(reuse.get("excess", 0)),
                                     "builds": int(reuse["builds"])}}


def restore_reuse(state):
    """The reuse dict of :func:`solve_system` from what :func:`reuse_state` saved
    (the preconditioner rebuilt from the same matrix: a resumed run repeats the
    whole run's arithmetic); {} when ``state`` has none."""
    if "preconditioner_reuse" not in state:
        return {}
    indptr = np.asarray(state["preconditioner_indptr"])
    A = sp.csr_matrix((state["preconditioner_data"], state["preconditioner_indices"], indptr),
                      shape=(len(indptr) - 1, len(indptr) - 1))
    meta = state["preconditioner_reuse"]
    return {"shape": A.shape, "kind": meta["kind"], "M": _preconditioner(A, meta["kind"]), "matrix": A,
            "fresh_iterations": meta["fresh_iterations"], "stale": meta["stale"],
            "excess": meta.get("excess", 0), "builds": meta["builds"]}


@njit(cache=True, parallel=True)
def _fluid_kernel_means(offsets, indices, w, factor, is_fluid, rows, values, empty, out):
    """out_i = sum_f W_if factor_if values_if / sum_f W_if over the fluid neighbours f
    (pairs k of row i), on ``rows``; ``empty`` where a row has none."""
    n = offsets.shape[0] - 1
    for i in prange(n):
        if not rows[i]:
            continue
        num = 0.0
        den = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            if is_fluid[indices[k]]:
                num += w[k] * factor[k] * values[k]
                den += w[k]
        out[i] = num / den if den > 0.0 else empty


def fluid_kernel_mean(geom, kind, factor, pair_values, rows, empty=np.nan):
    """sum_f c_if factor_if v_if with c_if = W_if / sum_f W_if over the fluid
    neighbours f (the contact-line rows' weights), of per-pair quantities, on ``rows``;
    NaN elsewhere, ``empty`` on a row without fluid neighbours."""
    out = np.full(len(kind), np.nan)
    _fluid_kernel_means(geom.nb.offsets, geom.nb.indices, geom.w, np.ascontiguousarray(factor, dtype=np.float64),
                        kind == FLUID, np.ascontiguousarray(rows, dtype=np.bool_),
                        np.ascontiguousarray(pair_values, dtype=np.float64), float(empty), out)
    return out


def fluid_mean(geom, kind, p, rows):
    """sum_f c_if p_f on ``rows`` (the contact-line rows' kernel mean of the fluid's
    pressure); NaN elsewhere and where a row has no fluid neighbour."""
    nb = geom.nb
    return fluid_kernel_mean(geom, kind, np.ones(nb.n_pairs), np.asarray(p, dtype=np.float64)[nb.indices], rows)


def hydrostatic_differences(geom, kind, gravity, rows):
    """sum_f c_if g . (r_i - r_f) = sum_f c_if r_if (g . e_if), the rho-free part of the
    contact rows' right-hand side, on ``rows`` (0 on a row without fluid neighbours)."""
    nb = geom.nb
    g = np.asarray(gravity, dtype=np.float64)
    return fluid_kernel_mean(geom, kind, nb.r, g[0] * nb.e[:, 0] + g[1] * nb.e[:, 1], rows, empty=0.0)


def pressure_rhs(geom, kind, normals, u_star, u_wall, rho, dt, gravity, correction=False):
    """Right-hand side of every particle's row: (rho/dt) D_i(u*) for fluid rows,
    (rho/dt) n_i . (u*_i - u_wall,i) for wall rows, rho sum_f c_if g . (r_i - r_f) for
    contact-line walls. ``correction``: the rows of a correction phi to a pressure
    that already holds the contact rows' hydrostatic term (an extra projection), where
    those rows are homogeneous, phi_i = sum_f c_if phi_f."""
    div = geom.ops.divergence(u_star)
    wall_normal = np.einsum("ij,ij->i", normals, u_star - u_wall)
    rhs = (rho / dt) * np.where(kind == FLUID, div, wall_normal)
    if correction:
        return np.where(geom.contact, 0.0, rhs)
    if geom.contact.any():
        hydro = hydrostatic_differences(geom, kind, gravity, geom.contact)
        rhs = np.where(geom.contact, rho * hydro, rhs)
    return rhs


def solve_pressure(geom, kind, normals, rhs, known_p=None, x0=None, preconditioner="lu",
                   rtol=1e-10, surface_distance=None, reuse=None, correct_changed_rows=True):
    """Pressure at every particle: unknowns from the solve, the rest from ``known_p`` (or 0).
    reuse: see solve_system; with it the system is a full one (:func:`assemble`), so
    one dict serves a whole run."""
    t0 = time.perf_counter()
    full = reuse is not None
    A, b, unknown = assemble(geom, kind, normals, rhs, known_p, surface_distance, full=full)
    t1 = time.perf_counter()
    if x0 is None:
        guess = None
    elif full:
        guess = np.where(unknown >= 0, x0, b)  # known rows: the known value
    else:
        guess = x0[unknown >= 0]
    x, info = solve_system(A, b, guess, preconditioner, rtol, reuse=reuse, correct_changed_rows=correct_changed_rows)
    info.seconds_assembly = t1 - t0
    info.unknowns = int((unknown >= 0).sum())
    if full:  # known rows exactly their value (a reused preconditioner couples them)
        return np.where(unknown >= 0, x, b), info
    p = np.zeros(kind.shape[0]) if known_p is None else np.array(known_p, dtype=np.float64)
    p[unknown >= 0] = x
    return p, info
