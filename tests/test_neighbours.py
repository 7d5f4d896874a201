import numpy as np
import pytest

from sph.neighbours import VerletList, _transposed, find_neighbours, find_pairs


def brute_force(pos, h, active=None):
    """Reference pair set with the same arithmetic as the search: d2 < h^2."""
    n = len(pos)
    active = np.ones(n, bool) if active is None else active
    dx = pos[:, None, 0] - pos[None, :, 0]
    dy = pos[:, None, 1] - pos[None, :, 1]
    close = (dx * dx + dy * dy < h * h) & ~np.eye(n, dtype=bool)
    close &= active[:, None] & active[None, :]
    return {(i, j) for i, j in zip(*np.nonzero(close))}


def pair_set(nb):
    return set(zip(nb.rows().tolist(), nb.indices.tolist()))


@pytest.mark.parametrize("seed", range(4))
def test_random_sets_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = 700
    pos = rng.uniform(-1.0, 2.0, (n, 2)) * rng.uniform(0.2, 1.0, 2)
    h = rng.uniform(0.05, 0.3)
    nb = find_neighbours(pos, h)
    assert pair_set(nb) == brute_force(pos, h)
    assert nb.n_pairs == len(brute_force(pos, h))


def test_identical_positions_and_boundary_distances():
    # lattice with spacing 0.25 and h = 0.5: many pairs at exactly r = h (excluded),
    # duplicated particles at r = 0 (included, e = 0), and pairs just inside h
    c = np.arange(8) * 0.25
    X, Y = np.meshgrid(c, c)
    pos = np.c_[X.ravel(), Y.ravel()]
    pos = np.vstack([pos, pos[:5], pos[10:12] + [0.5 - 1e-12, 0.0]])
    h = 0.5
    nb = find_neighbours(pos, h)
    assert pair_set(nb) == brute_force(pos, h)
    assert np.all(nb.r < h)
    zero = nb.r == 0.0
    assert zero.sum() == 10  # 5 duplicated pairs, both directions
    assert np.all(nb.e[zero] == 0.0)
    np.testing.assert_allclose(np.linalg.norm(nb.e[~zero], axis=1), 1.0, rtol=1e-14)


def test_pair_geometry_and_symmetry():
    rng = np.random.default_rng(5)
    pos = rng.uniform(0, 1, (400, 2))
    nb = find_neighbours(pos, 0.1)
    i, j = nb.rows(), nb.indices
    d = pos[i] - pos[j]
    np.testing.assert_allclose(nb.r, np.linalg.norm(d, axis=1), rtol=1e-15)
    np.testing.assert_allclose(nb.e * nb.r[:, None], d, atol=1e-15)
    assert pair_set(nb) == {(b, a) for a, b in pair_set(nb)}


def test_inactive_particles_are_out_of_every_row():
    rng = np.random.default_rng(2)
    pos = rng.uniform(0, 1, (500, 2))
    active = rng.uniform(size=500) > 0.3
    nb = find_neighbours(pos, 0.12, active)
    assert pair_set(nb) == brute_force(pos, 0.12, active)
    assert np.all(nb.counts()[~active] == 0)
    assert not np.isin(nb.indices, np.nonzero(~active)[0]).any()


def test_sparse_bounding_box_and_degenerate_sets():
    pos = np.array([[0.0, 0.0], [1e6, 1e6], [1e6 + 0.01, 1e6], [0.0, 0.02]])
    nb = find_neighbours(pos, 0.05)
    assert pair_set(nb) == {(0, 3), (3, 0), (1, 2), (2, 1)}
    assert find_neighbours(np.zeros((0, 2)), 0.1).n_pairs == 0
    assert find_neighbours(np.zeros((1, 2)), 0.1).n_pairs == 0


def test_rows_are_deterministic():
    rng = np.random.default_rng(9)
    pos = rng.uniform(0, 1, (2000, 2))
    a, b = find_neighbours(pos, 0.05), find_neighbours(pos, 0.05)
    assert np.array_equal(a.indices, b.indices) and np.array_equal(a.offsets, b.offsets)


@pytest.mark.parametrize("bad, match", [
    (dict(positions=np.zeros((3, 3))), "positions"),
    (dict(positions=np.array([[0.0, np.nan]])), "positions"),
    (dict(h=0.0), "h"),
    (dict(h=-1.0), "h"),
    (dict(active=np.ones(2, bool)), "active"),
])
def test_bad_arguments(bad, match):
    args = dict(positions=np.zeros((4, 2)), h=0.1, active=None)
    args.update(bad)
    with pytest.raises(ValueError, match=match):
        find_neighbours(args["positions"], args["h"], args["active"])


def test_more_particles_than_the_pair_index_holds_is_refused(monkeypatch):
    """The pair lists store j in sph.neighbours.INDEX (int32): a particle count it
    cannot hold is refused with the limit, not wrapped around (here with an int8
    index, so that the test needs 200 particles, not 2^31)."""
    import sph.neighbours as neighbours

    monkeypatch.setattr(neighbours, "INDEX", np.int8)
    pos = np.random.default_rng(3).uniform(0, 1, (200, 2))
    with pytest.raises(ValueError, match="at most 127 particles, got 200"):
        find_neighbours(pos, 0.1)
    assert find_neighbours(pos[:120], 0.1).indices.dtype == np.int8


@pytest.mark.parametrize("subset", ["all", "active", "rows"])
def test_rows_are_sorted_by_neighbour_index(subset):
    # every row filled (a symmetric pattern: sorted by a transpose) or some rows
    # (sorted row by row); the cells give the candidates in another order
    rng = np.random.default_rng(3)
    pos = rng.uniform(0, 1, (1500, 2))
    mask = rng.uniform(size=1500) > 0.3
    active = mask if subset == "active" else None
    rows = mask if subset == "rows" else None
    nb = find_neighbours(pos, 0.06, active, rows)
    expected = {(i, j) for i, j in brute_force(pos, 0.06, active) if rows is None or rows[i]}
    assert pair_set(nb) == expected and nb.n_pairs == len(expected)
    for i in range(nb.n):
        row = nb.indices[nb.offsets[i]:nb.offsets[i + 1]]
        assert np.all(np.diff(row) > 0)


def test_the_transpose_refuses_a_pattern_that_is_not_symmetric():
    # rows 0 -> {1, 2}, 1 -> {0}, 2 -> {}: row 2 has no slot for the pair (0, 2)
    offsets, indices = np.array([0, 2, 3, 3]), np.array([1, 2, 0])
    _, symmetric = _transposed(offsets, indices)
    assert not symmetric
    out, symmetric = _transposed(np.array([0, 2, 3, 4]), np.array([2, 1, 0, 0]))
    assert symmetric and out.tolist() == [1, 2, 0, 0]


def test_find_pairs_gives_the_search_s_pairs_without_their_geometry():
    rng = np.random.default_rng(4)
    pos = rng.uniform(0, 1, (1500, 2))
    active = rng.uniform(size=1500) > 0.2
    for act in (None, active):
        offsets, indices = find_pairs(pos, 0.06, act)
        nb = find_neighbours(pos, 0.06, act)
        assert np.array_equal(offsets, nb.offsets) and np.array_equal(indices, nb.indices)


def assert_same_lists(a, b):
    for name in ("offsets", "indices", "r", "e"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_a_verlet_list_gives_the_search_s_lists_bit_for_bit():
    # a random walk of a lattice: moves below skin/2 reuse the candidates, larger
    # ones search again, and every result is the plain search's (with active masks)
    rng = np.random.default_rng(11)
    dx, h = 0.01, 0.025
    c = np.arange(40) * dx
    pos = np.stack(np.meshgrid(c, c), -1).reshape(-1, 2) + rng.uniform(-0.2, 0.2, (1600, 2)) * dx
    vl = VerletList(0.5 * dx)
    calls = 0
    for step in range(12):
        pos = pos + rng.uniform(-0.04, 0.04, pos.shape) * dx * (10 if step == 6 else 1)
        active = rng.uniform(size=len(pos)) > 0.1 if step % 3 else None
        assert_same_lists(vl.search(pos, h, active), find_neighbours(pos, h, active))
        calls += 1
    assert 2 <= vl.searches < calls  # reused, and searched again after the large move of step 6


def test_a_verlet_list_searches_again_before_a_pair_can_be_missed():
    # two particles approaching each other: each moves by just under skin/2 towards
    # the other, so the pair enters the support without a new search
    vl = VerletList(0.2)
    pos = np.array([[0.0, 0.0], [1.19, 0.0]])  # outside h = 1, inside h + skin (a candidate)
    assert vl.search(pos, 1.0).n_pairs == 0
    moved = pos + np.array([[0.099, 0.0], [-0.099, 0.0]])  # now 0.992 apart
    assert vl.search(moved, 1.0).n_pairs == 2 and vl.searches == 1
    far = pos + np.array([[0.0, 0.0], [-0.3, 0.0]])  # one moved more than skin/2
    assert vl.search(far, 1.0).n_pairs == 2 and vl.searches == 2
    # a pair that was not a candidate (just outside h + skin), both moving by more
    # than skin/2 towards each other (a test against skin instead of skin/2 misses it)
    vl = VerletList(0.2)
    pos = np.array([[0.0, 0.0], [1.2001, 0.0]])
    assert vl.search(pos, 1.0).n_pairs == 0 and vl.candidates[1].size == 0
    closer = pos + np.array([[0.12, 0.0], [-0.12, 0.0]])  # 0.9601 apart
    assert vl.search(closer, 1.0).n_pairs == 2 and vl.searches == 2


def test_pairs_at_the_rounding_edge_are_found():
    # cases found in review: with cells of exactly h, rounding in (x - xmin) / h put a
    # pair closer than h two cells apart; and a pair at the edge of the candidates'
    # radius h + skin was dropped by rounding while each particle moved <= skin/2
    h = 0.1406572052570919
    pos = np.array([[0.11307896685122243, 0.0], [4.614109535078163, 0.0], [4.473452329821072, 0.0]])
    assert pair_set(find_neighbours(pos, h)) == brute_force(pos, h)
    h, skin = 0.5952684105631191, 0.5213816224745349
    ref = np.array([[0.681841419017319, 0.0], [1.7984914520549729, 0.0]])
    now = np.array([[0.9425322302545864, 0.0], [1.5378006408177054, 0.0]])
    vl = VerletList(skin)
    vl.search(ref, h)
    assert_same_lists(vl.search(now, h), find_neighbours(now, h))


def test_verlet_list_arguments():
    with pytest.raises(ValueError, match="skin"):
        VerletList(-0.1)
    vl = VerletList(0.0)
    assert vl.search(np.zeros((2, 2)), 0.1).n_pairs == 2 and vl.searches == 0
    vl = VerletList(0.1)
    vl.search(np.zeros((3, 2)), 0.1)
    with pytest.raises(ValueError, match="active"):
        vl.search(np.zeros((3, 2)), 0.1, np.ones(2, bool))
    with pytest.raises(ValueError, match="positions"):
        vl.search(np.array([[0.0, 0.0], [np.nan, 0.0], [0.0, 0.0]]), 0.1)
    for h in (-0.1, 0.0, np.nan):
        with pytest.raises(ValueError, match="h"):
            vl.search(np.zeros((3, 2)), h)


def test_restricted_counts_and_moments_are_the_full_ones_in_their_rows():
    """count_in and kernel_moments with a row mask (the dry-wall test asks only the
    wall rows): the masked rows are the full computation's, bit for bit; the rest 0."""
    from sph.kernel import W
    from sph.neighbours import count_in
    from sph.surface import kernel_moments

    rng = np.random.default_rng(5)
    pos = rng.uniform(0.0, 1.0, (400, 2))
    nb = find_neighbours(pos, 0.12)
    mask = rng.uniform(size=400) < 0.5
    rows = rng.uniform(size=400) < 0.3
    full = count_in(nb.offsets, nb.indices, mask)
    part = count_in(nb.offsets, nb.indices, mask, rows)
    assert np.array_equal(part[rows], full[rows]) and not part[~rows].any()
    w, vol = W(nb.r, 0.12), rng.uniform(0.5, 1.5, 400)
    for a, b in zip(kernel_moments(nb.offsets, nb.indices, w, nb.e, vol, 3.0),
                    kernel_moments(nb.offsets, nb.indices, w, nb.e, vol, 3.0, rows)):
        assert np.array_equal(b[rows], a[rows]) and not b[~rows].any()
    with pytest.raises(ValueError, match="rows"):
        count_in(nb.offsets, nb.indices, mask, np.nonzero(rows)[0])  # indices, not a mask
    with pytest.raises(ValueError, match="rows"):
        kernel_moments(nb.offsets, nb.indices, w, nb.e, vol, 3.0, rows[:-1])


@pytest.mark.parametrize("skin", [0.0, 0.03])
def test_a_search_of_some_rows_gives_those_rows_of_the_whole_search(skin):
    """rows: only those rows are filled, each with all its active neighbours, the same
    pairs bit for bit as the search of every row (the wall rows for criterion (d));
    the other rows are empty; with a VerletList the same as without."""
    rng = np.random.default_rng(11)
    pos = rng.uniform(0.0, 1.0, (600, 2))
    active = rng.uniform(size=600) > 0.25
    rows = rng.uniform(size=600) > 0.7
    search = VerletList(skin).search
    whole, part = find_neighbours(pos, 0.1, active), search(pos, 0.1, active=active, rows=rows)
    kept = rows & active
    assert np.array_equal(part.counts()[~kept], np.zeros((~kept).sum(), dtype=np.int64))
    for i in np.nonzero(kept)[0]:
        a, b = slice(whole.offsets[i], whole.offsets[i + 1]), slice(part.offsets[i], part.offsets[i + 1])
        assert np.array_equal(whole.indices[a], part.indices[b])
        assert np.array_equal(whole.r[a], part.r[b]) and np.array_equal(whole.e[a], part.e[b])
    # as a geometry calls it (every particle active), after the particles moved within
    # the skin (a Verlet list's kept candidates at new positions)
    moved = pos + 0.004 * rng.uniform(-1, 1, pos.shape)
    whole, part = find_neighbours(moved, 0.1), search(moved, 0.1, rows=rows)
    for i in range(600):
        a, b = slice(whole.offsets[i], whole.offsets[i + 1]), slice(part.offsets[i], part.offsets[i + 1])
        assert np.array_equal(part.indices[b], whole.indices[a] if rows[i] else whole.indices[:0])
        assert np.array_equal(part.r[b], whole.r[a] if rows[i] else whole.r[:0])
    assert search.__self__.searches == (1 if skin else 0)  # the kept candidates served both
    with pytest.raises(ValueError, match="rows"):
        search(pos, 0.1, rows=rows[:-1])
