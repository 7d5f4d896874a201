"""Zhou's dam break: the pressure at the literature's probe P1 (0.2 H up the far wall)
against the record, read through the case file's sensor, with the case's measures.

    python docs/examples/wall_pressure.py [--quick] [--out runs/examples]
"""
import argparse
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

import sph
from sph import validation as V

ap = argparse.ArgumentParser()
ap.add_argument("--quick", action="store_true")
ap.add_argument("--out", default="runs/examples")
args = ap.parse_args()

scene = sph.load_scene("zhou_1999", overrides=["numerics.dx=0.05", "numerics.end_time=0.8"] if args.quick else [])
result = sph.run(scene, out=Path(args.out) / "zhou", progress=False)
probes = V.read_probes(result.folder / "probes.csv")
c = next(c for c in scene.validation if c.probe == "P1")  # the comparison the case file states

T, p = V.moving_average(*V.model_series(scene, c, probes), c.sensor)  # t sqrt(g/H), p / (rho g H)
fig, ax = plt.subplots(figsize=(7, 3.5))
ax.plot(T, p, label=f"model, read through a {c.sensor:g} sensor")
for t0 in V.clock_offsets(c.data[0].time_offset)[0]:
    ax.plot(*V.data_series(scene, c, c.data[0], t0), ".", ms=3, label=f"Zhou et al. 1999, t0 = {t0:g} s")
errors = result.comparison()["errors"]
record = sorted(errors[f"P1_rise_record@{t0:g}"] for t0 in c.data[0].time_offset)
ax.set(xlabel="t sqrt(g/H)", ylabel="p / (rho g H) at P1",
       title=f"the pressure rises at {errors['P1_rise']:.2f} (the record: {record[0]:.2f}-{record[1]:.2f})")
ax.legend(fontsize=8)
ax.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(Path(args.out) / "wall_pressure.png" if args.quick
            else Path(__file__).parent / "figures" / "wall_pressure.png", dpi=90)
