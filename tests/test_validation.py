"""Coarse dam breaks against the experiments, with loose tolerances: a regression
in the physics fails here (docs/validation.md has the full comparison)."""
from pathlib import Path

import numpy as np
import pytest

from sph import validation as V
from sph.scene import load_scene, parse_scene
from sph.simulation import run

CASES = Path(__file__).resolve().parents[1] / "cases"


def test_data_files_and_scalings():
    mm = V.martin_moyce("square")
    T, Z = mm["front"]
    assert Z[0] > 1.0 and np.all(np.diff(T) > 0) and np.all(np.diff(Z) > 0)
    # the record's events on its own clock, in seconds, as data/README.md lists them
    s = np.sqrt(9.81 / V.ZHOU_H)
    z = V.zhou(0.0)
    T, p = z["P"]
    assert V.first_rise(T, p) / s == pytest.approx(4.054, abs=1e-3)
    rise = V.first_rise(T, p)
    (t_peak, peak), (t_second, second) = V.window_peak(T, p, (rise, rise + 1.0)), V.window_peak(T, p, (4.5 * s, 5.5 * s))
    assert (t_peak / s, peak) == pytest.approx((4.101, 0.68), abs=1e-2)
    assert (t_second / s, second) == pytest.approx((4.880, 0.86), abs=1e-2)
    for gauge, wets in (("H1", 3.877), ("H2", 3.747)):
        assert V.first_arrival(*z[gauge]) / s == pytest.approx(wets, abs=1e-3)
    # and in t sqrt(g/H) from either end of the clock: times shift, values do not
    for t0 in V.ZHOU_T0_RANGE:
        T, p = V.zhou(t0)["P"]
        assert V.first_rise(T, p) == pytest.approx((4.054 - t0) * s, abs=0.01)
        assert V.window_mean(T, p, V.ZHOU_PLATEAU) == pytest.approx(0.54, abs=0.01)
    assert V.ZHOU_T0_RANGE == (3.37, 3.43)


def test_the_gauges_bound_the_clock_as_data_readme_gives_it():
    """data/README.md: a real surge reaches a gauge no earlier than a frictionless one,
    whose tips pass H2 at T = 1.48 and H1 at 1.94; so t0 <= 3.37-3.39 s from H2 (the
    record's spike at 3.739 s, its 0.02 H held from 3.747 s, its first sample above
    0.02 m at 3.757 s) and <= 3.40 s from H1. The record takes 0.130 s from H2 to H1,
    the frictionless tips 0.114 s."""
    s = np.sqrt(9.81 / V.ZHOU_H)
    refs = [ref for ref in V.zhou_references().values() if "front" in ref]
    tips = [V.front_arrivals(*ref["front"], ref["tank"], ref["dx"])[0] for ref in refs]
    at_h1 = [V.first_rise(*ref["front"], threshold=2.725) for ref in refs]
    assert tips == pytest.approx([1.48, 1.48], abs=5e-3) and at_h1 == pytest.approx([1.94, 1.94], abs=5e-3)
    z = V.zhou(0.0)
    t2, h2 = z["H2"][0] / s, z["H2"][1]
    spike = t2[np.argmax(h2 > V.ZHOU_WET)]
    held = V.first_arrival(*z["H2"]) / s
    sample = t2[np.argmax((h2 * V.ZHOU_H > 0.02) & (t2 > 3.75))]
    bounds = [t - min(tips) / s for t in (spike, held, sample)]
    assert 3.365 < bounds[0] < bounds[1] < bounds[2] < 3.395
    assert V.first_arrival(*z["H1"]) / s - min(at_h1) / s == pytest.approx(3.40, abs=5e-3)
    assert (V.first_arrival(*z["H1"]) - V.first_arrival(*z["H2"])) / s == pytest.approx(0.130, abs=1e-3)
    assert (min(at_h1) - min(tips)) / s == pytest.approx(0.114, abs=2e-3)


def test_held_crossing_and_first_arrival_on_known_series():
    """A crossing is interpolated between the samples around it; a spike shorter than
    the hold is not an arrival; a run to the series' end counts however short."""
    T = np.linspace(0.0, 3.0, 3001)
    h = np.where(T < 1.5, 0.0, 0.1 * (T - 1.5))  # crosses 0.02 at T = 1.7
    h[(T >= 1.0) & (T < 1.02)] = 0.05  # a drop passes the gauge
    assert V.first_arrival(T, h) == pytest.approx(1.7, abs=1e-6)
    assert V.held_crossing(T, h, V.ZHOU_WET, hold=0.0) == pytest.approx(0.9994, abs=1e-6)  # the drop
    assert np.isnan(V.held_crossing([0.0, 1.0, 2.0], [0.0, 0.04, 0.0], 0.02, hold=0.5))
    assert V.held_crossing([0.0, 1.0, 2.0], [0.0, 0.04, 0.04], 0.02, hold=0.5) == pytest.approx(0.5)
    assert V.held_crossing([0.0, 1.0], [0.0, 0.04], 0.02, hold=5.0) == pytest.approx(0.5)  # to the end
    assert np.isnan(V.first_arrival(T, np.zeros_like(T)))
    assert V.held_crossing(T, np.ones_like(T), 0.5, after=2.0) == pytest.approx(2.0)
    assert V.held_crossing([0.0, 1.0, np.nan, 2.0], [0.0, 0.0, 9.0, 1.0], 0.5) == pytest.approx(1.5)


def test_bore_arrival_on_known_series():
    """A gauge at 0.2 H between the surge and the bore, which lifts it linearly from 0.2
    to 0.5 over T = 5.5-5.7: the bore arrives where h passes its mean over [3, 5] + 0.1.
    A spike of 0.4 over 0.019 (plus its ramps of 0.001) at T = 4.5 is not the bore: it
    adds 0.4 x 0.019 / 2 to the mean and 0.0038 / 1.5 to the arrival. A gauge 0.1
    deeper throughout is timed by the same jump; a series that ends before T = 5 has no
    bore."""
    T = np.linspace(0.0, 8.0, 8001)
    h = np.clip(0.2 + 1.5 * (T - 5.5), 0.2, 0.5)
    assert V.bore_arrival(T, h) == pytest.approx(5.5 + 0.1 / 1.5, abs=1e-6)
    h[(T > 4.5) & (T < 4.52)] = 0.6
    level = 0.2 + 0.4 * 0.019 / 2
    assert V.covered_mean(T, h, V.ZHOU_BETWEEN) == pytest.approx(level, abs=1e-9)
    assert V.bore_arrival(T, h) == pytest.approx(5.5 + (level + 0.1 - 0.2) / 1.5, abs=1e-6)
    assert V.bore_arrival(T, h + 0.1) == pytest.approx(V.bore_arrival(T, h), abs=1e-6)
    short = T < 4.9
    assert np.isnan(V.bore_arrival(T[short], h[short])) and np.isnan(V.covered_mean(T[short], h[short], (3, 5)))


def test_the_records_bore_is_its_steepest_rise_at_either_end_of_the_clock():
    """On the record, the bore's arrival at H1 falls in the jump from 0.161 m at 4.749 s
    to 0.265 m at 4.795 s whatever the clock; in t sqrt(g/H) it moves with t0."""
    s = np.sqrt(9.81 / V.ZHOU_H)
    at = {t0: V.bore_arrival(*V.zhou(t0)["H1"]) for t0 in V.ZHOU_T0_RANGE}
    for t0, T in at.items():
        assert 4.749 < t0 + T / s < 4.795
    a, b = V.ZHOU_T0_RANGE
    assert at[a] - at[b] == pytest.approx((b - a) * s, abs=0.02)


def test_window_rms_range_distance_and_clock_offsets_on_known_values():
    T = np.linspace(0.0, 8.0, 801)
    record = (T[::7], np.sin(T[::7]))  # sparse: linear between its samples
    model = (T, np.interp(T, *record) + 0.03)
    assert V.window_rms(model, record) == pytest.approx(0.03, abs=1e-12)
    wave = (T, np.interp(T, *record) + 0.05 * np.sin(2 * np.pi * T))  # two whole periods over [3, 5]
    assert V.window_rms(wave, record) == pytest.approx(0.05 / np.sqrt(2), rel=1e-2)
    assert np.isnan(V.window_rms((T[T < 4.0], T[T < 4.0]), record))
    assert V.range_distance(2.9, (2.82, 2.85)) == pytest.approx(0.05)
    assert V.range_distance(2.8, (2.85, 2.82)) == pytest.approx(0.02)
    assert V.range_distance(2.83, (2.82, 2.85)) == 0.0 and np.isnan(V.range_distance(np.nan, (0, 1)))
    ends, grid = V.clock_offsets([3.37, 3.43])
    assert ends == (3.37, 3.43) and len(grid) == 13 and grid[0] == 3.37 and grid[-1] == 3.43
    assert np.allclose(np.diff(grid), 0.005)
    assert V.clock_offsets(3.42) == ((3.42,), (3.42,)) and V.clock_offsets((2.0, 2.0)) == ((2.0,), (2.0,))
    assert V.clock_offsets([1.0, 1.012])[1] == (1.0, 1.005, 1.01, 1.012)
    assert V.clock_key("P1_rise_error", 3.37) == "P1_rise_error@3.37" and V.clock_key("x", 3.4) == "x@3.4"


def test_over_the_clock_reports_the_ends_and_the_best():
    grid = (1.0, 1.5, 2.0)
    measures = {t0: {"e": (t0 - 1.4) ** 2, "r": 10 * t0, "m": 7.0} for t0 in grid}
    kinds = {"e": "error", "r": "clock", "m": "once"}
    out = V.over_the_clock(measures, kinds, (1.0, 2.0), grid)
    assert out == {"e": pytest.approx(0.01), "e@1": pytest.approx(0.16), "e@2": pytest.approx(0.36),
                   "r@1": 10.0, "r@2": 20.0, "m": 7.0}
    assert V.over_the_clock({1.0: measures[1.0]}, kinds, (1.0,), (1.0,)) == measures[1.0]


def test_compare_and_peak_measures_on_known_series():
    t = np.linspace(0, 10, 1001)
    e = V.compare((t, 2 * t), (np.array([1.0, 2.0, 20.0]), np.array([2.2, 4.0, 0.0])), upto=5)
    assert e["n"] == 2 and e["max"] == pytest.approx(0.2) and e["max_relative"] == pytest.approx(0.2 / 2.2)
    p = np.where(t > 3, np.exp(-(t - 3.5) ** 2 * 10), 0.0)
    assert V.first_rise(t, p, threshold=0.1) == pytest.approx(3.5 - np.sqrt(np.log(10) / 10), abs=0.011)
    assert V.window_peak(t, p, (3.0, 4.0))[0] == pytest.approx(3.5, abs=0.02)
    assert V.high_pass_rms(t, np.sin(t)) < 3e-3 < 0.03 < V.high_pass_rms(t, np.sin(t) + 0.1 * np.sin(200 * t))


def test_impact_measures_on_the_record_and_a_known_series():
    """H1 just behind the surge tip, the rise and the impact's mean pressure: the
    record's own (data/README.md: the rise at 2.56), and a model's read through the
    0.1 sensor. A pressure stepping to 0.4 at T = 2.92 reads 0.25 once 5/8 of the
    sensor's window lies past the step (T = 2.9325; the readings every 0.005 cross at
    2.935, the raw series at 2.92), and the readings over 2.9-3.4 are those of a ramp
    from 0 at 2.87 to 0.4 at 2.97: their mean is below the raw series' 0.384 by what the
    sensor smears out of the window's start."""
    t0 = V.ZHOU_T0_RANGE[1]
    z = V.zhou(t0)
    e = V.zhou_impact(z, z)
    assert e["rise"][1] == pytest.approx((4.054 - t0) * np.sqrt(9.81 / V.ZHOU_H), abs=0.01)
    assert 0.1 < e["tip_depth"][1] < 0.25 and 0.4 < e["impact"][1] < 0.8 and 0.4 < e["plateau"][1] < 0.8
    assert e["tip_depth"][1] == pytest.approx(V.tip_depth(*z["H1"]))
    T = np.linspace(0.0, 4.0, 4001)
    model = {"H1": (T, np.where(T < 2.45, 0.1, 0.3)), "P": (T, np.where(T > 2.92, 0.4, 0.0))}
    m = V.zhou_impact(model, z)
    assert m["tip_depth"][0] == pytest.approx(0.2, abs=1e-3)  # half the window at each depth
    assert m["rise"][0] == pytest.approx(2.935, abs=1e-3)
    readings = np.arange(2.9, 3.4 + 1e-9, 0.005)
    ramp = np.clip(0.4 * (readings - 2.8705) / 0.1, 0.0, 0.4)  # the step lies between samples 2.920, 2.921
    assert m["impact"][0] == pytest.approx(ramp.mean(), abs=2e-4)
    assert abs(m["impact"][0] - 0.384) > 3e-3


def test_the_frictionless_references_agree_with_each_other_and_not_with_the_record():
    """The three frictionless SPH solutions at H/dx = 400 (data/README.md), read through
    the model's sensor at z = 0.16 m, agree with each other to 0.1 in their rise and
    0.02 rho g H in their impact and plateau means, and to 0.03 in their onset
    (reference_measures gives the range of each); at either end of the record's clock
    the record rises more than 0.7 earlier and its impact mean is more than twice theirs."""
    refs = V.zhou_references()
    assert len(refs) == 3
    for ref in refs.values():
        T, p = ref["P"]
        assert np.all(np.diff(T) >= 0) and T[0] < 2.5 and T[-1] > 6.9 and np.nanmax(p) < 3.0
    m = [V.sensor_measures(*ref["P"]) for ref in refs.values()]
    span = V.reference_measures()
    for key, spread in (("onset", 0.03), ("rise", 0.1), ("impact", 0.02), ("plateau", 0.02)):
        values = [x[key] for x in m]
        assert np.all(np.isfinite(values)) and max(values) - min(values) < spread, (key, values)
        assert span[key] == (min(values), max(values))
    assert max(x["onset"] for x in m) < min(x["rise"] for x in m)
    for t0 in V.ZHOU_T0_RANGE:
        record = V.zhou(t0)["P"]
        assert min(x["rise"] for x in m) > V.first_rise(*record) + 0.7
        assert max(x["impact"] for x in m) < 0.5 * V.window_mean(*record, V.ZHOU_IMPACT)


def test_marrone_2011_reads_as_the_record_does():
    """data/README.md: Marrone et al. (2011)'s delta-SPH at its probe P1 (0.2 H) rises
    within the record's rise over its clock range and averages within 0.1 rho g H of it
    over the impact and the plateau at either end."""
    m = V.sensor_measures(*V.zhou_marrone_2011())
    rises = [V.first_rise(*V.zhou(t0)["P"]) for t0 in V.ZHOU_T0_RANGE]
    assert min(rises) < m["rise"] < max(rises)
    for t0 in V.ZHOU_T0_RANGE:
        record = V.zhou(t0)["P"]
        for key, window in (("impact", V.ZHOU_IMPACT), ("plateau", V.ZHOU_PLATEAU)):
            assert abs(m[key] - V.window_mean(*record, window)) < 0.1


def test_sensor_onset_and_point_measures_on_a_known_step():
    """A pressure stepping from 0 to 0.4 at T = 3: through the 0.1 sensor it passes 0.1
    once a quarter of the window lies past the step (T = 2.975) and 0.25 at 5/8 (3.0125);
    range_distance gives each measure's distance to a references' range."""
    T = np.linspace(0.0, 6.0, 6001)
    p = np.where(T > 3.0, 0.4, 0.0)
    m = V.sensor_measures(T, p)
    assert m["onset"] == pytest.approx(2.975, abs=0.006) and m["rise"] == pytest.approx(3.0125, abs=0.006)
    assert m["plateau"] == pytest.approx(0.4, abs=1e-9)
    assert V.range_distance(m["onset"], (2.8, 2.9)) == pytest.approx(m["onset"] - 2.9)
    assert V.range_distance(m["impact"], (0.0, 1.0)) == 0.0
    assert V.range_distance(m["plateau"], (0.38, 0.37)) == pytest.approx(0.02, abs=1e-9)


def test_front_arrivals_on_a_known_tip():
    T = np.linspace(0.0, 3.0, 3001)
    x = 1.2 + 0.5 * T  # passes 2.228 m at T = 2.056, comes within 0.02 m of 3.22 m... never
    assert V.front_arrivals(T, x, 3.22, 0.02)[0] == pytest.approx(2.056, abs=1e-3)
    assert np.isnan(V.front_arrivals(T, x, 3.22, 0.02)[1])
    assert V.front_arrivals(T, x, 2.6, 0.1)[1] == pytest.approx(2.6, abs=1e-3)


def test_a_missing_data_file_or_probe_is_reported_or_skipped(tmp_path):
    from sph.scene import parse_scene

    raw = load_scene(CASES / "zhou_1999.toml").to_dict()
    raw["validation"][0]["data"][0]["file"] = "zhou_1999/missing.csv"
    scene = parse_scene(raw)
    names = ["time", "front", "H1", "H2", "P", "P1", "P_point", "divergence"]
    probes = np.zeros(3, dtype=[(n, float) for n in names])
    probes["time"] = [0.0, 0.1, 0.2]
    with pytest.raises(FileNotFoundError):
        V.scene_errors(scene, probes)
    scene = load_scene(CASES / "zhou_1999.toml")
    without = np.zeros(3, dtype=[(n, float) for n in names if n != "H2"])
    without["time"] = [0.0, 0.1, 0.2]
    e = V.scene_errors(scene, without)  # a comparison whose probe is not there is left out
    assert "H1_rms" in e and "P1_rise" in e and not any(k.startswith("H2") for k in e)
    none = np.zeros(3, dtype=[(n, float) for n in ("time", "front", "P", "divergence")])
    assert V.scene_errors(scene, none) == {} and V.scene_comparison(scene, none) is None


def record_probes(t0, names=("H1", "H2", "P1", "P_point")):
    """Probes whose depths and pressures are the record's own, read with the gate
    opening at ``t0``: a model that is the record at that clock."""
    T = np.linspace(0.0, 8.0, 1601)
    z = V.zhou(t0)
    probes = np.zeros(T.size, dtype=[(n, float) for n in ("time", "front", *names, "divergence")])
    probes["time"] = T / np.sqrt(9.81 / V.ZHOU_H)
    for name in names:
        record = z[name] if name in V.ZHOU_GAUGES else z["P"]
        probes[name] = np.interp(T, *record) * (V.ZHOU_H if name in V.ZHOU_GAUGES else 1000.0 * 9.81 * V.ZHOU_H)
    return probes


def test_scene_errors_over_a_clock_range_give_both_ends_and_the_best():
    """The case file's clock range [3.37, 3.43] on a model that is the record read at
    t0 = 3.40: every measure that depends on the clock at both ends (key@3.37,
    key@3.43), each error's best over the range no larger than either end, and near
    zero (3.40 is one of the offsets sampled); the model's own measures once. One
    clock value gives the same measures under their own keys, no "@"."""
    from sph.scene import measure_outputs

    scene = load_scene(CASES / "zhou_1999.toml")
    probes = record_probes(3.40)
    e = V.scene_errors(scene, probes)
    for c in scene.validation:
        ranged = isinstance(c.clock, tuple)
        assert ranged == (c.probe != "P_point") and (not ranged or c.clock == (3.37, 3.43))
        for m in c.measures:
            for suffix in measure_outputs(m, len(c.data) > 1):
                key = f"{c.name}_{suffix}"
                ends = [V.clock_key(key, t0) for t0 in (3.37, 3.43)]
                error = suffix.endswith("_error") or m.type in ("rms", "window_rms", "max_relative")
                record = suffix.endswith(("_record", "_lead"))
                if not ranged or not (error or record):  # the model's own, or against the band
                    assert key in e and not any(k in e for k in ends), key
                elif record:
                    assert key not in e and all(k in e for k in ends), key
                else:
                    assert all(k in e for k in ends) and e[key] <= min(e[k] for k in ends), key
    for key in ("H1_between_rms", "H2_between_rms", "H1_bore_error", "P1_impact_error", "P1_plateau_error"):
        assert e[key] < 0.01, key
    for key in ("P1_rise_error", "H1_bore_error", "P1_second_peak_time_error"):  # 0.03 s = 0.12 in T off
        assert e[key] < 0.01 and min(e[V.clock_key(key, 3.37)], e[V.clock_key(key, 3.43)]) > 0.1, key
    assert e["P1_rise_record@3.37"] > e["P1_rise_record@3.43"]  # a later opening: an earlier rise
    assert e["H1_arrival_lead@3.37"] > 0 > e["H1_arrival_lead@3.43"]  # the model's clock lies between
    assert {"P_point_onset", "P_point_impact_error"} <= set(e)
    raw = scene.to_dict()
    for c in raw["validation"][:3]:
        c["data"][0]["time_offset"] = 3.40
    single = V.scene_errors(parse_scene(raw), probes)
    assert not any("@" in key for key in single)
    assert set(single) == {key.split("@")[0] for key in e}
    assert single["H1_between_rms"] < 1e-9 and single["P1_rise_error"] < 0.01
    assert single["P1_rise_record"] == pytest.approx(e["P1_rise"], abs=0.01)
    assert list(e)[0] == "H1_rms" and list(single)[0] == "H1_rms"  # the sweep's plotted measure


def test_the_measures_read_the_scene_and_the_datas_units():
    """The Zhou case's measures equal the same functions applied by hand in t sqrt(g/H)
    and p/(rho g H) (the record's time minus the offset); the best start delay of a
    front that is Martin & Moyce's own 0.1 early is 0.1."""
    scene = load_scene(CASES / "zhou_1999.toml")
    probes = record_probes(3.40)
    e = V.scene_errors(scene, probes)
    T = probes["time"] * np.sqrt(9.81 / 0.6)
    record = V.zhou(3.37)
    assert e["H1_rms@3.37"] == pytest.approx(V.compare((T, probes["H1"] / 0.6), record["H1"], upto=6.0)["rms"],
                                             rel=1e-12)
    sensor = V.moving_average(T, probes["P1"] / (1000.0 * 9.81 * 0.6), 0.1)
    assert e["P1_impact"] == pytest.approx(V.window_mean(*sensor, (2.9, 3.4)), rel=1e-12)
    assert e["P1_rise_record@3.43"] == pytest.approx(V.held_crossing(*V.zhou(3.43)["P"], 0.25), rel=1e-12)
    square = load_scene(CASES / "martin_moyce_square.toml")
    Tm, Z = V.martin_moyce("square")["front"]
    Th, h = V.martin_moyce("square")["height"]
    unit = np.sqrt(0.057 / 9.81)
    t = np.linspace(0.0, 4.0, 801) * unit
    dx = square.numerics.dx
    m = V.scene_errors(square, V.as_probes({"time": t, "front": np.interp(t / unit + 0.1, Tm, Z) * 0.057 - dx / 2,
                                            "residual_height": np.interp(t / unit, Th, h) * 0.057}))
    assert m["front_delay"] == pytest.approx(0.1) and m["front_delayed_max_relative"] < 0.01
    assert m["front_lead"] > 0.0
    assert m["height_rms"] < 1e-12 and m["height_max_relative"] < 1e-12


def test_a_scene_whose_record_probe_is_p_keeps_its_keys():
    """A user scene that compares the record with a probe named P, at one clock value:
    the measures keyed P_, without "@"; no P_point, no references."""
    raw = load_scene(CASES / "zhou_1999.toml").to_dict()
    raw["validation"] = raw["validation"][:3]
    raw["validation"][2].update(probe="P", name="P")
    for c in raw["validation"]:
        c["data"][0]["time_offset"] = 3.42
    scene = parse_scene(raw)
    e = V.scene_errors(scene, record_probes(3.42, names=("H1", "H2", "P")))
    assert {"H1_rms", "H2_rms", "P_rise_error", "P_peak_time_error", "P_peak_error", "P_plateau_error",
            "P_second_peak_time_error", "P_noise"} <= set(e)
    assert not any("@" in key or key.startswith(("P1", "P_point")) for key in e)
    assert e["H1_rms"] < 0.01 and e["P_rise_error"] < 0.01


def test_the_comparison_table_has_a_row_per_measure_and_a_column_per_end():
    scene = load_scene(CASES / "zhou_1999.toml")
    c = V.scene_comparison(scene, record_probes(3.40))
    assert c["errors"] == V.scene_errors(scene, record_probes(3.40))
    record, band = c["tables"]
    assert record["clock_offset_s"] == [3.37, 3.43] and band["clock_offset_s"] is None
    assert "Zhou et al. 1999" in record["title"] and "frictionless" in band["title"]
    peaks = sum(m.type in ("peak", "best_delay") for v in scene.validation[:3] for m in v.measures)
    assert len(record["rows"]) == sum(len(v.measures) for v in scene.validation[:3]) + peaks
    rise = next(r for r in record["rows"] if r["measure"].startswith("P1 rise"))
    assert rise["record"] == [c["errors"]["P1_rise_record@3.37"], c["errors"]["P1_rise_record@3.43"]]
    assert rise["best"] == c["errors"]["P1_rise_error"] and rise["model"] == c["errors"]["P1_rise"]
    lines = V.format_comparison(c)
    assert "record@3.37" in lines[1] and "error@3.43" in lines[1] and "best" in lines[1]
    assert len(lines) == 2 + len(record["rows"]) + 2 + len(band["rows"]) + 1
    onset = next(line for line in lines if line.startswith("P_point onset"))
    lo, hi = V.reference_measures()["onset"]  # (each reference's first sensor reading above 0.1)
    assert abs(band["rows"][0]["references"][0] - lo) < 0.006 and abs(band["rows"][0]["references"][1] - hi) < 0.006
    assert "-" in onset.split()[-2]


def test_sph_run_prints_the_comparison_and_keeps_it_in_the_summary(tmp_path, capsys, monkeypatch):
    """A few steps of the Zhou case: the table on stdout, the same in summary.json; with
    the data missing, one warning line and a completed run; --quiet prints nothing."""
    import json

    scene = load_scene(CASES / "zhou_1999.toml", overrides=["numerics.dx=0.1", "numerics.end_time=0.02"])
    assert run(scene, tmp_path / "a")["status"] == "completed"
    out = capsys.readouterr().out
    assert "record@3.37" in out and "P1 rise" in out and "P_point onset" in out
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["validation"]["tables"][0]["clock_offset_s"] == [3.37, 3.43]
    assert "P1_rise_error@3.43" in summary["validation"]["errors"]
    c = V.scene_comparison(scene, V.read_probes(tmp_path / "a" / "probes.csv"))
    assert set(summary["validation"]["errors"]) == set(c["errors"]) and len(summary["validation"]["tables"]) == 2
    monkeypatch.setenv("SPH_DATA", str(tmp_path / "nothing"))
    assert run(scene, tmp_path / "b", quiet=True)["status"] == "completed"
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1 and "warning" in captured.err
    summary = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert "FileNotFoundError" in summary["validation"]["error"]


def test_a_sensor_reading_does_not_depend_on_how_long_the_series_runs_on():
    """The reading up to one window before a series' end is the same whether the run
    stopped there or went on (a resumed run that extends its end time)."""
    t = np.sort(np.random.default_rng(3).uniform(0.0, 6.0, 3000))
    p = 0.25 + 0.02 * np.sin(37.0 * t)  # hovering at the rise threshold
    long_grid, long_reading = V.moving_average(t, p, 0.1)
    short = t <= 3.44
    grid, reading = V.moving_average(t[short], p[short], 0.1)
    inner = grid <= t[short][-1] - 0.1
    assert np.array_equal(grid[inner], long_grid[: inner.sum()])
    np.testing.assert_allclose(reading[inner], long_reading[: inner.sum()], rtol=0, atol=1e-12)


def test_a_sensor_reads_a_spike_between_its_reading_times_by_its_area():
    """Four samples of 50 on a level of 1, 1e-4 apart (0.3 ms, between two reading times
    every 5e-3): as a piecewise-linear series their excess has the area 49 x 4e-4, which
    adds 49 x 4e-4 / 0.1 = 0.196 to the readings whose window holds it; the high-pass
    noise is the same wherever the spike falls; a missing sample is left out."""
    t = np.arange(40000) * 1e-4
    spike = np.ones_like(t)
    spike[20022:20026] = 50.0  # T = 2.0022-2.0025
    grid, sensor = V.moving_average(t, spike, 0.1)
    assert sensor.max() == pytest.approx(1.0 + 49.0 * 4e-4 / 0.1, rel=1e-6)
    on_a_reading = np.ones_like(t)
    on_a_reading[20050:20054] = 50.0  # T = 2.0050-2.0053
    assert V.high_pass_rms(t, spike) == pytest.approx(V.high_pass_rms(t, on_a_reading), rel=1e-6)
    assert V.high_pass_rms(t, spike) > 0.5
    gap = spike.copy()
    gap[1000] = np.nan
    _, read = V.moving_average(t, gap, 0.1)
    assert np.all(np.isfinite(read)) and read.max() == pytest.approx(sensor.max(), rel=1e-6)


def test_sensor_reading_and_start_delay_on_known_series():
    t = np.linspace(0, 10, 2001)
    spike = np.where(np.abs(t - 5.0) < 0.004, 50.0, 1.0)  # one sample of 50 on a plateau of 1
    grid, sensor = V.moving_average(t, spike, 0.1)
    assert sensor.max() < 0.1 * 50.0  # a 5 ms spike through a 25 ms sensor
    assert V.window_mean(grid, sensor, (2, 4.9)) == pytest.approx(1.0, abs=1e-9)  # the plateau untouched
    model = (t, 1.0 + 0.5 * np.maximum(t - 0.2, 0.0) ** 2)  # the experiment's front, 0.2 early
    experiment = (np.linspace(0.5, 3.0, 11), 1.0 + 0.5 * np.maximum(np.linspace(0.5, 3.0, 11) - 0.4, 0.0) ** 2)
    assert V.front_lead(model, experiment) > 0
    delay, error = V.best_delay(model, experiment, np.round(np.arange(0.0, 0.3501, 0.01), 2), upto=3.0)
    assert delay == pytest.approx(0.2) and error < 1e-3


def test_square_dam_break_front_leads_martin_and_moyce(tmp_path):
    """The frictionless bed of the paper: the front leads Martin & Moyce's at every
    point (their gate took time to lift), and one start delay of at most 0.35 in T
    brings it within 7% of every point up to T = 3 (a/20; a/30: docs/validation.md)."""
    scene = load_scene(CASES / "martin_moyce_square.toml", overrides=[f"numerics.dx={0.057 / 20}"])
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "completed"
    e = V.scene_errors(scene, V.read_probes(tmp_path / "probes.csv"))
    assert e["front_lead"] > 0.0
    assert 0.0 <= e["front_delay"] <= 0.35 and e["front_delayed_max_relative"] < 0.07
    assert e["height_max_relative"] < 0.1
    lines = V.format_comparison(V.scene_comparison(scene, V.read_probes(tmp_path / "probes.csv")))
    assert lines[1].split() == ["measure", "error"] and len(lines) == 2 + 7 + 1  # one table: 5 rows + 2


def test_zhou_surge_reaches_the_wall_on_time(tmp_path):
    """At the case file's 30 particles across, to t sqrt(g/H) = 5.1: the surge tip
    advances at T = 0.5 as frictionless SPH at H/dx = 400 does, within 10%, and reaches
    the wall after T = 2.3 and before the record's pressure rises, the pressure
    at P1 (0.2 H) rises (p > 0.25 rho g H through the 0.1 sensor) within 0.4 of the
    record's, and gauge H2 wets within 0.35 of the record's, each at one end of the
    record's clock at least. Coarser lattices leave the run-up jet
    one particle thick, and the wall's reading is then a matter of chance."""
    scene = load_scene(CASES / "zhou_1999.toml", overrides=["numerics.end_time=1.25", "output.interval=0.25"])
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "completed"
    p = V.read_probes(tmp_path / "probes.csv")
    model = V.zhou_model(p["time"], p["H1"], p["H2"], p["P1"])
    records = [V.zhou(t0) for t0 in V.ZHOU_T0_RANGE]
    T = p["time"] * np.sqrt(scene.gravity_magnitude / V.ZHOU_H)
    tip = T[np.argmax(p["front"] >= scene.tank.length - scene.numerics.dx)]
    assert 2.3 < tip < max(V.first_rise(*r["P"]) for r in records)
    # the early surge (T = 0.5) advances within 10% of frictionless SPH at H/dx = 400:
    # a velocity correction that braked the fluid along the bed left it 13% short
    advance = np.interp(0.5, T, p["front"]) - p["front"][0]
    refs = [np.interp(0.5, *r["front"]) - r["front"][1][0] for r in V.zhou_references().values() if "front" in r]
    assert min(abs(advance / x - 1.0) for x in refs) < 0.1
    # at the sensor's centre the impact's first half unit and the plateau read
    # frictionless SPH at H/dx = 400 (at 0.05 and 0.03 of their range: the paper's dx
    # holds them closer, docs/validation.md); with the walls' zero velocity in the
    # shift's correction they read 0.30 and 0.43 against 0.19-0.20 and 0.37-0.38
    m = V.scene_errors(scene, p)
    assert m["P_point_impact_error"] < 0.05 and m["P_point_plateau_error"] < 0.03, m
    rise = V.sensor_measures(*model["P"])["rise"]
    assert min(abs(rise - V.first_rise(*r["P"])) for r in records) < 0.4
    wets = V.first_arrival(*model["H2"])
    assert min(abs(wets - V.first_arrival(*r["H2"])) for r in records) < 0.35
    # the wall rows stay well posed through the impact: no pass whose wall row carries a
    # viscous term above 0.1 g (the consistent Laplacian's near-singular B2 at a wall gave
    # up to 9 g), and every assembled row's diagonal negative (checked in the assembly
    # under the tests: a row that is not raises)
    d = V.read_probes(tmp_path / "diagnostics.csv")
    assert d["wall_viscous"].max() < 0.1
    # and away from the impact every wall particle's pressure stays within 0.5 rho g H of
    # its fluid neighbours' kernel mean (a wall row with a vanishing diagonal amplifies its
    # right-hand side far past that)
    Td = d["time"] * np.sqrt(scene.gravity_magnitude / V.ZHOU_H)
    away = (Td < tip) | (Td > tip + 0.3)
    assert d["wall_pressure_gap"][away].max() < 0.5


def test_koshizuka_oka_column_front_leads_after_the_collapse(tmp_path):
    """PySPH's dam break (a column 1 m x 2 m, benchmarks/pysph_dambreak.py) at 10
    particles across: on the frictionless bed the front leads Koshizuka & Oka's from
    T = 1.5 to 3 and lies within 20% of every point up to T = 3."""
    scene = load_scene(CASES / "koshizuka_oka_1996.toml", overrides=["numerics.dx=0.1", "output.interval=0.05"])
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "completed"
    p = V.read_probes(tmp_path / "probes.csv")
    T, Z = V.koshizuka_oka_model(p["time"], p["front"], 1.0 - 0.5 * scene.numerics.dx, 1.0)
    te, ze = V.koshizuka_oka()["front"]
    keep = te <= 3.0
    relative = np.interp(te[keep], T, Z) / ze[keep] - 1.0
    assert np.all(relative[te[keep] >= 1.5] > 0.0)
    assert np.abs(relative).max() < 0.2
