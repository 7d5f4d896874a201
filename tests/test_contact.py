"""The contact-line reference of the wall particles (sph.surface.submerged_counts)."""
import numpy as np

from sph.neighbours import count_in, find_neighbours
from sph.particles import FLUID, WALL, build_particles
from sph.surface import bed_fluid_count, corner_fluid_count, submerged_counts


def test_reference_is_the_neighbour_count_in_a_full_tank():
    """In a tank full of water on its lattice every wall particle has exactly its
    reference number of fluid neighbours, corners and their neighbours included."""
    dx, L, H = 0.05, 1.0, 0.6
    for h_over_dx in (2.0, 2.5, 3.0):
        ps = build_particles(L, H, [((0.0, L), (0.0, H))], dx, lid=True)
        nb = find_neighbours(ps.positions, h_over_dx * dx)
        actual = count_in(nb.offsets, nb.indices, ps.kind == FLUID)
        wall = ps.kind == WALL
        ref = submerged_counts(ps.positions, wall, L, H, dx, h_over_dx * dx)
        np.testing.assert_array_equal(ref[wall], actual[wall])


def test_reference_away_from_corners_is_the_bed_count_and_less_next_to_them():
    dx, L, H = 0.02, 1.0, 0.5
    ps = build_particles(L, H, [((0.0, 0.5), (0.0, 0.3))], dx)
    wall = ps.kind == WALL
    ref = submerged_counts(ps.positions, wall, L, H, dx, 2.5 * dx)
    x, y = ps.positions.T
    bed_mid = wall & (y == 0) & (abs(x - 0.5) < 0.1)
    corner = wall & (y == 0) & ((x == 0) | (abs(x - L) < 1e-12))
    next_to = wall & (y == 0) & ((abs(x - dx) < 1e-12) | (abs(x - (L - dx)) < 1e-12))
    assert (ref[bed_mid] == bed_fluid_count(2.5)).all()
    assert (ref[corner] == corner_fluid_count(2.5)).all()
    assert (ref[next_to] < bed_fluid_count(2.5)).all() and (ref[next_to] > corner_fluid_count(2.5)).all()
