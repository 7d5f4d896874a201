"""The Python entry point: a scene from a file or a bundled case, a run of it, and its
outputs as pandas, numpy and pyvista objects. ``sph run`` runs through :func:`run`.

    import sph
    scene = sph.load_scene("zhou_1999", overrides=["numerics.dx=0.03"])
    result = sph.run(scene, out="runs/zhou")
    result.probes            # pandas DataFrame: time and one column per probe
    result.frame(0.5)        # pyvista mesh of the frame at t = 0.5 s
    result.comparison()      # the scene's [[validation]] measures against its data

:func:`open_run` reads a run folder written before (by ``sph run`` or :func:`run`).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .scene import load_scene as _load_scene
from .scene import parse_scene

__all__ = ["load_scene", "run", "open_run", "Run"]


def load_scene(path_or_name, overrides=()):
    """A validated scene from a TOML file or the name of a bundled case (``sph list``),
    with ``overrides`` ("section.key=value", the value read as TOML) applied. Bad input
    raises :class:`sph.scene.SceneError`, naming the key."""
    return _load_scene(path_or_name, overrides=list(overrides))


def run(scene, out=None, progress=True, resume=False, max_steps=None) -> "Run":
    """Run ``scene`` (a :class:`sph.scene.Scene`, or anything :func:`load_scene` takes)
    into the folder ``out`` (default runs/NAME), printing the model and the progress
    unless ``progress`` is False; ``resume`` continues from the folder's checkpoint,
    ``max_steps`` stops after that many steps. Returns the run's :class:`Run`, whose
    ``status`` says how it ended ("completed", "stopped", "diverged: ...",
    "interrupted")."""
    from .simulation import run as simulate

    if not hasattr(scene, "numerics"):
        scene = load_scene(scene)
    folder = Path(out or f"runs/{scene.name}")
    simulate(scene, folder, max_steps=max_steps, quiet=not progress, resume=resume)
    return Run(folder)


def open_run(folder) -> "Run":
    """The :class:`Run` of a folder a run has written (its summary.json must exist)."""
    folder = Path(folder)
    if not (folder / "summary.json").exists():
        raise FileNotFoundError(f"{folder}: no summary.json, not a run folder")
    return Run(folder)


@dataclass(frozen=True)
class Run:
    """A run folder's outputs (docs/outputs.md), read when asked for."""

    folder: Path

    @property
    def summary(self) -> dict:
        """summary.json: status, particle counts, steps, wall-clock, the model, the scene."""
        return json.loads((self.folder / "summary.json").read_text())

    @property
    def status(self) -> str:
        return self.summary["status"]

    @property
    def scene(self):
        """The scene the run ran, as its summary records it."""
        return parse_scene(self.summary["scene"])

    @property
    def probes(self):
        """probes.csv as a pandas DataFrame: ``time`` (s, a row per step from the
        first step's end) and one column per probe."""
        import pandas as pd
        return pd.read_csv(self.folder / "probes.csv")

    @property
    def diagnostics(self):
        """diagnostics.csv as a pandas DataFrame (a row per step)."""
        import pandas as pd
        return pd.read_csv(self.folder / "diagnostics.csv")

    def probe(self, name) -> tuple[np.ndarray, np.ndarray]:
        """(time, values) of one probes.csv column as numpy arrays."""
        p = self.probes
        if name not in p.columns:
            raise KeyError(f"{name!r} is not a probes.csv column; its columns: {', '.join(p.columns[1:])}")
        return p["time"].to_numpy(), p[name].to_numpy()

    @property
    def times(self) -> list[float]:
        """The times of the frames (s), from particles.pvd."""
        from .output import read_pvd
        return [t for t, _ in read_pvd(self.folder / "particles.pvd")]

    def frame(self, t):
        """The frame at time ``t`` (s) as a pyvista mesh (points and point data,
        docs/outputs.md); ``t`` must be one of :attr:`times` to within 1e-9 s."""
        import pyvista as pv
        from .output import read_pvd

        frames = read_pvd(self.folder / "particles.pvd")
        k = int(np.argmin([abs(tk - t) for tk, _ in frames]))
        if abs(frames[k][0] - t) > 1e-9:
            raise KeyError(f"no frame at t = {t:g} s; the frames' times: "
                           + ", ".join(f"{tk:g}" for tk, _ in frames))
        return pv.read(self.folder / frames[k][1])

    def comparison(self):
        """The run's probes against the scene's [[validation]] data
        (sph.validation.scene_comparison: {"errors", "tables", "legend"}), or None
        where the scene compares nothing."""
        from . import validation as V
        scene = self.scene
        if not scene.validation:
            return None
        return V.scene_comparison(scene, V.read_probes(self.folder / "probes.csv"))
