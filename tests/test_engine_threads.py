"""Results do not depend on the number of threads: the parallel loops accumulate per pair
and gather per cell in a fixed order, and reduce serially."""

import numba
import numpy as np
import pytest

from verticalization import ConfigError, preset
from verticalization.abm import layout as lay
from verticalization.abm.simulation import Simulation, set_threads


def _run(threads, parallel_min):
    rng = np.random.default_rng(11)
    p = preset("paper")
    n = 60
    side = np.ceil(np.sqrt(n))
    k = np.arange(n)
    pos = np.column_stack([(k % side) * 2.6 + rng.uniform(-0.3, 0.3, n),
                           (k // side) * 1.55 + rng.uniform(-0.1, 0.1, n),
                           np.full(n, p.radius - p.delta0)])
    ang = rng.normal(0.0, 0.3, n)
    dirs = np.column_stack([np.cos(ang), np.sin(ang), rng.normal(0.0, 0.02, n)])
    sim = Simulation.from_cells(p, pos, dirs, rng.uniform(2.6, 3.5, n), seed=5)
    sim.prm[lay.P_PARMIN] = parallel_min
    previous = numba.get_num_threads()
    try:
        set_threads(threads)
        sim.advance_to(900.0)
    finally:
        numba.set_num_threads(previous)
    return sim


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs NUMBA_NUM_THREADS >= 2")
def test_one_and_two_threads_give_bit_identical_trajectories():
    one = _run(1, 0)         # parallel loops, one thread
    two = _run(2, 0)         # parallel loops, two threads
    serial = _run(2, 10**9)  # the serial path of small colonies
    assert one.stats["steps"] > 50 and one.event_table("divisions")["time"].size > 5
    a, b, c = one.cells(), two.cells(), serial.cells()
    for key in a:
        assert np.array_equal(a[key], b[key]), key
        assert np.array_equal(a[key], c[key]), key
    for kind in ("divisions", "reorientations"):
        ta, tb = one.event_table(kind), two.event_table(kind)
        for col in ta:
            assert np.array_equal(ta[col], tb[col]), (kind, col)
    assert one.stats["steps"] == two.stats["steps"] == serial.stats["steps"]


def test_thread_count_is_validated():
    with pytest.raises(ConfigError, match="threads"):
        set_threads(0)
    with pytest.raises(ConfigError, match="threads"):
        set_threads(numba.config.NUMBA_NUM_THREADS + 1)


def test_the_run_worker_thread_uses_the_callers_thread_count():
    """numba's thread count is thread-local: the worker thread that runs the compiled loop
    for run_frames (and so for ``verticalization run --threads N``) takes the caller's."""
    from verticalization.runs import _in_worker

    class Quiet:
        poll = 0.01

        def update(self, frame=False):
            pass

    previous = numba.get_num_threads()
    seen = []
    try:
        for n in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            set_threads(n)
            _in_worker(lambda: seen.append(numba.get_num_threads()), Quiet())
            assert seen[-1] == n, seen
    finally:
        numba.set_num_threads(previous)
