"""Failures are early, clear and lossless: blow-up causes, interruption, kill and resume."""
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyvista as pv
import pytest

import sph.stepping as stepping
from sph.output import read_pvd
from sph.pressure import PressureSolveError
from sph.scene import load_scene
from sph.simulation import run

CASES = Path(__file__).resolve().parents[1] / "cases"
SCENE = CASES / "martin_moyce_square.toml"
COARSE = ["numerics.dx=0.0057"]


def outputs_intact(out):
    frames = read_pvd(out / "particles.pvd")
    for _, name in frames:
        pv.read(out / name)
    rows = np.genfromtxt(out / "probes.csv", delimiter=",", names=True)
    json.loads((out / "summary.json").read_text())
    return frames, rows


def test_a_loop_that_does_not_converge_is_retried_then_reported(tmp_path):
    scene = load_scene(SCENE, overrides=COARSE + ["numerics.max_iterations=1", "numerics.tolerance=1e-12"])
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "diverged: implicit loop did not converge"
    assert "after 4 time-step halvings" in result["message"] and "at step 1" in result["message"]
    assert result["step_retries"] == 4  # the halvings of the step that failed count
    outputs_intact(tmp_path)


def test_a_time_step_below_min_dt_stops_the_run_with_its_cause(tmp_path):
    """The time step falls below numerics.min_dt (here at once: the Courant step of the
    coarse square is about 1e-3 s): the run stops at its first step, names the cause
    and keeps its outputs."""
    result = run(load_scene(SCENE, overrides=COARSE + ["numerics.min_dt=0.01"]), tmp_path, quiet=True)
    assert result["status"] == "diverged: time step below numerics.min_dt"
    assert "dt = " in result["message"] and result["step_retries"] == 0
    outputs_intact(tmp_path)


def test_a_failing_pressure_solve_is_reported(tmp_path, monkeypatch):
    def fail(*args, **kwargs):
        raise PressureSolveError("pressure solve did not converge: forced")

    monkeypatch.setattr(stepping, "solve_pressure", fail)
    result = run(load_scene(SCENE, overrides=COARSE), tmp_path, quiet=True)
    assert result["status"] == "diverged: pressure solve failed"
    outputs_intact(tmp_path)


@pytest.mark.parametrize("poison, cause", [
    (lambda s: s.velocity.__setitem__((3, 0), np.nan), "NaN or infinite value"),
    (lambda s: s.positions.__setitem__((3, 0), -0.01), "particle outside the tank"),
    (lambda s: s.velocity.__setitem__((3, 0), 50.0), "speed above the limit"),
])
def test_each_blow_up_cause_stops_the_run_naming_the_particle(tmp_path, monkeypatch, poison, cause):
    original = stepping.Stepper.step

    def step(self, state, dt, geom=None):
        new, rep = original(self, state, dt, geom)
        if new.step == 5:
            poison(new)
        return new, rep

    monkeypatch.setattr(stepping.Stepper, "step", step)
    result = run(load_scene(SCENE, overrides=COARSE), tmp_path, quiet=True)
    assert result["status"] == f"diverged: {cause}"
    assert "(particle 3)" in result["message"] and "at step 5" in result["message"]
    assert "after 4 time-step halvings" in result["message"]  # a blow-up that every retry repeats
    frames, rows = outputs_intact(tmp_path)
    assert len(rows) == 4  # the good steps are kept
    assert (tmp_path / "checkpoint.npz").exists()


def test_a_transient_particle_is_retried_with_a_smaller_step(tmp_path, monkeypatch):
    """A step whose new state has one particle shot out is retried at dt/2 (as a
    loop that does not converge is): the run goes on and counts the retry."""
    original = stepping.Stepper.step
    poisoned = []

    def step(self, state, dt, geom=None):
        new, rep = original(self, state, dt, geom)
        if new.step == 5 and not poisoned:  # the first try of step 5 only
            poisoned.append(dt)
            new.velocity[3, 0] = 50.0
        return new, rep

    monkeypatch.setattr(stepping.Stepper, "step", step)
    result = run(load_scene(SCENE, overrides=COARSE + ["numerics.end_time=0.01"]), tmp_path, quiet=True)
    assert result["status"] == "completed" and result["step_retries"] == 1
    outputs_intact(tmp_path)


def test_a_non_finite_iterate_in_the_implicit_loop_is_retried_with_a_smaller_step(tmp_path, monkeypatch):
    """A pass whose positions come out non-finite fails the step's implicit loop (the
    next pass could not search neighbours there): the step is taken again at dt/2."""
    original = stepping.Stepper._pass
    poisoned = []

    def poisoned_pass(self, *args, **kwargs):
        p, u, r, info = original(self, *args, **kwargs)
        if self.step_count == 5 and not poisoned:
            poisoned.append(True)
            r = r.copy()
            r[3] = np.nan
        return p, u, r, info

    original_step = stepping.Stepper.step

    def step(self, state, dt, geom=None):
        self.step_count = state.step + 1
        return original_step(self, state, dt, geom)

    monkeypatch.setattr(stepping.Stepper, "_pass", poisoned_pass)
    monkeypatch.setattr(stepping.Stepper, "step", step)
    result = run(load_scene(SCENE, overrides=COARSE + ["numerics.end_time=0.01"]), tmp_path, quiet=True)
    assert poisoned and result["status"] == "completed" and result["step_retries"] == 1
    outputs_intact(tmp_path)


def _start(out, *extra):
    # a test run in the background of a non-interactive shell ignores SIGINT, and a child
    # inherits an ignored signal (Python then installs no KeyboardInterrupt); a handled
    # one is reset to the default at exec: so the run sees Ctrl-C as a terminal gives it
    args = [sys.executable, "-X", "faulthandler", "-m", "sph.cli", "run", str(SCENE), "--out", str(out), "--quiet",
            "--set", "numerics.dx=0.0057", "--set", "numerics.end_time=0.06",
            "--set", "output.interval=0.005", "--set", "output.checkpoint_steps=7", *extra]
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:  # (cwd: a core file of a run aborted by the test below stays in the test's folder)
        return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=Path(out).parent)
    finally:
        signal.signal(signal.SIGINT, before)


def _wait_for_checkpoint(out, proc, timeout=120):
    start = time.time()
    while not (out / "checkpoint.npz").exists():
        assert proc.poll() is None and time.time() - start < timeout
        time.sleep(0.05)
    time.sleep(0.3)


def test_kill_and_resume_gives_the_same_frames_and_probes(tmp_path):
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    assert _start(whole).wait() == 0
    proc = _start(killed)
    _wait_for_checkpoint(killed, proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    outputs = read_pvd(killed / "particles.pvd")
    for _, name in outputs:  # everything listed is complete after kill -9
        pv.read(killed / name)
    resumed = _start(killed, "--resume")
    assert resumed.wait() == 0, resumed.stderr.read().decode()
    assert (whole / "probes.csv").read_text() == (killed / "probes.csv").read_text()
    assert read_pvd(whole / "particles.pvd") == read_pvd(killed / "particles.pvd")
    for _, name in read_pvd(whole / "particles.pvd"):
        a, b = pv.read(whole / name), pv.read(killed / name)
        assert np.array_equal(a.points, b.points)
        assert np.array_equal(a.point_data["velocity"], b.point_data["velocity"])


def test_ctrl_c_stops_cleanly(tmp_path):
    # a long run that must still be running when the signal comes: c_a = 0.2, at which
    # the a/10 column does not fail by chance as it can at the case's 0.05
    proc = _start(tmp_path, "--set", "numerics.end_time=5.0", "--set", "physics.artificial_viscosity=0.2")
    _wait_for_checkpoint(tmp_path, proc)
    proc.send_signal(signal.SIGINT)
    try:
        code = proc.wait(timeout=60)
    except subprocess.TimeoutExpired:  # what the run was doing (faulthandler: -X faulthandler)
        proc.send_signal(signal.SIGABRT)
        try:
            _, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
        pytest.fail("the run did not stop within 60 s of SIGINT; where it was (stderr):\n" + err.decode())
    assert code == 130
    assert "interrupted" in proc.stderr.read().decode()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    frames, rows = outputs_intact(tmp_path)
    assert frames[-1][0] == pytest.approx(summary["final_time"])


def test_a_moving_lid_drags_the_water(tmp_path):
    scene = load_scene(CASES / "martin_moyce_square.toml", overrides=[
        "tank.length=0.1", "tank.height=0.1", "tank.lid=true", "tank.lid_velocity=0.05",
        "water=[{x=[0.0, 0.1], y=[0.0, 0.1]}]", "numerics.dx=0.005", "fluid.gravity=[0.0, 0.0]",
        "fluid.viscosity=1e-3", "probes=[]", "validation=[]", "numerics.end_time=0.05", "physics.shifting=0"])
    result = run(scene, tmp_path, quiet=True)
    assert result["status"] == "completed"
    last = pv.read(tmp_path / read_pvd(tmp_path / "particles.pvd")[-1][1])
    fluid = last.point_data["kind"] == 0
    y = last.points[:, 1]
    u = last.point_data["velocity"][:, 0]
    top = fluid & (y > 0.09)
    bottom = fluid & (y < 0.05)
    assert u[top].mean() > 0.05 * 0.05  # dragged along +x under the lid
    assert u[top].mean() > 5 * abs(u[bottom].mean())
