"""benchmarks/timing.py: the machine-speed references that benchmark tables carry."""
import math

from benchmark_modules import load

timing = load("timing.py", "timing")


def test_the_chain_is_the_recurrence_it_times():
    # x_{k+1} = a x_k + b from 0.5: the closed form after n steps (a chain whose start
    # is its own fixed point, x = 1 for a = 0.999999, b = 1e-6, ran in 56 us for 2e7
    # steps: the compiler had removed it)
    chain = timing._chain
    a, b, n = 0.999, 1e-3, 1000
    expected = a**n * 0.5 + b * (1 - a**n) / (1 - a)
    assert math.isclose(chain(n, a, b), expected, rel_tol=1e-12)


def test_machine_speed_reports_positive_finite_references_and_restores_the_threads():
    import numba

    before = numba.get_num_threads()
    m = timing.machine_speed(threads=1, repeats=1, chain_steps=100_000, elements=100_000)
    assert m["threads"] == 1 and numba.get_num_threads() == before
    assert 0 < m["chain_ns"] < math.inf and 0 < m["triad_GBs"] < math.inf
    line = timing.machine_line(1, repeats=1, chain_steps=100_000, elements=100_000)
    assert "ns per dependent multiply-add" in line and "on 1 thread(s)" in line
