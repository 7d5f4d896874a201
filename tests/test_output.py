"""Tests of sph.output: formats, round trips, resume, and survival of kill -9."""

from __future__ import annotations

import json
import math
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
import warnings

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")

import sph.output as so
from sph.output import (
    FrameWriter,
    ProbeWriter,
    atomic_write_bytes,
    atomic_write_text,
    load_checkpoint,
    read_pvd,
    remove_stale_temporaries,
    save_checkpoint,
    write_summary,
)


def _temporaries(folder) -> list[str]:
    return sorted(n for n in os.listdir(folder) if n.startswith(".") and n.endswith(".tmp"))


def _particles(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-1.0, 2.0, size=(n, 2))
    data = {
        "pressure": rng.normal(1e5, 1e3, size=n),
        "velocity": rng.normal(size=(n, 2)),
        "kind": (rng.random(n) < 0.3).astype(np.int64),
        "free_surface": rng.random(n) < 0.2,  # bool on purpose
        "density": rng.normal(1000.0, 1.0, size=n).astype(np.float32),
        "stress": rng.normal(size=(n, 4)),
    }
    return pos, data


# ---------------------------------------------------------------------------
# atomic writes
# ---------------------------------------------------------------------------


def test_atomic_write_replaces_and_leaves_no_temporary(tmp_path):
    p = tmp_path / "a.txt"
    atomic_write_text(p, "first\n")
    atomic_write_text(p, "second\nline ünïcode\n")
    assert p.read_text(encoding="utf-8") == "second\nline ünïcode\n"
    atomic_write_bytes(tmp_path / "b.bin", b"\x00\x01\xff")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01\xff"
    assert _temporaries(tmp_path) == []


def test_atomic_write_failure_keeps_old_file(tmp_path, monkeypatch):
    p = tmp_path / "keep.txt"
    atomic_write_text(p, "old")
    with pytest.raises(TypeError):
        atomic_write_bytes(p, "not bytes")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        atomic_write_text(p, b"bytes")  # type: ignore[arg-type]

    def boom(src, dst):
        raise OSError("simulated failure at rename")

    monkeypatch.setattr(so.os, "replace", boom)
    with pytest.raises(OSError, match="simulated"):
        atomic_write_text(p, "new")
    monkeypatch.undo()
    assert p.read_text() == "old"
    assert _temporaries(tmp_path) == []


def test_stale_temporaries_removed_only_for_dead_writers(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".particles_00003.vtu.{dead.pid}-0123abcd.tmp"
    live = tmp_path / f".probes.csv.{os.getppid()}-89abcdef.tmp"
    other = tmp_path / ".hidden_user_file"
    for f in (stale, live, other):
        f.write_text("x")
    removed = remove_stale_temporaries(tmp_path)
    assert removed == [stale.name]
    assert not stale.exists() and live.exists() and other.exists()
    live.unlink()
    stale.write_text("partial")
    FrameWriter(tmp_path)  # construction cleans too
    assert not stale.exists()


# ---------------------------------------------------------------------------
# frames + PVD
# ---------------------------------------------------------------------------


def test_frame_round_trip(tmp_path):
    n = 57
    pos, data = _particles(n)
    fw = FrameWriter(tmp_path / "out")  # created if missing
    path = fw.write(0.25, pos, data)
    assert os.path.basename(path) == "particles_00000.vtu"
    assert fw.frames == [(0.25, "particles_00000.vtu")]

    m = pv.read(path)
    assert isinstance(m, pv.UnstructuredGrid)
    assert m.n_points == n and m.n_cells == n
    assert set(np.unique(m.celltypes)) == {int(pv.CellType.VERTEX)}
    np.testing.assert_array_equal(m.points[:, :2], pos)
    np.testing.assert_array_equal(m.points[:, 2], 0.0)

    np.testing.assert_array_equal(m.point_data["pressure"], data["pressure"])
    vel = m.point_data["velocity"]
    assert vel.shape == (n, 3)
    np.testing.assert_array_equal(vel[:, :2], data["velocity"])
    np.testing.assert_array_equal(vel[:, 2], 0.0)
    for name in ("kind", "free_surface"):
        arr = m.point_data[name]
        assert arr.shape == (n,)
        assert np.issubdtype(arr.dtype, np.integer), (name, arr.dtype)
        np.testing.assert_array_equal(arr, np.asarray(data[name]).astype(int))
    assert m.point_data["density"].dtype == np.float32
    np.testing.assert_array_equal(m.point_data["density"], data["density"])
    assert m.point_data["stress"].shape == (n, 4)
    np.testing.assert_array_equal(m.point_data["stress"], data["stress"])
    assert float(m.field_data["TimeValue"][0]) == 0.25


def test_frame_rejects_bad_input(tmp_path):
    fw = FrameWriter(tmp_path)
    pos, data = _particles(10)
    with pytest.raises(ValueError):
        fw.write(0.0, pos[:, 0], data)
    with pytest.raises(ValueError):
        fw.write(0.0, pos, {"pressure": np.zeros(9)})
    with pytest.raises(ValueError):
        fw.write(0.0, pos, {"t": np.zeros((10, 2, 2))})
    with pytest.raises(TypeError):
        fw.write(0.0, pos, {"s": np.array(["a"] * 10)})
    assert fw.frames == [] and not os.path.exists(fw.pvd_path)
    assert _temporaries(tmp_path) == []


def test_pvd_is_a_pyvista_time_series(tmp_path):
    times = [0.0, 0.1, 1.0 / 3.0, 0.7, 2.5e-3 + 1.0]
    fw = FrameWriter(tmp_path)
    pressures = {}
    for i, t in enumerate(times):
        pos, data = _particles(20 + i, seed=i)
        fw.write(t, pos, data)
        pressures[t] = data["pressure"]
    pvd = tmp_path / "particles.pvd"
    assert read_pvd(pvd) == [(t, f"particles_{i:05d}.vtu") for i, t in enumerate(times)]

    r = pv.get_reader(str(pvd))
    assert r.time_values == times  # exact: times are written with repr precision
    for t in (times[3], times[1], times[2]):
        r.set_active_time_value(t)
        block = r.read()
        mesh = block[0]
        np.testing.assert_array_equal(mesh.point_data["pressure"], pressures[t])
        assert mesh.n_points == len(pressures[t])


def test_frame_resume_drops_later_frames(tmp_path):
    fw = FrameWriter(tmp_path)
    for i in range(6):
        pos, data = _particles(5, seed=i)
        fw.write(0.1 * i, pos, data)
    # an orphan (frame renamed into place, then killed before the PVD update)
    # and a stale temporary of a dead writer
    orphan = tmp_path / "particles_00006.vtu"
    orphan.write_bytes((tmp_path / "particles_00005.vtu").read_bytes())
    stale = tmp_path / ".particles.pvd.999999999-00000000.tmp"
    stale.write_text("<partial")

    fw2 = FrameWriter(tmp_path, resume_time=0.30000000000000004 - 1e-13)  # == 0.1*3 within tol
    assert [t for t, _ in fw2.frames] == [0.0, 0.1, 0.2, 0.1 * 3]
    listed = [f for _, f in read_pvd(tmp_path / "particles.pvd")]
    assert listed == [f"particles_{i:05d}.vtu" for i in range(4)]
    assert sorted(n for n in os.listdir(tmp_path) if n.endswith(".vtu")) == listed
    assert not orphan.exists() and not stale.exists()

    pos, data = _particles(5, seed=42)
    path = fw2.write(0.35, pos, data)
    assert os.path.basename(path) == "particles_00004.vtu"
    r = pv.get_reader(str(tmp_path / "particles.pvd"))
    assert r.time_values == [0.0, 0.1, 0.2, 0.1 * 3, 0.35]
    r.set_active_time_value(0.35)
    np.testing.assert_array_equal(r.read()[0].point_data["pressure"], data["pressure"])

    # resuming before the first frame leaves no PVD (an empty one is unreadable)
    FrameWriter(tmp_path, resume_time=-1.0)
    assert not (tmp_path / "particles.pvd").exists()
    assert not [n for n in os.listdir(tmp_path) if n.endswith(".vtu")]


def test_fresh_start_discards_previous_series(tmp_path):
    fw = FrameWriter(tmp_path)
    for i in range(3):
        fw.write(float(i), *_particles(4, seed=i))
    fw2 = FrameWriter(tmp_path)
    assert fw2.frames == [] and fw2.next_index == 0
    assert not (tmp_path / "particles.pvd").exists()
    assert not [n for n in os.listdir(tmp_path) if n.endswith(".vtu")]


def test_frame_same_time_replaces_earlier_time_rejected(tmp_path):
    fw = FrameWriter(tmp_path)
    fw.write(0.0, *_particles(4, seed=0))
    fw.write(0.5, *_particles(4, seed=1))
    pos, data = _particles(6, seed=2)
    path = fw.write(0.5, pos, data)  # e.g. rewritten after a resume at 0.5
    assert os.path.basename(path) == "particles_00001.vtu"
    assert read_pvd(tmp_path / "particles.pvd") == [(0.0, "particles_00000.vtu"), (0.5, "particles_00001.vtu")]
    assert pv.read(path).n_points == 6
    with pytest.raises(ValueError):
        fw.write(0.25, pos, data)
    assert fw.next_index == 2


def test_empty_point_data_and_zero_particles(tmp_path):
    fw = FrameWriter(tmp_path)
    m = pv.read(fw.write(0.0, np.zeros((0, 2)), {"pressure": np.zeros(0)}))
    assert m.n_points == 0
    m = pv.read(fw.write(1.0, np.ones((3, 2))))
    assert m.n_points == 3


# ---------------------------------------------------------------------------
# probes
# ---------------------------------------------------------------------------


def test_probes_header_rows_nan_and_flush(tmp_path):
    pw = ProbeWriter(tmp_path, ["p_gauge1", "h_left"])
    f = tmp_path / "probes.csv"
    assert f.read_text() == "time,p_gauge1,h_left\n"  # written at construction
    pw.add(0.0, [101325.0, float("nan")])
    pw.add(1e-3, np.array([0.1, 1.0 / 3.0]))
    assert f.read_text() == "time,p_gauge1,h_left\n"  # not yet flushed
    pw.flush()
    text = f.read_text()
    assert text == "time,p_gauge1,h_left\n0.0,101325.0,nan\n0.001,0.1,0.3333333333333333\n"
    pw.add(2e-3, [np.float32(2.5), -np.inf])
    pw.flush()  # whole file rewritten
    rows = np.loadtxt(f, delimiter=",", skiprows=1, ndmin=2)
    assert rows.shape == (3, 3)
    assert math.isnan(rows[0, 2]) and rows[2, 2] == -np.inf
    assert rows[1, 2] == 1.0 / 3.0  # repr precision: exact
    assert len(pw) == 3 and pw.times == [0.0, 1e-3, 2e-3]
    with pytest.raises(ValueError):
        pw.add(3e-3, [1.0])
    with pytest.raises(ValueError):
        ProbeWriter(tmp_path / "x", ["a,b"])
    assert _temporaries(tmp_path) == []


def test_probes_resume_truncates(tmp_path):
    pw = ProbeWriter(tmp_path, ["a", "b"])
    for i in range(10):
        pw.add(i * 0.1, [i, 2 * i])
    pw.flush()
    pw2 = ProbeWriter(tmp_path, ["a", "b"], resume_time=0.1 * 4)
    assert pw2.times == [i * 0.1 for i in range(5)]
    rows = np.loadtxt(tmp_path / "probes.csv", delimiter=",", skiprows=1, ndmin=2)
    np.testing.assert_array_equal(rows[:, 1], np.arange(5.0))  # truncated on disk at once
    pw2.add(0.45, [99.0, 98.0])
    pw2.flush()
    rows = np.loadtxt(tmp_path / "probes.csv", delimiter=",", skiprows=1, ndmin=2)
    assert rows.shape == (6, 3) and rows[-1].tolist() == [0.45, 99.0, 98.0]
    with pytest.raises(ValueError, match="header"):
        ProbeWriter(tmp_path, ["a", "c"], resume_time=1.0)
    # resuming past the last row on disk means rows were lost: warn
    with pytest.warns(RuntimeWarning, match="rows were lost"):
        pw3 = ProbeWriter(tmp_path, ["a", "b"], resume_time=2.0)
    assert len(pw3) == 6
    # a fresh start replaces the old file
    ProbeWriter(tmp_path, ["a", "c"])
    assert (tmp_path / "probes.csv").read_text() == "time,a,c\n"
    # no rows and a resume at t = 0 (a checkpoint of the start): nothing lost, no warning;
    # no rows and a later resume time: rows were lost
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        assert len(ProbeWriter(tmp_path, ["a", "c"], resume_time=0.0)) == 0
    with pytest.warns(RuntimeWarning, match=r"t=None\) is before the resume time 0.1"):
        ProbeWriter(tmp_path, ["a", "c"], resume_time=0.1)


# ---------------------------------------------------------------------------
# summary
# ---------------------------------------------------------------------------


def test_summary_json(tmp_path):
    summary = {
        "steps": np.int64(1200),
        "dt": np.float32(0.5),
        "max_error": float("nan"),
        "energy": np.array([1.0, np.nan, np.inf]),
        "ok": np.bool_(True),
        "nested": {"z": [np.float64(0.1), (1, 2)], 3: "int key"},
        "case": "dam_break",
        "none": None,
    }
    path = write_summary(tmp_path / "s", summary)

    def no_constants(name):
        raise AssertionError(f"non-standard JSON constant {name}")

    text = open(path).read()
    data = json.loads(text, parse_constant=no_constants)
    assert data == {
        "steps": 1200, "dt": 0.5, "max_error": None, "energy": [1.0, None, None], "ok": True,
        "nested": {"z": [0.1, [1, 2]], "3": "int key"}, "case": "dam_break", "none": None,
    }
    assert type(data["steps"]) is int and text.startswith("{\n  ")
    assert _temporaries(tmp_path / "s") == []


# ---------------------------------------------------------------------------
# checkpoint
# ---------------------------------------------------------------------------


def _bits_equal(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def test_checkpoint_round_trip_exact(tmp_path):
    assert load_checkpoint(tmp_path) is None
    rng = np.random.default_rng(12345)
    weird = np.array([0.1, -0.0, np.nan, np.inf, 5e-324, 1.0 / 3.0])
    weird_nan = np.frombuffer(np.uint64(0x7FF8DEADBEEF0001).tobytes(), dtype=np.float64)  # NaN payload
    mt = np.random.Generator(np.random.MT19937(7))
    state = {
        "x": rng.random((1000, 2)),
        "v": np.asfortranarray(rng.normal(size=(7, 3))),
        "weird": np.concatenate([weird, weird_nan]),
        "f32": rng.random(5).astype(np.float32),
        "kind": np.array([0, 1, 1, 0], dtype=np.int8),
        "ids": np.arange(5, dtype=np.uint64),
        "mask": np.array([True, False]),
        "zero_d": np.array(2.5),
        "empty": np.zeros((0, 2)),
        "np_f64": np.float64(0.1) + np.float64(0.2),
        "np_i32": np.int32(-7),
        "np_f32": np.float32(1e-8),
        "step": 123456,
        "big": 2**100 + 1,
        "time": 0.1 + 0.2,
        "neg_zero": -0.0,
        "nan": float("nan"),
        "flag": True,
        "name": "dam_break ü",
        "nothing": None,
        "blob": b"\x00\xff",
        "pair": (1, 2.5),
        "list": [1, "a", None],
        "rng": rng.bit_generator.state,
        "mt": mt.bit_generator.state,  # contains a uint32 ndarray
        "tricky": {"__tuple__": 1},
    }
    save_checkpoint(tmp_path, state)
    assert _temporaries(tmp_path) == []
    back = load_checkpoint(tmp_path)
    assert list(back) == list(state)
    for key in ("x", "v", "weird", "f32", "kind", "ids", "mask", "zero_d", "empty"):
        assert isinstance(back[key], np.ndarray), key
        assert _bits_equal(back[key], state[key]), key
    for key in ("np_f64", "np_i32", "np_f32"):
        assert type(back[key]) is type(state[key]) and _bits_equal(back[key], state[key]), key
    for key in ("step", "big", "time", "flag", "name", "nothing", "blob", "pair", "list", "tricky"):
        assert type(back[key]) is type(state[key]) and back[key] == state[key], key
    assert math.copysign(1.0, back["neg_zero"]) == -1.0 and math.isnan(back["nan"])
    assert back["time"].hex() == (0.1 + 0.2).hex()

    expected = rng.random(10)
    g = np.random.default_rng()
    g.bit_generator.state = back["rng"]
    np.testing.assert_array_equal(g.random(10), expected)
    expected_mt = mt.normal(size=10)
    g2 = np.random.Generator(np.random.MT19937())
    g2.bit_generator.state = back["mt"]
    np.testing.assert_array_equal(g2.normal(size=10), expected_mt)

    # a failing save keeps the previous checkpoint intact
    with pytest.raises(TypeError):
        save_checkpoint(tmp_path, {"bad": np.array([object()], dtype=object)})
    with pytest.raises(TypeError):
        save_checkpoint(tmp_path, {"bad": {1, 2}})
    assert _bits_equal(load_checkpoint(tmp_path)["x"], state["x"])
    assert _temporaries(tmp_path) == []
    assert _bits_equal(load_checkpoint(tmp_path / "checkpoint.npz")["x"], state["x"])


# ---------------------------------------------------------------------------
# kill -9 at random moments
# ---------------------------------------------------------------------------

N_KILL = 1500
KILL_TRIALS = 8
PROBE_NAMES = ["p_a", "u_b", "step"]

_WRITER = textwrap.dedent(
    """
    import sys
    import numpy as np
    from sph.output import (FrameWriter, ProbeWriter, load_checkpoint,
                            save_checkpoint, write_summary)

    out, n, nsteps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    dt = 1e-3
    ck = load_checkpoint(out)
    if ck is None:
        step, resume = 0, None
        rng = np.random.default_rng(2024)
        x = rng.random((n, 2))
    else:
        step, resume, x = int(ck["step"]), float(ck["time"]), ck["x"]
        rng = np.random.default_rng()
        rng.bit_generator.state = ck["rng"]
    fw = FrameWriter(out, resume_time=resume)
    pw = ProbeWriter(out, {names!r}, resume_time=resume)

    def frame(t):
        fw.write(t, x, {{"pressure": x[:, 0] * 1e3, "velocity": x - 0.5,
                        "kind": (x[:, 1] > 0.9).astype(int),
                        "free_surface": x[:, 1] > 0.8}})

    if resume is None:
        frame(0.0)
    print("ready", flush=True)
    while step < nsteps:
        step += 1
        t = step * dt
        x = x + 0.01 * rng.standard_normal(x.shape)
        pw.add(t, [x[0, 0], float("nan") if step % 7 == 0 else x[1, 1], step])
        if step % 2 == 0:
            frame(t)
            pw.flush()
        if step % 5 == 0:
            # outputs first, checkpoint last: the checkpoint must never be
            # ahead of what is on disk, or a kill between the two loses rows
            pw.flush()
            save_checkpoint(out, {{"step": step, "time": t, "x": x,
                                   "rng": rng.bit_generator.state}})
        if step % 9 == 0:
            write_summary(out, {{"step": step, "time": t, "xmax": x.max(), "done": False}})
    pw.flush()
    write_summary(out, {{"step": step, "time": step * dt, "xmax": x.max(), "done": True}})
    """
).format(names=PROBE_NAMES)


def _start_writer(out, nsteps):
    return subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(out), str(N_KILL), str(nsteps)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _check_consistent(out):
    """Every output on disk is complete; returns the PVD frame list."""
    frames = []
    pvd = out / "particles.pvd"
    if pvd.exists():
        frames = read_pvd(pvd)
        assert frames, "a PVD without frames was written"
        times = [t for t, _ in frames]
        assert times == sorted(set(times))
        for _, fname in frames:
            assert not fname.startswith(".")
            m = pv.read(str(out / fname))
            assert m.n_points == N_KILL
            assert m.point_data["velocity"].shape == (N_KILL, 3)
            assert set(m.point_data.keys()) >= {"pressure", "velocity", "kind", "free_surface"}
        r = pv.get_reader(str(pvd))
        assert r.time_values == times
        r.set_active_time_value(times[-1])
        assert r.read()[0].n_points == N_KILL
    probes = out / "probes.csv"
    if probes.exists():
        lines = probes.read_text().splitlines()
        assert lines[0] == ",".join(["time", *PROBE_NAMES])
        assert all(len(line.split(",")) == 4 for line in lines[1:])
        if len(lines) > 1:
            rows = np.loadtxt(probes, delimiter=",", skiprows=1, ndmin=2)
            assert rows.shape == (len(lines) - 1, 4)
            assert np.all(np.diff(rows[:, 0]) > 0)
    ck = load_checkpoint(out)
    if ck is not None:
        assert ck["x"].shape == (N_KILL, 2) and isinstance(ck["rng"], dict)
    summary = out / "summary.json"
    if summary.exists():
        assert "step" in json.loads(summary.read_text())
    return frames


def test_kill9_leaves_complete_outputs_and_resumes_bit_identically(tmp_path):
    out = tmp_path / "killed"
    rnd = random.Random()
    for _ in range(KILL_TRIALS):
        p = _start_writer(out, nsteps=10**9)  # never finishes by itself
        line = p.stdout.readline()  # blocks until the writer is in its loop
        assert line.strip() == "ready", p.stderr.read()
        time.sleep(rnd.uniform(0.05, 0.4))
        assert p.poll() is None, p.stderr.read()
        os.kill(p.pid, signal.SIGKILL)
        p.wait(timeout=30)
        p.stdout.close()
        p.stderr.close()
        assert p.returncode == -signal.SIGKILL
        _check_consistent(out)

    # finish the run a few steps past the last checkpoint: the temporaries of
    # the killed processes are cleaned, and everything equals an
    # uninterrupted run to the same step
    ck = load_checkpoint(out)
    nsteps = (int(ck["step"]) if ck is not None else 0) + 12
    p = _start_writer(out, nsteps)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert _temporaries(out) == []
    frames = _check_consistent(out)

    ref = tmp_path / "reference"
    p = _start_writer(ref, nsteps)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert frames == read_pvd(ref / "particles.pvd")
    assert len(frames) == nsteps // 2 + 1
    assert (out / "probes.csv").read_bytes() == (ref / "probes.csv").read_bytes()
    assert len((out / "probes.csv").read_text().splitlines()) == nsteps + 1
    assert (out / "summary.json").read_bytes() == (ref / "summary.json").read_bytes()
    last = frames[-1][1]
    a, b = pv.read(str(out / last)), pv.read(str(ref / last))
    np.testing.assert_array_equal(a.points, b.points)
    for name in ("pressure", "velocity", "kind", "free_surface"):
        np.testing.assert_array_equal(a.point_data[name], b.point_data[name])
