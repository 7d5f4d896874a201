"""The particle shift after a step, with the step's geometry
(Stepper.after_step), and the shift's keys."""
from pathlib import Path

import numpy as np
import pytest

from sph.particles import scene_particles
from sph.scene import SceneError, load_scene
from sph.stepping import State, Stepper

CASES = Path(__file__).resolve().parents[1] / "cases"
A = 0.057  # the square column's side


def _stepper(*extra):
    # the direct solve: two solves of one system agree bit for bit (no kept preconditioner)
    scene = load_scene(CASES / "martin_moyce_square.toml", overrides=[
        f"numerics.dx={A / 10}", "numerics.scheme=explicit", "numerics.preconditioner=direct", *extra])
    ps = scene_particles(scene)
    return Stepper(scene, ps), ps


def _developed(st, ps, steps=15):
    s, geom = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n)), None
    for _ in range(steps):
        dt = st.time_step(s)
        s, rep = st.step(s, dt, geom)
        s, geom = st.after_step(s, rep, dt)
    return s, geom


def test_the_particles_are_shifted_after_the_step_and_its_geometry_not_carried():
    st, ps = _stepper()
    assert st.shifts
    s, geom = _developed(st, ps, steps=3)
    assert geom is None
    dt = st.time_step(s)
    new, rep = st.step(s, dt)
    shifted, carried = st.after_step(new, rep, dt)
    expected = st._shifted(new, rep.geometry, dt)
    assert carried is None and not np.array_equal(shifted.positions, new.positions)
    for name in ("positions", "velocity", "pressure"):
        assert np.array_equal(getattr(shifted, name), getattr(expected, name)), name


def test_bad_values_name_the_key_and_what_is_allowed():
    with pytest.raises(SceneError, match=r"numerics\.startup_time.*unknown key"):
        load_scene(CASES / "martin_moyce_square.toml", overrides=["numerics.startup_time=0.5"])


def test_the_shift_is_tangential_at_the_free_surface_but_pushes_close_pairs_apart():
    """At free-surface particles the shift keeps no normal part, except for the pull
    of neighbours closer than CLOSE_PAIR dx: a particle landing 0.1 dx over the
    surface and the surface particle under it are pushed apart along the normal."""
    from types import SimpleNamespace

    from lattices import block
    from sph.neighbours import find_neighbours
    from sph.shifting import CLOSE_PAIR, shift_vectors

    pos, _, dx = block(10, perturbation=0.1, seed=3)
    top = np.flatnonzero(pos[:, 1] > 1 - dx)  # the top row: the free surface
    landing = pos[top[4]] + [0.0, 0.1 * dx]
    pos = np.vstack([pos, landing])
    n = pos.shape[0]
    fs = np.zeros(n, bool)
    fs[top] = fs[-1] = True
    normal = np.zeros((n, 2))
    normal[fs] = [0.0, 1.0]
    geom = SimpleNamespace(nb=find_neighbours(pos, 2.5 * dx), free_surface=fs, surface_normal=normal)
    velocity = np.tile([1.0, 0.0], (n, 1))
    dr = shift_vectors(geom, velocity, np.ones(n, bool), dt=1e-3, beta=0.05, dx=dx)
    assert dr[-1, 1] > 0 and dr[top[4], 1] < 0  # the pair moves apart, the lander up
    assert abs(dr[-1, 1]) > 10 * abs(dr[-1, 0])
    far = np.setdiff1d(top, [top[4]])
    gaps = np.linalg.norm(pos[far][:, None] - pos[None], axis=2)
    alone = far[np.sort(gaps, axis=1)[:, 1] > CLOSE_PAIR * dx]
    assert alone.size >= 7 and np.all(dr[alone, 1] == 0)  # no close neighbour: tangential
    assert np.any(dr[alone, 0] != 0)


def test_the_implicit_step_ends_on_the_geometry_its_loop_converged_on():
    """The implicit step builds one geometry a pass and hands its last pass's to the
    shift and the divergence diagnostic: the loop has converged, so its pair distances
    are those at r^{n+1} to a hundredth of dx, its free-surface flags those of a fresh
    geometry at r^{n+1} but for at most one particle, and the mean |D(u^{n+1})| it gives
    lies within 1% of the fresh geometry's, over 60 steps of a dam break."""
    scene = load_scene(CASES / "martin_moyce_square.toml", overrides=[f"numerics.dx={A / 10}"])
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    assert st.implicit
    built = []
    build = st.geometry
    st.geometry = lambda *args, **kwargs: built.append(1) or build(*args, **kwargs)
    s, geom = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n)), None
    dx = scene.numerics.dx
    for _ in range(60):
        dt = st.time_step(s)
        built.clear()
        new, rep = st.step(s, dt, geom)
        assert len(built) == rep.iterations
        nb = rep.geometry.nb
        i = np.repeat(np.arange(nb.n), nb.counts())
        r_new = np.linalg.norm(new.positions[i] - new.positions[nb.indices], axis=1)
        assert np.max(np.abs(r_new - nb.r)) < 0.01 * dx
        at_new = build(new.positions)
        # the loop's classification (its first pass's, at O(dt^3) from r^{n+1}): a flag
        # can differ only for a particle at a detection threshold
        assert np.sum(at_new.free_surface != rep.geometry.free_surface) <= 1
        fresh = at_new.ops.divergence(new.velocity)
        rows = st.fluid & np.isfinite(fresh) & np.isfinite(rep.divergence)
        ratio = np.mean(np.abs(rep.divergence[rows])) / np.mean(np.abs(fresh[rows]))
        assert abs(ratio - 1.0) < 0.01, ratio
        s, geom = st.after_step(new, rep, dt)


def _lattice_over_a_bed(dx=0.05, columns=30, rows=8):
    """A fluid lattice with its first row dx/2 over a bed layer at spacing dx (the
    solver's wall layer), wall normals up; returns positions, fluid mask, normals."""
    xs = (np.arange(columns) + 0.5) * dx
    fluid = np.array([(x, (j + 0.5) * dx) for j in range(rows) for x in xs])
    bed = np.column_stack([np.arange(-3, columns + 3) * dx + 0.5 * dx, np.zeros(columns + 6)])
    pos = np.vstack([fluid, bed])
    is_fluid = np.r_[np.ones(len(fluid), bool), np.zeros(len(bed), bool)]
    normals = np.zeros_like(pos)
    normals[~is_fluid] = [0.0, 1.0]
    return pos, is_fluid, normals


def test_the_velocity_correction_sees_no_shear_at_a_free_slip_wall():
    """A uniform flow along a free-slip bed: the wall particles carry the fluid's
    tangential velocity and their own normal one (free_slip_wall_velocity), so a shift
    changes no velocity. With the walls' own (zero) velocity the gradient holds a
    shear of order |u| / dx and the correction changes u next to the bed."""
    from types import SimpleNamespace

    from sph.neighbours import find_neighbours
    from sph.operators import build_operators
    from sph.shifting import free_slip_wall_velocity, taylor_correct

    dx = 0.05
    pos, fluid, normals = _lattice_over_a_bed(dx)
    n = len(pos)
    nb = find_neighbours(pos, 2.5 * dx)
    ops = build_operators(nb, np.full(n, dx * dx))
    w = np.maximum(0.0, 1.0 - nb.r / (2.5 * dx)) ** 2
    geom = SimpleNamespace(nb=nb, ops=ops, w=w)
    u = np.where(fluid[:, None], [[2.0, 0.0]], [[0.0, 0.0]])
    slip = free_slip_wall_velocity(geom, u, fluid, normals, np.zeros((n, 2)))
    wet = ~fluid & (pos[:, 0] > 0) & (pos[:, 0] < 30 * dx)
    assert np.allclose(slip[wet], [2.0, 0.0]) and np.array_equal(slip[fluid], u[fluid])
    dr = np.where(fluid[:, None], [[0.0, 0.1 * dx]], 0.0)
    first = fluid & (np.abs(pos[:, 1] - 0.5 * dx) < 1e-9) & (pos[:, 0] > 3 * dx) & (pos[:, 0] < 27 * dx)
    corrected = taylor_correct(geom, slip, dr)
    assert np.allclose(corrected[first], [2.0, 0.0], atol=1e-9)
    sheared = taylor_correct(geom, u, dr, bounded=False)
    assert np.all(sheared[first, 0] > 2.0 + 0.05)
