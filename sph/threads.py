"""numba's thread count (numerics.threads).

A given count (numerics.threads = N > 0) holds for the whole run. At the default
(0) a run measures itself: :class:`ThreadChoice` times its passes on one thread and
on every core in turns of a few steps and runs on the faster count. Alone on the
machine a run of a few thousand particles is faster on both cores; two runs sharing
two cores, two threads each, are several times slower than on one thread each, as
every parallel loop waits for its slowest thread. The turns come back, so a run
follows what else the machine runs. The count does not change the arithmetic (each
parallel loop writes its own rows), so the choice does not change the results.
"""
import os

import numpy as np

SWITCH_MARGIN = 0.05  # a measured gain below 5% of a pass is within the noise of a shared machine
WATCH_STEPS = 10  # between the turns, the count in force is checked every this many steps
# the turns end early once one count's passes cost this many times the other's so far:
# two runs on two cores, two threads each, wait for each other at every parallel loop,
# and their passes on two threads take 30-40 times as long as on one
ABANDON_RATIO = 4.0


def cores():
    """The threads numba may use on this machine."""
    import numba

    return numba.config.NUMBA_NUM_THREADS


def set_threads(count):
    """Set numba's thread count (at most the cores); returns the count in force."""
    import numba

    count = max(1, min(int(count), cores()))
    if numba.get_num_threads() != count:
        numba.set_num_threads(count)
    return count


class ThreadChoice:
    """The thread count of each step: ``requested`` if > 0, else the faster of one
    thread and every core as measured on the run's own steps.

    Call :meth:`begin` before a step (it sets numba's count) and :meth:`record`
    after it with its wall-clock seconds and passes. Measured turns: after
    ``first`` steps (the first load numba's compilation cache), 2 ``trial`` steps
    alternating one thread and every core (so that a change of the flow weighs on
    both alike). The other count replaces the one in force where its seconds per
    pass over its turns (their sum over their passes: where another run shares the
    cores, the cost is in a few steps that wait many times as long, which a median
    would pass over) are lower by SWITCH_MARGIN; the count runs until the next turns,
    ``period`` steps later. The period doubles (up to ``longest``) each time the
    turns confirm the count in force, and returns to ``period`` when they change it.
    The turns end early once one count's passes so far cost ABANDON_RATIO times the
    other's (two runs sharing the cores, two threads each).
    Between the turns, every WATCH_STEPS steps, the count in force is held against
    what the other count cost in the last turns: where it is slower by SWITCH_MARGIN
    (another run has started on the machine, or the turns were misled), the turns
    come at once, at the shortest period.
    """

    def __init__(self, requested=0, n_cores=None, first=2, trial=6, period=100, longest=1600):
        self.n_cores = cores() if n_cores is None else n_cores
        self.fixed = requested > 0 or self.n_cores < 2
        self.counts = (1, self.n_cores)
        self.current = min(requested, self.n_cores) if requested > 0 else self.n_cores
        self.trial, self.shortest, self.longest = trial, period, longest
        self.period = period
        self.turns_at = first  # the step at which the next turns start
        self.steps = 0
        self.samples = {c: [0.0, 0] for c in self.counts}  # count: [seconds, passes] in its turns
        self.measured = {}  # count: seconds per pass in the last turns
        self.watch = [0.0, 0, 0]  # the count in force since the turns: seconds, passes, steps
        self.used = {}  # count: steps run on it
        self.last = self.current  # the count of the last step

    def _turn(self):
        """The count whose turn step ``self.steps`` is, or None outside the turns."""
        i = self.steps - self.turns_at
        return self.counts[i % 2] if 0 <= i < 2 * self.trial else None

    def next_count(self):
        """The count of the next step (deciding, after the turns, which count runs)."""
        if self.fixed:
            return self.current
        if self.steps == self.turns_at + 2 * self.trial:
            self._decide()
        return self._turn() or self.current

    def begin(self):
        """Set numba's count for the next step; returns it."""
        return set_threads(self.next_count())

    def record(self, count, seconds, passes):
        """The step just run on ``count`` threads took ``seconds`` for ``passes`` passes."""
        if not self.fixed:
            turn = self._turn()
            if turn == count:
                self.samples[count][0] += seconds
                self.samples[count][1] += passes
                if self._lopsided():
                    self._decide(self.steps + 1)
            elif turn is None and count == self.current and self.measured:
                self._watch(seconds, passes)
        self.used[count] = self.used.get(count, 0) + 1
        self.last = count
        self.steps += 1

    def _watch(self, seconds, passes):
        w = self.watch
        w[0] += seconds
        w[1] += passes
        w[2] += 1
        if w[2] < WATCH_STEPS:
            return
        other = self.counts[0] if self.current == self.counts[1] else self.counts[1]
        if w[1] and w[0] / w[1] * (1 - SWITCH_MARGIN) > self.measured.get(other, np.inf):
            self.turns_at = self.steps + 1  # the next step starts the turns
            self.period = self.shortest
        self.watch = [0.0, 0, 0]

    def _lopsided(self):
        """Whether one count's passes in the turns so far cost ABANDON_RATIO times the other's."""
        (s1, n1), (s2, n2) = (self.samples[c] for c in self.counts)
        return n1 > 0 and n2 > 0 and max(s1 / n1, s2 / n2) > ABANDON_RATIO * min(s1 / n1, s2 / n2)

    def _decide(self, step=None):
        """The count in force after the turns, from ``step`` (this one by default) on."""
        step = self.steps if step is None else step
        per_pass = {c: seconds / passes if passes else np.inf for c, (seconds, passes) in self.samples.items()}
        other = self.counts[0] if self.current == self.counts[1] else self.counts[1]
        best = other if per_pass[other] < (1 - SWITCH_MARGIN) * per_pass[self.current] else self.current
        self.period = min(2 * self.period, self.longest) if best == self.current else self.shortest
        self.current = best
        self.turns_at = step + self.period
        self.measured = per_pass
        self.samples = {c: [0.0, 0] for c in self.counts}
        self.watch = [0.0, 0, 0]

    def most_used(self):
        """The count most steps ran on (the count in force before any step)."""
        return max(self.used, key=self.used.get) if self.used else self.current


def threads_per_run(requested, runs_at_once, cores=None):
    """numerics.threads for each of ``runs_at_once`` runs sharing ``cores`` cores (this
    machine's by default; `sph sweep`'s local cluster, benchmarks/full_runs.py
    --workers): ``requested``, or 1 where it is 0 (runs started together would take
    their one-thread turns together, and their every-core turns too). ValueError when
    the requested threads of the runs at once exceed the cores: numba's threads wait
    for each other at every parallel loop, and two Zhou runs with two threads each on
    two cores took 10x as long."""
    if runs_at_once <= 1:
        return requested
    cores = (os.cpu_count() or 1) if cores is None else cores
    if requested == 0:
        return 1
    if requested * runs_at_once > cores:
        raise ValueError(f"numerics.threads = {requested} for {runs_at_once} runs at once: more threads than the "
                         f"{cores} cores (give numerics.threads <= {max(cores // runs_at_once, 1)}, or fewer "
                         f"runs at once)")
    return requested
