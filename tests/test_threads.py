"""The parallel kernels give the same answers with two threads as with one."""
import numba
import numpy as np
import pytest

from lattices import block
from sph.neighbours import find_neighbours
from sph.operators import build_operators


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two cores")
def test_two_threads_match_one():
    pos, V, dx = block(60, perturbation=0.25, seed=4)
    f = np.sin(3 * pos[:, 0]) * pos[:, 1]
    out = {}
    for threads in (1, 2):
        numba.set_num_threads(threads)
        nb = find_neighbours(pos, 2.5 * dx)
        ops = build_operators(nb, V)
        out[threads] = (nb.indices, ops.psi, ops.laplacian(f), ops.gradient(f))
    numba.set_num_threads(1)
    for a, b in zip(out[1], out[2]):
        assert np.array_equal(a, b)


def test_runs_at_once_get_one_thread_each_and_never_more_threads_than_cores():
    from sph.stepping import threads_per_run

    assert threads_per_run(0, 1, cores=2) == 0  # one run: the solver's own choice
    assert threads_per_run(3, 1, cores=2) == 3
    assert threads_per_run(0, 2, cores=2) == 1  # 0 would give each run every core
    assert threads_per_run(2, 2, cores=4) == 2
    with pytest.raises(ValueError, match=r"numerics.threads = 2 for 2 runs at once: more threads than the 2 cores"):
        threads_per_run(2, 2, cores=2)
