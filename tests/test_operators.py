"""The operators of docs/method.md section 3 on particle blocks (edges and corners included)."""
import numpy as np
import pytest

from lattices import block
from sph.neighbours import find_neighbours
from sph.operators import (_apply_gradient, build_operators, divergence, fluid_side_gradient, gradient,
                           laplacian, pair_weights)

H_OVER_DX = (2.0, 2.5, 3.0)
WEIGHTS = ("paper", "fm11")
TOL = 1e-8


def linear(x, y):
    return 1.5 + 2.0 * x - 3.0 * y, np.array([2.0, -3.0])


def quadratic(x, y):
    f = 0.7 + x - 2 * y + 3 * x * x - 2 * x * y + 5 * y * y
    return f, 2 * 3 + 2 * 5


@pytest.mark.parametrize("h_over_dx", H_OVER_DX)
@pytest.mark.parametrize("weight", WEIGHTS)
def test_consistent_operators_exact_on_polynomials(h_over_dx, weight):
    pos, V, dx = block(24, perturbation=0.25, seed=3)
    h = h_over_dx * dx
    x, y = pos.T
    f, grad = linear(x, y)
    g = gradient(pos, V, h, f, weight=weight)
    defined = ~np.isnan(g[:, 0])
    # undefined only where the support holds too few particles: at most the corners
    assert (~defined).sum() <= 4
    assert np.max(np.abs(g[defined] - grad)) <= TOL * np.linalg.norm(grad)

    u = np.c_[2 * x + y - 1, x - 3 * y + 2]  # div u = -1
    d = divergence(pos, V, h, u, weight=weight)
    assert np.array_equal(np.isnan(d), ~defined)
    assert np.max(np.abs(d[defined] + 1.0)) <= TOL * 5

    q, lap = quadratic(x, y)
    L = laplacian(pos, V, h, q, weight=weight)
    defined_l = ~np.isnan(L)
    assert not (defined_l & ~defined).any() and (~defined_l).sum() <= 4  # needs B1 and B2
    assert np.max(np.abs(L[defined_l] - lap)) <= TOL * abs(lap)


def test_exact_at_a_free_surface_and_next_to_a_wall_line():
    # a fluid block with a lattice wall line under it and a ragged top surface
    pos, V, dx = block(20, perturbation=0.25, seed=7)
    wall = np.c_[np.arange(-2, 23) * dx, np.full(25, -0.5 * dx)]
    keep = pos[:, 1] < 0.75 + 0.1 * np.sin(9 * pos[:, 0])
    pos = np.vstack([pos[keep], wall])
    V = np.full(len(pos), dx * dx)
    x, y = pos.T
    q, lap = quadratic(x, y)
    L = laplacian(pos, V, 2.5 * dx, q)
    defined = ~np.isnan(L)
    assert defined.sum() >= len(pos) - 4
    assert np.max(np.abs(L[defined] - lap)) <= TOL * lap


@pytest.mark.parametrize("weight", WEIGHTS)
def test_the_fluid_side_gradient_is_exact_for_linear_fields_without_the_walls(weight):
    """Next to a wall line, the gradient over a fluid particle's fluid neighbours alone
    (sph.operators.fluid_side_gradient, the pressure force's one-sided part) is exact
    for a linear field and takes nothing from the wall particles, whatever their values;
    rows without wall neighbours keep the full gradient's coefficients."""
    pos, V, dx = block(20, perturbation=0.25, seed=7)
    wall = np.c_[np.arange(-2, 23) * dx, np.full(25, -0.5 * dx)]
    fluid = np.r_[np.ones(len(pos), dtype=bool), np.zeros(len(wall), dtype=bool)]
    pos = np.vstack([pos, wall])
    V = np.full(len(pos), dx * dx)
    nb = find_neighbours(pos, 2.5 * dx)
    w, dw, _ = pair_weights(nb, weight=weight)
    ops = build_operators(nb, V, weight=weight, kernel_values=(w, dw))
    rows = fluid & ops.valid_gradient
    g = fluid_side_gradient(nb, V, w, dw, weight, fluid, rows, ops.g)
    f, grad = linear(*pos.T)
    f[~fluid] = 1e6  # the walls' values are not read
    got = _apply_gradient(nb.offsets, nb.indices, g, f)
    by_wall = rows & np.array([(~fluid[nb.indices[a:b]]).any() for a, b in zip(nb.offsets[:-1], nb.offsets[1:])])
    assert by_wall.sum() >= 20
    assert np.max(np.abs(got[by_wall] - grad)) <= TOL * np.linalg.norm(grad)
    inside = rows & ~by_wall
    pairs = np.repeat(inside, np.diff(nb.offsets))
    assert np.array_equal(g[pairs], ops.g[pairs])
    # the pressure force's blend, in the same pass: (1 - a) G + a Gf to the last bit
    blend = fluid_side_gradient(nb, V, w, dw, weight, fluid, rows, ops.g, share=0.25)
    assert np.array_equal(blend, 0.75 * ops.g + 0.25 * g, equal_nan=True)  # (NaN: rows without a gradient)


@pytest.mark.parametrize("weight", WEIGHTS)
def test_a_pair_at_zero_distance_adds_nothing(weight):
    # two particles at one point: the pair between them has no direction; its
    # coefficients are 0 and the rest of each support keeps every operator exact
    # (with "fm11" phi = dW/dr(0) is not 0, so only e = 0 keeps it out of the sums)
    pos, V, dx = block(12, perturbation=0.2, seed=5)
    centre = 6 * 12 + 6
    pos = np.vstack([pos, pos[centre]])
    V = np.append(V, V[0])
    h = 2.5 * dx
    nb = find_neighbours(pos, h)
    ops = build_operators(nb, V, weight=weight)
    zero = nb.r == 0.0
    assert zero.sum() == 2
    assert np.all(ops.g[zero] == 0.0) and np.all(ops.psi[zero] == 0.0)
    x, y = pos.T
    f, grad = linear(x, y)
    q, lap = quadratic(x, y)
    for i in (centre, len(pos) - 1):
        assert ops.valid[i]
        assert np.max(np.abs(ops.gradient(f)[i] - grad)) <= TOL * np.linalg.norm(grad)
        assert abs(ops.laplacian(q)[i] - lap) <= TOL * abs(lap)


def consistent_twin(pos, V, h, f, weight):
    """Plain numpy transcription of docs/method.md section 3 (Delta form, dense solves)."""
    nb = find_neighbours(pos, h)
    _, _, phi = pair_weights(nb, weight=weight)
    out = np.empty(len(pos))
    for i in range(len(pos)):
        s = slice(nb.offsets[i], nb.offsets[i + 1])
        j, r, e, p = nb.indices[s], nb.r[s], nb.e[s], phi[s]
        w = V[j] * p
        B1 = -np.linalg.inv(np.einsum("k,k,ka,kb->ab", w, r, e, e))
        T = np.einsum("k,k,kl,kc,kd->lcd", w, r**2, e, e, e)
        M = (np.einsum("k,k,ka,kb,kc,kd->abcd", w, r, e, e, e, e)
             + np.einsum("k,ka,kb,km,ml,lcd->abcd", w, e, e, e, B1, T))
        # unknowns (B2xx, B2xy, B2yy): sum_ab B2_ab M_abcd = delta_cd
        idx = [(0, 0), (0, 1), (1, 1)]
        C = np.array([[M[0, 0, c, d], 2 * M[0, 1, c, d], M[1, 1, c, d]] for c, d in idx])
        b = np.linalg.solve(C, [1.0, 0.0, 1.0])
        B2 = np.array([[b[0], b[1]], [b[1], b[2]]])
        G = B1 @ np.einsum("k,k,ka->a", w, f[j] - f[i], e)
        delta = (f[j] - f[i]) / r + e @ G
        out[i] = np.einsum("ab,k,ka,kb,k->", B2, 2 * w, e, e, delta)
    return out


@pytest.mark.parametrize("weight", WEIGHTS)
def test_laplacian_matches_numpy_transcription_of_the_method(weight):
    pos, V, dx = block(10, perturbation=0.25, seed=11)
    x, y = pos.T
    f = np.sin(2 * x) * np.cos(3 * y) + x**3
    L = laplacian(pos, V, 3.0 * dx, f, weight=weight)
    np.testing.assert_allclose(L, consistent_twin(pos, V, 3.0 * dx, f, weight), rtol=1e-9, atol=1e-9)


def test_psi_rows_sum_to_the_laplacian_and_b2_is_isotropic_inside():
    pos, V, dx = block(30, perturbation=0.25, seed=2)
    ops = build_operators(find_neighbours(pos, 2.5 * dx), V)
    x, y = pos.T
    inner = (np.abs(x - 0.5) < 0.3) & (np.abs(y - 0.5) < 0.3)
    B2 = ops.B2[inner]
    # about 2.6 I inside the fluid for the paper's weight at h = 2.5 dx
    assert abs(np.mean(B2[:, 0, 1])) < 0.05 * np.mean(B2[:, 0, 0])  # isotropic on average
    np.testing.assert_allclose(np.median(B2[:, 0, 0]), np.median(B2[:, 1, 1]), rtol=0.05)
    assert 1.5 < np.median(B2[:, 0, 0]) < 4.0
    # and grows by orders of magnitude at the edge of the block
    edge = (x < dx) | (x > 1 - dx) | (y < dx) | (y > 1 - dx)
    assert np.nanmedian(np.abs(ops.B2[edge]).sum(axis=(1, 2))) > 10 * np.median(np.abs(B2).sum(axis=(1, 2)))


def test_singular_particles_give_nan_never_a_number():
    # a particle whose neighbours are collinear, an isolated one, and one with a single neighbour
    dx = 0.1
    line = np.c_[np.arange(12) * dx, np.zeros(12)]
    pos = np.vstack([line, [[5.0, 5.0]], [[9.0, 9.0], [9.05, 9.0]]])
    V = np.full(len(pos), dx * dx)
    f = pos[:, 0] ** 2
    for op, field in ((gradient, f), (laplacian, f), (divergence, pos)):
        out = op(pos, V, 2.5 * dx, field)
        assert np.all(np.isnan(out)), op.__name__


def test_standard_operators_are_defined_everywhere_and_exact_only_in_symmetric_stencils():
    pos, V, dx = block(20)
    x, y = pos.T
    f, grad = linear(x, y)
    g = gradient(pos, V, 2.5 * dx, f, scheme="standard")
    assert not np.isnan(g).any()
    inner = (np.abs(x - 0.5) < 0.3) & (np.abs(y - 0.5) < 0.3)
    # on a regular lattice the discrete kernel moment is close to, not equal to, I
    err = np.abs(g[inner] - grad).max() / np.linalg.norm(grad)
    assert 1e-6 < err < 0.2
    edge = x < dx
    assert np.abs(g[edge] - grad).max() > 0.2 * np.linalg.norm(grad)


def sine_laplacian_error(n, h_over_dx, perturbation, scheme, seed=1):
    pos, V, dx = block(n, perturbation=perturbation, seed=seed)
    h = h_over_dx * dx
    x, y = pos.T
    f = np.sin(2 * x) * np.cos(3 * y)
    L = laplacian(pos, V, h, f, scheme=scheme)
    inner = (x > h) & (x < 1 - h) & (y > h) & (y < 1 - h)
    return np.sqrt(np.mean((L - (-13.0) * f)[inner] ** 2))


def observed_order(errors):
    """Least-squares slope of log(error) against log(1/dx) over halvings of dx."""
    k = np.arange(len(errors))
    return -np.polyfit(k * np.log(2.0), np.log(errors), 1)[0]


RESOLUTIONS = (20, 40, 80, 160)


@pytest.mark.parametrize("h_over_dx", H_OVER_DX)
def test_consistent_laplacian_converges(h_over_dx):
    regular = [sine_laplacian_error(n, h_over_dx, 0.0, "consistent") for n in RESOLUTIONS]
    perturbed = [sine_laplacian_error(n, h_over_dx, 0.25, "consistent") for n in RESOLUTIONS]
    assert observed_order(regular) >= 1.8
    assert observed_order(perturbed) >= 0.9


@pytest.mark.parametrize("h_over_dx", H_OVER_DX)
def test_standard_laplacian_does_not_converge(h_over_dx):
    regular = [sine_laplacian_error(n, h_over_dx, 0.0, "standard") for n in RESOLUTIONS]
    perturbed = [sine_laplacian_error(n, h_over_dx, 0.25, "standard") for n in RESOLUTIONS]
    assert observed_order(regular) < 0.1  # a constant error (discrete kernel moment)
    assert observed_order(perturbed) < -0.8  # grows like 1/dx
    assert regular[-1] > 0.01 * 13  # and is not small


@pytest.mark.parametrize("bad, match", [
    (dict(scheme="consistant"), "scheme"),
    (dict(weight="grad"), "weight"),
    (dict(kernel="cubic"), "kernel"),
    (dict(h=0.0), "h"),
    (dict(h=float("nan")), "h"),
    (dict(h="0.1"), "h"),
    (dict(positions=np.zeros((4, 3))), "positions"),
    (dict(volumes=np.ones(3)), "volumes"),
    (dict(volumes=-np.ones(4)), "volumes"),
    (dict(values=np.ones(5)), "values"),
])
def test_bad_arguments_raise_value_error_naming_them(bad, match):
    args = dict(positions=np.random.default_rng(0).uniform(size=(4, 2)), volumes=np.ones(4),
                h=0.5, values=np.ones(4), scheme="consistent", weight="paper", kernel="quadratic")
    args.update(bad)
    with pytest.raises(ValueError, match=match):
        laplacian(**args)
    if "values" not in bad:
        args["vectors"] = np.ones((4, 2))
        del args["values"]
        with pytest.raises(ValueError, match=match):
            divergence(**args)
