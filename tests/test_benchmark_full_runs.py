"""benchmarks/full_runs.py: a batch's runs check that they run the batch's code, and
runs at once do not oversubscribe the cores."""
import pytest
from benchmark_modules import ROOT, load


def test_a_run_does_not_start_when_the_sources_changed_since_the_batch_started(tmp_path):
    bench = load("full_runs.py", "full_runs")
    tree = tmp_path / "tree"
    (tree / "sph" / "sub").mkdir(parents=True)
    (tree / "sph" / "a.py").write_text("x = 1\n")
    (tree / "sph" / "sub" / "b.py").write_text("y = 2\n")
    first = bench.source_hash(tree)
    assert bench.source_hash(tree) == first
    (tree / "sph" / "sub" / "b.py").write_text("y = 3\n")  # an edit anywhere under sph/
    assert bench.source_hash(tree) != first
    assert bench.source_hash() == bench.source_hash(ROOT)
    out = tmp_path / "run"
    wall, cpu, summary = bench.run_one(ROOT / "cases" / "martin_moyce_square.toml", out, [], expected_source="0" * 64)
    assert summary["status"] == bench.SOURCE_CHANGED and not out.exists()


def test_runs_at_once_get_one_thread_each_and_a_bad_config_stops_the_batch():
    bench = load("full_runs.py", "full_runs")
    scene = ROOT / "cases" / "zhou_1999.toml"
    sets = ["numerics.dx=0.0118"]
    assert bench.pinned_threads(scene, sets, 1, cores=2) == sets  # one run: the solver's choice
    assert bench.pinned_threads(scene, sets, 2, cores=2) == [*sets, "numerics.threads=1"]
    assert bench.pinned_threads(scene, [*sets, "numerics.threads=2"], 2, cores=4)[-1] == "numerics.threads=2"
    with pytest.raises(ValueError, match="numerics.threads = 2 for 2 runs at once"):
        bench.pinned_threads(scene, [*sets, "numerics.threads=2"], 2, cores=2)
    with pytest.raises(bench.SceneError, match="numerics.threads"):
        bench.pinned_threads(scene, [*sets, "numerics.threads=-1"], 2, cores=2)
