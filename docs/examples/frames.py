"""Read a run's frames with pyvista: the pressure field of the dam break
(docs/examples/dam_break.py) at three times, fluid particles only.

    python docs/examples/frames.py [--quick] [--out runs/examples]
"""
import argparse
import subprocess
import sys
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

import sph

ap = argparse.ArgumentParser()
ap.add_argument("--quick", action="store_true")
ap.add_argument("--out", default="runs/examples")
args = ap.parse_args()

folder = Path(args.out) / "dam_break"
if not (folder / "summary.json").exists():  # the run of dam_break.py
    subprocess.run([sys.executable, str(Path(__file__).parent / "dam_break.py"), "--out", args.out]
                   + (["--quick"] if args.quick else []), check=True)
result = sph.open_run(folder)
times = result.times  # 0, every output.interval, the end
shown = [times[len(times) // 4], times[len(times) // 2], times[-1]]

fig, axes = plt.subplots(len(shown), 1, figsize=(6, 6), sharex=True)
for ax, t in zip(axes, shown):
    frame = result.frame(t)  # a pyvista mesh
    fluid = frame.point_data["kind"] == 0
    x, y = frame.points[fluid, 0], frame.points[fluid, 1]
    dots = ax.scatter(x, y, c=frame.point_data["pressure"][fluid], s=3, cmap="viridis", vmin=0, vmax=6000)
    ax.set(aspect="equal", ylabel="y (m)", title=f"t = {t:.2f} s")
axes[-1].set(xlabel="x (m)")
fig.colorbar(dots, ax=axes, label="pressure (Pa)")
fig.savefig(Path(args.out) / "frames.png" if args.quick else Path(__file__).parent / "figures" / "frames.png", dpi=90)
print("frames at", ", ".join(f"{t:g}" for t in times), "s")
