"""Everything a time step (or an implicit iteration) needs at one set of positions:
neighbours, dry walls taken out, operator coefficients, free-surface flags.
"""
from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from .kernel import _kernel_arrays, kernel_code
from .neighbours import Neighbours, find_neighbours
from .operators import (Operators, _apply_gradient, build_operators, fluid_side_gradient, quadratic_gradient,
                        row_sums, standard_laplacian_rows)
from .particles import WALL
from .surface import SurfaceThresholds, dry_walls, free_surface, normals_out_of_walls


# Every row of the pressure equation needs a clearly negative diagonal: a row whose
# diagonal vanishes or changes sign amplifies its right-hand side or inverts it.
# A wall row n_i . G_i(p) = ... has the diagonal -sum_j n_i . g_ij, near -1 / dx on a
# wall with a full fluid support; with 2-4 fluid neighbours it can vanish or change
# sign. A wall row whose diagonal is above -WEAK_DIAGONAL / dx takes the contact-line
# form (sph.pressure), which is well posed on any support.
WEAK_DIAGONAL = 0.25
# A fluid row L_i(p) = ... has the diagonal -sum_j psi_ij, near -3 / dx^2 on a lattice;
# a disordered support (a compressed pile, a blow-up) can make the consistent psi sum
# to zero or less. A fluid row whose diagonal is above -WEAK_LAPLACIAN / dx^2 takes
# the standard (Morris) Laplacian, whose diagonal is negative on any support.
WEAK_LAPLACIAN = 1.0
# The pressure force G_i(p) of a fluid particle with wall neighbours is the blend
# (1 - a) G_i + a Gf_i of the scheme's gradient and the linear-exact gradient over its
# fluid neighbours alone (sph.operators.fluid_side_gradient); both are exact for linear
# fields, so the blend is too. The full-support G alone (a = 0) lets a wall-normal
# velocity that alternates along the first fluid layer grow: its pressure chequerboard,
# read through the wall particles half a spacing away, pushes it further, and still
# water by a wall does not stay at rest. From a = 0.2 the projection has no growing mode
# on a lattice by a wall; the fluid side alone (a = 1) reads the impulsive pressure of
# an impact as a sharper force, and the wall pressure of impacts is noisier.
FLUID_SIDE_WEIGHT = 0.25


@njit(cache=True, parallel=True)
def _gradient_diagonals(offsets, g, normals, rows, out):
    n = offsets.shape[0] - 1
    for i in prange(n):
        if not rows[i]:
            continue
        s = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            s += normals[i, 0] * g[k, 0] + normals[i, 1] * g[k, 1]
        out[i] = -s


def wall_row_diagonals(nb, g, normals, rows):
    """-sum_j n_i . g_ij, the diagonal of the wall row n_i . G_i(p) (sph.pressure), on
    ``rows``; 0 elsewhere."""
    out = np.zeros(nb.n)
    _gradient_diagonals(nb.offsets, g, np.ascontiguousarray(normals, dtype=np.float64),
                        np.ascontiguousarray(rows, dtype=np.bool_), out)
    return out


@dataclass(frozen=True)
class GeometryParams:
    h: float
    h_over_dx: float
    scheme: str = "consistent"  # operators of the equations: "consistent" | "standard"
    weight: str = "paper"
    kernel: str = "quadratic"
    boundary_gradient: str = "quadratic"  # gradient of wall and free-surface rows: "quadratic" | "linear"
    thresholds: SurfaceThresholds = field(default_factory=SurfaceThresholds)


@dataclass(frozen=True)
class Geometry:
    nb: Neighbours  # dry wall particles taken out
    ops: Operators  # the scene's operators and weight
    w: np.ndarray  # W_ij of every pair of nb
    dw: np.ndarray  # dW/dr(r_ij) of every pair of nb
    dry: np.ndarray  # (N,) wall particles outside the fluid
    contact: np.ndarray  # (N,) wet wall particles at a contact line (hydrostatic rows, sph.pressure),
    # weak ones included
    weak: np.ndarray  # (N,) rows whose diagonal is not clearly negative in their own form, and
    # take a sound one: wall rows the contact-line form (WEAK_DIAGONAL), fluid rows the
    # standard Laplacian (WEAK_LAPLACIAN)
    free_surface: np.ndarray  # (N,) free-surface fluid particles (p = 0)
    surface_normal: np.ndarray  # (N, 2) outward unit normal estimate (lopsidedness direction)
    boundary_g: np.ndarray  # (M, 2) gradient coefficients of the boundary rows (walls, free surface)
    force_g: np.ndarray  # (M, 2) gradient coefficients of the pressure force (pressure_force)

    @property
    def active(self):
        return ~self.dry

    def pressure_force(self, p):
        """G_i(p) of the momentum equation (N, 2): at a fluid particle with wall
        neighbours, the blend of the scheme's G and the linear-exact gradient over its
        fluid neighbours alone (``force_g``; FLUID_SIDE_WEIGHT); elsewhere the scheme's G
        (NaN where undefined)."""
        out = _apply_gradient(self.nb.offsets, self.nb.indices, self.force_g, np.ascontiguousarray(p, dtype=np.float64))
        out[~self.ops.valid_gradient] = np.nan
        return out


def build_geometry(positions, kind, volumes, normals, params, frozen=None, submerged=None,
                   search=find_neighbours, hidden=None):
    """Geometry at ``positions`` for particles of the given kinds, volumes and wall
    normals (into the fluid; zero for fluid particles).

    frozen: a Geometry whose classification (dry walls, contact walls, free
    surface, surface normals) is kept instead of detected anew: the implicit
    iterations of one step share the classification of its first pass, so that
    a flag flipping between iterations cannot stop the loop from converging.
    submerged: per wall particle, its fluid neighbours in a tank full of still
    water (sph.surface.submerged_counts), the reference of the contact-line test.
    search: the neighbour search, find_neighbours or a VerletList's search (same lists;
    called with ``rows=`` for the walls' rows and with ``active=`` for the wet particles).
    hidden: wall particles to count as dry whatever their neighbours (a fixed wall's
    particles that a moving body lies on).
    """
    kcode = kernel_code(params.kernel)
    is_wall = kind == WALL
    if frozen is None:  # the walls' rows first (criterion (d) needs only them), then the wet particles
        nb_walls = search(positions, params.h, rows=is_wall)
        w_walls, _ = _kernel_arrays(nb_walls.r, params.h, kcode)
        dry, contact = dry_walls(nb_walls, volumes, w_walls, is_wall, normals, params.thresholds, params.h,
                                 params.h / params.h_over_dx, params.kernel, submerged)
        if hidden is not None:
            dry, contact = dry | hidden, contact & ~hidden
    else:  # the dry walls are known
        dry, contact = frozen.dry, frozen.contact  # (weak rows included)
    nb = search(positions, params.h, active=~dry)
    w, dw = _kernel_arrays(nb.r, params.h, kcode)
    ops = build_operators(nb, volumes, params.scheme, params.weight, params.kernel, kernel_values=(w, dw))
    if frozen is None:
        paper = params.scheme == "consistent" and params.weight == "paper"
        detector = ops if paper else build_operators(nb, volumes, "consistent", "paper", params.kernel)
        free, normal = free_surface(nb, detector, ops.valid, volumes, w, ~is_wall, params.thresholds,
                                    params.h, params.kernel)
        normal = normals_out_of_walls(nb, is_wall, normals, free, normal)
    else:
        free, normal = frozen.free_surface, frozen.surface_normal
    dx = params.h / params.h_over_dx
    # (the free-surface detection reads B1, B2 and the kernel moments, not psi)
    weak_fluid = ~is_wall & ~free & ops.valid & ~(row_sums(nb, ops.psi) > WEAK_LAPLACIAN / dx**2)
    if weak_fluid.any():
        standard_laplacian_rows(nb, dw, volumes, weak_fluid, ops.psi)
    boundary_g = ops.g
    rows = is_wall & ~dry & ~contact
    if params.boundary_gradient == "quadratic":
        boundary_g, ok = quadratic_gradient(nb, volumes, w, rows, base=ops.g)
        # a one-sided support too thin for the quadratic fit keeps the linear-exact gradient
        bad = rows & ~ok
        if bad.any():
            pair_rows = np.repeat(bad, nb.counts())
            boundary_g[pair_rows] = ops.g[pair_rows]
    diagonal = wall_row_diagonals(nb, boundary_g, normals, rows)
    weak = rows & ~(diagonal < -WEAK_DIAGONAL / dx)  # (NaN: weak)
    if weak.any():
        contact = contact | weak
    if frozen is not None:  # (the kept contact rows hold the first pass's weak ones)
        weak = weak | (frozen.weak & is_wall)
    weak = weak | weak_fluid
    force_g = ops.g
    if params.scheme == "consistent":
        force_g = fluid_side_gradient(nb, volumes, w, dw, params.weight, ~is_wall, ~is_wall & ops.valid_gradient,
                                      ops.g, share=FLUID_SIDE_WEIGHT)
    return Geometry(nb, ops, w, dw, dry, contact, weak, free, normal, boundary_g, force_g)


def geometry_params(scene):
    """GeometryParams of a validated scene."""
    s = scene.surface
    return GeometryParams(
        h=scene.numerics.h, h_over_dx=scene.numerics.h_over_dx, scheme=scene.numerics.operators,
        weight=scene.numerics.weight, kernel=scene.numerics.kernel,
        boundary_gradient=scene.numerics.wall_gradient,
        thresholds=SurfaceThresholds(s.kernel_sum, s.lopsided, s.b2_norm, s.b1_det, s.contact_fraction),
    )
