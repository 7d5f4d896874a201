"""Shared by the benchmark scripts: the median wall-clock of repeated calls, and the machine's speed now."""
import time

import numpy as np
from numba import njit, prange


def median_time(fn, repeats):
    """(median seconds, last result) of ``repeats`` calls of fn()."""
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), out


# --- the machine's speed this hour ---------------------------------------------
# Shared machines run the same code 20-75% slower in some hours than in others
# (docs/performance.md); timings from different hours compare only through a
# reference measured with them. Two references: a serial chain of dependent
# floating-point operations (the clock and the core), and a streamed triad over
# arrays far larger than the caches (memory bandwidth). A rough guide: a run's mix of
# work does not scale exactly with either.

@njit
def _chain(n, a, b):
    x = 0.5
    for _ in range(n):
        x = x * a + b  # each step waits for the last: latency, not throughput
    return x


@njit(parallel=True)
def _triad(a, b, c, s):
    for i in prange(a.shape[0]):
        a[i] = b[i] + s * c[i]


def machine_speed(threads=None, repeats=5, chain_steps=20_000_000, elements=40_000_000):
    """{"chain_ns": ns per dependent multiply-add, "triad_GBs": GB/s of a = b + s c
    (24 bytes per element; by default three arrays of 320 MB, 960 MB in all, far beyond
    the caches) on ``threads`` numba threads (default: the current setting)}; medians of
    ``repeats``, after an untimed triad that touches every page."""
    import numba

    chain, triad = _chain, _triad
    before = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(threads)
    try:
        n_chain, n = chain_steps, elements
        a, b, c = np.empty(n), np.ones(n), np.ones(n)
        chain(10, 0.999, 1e-3), triad(a, b, c, 2.0)  # compile, and the first touch of a's pages
        t_chain, _ = median_time(lambda: chain(n_chain, 0.999, 1e-3), repeats)
        t_triad, _ = median_time(lambda: triad(a, b, c, 2.0), repeats)
    finally:
        numba.set_num_threads(before)
    return {"chain_ns": 1e9 * t_chain / n_chain, "triad_GBs": 24 * n / t_triad / 1e9,
            "threads": threads or before}


def machine_line(threads=1, **sizes):
    """One line for a benchmark's output: the references above, measured now on
    ``threads`` threads (one by default, whatever the benchmark runs on, so that the
    lines of every table compare); ``sizes``: see :func:`machine_speed`."""
    m = machine_speed(threads, **sizes)
    return (f"machine now: {m['chain_ns']:.2f} ns per dependent multiply-add, triad {m['triad_GBs']:.1f} GB/s "
            f"on {m['threads']} thread(s) (benchmarks/timing.py machine_speed)")
