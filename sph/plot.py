"""``sph plot RUN_DIR``: a PNG of every probe column of a run against time.

A column the scene compares with data ([[validation]]) is drawn in the comparison's units,
the model read through the comparison's sensor over the data (at both ends of a clock
range, or each file of a band), with the comparison's measures in the legend. Every
other column is drawn against t sqrt(g/H), scaled by H (lengths), rho g H (pressures),
rho g H^2 (forces), rho g H^3 (moments) or sqrt(g/H) (divergence), H the scene's water
height.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import validation as V
from .scene import probe_columns, scale_names

#: the scale of each probe type's columns, as a power of (rho g) and of H
_SCALES = {"front": (0, 1), "height": (0, 1), "depth": (0, 1), "pressure": (1, 1), "wall_pressure": (1, 1),
           "force": (1, 2), "divergence": None}
_LABELS = {(0, 1): "/ H", (1, 1): "/ (rho g H)", (1, 2): "/ (rho g H^2)", (1, 3): "/ (rho g H^3)"}


def column_scale(scene, column):
    """(scale, label) that makes a probes.csv column dimensionless (the column / scale)."""
    s = scale_names(scene)
    H, g, rho = s["H"], s["g"], s["rho"]
    for p in scene.probes:
        if column in probe_columns(p):
            if p.type == "divergence":
                return math.sqrt(g / H), "* sqrt(H/g)"
            k = (1, 3) if p.type == "force" and column.endswith("_mz") else _SCALES[p.type]
            return (rho * g) ** k[0] * H ** k[1], _LABELS[k]
    return 1.0, ""


def _legend(errors, name):
    keys = [k for k in errors if k.startswith(f"{name}_") and "@" not in k and np.isfinite(errors[k])]
    return ", ".join(f"{k[len(name) + 1:]} {errors[k]:.3g}" for k in keys[:6])


def plot_run(folder, out=None, dpi=100):
    """PNG files out/NAME.png (default folder/plots) of every probe column: the paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .api import open_run

    run = open_run(folder)
    scene = run.scene
    probes = V.read_probes(Path(folder) / "probes.csv")
    out = Path(out or Path(folder) / "plots")
    out.mkdir(parents=True, exist_ok=True)
    errors = V.scene_errors(scene, probes) if scene.validation else {}
    s = scale_names(scene)
    tau = math.sqrt(s["H"] / s["g"])
    written = []
    for column in probes.dtype.names[1:]:
        fig, ax = plt.subplots(figsize=(7, 3.5))
        compared = [c for c in scene.validation if c.probe == column]
        if compared:
            c = compared[0]
            t, v = V.model_series(scene, c, probes)
            if c.sensor > 0.0:
                t, v = V.moving_average(t, v, c.sensor)
            ax.plot(t, v, lw=1, label=f"model{f' ({c.sensor:g} sensor)' if c.sensor else ''}")
            for d in c.data:
                for t0 in V.clock_offsets(d.time_offset)[0]:
                    T, y = V.data_series(scene, c, d, t0)
                    tag = f", offset {t0:g} s" if len(V.clock_offsets(d.time_offset)[0]) > 1 else ""
                    ax.plot(T, y, ".", ms=3, label=f"{Path(d.file).stem}{tag}")
            unit = V.probe_unit(scene, column)
            ax.set(xlabel="t" + V.unit_label(c.time_unit, "s"), ylabel=column + V.unit_label(c.value_unit, unit))
            ax.set_title(f"{scene.name}: {column} against {c.label or 'the data'}", fontsize=9)
            measures = _legend(errors, c.name)
            if measures:  # the comparison's measures, as a legend entry of their own
                ax.plot([], [], " ", label=measures.replace(", ", "\n"))
        else:
            scale, label = column_scale(scene, column)
            ax.plot(probes["time"] / tau, probes[column] / scale, lw=1, label="model")
            ax.set(xlabel="t sqrt(g/H)", ylabel=f"{column} {label}".strip())
            ax.set_title(f"{scene.name}: {column}", fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"{column}.png"
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        written.append(path)
    return written
