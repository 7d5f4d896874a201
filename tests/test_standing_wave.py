"""The first sloshing mode of the still-water tank against linear theory
(docs/validation/standing_wave.py, docs/method.md section 6).

The flow is slow (0.02 m/s, about 0.01 sqrt(g H)), so the implicit loop stops at its
first pass in almost every step: the step must carry the whole of that pass's
acceleration, or the mode swings 1/sqrt(relaxation.position) times too slowly.
"""
import numpy as np
import pytest

from benchmark_modules import load as load_script
from sph import validation as V


def test_the_first_mode_velocity_is_the_potential_flow_of_linear_theory():
    length, depth = 1.0, 0.5
    k, omega, period = V.sloshing_mode(length, depth, 9.81)
    assert omega**2 == pytest.approx(9.81 * k * np.tanh(k * depth)) and period == pytest.approx(2 * np.pi / omega)
    x, y = np.meshgrid(np.linspace(0.0, length, 41), np.linspace(0.0, depth, 21))
    r = np.column_stack([x.ravel(), y.ravel()])
    u = V.sloshing_velocity(r, length, depth, 0.02)
    walls, bed = (r[:, 0] == 0.0) | (r[:, 0] == length), r[:, 1] == 0.0
    assert np.abs(u[walls, 0]).max() < 1e-15 and np.abs(u[bed, 1]).max() < 1e-15  # no flow through them
    top_middle = (r[:, 1] == depth) & (r[:, 0] == 0.5 * length)
    assert u[top_middle, 0] == pytest.approx(-0.02)
    h = 1e-6  # divergence-free: d(u)/dx + d(v)/dy = 0 (central differences)
    dudx = (V.sloshing_velocity(r + [h, 0], length, depth, 0.02)[:, 0]
            - V.sloshing_velocity(r - [h, 0], length, depth, 0.02)[:, 0]) / (2 * h)
    dvdy = (V.sloshing_velocity(r + [0, h], length, depth, 0.02)[:, 1]
            - V.sloshing_velocity(r - [0, h], length, depth, 0.02)[:, 1]) / (2 * h)
    assert np.abs(dudx + dvdy).max() < 1e-8


def test_zero_crossings_are_interpolated():
    t = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(V.zero_crossings(t, np.cos(2 * np.pi * t)), [0.25, 0.75], atol=1e-4)


@pytest.mark.parametrize("scheme", ["implicit", "explicit"])
def test_the_first_sloshing_mode_keeps_the_linear_theory_period(scheme):
    script = load_script("standing_wave.py", folder="docs/validation")
    t, u, passes, period = script.sloshing(0.025, scheme, 0.8, 0.02)
    if scheme == "implicit":
        assert np.mean(passes == 1) > 0.9  # the case this guards: a loop stopped at its first pass
    crossings, reversed_peak = script.measures(t, u, period)
    np.testing.assert_allclose(crossings, [1.0, 3.0], rtol=0.03)
    assert 0.9 < reversed_peak < 1.1  # the wave keeps its amplitude over half a period


def test_the_theory_is_that_of_the_depth_the_particles_fill():
    """At a dx that does not divide the depth the lattice fills whole spacings (0.51 m of
    0.5 at dx = 0.03): the mode's velocity, pressure and period are those of that depth."""
    script = load_script("standing_wave.py", folder="docs/validation")
    from sph.scene import load_scene

    scene = load_scene(script.SCENE, overrides=["numerics.dx=0.03", "numerics.threads=1"])
    *_, period = script.free_oscillation(scene, 0.0, 0.02)
    assert period == pytest.approx(V.sloshing_mode(scene.tank.length, 17 * 0.03, 9.81)[2], rel=1e-12)
    assert period != pytest.approx(V.sloshing_mode(scene.tank.length, 0.5, 9.81)[2], rel=1e-4)


def test_spheric_tanks_free_period_is_longer_than_linear_theory_by_less_than_its_first_order_error():
    """docs/validation/spheric.py's free oscillation at its coarsest dx (10 rows, which fill
    90 mm of the case's 93): the depth is the lattice's, and the period exceeds linear
    theory in that depth by a first-order error below 0.6 dx/h (the study measures
    0.3-0.45 dx/h from 10 to 50 rows)."""
    script = load_script("spheric.py", folder="docs/validation")
    depth, period, theory, _ = script.free_period(0.009, 1.2)
    assert depth == pytest.approx(0.090) and theory == pytest.approx(V.sloshing_mode(0.9, 0.090, 9.81)[2])
    assert 0.0 < period / theory - 1.0 < 0.6 * 0.009 / depth
