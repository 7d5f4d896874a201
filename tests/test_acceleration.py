"""Anderson mixing of the implicit loop (sph/acceleration.py) and where the loop starts."""
from pathlib import Path

import numpy as np

from sph.acceleration import AndersonMixer
from sph.particles import FLUID, scene_particles
from sph.scene import load_scene
from sph.stepping import State, Stepper
from sph.vectors import lengths


def iterations(mixer, G, x0, tol=1e-10, limit=5000):
    x = x0
    for k in range(1, limit + 1):
        gx = G(x)
        if np.linalg.norm(gx - x) < tol:
            return k, gx
        x = mixer.update(x, gx)
    return limit, x


def test_depth_zero_is_the_papers_relaxation():
    G = lambda x: 0.5 * x + 1.0  # noqa: E731
    m = AndersonMixer(depth=0, beta=0.4)
    x = np.array([3.0, -1.0])
    np.testing.assert_allclose(m.update(x, G(x)), x + 0.4 * (G(x) - x))


def test_anderson_converges_on_a_linear_map_in_far_fewer_iterations():
    rng = np.random.default_rng(1)
    n = 40
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    M = Q @ np.diag(np.linspace(-0.9, 0.95, n)) @ Q.T  # contraction, spectral radius 0.95
    b = rng.normal(size=n)
    G = lambda x: M @ x + b  # noqa: E731
    exact = np.linalg.solve(np.eye(n) - M, b)
    k_relax, x_relax = iterations(AndersonMixer(depth=0, beta=0.4), G, np.zeros(n))
    k_and, x_and = iterations(AndersonMixer(depth=5, beta=0.4), G, np.zeros(n))
    np.testing.assert_allclose(x_and, exact, atol=1e-8)
    assert k_relax < 5000 and k_and * 4 < k_relax


def test_anderson_solves_a_nonlinear_fixed_point():
    G = lambda x: np.cos(x)  # noqa: E731  x = cos x
    k, x = iterations(AndersonMixer(depth=2, beta=1.0), G, np.array([1.0]))
    assert abs(x[0] - 0.7390851332151607) < 1e-9 and k < 12


SQUARE = Path(__file__).resolve().parents[1] / "cases" / "martin_moyce_square.toml"


def _collapse(overrides, steps, start=None):
    """(state, passes summed) after ``steps`` implicit steps of 2 ms of the square
    column at dx = a/10; ``start`` replaces Stepper._predicted_positions."""
    scene = load_scene(SQUARE, overrides=["numerics.dx=0.0057", *overrides])
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    if start is not None:
        st._predicted_positions = start
    s = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n))
    passes = 0
    for _ in range(steps):
        s, rep = st.step(s, 2e-3)
        passes += rep.iterations
    return s, passes, st, scene


def test_anderson_reaches_the_relaxations_fixed_point_in_fewer_passes():
    """The implicit step with numerics.acceleration = "anderson" converges to the
    state the paper's relaxation converges to (tight tolerance), in fewer passes."""
    tight = ["numerics.tolerance=1e-7", "numerics.max_iterations=200"]
    a, na, *_ = _collapse([*tight, "numerics.acceleration=none"], 15)
    b, nb, *_ = _collapse([*tight, "numerics.acceleration=anderson"], 15)
    u_scale = np.abs(a.velocity).max()
    np.testing.assert_allclose(b.velocity, a.velocity, atol=1e-4 * u_scale)
    np.testing.assert_allclose(b.positions, a.positions, atol=1e-6 * 0.057)
    assert nb * 2 < na, (na, nb)


def test_the_loop_started_at_the_forward_euler_positions_takes_fewer_passes_to_the_same_state():
    """The implicit loop starts at r^n + dt u^n (Stepper._predicted_positions, with no
    accepted step before: _collapse does not call Stepper.after_step). Started
    at r^n instead it reaches the same state (within the loop's tolerance) in more
    passes: the collapsing square column, 20 steps at the default tolerance."""
    a, na, st, scene = _collapse([], 20)
    b, nb, *_ = _collapse([], 20, start=lambda r_n, u_n, dt, a=None: r_n)
    assert na <= 0.8 * nb, (na, nb)
    fluid = st.fluid
    u_scale = np.abs(b.velocity[fluid]).max()
    assert np.abs(a.velocity[fluid] - b.velocity[fluid]).max() < 0.02 * u_scale
    # the fluid's pressure (a wall particle may change between contact-line and gradient
    # row with the first pass's classification)
    dp = np.abs(a.pressure - b.pressure)[fluid] / scene.pressure_scale
    assert dp.max() < 20 * scene.numerics.tolerance, dp.max()


def _stepper():
    scene = load_scene(SQUARE, overrides=[f"numerics.dx={0.057 / 12}"])
    ps = scene_particles(scene)
    return Stepper(scene, ps), ps


def test_the_start_is_exact_for_a_uniform_acceleration_and_keeps_off_the_walls():
    st, ps = _stepper()
    fluid = ps.kind == FLUID
    rng = np.random.default_rng(3)
    u = np.where(fluid[:, None], rng.normal(size=(ps.n, 2)), 0.0)
    a = np.where(fluid[:, None], rng.normal(size=(ps.n, 2)) * 50.0, 0.0)
    dt = 1e-4
    start = st._predicted_positions(ps.positions, u, dt, a)
    exact = ps.positions + dt * u + 0.5 * dt * dt * a  # the motion under a constant a
    # a particle above the bed's dx/2 line ends there; the others at the exact point
    inside = fluid & (exact[:, 1] >= 0.5 * st.dx) & (exact[:, 0] >= 0.5 * st.dx)
    assert inside.sum() > 0.5 * fluid.sum()
    assert np.allclose(start[inside], exact[inside], rtol=0, atol=1e-15)
    assert np.array_equal(start[~fluid], ps.positions[~fluid])
    assert start[fluid].min() >= 0.5 * st.dx - 1e-15
    down = np.where(fluid[:, None], [0.0, -1.0], 0.0)  # straight into the bed
    assert np.allclose(st._predicted_positions(ps.positions, down, 1.0)[fluid, 1].min(), 0.5 * st.dx)


def _taylor_collapse(steps, forward_euler=False):
    """Per step of the collapse of the square column at a/12: the mean distance of
    the Taylor start and of the forward-Euler start from r^{n+1} (nan for the
    first, which has no acceleration yet), and the passes; forward_euler: every
    loop starts from r^n + dt u^n instead."""
    st, ps = _stepper()
    fluid = ps.kind == FLUID
    s, geom = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n)), None
    rows = []
    for _ in range(steps):
        dt = st.time_step(s)
        if forward_euler:
            st.last_acceleration = None
        a = st._loop_acceleration(s)
        new, rep = st.step(s, dt, geom)
        r_end = new.positions[fluid]
        taylor = st._predicted_positions(s.positions, s.velocity, dt, a)[fluid] - r_end
        euler = st._predicted_positions(s.positions, s.velocity, dt)[fluid] - r_end
        rows.append((lengths(taylor).mean() if a is not None else np.nan, lengths(euler).mean(), rep.iterations))
        s, geom = st.after_step(new, rep, dt)
    return np.array(rows)


def test_the_acceleration_start_lands_nearer_the_converged_positions():
    """Over the collapse of a column, the second-order start is much nearer r^{n+1}
    than the forward-Euler one, r^n + dt u^n (the error of that one is O(dt^2), of
    this one O(dt^3)), and the implicit loop takes fewer passes from it."""
    rows = _taylor_collapse(60)
    assert np.isnan(rows[0, 0]) and not np.isnan(rows[1:, 0]).any()  # every step after the first
    assert np.median(rows[1:, 0] / rows[1:, 1]) < 0.3
    assert rows[:, 2].sum() < _taylor_collapse(60, forward_euler=True)[:, 2].sum()


def test_a_step_that_is_not_accepted_leaves_the_start_of_the_next_one():
    st, ps = _stepper()
    s = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n))
    dt = st.time_step(s)
    new, rep = st.step(s, dt)
    assert st._loop_acceleration(new) is None  # not accepted yet
    s1, _ = st.after_step(new, rep, dt)
    a = st._loop_acceleration(s1)
    assert a is not None and np.abs(a[ps.kind == FLUID]).max() > 0
    rejected, _ = st.step(s1, st.time_step(s1))  # (a retry of it would start from a again)
    assert st._loop_acceleration(s1) is a
    restored = Stepper(st.scene, ps)
    restored.restore_solver_state(st.solver_state())
    assert np.array_equal(restored._loop_acceleration(s1), a)
