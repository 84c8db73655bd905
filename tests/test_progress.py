"""Progress of a run: the live bar on odd terminals, the compiling notice, the ETA."""

from __future__ import annotations

import io
import math
import os
import pty
import select
import sys
from pathlib import Path

import numpy as np
import pytest

from verticalization import preset
from verticalization.abm.simulation import Simulation
from verticalization.progress import (COMPILING, DEFAULT_WIDTH, Progress, estimate_remaining,
                                      read_record)

DATA = Path(__file__).parent / "data"


def test_bar_on_a_terminal_whose_size_is_not_set(monkeypatch):
    """A fresh pseudo-terminal reports 0 x 0 (as under `script` or some IDE shells): the
    bar is drawn at the default width instead of not at all.  (tqdm asks the size of
    sys.stderr itself, so the pseudo-terminal stands in for it.)"""
    master, slave = pty.openpty()
    try:
        assert os.get_terminal_size(slave).columns == 0
        stream = os.fdopen(slave, "w", closefd=False)
        monkeypatch.setattr(sys, "stderr", stream)
        sim = Simulation(preset("paper"), seed=1)
        bar = Progress(sim, 1200.0, None, stream=stream)
        assert bar.bar is not None and bar.bar.ncols == DEFAULT_WIDTH
        sim.advance_to(1200.0)
        bar.update()
        bar.close()
        stream.flush()
        chunks = []
        while select.select([master], [], [], 1.0)[0]:  # everything written so far
            chunks.append(os.read(master, 65536))
        text = b"".join(chunks).decode()
    finally:
        os.close(master)
        os.close(slave)
    assert "simulated: 100%" in text and "cells" in text and "ETA" in text


def test_compiling_notice_while_numba_compiles():
    """numba's own compile event (what a cold cache triggers) switches the bar's status
    to the notice; afterwards it shows the rate and the ETA again."""
    from numba.core import event

    sim = Simulation(preset("paper"), seed=1)
    lines = io.StringIO()
    report = Progress(sim, 1200.0, True, log_interval=0.0, stream=lines)
    with event.trigger_event("numba:compile", data={}):
        assert report.compiling()
        report.update(frame=False)
    assert not report.compiling()
    sim.advance_to(600.0)
    report.update(frame=True)
    text = lines.getvalue().splitlines()
    assert text[0] == f"run: {COMPILING}"
    assert text[-1].startswith("run: t = 10.0/20.0 min") and "steps/s" in text[-1]


def _synthetic(k, c, p, t_start, t_end, n=400):
    """Samples of a run whose cost is exactly dW = k N dt with N = c t^p."""
    t = np.linspace(t_start, t_end, n)
    N = c * t**p
    W = k * c * (t ** (p + 1) - t_start ** (p + 1)) / (p + 1)
    return list(zip(W, t, N))


@pytest.mark.parametrize("p", [0.0, 1.0, 2.0, 3.5])
def test_estimator_is_exact_for_a_power_law_colony(p):
    k, c = 2e-3, 0.05
    samples = _synthetic(k, c, p, 3600.0, 30000.0)
    t_end = 36000.0
    want = k * c * (t_end ** (p + 1) - 30000.0 ** (p + 1)) / (p + 1)
    assert estimate_remaining(samples, t_end) == pytest.approx(want, rel=1e-3)
    assert estimate_remaining(samples, 30000.0) == 0.0
    assert math.isnan(estimate_remaining(samples[:1], t_end))


def _record(clock):
    return read_record(DATA / "progress_paper_10h.csv", clock)


def _worst_ratio(clock, start):
    wall, t, n = _record(clock)
    total, t_end = wall[-1], t[-1]
    worst = 1.0
    for i in range(len(t) - 1):
        left = total - wall[i]
        if wall[i] < start * total or left < 0.001 * total:
            continue
        est = estimate_remaining(list(zip(wall[:i + 1], t[:i + 1], n[:i + 1])), t_end)
        worst = max(worst, est / left, left / est)
    return worst


@pytest.mark.parametrize("clock, start, bound", [
    ("work", 0.2, 1.5), ("work", 0.5, 1.25), ("wall", 0.3, 2.2), ("wall", 0.5, 1.35)])
def test_estimator_on_a_recorded_run(clock, start, bound):
    """The recorded progress of a real 10 h standard run (paper preset, l0 = 1 µm,
    seed 1, one sample per simulated minute; 1,063 cells at the end; 2,138 s on the shared
    2-core machine whose load rose from 4 to 17 meanwhile).  From ``start`` (a share of
    the clock) on, the estimated time left is within ``bound`` times what the run then
    took.  With the work clock (cells x steps, free of the machine's load) it is within
    1.5x from a fifth of the run on and 1.25x from halfway; the estimator it replaced was
    5 to 17 times too long there (`python benchmarks/eta_record.py`), as in the issue
    (4 to 50 times)."""
    assert _worst_ratio(clock, start) < bound


def test_estimator_stops_at_max_cells():
    k, c, p = 2e-3, 0.05, 2.0
    samples = _synthetic(k, c, p, 3600.0, 20000.0)
    t_cap = 30000.0                        # where N = c t^2 reaches the cap
    cap = c * t_cap**2
    want = k * c * (t_cap ** 3 - 20000.0 ** 3) / 3
    assert estimate_remaining(samples, 1e6, max_cells=cap) == pytest.approx(want, rel=1e-3)
    assert estimate_remaining(samples, 25000.0, max_cells=cap) < want
    assert estimate_remaining(samples, 1e6, max_cells=10) == 0.0


def test_estimator_runs_on_to_the_frame_after_max_cells():
    """A run stops at the first frame with at least ``max_cells`` cells: the ETA runs to
    that frame, also once the cap is passed (a 10^4-cell run said 0:00:00 for minutes)."""
    k, c, p = 2e-3, 0.05, 2.0
    samples = _synthetic(k, c, p, 3600.0, 20000.0)
    frames = [700.0 * j for j in range(1, 100)]   # 30000 s (the cap) falls between frames
    cap = c * 30000.0**2

    def cost(t_stop):
        return k * c * (t_stop ** 3 - 20000.0 ** 3) / 3

    assert estimate_remaining(samples, 1e6, max_cells=cap, frames=frames) == \
        pytest.approx(cost(30100.0), rel=1e-3)
    assert estimate_remaining(samples, 1e6, max_cells=10, frames=frames) == \
        pytest.approx(cost(20300.0), rel=1e-3)
    assert estimate_remaining(samples, 1e6, max_cells=10, frames=[20000.0, 20300.0]) == 0.0
    # A colony that has almost stopped growing (p -> 0+) reaches the cap late: no overflow.
    slow = [(0.0, 1e4, 2000.0), (100.0, 2e4, 2001.0)]
    assert estimate_remaining(slow, 3e4, max_cells=10000, frames=frames) == \
        pytest.approx(estimate_remaining(slow, 3e4), rel=1e-12)
    # t_end before the cap's frame still ends the run.
    assert estimate_remaining(samples, 25000.0, max_cells=cap, frames=frames) == \
        pytest.approx(cost(25000.0), rel=1e-3)
