"""Consistent implicit ISPH in two dimensions: ``sph.load_scene``, ``sph.run`` and
``sph.open_run`` are the Python entry point (docs/python.md); ``sph`` on the command
line runs the same code. They load on first use, so that ``sph.cli`` can set the
numerical libraries' threads before numpy is imported."""

__all__ = ["Run", "load_scene", "open_run", "run"]


def __getattr__(name):
    if name in __all__:
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module 'sph' has no attribute {name!r}")
