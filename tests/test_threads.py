"""The parallel kernels give the same answers with two threads as with one; the
default thread count is the faster one as the run measures it."""
import json
from pathlib import Path

import numba
import numpy as np
import pytest

from lattices import block
from sph.cli import main
from sph.neighbours import find_neighbours
from sph.operators import build_operators
from sph.threads import WATCH_STEPS, ThreadChoice

CASES = Path(__file__).resolve().parents[1] / "cases"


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
    from sph.threads import threads_per_run

    assert threads_per_run(0, 1, cores=2) == 0  # one run: the solver's own choice
    assert threads_per_run(3, 1, cores=2) == 3
    assert threads_per_run(0, 2, cores=2) == 1  # 0 would give each run every core
    assert threads_per_run(2, 2, cores=4) == 2
    with pytest.raises(ValueError, match=r"numerics.threads = 2 for 2 runs at once: more threads than the 2 cores"):
        threads_per_run(2, 2, cores=2)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two cores")
def test_a_run_switching_its_thread_count_repeats_the_run_on_one_thread(tmp_path):
    """Whole steps (the implicit loop, the pressure solves, the shift) are bit for bit
    the same on one thread, on two, and switching between them as numerics.threads = 0
    does: the choice of count cannot change a result."""
    runs = {}
    for threads in (1, 2, 0):
        out = tmp_path / f"t{threads}"
        assert main(["run", str(CASES / "martin_moyce_square.toml"), "--out", str(out), "--quiet",
                     "--set", "numerics.dx=0.0057", "--set", "numerics.end_time=0.05",
                     "--set", f"numerics.threads={threads}"]) == 0
        runs[threads] = out
    diags = np.genfromtxt(runs[0] / "diagnostics.csv", delimiter=",", names=True)
    assert set(diags["threads"].astype(int)) == {1, 2}  # the default took its turns on both
    cols = [c for c in diags.dtype.names if c not in ("threads", "step_seconds")]
    for threads in (2, 0):
        other = np.genfromtxt(runs[threads] / "diagnostics.csv", delimiter=",", names=True)
        a = np.genfromtxt(runs[1] / "diagnostics.csv", delimiter=",", names=True)
        for c in cols:
            assert np.array_equal(a[c], other[c], equal_nan=True), c
        for name in ("probes.csv",):
            assert (runs[1] / name).read_text() == (runs[threads] / name).read_text()
        s1 = json.loads((runs[1] / "summary.json").read_text())
        s2 = json.loads((runs[threads] / "summary.json").read_text())
        assert s1["iterations_mean"] == s2["iterations_mean"] and s1["steps"] == s2["steps"]


def _choose(choice, seconds_per_pass, steps):
    """Steps of ``choice`` with a pass costing seconds_per_pass[count]; the counts run."""
    ran = []
    for _ in range(steps):
        count = choice.next_count()
        ran.append(count)
        choice.record(count, 3 * seconds_per_pass[count], 3)
    return ran


def test_the_default_runs_on_the_count_whose_passes_measure_faster():
    # alone on the machine: every core is faster, one thread only in the turns
    choice = ThreadChoice(0, n_cores=2, first=2, trial=4, period=20, longest=80)
    ran = _choose(choice, {1: 0.010, 2: 0.007}, 400)
    assert ran[:2] == [2, 2] and ran[2:10] == [1, 2] * 4  # the turns alternate the counts
    assert ran[10:30] == [2] * 20 and ran.count(1) < 0.1 * len(ran)
    # the turns come back, at periods doubling while they confirm the count, up to the longest
    turns = [i for i in range(1, len(ran)) if ran[i] == 1 and ran[i - 1] == 2 and ran[i - 2] == 2]
    gaps = np.diff(turns)
    assert gaps[0] == 4 + 4 + 40 and max(gaps) == 4 + 4 + 80
    assert choice.most_used() == 2
    # two runs sharing the cores: one thread is faster, and it runs
    shared = ThreadChoice(0, n_cores=2, first=2, trial=4, period=20)
    ran = _choose(shared, {1: 0.010, 2: 0.030}, 200)
    assert ran[10:30] == [1] * 20 and ran.count(2) < 0.15 * len(ran) and shared.most_used() == 1


def test_the_choice_follows_a_change_of_the_machine():
    choice = ThreadChoice(0, n_cores=2, first=0, trial=3, period=10, longest=1000)
    _choose(choice, {1: 0.010, 2: 0.007}, 100)
    assert choice.current == 2 and choice.turns_at - choice.steps > 50  # the next turns far off
    ran = _choose(choice, {1: 0.010, 2: 0.040}, 300)  # another run starts on the machine
    assert ran[-100:].count(2) <= choice.trial  # its turns only
    # the count in force is watched between the turns: the change is met within two
    # watches and a few rounds of turns, not at the end of the period in force then
    assert ran[:60].count(2) <= 2 * WATCH_STEPS + 3 * choice.trial


def test_steps_that_wait_for_another_run_count_in_full():
    """Two runs on two cores, two threads each: most steps on two threads pass as fast
    as on one, a few wait ten times as long. The median of the turns would keep two
    threads; their total time per pass chooses one."""
    choice = ThreadChoice(0, n_cores=2, first=0, trial=6, period=50)
    slow = iter([0.009, 0.009, 0.1, 0.009, 0.1, 0.009] * 100)
    ran = []
    for _ in range(120):
        count = choice.next_count()
        ran.append(count)
        choice.record(count, 3 * (0.010 if count == 1 else next(slow)), 3)
    end = max(i for i in range(20) if ran[i] == 2) + 1  # the end of the first turns
    assert ran[end:end + 50] == [1] * 50


def test_turns_end_once_one_count_is_many_times_slower():
    """Two runs on two cores, two threads each: a pass on two threads takes tens of
    times one on one thread. The turns stop after the first step on each count
    (ABANDON_RATIO), and one thread holds until the next turns; where the counts are
    within that ratio, the turns run in full."""
    choice = ThreadChoice(0, n_cores=2, first=0, trial=6, period=50)
    ran = _choose(choice, {1: 0.010, 2: 0.300}, 60)
    assert ran[:2] == [1, 2] and ran[2:52] == [1] * 50
    full = ThreadChoice(0, n_cores=2, first=0, trial=6, period=50)
    ran = _choose(full, {1: 0.010, 2: 0.030}, 60)  # 3x: below the ratio
    assert ran[:12] == [1, 2] * 6


def test_a_gain_within_the_margin_does_not_switch_the_count():
    choice = ThreadChoice(0, n_cores=2, first=0, trial=4, period=10)
    ran = _choose(choice, {1: 0.0099, 2: 0.0100}, 200)  # 1% apart: noise on a shared machine
    assert ran[8:18] == [2] * 10 and ran.count(1) <= 0.25 * len(ran)


def test_a_given_thread_count_holds_for_every_step():
    choice = ThreadChoice(1, n_cores=2)
    assert set(_choose(choice, {1: 0.010, 2: 0.001}, 300)) == {1}
