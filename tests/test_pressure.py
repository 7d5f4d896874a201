"""The pressure Poisson equation against exact and finite-element solutions."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit
from pressure_cases import RHO, G, dam_break_error, first_step, first_step_rhs

from fem_reference.poisson import dam_break_reference
from sph.geometry import GeometryParams, build_geometry
from sph.particles import FLUID, WALL, build_particles
from sph.pressure import (
    PressureSolveError,
    _krylov,
    _preconditioner,
    assemble,
    new_step,
    solve_pressure,
    solve_system,
)

COLUMNS = {"square": (1.0, 1.0), "zhou": (0.6, 1.2)}


@pytest.fixture(scope="module", params=list(COLUMNS))
def column(request):
    H, L = COLUMNS[request.param]
    return H, L, dam_break_reference(H, L)


def test_dam_break_first_step_matches_fem(column):
    H, L, ref = column
    e40, _ = dam_break_error(H, L, 40, ref)
    e80, _ = dam_break_error(H, L, 80, ref)
    assert e40["l2"] <= 0.012
    assert e80["l2"] <= 0.007
    assert e80["l2"] < 0.6 * e40["l2"]  # falls with dx (first order: p = 0 at the outer particles)


def test_extrapolated_surface_condition_removes_the_first_order_error(column):
    H, L, ref = column
    base, _ = dam_break_error(H, L, 40, ref)
    e40, _ = dam_break_error(H, L, 40, ref, surface_distance=0.5)
    e80, _ = dam_break_error(H, L, 80, ref, surface_distance=0.5)
    assert e40["l2"] < base["l2"] / 5
    assert e80["l2"] < 0.5 * e40["l2"]


def test_detection_of_the_column_surface_and_the_dry_walls():
    H, L, n = 1.0, 1.0, 20
    ps, geom, p, _ = first_step(2.0, 1.5, [((0.0, L), (0.0, H))], H / n)
    x, y = ps.positions.T
    fluid, wall = ps.kind == FLUID, ps.kind == WALL
    outer = fluid & ((y > H - H / n) | (x > L - L / n))
    assert np.array_equal(geom.free_surface & fluid, outer)  # exactly the top and gate-face layers
    # contact-line walls (hydrostatic rows): near the water line and the gate foot only
    assert not (geom.free_surface & wall).any()
    contact = geom.contact
    assert contact.any() and np.all(wall[contact])
    near = (np.abs(y[contact] - H) < 2.5 / n) | (np.abs(x[contact] - L) < 2.5 / n)
    assert near.all()
    # walls above the water line and the bed ahead of the column are dry; the rest is wet
    h = 2.5 / n
    far_above = wall & (y > H + h)
    far_ahead = wall & (x > L + h)
    assert geom.dry[far_above | far_ahead].all()
    assert not geom.dry[wall & (y < H - h) & (x < L - h)].any()
    # dry particles carry p = 0 and appear in no neighbour row
    assert np.all(p[geom.dry] == 0.0)
    assert not np.isin(geom.nb.indices, np.nonzero(geom.dry)[0]).any()
    assert np.all(p[geom.free_surface] == 0.0)
    assert p[fluid].max() > 0.5 * RHO * G * H


@pytest.mark.parametrize("surface_distance, n, tol", [(None, 200, 0.005), (0.5, 40, 0.005), (0.5, 80, 0.002)])
def test_hydrostatic_tank(surface_distance, n, tol):
    H = 1.0
    ps, geom, p, _ = first_step(2.0, 1.5 * H, [((0.0, 2.0), (0.0, H))], H / n,
                                surface_distance=surface_distance)
    wet = ~geom.dry
    exact = RHO * G * (H - ps.positions[:, 1])
    err = np.sqrt(np.mean((p - exact)[wet] ** 2)) / (RHO * G * H)
    assert err <= tol
    if surface_distance is None:
        # p = 0 on the outer particles puts the surface dx/2 low: an error of 0.5 dx/H
        assert err == pytest.approx(0.5 / n, rel=0.15)


def test_contact_line_walls_are_hydrostatic_in_still_water():
    """The wall particles at the water line take the kernel mean of their fluid
    neighbours' pressure plus the hydrostatic difference: with the extrapolated
    surface the still tank's pressure is rho g (H - y) there to round-off, and the
    surface normals where the surface meets the side walls are vertical."""
    H, n = 1.0, 40
    ps, geom, p, _ = first_step(2.0, 1.5 * H, [((0.0, 2.0), (0.0, H))], H / n, surface_distance=0.5)
    contact = geom.contact & ~geom.dry
    assert contact.sum() >= 2 and np.all(ps.kind[contact] == 1)
    exact = RHO * G * (H - ps.positions[:, 1])
    assert np.abs(p - exact)[contact].max() < 1e-9 * RHO * G * H
    wet = ~geom.dry
    assert np.abs(p - exact)[wet].max() < 1e-9 * RHO * G * H
    surface = geom.free_surface & (ps.kind == FLUID)
    np.testing.assert_allclose(geom.surface_normal[surface], np.tile([0.0, 1.0], (surface.sum(), 1)), atol=1e-12)


def manufactured_error(n, perturbation, seed=0):
    """Unit square filled with water, walls left/right/bottom (Neumann with the exact
    flux), exact values at the free-surface particles, source = exact Laplacian."""
    dx = 1.0 / n
    ps = build_particles(1.0, 1.0, [((0.0, 1.0), (0.0, 1.0))], dx)
    f = ps.kind == FLUID
    ps.positions[f] += np.random.default_rng(seed).uniform(-perturbation, perturbation, (f.sum(), 2)) * dx
    geom = build_geometry(ps.positions, ps.kind, ps.volumes, ps.normals, GeometryParams(h=2.5 * dx, h_over_dx=2.5))
    x, y = ps.positions.T
    exact = np.sin(2 * x) * np.cosh(y) + x * y**3
    lap = -3 * np.sin(2 * x) * np.cosh(y) + 6 * x * y
    grad = np.c_[2 * np.cos(2 * x) * np.cosh(y) + y**3, np.sin(2 * x) * np.sinh(y) + 3 * x * y**2]
    rhs = np.where(f, lap, np.einsum("ij,ij->i", ps.normals, grad))
    p, _ = solve_pressure(geom, ps.kind, ps.normals, rhs, known_p=exact)
    return np.sqrt(np.mean((p - exact)[~geom.dry] ** 2))


def order(errors):
    return -np.polyfit(np.arange(len(errors)) * np.log(2.0), np.log(errors), 1)[0]


def test_manufactured_solution_converges_at_second_order_on_the_regular_lattice():
    errors = [manufactured_error(n, 0.0) for n in (20, 40, 80)]
    assert order(errors) >= 1.8


def test_manufactured_solution_converges_on_the_perturbed_lattice():
    errors = [manufactured_error(n, 0.25) for n in (20, 40, 80)]
    assert order(errors) >= 0.9


@pytest.mark.parametrize("preconditioner", ["ilu", "lu", "amg", "jacobi"])
def test_preconditioners_agree_with_the_direct_solve(preconditioner):
    _, _, p_direct, _ = first_step(2.0, 1.0, [((0.0, 0.5), (0.0, 0.5))], 0.025, preconditioner="direct")
    _, _, p, info = first_step(2.0, 1.0, [((0.0, 0.5), (0.0, 0.5))], 0.025, preconditioner=preconditioner)
    assert info.iterations > 0 and info.residual <= 1e-9
    np.testing.assert_allclose(p, p_direct, atol=1e-6 * np.abs(p_direct).max())


def test_a_fresh_complete_factor_solves_to_single_precision_in_one_application():
    # "lu" is the whole LU factor, built in single precision: its first application
    # is the solution to single-precision round-off, so BiCGSTAB stops after it at a
    # tolerance of 1e-5, and the Krylov iteration, in double, takes it to 1e-12 in
    # two applications more
    import sph.pressure as pressure

    ps, geom, _, _ = first_step(2.0, 1.0, [((0.0, 0.5), (0.0, 0.5))], 0.025)
    A, b, _ = pressure.assemble(geom, ps.kind, ps.normals, first_step_rhs(ps, geom))
    assert pressure._preconditioner(A, "lu").factor.L.dtype == np.float32
    _, loose = solve_system(A, b, preconditioner="lu", rtol=1e-5)
    _, tight = solve_system(A, b, preconditioner="lu", rtol=1e-12)
    assert loose.iterations == 1 and loose.residual <= 1e-5
    assert tight.iterations <= 3 and tight.residual <= 1e-12


def test_the_complete_factor_exchanges_rows_where_a_diagonal_pivot_is_tiny():
    # symmetric mode keeps the diagonal pivots, but not one far below its column:
    # the leaf (eliminated first by minimum degree) has a 1e-14 diagonal; taking it as
    # the pivot loses about 1e-1 of the solution, the threshold exchange keeps the
    # factor's single-precision round-off
    from sph.pressure import _preconditioner

    n = 8
    M = np.zeros((n, n))
    M[1:, 1:] = 3.0 * np.eye(n - 1) + 0.3 * np.random.default_rng(0).standard_normal((n - 1, n - 1))
    M[0, 0], M[0, 1], M[1, 0] = 1e-14, 1.0, 1.0
    A = sp.csr_matrix(M)
    b = np.arange(1.0, n + 1.0)
    x = _preconditioner(A, "lu").matvec(b)
    assert np.linalg.norm(A @ x - b) <= 1e-6 * np.linalg.norm(b)


def test_the_complete_factor_out_of_memory_falls_back_to_the_ilu(monkeypatch):
    # a domain too wide for the complete factor: the incomplete one, with a warning
    # that names the key, instead of a crashed run
    import sph.pressure as pressure

    def no_memory(*args, **kwargs):
        raise MemoryError

    A = sp.diags([-1.0, 4.0, -1.0], [-1, 0, 1], shape=(50, 50), format="csr")
    monkeypatch.setattr(pressure.spla, "splu", no_memory)
    with pytest.warns(RuntimeWarning, match="numerics.preconditioner"):
        M = pressure._preconditioner(A, "lu")
    b = np.ones(50)
    with pytest.warns(RuntimeWarning, match="no memory"):
        x, info = solve_system(A, b, preconditioner="lu")  # the whole solve, on the fallback
    assert info.residual <= 1e-10 and np.linalg.norm(A @ M.matvec(b) - b) < 1e-2 * np.linalg.norm(b)


def test_matrix_rows_are_the_operators():
    # row i of the (row-scaled) matrix applied to any pressure field is the
    # consistent Laplacian (fluid rows) or n . G (wall rows), divided by the diagonal,
    # or p_i minus the kernel mean of the fluid neighbours' p (contact-line walls)
    ps, geom, _, _ = first_step(2.0, 1.0, [((0.0, 0.5), (0.0, 0.5))], 0.05)
    x, y = ps.positions.T
    p = np.cos(3 * x) * np.exp(y)
    A, b, unknown = assemble(geom, ps.kind, ps.normals, np.zeros(ps.n), known_p=p)
    residual = A @ p[unknown >= 0] - b  # = operator(p) / diag
    pair_rows = geom.nb.rows()
    fluid = np.nonzero((unknown >= 0) & (ps.kind == FLUID))[0]
    diag = -np.bincount(pair_rows, geom.ops.psi, ps.n)
    np.testing.assert_allclose(residual[unknown[fluid]] * diag[fluid], geom.ops.laplacian(p)[fluid], rtol=1e-9)
    wall = np.nonzero((unknown >= 0) & (ps.kind == WALL) & ~geom.contact)[0]
    contact = np.nonzero((unknown >= 0) & geom.contact)[0]
    assert contact.size
    w = geom.w * (ps.kind[geom.nb.indices] == FLUID)
    with np.errstate(invalid="ignore", divide="ignore"):  # rows without fluid neighbours
        mean = np.bincount(pair_rows, w * p[geom.nb.indices], ps.n) / np.bincount(pair_rows, w, ps.n)
    np.testing.assert_allclose(residual[unknown[contact]], (p - mean)[contact], rtol=1e-9, atol=1e-12)
    ng = np.einsum("ij,ij->i", ps.normals[pair_rows], geom.boundary_g)
    diag = -np.bincount(pair_rows, ng, ps.n)
    grad = np.zeros((ps.n, 2))
    np.add.at(grad, pair_rows, geom.boundary_g * (p[geom.nb.indices] - p[pair_rows])[:, None])
    np.testing.assert_allclose(residual[unknown[wall]] * diag[wall],
                               np.einsum("ij,ij->i", ps.normals, grad)[wall], rtol=1e-9, atol=1e-9)


def test_a_solve_that_does_not_converge_is_an_error():
    ps, geom, p, _ = first_step(2.0, 1.0, [((0.0, 0.5), (0.0, 0.5))], 0.02)
    A, b, _ = assemble(geom, ps.kind, ps.normals, np.ones(ps.n))
    with pytest.raises(PressureSolveError, match="did not converge"):
        solve_system(A, b, preconditioner="jacobi", rtol=1e-14, maxiter=1)


def test_full_system_has_the_reduced_solution_and_exact_known_rows():
    # one row per particle (known rows the identity) solves the same problem
    ps, geom, p, _ = first_step(2.0, 1.0, [((0.0, 0.5), (0.0, 0.5))], 0.025)
    rhs = first_step_rhs(ps, geom)
    A, b, unknown = assemble(geom, ps.kind, ps.normals, rhs, full=True)
    assert A.shape == (ps.n, ps.n)
    assert np.array_equal(unknown[unknown >= 0], np.nonzero(unknown >= 0)[0])  # numbered like the particles
    reuse = {}
    p_full, info = solve_pressure(geom, ps.kind, ps.normals, rhs, reuse=reuse)
    np.testing.assert_allclose(p_full, p, atol=1e-8 * np.abs(p).max())
    assert np.all(p_full[unknown < 0] == 0.0)  # the known pressure, exactly
    assert info.unknowns == int((unknown >= 0).sum()) and reuse["builds"] == 1


@pytest.mark.parametrize("kind", ["ilu", "lu"])
def test_a_preconditioner_kept_from_an_earlier_geometry_still_solves_to_tolerance(kind):
    # the particles move and the free surface changes (a lower column): the factor of
    # the first geometry serves the second one, or is rebuilt, never a wrong answer
    ps, geom, _, _ = first_step(2.0, 1.0, [((0.0, 0.5), (0.0, 0.5))], 0.025)
    reuse = {}
    solve_pressure(geom, ps.kind, ps.normals, first_step_rhs(ps, geom), preconditioner=kind, reuse=reuse)
    rng = np.random.default_rng(3)
    moved = ps.positions + np.where(ps.kind[:, None] == FLUID, 0.1 * 0.025 * rng.standard_normal((ps.n, 2)), 0.0)
    params = GeometryParams(h=2.5 * 0.025, h_over_dx=2.5)
    geom2 = build_geometry(moved, ps.kind, ps.volumes, ps.normals, params)
    rhs2 = first_step_rhs(ps, geom2)
    p_direct, _ = solve_pressure(geom2, ps.kind, ps.normals, rhs2, preconditioner="direct")
    p_kept, info = solve_pressure(geom2, ps.kind, ps.normals, rhs2, preconditioner=kind, reuse=reuse)
    assert reuse["builds"] == 1 and info.residual <= 1e-8 and info.iterations > 1  # the acceptance bound
    np.testing.assert_allclose(p_kept, p_direct, atol=1e-7 * np.abs(p_direct).max())
    # a preconditioner of an unrelated matrix is replaced, not trusted (corrected on the
    # rows that changed, the default, it may still reach the tolerance: then it stays)
    A, b, _ = assemble(geom2, ps.kind, ps.normals, rhs2, full=True)
    wrong = spla.LinearOperator(A.shape, lambda v: -v)
    x_direct = spla.spsolve(A.tocsc(), b)
    for correct in (True, False):
        reuse.update(M=wrong, fresh_iterations=2, stale=False, builds=1)
        x, info = solve_system(A, b, preconditioner=kind, reuse=reuse, correct_changed_rows=correct)
        assert info.residual <= 1e-8 and reuse["builds"] in ((1, 2) if correct else (2,)), (correct, reuse["builds"])
        np.testing.assert_allclose(x, x_direct, atol=1e-6 * np.abs(x_direct).max())


def test_the_solves_of_a_step_share_one_changed_row_correction():
    """sph.pressure.new_step: the kept factor's correction is built at the first solve
    after it and serves the next ones (the passes of a time step); after new_step, or
    for another factor, the next solve builds its own."""
    ps, geom, _, _ = first_step(2.0, 1.0, [((0.0, 0.5), (0.0, 0.5))], 0.025)
    reuse = {}
    solve_pressure(geom, ps.kind, ps.normals, first_step_rhs(ps, geom), reuse=reuse)  # builds the factor
    rng = np.random.default_rng(4)
    params = GeometryParams(h=2.5 * 0.025, h_over_dx=2.5)

    def moved_system(scale):
        r = ps.positions + np.where(ps.kind[:, None] == FLUID, scale * 0.025 * rng.standard_normal((ps.n, 2)), 0.0)
        g = build_geometry(r, ps.kind, ps.volumes, ps.normals, params)
        return assemble(g, ps.kind, ps.normals, first_step_rhs(ps, g), full=True)[:2]

    (A1, b1), (A2, b2) = moved_system(0.05), moved_system(0.05)
    new_step(reuse)
    solve_system(A1, b1, rtol=1e-8, reuse=reuse)
    first = reuse["corrected"]
    x2, info = solve_system(A2, b2, rtol=1e-8, reuse=reuse)
    assert reuse["corrected"] is first and reuse["builds"] == 1  # shared, and it still solves
    assert info.residual <= 1e-7
    np.testing.assert_allclose(x2, spla.spsolve(A2.tocsc(), b2), atol=1e-6 * np.abs(x2).max())
    new_step(reuse)
    solve_system(A2, b2, rtol=1e-8, reuse=reuse)
    assert reuse["corrected"] is not first and reuse["corrected"][0] is reuse["M"]
    reuse["M"] = _preconditioner(A2, "lu")  # another factor: its own correction
    solve_system(A2, b2, rtol=1e-8, reuse=reuse)
    assert reuse["corrected"][0] is reuse["M"]


def test_krylov_falls_back_to_gmres_where_bicgstab_breaks_down():
    # a rotation: BiCGSTAB breaks down at its first step (r . A r = 0), GMRES solves it
    A = sp.csr_matrix(np.array([[0.0, 1.0], [-1.0, 0.0]]))
    b = np.array([1.0, 0.0])
    x, applications, residual = _krylov(A, b, None, None, 1e-12, 50)
    np.testing.assert_allclose(A @ x, b, atol=1e-12)
    assert applications >= 1
    assert residual == np.linalg.norm(b - A @ x)  # the residual it reports is x's


def test_a_kept_preconditioner_is_rebuilt_once_its_extra_work_adds_up_to_a_rebuild():
    # rent or buy: a kept factor that costs `extra` applications more than a fresh one
    # per solve is kept until the extras reach REBUILD_APPLICATIONS, then rebuilt
    from sph.pressure import REBUILD_APPLICATIONS

    n = 300
    A = sp.diags([-1.0, 4.0, -1.0], [-1, 0, 1], shape=(n, n), format="csr")
    b = np.sin(np.arange(n))
    reuse = {}
    solve_system(A, b, rtol=1e-6, reuse=reuse)
    assert reuse["builds"] == 1
    # a poor kept preconditioner (none) where the fresh one took 2 applications
    reuse.update(M=None, fresh_iterations=2, stale=False, excess=0)
    total = 0
    while reuse["builds"] == 1:
        x, info = solve_system(A, b, rtol=1e-6, reuse=reuse)
        np.testing.assert_allclose(A @ x, b, atol=1e-5 * np.linalg.norm(b))
        if reuse["builds"] == 1:
            total += info.iterations - 2
            assert reuse["stale"] == (total >= REBUILD_APPLICATIONS)
    assert total >= REBUILD_APPLICATIONS  # rebuilt only after the extras added up


def test_the_rebuild_count_survives_a_checkpoint():
    # reuse_state / restore_reuse keep the extra applications counted so far (a
    # resumed run rebuilds at the same solve); a checkpoint from before the count: 0
    from sph.pressure import restore_reuse, reuse_state

    n = 50
    A = sp.diags([-1.0, 4.0, -1.0], [-1, 0, 1], shape=(n, n), format="csr")
    reuse = {}
    solve_system(A, np.ones(n), reuse=reuse)
    reuse["excess"] = 17
    state = reuse_state(reuse)
    assert restore_reuse(state)["excess"] == 17
    old = dict(state, preconditioner_reuse={k: v for k, v in state["preconditioner_reuse"].items() if k != "excess"})
    assert restore_reuse(old)["excess"] == 0


@pytest.mark.parametrize("correct", [True, False])
@pytest.mark.parametrize("kind", ["ilu", "lu"])
def test_a_restored_preconditioner_is_the_kept_one(kind, correct):
    # a checkpoint keeps the matrix the factor was built from: the restored factor
    # gives the kept one's solve of another system bit for bit (a resume repeats the
    # run), corrected on the changed rows (the default) or not
    from sph.pressure import restore_reuse, reuse_state

    n = 200
    A0 = sp.diags([-1.0, 4.0, -1.2], [-1, 0, 1], shape=(n, n), format="csr")
    A1 = sp.diags([-1.1, 4.0, -1.0], [-1, 0, 1], shape=(n, n), format="csr")
    b = np.cos(np.arange(n))
    kept = {}
    solve_system(A0, b, preconditioner=kind, reuse=kept)
    restored = restore_reuse(reuse_state(kept))
    x_kept, info_kept = solve_system(A1, b, preconditioner=kind, reuse=kept, correct_changed_rows=correct)
    x_restored, info_restored = solve_system(A1, b, preconditioner=kind, reuse=restored, correct_changed_rows=correct)
    assert kept["builds"] == restored["builds"] == 1 and restored["kind"] == kind
    assert np.array_equal(x_kept, x_restored) and info_kept.iterations == info_restored.iterations > 1


@njit
def _row_changes_by_scatter(indptr0, indices0, data0, indptr, indices, data):
    """||(A - A0)_i||^2 and ||A_i||^2 row by row through one scatter row, summed in
    the order _row_changes documents (A's entries in its order, then A0's columns
    not in A): the plain serial form of _row_changes, which it must equal
    bit for bit (numba's x ** 2 is not always Python's, so this is compiled too)."""
    n = indptr.shape[0] - 1
    work, change, size = np.zeros(n), np.zeros(n), np.zeros(n)
    for i in range(n):
        for k in range(indptr[i], indptr[i + 1]):
            work[indices[k]] += data[k]
        for k in range(indptr[i], indptr[i + 1]):
            size[i] += work[indices[k]] ** 2
            work[indices[k]] = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            work[indices[k]] += data[k]
        for k in range(indptr0[i], indptr0[i + 1]):
            work[indices0[k]] -= data0[k]
        for k in range(indptr[i], indptr[i + 1]):
            change[i] += work[indices[k]] ** 2
            work[indices[k]] = 0.0
        for k in range(indptr0[i], indptr0[i + 1]):
            change[i] += work[indices0[k]] ** 2
            work[indices0[k]] = 0.0
    return change, size


def test_row_changes_are_the_row_norms_of_the_difference_on_any_pattern():
    """sph.pressure._row_changes (the selection of changed_rows): per row
    ||(A - A0)_i||^2 and ||A_i||^2, bit for bit the serial scatter's and within
    rounding of SciPy's, on the assembly's rows (the diagonal first, then increasing
    columns) with the same pattern (the two-stream path), with columns added, dropped
    or shuffled, and with repeated columns in one or both matrices (the scatter
    path); the same on 1 block as on 7 (303 rows: blocks of unequal size)."""
    from sph.pressure import _row_changes

    rng = np.random.default_rng(5)
    n = 303

    def assembly_rows(pattern_seed):
        r = np.random.default_rng(pattern_seed)
        indptr, cols = [0], []
        for i in range(n):
            off = np.sort(r.choice(np.delete(np.arange(n), i), size=r.integers(0, 12), replace=False))
            cols += [i, *off]
            indptr.append(len(cols))
        return np.array(indptr), np.array(cols)

    def csr(data, cols, indptr):  # no canonicalisation: the pattern as given
        return sp.csr_matrix((np.array(data, dtype=float), np.array(cols), np.array(indptr)), shape=(n, n))

    indptr0, cols0 = assembly_rows(1)
    A0 = csr(rng.normal(size=cols0.size), cols0, indptr0)
    indptr1, cols1 = assembly_rows(2)
    shuffled = cols0.copy()
    for i in range(0, n, 3):
        shuffled[indptr0[i]:indptr0[i + 1]] = rng.permutation(shuffled[indptr0[i]:indptr0[i + 1]])
    repeated = cols0.copy()
    for i in range(0, n, 2):
        if indptr0[i + 1] - indptr0[i] > 2:
            repeated[indptr0[i] + 2] = repeated[indptr0[i] + 1]
    first_repeated = cols0.copy()
    for i in range(1, n, 2):
        if indptr0[i + 1] - indptr0[i] > 1:
            first_repeated[indptr0[i] + 1] = first_repeated[indptr0[i]]
    R = csr(A0.data + 0.5, repeated, indptr0)
    pairs = {
        "same pattern": (A0, csr(A0.data * rng.uniform(0.9, 1.1, A0.nnz), cols0, indptr0)),
        "another pattern": (A0, csr(rng.normal(size=cols1.size), cols1, indptr1)),
        "shuffled columns": (A0, csr(A0.data * 1.01, shuffled, indptr0)),
        "repeated in the new": (A0, R),
        "repeated in the old": (R, A0),
        "repeated in both, the same pattern": (R, csr(R.data * 1.3, repeated, indptr0)),
        "the first column repeated in both": (csr(A0.data, first_repeated, indptr0),
                                              csr(A0.data * 0.7, first_repeated, indptr0)),
    }
    for name, (old, new) in pairs.items():
        if name != "same pattern" and name != "another pattern":  # the inputs keep their repeats or disorder
            m = new if "new" in name or "both" in name or "shuffled" in name else old
            assert any(np.any(np.diff(m.indices[m.indptr[i] + 1:m.indptr[i + 1]]) <= 0)
                       or m.indices[m.indptr[i]] in m.indices[m.indptr[i] + 1:m.indptr[i + 1]] for i in range(n)), name
        args = (old.indptr, old.indices, old.data, new.indptr, new.indices, new.data)
        change, size = _row_changes(*args, 1)
        change7, size7 = _row_changes(*args, 7)
        ref_change, ref_size = _row_changes_by_scatter(*args)
        assert np.array_equal(change, ref_change) and np.array_equal(size, ref_size), name
        assert np.array_equal(change, change7) and np.array_equal(size, size7), name
        D, N = (new - old).tocsr(), new.copy()
        D.sum_duplicates()
        N.sum_duplicates()
        np.testing.assert_allclose(change, np.asarray(D.multiply(D).sum(axis=1)).ravel(), rtol=1e-12, atol=1e-14,
                                   err_msg=name)
        np.testing.assert_allclose(size, np.asarray(N.multiply(N).sum(axis=1)).ravel(), rtol=1e-12, atol=1e-14,
                                   err_msg=name)
    assert np.all(_row_changes(A0.indptr, A0.indices, A0.data, A0.indptr, A0.indices, A0.data, 2)[0] == 0.0)


@pytest.mark.parametrize("kind", ["ilu", "lu"])
def test_a_kept_factor_corrected_on_the_changed_rows_needs_fewer_applications(kind):
    """The kept preconditioner of solve_system is corrected on the rows that changed
    since its build (sph.pressure.changed_rows, corrected). A 2-D Poisson matrix
    whose 30 rows of one 6 x 5 patch changed (a splash: its particles moved) by a
    factor of 1.3-1.6, or with their couplings redistributed: the changed rows are
    found exactly, the corrected factor of the old matrix needs fewer applications
    than the plain one (for the scaled rows within two of a fresh factor's), with
    the same solution; a matrix that did not change is not corrected. For the
    incomplete and the complete factor alike."""
    from sph.pressure import _preconditioner, changed_rows, corrected

    n = 40
    T = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n))
    A0 = (sp.kron(sp.identity(n), T) + sp.kron(T, sp.identity(n))).tocsr()
    patch = np.array([r * n + c for r in range(10, 16) for c in range(10, 15)])
    b = np.sin(np.arange(n * n))
    assert changed_rows(A0, A0).size == 0 and corrected("M", A0, changed_rows(A0, A0)) == "M"
    M0 = _preconditioner(A0, kind)
    rng = np.random.default_rng(3)
    for change in ("scaled", "recoupled"):
        A = A0.tolil()
        for i in patch:
            row = A0[i, :].toarray().ravel()
            if change == "scaled":
                A[i, :] = row * rng.uniform(1.3, 1.6)
            else:  # the same diagonal, the off-diagonal weights redistributed
                off = np.flatnonzero(row)
                off = off[off != i]
                w = rng.uniform(0.2, 1.8, off.size)
                A[i, off] = row[off] * w * row[off].sum() / (row[off] * w).sum()
        A = A.tocsr()
        rows = changed_rows(A0, A)
        assert set(rows) <= set(patch) and rows.size >= 0.9 * patch.size

        def applications(M):
            x, count, residual = _krylov(A, b, None, M, 1e-10, 400)
            assert residual <= 1e-10 * np.linalg.norm(b)
            return count, x

        plain, x_plain = applications(M0)
        fixed, x_fixed = applications(corrected(M0, A, rows))
        fresh, _ = applications(_preconditioner(A, kind))
        assert fixed < plain, (change, plain, fixed, fresh)
        if change == "scaled":
            assert fixed <= fresh + 2, (plain, fixed, fresh)
        np.testing.assert_allclose(x_fixed, x_plain, rtol=0, atol=1e-7 * np.abs(x_plain).max())
