"""benchmarks/solver.py --versions: two source trees timed on one saved state; the
loop/step split of its tables."""
import shutil
import time

import numpy as np
import pytest

from benchmark_modules import ROOT, load


def load_solver_benchmark():
    return load("solver.py", "solver_benchmark")


def test_versions_runs_each_tree_and_compares_their_final_states(tmp_path, capsys):
    """This tree twice, then a copy of it with the pressure solve's tolerance loosened
    in its source: the table must show each run imported from its own folder, no
    difference between the two runs of this tree (the same code from the same saved
    state), and a difference for the copy; a folder without sph/ is refused."""
    copy = tmp_path / "copy"
    shutil.copytree(ROOT / "sph", copy / "sph", ignore=shutil.ignore_patterns("__pycache__"))
    pressure = copy / "sph" / "pressure.py"
    text = pressure.read_text()
    anchor = "    t0 = time.perf_counter()\n    norm_b = float(np.linalg.norm(b))"
    assert text.count(anchor) == 1
    pressure.write_text(text.replace(anchor, "    t0 = time.perf_counter()\n    rtol = 1e-3\n    norm_b = float(np.linalg.norm(b))"))
    bench = load_solver_benchmark()
    scene = ROOT / "cases" / "martin_moyce_square.toml"
    with pytest.raises(ValueError, match="holds no sph"):
        bench.versions(scene, [], [str(tmp_path / "nowhere")], steps=1, warmup=1, repeats=1)
    bench.versions(scene, ["numerics.dx=0.0057"], [str(ROOT), str(ROOT), str(copy)], steps=2, warmup=3, repeats=1)
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in capsys.readouterr().out.splitlines()
            if line.startswith(f"| {ROOT} ") or line.startswith(f"| {copy} ")]
    assert [r[1] for r in rows] == [str(ROOT / "sph"), str(ROOT / "sph"), str(copy / "sph")]
    assert float(rows[1][4]) == 0.0 and float(rows[1][5]) == 0.0  # the same code repeats itself
    assert float(rows[2][4]) > 0.0  # the loosened solve gives another pressure


def test_measure_splits_the_implicit_loop_from_the_rest_of_the_step():
    """The loop column (the loop's geometries and passes, StepReport.seconds) is a part
    of the whole step: positive, and below it by at least the step's closing part (its
    divergence diagnostic, timed by the step itself)."""
    bench = load_solver_benchmark()
    from sph.scene import load_scene

    scene = load_scene(ROOT / "cases" / "martin_moyce_square.toml", overrides=["numerics.dx=0.0057"])
    r = bench.measure(scene, steps=3, warmup=2)
    assert 0.0 < r["loop_us_per_particle_iteration"] < r["us_per_particle_iteration"]
    assert all(v > 0.0 for v in r["ms_per_iteration"].values())  # every phase is timed, the search too

    from sph.particles import scene_particles
    from sph.stepping import State, Stepper

    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    s = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n))
    t0 = time.perf_counter()
    _, rep = st.step(s, st.time_step(s))
    wall = time.perf_counter() - t0
    assert set(rep.seconds) == {"geometry", "pass", "closing"}
    assert all(v > 0.0 for v in rep.seconds.values()) and sum(rep.seconds.values()) <= wall


def test_the_benchmark_retries_a_failed_step_as_a_run_does(monkeypatch):
    """benchmarks/solver.py's advance takes a step whose implicit loop fails again at
    dt/2 (sph.simulation.step_with_retries), as `sph run` does, so a window after such
    a step can be timed: the step that fails once is taken, at half its dt."""
    from sph import stepping
    from sph.particles import scene_particles
    from sph.scene import load_scene
    from sph.stepping import IterationError, State, Stepper

    original = stepping.Stepper.step
    tried = []

    def step(self, state, dt, geom=None):
        tried.append(dt)
        if state.step == 2 and len(tried) == 3:  # the first try of the third step
            raise IterationError("implicit loop did not converge (a test)")
        return original(self, state, dt, geom)

    monkeypatch.setattr(stepping.Stepper, "step", step)
    bench = load_solver_benchmark()
    scene = load_scene(ROOT / "cases" / "martin_moyce_square.toml", overrides=["numerics.dx=0.0057"])
    ps = scene_particles(scene)
    st = Stepper(scene, ps)
    s = State(ps.positions.copy(), st.u_wall.copy(), np.zeros(ps.n))
    s, _, _ = bench.advance(st, s, 4)
    assert s.step == 4 and len(tried) == 5 and tried[3] == 0.5 * tried[2]
