"""benchmarks/pysph_dambreak.py's front measure (PySPH itself is not needed)."""
import numpy as np
import pytest

from benchmark_modules import load
from sph import validation as V


def test_front_error_takes_each_front_from_its_own_start():
    bench = load("pysph_dambreak.py")
    te, ze = V.koshizuka_oka()["front"]
    t = te / np.sqrt(2 * 9.81 / 1.0)
    for offset in (0.0, 0.03):  # the lattice's offset from the back wall does not count
        e = bench.front_error(t, ze - 1.0 + 0.985 + offset)
        assert e["max_relative"] < 1e-12 and e["n"] == np.count_nonzero(te <= 3.0)
    ahead = bench.front_error(t, 0.985 + 1.1 * (ze - 1.0))
    expected = np.max(np.abs(1.0 + 1.1 * (ze - 1.0) - ze)[te <= 3.0] / ze[te <= 3.0])
    assert ahead["max_relative"] == pytest.approx(expected)
    assert ahead["worst_T"] == pytest.approx(te[te <= 3.0][-1])


def test_pysph_steps_are_the_last_output_files_iteration(tmp_path):
    bench = load("pysph_dambreak.py")
    assert bench.pysph_steps(tmp_path) is None
    for n in (0, 20, 700, 680):
        (tmp_path / f"dam_break_2d_{n:05d}.npz").write_bytes(b"")
    assert bench.pysph_steps(tmp_path) == 700
