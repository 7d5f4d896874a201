"""``sph run`` from the command line: outputs, bad input, blow-ups, resume."""
import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pyvista as pv
import pytest

from sph.cli import main
from sph.output import read_pvd

CASES = Path(__file__).resolve().parents[1] / "cases"
SCENE = str(CASES / "martin_moyce_square.toml")
COARSE = ["--set", "numerics.dx=0.0057"]  # 10 x 10 fluid particles


def test_a_short_run_writes_frames_probes_and_summary(tmp_path):
    out = tmp_path / "run"
    code = main(["run", SCENE, "--out", str(out), *COARSE, "--set", "numerics.end_time=0.02",
                 "--set", "output.interval=0.01", "--quiet"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("name", "fluid_particles", "wall_particles", "steps", "wall_clock_s",
                "iterations_mean", "iterations_max", "final_time", "status"):
        assert key in summary
    assert summary["status"] == "completed" and summary["fluid_particles"] == 100
    assert summary["final_time"] == pytest.approx(0.02)
    frames = read_pvd(out / "particles.pvd")
    assert [t for t, _ in frames] == pytest.approx([0.0, 0.01, 0.02])
    reader = pv.get_reader(str(out / "particles.pvd"))
    assert reader.time_values == pytest.approx([0.0, 0.01, 0.02])
    reader.set_active_time_value(0.01)
    mesh = reader.read()
    mesh = mesh[0] if isinstance(mesh, pv.MultiBlock) else mesh
    for name in ("pressure", "velocity", "kind", "free_surface", "wall_id", "normal"):
        assert name in mesh.point_data.keys()
    from sph.particles import scene_particles
    from sph.scene import load_scene
    particles = scene_particles(load_scene(SCENE, overrides=["numerics.dx=0.0057"]))
    assert np.array_equal(mesh.point_data["wall_id"], particles.wall_id)  # the walls as the probes read them
    assert np.array_equal(mesh.point_data["normal"][:, :2], particles.normals)
    assert mesh.point_data["velocity"].shape[1] == 3
    assert set(np.unique(mesh.point_data["kind"])) == {0, 1}
    probes = np.genfromtxt(out / "probes.csv", delimiter=",", names=True)
    assert probes.dtype.names == ("time", "front", "residual_height", "divergence")
    assert len(probes) == summary["steps"] and np.all(np.diff(probes["time"]) > 0)


def test_steps_and_string_overrides(tmp_path):
    out = tmp_path / "run"
    assert main(["run", SCENE, "--out", str(out), *COARSE, "--set", "numerics.scheme=explicit",
                 "--steps", "4", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == 4 and summary["status"] == "stopped"
    assert summary["iterations_mean"] == 1 and summary["scheme"] == "explicit"
    assert main(["run", SCENE, "--out", str(out), *COARSE, "--set", 'numerics.scheme="explicit"',
                 "--steps", "1", "--quiet"]) == 0


@pytest.mark.parametrize("override, key", [
    ("numerics.scheme=implcit", "numerics.scheme"),
    ("numerics.dx=-1", "numerics.dx"),
    ("physics.colour=1", "physics.colour"),
])
def test_bad_scene_exits_2_naming_the_key(tmp_path, capsys, override, key):
    assert main(["run", SCENE, "--out", str(tmp_path), "--set", override, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert key in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "summary.json").exists()  # rejected before any work


def test_a_blow_up_stops_with_a_message_and_keeps_its_outputs(tmp_path, capsys, monkeypatch):
    # a particle thrown out at step 5 (a physical recipe such as explicit C = 2 without
    # artificial viscosity blows up by chance, not always)
    import sph.stepping as stepping

    original = stepping.Stepper.step

    def step(self, state, dt, geom=None):
        new, rep = original(self, state, dt, geom)
        if new.step == 5:
            new.velocity[3, 0] = 50.0
        return new, rep

    monkeypatch.setattr(stepping.Stepper, "step", step)
    out = tmp_path / "run"
    code = main(["run", SCENE, "--out", str(out), *COARSE, "--set", "output.interval=0.001", "--quiet"])
    assert code == 1
    err = capsys.readouterr().err
    assert "at step" in err and "t =" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"].startswith("diverged")
    for _, name in read_pvd(out / "particles.pvd"):
        pv.read(out / name)  # every listed frame is complete
    assert (out / "checkpoint.npz").exists()


def test_an_error_in_a_step_keeps_the_outputs_and_a_checkpoint_that_resumes(tmp_path, monkeypatch):
    # not a blow-up but an error (out of memory, a bug) in step 5: the summary names it,
    # the frames so far and a checkpoint of step 4 are kept, RunFailed is raised from
    # the error, and the resumed run writes what a run done in one go writes
    import sph.stepping as stepping
    from sph.output import load_checkpoint
    from sph.simulation import RunFailed

    args = [*COARSE, "--set", "output.interval=0.001", "--set", "numerics.end_time=0.01", "--quiet"]
    whole = tmp_path / "whole"
    assert main(["run", SCENE, "--out", str(whole), *args]) == 0
    original = stepping.Stepper.step

    def step(self, state, dt, geom=None):
        if state.step == 4:
            raise MemoryError("no room for the factor")
        return original(self, state, dt, geom)

    monkeypatch.setattr(stepping.Stepper, "step", step)
    out = tmp_path / "run"
    with pytest.raises(RunFailed, match="no room") as raised:
        main(["run", SCENE, "--out", str(out), *args])
    assert isinstance(raised.value.__cause__, MemoryError)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed: MemoryError" and "in step 5" in summary["message"]
    assert summary["steps"] == 4 and load_checkpoint(out)["step"] == 4
    for _, name in read_pvd(out / "particles.pvd"):
        pv.read(out / name)  # every listed frame is complete
    monkeypatch.setattr(stepping.Stepper, "step", original)
    assert main(["run", SCENE, "--out", str(out), *args, "--resume"]) == 0
    a, b = read_pvd(whole / "particles.pvd"), read_pvd(out / "particles.pvd")
    assert [t for t, _ in a] == [t for t, _ in b]
    for (_, na), (_, nb) in zip(a, b):
        ma, mb = pv.read(whole / na), pv.read(out / nb)
        assert np.array_equal(ma.points, mb.points)
        assert np.array_equal(ma.point_data["pressure"], mb.point_data["pressure"])


def test_ctrl_c_inside_compiled_code_is_an_interrupt(tmp_path, monkeypatch):
    # a KeyboardInterrupt that arrives while a numba function runs comes out of it as
    # a SystemError raised from the interrupt: the run stops as interrupted (exit code
    # 130), with the checkpoint of its last step, not as a failure
    import sph.stepping as stepping
    from sph.output import load_checkpoint

    original = stepping.Stepper.step

    def step(self, state, dt, geom=None):
        if state.step == 4:
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt as interrupt:
                raise SystemError("CPUDispatcher(<function _moments>) returned a result with an exception set") \
                    from interrupt
        return original(self, state, dt, geom)

    monkeypatch.setattr(stepping.Stepper, "step", step)
    out = tmp_path / "run"
    code = main(["run", SCENE, "--out", str(out), *COARSE, "--set", "output.interval=0.001",
                 "--set", "numerics.end_time=0.01", "--quiet"])
    summary = json.loads((out / "summary.json").read_text())
    assert code == 130 and summary["status"] == "interrupted", summary["message"]
    assert summary["steps"] == 4 and load_checkpoint(out)["step"] == 4


def test_an_error_while_writing_a_step_outputs_is_reported_as_such(tmp_path, monkeypatch):
    # a frame that cannot be written (a full disk): the summary says so, the frames
    # written before it stay readable, and no checkpoint of the half-written step is made
    import sph.output as output
    from sph.output import load_checkpoint
    from sph.simulation import RunFailed

    original = output.FrameWriter.write

    def write(self, time, positions, point_data=None):
        if len(self.frames) == 3:
            raise OSError(28, "No space left on device")
        return original(self, time, positions, point_data)

    monkeypatch.setattr(output.FrameWriter, "write", write)
    out = tmp_path / "run"
    with pytest.raises(RunFailed, match="No space") as raised:
        main(["run", SCENE, "--out", str(out), *COARSE, "--set", "output.interval=0.001", "--quiet"])
    assert isinstance(raised.value.__cause__, OSError)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed: OSError" and "writing the outputs of step" in summary["message"]
    frames = read_pvd(out / "particles.pvd")
    assert len(frames) == 3
    for _, name in frames:
        pv.read(out / name)
    # the checkpoint is the last frame's (each frame has one), none of the half-written step
    assert int(load_checkpoint(out)["next_output"]) == 3


def test_an_interrupt_while_writing_a_step_outputs_leaves_no_checkpoint_of_it(tmp_path, monkeypatch):
    # Ctrl-C inside a frame write: the run stops as interrupted, with a last frame of
    # its state, but no checkpoint of the step whose outputs were cut short (its resume
    # would skip the frame that was being written)
    import sph.output as output
    from sph.output import load_checkpoint

    original = output.FrameWriter.write
    calls = [0]

    def write(self, time, positions, point_data=None):
        calls[0] += 1
        if calls[0] == 3:
            raise KeyboardInterrupt
        return original(self, time, positions, point_data)

    monkeypatch.setattr(output.FrameWriter, "write", write)
    out = tmp_path / "run"
    assert main(["run", SCENE, "--out", str(out), *COARSE, "--set", "output.interval=0.001", "--quiet"]) == 130
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    frames = read_pvd(out / "particles.pvd")
    assert frames[-1][0] == pytest.approx(summary["final_time"])
    for _, name in frames:
        pv.read(out / name)
    # the checkpoint stands at the last frame completed before the cut one (frame 1 of
    # 0, 1, 2): a resume writes frame 2 again
    assert int(load_checkpoint(out)["next_output"]) == 2


def _split_run_repeats_whole_run(scene, args, steps, tmp_path):
    """A run stopped after ``steps`` steps and resumed writes the frames (positions and
    pressure, bit for bit) of the run done in one go."""
    whole, split = tmp_path / "whole", tmp_path / "split"
    assert main(["run", scene, "--out", str(whole), *args]) == 0
    assert main(["run", scene, "--out", str(split), *args, "--steps", str(steps)]) == 0
    assert main(["run", scene, "--out", str(split), *args, "--resume"]) == 0
    a, b = read_pvd(whole / "particles.pvd"), read_pvd(split / "particles.pvd")
    assert a == b
    for _, name in a:
        ma, mb = pv.read(whole / name), pv.read(split / name)
        assert np.array_equal(ma.points, mb.points)
        assert np.array_equal(ma.point_data["pressure"], mb.point_data["pressure"])
    return whole, split


def test_resume_continues_bit_identically(tmp_path):
    args = [*COARSE, "--set", "numerics.end_time=0.03", "--set", "output.interval=0.01", "--quiet"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # the same settings: no warning
        whole, split = _split_run_repeats_whole_run(SCENE, args, 20, tmp_path)
    assert (whole / "probes.csv").read_text() == (split / "probes.csv").read_text()


def test_output_times_that_differ_in_the_last_bit_are_one(tmp_path):
    """3 x 0.003 is 0.009000000000000001: one output time with end_time = 0.009 (a
    finished run resumed with the same command completes at once) and with a frame
    at 0.009 inside the run (which used to face a step of 1e-18 s and stop)."""
    from sph.scene import load_scene
    from sph.simulation import output_times

    scene = load_scene(SCENE, overrides=["numerics.end_time=0.009", "output.interval=0.003"])
    assert 3 * 0.003 != 0.009 and np.array_equal(output_times(scene), [0.0, 0.003, 0.006, 0.009])
    out = tmp_path / "end"
    args = [*COARSE, "--set", "numerics.end_time=0.009", "--set", "output.interval=0.003", "--quiet"]
    assert main(["run", SCENE, "--out", str(out), *args]) == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        assert main(["run", SCENE, "--out", str(out), *args, "--resume"]) == 0
    inside = tmp_path / "inside"
    assert main(["run", SCENE, "--out", str(inside), *COARSE, "--set", "numerics.end_time=0.012", "--set",
                 "output.interval=0.003", "--set", "output.frames=[0.009]", "--quiet"]) == 0
    assert json.loads((inside / "summary.json").read_text())["status"] == "completed"
    assert [t for t, _ in read_pvd(inside / "particles.pvd")] == pytest.approx([0, 0.003, 0.006, 0.009, 0.012])


def test_a_resume_with_other_settings_warns_and_names_them(tmp_path, capsys):
    """The checkpoint records its scene: a resume with settings that change the steps
    (an --set, or a default changed since the run began) warns with the keys and both
    values; a later end time on the output grid, threads, the neighbour skin or the
    checkpoint cadence do not; another particle set (dx) or frames written off this
    scene's output times (an end time off the grid, another interval) are refused
    (status 2) with the files left as they were; a checkpoint without the record
    (as older versions wrote them) warns that the settings cannot be checked."""
    from sph.output import load_checkpoint, save_checkpoint

    out = tmp_path / "run"
    args = [*COARSE, "--set", "numerics.end_time=0.02", "--set", "output.interval=0.01", "--quiet"]
    assert main(["run", SCENE, "--out", str(out), *args, "--steps", "5"]) == 0
    assert load_checkpoint(out)["scene"]["physics"]["shifting"] == 0.08
    saved = load_checkpoint(out)
    with pytest.warns(RuntimeWarning, match=r"physics\.shifting: checkpoint 0\.08, now 0\.05") as rec:
        assert main(["run", SCENE, "--out", str(out), *args, "--set", "physics.shifting=0.05",
                     "--set", "numerics.courant=0.1", "--steps", "1", "--resume"]) == 0
    assert "numerics.courant: checkpoint 0.25, now 0.1" in str(rec[0].message)
    save_checkpoint(out, saved)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        assert main(["run", SCENE, "--out", str(out), *args, "--set", "numerics.end_time=0.03", "--set",
                     "numerics.threads=2", "--set", "numerics.neighbour_skin=0.5", "--set",
                     "output.checkpoint_steps=3", "--steps", "1", "--resume"]) == 0
    save_checkpoint(out, saved)
    frames = (out / "particles.pvd").read_text()
    for refused, match in ((["--set", "numerics.dx=0.005"], "holds 195 particles, this scene makes 229"),
                           (["--set", "output.interval=0.001"], "are not this scene's output times")):
        capsys.readouterr()
        assert main(["run", SCENE, "--out", str(out), *args, *refused, "--steps", "1", "--resume"]) == 2
        assert match in capsys.readouterr().err
        assert (out / "particles.pvd").read_text() == frames and load_checkpoint(out)["step"] == saved["step"]
    # a completed run extended from an end time off the output interval: refused too
    done = tmp_path / "done"
    off = [*COARSE, "--set", "output.interval=0.01", "--quiet"]
    assert main(["run", SCENE, "--out", str(done), *off, "--set", "numerics.end_time=0.015"]) == 0
    assert main(["run", SCENE, "--out", str(done), *off, "--set", "numerics.end_time=0.025", "--resume"]) == 2
    assert main(["run", SCENE, "--out", str(done), *off, "--set", "numerics.end_time=0.025",
                 "--set", "output.frames=[0.015]", "--resume"]) == 0
    assert [t for t, _ in read_pvd(done / "particles.pvd")] == pytest.approx([0, 0.01, 0.015, 0.02, 0.025])
    save_checkpoint(out, {k: v for k, v in saved.items() if k != "scene"})
    with pytest.warns(RuntimeWarning, match="does not record its scene"):
        assert main(["run", SCENE, "--out", str(out), *args, "--steps", "1", "--resume"]) == 0


def test_a_closed_tank_resumes_bit_identically(tmp_path):
    # the cavity's pinned-pressure correction carries a response from step to step
    # and the kept preconditioner from its first step: both come back from the checkpoint
    args = ["--set", "numerics.dx=0.1", "--set", "numerics.end_time=0.02", "--set", "output.interval=0.01",
            "--quiet"]
    _split_run_repeats_whole_run(str(CASES / "lid_driven_cavity.toml"), args, 8, tmp_path)


def test_the_console_script_runs(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "sph.cli", "run", SCENE, "--out", str(out), *COARSE,
                           "--steps", "2"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "stopped" in proc.stdout and "step" in proc.stderr  # result line, progress


def test_sph_run_keeps_openblas_to_one_thread_unless_told():
    """`sph run` sets OPENBLAS_NUM_THREADS=1 before numpy is imported (its threads only
    spin on the solver's tiny dense algebra), and leaves an explicit setting alone."""
    code = ("import os, sys; from sph.cli import main; main(['run', 'no-such-scene.toml']); "
            "import numpy; print(os.environ['OPENBLAS_NUM_THREADS'])")
    for preset, expected in ((None, "1"), ("2", "2")):
        env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
        if preset:
            env["OPENBLAS_NUM_THREADS"] = preset
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        assert out.stdout.strip() == expected


def test_resume_without_a_checkpoint_starts_from_the_beginning(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", SCENE, "--out", str(out), *COARSE, "--set", "numerics.end_time=0.005", "--resume",
                 "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "no checkpoint" in err and "starting from t = 0" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["final_time"] == pytest.approx(0.005)


def test_every_frame_has_a_checkpoint(tmp_path, monkeypatch):
    """With the step and time cadences off, a checkpoint is still written with every
    frame: a run killed anywhere loses at most one output interval."""
    import sph.simulation as simulation

    saved = []
    original = simulation.save_checkpoint

    def save(out, data):
        saved.append((int(data["next_output"]), int(data["step"])))
        return original(out, data)

    monkeypatch.setattr(simulation, "save_checkpoint", save)
    out = tmp_path / "run"
    assert main(["run", SCENE, "--out", str(out), *COARSE, "--set", "output.interval=0.002",
                 "--set", "numerics.end_time=0.01", "--set", "output.checkpoint_steps=0",
                 "--set", "output.checkpoint_seconds=0", "--quiet"]) == 0
    frames = read_pvd(out / "particles.pvd")
    assert len(frames) == 6
    assert sorted({n for n, _ in saved}) == list(range(2, 7))  # after frames 1, 2, ... 5 (and the last)


@pytest.mark.parametrize("case, probe, words", [
    ("still_water_obstacles", '{type = "wall_pressure", name = "P", wall = "block", range = [0.005, 0.006]}',
     "holds no wall particle"),
    ("still_water_obstacles", '{type = "pressure", name = "P", x = 0.85, y = 0.04}', "no fluid can reach it"),
])
def test_a_probe_that_can_never_read_is_refused_before_the_run(tmp_path, capsys, case, probe, words):
    """A band on a body between two of its wall particles and a point inside the shelf
    out of every wall particle's reach would write NaN for the whole run: exit 2 naming
    the probe, before any output."""
    assert main(["run", str(CASES / f"{case}.toml"), "--out", str(tmp_path), "--set", "numerics.dx=0.02",
                 "--set", f"probes=[{probe}]", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "probes[0]" in err and words in err and "'P'" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "probes.csv").exists() and not (tmp_path / "summary.json").exists()


def test_the_progress_lines_name_no_nan(tmp_path, capsys):
    """The first progress line, before any rate is measured, says so instead of NaN."""
    assert main(["run", SCENE, "--out", str(tmp_path), *COARSE, "--steps", "3"]) == 0
    err = capsys.readouterr().err
    assert "t = " in err and "nan" not in err.lower()


def test_sph_plot_draws_every_probe_and_the_compared_ones_over_their_data(tmp_path):
    """One PNG per probes.csv column, in RUN_DIR/plots or --out; an uncompared column is
    scaled by the scene's H."""
    from sph.plot import column_scale, plot_run
    from sph.scene import load_scene

    run_dir = tmp_path / "run"
    assert main(["run", SCENE, "--out", str(run_dir), *COARSE, "--set", "numerics.end_time=0.05", "--quiet"]) == 0
    assert main(["plot", str(run_dir)]) == 0
    columns = (run_dir / "probes.csv").read_text().splitlines()[0].split(",")[1:]
    assert sorted(p.name for p in (run_dir / "plots").iterdir()) == sorted(f"{c}.png" for c in columns)
    assert all((run_dir / "plots" / f"{c}.png").stat().st_size > 5000 for c in columns)
    scene = load_scene(SCENE)
    assert column_scale(scene, "residual_height") == (pytest.approx(scene.water_height), "/ H")
    assert [p.name for p in plot_run(run_dir, tmp_path / "other")] == [f"{c}.png" for c in columns]


def test_a_water_region_the_lattice_does_not_fill_is_named_at_the_start(tmp_path, capsys):
    """The particles fill whole spacings: where that misses a region's width or height by
    more than 1%, the run says by how much before it starts; where dx divides it, it
    says nothing."""
    from sph.particles import fill_rectangle, lattice_shortfalls
    from sph.scene import load_scene

    scene = load_scene(SCENE, overrides=["numerics.dx=0.0075"])  # a = 0.057 m: 7.6 spacings
    (k, name, filled, extent), = [s for s in lattice_shortfalls(scene.water, 0.0075) if s[1] == "height"]
    w = scene.water[0]
    rows = np.unique(fill_rectangle(w.x, w.y, 0.0075)[:, 1])
    assert (k, extent) == (0, pytest.approx(0.057)) and filled == pytest.approx(rows.size * 0.0075)
    assert main(["run", SCENE, "--out", str(tmp_path / "a"), "--set", "numerics.dx=0.0075", "--steps", "1",
                 "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "water[0]" in err and "height of 0.06 m of the region's 0.057 m (+5.3%)" in err
    assert main(["run", SCENE, "--out", str(tmp_path / "b"), *COARSE, "--steps", "1", "--quiet"]) == 0
    assert "water[" not in capsys.readouterr().err
