"""benchmarks/pysph_zhou.py's readings of PySPH's particles (PySPH itself is not needed)."""
import numpy as np
import pytest

from benchmark_modules import load
from sph import validation as V
from sph.scene import load_scene


def test_depths_are_the_case_files_gauges_on_the_particles():
    from sph.particles import FLUID
    from sph.probes import ProbeState, probe_value

    bench = load("pysph_zhou.py")
    dx, h = 0.02, 0.05
    probe = next(p for p in load_scene("zhou_1999").probes if p.name == "H1")
    assert probe.type == "depth"
    x0 = probe.x
    x, y = np.meshgrid(np.arange(2.6, 2.85, dx) + dx / 2, np.arange(0.0, 0.3 - 1e-9, dx) + dx / 2)
    fx, fy = x.ravel(), y.ravel()
    spray = (np.array([x0]), np.array([0.55]))  # a drop high above the gauge
    frames_x = np.stack([fx, np.concatenate([fx[:-1], spray[0]])])
    frames_y = np.stack([fy, np.concatenate([fy[:-1], spray[1]])])
    d = bench.depths(frames_x, frames_y, probe, dx, h)
    assert d[0] == pytest.approx(0.3, abs=1e-12)  # a column of cells reads its height
    n = fx.size
    direct = probe_value(probe, ProbeState(np.column_stack([frames_x[1], frames_y[1]]), np.zeros((n, 2)),
                                           np.zeros(n), np.full(n, FLUID), np.full(n, -1), np.zeros(n, bool), dx, h))
    assert d[1] == direct > 0.3  # the drop's volume counts, as on a wave gauge


def _right_wall_layers(dx, W):
    """Two layers of PySPH wall particles behind the wall x = W, up to 0.4 m: (ys, x, y)."""
    ys = np.arange(0.0, 0.4, dx) + dx / 2
    return ys, np.concatenate([np.full(ys.size, W + dx / 2), np.full(ys.size, W + 1.5 * dx)]), np.concatenate([ys, ys])


def test_wall_pressure_is_the_first_layers_mean_over_the_band():
    bench = load("pysph_zhou.py")
    dx, W = 0.02, 3.22
    ys, bx, by = _right_wall_layers(dx, W)
    bp = np.stack([np.concatenate([ys, 100 + ys]), np.concatenate([2 * ys, 200 + ys])])  # two frames
    p = bench.wall_pressure(bx, by, bp, W, dx, (0.115, 0.205))
    band = ys[(ys >= 0.115) & (ys <= 0.205)]
    assert p == pytest.approx([band.mean(), 2 * band.mean()])
    with pytest.raises(ValueError, match="first layer"):
        bench.wall_pressure(bx, by, bp, W, dx, (0.5, 0.6))


def test_the_point_pressure_is_linear_between_the_first_layers_particles():
    bench = load("pysph_zhou.py")
    dx, W = 0.0118, 3.22
    ys, bx, by = _right_wall_layers(dx, W)
    bp = np.stack([np.concatenate([3 * ys + 1, 0 * ys]), np.concatenate([-ys, 100 + ys])])  # linear in y
    assert bench.wall_point_pressure(bx, by, bp, W, dx, 0.12) == pytest.approx([3 * 0.12 + 1, -0.12])
    with pytest.raises(ValueError, match="first layer"):
        bench.wall_point_pressure(bx, by, bp, W, dx, 0.5)


def test_measures_of_the_records_own_depths_are_exact():
    """The record's own series, as the model, at the first end of the case file's clock:
    H1 exact there (and not at the other end), the record's values one per end."""
    bench = load("pysph_zhou.py")
    scene = load_scene("zhou_1999")
    files = {c.probe: c.data[0].file for c in scene.validation if c.probe in ("H1", "H2", "P1")}
    ends, _ = V.clock_offsets(next(c for c in scene.validation if c.probe == "P1").clock)
    assert len(ends) == 2 and bench.record_probe(scene).name == "P1"
    e = V.zhou(ends[0], files=files)
    T, H1 = e["H1"]  # the model at the record's own times: H1 exact
    t = T / np.sqrt(9.81 / V.ZHOU_H)
    H1 = H1 * V.ZHOU_H
    H2 = np.interp(T, *e["H2"]) * V.ZHOU_H
    P = np.interp(T, *e["P"]) * 1000.0 * 9.81 * V.ZHOU_H
    front = 1.19 + 0.8 * t  # reaches H2 (2.228 m) at t = 1.2975 s
    m = bench.measures(scene, t, H1, H2, P, front)
    assert m["clock_offset_s"] == list(ends)
    assert m["H1_rms"][0] < 1e-12 < m["H1_rms"][1] and 0.0 < m["H2_rms"][0] < 0.05
    T_H2 = (2.228 - 1.19) / 0.8 * np.sqrt(9.81 / V.ZHOU_H)
    assert T[T < T_H2].max() <= m["front_H2"] <= T[T >= T_H2].min()
    assert np.isnan(bench.arrival(T, front, 10.0))
    record = [V.held_crossing(*V.zhou(t0)["P"], 0.25) for t0 in ends]
    assert m["experiment"]["rise"] == pytest.approx(record) and record[0] > record[1]
