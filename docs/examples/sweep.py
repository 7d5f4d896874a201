"""A sweep from Python: Martin & Moyce's square column at three resolutions, the front's
error against the measurements over the wall-clock each run took.

    python docs/examples/sweep.py [--quick] [--out runs/examples]
"""
import argparse
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

from sph.sweep import sweep

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="runs/examples")
    args = ap.parse_args()

    grid = (["numerics.dx=0.0114,0.0076", "numerics.end_time=0.05"] if args.quick
            else ["numerics.dx=0.0057,0.0038,0.0028"])
    rows = sweep("martin_moyce_square", grid, Path(args.out) / "sweep", workers=1)  # one dict per run

    fig, ax = plt.subplots(figsize=(6, 4))
    for r in rows.values():
        ax.plot(float(r["wall_clock_s"]), float(r["exp_front_delayed_max_relative"]), "o", color="C0")
        ax.annotate(f"dx = {r['numerics.dx']}", (float(r["wall_clock_s"]), float(r["exp_front_delayed_max_relative"])),
                    xytext=(5, 5), textcoords="offset points", fontsize=8)
    ax.set(xlabel="wall-clock (s)", ylabel="front: largest relative error after the best delay",
           title="Martin & Moyce, square column")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(Path(args.out) / "sweep.png" if args.quick else Path(__file__).parent / "figures" / "sweep.png", dpi=90)


if __name__ == "__main__":  # the sweep's worker processes import this file
    main()
