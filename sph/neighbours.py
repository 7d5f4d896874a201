"""Neighbour search with cell-linked lists (numba), giving CSR pair arrays.

Row i of the result lists every particle j != i with r_ij < h (strict), by
increasing j, with the pair geometry docs/method.md section 2 uses:

    r_ij = |r_i - r_j|,   e_ij = (r_i - r_j) / r_ij   (e_ij = 0 where r_ij = 0).

Particles with ``active[i] == False`` have empty rows and appear in no row:
they are outside the fluid (dry wall particles, docs/method.md section 5 (d)).

:class:`VerletList` gives the same lists from candidate pairs within h + skin,
searched again only when a particle has moved more than skin/2 since the last
search: the passes of an implicit step, and the steps after it, share one search.
"""
from dataclasses import dataclass

import numpy as np
from numba import njit, prange


# the pair lists' neighbour index: 4 bytes a pair less to stream in every pair sweep
# than int64 (2^31 - 1 particles at most)
INDEX = np.int32


@dataclass(frozen=True)
class Neighbours:
    """CSR neighbour lists: pairs of row i are offsets[i]:offsets[i+1]."""

    offsets: np.ndarray  # (N+1,) int64
    indices: np.ndarray  # (M,) int32 (INDEX), j of each pair
    r: np.ndarray  # (M,) float64, r_ij
    e: np.ndarray  # (M, 2) float64, e_ij
    h: float

    @property
    def n(self):
        return self.offsets.shape[0] - 1

    @property
    def n_pairs(self):
        return self.indices.shape[0]

    def counts(self):
        return np.diff(self.offsets)

    def rows(self):
        """i of every pair (the CSR row index expanded)."""
        return np.repeat(np.arange(self.n), self.counts())


@njit(cache=True)
def _sort_into_cells(pos, active, h):
    n = pos.shape[0]
    big = 1e300
    xmin, ymin, xmax, ymax = big, big, -big, -big
    n_active = 0
    for i in range(n):
        if active[i]:
            n_active += 1
            xmin = min(xmin, pos[i, 0])
            xmax = max(xmax, pos[i, 0])
            ymin = min(ymin, pos[i, 1])
            ymax = max(ymax, pos[i, 1])
    if n_active == 0:
        xmin, ymin, xmax, ymax = 0.0, 0.0, 0.0, 0.0
    # a cell no smaller than h keeps the 3 x 3 block of cells sufficient (a hair
    # larger: rounding in (x - xmin) / size put a pair closer than h two cells apart
    # at size = h); grow it where the bounding box is sparse so that the cell array
    # stays O(N)
    size = h * (1.0 + 1e-9)
    while True:
        nx = int((xmax - xmin) / size) + 1
        ny = int((ymax - ymin) / size) + 1
        if nx * ny <= 4 * n_active + 64:
            break
        size *= 1.5
    cell = np.full(n, -1, dtype=np.int64)
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for i in range(n):
        if active[i]:
            cx = min(int((pos[i, 0] - xmin) / size), nx - 1)
            cy = min(int((pos[i, 1] - ymin) / size), ny - 1)
            cell[i] = cx + nx * cy
            start[cell[i] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n_active, dtype=np.int64)
    for i in range(n):  # by increasing i: particles sorted by index within a cell
        if active[i]:
            order[fill[cell[i]]] = i
            fill[cell[i]] += 1
    return cell, start, order, nx, ny


@njit(cache=True, parallel=True)
def _count_pairs(pos, h, cell, start, order, nx, ny, rows):
    n = pos.shape[0]
    h2 = h * h
    counts = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        c = cell[i]
        if c < 0 or not rows[i]:
            continue
        cx, cy = c % nx, c // nx
        m = 0
        xi, yi = pos[i, 0], pos[i, 1]
        for yy in range(max(cy - 1, 0), min(cy + 2, ny)):
            for xx in range(max(cx - 1, 0), min(cx + 2, nx)):
                cc = xx + nx * yy
                for s in range(start[cc], start[cc + 1]):
                    j = order[s]
                    dx = xi - pos[j, 0]
                    dy = yi - pos[j, 1]
                    m += (j != i) & (dx * dx + dy * dy < h2)  # no branch: a third of the tests pass
        counts[i] = m
    return counts


@njit(cache=True, inline="always")
def _write_pair(k, j, dx, dy, d2, indices, r, e):
    """Pair k: neighbour j, r_ij and e_ij from r_i - r_j = (dx, dy), |.|^2 = d2 (one
    place, so that every search computes them alike: VerletList's lists are a search's
    bit for bit)."""
    rij = np.sqrt(d2)
    indices[k] = j
    r[k] = rij
    if rij > 0.0:
        e[k, 0] = dx / rij
        e[k, 1] = dy / rij
    else:
        e[k, 0] = 0.0
        e[k, 1] = 0.0


@njit(cache=True, parallel=True)
def _fill_indices(pos, h, cell, start, order, nx, ny, rows, offsets, indices):
    """The j of the pairs _count_pairs counts, in the order the cells give them. Every
    candidate is written at the row's next slot, which only a pair moves on: a store
    and an add instead of a branch taken a third of the time at random (1.5-1.7x
    faster)."""
    n = pos.shape[0]
    h2 = h * h
    for i in prange(n):
        c = cell[i]
        if c < 0 or not rows[i]:
            continue
        cx, cy = c % nx, c // nx
        k, end = offsets[i], offsets[i + 1]
        xi, yi = pos[i, 0], pos[i, 1]
        for yy in range(max(cy - 1, 0), min(cy + 2, ny)):
            for xx in range(max(cx - 1, 0), min(cx + 2, nx)):
                cc = xx + nx * yy
                for s in range(start[cc], start[cc + 1]):
                    j = order[s]
                    dx = xi - pos[j, 0]
                    dy = yi - pos[j, 1]
                    if k < end:  # (after the row's last pair: past its end)
                        indices[k] = j
                    k += (j != i) & (dx * dx + dy * dy < h2)


@njit(cache=True)
def _transposed(offsets, indices):
    """The rows of a symmetric pattern sorted by increasing j: its transpose, whose
    row j receives the i of the pairs (i, j) by increasing i. One pass; serial."""
    n = offsets.shape[0] - 1
    out = np.empty_like(indices)
    fill = offsets[:-1].copy()
    for i in range(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if fill[j] >= offsets[j + 1]:  # not symmetric: no write past row j
                return out, False
            out[fill[j]] = i
            fill[j] += 1
    return out, True


@njit(cache=True, parallel=True)
def _sort_rows(offsets, indices):
    """Each row sorted by increasing j, in place (insertion: rows are short)."""
    n = offsets.shape[0] - 1
    for i in prange(n):
        lo, hi = offsets[i], offsets[i + 1]
        for k in range(lo + 1, hi):
            j = indices[k]
            m = k
            while m > lo and indices[m - 1] > j:
                indices[m] = indices[m - 1]
                m -= 1
            indices[m] = j


def _rows_mask(rows, active):
    """The rows to fill: ``rows`` (a mask) among the active particles; all active ones
    by default."""
    if rows is None:
        return active
    rows = np.ascontiguousarray(rows, dtype=np.bool_)
    if rows.shape != active.shape:
        raise ValueError(f"rows: expected a mask of shape {active.shape}, got {rows.shape}")
    return rows & active


def _checked(positions, h, active):
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 2:
        raise ValueError(f"positions: expected shape (N, 2), got {pos.shape}")
    if pos.shape[0] > np.iinfo(INDEX).max:
        raise ValueError(f"positions: at most {np.iinfo(INDEX).max} particles, got {pos.shape[0]}")
    if not np.all(np.isfinite(pos)):
        raise ValueError("positions: contain NaN or infinite values")
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"h: must be a positive number, got {h!r}")
    n = pos.shape[0]
    if active is None:
        active = np.ones(n, dtype=np.bool_)
    else:
        active = np.ascontiguousarray(active, dtype=np.bool_)
        if active.shape != (n,):
            raise ValueError(f"active: expected shape ({n},), got {active.shape}")
    return pos, float(h), active


def find_pairs(positions, h, active=None, rows=None):
    """(offsets, indices) of the pairs find_neighbours finds, without r_ij and e_ij
    (the candidates of a VerletList)."""
    pos, h, active = _checked(positions, h, active)
    rows = _rows_mask(rows, active)
    cell, start, order, nx, ny = _sort_into_cells(pos, active, h)
    counts = _count_pairs(pos, h, cell, start, order, nx, ny, rows)
    offsets = np.zeros(pos.shape[0] + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    indices = np.empty(int(offsets[-1]), dtype=INDEX)
    _fill_indices(pos, h, cell, start, order, nx, ny, rows, offsets, indices)
    # each row sorted by increasing j, so that the order of the sums over a row is
    # independent of how it was searched. Every active row filled (rows = active) makes
    # the pattern symmetric (the distance test is: r_i - r_j = -(r_j - r_i) exactly),
    # and its transpose is the sorted rows in one pass
    if np.array_equal(rows, active):
        transposed, symmetric = _transposed(offsets, indices)
        if not symmetric:
            raise RuntimeError("neighbour search: the pair pattern is not symmetric (a bug)")
        return offsets, transposed
    _sort_rows(offsets, indices)
    return offsets, indices


def find_neighbours(positions, h, active=None, rows=None):
    """All pairs (i, j), j != i, with r_ij < h, as :class:`Neighbours`.

    positions: (N, 2) float64; h > 0; active: optional (N,) bool mask, inactive
    particles neither have nor are neighbours; rows: optional (N,) bool mask, only
    these rows are filled (the others empty), with all their active neighbours.
    """
    offsets, indices = find_pairs(positions, h, active, rows)
    m = indices.shape[0]
    r = np.empty(m, dtype=np.float64)
    e = np.empty((m, 2), dtype=np.float64)
    _pair_geometry(offsets, indices, np.ascontiguousarray(positions, dtype=np.float64), r, e)
    return Neighbours(offsets, indices, r, e, float(h))


@njit(cache=True, parallel=True)
def _pair_geometry(offsets, indices, pos, r, e):
    """r_ij and e_ij of every pair (_write_pair)."""
    n = offsets.shape[0] - 1
    for i in prange(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            dx = pos[i, 0] - pos[j, 0]
            dy = pos[i, 1] - pos[j, 1]
            _write_pair(k, j, dx, dy, dx * dx + dy * dy, indices, r, e)


@njit(cache=True, parallel=True)
def _count_within(offsets, indices, pos, h, active, rows, within):
    """Per row in ``rows`` of a candidate list: its active pairs closer than h at
    ``pos``; ``within`` (one flag per candidate) marks them for _fill_within.
    (Storing the flags makes this loop 2x faster as well: it is no longer compiled
    into gathers.)"""
    n = offsets.shape[0] - 1
    h2 = h * h
    counts = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        if not rows[i]:
            continue
        m = 0
        xi, yi = pos[i, 0], pos[i, 1]
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            keep = active[j] & (dx * dx + dy * dy < h2)
            within[k] = keep
            m += keep
        counts[i] = m
    return counts


@njit(cache=True, parallel=True)
def _fill_within(offsets, indices, pos, within, rows, new_offsets, new_indices, r, e):
    """The pairs _count_within flagged, in the candidates' order (r_ij, e_ij: _write_pair)."""
    n = offsets.shape[0] - 1
    for i in prange(n):
        if not rows[i]:
            continue
        m = new_offsets[i]
        xi, yi = pos[i, 0], pos[i, 1]
        for k in range(offsets[i], offsets[i + 1]):
            if within[k]:
                j = indices[k]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                _write_pair(m, j, dx, dy, dx * dx + dy * dy, new_indices, r, e)
                m += 1


@njit(cache=True, parallel=True)
def _largest_move(pos, reference):
    """(max_i |pos_i - reference_i|^2 over the finite ones, how many are not finite)."""
    moved2 = 0.0
    not_finite = 0
    for i in prange(pos.shape[0]):
        dx = pos[i, 0] - reference[i, 0]
        dy = pos[i, 1] - reference[i, 1]
        d2 = dx * dx + dy * dy
        if np.isfinite(d2):
            moved2 = max(moved2, d2)
        else:
            not_finite += 1
    return moved2, not_finite


class VerletList:
    """Neighbour lists with a skin: ``search(positions, h, active, rows)`` gives what
    find_neighbours(positions, h, active, rows) gives, pair for pair, from the candidate
    pairs within h + skin of the positions of its last real search. A pair closer
    than h now was closer than h + skin then while no particle has moved more than
    skin/2, so the candidates are searched again only when one has (or when h, the
    particle count or the candidates' own active set would not cover the request).

    skin = 0 searches every time. ``searches`` counts the real searches. The
    displacement allowed is skin/2 less a relative 1e-6, so that rounding in the
    distances cannot drop a pair at the edge of the candidates' radius."""

    MARGIN = 1e-6  # relative, on the allowed displacement

    def __init__(self, skin):
        if not (np.isfinite(skin) and skin >= 0.0):
            raise ValueError(f"skin: must be a number >= 0, got {skin!r}")
        self.skin = float(skin)
        self.candidates = None
        self.reference = None
        self.h = None
        self.searches = 0

    def _valid(self, pos, h):
        """Whether the candidates serve ``pos`` (finite, none moved too far) at h."""
        if self.candidates is None or self.h != h or self.reference.shape != pos.shape:
            return False
        moved2, not_finite = _largest_move(pos, self.reference)
        return not_finite == 0 and moved2 <= (0.5 * self.skin * (1.0 - self.MARGIN)) ** 2

    def search(self, positions, h, active=None, rows=None):
        if self.skin == 0.0:
            return find_neighbours(positions, h, active, rows)
        if not (np.isfinite(h) and h > 0):
            raise ValueError(f"h: must be a positive number, got {h!r}")
        pos = np.ascontiguousarray(positions, dtype=np.float64)
        if not self._valid(pos, float(h)):  # (find_pairs checks the arguments: NaN, infinities)
            self.candidates = find_pairs(pos, float(h) + self.skin)
            self.reference = pos.copy()
            self.h = float(h)
            self.searches += 1
        n = pos.shape[0]
        active = np.ones(n, dtype=np.bool_) if active is None else np.ascontiguousarray(active, dtype=np.bool_)
        if active.shape != (n,):
            raise ValueError(f"active: expected shape ({n},), got {active.shape}")
        rows = _rows_mask(rows, active)
        c_offsets, c_indices = self.candidates
        within = np.empty(c_indices.shape[0], dtype=np.bool_)
        counts = _count_within(c_offsets, c_indices, pos, float(h), active, rows, within)
        offsets = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        m = int(offsets[-1])
        indices = np.empty(m, dtype=INDEX)
        r = np.empty(m)
        e = np.empty((m, 2))
        _fill_within(c_offsets, c_indices, pos, within, rows, offsets, indices, r, e)
        return Neighbours(offsets, indices, r, e, float(h))


@njit(cache=True, parallel=True)
def _count_in(offsets, indices, mask, rows):
    n = offsets.shape[0] - 1
    counts = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        if not rows[i]:
            continue
        m = 0
        for k in range(offsets[i], offsets[i + 1]):
            if mask[indices[k]]:
                m += 1
        counts[i] = m
    return counts


def count_in(offsets, indices, mask, rows=None):
    """Per row: how many of its neighbours j have mask[j]; only in ``rows`` (a
    mask; all by default), zero elsewhere."""
    n = offsets.shape[0] - 1
    mask = np.ascontiguousarray(mask, dtype=np.bool_)
    rows = np.ones(n, dtype=np.bool_) if rows is None else np.ascontiguousarray(rows, np.bool_)
    if rows.shape != (n,):
        raise ValueError(f"rows: expected a mask of shape ({n},), got {rows.shape}")
    return _count_in(offsets, indices, mask, rows)

