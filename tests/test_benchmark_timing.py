"""benchmarks/timing.py: the machine-speed references that benchmark tables carry."""
import math

from benchmark_modules import load

timing = load("timing.py", "timing")


def test_the_chain_does_every_step():
    # x_{k+1} = a x_k + b from 0.5: the closed form after n steps (a chain at a fixed
    # point, or one the compiler folded, would not be a reference of the clock)
    chain, _ = timing._kernels()
    a, b, n = 0.999, 1e-3, 1000
    expected = a**n * 0.5 + b * (1 - a**n) / (1 - a)
    assert math.isclose(chain(n, a, b), expected, rel_tol=1e-12)


def test_machine_speed_reports_positive_finite_references():
    m = timing.machine_speed(threads=1, repeats=1, chain_steps=100_000, elements=100_000)
    assert m["threads"] == 1
    assert 0 < m["chain_ns"] < math.inf and 0 < m["triad_GBs"] < math.inf
    assert "ns per dependent multiply-add" in timing.machine_line(1)
