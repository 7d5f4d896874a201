"""Side-by-side figure of a lid-driven cavity: FEM (Taylor-Hood) against SPH.

    python docs/scripts/cavity_figure.py FEM_DIR [--out PNG] [--mean] [--title TEXT]

FEM_DIR is the output folder of ``sph fem cases/lid_driven_cavity.toml`` (it
holds fem.vtu, sph_steady.vtu, sph_mean.vtu and fem_comparison.json). Rows: speed
|u|/U and pressure p/(rho nu U/L); columns: FEM, SPH, SPH - FEM. The SPH fields
are the last state at its particles (sph_steady.vtu) or, with --mean, the time
averages at the fixed points (sph_mean.vtu); their pressure is shifted to the FEM
mean away from the lid corners (the comparison's convention). The pressure colour
range is that of the FEM pressure outside the 0.1 L discs around the singular lid
corners (dashed), where both pressures run off the scale.
"""
import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.tri as mtri
import numpy as np
import pyvista as pv


def fem_fields(path):
    m = pv.read(path)
    tri = m.cells.reshape(-1, 4)[:, 1:] if m.celltypes.min() == m.celltypes.max() == 5 else None
    xy = m.points[:, :2]
    triangulation = mtri.Triangulation(xy[:, 0], xy[:, 1], tri)
    return triangulation, m.point_data["velocity"][:, :2], m.point_data["pressure"]


def sph_fields(path):
    m = pv.read(path)
    fluid = m.point_data["kind"] == 0 if "kind" in m.point_data else np.ones(m.n_points, bool)
    xy = m.points[fluid, :2]
    return (mtri.Triangulation(xy[:, 0], xy[:, 1]), m.point_data["velocity"][fluid, :2],
            m.point_data["pressure"][fluid], m.point_data["velocity_fem"][fluid, :2],
            m.point_data["pressure_fem"][fluid], xy)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fem_dir", type=Path)
    ap.add_argument("--out", type=Path, default=None, help="PNG path (default FEM_DIR/cavity.png)")
    ap.add_argument("--mean", action="store_true", help="the time-averaged SPH fields (sph_mean.vtu)")
    ap.add_argument("--title", default=None)
    ap.add_argument("--dpi", type=int, default=90)
    a = ap.parse_args(argv)
    report = json.loads((a.fem_dir / "fem_comparison.json").read_text())
    U = 1.0  # the fields are scaled below by the report's scales
    p_scale = report["pressure_scale_Pa"]
    radius = 0.1  # LID_CORNER_RADIUS (L = 1 in the case file; positions are in L)

    ftri, fu, fp = fem_fields(a.fem_dir / "fem.vtu")
    stri, su, sp, su_ref, sp_ref, sxy = sph_fields(a.fem_dir / ("sph_mean.vtu" if a.mean else "sph_steady.vtu"))
    L = float(ftri.x.max())
    fxy = np.c_[ftri.x, ftri.y]

    def away(xy):
        return (np.hypot(xy[:, 0], xy[:, 1] - L) > radius * L) & (np.hypot(xy[:, 0] - L, xy[:, 1] - L) > radius * L)

    pmax = float(np.max(np.abs(fp[away(fxy)]))) / p_scale
    speed_levels = np.linspace(0.0, 1.0, 21)
    p_levels = np.linspace(-pmax, pmax, 21)
    fs, ss = np.linalg.norm(fu, axis=1) / U, np.linalg.norm(su, axis=1) / U
    es = (np.linalg.norm(su, axis=1) - np.linalg.norm(su_ref, axis=1)) / U
    ep = (sp - sp_ref) / p_scale
    emax_s = max(float(np.percentile(np.abs(es), 99)), 1e-3)
    emax_p = max(float(np.percentile(np.abs(ep[away(sxy)]), 99)), 1e-3)

    fig, axes = plt.subplots(2, 3, figsize=(12.5, 8.2), constrained_layout=True)
    panels = [
        (axes[0, 0], ftri, fs, speed_levels, "viridis", "FEM |u| / U"),
        (axes[0, 1], stri, ss, speed_levels, "viridis", "SPH |u| / U"),
        (axes[0, 2], stri, es, np.linspace(-emax_s, emax_s, 21), "RdBu_r", "SPH - FEM, |u| / U"),
        (axes[1, 0], ftri, fp / p_scale, p_levels, "RdBu_r", "FEM p / (rho nu U / L)"),
        (axes[1, 1], stri, sp / p_scale, p_levels, "RdBu_r", "SPH p / (rho nu U / L)"),
        (axes[1, 2], stri, ep, np.linspace(-emax_p, emax_p, 21), "RdBu_r", "SPH - FEM, p / (rho nu U / L)"),
    ]
    for ax, tri, values, levels, cmap, title in panels:
        cs = ax.tricontourf(tri, values, levels=levels, cmap=cmap, extend="both")
        fig.colorbar(cs, ax=ax, shrink=0.85, format="%.2g")
        ax.set_title(title, fontsize=10)
        ax.set_aspect("equal")
        ax.set_xlim(0, L)
        ax.set_ylim(0, L)
        ax.set_xticks([0, 0.5 * L, L])
        ax.set_yticks([0, 0.5 * L, L])
    for ax in axes[1]:
        for cx in (0.0, L):
            ax.add_patch(plt.Circle((cx, L), radius * L, fill=False, ls="--", lw=0.8, color="k"))
    # velocity arrows on a coarse grid, FEM and SPH alike (sampled by linear interpolation)
    g = np.linspace(0.05, 0.95, 12) * L
    gx, gy = np.meshgrid(g, g)
    for ax, tri, vel in ((axes[0, 0], ftri, fu), (axes[0, 1], stri, su)):
        ux = mtri.LinearTriInterpolator(tri, vel[:, 0])(gx, gy)
        uy = mtri.LinearTriInterpolator(tri, vel[:, 1])(gx, gy)
        ax.quiver(gx, gy, ux, uy, color="w", scale=8, width=0.004)
    e = report["errors"]
    which = "time-averaged at fixed points" if a.mean else f"t = {report['sph_time']:.3g} s, at the particles"
    vel = e["velocity_mean_l2"] if a.mean else e["velocity_l2"]
    prel = e["pressure_mean_rel_l2"] if a.mean else e["pressure_rel_l2"]
    fig.suptitle(a.title or (f"Lid-driven cavity, Re = {report['reynolds']:.3g}, {report['particles']['fluid']} "
                             f"SPH particles ({which}): velocity error {100 * vel:.1f}% of U, pressure "
                             f"{100 * prel:.0f}% relative away from the lid corners"), fontsize=10)
    out = a.out or a.fem_dir / "cavity.png"
    fig.savefig(out, dpi=a.dpi)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
