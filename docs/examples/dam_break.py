"""Your own dam break from Python: a 0.4 m column in a 1.6 m tank, a pressure sensor on
the far wall; the front and the wall pressure against time.

    python docs/examples/dam_break.py [--quick] [--out runs/examples]
"""
import argparse
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import sph
from sph.scene import parse_scene

ap = argparse.ArgumentParser()
ap.add_argument("--quick", action="store_true", help="a coarse, short run (the test suite's)")
ap.add_argument("--out", default="runs/examples")
args = ap.parse_args()

H = 0.4
scene = parse_scene({
    "name": "my_dam_break",
    "fluid": {"density": 1000.0, "viscosity": 1.0e-6, "gravity": [0.0, -9.81]},
    "tank": {"length": 1.6, "height": 0.8},
    "water": [{"x": [0.0, 0.4], "y": [0.0, H]}],
    "numerics": {"dx": 0.04 if args.quick else 0.01, "end_time": 0.3 if args.quick else 1.2},
    "output": {"interval": 0.1},
    "probes": [{"type": "front", "name": "front"},
               {"type": "wall_pressure", "name": "impact", "wall": "right", "range": [0.0, 0.08]}],
})
result = sph.run(scene, out=Path(args.out) / "dam_break", progress=False)
print(result.status, f"{result.summary['fluid_particles']} fluid particles, {result.summary['wall_clock_s']:.0f} s")

p = result.probes
T = p["time"] * np.sqrt(9.81 / H)
fig, (top, bottom) = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
top.plot(T, p["front"] / H)
top.set(ylabel="front x / H")
bottom.plot(T, p["impact"] / (1000.0 * 9.81 * H))
bottom.set(xlabel="t sqrt(g/H)", ylabel="far-wall pressure / (rho g H)")
for ax in (top, bottom):
    ax.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(Path(args.out) / "dam_break.png" if args.quick else Path(__file__).parent / "figures" / "dam_break.png",
            dpi=90)
