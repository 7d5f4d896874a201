"""The first pressure solve against the finite-element reference: Zhou's column the
instant it is let go (cases/zhou_1999.toml), SPH against P2 FEM on the same water
region, at the fluid particles.

    python docs/examples/fem.py [--quick] [--out runs/examples]
"""
import argparse
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pyvista as pv

import sph
from sph.femcheck import compare_first_step

ap = argparse.ArgumentParser()
ap.add_argument("--quick", action="store_true")
ap.add_argument("--out", default="runs/examples")
args = ap.parse_args()

scene = sph.load_scene("zhou_1999", overrides=["numerics.dx=0.04"] if args.quick else ["numerics.dx=0.01"])
report = compare_first_step(scene, Path(args.out) / "fem")  # writes fem.vtu, sph_first_step.vtu, fem_comparison.json
e = report["errors"]
print(f"RMS difference {e['l2']:.2e} rho g H, largest {e['max']:.2e} rho g H")

sph_field = pv.read(Path(args.out) / "fem" / "sph_first_step.vtu")
fluid = sph_field.point_data["kind"] == 0
x, y = sph_field.points[fluid, 0], sph_field.points[fluid, 1]
error = sph_field.point_data["pressure_error"][fluid]  # (p_SPH - p_FEM) / (rho g H)
fig, ax = plt.subplots(figsize=(6, 3.6))
dots = ax.scatter(x, y, c=error, s=4, cmap="coolwarm", vmin=-np.abs(error).max(), vmax=np.abs(error).max())
fig.colorbar(dots, label="(p_SPH - p_FEM) / (rho g H)")
ax.set(aspect="equal", xlabel="x (m)", ylabel="y (m)", title=f"RMS {e['l2']:.1e}, largest {e['max']:.1e} rho g H")
fig.tight_layout()
fig.savefig(Path(args.out) / "fem.png" if args.quick else Path(__file__).parent / "figures" / "fem.png", dpi=90)
