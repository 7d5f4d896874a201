"""Rows of the pressure equation that stay well posed: sound diagonals at walls with
a thin fluid support and in disordered fluid, homogeneous contact rows in every
correction solve, and viscous wall rows on the standard Laplacian."""
from pathlib import Path

import numpy as np
import pytest

from sph.geometry import WEAK_DIAGONAL, WEAK_LAPLACIAN, GeometryParams, build_geometry, wall_row_diagonals
from sph.neighbours import find_neighbours
from sph.operators import build_operators, row_sums
from sph.particles import FLUID, WALL, scene_particles
from sph.physics import viscous_laplacian_coefficients
from sph.pressure import LAPLACE_ROW, NEUMANN_ROW, assemble, check_diagonals
from sph.scene import load_scene
from sph.stepping import State, Stepper
from sph.surface import SurfaceThresholds

CASES = Path(__file__).resolve().parents[1] / "cases"
DX = 0.1


def sparse_bed(seed):
    """A bed of wall particles with two to five fluid particles scattered over it, the
    contact-line test off: wall rows whose gradient rests on one or two neighbours."""
    rng = np.random.default_rng(seed)
    xw = np.arange(0.0, 2.0 + 1e-9, DX)
    m = int(rng.integers(2, 6))
    fluid = np.c_[rng.uniform(0.8, 1.2, m), rng.uniform(0.3 * DX, 2.2 * DX, m)]
    pos = np.r_[np.c_[xw, np.zeros_like(xw)], fluid]
    kind = np.r_[np.full(len(xw), WALL), np.full(m, FLUID)].astype(np.int8)
    normals = np.r_[np.tile([0.0, 1.0], (len(xw), 1)), np.zeros((m, 2))]
    return pos, kind, np.full(len(pos), DX * DX), normals


def test_a_wall_row_whose_diagonal_is_not_clearly_negative_takes_the_contact_form():
    params = GeometryParams(h=2.5 * DX, h_over_dx=2.5, thresholds=SurfaceThresholds(contact_fraction=0.0))
    reversed_rows = 0
    for seed in range(20):
        pos, kind, vol, normals = sparse_bed(seed)
        geom = build_geometry(pos, kind, vol, normals, params)
        wall = (kind == WALL) & ~geom.dry
        # the gradient rows' own diagonals, before any is replaced
        d = wall_row_diagonals(geom.nb, geom.boundary_g, normals, wall)
        reversed_rows += int((wall & (d >= 0.0)).sum())
        assert ((geom.weak & wall) == (wall & ~(d < -WEAK_DIAGONAL / DX))).all()
        assert (geom.contact[geom.weak & wall]).all()
        A, b, unknown = assemble(geom, kind, normals, np.zeros(len(pos)))
        gradient_rows = wall & ~geom.contact & (unknown >= 0)
        assert (d[gradient_rows] < -WEAK_DIAGONAL / DX).all()
    assert reversed_rows > 0  # the case has sign-reversed rows, and none is left as a gradient row


def test_a_fluid_row_whose_consistent_laplacian_sums_below_zero_takes_the_standard_form():
    """A disordered cloud (uniform random positions) has rows whose consistent psi
    sum to less than zero; the geometry gives them the standard Laplacian, and every
    fluid row's diagonal is then negative."""
    rng = np.random.default_rng(0)
    n = 900
    pos = rng.uniform(0.0, 3.0, (n, 2))
    kind = np.full(n, FLUID, dtype=np.int8)
    vol = np.full(n, DX * DX)
    consistent = build_operators(find_neighbours(pos, 2.5 * DX), vol)
    sums = row_sums(consistent.nb, consistent.psi)
    # the free-surface tests off (they flag most such rows), so every defined row is an unknown's
    no_surface = SurfaceThresholds(kernel_sum=0.0, lopsided=np.inf, b2_norm=np.inf)
    geom = build_geometry(pos, kind, vol, np.zeros((n, 2)),
                          GeometryParams(h=2.5 * DX, h_over_dx=2.5, thresholds=no_surface))
    assert (consistent.valid & ~geom.free_surface & (sums < 0.0)).sum() > 20
    s = row_sums(geom.nb, geom.ops.psi)
    rows = geom.ops.valid & ~geom.free_surface  # (the unknowns' rows)
    assert (s[rows] > 0.0).all()
    assert (geom.weak == (rows & ~(sums > WEAK_LAPLACIAN / DX**2))).all()
    untouched = rows & ~geom.weak
    np.testing.assert_array_equal(s[untouched], sums[untouched])


def test_the_diagonal_check_names_the_unsound_rows():
    diagonals = np.array([-1.0, 0.0, -2.0, 3.0])
    row_type = np.array([LAPLACE_ROW, NEUMANN_ROW, LAPLACE_ROW, LAPLACE_ROW], dtype=np.int8)
    unknown = np.arange(4)
    with pytest.raises(AssertionError, match=r"particles \[1, 3\]"):
        check_diagonals(diagonals, row_type, unknown, unknown)
    check_diagonals(diagonals, row_type, np.array([0, -1, 2, -1]), np.array([0, -1, 2, -1]))


def test_wall_rows_take_the_standard_viscous_laplacian():
    """On the Martin & Moyce column: the wall rows' viscous coefficients are the
    standard form's (non-negative), the fluid interior keeps the consistent ones."""
    scene = load_scene(CASES / "martin_moyce_square.toml")
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    geom = st.geometry(ps.positions)
    psi = viscous_laplacian_coefficients(geom, ps.volumes, None, ps.kind == WALL)
    rows = np.repeat(np.arange(ps.n), geom.nb.counts())
    wall_pairs = ps.kind[rows] == WALL
    assert (psi[wall_pairs] >= 0.0).all()
    standard = build_operators(geom.nb, ps.volumes, "standard")
    np.testing.assert_allclose(psi[wall_pairs], standard.psi[wall_pairs], rtol=1e-12)
    interior = (ps.kind[rows] == FLUID) & ~geom.free_surface[rows] & geom.ops.valid[rows]
    np.testing.assert_array_equal(psi[interior], geom.ops.psi[interior])


@pytest.mark.parametrize("projections", [2, 3])
def test_extra_projections_leave_the_contact_rows_hydrostatic(projections):
    """A contact-line wall's pressure is its fluid neighbours' kernel mean plus the
    hydrostatic difference, once, however many projections a pass makes: the
    correction solves' contact rows are homogeneous. Martin & Moyce's column after a
    at t = 0.05 s (explicit steps), one pass each way from the same state."""
    base = load_scene(CASES / "martin_moyce_square.toml", overrides=["numerics.scheme=explicit", "numerics.solver_tolerance=1e-13"])
    ps = scene_particles(base)
    st = Stepper(base, ps)
    state = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n))
    while state.time < 0.05:
        dt = st.time_step(state)
        new, rep = st.step(state, dt)
        state, _ = st.after_step(new, rep, dt)
    ratios = {}
    for k in (1, projections):
        scene = load_scene(CASES / "martin_moyce_square.toml",
                           overrides=["numerics.scheme=explicit", "numerics.solver_tolerance=1e-13", f"numerics.projections={k}"])
        stepper = Stepper(scene, ps)
        geom = stepper.geometry(state.positions)
        dt = stepper.time_step(state)
        p, _, _, _ = stepper._pass(geom, state.positions, state.velocity, state.velocity, state.pressure, dt)
        ratios[k] = contact_residual(geom, ps, state.positions, p, stepper)
    contact, hydro = ratios[1][1], ratios[1][2]
    assert contact.size >= 2 and (ratios[projections][1] == contact).all()
    scale = np.abs(hydro).max()
    for k, (residual, _, _) in ratios.items():
        assert np.abs(residual - hydro).max() < 1e-10 * scale, k


def contact_residual(geom, ps, positions, p, stepper):
    """(p_i - sum_f c_if p_f, the contact walls, rho sum_f c_if g . (r_i - r_f)) with
    c_if = W_if / sum_f W_if over the fluid neighbours f of each contact wall i."""
    nb = geom.nb
    contact = np.flatnonzero(geom.contact)
    residual, hydro = [], []
    for i in contact:
        lo, hi = nb.offsets[i], nb.offsets[i + 1]
        js = nb.indices[lo:hi]
        f = ps.kind[js] == FLUID
        c = geom.w[lo:hi][f] / geom.w[lo:hi][f].sum()
        residual.append(p[i] - c @ p[js[f]])
        hydro.append(stepper.rho * c @ ((positions[i] - positions[js[f]]) @ stepper.g))
    return np.array(residual), contact, np.array(hydro)


def test_probes_read_zero_at_a_contact_wall_above_the_water():
    """A contact-line wall particle above the water line carries the fluid's pressure
    extrapolated hydrostatically, negative; the probes read 0 there (air), and the
    solver's value elsewhere."""
    from types import SimpleNamespace

    from sph.simulation import sensed_pressure
    p = np.array([5.0, -3.0, -2.0, 1.0])
    contact = np.array([False, True, False, True])
    out = sensed_pressure(SimpleNamespace(pressure=p), SimpleNamespace(contact=contact))
    np.testing.assert_array_equal(out, [5.0, 0.0, -2.0, 1.0])
    assert (p == [5.0, -3.0, -2.0, 1.0]).all()  # the state keeps its own


def test_interior_divergence_is_below_the_near_wall_one_and_the_probe_reads_it(tmp_path):
    """Martin & Moyce's square to t = 0.05 s: the divergence classes of
    docs/outputs.md, the interior away from walls and surface below the near-wall
    class at every step, and the divergence probe equal to diagnostics.csv's
    div_interior."""
    import csv

    from sph.simulation import run

    scene = load_scene(CASES / "martin_moyce_square.toml", overrides=["numerics.end_time=0.05"])
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "completed"
    with open(tmp_path / "diagnostics.csv") as f:
        diags = list(csv.DictReader(f))
    with open(tmp_path / "probes.csv") as f:
        probes = list(csv.DictReader(f))
    interior = np.array([float(r["div_interior"]) for r in diags])
    near_wall = np.array([float(r["div_near_wall"]) for r in diags])
    assert (interior < near_wall).all()
    np.testing.assert_allclose([float(r["divergence"]) for r in probes], interior, rtol=1e-12)
    assert result["divergence_interior_mean"] == pytest.approx(np.mean(interior), rel=1e-12)


def test_a_still_tank_walls_sit_within_the_hydrostatic_difference_of_their_fluid(tmp_path):
    """diagnostics.csv's wall_pressure_gap in still water: every wet wall particle's
    pressure lies within rho g h of its fluid neighbours' kernel mean (h the support
    radius), the hydrostatic difference across a support."""
    import csv

    from sph.simulation import run

    scene = load_scene(CASES / "hydrostatic_tank.toml")
    result = run(scene, tmp_path, max_steps=20, quiet=True)
    assert result["steps"] == 20
    with open(tmp_path / "diagnostics.csv") as f:
        gaps = np.array([float(r["wall_pressure_gap"]) for r in csv.DictReader(f)])
    h_over_H = scene.numerics.h / scene.water_height
    assert (gaps > 0.0).all() and (gaps < h_over_H).all(), (gaps.max(), h_over_H)
