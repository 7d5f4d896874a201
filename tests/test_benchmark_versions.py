"""benchmarks/solver.py --versions: two source trees timed on one saved state."""
import shutil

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
