"""The three guards of a surge impact: the bounded Taylor correction after shifting, the
free-surface lopsidedness relative to a full support, and a wall guard that does
not reflect a held particle."""
from pathlib import Path

import numpy as np

from sph.geometry import GeometryParams, build_geometry
from sph.kernel import _kernel_arrays, kernel_code
from sph.operators import build_operators
from sph.particles import FLUID, WALL, build_particles, scene_particles
from sph.scene import load_scene
from sph.shifting import taylor_correct
from sph.stepping import Stepper
from sph.surface import SurfaceThresholds, free_surface, kernel_moments, self_weight

CASES = Path(__file__).resolve().parents[1] / "cases"
DX = 0.05


def _block(n=16, disorder=0.1, seed=0):
    ps = build_particles(2.0, 1.5, [((0.0, n * DX), (0.0, n * DX))], DX)
    rng = np.random.default_rng(seed)
    pos = ps.positions + np.where(ps.kind[:, None] == FLUID, disorder * DX * rng.uniform(-1, 1, (ps.n, 2)), 0.0)
    geom = build_geometry(pos, ps.kind, ps.volumes, ps.normals, GeometryParams(h=2.5 * DX, h_over_dx=2.5))
    return ps, pos, geom


def test_bounded_taylor_correction_is_exact_on_a_linear_field_inside_the_fluid():
    ps, pos, geom = _block()
    f = 2.0 + 3.0 * pos[:, 0] - 1.5 * pos[:, 1]
    rng = np.random.default_rng(1)
    dr = np.where(ps.kind[:, None] == FLUID, 0.1 * DX * rng.uniform(-1, 1, (ps.n, 2)), 0.0)
    inside = (ps.kind == FLUID) & ~geom.free_surface & geom.ops.valid_gradient
    exact = 2.0 + 3.0 * (pos + dr)[:, 0] - 1.5 * (pos + dr)[:, 1]
    np.testing.assert_allclose(taylor_correct(geom, f, dr)[inside], exact[inside], rtol=1e-10, atol=1e-10)


def test_taylor_correction_of_a_vector_field_is_that_of_each_component():
    # one sweep for every component (u_x, u_y, p after a shift): each column exactly as
    # if corrected alone, with and without the bound, NaN gradients taken as zero
    ps, pos, geom = _block()
    rng = np.random.default_rng(2)
    fields = np.column_stack([np.sin(3 * pos[:, 0]), pos[:, 1] ** 2, rng.standard_normal(ps.n)])
    dr = 0.1 * DX * rng.uniform(-1, 1, (ps.n, 2))
    assert not geom.ops.valid_gradient.all()  # rows whose gradient is undefined are in the test
    for bounded in (True, False):
        together = taylor_correct(geom, fields, dr, bounded=bounded)
        assert together.shape == fields.shape
        for c in range(3):
            alone = taylor_correct(geom, np.ascontiguousarray(fields[:, c]), dr, bounded=bounded)
            assert np.array_equal(together[:, c], alone)
            assert np.all(np.isfinite(alone))
    # the unbounded correction is f + dr . G(f) with the operators' own gradient, bit for bit
    for c in range(3):
        g = geom.ops.gradient(fields[:, c])
        g[~np.isfinite(g)] = 0.0
        expected = fields[:, c] + (dr[:, 0] * g[:, 0] + dr[:, 1] * g[:, 1])
        assert np.array_equal(taylor_correct(geom, np.ascontiguousarray(fields[:, c]), dr, bounded=False), expected)


def test_bounded_taylor_correction_makes_no_new_extremum():
    # an outlier (a spike at one particle) shifted away from its neighbours grows
    # with the unbounded correction (the amplification of the surge tip) and is held
    # within its neighbourhood's range with the bound
    ps, pos, geom = _block()
    f = np.zeros(ps.n)
    i = int(np.argmin(np.linalg.norm(pos - [8 * DX, 8 * DX], axis=1) + 1e9 * (ps.kind != FLUID)))
    f[i] = 1.0
    rows = geom.nb.offsets
    # G_i(f) = -f_i sum_j g_ij: a shift against sum_j g_ij multiplies f_i by 1 + 0.15 dx |sum_j g_ij|
    grad = geom.ops.gradient(f)[i]
    dr = np.zeros((ps.n, 2))
    dr[i] = 0.15 * DX * grad / np.linalg.norm(grad)
    free = taylor_correct(geom, f, dr, bounded=False)
    held = taylor_correct(geom, f, dr)
    lo = np.array([min(f[j], f[geom.nb.indices[rows[j]:rows[j + 1]]].min(initial=f[j])) for j in range(ps.n)])
    hi = np.array([max(f[j], f[geom.nb.indices[rows[j]:rows[j + 1]]].max(initial=f[j])) for j in range(ps.n)])
    assert np.all(held >= lo - 1e-12) and np.all(held <= hi + 1e-12)
    assert np.any((free < lo - 1e-6) | (free > hi + 1e-6))  # the unbounded one does make one


def test_lopsidedness_does_not_grow_with_the_packing():
    # criterion (b) alone: an over-packed support (every volume x 5, kernel sums
    # 2-5 as in the corner pile) flags the same particles as the normal packing
    ps, pos, _ = _block(disorder=0.3)
    params = GeometryParams(h=2.5 * DX, h_over_dx=2.5)
    geom = build_geometry(pos, ps.kind, ps.volumes, ps.normals, params)
    only_b = SurfaceThresholds(kernel_sum=-1.0, b2_norm=np.inf)
    w, _ = _kernel_arrays(geom.nb.r, params.h, kernel_code("quadratic"))
    fluid = ps.kind == FLUID

    def flags(volumes):
        ops = build_operators(geom.nb, volumes)
        return free_surface(geom.nb, ops, np.ones(ps.n, bool), volumes, w, fluid, only_b, params.h, "quadratic")[0]

    normal, packed = flags(ps.volumes), flags(5.0 * ps.volumes)
    ksum = kernel_moments(geom.nb.offsets, geom.nb.indices, w, geom.nb.e, ps.volumes,
                          self_weight(params.h, "quadratic"))[0]
    full = fluid & (ksum >= 1.0)  # a full support at the normal packing (self included)
    assert normal.any() and full.sum() > 50
    assert np.array_equal(normal[full], packed[full])


def test_the_wall_guard_stops_a_held_particle_without_reflecting_it():
    scene = load_scene(CASES / "zhou_1999.toml", overrides=["numerics.dx=0.05"])
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    i = int(np.nonzero(ps.kind == FLUID)[0][0])
    r_n = ps.positions.copy()
    margin = st.margin
    r_n[i] = [1.0, margin]  # on the bed's guard line
    u_n = np.zeros((ps.n, 2))
    u_n[i] = [2.0, -3.0]  # into the bed
    u = u_n.copy()
    u[i] = [2.0, -3.5]
    dt = 1e-3
    u_new, held, target = st._guard(r_n, u_n, u, dt)
    assert held[i, 1] and not held[i, 0]
    assert u_new[i, 1] == 0.0  # stopped: the old formula gave +3 (a mirror bounce)
    assert u_new[i, 0] == 2.0
    assert target[i, 1] == margin
    assert not held[ps.kind == WALL].any()
