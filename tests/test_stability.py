"""The extremes: each scheme either runs through or
stops cleanly, naming the cause and the step, with its outputs intact.

Short versions of the sweeps in docs/sweeps/run.sh: the square dam break with 10
particles per column height (a/10) to t sqrt(g/a) = 1.5, one run per extreme.
"""
import json
from pathlib import Path

import numpy as np
import pytest

from sph.output import read_pvd
from sph.scene import load_scene
from sph.simulation import run

CASES = Path(__file__).resolve().parents[1] / "cases"
SCENE = CASES / "martin_moyce_square.toml"
A = 0.057
SHORT = [f"numerics.dx={A / 10}", "numerics.end_time=0.115", "output.interval=0.023"]

EXTREMES = {
    "courant-1": ["numerics.courant=1.0"],
    "h-1.5": ["numerics.h_over_dx=1.5"],
    "h-4": ["numerics.h_over_dx=4.0"],
    "disorder-0.4": ["numerics.disorder=0.4"],
    "inviscid": ["fluid.viscosity=0.0", "physics.artificial_viscosity=0.0"],
    "tiny-dt": ["numerics.max_dt=1e-4"],  # 6 times below the Courant step,
}


def check_clean(result, out, scene):
    """A completed run has finite fields inside the tank; a diverged one names its
    cause, step and time, and its frames, probes and summary still read back."""
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == result["status"]
    frames = read_pvd(out / "particles.pvd")
    assert frames, "no frame written"
    import pyvista as pv

    last = pv.read(out / frames[-1][1])
    rows = np.genfromtxt(out / "probes.csv", delimiter=",", names=True)
    assert np.atleast_1d(rows["time"]).size >= 1
    if result["status"] == "completed":
        assert result["final_time"] == pytest.approx(scene.numerics.end_time)
        x = last.points[:, :2]
        assert np.isfinite(last.point_data["velocity"]).all() and np.isfinite(last.point_data["pressure"]).all()
        assert (x[:, 0] > -1e-9).all() and (x[:, 0] < scene.tank.length + 1e-9).all() and (x[:, 1] > -1e-9).all()
    else:
        assert result["status"].startswith("diverged: ")
        assert "step" in result["message"] and "t = " in result["message"]
        assert 0.0 < result["final_time"] < scene.numerics.end_time


@pytest.mark.parametrize("scheme", ["implicit", "explicit"])
@pytest.mark.parametrize("extreme", list(EXTREMES))
def test_an_extreme_runs_through_or_stops_cleanly(tmp_path, scheme, extreme):
    scene = load_scene(SCENE, overrides=[*SHORT, f"numerics.scheme={scheme}", *EXTREMES[extreme]])
    result = run(scene, tmp_path, quiet=True)
    check_clean(result, tmp_path, scene)


def test_the_implicit_scheme_survives_the_largest_courant_number_at_a_coarse_column(tmp_path):
    """The implicit loop at C = 0.5 on the a/10 column to T = 1.5: the larger step
    the scheme exists for."""
    scene = load_scene(SCENE, overrides=[*SHORT, "numerics.scheme=implicit", "numerics.courant=0.5"])
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "completed", result["message"]
