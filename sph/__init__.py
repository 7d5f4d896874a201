"""Consistent implicit ISPH in two dimensions: ``sph.load_scene``, ``sph.run`` and
``sph.open_run`` are the Python entry point (docs/python.md); ``sph`` on the command
line runs the same code."""
from .api import Run, load_scene, open_run, run

__all__ = ["Run", "load_scene", "open_run", "run"]
