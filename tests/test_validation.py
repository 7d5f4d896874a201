"""Coarse dam breaks against the experiments, with loose tolerances: a regression
in the physics fails here (docs/validation.md has the full comparison)."""
from pathlib import Path

import numpy as np
import pytest

from sph import validation as V
from sph.scene import load_scene
from sph.simulation import run

CASES = Path(__file__).resolve().parents[1] / "cases"


def test_data_files_and_scalings():
    mm = V.martin_moyce("square")
    T, Z = mm["front"]
    assert Z[0] > 1.0 and np.all(np.diff(T) > 0) and np.all(np.diff(Z) > 0)
    z = V.zhou()
    assert z["H1"][0][0] == pytest.approx(0.0, abs=1e-3)  # the clock offset puts H1's first sample at 0
    assert 0 < np.nanmax(z["P"][1]) < 3


def test_compare_and_peak_measures_on_known_series():
    t = np.linspace(0, 10, 1001)
    e = V.compare((t, 2 * t), (np.array([1.0, 2.0, 20.0]), np.array([2.2, 4.0, 0.0])), upto=5)
    assert e["n"] == 2 and e["max"] == pytest.approx(0.2) and e["max_relative"] == pytest.approx(0.2 / 2.2)
    p = np.where(t > 3, np.exp(-(t - 3.5) ** 2 * 10), 0.0)
    assert V.first_rise(t, p, threshold=0.1) == pytest.approx(3.5 - np.sqrt(np.log(10) / 10), abs=0.011)
    assert V.first_peak(t, p)[0] == pytest.approx(3.5, abs=0.02)
    assert V.high_pass_rms(t, np.sin(t)) < 3e-3 < 0.03 < V.high_pass_rms(t, np.sin(t) + 0.1 * np.sin(200 * t))


@pytest.mark.parametrize("shift_geometry", ["new", "pass"])
def test_coarse_square_dam_break_front_follows_martin_and_moyce(tmp_path, shift_geometry):
    a, dx = 0.057, 0.057 / 10
    scene = load_scene(CASES / "martin_moyce_square.toml",
                       overrides=[f"numerics.dx={dx}", "numerics.end_time=0.115",  # T = 1.5
                                  f"numerics.shift_geometry={shift_geometry}"])
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "completed"
    p = np.genfromtxt(tmp_path / "probes.csv", delimiter=",", names=True)
    model = V.martin_moyce_model(p["time"], p["front"], p["residual_height"], a, 1.0, dx)
    exp = V.martin_moyce("square")
    front = V.compare(model["front"], exp["front"], upto=1.5)
    height = V.compare(model["height"], exp["height"], upto=1.5)
    assert front["n"] >= 5 and front["max_relative"] < 0.25
    assert height["n"] >= 2 and height["rms"] < 0.25


def test_coarse_zhou_surge_reaches_the_gauges_on_time(tmp_path):
    scene = load_scene(CASES / "zhou_1999.toml", overrides=["numerics.dx=0.05", "numerics.end_time=0.6"])
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "completed"
    p = np.genfromtxt(tmp_path / "probes.csv", delimiter=",", names=True)
    T = p["time"] * np.sqrt(9.81 / V.ZHOU_H)
    exp = V.zhou()
    h2 = V.compare((T, p["H2"] / V.ZHOU_H), exp["H2"], upto=3.0)
    # depth within 0.125 H on average at 12 particles per column height (measured 0.112 with the
    # full-tank contact reference, 0.096 before it; the default-resolution runs: docs/validation.md)
    assert h2["n"] >= 10 and h2["rms"] < 0.125
    arrival_model = T[np.argmax(p["H2"] > 0.02 * V.ZHOU_H)]
    arrival_exp = exp["H2"][0][np.argmax(exp["H2"][1] > 0.02)]
    assert abs(arrival_model - arrival_exp) < 0.75  # measured 0.54 late (below 0.5 before the contact reference)
