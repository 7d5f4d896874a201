"""The measures of docs/validation/cadam.py and still_water_obstacles.py on series whose
answers are known (the scripts' runs are long; these read no run)."""
import numpy as np
import pytest

from benchmark_modules import load
from sph import validation as V
from sph.scene import load_scene


def test_cadam_measures_read_the_record_against_itself_as_exact():
    """The case file's [[validation]] measures (docs/validation/cadam.py's table) of the
    record itself, read through a 0.01 s grid."""
    cadam = load("cadam.py", folder="docs/validation")
    scene = load_scene(cadam.CASE)
    data = cadam.records(scene)
    t = np.linspace(0.0, 40.0, 4001)
    e = V.scene_errors(scene, V.as_probes({"time": t, **{g: np.interp(t, *data[g]) for g in cadam.GAUGES}}))
    for g in cadam.GAUGES:
        assert e[f"{g}_rms"] < 0.02, g  # the record's own scatter
        assert e[f"{g}_arrival_error"] < 0.05, g
    assert e["G20_arrival_record"] > 5.0  # behind the bump the still 0.15 m is not an arrival
    assert e["G4_bore_record"] > 10.0 and e["G4_bore_error"] < 0.05 and e["G20_pond_error"] < 0.01
    assert {key for key, _ in cadam.COLUMNS} <= set(e)


def test_cadam_arrival_is_the_rise_above_the_still_depth():
    """A dry gauge wets where it passes 0.02 m, the pond behind the bump where it passes
    0.15 + 0.02 m, interpolated between samples; a gauge that never rises has none."""
    cadam = load("cadam.py", folder="docs/validation")
    scene = load_scene(cadam.CASE)
    t = np.arange(0.0, 10.0, 0.1)
    columns = {"time": t, "G4": np.where(t > 2.0, 0.3, 0.0), "G20": np.where(t > 5.0, 0.4, 0.15),
               "G10": np.zeros_like(t)}
    e = V.scene_errors(scene, V.as_probes(columns))
    assert e["G4_arrival"] == pytest.approx(2.0 + 0.1 * 0.02 / 0.3)
    assert e["G20_arrival"] == pytest.approx(5.0 + 0.1 * 0.02 / 0.25)
    assert np.isnan(e["G10_arrival"]) and "G13_arrival" not in e


def test_the_gate_study_times_the_surge_at_the_gauges_and_the_wall():
    """docs/validation/gate.py's arrivals of a front x = 1.19 + 0.8 t: at H2, H1 and
    within dx of the far wall, in t sqrt(g/H) (the first sample past each)."""
    gate = load("gate.py", folder="docs/validation")
    t = np.linspace(0.0, 3.0, 30001)
    probes = V.as_probes({"time": t, "front": 1.19 + 0.8 * t})
    at = gate.arrivals(probes, 3.22, 0.02)
    s = np.sqrt(9.81 / 0.6)
    for got, x in zip(at, (2.228, 2.725, 3.20)):
        assert got == pytest.approx((x - 1.19) / 0.8 * s, abs=2e-4 * s)
