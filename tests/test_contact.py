"""The contact-line reference of the wall particles (sph.surface.submerged_counts)."""
import numpy as np

from sph.domain import TankDomain
from sph.neighbours import count_in, find_neighbours
from sph.particles import FLUID, WALL, build_particles
from sph.surface import bed_fluid_count, corner_fluid_count, submerged_counts


def reference(ps, L, H, dx, h_over_dx=2.5, lid=True):
    return submerged_counts(ps.positions, ps.kind == WALL, TankDomain(L, H, lid), h_over_dx * dx, h_over_dx)


def test_reference_is_the_bed_count_on_a_straight_wall_and_a_quarter_of_it_in_a_corner():
    dx, L, H = 0.02, 1.0, 0.5
    ps = build_particles(L, H, [((0.0, 0.5), (0.0, 0.3))], dx)
    ref = reference(ps, L, H, dx)
    wall = ps.kind == WALL
    x, y = ps.positions.T
    bed_mid = wall & (y == 0) & (abs(x - 0.5) < 0.1)
    side_mid = wall & (x == 0) & (abs(y - 0.25) < 0.1)
    corner = wall & (y == 0) & ((x == 0) | (abs(x - L) < 1e-12))
    next_to = wall & (y == 0) & ((abs(x - dx) < 1e-12) | (abs(x - (L - dx)) < 1e-12))
    np.testing.assert_allclose(ref[bed_mid], bed_fluid_count(2.5))
    np.testing.assert_allclose(ref[side_mid], bed_fluid_count(2.5))
    np.testing.assert_allclose(ref[corner], 0.5 * bed_fluid_count(2.5), rtol=0.02)
    assert (ref[next_to] < bed_fluid_count(2.5)).all() and (ref[next_to] > ref[corner].max()).all()
    assert (ref[~wall] == 0).all()


def test_reference_is_close_to_the_neighbour_count_in_a_full_tank():
    """In a tank full of water on its lattice, a wall particle's fluid neighbours
    are its reference to within one or two lattice sites (the disc's edge), and a
    corner's are not overestimated by a bed particle's count."""
    dx, L, H = 0.05, 1.0, 0.6
    for h_over_dx in (2.0, 2.5, 3.0):
        ps = build_particles(L, H, [((0.0, L), (0.0, H))], dx, lid=True)
        nb = find_neighbours(ps.positions, h_over_dx * dx)
        actual = count_in(nb.offsets, nb.indices, ps.kind == FLUID)
        wall = ps.kind == WALL
        ref = reference(ps, L, H, dx, h_over_dx)
        assert np.abs(ref[wall] - actual[wall]).max() <= 2.0
        corner = wall & (ps.normals[:, 0] != 0) & (ps.normals[:, 1] != 0)
        assert (ref[corner] < 0.6 * bed_fluid_count(h_over_dx)).all()
        assert corner_fluid_count(h_over_dx) <= ref[corner].min() + 1.5


def test_an_open_tank_has_no_top_a_lid_cuts_the_support():
    """The top particle of an open tank's side wall sees water above it too (a jet
    rising past the wall): its reference is a straight wall's. Under a lid it is a
    corner's."""
    dx, L, H = 0.02, 1.0, 0.5
    ps = build_particles(L, H, [((0.0, 0.5), (0.0, 0.3))], dx)
    wall = ps.kind == WALL
    x, y = ps.positions.T
    top = wall & (x == 0) & (y == y[wall & (x == 0)].max())
    assert top.sum() == 1 and abs(y[top][0] - H) < dx
    open_ref = reference(ps, L, H, dx, lid=False)
    np.testing.assert_allclose(open_ref[top], bed_fluid_count(2.5))
    lid_ref = reference(ps, L, H, dx, lid=True)
    assert lid_ref[top][0] < 0.75 * bed_fluid_count(2.5)
