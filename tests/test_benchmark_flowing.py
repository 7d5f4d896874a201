"""benchmarks/flowing.py: the flowing-scene scaling table from real runs."""
import json

import pandas as pd

from benchmark_modules import load


def test_the_flowing_table_reads_each_runs_stretch_and_reuses_a_completed_run(tmp_path, capsys):
    flowing = load("flowing.py")
    flowing.main(["--dx", "0.06,0.05", "--start", "0.02", "--until", "0.05", "--threads", "1", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| 0.0")]
    assert len(rows) == 2 and "largest over smallest per particle-step" in out
    folder = tmp_path / "zhou_dx0.06_threads1"
    d = pd.read_csv(folder / "diagnostics.csv")
    s = json.loads((folder / "summary.json").read_text())
    row = flowing.stretch(folder, 0.02, 0.05)
    window = d[(d["time"] > 0.02) & (d["time"] <= 0.05)]
    assert row["steps"] == len(window) > 0 and row["all"] == s["fluid_particles"] + s["wall_particles"]
    assert row["us_particle_step"] == 1e6 * window["step_seconds"].median() / row["all"]
    assert abs(d["time"].iloc[-1] - 0.05) < 1e-9
    stamp = (folder / "summary.json").stat().st_mtime_ns
    flowing.main(["--dx", "0.06", "--start", "0.02", "--until", "0.05", "--threads", "1", "--out", str(tmp_path)])
    assert (folder / "summary.json").stat().st_mtime_ns == stamp  # read, not run again
