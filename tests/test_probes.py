"""Tests of sph/probes.py: each probe on a particle set whose answer is known."""
import math

import numpy as np
import pytest

from sph.particles import FLUID, WALL, WALL_IDS, build_particles, scene_particles
from sph.probes import (
    BAND_TOLERANCE,
    GAUGE_KERNEL,
    HEIGHT_MIN_NEIGHBOURS,
    ProbeState,
    kernel_line_integral,
    probe_value,
    probe_values,
)
from sph.scene import Probe, parse_scene

RHO, G = 1000.0, 9.81


def state_of(ps, pressure=None, positions=None, free_surface=None, divergence=None,
             h_over_dx=2.5, kernel="quadratic"):
    pos = ps.positions if positions is None else positions
    n = pos.shape[0]
    return ProbeState(
        positions=pos,
        velocity=np.zeros((n, 2)),
        pressure=np.zeros(n) if pressure is None else pressure,
        kind=ps.kind,
        wall_id=ps.wall_id,
        free_surface=np.zeros(n, bool) if free_surface is None else free_surface,
        dx=ps.dx,
        h=h_over_dx * ps.dx,
        divergence=divergence,
        kernel=kernel,
    )


def subset(ps, keep):
    """The particle set without the particles where ``keep`` is False."""
    return type(ps)(positions=ps.positions[keep], kind=ps.kind[keep],
                    normals=ps.normals[keep], wall_id=ps.wall_id[keep],
                    volumes=ps.volumes[keep], dx=ps.dx)


def append_fluid(ps, points):
    points = np.atleast_2d(np.asarray(points, float))
    m = len(points)
    return type(ps)(positions=np.vstack([ps.positions, points]),
                    kind=np.r_[ps.kind, np.full(m, FLUID, np.int8)],
                    normals=np.vstack([ps.normals, np.zeros((m, 2))]),
                    wall_id=np.r_[ps.wall_id, np.full(m, -1, np.int8)],
                    volumes=np.r_[ps.volumes, np.full(m, ps.dx ** 2)], dx=ps.dx)


# a column [0, L] x [0, H] in a tank 1.0 x 0.6
L, H, DX = 0.4, 0.3, 0.02


@pytest.fixture(scope="module")
def column():
    return build_particles(1.0, 0.6, [((0.0, L), (0.0, H))], DX)


# --------------------------------------------------------------------------- #
# front
# --------------------------------------------------------------------------- #


def test_front_of_column(column):
    assert probe_value(Probe("front", "f"), state_of(column)) == pytest.approx(L - DX / 2, abs=1e-12)


def test_front_follows_the_farthest_fluid_particle(column):
    pos = column.positions.copy()
    i = np.flatnonzero(column.fluid)[7]
    pos[i, 0] = 0.7
    assert probe_value(Probe("front", "f"), state_of(column, positions=pos)) == 0.7


def test_front_ignores_wall_particles(column):
    # the right wall (x = 1.0) is farther than any fluid particle
    assert column.positions[column.wall, 0].max() == pytest.approx(1.0)
    assert probe_value(Probe("front", "f"), state_of(column)) < L


# --------------------------------------------------------------------------- #
# height
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("x", [0.01, 0.2, 0.21, 0.333, L - 0.01])
def test_height_inside_column_reads_column_height(column, x):
    # x = 0.2 lies on a cell boundary (two columns in the band), 0.21 on a centre
    assert probe_value(Probe("height", "h", x=x), state_of(column)) == pytest.approx(H, abs=1e-12)


@pytest.mark.parametrize("x", [L + DX, 0.7, 0.99])
def test_height_beyond_column_is_zero(column, x):
    # only the bed's wall particles are there: they are not fluid
    assert probe_value(Probe("height", "h", x=x), state_of(column)) == 0.0


def test_height_ignores_spray(column):
    st = state_of(append_fluid(column, [[0.21, 0.55]]))  # lone drop above x = 0.21
    assert probe_value(Probe("height", "h", x=0.21), st) == pytest.approx(H, abs=1e-12)
    # a lone drop over the dry bed: no water there
    st = state_of(append_fluid(column, [[0.7, 0.1]]))
    assert probe_value(Probe("height", "h", x=0.7), st) == 0.0
    # a pair of drops: each has one fluid neighbour only
    st = state_of(append_fluid(column, [[0.7, 0.1], [0.7 + DX, 0.1]]))
    assert probe_value(Probe("height", "h", x=0.7), st) == 0.0


def test_height_counts_a_blob_with_enough_neighbours(column):
    # a 2 x 2 blob: every particle has 3 fluid neighbours within h
    assert HEIGHT_MIN_NEIGHBOURS == 3
    blob = [[0.7, 0.1], [0.7 + DX, 0.1], [0.7, 0.1 + DX], [0.7 + DX, 0.1 + DX]]
    st = state_of(append_fluid(column, blob))
    assert probe_value(Probe("height", "h", x=0.7), st) == pytest.approx(0.1 + DX + DX / 2)


def test_height_of_sloped_surface():
    dx = 0.01
    ps = build_particles(1.0, 1.0, [((0.0, 1.0), (0.0, 0.8))], dx)
    x, y = ps.positions.T
    ps = subset(ps, ~(ps.fluid & (y > 0.5 + 0.2 * x)))
    st = state_of(ps)
    for x0 in (0.05, 0.3, 0.555, 0.8, 0.95):
        v = probe_value(Probe("height", "h", x=x0), st)
        assert abs(v - (0.5 + 0.2 * x0)) <= dx, x0


# --------------------------------------------------------------------------- #
# depth
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize("kernel", ["quadratic", "wendland"])
def test_kernel_line_integral_integrates_to_one_and_is_the_kernel_along_a_line(kernel):
    from scipy.integrate import quad

    from sph.kernel import W

    h = 0.05
    assert quad(lambda xi: kernel_line_integral(xi, h, kernel), -h, h, limit=200)[0] == pytest.approx(1.0, abs=1e-8)
    for xi in (0.0, 0.013, 0.04, 0.048):
        along = quad(lambda eta: W(math.hypot(xi, eta), h, kernel)[0], -h, h, points=[0.0], limit=200)[0]
        assert kernel_line_integral(xi, h, kernel) == pytest.approx(along, rel=1e-8, abs=1e-8)
    assert kernel_line_integral(np.array([h, 1.5 * h]), h, kernel) == pytest.approx([0.0, 0.0], abs=0.0)


@pytest.mark.parametrize("x", [0.05, 0.2, 0.21, 0.2137, L - 0.05])
def test_depth_of_a_column_reads_its_height(column, x):
    # at least h = 0.05 inside the column on both sides: cell centre, boundary, in between
    assert probe_value(Probe("depth", "d", x=x), state_of(column)) == pytest.approx(H, abs=1e-12)


def test_depth_beyond_the_column_is_zero(column):
    assert probe_value(Probe("depth", "d", x=0.7), state_of(column)) == 0.0


def test_depth_counts_water_over_an_air_gap_by_its_thickness(column):
    # a sheet 3 dx thick over [0.1, 0.35] at y = 0.45-0.51, an air gap of 0.15 below it
    x, y = np.meshgrid(np.arange(0.1, 0.35 - 1e-9, DX) + DX / 2, np.arange(0.45, 0.51 - 1e-9, DX) + DX / 2)
    st = state_of(append_fluid(column, np.column_stack([x.ravel(), y.ravel()])))
    assert probe_value(Probe("depth", "d", x=0.2137), st) == pytest.approx(H + 3 * DX, abs=1e-12)
    assert probe_value(Probe("height", "h", x=0.21), st) == pytest.approx(0.51, abs=1e-12)  # the surface above


def test_depth_reads_the_line_integral_of_the_particles():
    # the gauge's table of Wbar against the quadrature, on a disordered column
    ps = build_particles(1.0, 0.6, [((0.0, 0.8), (0.0, H))], DX)
    pos = ps.positions.copy()
    pos[ps.fluid] += np.random.default_rng(3).uniform(-0.3 * DX, 0.3 * DX, size=(ps.fluid.sum(), 2))
    h, x0 = 2.5 * DX, 0.4137
    xi = pos[ps.fluid, 0] - x0
    k = np.arange(-5, 6)
    lattice = DX * kernel_line_integral((k + 0.5) * DX - x0 % DX, h, GAUGE_KERNEL).sum()
    exact = DX * DX * kernel_line_integral(xi, h, GAUGE_KERNEL).sum() / lattice
    assert probe_value(Probe("depth", "d", x=x0), state_of(ps, positions=pos)) == pytest.approx(exact, rel=1e-6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_depth_of_a_disordered_column_errs_by_at_most_its_first_order_bound(seed):
    # each particle moved by up to 10% of dx: the reading moves by at most
    # max|dx_i| * sum over a row of dx |Wbar'| (about 2 Wbar(0)) per row of particles,
    # and not at all by the heights of the particles
    ps = build_particles(1.0, 0.6, [((0.0, 0.8), (0.0, H))], DX)
    rng = np.random.default_rng(seed)
    pos = ps.positions.copy()
    shift = rng.uniform(-0.1 * DX, 0.1 * DX, size=(ps.fluid.sum(), 2))
    pos[ps.fluid] += shift
    h = 2.5 * DX
    slope = 2.0 * kernel_line_integral(0.0, h, GAUGE_KERNEL)[()] * 1.1  # the row sum of |Wbar'|, 10% slack
    bound = np.abs(shift[:, 0]).max() * slope * H
    for x0 in (0.2, 0.4137, 0.6):
        v = probe_value(Probe("depth", "d", x=x0), state_of(ps, positions=pos))
        assert abs(v - H) <= bound, (x0, v - H, bound)


# --------------------------------------------------------------------------- #
# wall_pressure
# --------------------------------------------------------------------------- #


def hydrostatic(ps, h_water):
    return RHO * G * (h_water - ps.positions[:, 1])


@pytest.fixture(scope="module")
def zhou_like():
    # dx = 0.005: the ends 0.115 = 23 dx and 0.205 = 41 dx of the band sit on
    # wall particles (19 of them, symmetric about 0.16)
    return build_particles(1.2, 0.6, [((0.0, 0.6), (0.0, 0.3))], 0.005)


def test_right_wall_band_mean_of_linear_field(zhou_like):
    ps = zhou_like
    st = state_of(ps, pressure=hydrostatic(ps, 0.6))
    v = probe_value(Probe("wall_pressure", "w", wall="right", range=(0.115, 0.205)), st)
    assert v == pytest.approx(RHO * G * (0.6 - 0.16), rel=1e-12)
    # the band's particles, counted independently
    on_right = ps.wall_id == WALL_IDS["right"]
    k = np.round(ps.positions[on_right, 1] / 0.005)
    assert np.count_nonzero((k >= 23) & (k <= 41)) == 19


def test_wall_band_exact_mean_when_ends_miss_the_particles():
    # a spacing that does not land on the ends: compare with the exact mean of
    # the selected particles, from the wall lattice y_k = k * height / ny
    length, height, dx = 1.0, 0.6, 0.007
    ps = build_particles(length, height, [((0.0, 0.49), (0.0, 0.294))], dx)
    st = state_of(ps, pressure=hydrostatic(ps, 0.5))
    a, b = 0.115, 0.205
    ny = int(round(height / dx))
    s = height / ny
    k = np.arange(math.ceil(a / s), math.floor(b / s) + 1)
    expected = np.mean(RHO * G * (0.5 - k * s))
    for wall in ("left", "right"):
        v = probe_value(Probe("wall_pressure", "w", wall=wall, range=(a, b)), st)
        assert v == pytest.approx(expected, rel=1e-12)


def test_bottom_wall_band_mean_of_linear_field_in_x(column):
    ps = column
    p = 2000.0 - 1500.0 * ps.positions[:, 0]
    st = state_of(ps, pressure=p)
    v = probe_value(Probe("wall_pressure", "w", wall="bottom", range=(0.1, 0.3)), st)
    assert v == pytest.approx(2000.0 - 1500.0 * 0.2, rel=1e-12)


def test_corners_belong_to_the_bottom_wall(column):
    ps = column
    # p = 1 at the two corners, 0 elsewhere
    corner = (ps.kind == WALL) & (ps.positions[:, 1] == 0.0) & (
        (ps.positions[:, 0] == 0.0) | np.isclose(ps.positions[:, 0], 1.0))
    assert corner.sum() == 2
    st = state_of(ps, pressure=corner.astype(float))
    # left band [0, 3 dx]: y = dx, 2 dx, 3 dx, the corner is not in it
    assert probe_value(Probe("wall_pressure", "w", wall="left", range=(0.0, 3 * DX)), st) == 0.0
    assert probe_value(Probe("wall_pressure", "w", wall="right", range=(0.0, 3 * DX)), st) == 0.0
    # bottom band [0, 3 dx]: x = 0, dx, 2 dx, 3 dx, corner included
    assert probe_value(Probe("wall_pressure", "w", wall="bottom", range=(0.0, 3 * DX)), st) == 0.25


def test_empty_wall_band_is_nan(zhou_like):
    # narrower than the wall spacing and between two particles
    st = state_of(zhou_like, pressure=hydrostatic(zhou_like, 0.6))
    v = probe_value(Probe("wall_pressure", "w", wall="right", range=(0.1160, 0.1180)), st)
    assert math.isnan(v)


def test_band_ends_tolerate_round_off(zhou_like):
    ps = zhou_like
    pos = ps.positions.copy()
    right = np.flatnonzero(ps.wall_id == WALL_IDS["right"])
    k = np.round(pos[right, 1] / 0.005).astype(int)
    # put the end particles a round-off outside the band: still included
    eps = 1e-12
    assert eps < BAND_TOLERANCE * ps.dx
    pos[right[k == 23], 1] = 0.115 - eps
    pos[right[k == 41], 1] = 0.205 + eps
    p = np.where(np.isin(np.arange(ps.n), right[(k == 23) | (k == 41)]), 19.0, 0.0)
    st = state_of(ps, positions=pos, pressure=p)
    v = probe_value(Probe("wall_pressure", "w", wall="right", range=(0.115, 0.205)), st)
    assert v == pytest.approx(2.0)  # (19 + 19) / 19 particles


# --------------------------------------------------------------------------- #
# pressure (Shepard interpolation)
# --------------------------------------------------------------------------- #

A, B, C = 1000.0, 200.0, -500.0


def linear(pos):
    return A + B * pos[:, 0] + C * pos[:, 1]


@pytest.fixture(scope="module")
def full_tank():
    return build_particles(1.0, 1.0, [((0.0, 1.0), (0.0, 1.0))], 0.02)


@pytest.mark.parametrize("kernel", ["quadratic", "wendland"])
@pytest.mark.parametrize("point", [(0.5, 0.5), (0.51, 0.51), (0.31, 0.6)])
def test_pressure_linear_exact_at_lattice_symmetric_points(full_tank, point, kernel):
    # a cell corner or a cell centre, farther than h from the walls: the support is
    # symmetric, so the Shepard weights reproduce linear fields
    st = state_of(full_tank, pressure=linear(full_tank.positions), kernel=kernel)
    v = probe_value(Probe("pressure", "p", x=point[0], y=point[1]), st)
    assert v == pytest.approx(A + B * point[0] + C * point[1], rel=1e-12)


@pytest.mark.parametrize("kernel", ["quadratic", "wendland"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pressure_linear_on_perturbed_lattice(full_tank, seed, kernel):
    # fluid particles moved by up to 0.2 dx: measured error <= 1.4e-3 relative
    # (|grad p| dx / p ~ 1e-2 is the O(dx) scale); asserted at 5e-3
    rng = np.random.default_rng(seed)
    pos = full_tank.positions.copy()
    f = full_tank.fluid
    pos[f] += rng.uniform(-0.2, 0.2, (f.sum(), 2)) * full_tank.dx
    st = state_of(full_tank, positions=pos, pressure=linear(pos), kernel=kernel)
    for x, y in [(0.5, 0.5), (0.33, 0.61), (0.123, 0.777)]:
        v = probe_value(Probe("pressure", "p", x=x, y=y), st)
        exact = A + B * x + C * y
        assert abs(v - exact) <= 5e-3 * abs(exact)


def test_pressure_constant_field_exact_everywhere(full_tank):
    # including points whose support holds wall particles and corners
    rng = np.random.default_rng(3)
    pos = full_tank.positions.copy()
    f = full_tank.fluid
    pos[f] += rng.uniform(-0.3, 0.3, (f.sum(), 2)) * full_tank.dx
    st = state_of(full_tank, positions=pos, pressure=np.full(full_tank.n, 1234.5))
    for x, y in [(0.5, 0.5), (0.0, 0.0), (0.01, 0.37), (1.0, 0.5), (0.77, 0.0)]:
        v = probe_value(Probe("pressure", "p", x=x, y=y), st)
        assert v == pytest.approx(1234.5, rel=1e-13)


def test_pressure_uses_wall_particles(column):
    # on the bed beyond the column: only bed particles are within h
    p = np.where(column.wall, 7.0, 0.0)
    st = state_of(column, pressure=p)
    assert probe_value(Probe("pressure", "p", x=0.8, y=0.01), st) == pytest.approx(7.0)


def test_pressure_in_air_reads_zero(column):
    # above the dry bed, farther than h from every particle: a dry sensor reads the air's 0
    st = state_of(column, pressure=np.ones(column.n))
    assert probe_value(Probe("pressure", "p", x=0.7, y=0.4), st) == 0.0


# --------------------------------------------------------------------------- #
# divergence
# --------------------------------------------------------------------------- #


def test_divergence_mean_over_interior_fluid(column):
    ps = column
    n = ps.n
    rng = np.random.default_rng(0)
    div = rng.uniform(-2.0, 2.0, n)
    surface = np.zeros(n, bool)
    fl = np.flatnonzero(ps.fluid)
    surface[fl[::5]] = True
    div[surface] = 1e6  # excluded: free surface
    div[fl[1::7]] = np.nan  # excluded: undefined
    div[ps.wall] = -1e6  # excluded: walls
    st = state_of(ps, free_surface=surface, divergence=div)
    # interior: no wall and no free-surface particle within h (brute force over all pairs)
    h = st.h
    d = np.linalg.norm(ps.positions[:, None, :] - ps.positions[None, :, :], axis=2)
    close = (d < h) & (d > 0)
    near_wall = (close & ps.wall[None, :]).any(axis=1)
    near_surface = (close & surface[None, :]).any(axis=1)
    interior = ps.fluid & ~surface & np.isfinite(div) & ~near_wall & ~near_surface
    assert 0 < interior.sum() < (ps.fluid & ~surface).sum()
    expected = np.abs(div[interior]).mean()
    assert probe_value(Probe("divergence", "d"), st) == pytest.approx(expected, rel=1e-14)
    # the same with the classes given, as a run gives them
    given = ProbeState(st.positions, st.velocity, st.pressure, st.kind, st.wall_id, st.free_surface, st.dx,
                       st.h, div, interior=interior)
    assert probe_value(Probe("divergence", "d"), given) == pytest.approx(expected, rel=1e-14)


def test_divergence_nan_cases(column):
    st = state_of(column)
    assert math.isnan(probe_value(Probe("divergence", "d"), st))
    st = state_of(column, free_surface=column.fluid.copy(), divergence=np.ones(column.n))
    assert math.isnan(probe_value(Probe("divergence", "d"), st))
    st = state_of(column, divergence=np.full(column.n, np.nan))
    assert math.isnan(probe_value(Probe("divergence", "d"), st))


# --------------------------------------------------------------------------- #
# probe_values: order, errors, a scene's probes, speed
# --------------------------------------------------------------------------- #


def test_values_in_probe_order(column):
    ps = column
    probes = [
        Probe("height", "gauge", x=0.21),
        Probe("front", "front"),
        Probe("divergence", "div"),
        Probe("wall_pressure", "pl", wall="left", range=(0.0, H)),
        Probe("pressure", "p0", x=0.7, y=0.4),
        Probe("height", "dry", x=0.7),
    ]
    st = state_of(ps, pressure=np.ones(ps.n), divergence=np.full(ps.n, -3.0))
    values = probe_values(probes, st)
    assert isinstance(values, list) and len(values) == len(probes)
    assert all(isinstance(v, float) for v in values)
    assert values[:4] == pytest.approx([H, L - DX / 2, 3.0, 1.0])
    assert values[4] == 0.0  # a dry pressure sensor
    assert values[5] == 0.0
    reverse = probe_values(probes[::-1], st)
    np.testing.assert_array_equal(reverse, values[::-1])  # NaN == NaN here
    assert probe_values([], st) == []


def test_unknown_probe_type_raises(column):
    st = state_of(column)
    with pytest.raises(ValueError, match="'velocity'"):
        probe_values([Probe("front", "f"), Probe("velocity", "v")], st)


def test_missing_probe_key_raises(column):
    with pytest.raises(ValueError, match="'x'"):
        probe_value(Probe("height", "h"), state_of(column))


def test_bad_state_raises(column):
    with pytest.raises(ValueError, match="kernel"):
        state_of(column, kernel="gaussian")
    with pytest.raises(ValueError, match="pressure"):
        state_of(column, pressure=np.zeros(3))


def test_scene_probes_on_scene_particles():
    scene = parse_scene({
        "name": "probe_test",
        "fluid": {"density": RHO},
        "tank": {"length": 1.2, "height": 0.6},
        "water": [{"x": [0.0, 0.6], "y": [0.0, 0.3]}],
        "numerics": {"dx": 0.005, "end_time": 1.0},
        "probes": [
            {"type": "front"},
            {"type": "height", "name": "H1", "x": 0.3},
            {"type": "height", "name": "H2", "x": 0.9},
            {"type": "depth", "name": "D1", "x": 0.3},
            {"type": "depth", "name": "D2", "x": 0.9},
            {"type": "wall_pressure", "wall": "left", "range": [0.115, 0.205]},
            {"type": "pressure", "x": 0.3, "y": 0.15},
            {"type": "divergence"},
        ],
    })
    ps = scene_particles(scene)
    p = np.maximum(RHO * G * (0.3 - ps.positions[:, 1]), 0.0)
    st = ProbeState(ps.positions, np.zeros((ps.n, 2)), p, ps.kind, ps.wall_id,
                    np.zeros(ps.n, bool), scene.numerics.dx, scene.numerics.h,
                    divergence=np.zeros(ps.n), kernel=scene.numerics.kernel)
    values = probe_values(scene.probes, st)
    assert values == pytest.approx([0.6 - 0.0025, 0.3, 0.0, 0.3, 0.0, RHO * G * (0.3 - 0.16),
                                    RHO * G * 0.15, 0.0], rel=1e-12, abs=1e-12)
