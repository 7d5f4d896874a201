"""The particle shift at free-surface particles (sph.shifting.shift_vectors)."""
from types import SimpleNamespace

import numpy as np

from sph.neighbours import find_neighbours
from sph.scene import Physics
from sph.shifting import shift_vectors

DX = 0.01
H = 2.0 * DX


def _block(x0, y0, nx, ny):
    x, y = np.meshgrid(x0 + DX * np.arange(nx), y0 + DX * np.arange(ny))
    return np.column_stack([x.ravel(), y.ravel()])


def _shift(positions, surface, normals, mode=None):
    """shift_vectors in ``mode`` (the scenes' default, physics.shifting_surface, if None)."""
    geom = SimpleNamespace(nb=find_neighbours(positions, H), free_surface=surface, surface_normal=normals)
    n = positions.shape[0]
    velocity = np.tile([1.0, 0.0], (n, 1))
    mode = Physics().shifting_surface if mode is None else mode
    return shift_vectors(geom, velocity, np.ones(n, dtype=bool), 1e-3, 0.08, DX, mode)


def _two_surfaces(gap):
    """A block of water under another, their facing rows free surfaces ``gap`` apart
    (a plunging jet meeting the water under it); normals out of each block."""
    below = _block(0.0, 0.0, 12, 5)
    above = _block(0.0, 4 * DX + gap, 12, 5)
    r = np.vstack([below, above])
    surface = np.zeros(len(r), dtype=bool)
    normals = np.zeros((len(r), 2))
    top_of_below = np.flatnonzero(np.isclose(r[:, 1], 4 * DX))
    bottom_of_above = np.flatnonzero(np.isclose(r[:, 1], 4 * DX + gap))
    surface[top_of_below] = surface[bottom_of_above] = True
    normals[top_of_below] = [0.0, 1.0]
    normals[bottom_of_above] = [0.0, -1.0]
    inner = lambda rows: rows[(r[rows, 0] > 2 * DX) & (r[rows, 0] < 9 * DX)]  # noqa: E731 away from the ends
    return r, surface, normals, inner(top_of_below), inner(bottom_of_above)


def test_meeting_free_surfaces_push_their_particles_apart():
    """By default a free-surface particle keeps the part of its shift that moves it
    into its own water: two surfaces that meet separate instead of passing through
    each other at p = 0 (where the tangential shift leaves them)."""
    r, surface, normals, lower, upper = _two_surfaces(gap=0.3 * DX)
    dr = _shift(r, surface, normals)  # the default
    assert np.all(dr[lower, 1] < 0.0) and np.all(dr[upper, 1] > 0.0)  # each into its own water
    tangential = _shift(r, surface, normals, "tangential")
    np.testing.assert_allclose(tangential[lower, 1], 0.0, atol=1e-15)  # no separation at all
    np.testing.assert_allclose(tangential[upper, 1], 0.0, atol=1e-15)


def test_a_lone_free_surface_keeps_its_particles_in_the_water():
    """At an ordinary surface the shift points out of the water (the support is
    one-sided); its outward part is removed, as the tangential mode removes it."""
    r = _block(0.0, 0.0, 12, 5)
    surface = np.isclose(r[:, 1], 4 * DX)
    normals = np.where(surface[:, None], [0.0, 1.0], 0.0)
    inward = _shift(r, surface, normals)
    full = _shift(r, surface, normals, "full")
    rows = np.flatnonzero(surface & (r[:, 0] > 2 * DX) & (r[:, 0] < 9 * DX))
    assert np.all(full[rows, 1] > 0.0)  # unprojected: out of the water
    np.testing.assert_allclose(inward[rows], _shift(r, surface, normals, "tangential")[rows], atol=1e-15)
    np.testing.assert_array_equal(inward[~surface], full[~surface])
