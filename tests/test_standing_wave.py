"""A standing wave in the still-water tank against linear theory (docs/method.md section 6).

The first sloshing mode of a tank of length L and depth H has the potential
phi = B cosh(k y) cos(k x) cos(omega t), k = pi / L, omega^2 = g k tanh(k H). Started
from its velocity at a flat surface, the depth-mean horizontal velocity at mid-tank
changes sign at T/4 and 3T/4 (T = 2 pi / omega). The flow is slow (about 0.01
sqrt(g H)), so the implicit loop stops at its first pass in almost every step: the
step must carry the whole of that pass's acceleration.
"""
from pathlib import Path

import numpy as np
import pytest

from sph.particles import FLUID, scene_particles
from sph.scene import load_scene
from sph.stepping import State, Stepper

CASES = Path(__file__).resolve().parents[1] / "cases"
L, H, G = 1.0, 0.5, 9.81  # cases/hydrostatic_tank.toml
K = np.pi / L
OMEGA = np.sqrt(G * K * np.tanh(K * H))
PERIOD = 2.0 * np.pi / OMEGA
AMPLITUDE = 0.02  # B k [m/s]: the surface moves by about 0.35 dx at dx = H/20


def sloshing(scheme, periods):
    """(times, mid-tank mean u, passes per step) of the first mode at dx = H/20."""
    scene = load_scene(CASES / "hydrostatic_tank.toml",
                       overrides=["numerics.dx=0.025", f'numerics.scheme="{scheme}"'])
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    fluid = ps.kind == FLUID
    x, y = ps.positions[:, 0], ps.positions[:, 1]
    u = np.zeros((ps.n, 2))
    u[fluid, 0] = -AMPLITUDE * np.cosh(K * y[fluid]) * np.sin(K * x[fluid]) / np.cosh(K * H)
    u[fluid, 1] = AMPLITUDE * np.sinh(K * y[fluid]) * np.cos(K * x[fluid]) / np.cosh(K * H)
    p = np.where(fluid, 1000.0 * G * (H - y), 0.0)
    state = State(ps.positions.copy(), u, p)
    mid = fluid & (np.abs(x - 0.5 * L) < 0.1)
    times, mean_u, passes = [0.0], [u[mid, 0].mean()], []
    geom = None
    while state.time < periods * PERIOD:
        dt = st.time_step(state)
        state, report = st.step(state, dt, geom)
        state, geom = st.after_step(state, report, dt)
        times.append(state.time)
        mean_u.append(state.velocity[mid, 0].mean())
        passes.append(report.iterations)
    return np.array(times), np.array(mean_u), np.array(passes)


def zero_crossings(t, v):
    i = np.flatnonzero(np.sign(v[:-1]) != np.sign(v[1:]))
    return t[i] - v[i] * (t[i + 1] - t[i]) / (v[i + 1] - v[i])


@pytest.mark.parametrize("scheme", ["implicit", "explicit"])
def test_the_first_sloshing_mode_keeps_the_linear_theory_period(scheme):
    t, u, passes = sloshing(scheme, 0.8)
    if scheme == "implicit":
        assert np.mean(passes == 1) > 0.9  # the case this guards: a loop stopped at its first pass
    crossings = zero_crossings(t, u) / PERIOD
    assert crossings.size == 2, crossings
    np.testing.assert_allclose(crossings, [0.25, 0.75], rtol=0.03)
    # the wave keeps its amplitude over half a period (the velocity reversed at T/2)
    reversed_peak = u[(t > 0.25 * PERIOD) & (t < 0.75 * PERIOD)].max()
    assert 0.9 < reversed_peak / -u[0] < 1.1
