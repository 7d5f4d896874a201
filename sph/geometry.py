"""Everything a time step (or an implicit iteration) needs at one set of positions:
neighbours, dry walls taken out, operator coefficients, free-surface flags.
"""
from dataclasses import dataclass, field

import numpy as np

from .kernel import _kernel_arrays, kernel_code
from .neighbours import Neighbours, find_neighbours
from .operators import Operators, build_operators, quadratic_gradient
from .particles import WALL
from .surface import SurfaceThresholds, dry_walls, free_surface, normals_out_of_walls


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
    contact: np.ndarray  # (N,) wet wall particles at a contact line (hydrostatic rows, sph.pressure)
    free_surface: np.ndarray  # (N,) free-surface fluid particles (p = 0)
    surface_normal: np.ndarray  # (N, 2) outward unit normal estimate (lopsidedness direction)
    boundary_g: np.ndarray  # (M, 2) gradient coefficients of the boundary rows (walls, free surface)

    @property
    def active(self):
        return ~self.dry


def build_geometry(positions, kind, volumes, normals, params, frozen=None, submerged=None,
                   search=find_neighbours):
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
    """
    kcode = kernel_code(params.kernel)
    is_wall = kind == WALL
    if frozen is None:  # the walls' rows first (criterion (d) needs only them), then the wet particles
        nb_walls = search(positions, params.h, rows=is_wall)
        w_walls, _ = _kernel_arrays(nb_walls.r, params.h, kcode)
        dry, contact = dry_walls(nb_walls, volumes, w_walls, is_wall, normals, params.thresholds, params.h,
                                 params.h / params.h_over_dx, params.kernel, submerged)
    else:  # the dry walls are known
        dry, contact = frozen.dry, frozen.contact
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
    boundary_g = ops.g
    if params.boundary_gradient == "quadratic":
        rows = is_wall & ~dry & ~contact
        boundary_g, ok = quadratic_gradient(nb, volumes, w, rows, base=ops.g)
        # a one-sided support too thin for the quadratic fit keeps the linear-exact gradient
        bad = rows & ~ok
        if bad.any():
            pair_rows = np.repeat(bad, nb.counts())
            boundary_g[pair_rows] = ops.g[pair_rows]
    return Geometry(nb, ops, w, dw, dry, contact, free, normal, boundary_g)


def geometry_params(scene):
    """GeometryParams of a validated scene."""
    s = scene.surface
    return GeometryParams(
        h=scene.numerics.h, h_over_dx=scene.numerics.h_over_dx, scheme=scene.numerics.operators,
        weight=scene.numerics.weight, kernel=scene.numerics.kernel,
        boundary_gradient=scene.numerics.wall_gradient,
        thresholds=SurfaceThresholds(s.kernel_sum, s.lopsided, s.b2_norm, s.b1_det, s.contact_fraction),
    )
