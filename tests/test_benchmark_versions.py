"""benchmarks/solver.py --versions: two source trees timed on one saved state."""
import importlib.util
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load_solver_benchmark():
    spec = importlib.util.spec_from_file_location("solver_benchmark", ROOT / "benchmarks" / "solver.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_versions_runs_each_tree_and_compares_their_final_states(tmp_path, capsys):
    """The second tree is a copy of this one with the pressure solve's tolerance
    loosened in its source: the table must show it imported from its own folder and
    a nonzero difference of its final state, and the first tree none from itself."""
    copy = tmp_path / "copy"
    shutil.copytree(ROOT / "sph", copy / "sph", ignore=shutil.ignore_patterns("__pycache__"))
    pressure = copy / "sph" / "pressure.py"
    text = pressure.read_text()
    assert "def solve_system(A, b, x0=None, preconditioner=\"ilu\", rtol=1e-10" in text
    pressure.write_text(text.replace("    t0 = time.perf_counter()\n    norm_b = float(np.linalg.norm(b))",
                                     "    t0 = time.perf_counter()\n    rtol = 1e-3\n    norm_b = float(np.linalg.norm(b))", 1))
    bench = load_solver_benchmark()
    scene = ROOT / "cases" / "martin_moyce_square.toml"
    bench.versions(scene, ["numerics.dx=0.0057"], [str(ROOT), str(copy)], steps=2, warmup=3, repeats=1)
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith(f"| {ROOT}") or
            line.startswith(f"| {copy}")]
    assert len(rows) == 2
    own, other = ([c.strip() for c in row.strip("|").split("|")] for row in rows)
    assert own[1] == str(ROOT / "sph") and other[1] == str(copy / "sph")
    assert float(own[4]) == 0.0 and float(own[5]) == 0.0
    assert float(other[4]) > 0.0  # the loosened solve gives another pressure
