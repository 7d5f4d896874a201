"""The CADAM dam break over a triangular bump (cases/dam_break_triangular_bump.toml) against
the record at the gauges G4, G10, G13 and G20: prints a table and draws
docs/validation/figures/dam_break_triangular_bump.png.

    python docs/validation/cadam.py [--dx 0.1,0.07,0.05] [--end 30]
                                    [--runs runs/dam_break_triangular_bump]

One run per dx (the defaults otherwise) to t = --end, kept under --runs and reused.
The measures are the case file's [[validation]] comparisons (sph.validation.scene_errors),
the record's in the heading: per gauge the arrival (the depth 0.02 m above the gauge's
still depth, 0.15 m at G20) and the RMS of model - record over the record's points up to
t = 30 s (the model interpolated to the record's times); the bore the bump reflects
upstream at G4 (the depth above 0.38 m after 10 s) and the mean depth behind the bump at
G20 over 12-30 s; the run's wall-clock. The record is digitised to about +-0.01 m and
+-0.2 s.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from study import ROOT, arguments, runs_by_dx, save  # noqa: E402

from sph import validation as V  # noqa: E402
from sph.scene import load_scene  # noqa: E402

CASE = "dam_break_triangular_bump"
GAUGES = ("G4", "G10", "G13", "G20")
COLUMNS = (("G4_arrival", 1), ("G4_rms", 3), ("G10_arrival", 1), ("G10_rms", 3), ("G13_arrival", 1),
           ("G13_rms", 3), ("G20_arrival", 1), ("G20_rms", 3), ("G4_bore", 1), ("G20_pond", 2))
FIGURE = ROOT / "docs" / "validation" / "figures" / f"{CASE}.png"


def records(scene):
    """{gauge: (t, depth)} of the case's data files, in time order."""
    return {c.probe: V.data_series(scene, c, c.data[0], 0.0) for c in scene.validation}


def figure(series, end):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    data = records(load_scene(CASE))
    for ax, g in zip(axes, GAUGES):
        ax.plot(*data[g], "k.", ms=3, label="record (CADAM)")
        for dx, p in series:
            ax.plot(p["time"], p[g], lw=1, label=f"dx = {dx:g} m")
        ax.set_ylabel(f"{g} depth (m)")
        ax.set_xlim(0, end)
    axes[0].legend(fontsize=8, ncol=2)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("dam break over a triangular bump: depth above the local bed")
    save(fig, FIGURE, dpi=100)


def main():
    args = arguments(__doc__, CASE, "0.1,0.07,0.05", 30.0)
    runs = runs_by_dx(CASE, args)
    series = [(dx, probes) for dx, _, probes, _ in runs]
    rows = [(dx, summary, e) for dx, summary, _, e in runs]
    print(f"Arrival (s), RMS of the depth up to t = {args.end:g} s (m), the bore's arrival at G4 (s) and "
          "the mean depth at G20 over 12-30 s (m); the record's in the heading")
    e = rows[0][2]
    head = " | ".join(key.replace("_", " ") + (f" ({e[key + '_record']:.{digits}f})" if key + "_record" in e else "")
                      for key, digits in COLUMNS)
    print(f"| dx (m) | fluid particles | wall-clock (s) | {head} |")
    print("|---|---|---|" + "---|" * len(COLUMNS))
    for dx, s, m in rows:
        cells = " | ".join(f"{m[key]:.{digits}f}" for key, digits in COLUMNS)
        print(f"| {dx:g} | {s['fluid_particles']} | {s['wall_clock_s']:.0f} | {cells} |")
    figure(series, args.end)


if __name__ == "__main__":
    main()
