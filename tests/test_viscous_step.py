"""numerics.viscous_step = "implicit": the backward-Euler viscous predictor
u* - dt nu_eff L(u*) = u^n + dt (g + ...), walls Dirichlet (sph.physics)."""
from pathlib import Path

import numpy as np
import pytest

from sph.particles import FLUID, WALL, scene_particles
from sph.physics import (
    ViscousSolveError,
    implicit_viscous_predictor,
    implicit_viscous_system,
    viscous_acceleration,
    viscous_laplacian_coefficients,
)
from sph.pressure import PressureSolveError
from sph.scene import SceneError, parse_scene
from sph.stepping import IterationError, State, Stepper


def box(physics=None, **numerics):
    """A closed 1 x 1 tank full of fluid, lid at 1 m/s, nu = 1, 20 x 20 particles."""
    return parse_scene({
        "name": "box",
        "fluid": {"density": 1.0, "viscosity": 1.0, "gravity": [0.0, 0.0]},
        "tank": {"length": 1.0, "height": 1.0, "lid": True, "lid_velocity": 1.0},
        "water": [{"x": [0.0, 1.0], "y": [0.0, 1.0]}],
        "numerics": {"dx": 0.05, "end_time": 1.0, "scheme": "explicit", "wall_condition": "gravity",
                     "viscous_step": "implicit", **numerics},
        "physics": {"artificial_viscosity": 0.0, "shifting": 0.0, **(physics or {})},
        "surface": {"free_surface": False},
    })


def setup(physics=None, **numerics):
    scene = box(physics, **numerics)
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    geom = st.geometry(ps.positions)
    psi = viscous_laplacian_coefficients(geom, ps.volumes)
    return scene, ps, st, geom, psi


EXPLICIT_LIMIT = 0.125 * 0.05**2  # dt <= dx^2 / (8 nu), nu = 1


@pytest.mark.parametrize("viscous_step", ["implicit", "implicit-pressure"])
def test_couette_shear_is_a_fixed_point_of_the_implicit_pass(viscous_step):
    """u = (U y / H, 0) between the bed (0) and the lid (U), walls carrying it: L of a
    linear field is exactly 0 on disordered particles, so backward Euler returns it at
    any dt, and it is divergence-free, so the projection leaves it alone too."""
    # (the wall guard would hold back the disordered particles within dx/2 of a side wall)
    scene, ps, st, geom, psi = setup({"wall_guard": False}, disorder=0.3, seed=4, viscous_step=viscous_step)
    couette = np.c_[ps.positions[:, 1], np.zeros(ps.n)]  # U = H = 1
    st.u_wall = np.where((ps.kind == WALL)[:, None], couette, 0.0)
    dt = 50 * EXPLICIT_LIMIT
    nu = np.full(ps.n, scene.fluid.viscosity)
    u_star = implicit_viscous_predictor(geom, psi, dt * nu, st.fluid, couette, st.u_wall)
    assert np.abs(u_star - couette).max() < 1e-11
    _, u, _, _ = st._pass(geom, ps.positions, couette, couette, np.zeros(ps.n), dt)
    assert np.abs(u - couette).max() < 1e-9


def test_quadratic_field_gives_the_analytic_backward_euler_step():
    """u^n = q quadratic, lap q = c: with the walls at the solution's values,
    u* = q + dt nu c solves u* - dt nu L(u*) = q exactly where L is exact (all rows
    here: consistent operators, no free surface)."""
    scene, ps, st, geom, psi = setup(disorder=0.3, seed=2)
    assert geom.ops.valid[ps.kind == FLUID].all()
    x, y = ps.positions[:, 0], ps.positions[:, 1]
    q = np.c_[x * x - 2 * x * y + 3 * y * y + x, 0.5 * x * x + x * y - y * y - 2.0 * y]
    lap_q = np.array([2.0 + 6.0, 1.0 - 2.0])
    dt = 50 * EXPLICIT_LIMIT
    nu = 0.7
    exact = q + dt * nu * lap_q
    u_known = np.where((ps.kind == WALL)[:, None], exact, 0.0)
    u_star = implicit_viscous_predictor(geom, psi, np.full(ps.n, dt * nu), st.fluid, q, u_known)
    assert np.abs(u_star - exact).max() < 1e-10 * np.abs(exact).max()
    # the explicit step from the same q has the same answer (L(q) = c): one operator
    explicit = q + dt * viscous_acceleration(geom, psi, q, np.full(ps.n, nu))
    assert np.abs(explicit[st.fluid] - exact[st.fluid]).max() < 1e-10 * np.abs(exact).max()


def test_matrix_rows_are_identity_minus_dt_nu_laplacian():
    scene, ps, st, geom, psi = setup(disorder=0.2, seed=1)
    dt_nu = np.random.default_rng(0).uniform(0.001, 0.01, ps.n)
    A, b, unknown = implicit_viscous_system(geom, psi, dt_nu, st.fluid, st.u_wall, np.zeros((ps.n, 2)))
    u = np.random.default_rng(1).normal(size=(ps.n, 2))
    u[~st.fluid] = st.u_wall[~st.fluid]
    lhs = u - dt_nu[:, None] * viscous_acceleration(geom, psi, u, np.ones(ps.n))
    # A u_fluid - b (the walls' part) = (I - dt nu L) u at the fluid rows
    assert np.allclose((A @ u[unknown >= 0]) - b, lhs[st.fluid], rtol=0, atol=1e-12)
    assert A.shape[0] == int(st.fluid.sum())


def test_implicit_step_is_stable_where_the_explicit_one_blows_up():
    """Pure diffusion of a noisy field at dt = 50 x the explicit limit, walls at rest."""
    scene, ps, st, geom, psi = setup(disorder=0.2, seed=3)
    dt = 50 * EXPLICIT_LIMIT
    nu = np.ones(ps.n)
    u0 = np.zeros((ps.n, 2))
    u0[st.fluid] = np.random.default_rng(5).normal(size=(int(st.fluid.sum()), 2))
    norm0 = np.linalg.norm(u0)
    explicit, implicit = u0.copy(), u0.copy()
    for _ in range(10):
        explicit = explicit + dt * viscous_acceleration(geom, psi, explicit, nu)
        explicit[~st.fluid] = 0.0
        implicit = implicit_viscous_predictor(geom, psi, dt * nu, st.fluid, implicit, np.zeros((ps.n, 2)))
    assert np.linalg.norm(explicit) > 1e6 * norm0
    assert np.linalg.norm(implicit) < 0.1 * norm0


def _cavity_speeds(viscous_step, dt, steps):
    scene, ps, st, geom, psi = setup(projections=2, viscous_step=viscous_step)
    s = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n))
    speeds = []
    with np.errstate(all="ignore"):
        for _ in range(steps):
            try:
                s, _ = st.step(s, dt)
            except (PressureSolveError, IterationError, ViscousSolveError, ValueError):
                # a solve on a blown-up field, or its NaN positions (find_neighbours)
                return speeds + [np.inf]
            speeds.append(float(np.max(np.linalg.norm(s.velocity[st.fluid], axis=1))))
            if not np.isfinite(speeds[-1]) or speeds[-1] > 1e3:
                break
    return speeds


def test_cavity_steps_at_fifty_times_the_explicit_limit():
    """The full step (predictor, projections, shifting off) at 50 x the explicit limit:
    bounded by the lid speed with the implicit viscous step, blown up without it."""
    dt = 50 * EXPLICIT_LIMIT
    implicit = _cavity_speeds("implicit", dt, 12)
    assert len(implicit) == 12 and max(implicit) < 1.0
    explicit = _cavity_speeds("explicit", dt, 12)
    assert not np.isfinite(max(explicit)) or max(explicit) > 50.0  # 50 x the lid speed


def test_time_step_drops_the_viscous_limit_only_when_implicit():
    for step, expected in (("implicit", 0.12 * 0.05 / 1.0), ("explicit", EXPLICIT_LIMIT)):
        scene = box(viscous_step=step, courant=0.12)
        ps = scene_particles(scene)
        st = Stepper(scene, ps)
        assert st.time_step(State(ps.positions, st.u_wall.copy(), np.zeros(ps.n))) == pytest.approx(expected)


def test_viscous_step_scene_key():
    raw = box().to_dict()
    assert parse_scene(raw).numerics.viscous_step == "implicit"
    del raw["numerics"]["viscous_step"]
    assert parse_scene(raw).numerics.viscous_step == "explicit"  # the default
    assert parse_scene(parse_scene(raw).to_dict()) == parse_scene(raw)
    raw["numerics"]["viscous_step"] = "crank-nicolson"
    with pytest.raises(SceneError, match=r"numerics\.viscous_step.*'explicit', 'implicit', 'implicit-pressure'") as err:
        parse_scene(raw)
    assert err.value.key == "numerics.viscous_step"
    raw["physics"]["walls"] = "free-slip"
    for step in ("implicit", "implicit-pressure"):  # both viscous steps take either wall
        raw["numerics"]["viscous_step"] = step
        assert parse_scene(raw).physics.walls == "free-slip"
    raw["physics"]["walls"] = "slip"
    with pytest.raises(SceneError, match=r"physics\.walls.*'free-slip', 'no-slip'") as err:
        parse_scene(raw)
    assert err.value.key == "physics.walls"


def _fixed_point(viscous_step, dt, passes=400):
    """Repeat one pass at fixed positions until u and p stop changing: a steady state
    of the step at this dt (the wall guard off: it depends on dt; each pressure solve
    to round-off, so that the fixed point is the discrete equations')."""
    scene, ps, st, geom, psi = setup({"wall_guard": False}, disorder=0.1, seed=7, viscous_step=viscous_step,
                                     solver_tolerance=1e-12)
    u, p = st.u_wall.copy(), np.zeros(ps.n)
    for _ in range(passes):
        p_new, u_new, _, _ = st._pass(geom, ps.positions, u, u, p, dt)
        change = np.abs(u_new - u).max()
        u, p = u_new, p_new
        if change < 1e-12:
            break
    assert change < 1e-12
    residual = (scene.fluid.viscosity * viscous_acceleration(geom, psi, u, np.ones(ps.n))
                - geom.pressure_force(p) / scene.fluid.density)[st.fluid]
    return u, p, np.abs(residual).max() / np.abs(geom.pressure_force(p)[st.fluid]).max()


def test_implicit_pressure_steady_state_solves_the_discrete_stokes_momentum_at_any_dt():
    """A steady state of "implicit-pressure" has nu L(u) = G(p)/rho (G the pressure
    force, sph.geometry.Geometry.pressure_force) at every fluid
    particle whatever dt; one of plain "implicit" has nu L(u + (dt/rho) G(p)) = G(p)/rho,
    an O(dt) momentum residual."""
    for dt in (10 * EXPLICIT_LIMIT, 50 * EXPLICIT_LIMIT):
        _, _, exact = _fixed_point("implicit-pressure", dt)
        assert exact < 1e-8
    _, _, small = _fixed_point("implicit", 10 * EXPLICIT_LIMIT)
    _, _, large = _fixed_point("implicit", 50 * EXPLICIT_LIMIT)
    assert small > 0.1 and 4.0 < large / small < 6.0  # 4.0 and 19.5 measured: linear in dt


def test_cavity_at_the_courant_step_against_stokes(tmp_path):
    """20 x 20, Re = 1, t = 0.3 s, dt = 0.12 dx / U = 19 x the explicit viscous limit:
    the steady pressure of "implicit-pressure" is three times closer to Stokes than
    plain "implicit"'s, whose steady state carries the O(dt) momentum error.
    Measured: velocity 4.2% / 4.8%, pressure 12% / 35% (docs/cavity.md)."""
    from sph.femcheck import compare_steady
    from sph.scene import load_scene

    case = Path(__file__).resolve().parents[1] / "cases" / "lid_driven_cavity.toml"
    errors = {}
    for step in ("implicit", "implicit-pressure"):
        scene = load_scene(case, overrides=["numerics.dx=0.05", "numerics.end_time=0.3", "numerics.max_dt=1",
                                            "numerics.projections=8", f"numerics.viscous_step={step}"])
        report = compare_steady(scene, tmp_path / step)
        assert report["sph_steps"] == 50  # dt = 6e-3: no viscous limit
        errors[step] = report["errors"]
    assert errors["implicit-pressure"]["velocity_l2"] < 0.05 and errors["implicit"]["velocity_l2"] < 0.055
    assert errors["implicit-pressure"]["pressure_rel_l2"] < 0.15
    assert errors["implicit"]["pressure_rel_l2"] > 2 * errors["implicit-pressure"]["pressure_rel_l2"]


@pytest.mark.parametrize("kernel", ["quadratic", "wendland"])
def test_the_geometry_keeps_the_kernel_derivative_of_its_own_kernel(kernel):
    """The standard (free-surface) rows of the viscous Laplacian take dW/dr from the
    geometry: it must be the scene's kernel's, pair for pair."""
    from sph.kernel import W, dW

    scene, ps, st, geom, psi = setup(kernel=kernel)
    np.testing.assert_array_equal(geom.w, W(geom.nb.r, scene.numerics.h, kernel))
    np.testing.assert_array_equal(geom.dw, dW(geom.nb.r, scene.numerics.h, kernel))
