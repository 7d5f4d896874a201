"""numerics.shift_geometry: the particle shift with the geometry at the step's new
positions ("new", Stepper.shift after the step) or with the step's first pass's
("pass", inside Stepper.step, whose geometry at the shifted positions then serves
the next step: one geometry per step fewer)."""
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


@pytest.mark.parametrize("scheme", ["explicit", "implicit"])
def test_pass_shifts_inside_the_step_with_the_first_pass_geometry(scheme):
    st, ps = _stepper("numerics.shift_geometry=pass", f"numerics.scheme={scheme}")
    assert st.shift_in_step and not st.shifts_after_step
    s, geom = _developed(st, ps)
    assert geom is not None  # carried: the step's geometry is at the shifted positions
    dt = st.time_step(s)
    shifted, rep = st.step(s, dt, geom)
    st.shift_in_step = False  # the same step, unshifted, then shifted with r^n's geometry
    plain, _ = st.step(s, dt, geom)
    st.shift_in_step = True
    expected = st._shifted(plain, geom, dt)
    assert not np.array_equal(expected.positions, plain.positions)  # the shift moved particles
    for name in ("positions", "velocity", "pressure"):
        assert np.array_equal(getattr(shifted, name), getattr(expected, name)), name
    assert st.shift(shifted, rep.geometry, dt) is shifted  # not shifted twice
    kept, carried = st.after_step(shifted, rep, dt)
    assert kept is shifted and carried is rep.geometry
    fresh = st.geometry(shifted.positions)  # the carried geometry is the one at the new positions
    assert np.array_equal(rep.geometry.nb.indices, fresh.nb.indices)
    assert np.array_equal(rep.geometry.ops.psi, fresh.ops.psi, equal_nan=True)
    assert np.array_equal(rep.geometry.free_surface, fresh.free_surface)
    assert np.array_equal(rep.divergence, fresh.ops.divergence(shifted.velocity), equal_nan=True)


def test_with_new_the_particles_are_shifted_after_the_step_and_its_geometry_not_carried():
    st, ps = _stepper()
    assert st.shifts_after_step
    s, geom = _developed(st, ps, steps=3)
    assert geom is None
    dt = st.time_step(s)
    new, rep = st.step(s, dt)
    shifted, carried = st.after_step(new, rep, dt)
    expected = st.shift(new, rep.geometry, dt)
    assert carried is None and not np.array_equal(shifted.positions, new.positions)
    for name in ("positions", "velocity", "pressure"):
        assert np.array_equal(getattr(shifted, name), getattr(expected, name)), name


def test_bad_values_name_the_key_and_what_is_allowed():
    with pytest.raises(SceneError, match=r"numerics\.shift_geometry.*'new'.*'pass'"):
        load_scene(CASES / "martin_moyce_square.toml", overrides=["numerics.shift_geometry=old"])
    with pytest.raises(SceneError, match=r"numerics\.startup_time.*unknown key"):
        load_scene(CASES / "martin_moyce_square.toml", overrides=["numerics.startup_time=0.5"])
