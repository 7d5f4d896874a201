"""Error measures between SPH particle pressures and the FEM reference."""
import numpy as np


def relative_errors(p_sph, p_ref, scale):
    """Relative errors of p_sph against p_ref (same shape), scaled by ``scale``
    (e.g. rho g H):

        l2  = sqrt(mean((p_sph - p_ref)^2)) / scale
        max = max |p_sph - p_ref| / scale
        n   = number of values compared

    Non-finite entries are an error (ValueError naming their indices), never
    silently dropped.
    """
    p_sph = np.asarray(p_sph, dtype=float).ravel()
    p_ref = np.asarray(p_ref, dtype=float).ravel()
    if p_sph.shape != p_ref.shape:
        raise ValueError(f"shape mismatch: {p_sph.shape} vs {p_ref.shape}")
    if p_sph.size == 0:
        raise ValueError("no values to compare")
    for name, arr in (("p_sph", p_sph), ("p_ref", p_ref)):
        bad = np.nonzero(~np.isfinite(arr))[0]
        if bad.size:
            raise ValueError(f"{name} has {bad.size} non-finite (NaN/inf) "
                             f"entries, at indices {bad[:10].tolist()}"
                             + (" ..." if bad.size > 10 else ""))
    d = p_sph - p_ref
    return {"l2": float(np.sqrt(np.mean(d * d)) / scale),
            "max": float(np.abs(d).max() / scale),
            "n": int(d.size)}


def cell_centres(x0, x1, y0, y1, dx):
    """Centres of the dx cells filling [x0,x1] x [y0,y1]: the SPH fluid
    particle positions of the lattice fill (sph.particles), as an (N, 2) array."""
    nx, ny = int(round((x1 - x0) / dx)), int(round((y1 - y0) / dx))
    x, y = np.meshgrid(x0 + (np.arange(nx) + 0.5) * dx,
                       y0 + (np.arange(ny) + 0.5) * dx)
    return np.column_stack([x.ravel(), y.ravel()])


def compare_to_reference(points, p_sph, solution, scale):
    """relative_errors of particle pressures against solution.sample(points)."""
    return relative_errors(p_sph, solution.sample(points), scale)
