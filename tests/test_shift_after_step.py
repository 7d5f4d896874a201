"""The particle shift after a step, with the geometry at the step's new positions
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
    expected = st.shift(new, rep.geometry, dt)
    assert carried is None and not np.array_equal(shifted.positions, new.positions)
    for name in ("positions", "velocity", "pressure"):
        assert np.array_equal(getattr(shifted, name), getattr(expected, name)), name


def test_bad_values_name_the_key_and_what_is_allowed():
    with pytest.raises(SceneError, match=r"numerics\.startup_time.*unknown key"):
        load_scene(CASES / "martin_moyce_square.toml", overrides=["numerics.startup_time=0.5"])
