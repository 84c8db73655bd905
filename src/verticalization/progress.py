"""Progress of a run: a live bar on a terminal, status lines elsewhere, and its ETA.

:class:`Progress` reports on stderr while :func:`verticalization.runs.run_frames`
integrates: on a terminal a tqdm bar (simulated time, cells, steps/s, ETA); when the
output is not a terminal (a CI log, a cluster job's output file) one plain status line
every ``log_interval`` wall-clock seconds and one at the end.  A terminal whose size is
not set (a pseudo-terminal from ``script``, some IDE and CI shells report 0 columns)
gets a bar of :data:`DEFAULT_WIDTH` columns.  While numba compiles a kernel (it does
on the first run, a few seconds, and caches the result for later runs; numba's
``numba:compile`` events tell), the bar says ``compiling kernels (first run only)``
instead of a rate and an ETA.

The ETA (:func:`estimate_remaining`) models the wall-clock cost of a simulated second as
proportional to the number of cells, ``dW/dt = k N(t)``: ``k`` is measured over the
recent past (the last quarter of the wall time so far), and ``N`` is extrapolated as a
local power law of the time since the founder, ``N(s) = N(t) (s/t)^p`` with
``p = d ln N / d ln t`` measured over the same window.  A power law follows both the
early exponential growth (to first order) and the later, slower growth of a colony whose
edge advances at a constant speed (``N ~ t^2`` for a disk), where an exponential
extrapolation of the cost overestimates the time left many times over.
"""

from __future__ import annotations

import bisect
import math
import os
import sys
import time as _time
from typing import Any, Sequence

from .units import format_duration

__all__ = ["COMPILING", "DEFAULT_WIDTH", "Progress", "estimate_remaining", "read_record"]

#: Width [columns] and height [rows] taken for a terminal that reports no size.
DEFAULT_WIDTH = 100
DEFAULT_ROWS = 24
#: What the bar says while the kernels compile.
COMPILING = "compiling kernels (first run only)"


class _Compiling:
    """Counts the numba compilations in progress (numba's ``numba:compile`` events;
    loading a cached kernel is not one).  Compilation holds numba's global lock, so the
    count is changed by one thread at a time."""

    depth = 0
    installed = False

    @classmethod
    def install(cls) -> None:
        if cls.installed:
            return
        cls.installed = True
        try:
            from numba.core import event
        except ImportError:  # pragma: no cover - numba is a dependency
            return

        class Listener(event.Listener):
            def on_start(self, ev: Any) -> None:
                cls.depth += 1

            def on_end(self, ev: Any) -> None:
                cls.depth = max(cls.depth - 1, 0)

        event.register("numba:compile", Listener())


def _window_start(samples: Sequence[Sequence[float]], fraction: float, min_wall: float) -> int:
    """Index of the first sample of the recent window (the last ``fraction`` of the wall
    time, at least ``min_wall`` seconds, and at least two samples)."""
    wall = samples[-1][0]
    start_wall = wall - max(fraction * (wall - samples[0][0]), min_wall)
    i = len(samples) - 2
    while i > 0 and samples[i - 1][0] >= start_wall:
        i -= 1
    return max(i, 0)


def estimate_remaining(samples: Sequence[Sequence[float]], t_end: float,
                       fraction: float = 0.25, min_wall: float = 2.0,
                       max_cells: int | None = None,
                       frames: Sequence[float] | None = None) -> float:
    """Estimated wall seconds to reach the simulated time ``t_end`` [s].

    ``samples``: ``(wall [s], simulated time t [s], cells N)`` in order, the last one
    now; ``t`` is the time since the founder (so that the growth law is a law of the
    colony's age).  Over the recent window (the last ``fraction`` of the wall time, at
    least ``min_wall`` s) the cost per cell and simulated second is
    ``k = dW / integral N dt`` (trapezoids) and the growth exponent
    ``p = log(N_now / N_then) / log(t_now / t_then)``; the estimate is::

        W_left = k integral_t^t_end N(t) (s/t)^p ds
               = k N(t) t ((t_end/t)^(p+1) - 1) / (p + 1)

    With ``max_cells`` the run ends where the extrapolated ``N`` reaches it, if that
    comes before ``t_end``: ``t_end`` is replaced by ``t (max_cells / N)^(1/p)``, or,
    given the run's ascending frame times ``frames`` [s], by the first frame at or
    after that time (the run stops at a frame; at 10^4 cells a frame interval of
    10 min can be many wall minutes after the cap is passed).  Without ``frames``,
    0 once ``N`` has reached ``max_cells``.  NaN while it cannot be told (fewer than
    two samples with simulated progress, or no wall time spent yet); 0 at or past
    ``t_end``.
    """
    if not samples:
        return math.nan
    wall, t, n = (float(v) for v in samples[-1][:3])
    if t >= t_end:
        return 0.0
    i = _window_start(samples, fraction, min_wall)
    w0, t0, n0 = (float(v) for v in samples[i][:3])
    if not t > t0 or not wall > w0 or t <= 0:
        return math.nan
    cell_time = 0.0
    for a, b in zip(samples[i:-1], samples[i + 1:]):
        cell_time += 0.5 * (float(a[2]) + float(b[2])) * (float(b[1]) - float(a[1]))
    if not cell_time > 0:
        return math.nan
    k = (wall - w0) / cell_time
    p = math.log(n / n0) / math.log(t / t0) if t0 > 0 and n0 > 0 and n > 0 else 0.0
    p = min(max(p, 0.0), 50.0)
    if max_cells is not None and (p > 0 or n >= max_cells):
        # in logs: a colony that has almost stopped growing (p -> 0) reaches the cap late
        t_cap = t if n >= max_cells else \
            t * math.exp(min(math.log(max_cells / n) / p, math.log(t_end / t) + 1.0))
        if frames is not None:
            k_frame = bisect.bisect_left(frames, t_cap * (1.0 - 1e-12))
            if k_frame < len(frames):
                t_cap = float(frames[k_frame])
        elif n >= max_cells:
            return 0.0
        if t_cap <= t:
            return 0.0
        t_end = min(t_end, t_cap)
    x = math.log(t_end / t) * (p + 1.0)
    return k * n * t * math.expm1(min(x, 700.0)) / (p + 1.0)


def read_record(path, clock: str = "wall") -> tuple:
    """A recorded run's progress (a CSV with ``time_s, wall_s, n_cells, steps``, ``#``
    comments; what ``benchmarks/record_progress.py`` writes) as arrays ``(clock, t, N)``.

    ``clock``: ``"wall"`` [s] or ``"work"``, the sum of ``N dsteps`` [cell-steps] (what
    the wall time is on a machine of constant speed: the force evaluations are
    proportional to it)."""
    import csv

    import numpy as np

    with open(path, newline="") as fh:
        table = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    wall, t, n, steps = (np.array([float(row[k]) for row in table])
                         for k in ("wall_s", "time_s", "n_cells", "steps"))
    if clock == "work":
        wall = np.concatenate([[0.0], np.cumsum(0.5 * (n[1:] + n[:-1]) * np.diff(steps))])
    elif clock != "wall":
        raise ValueError(f"clock={clock!r}: allowed 'wall', 'work'")
    return wall, t, n


class Progress:
    """Reports the progress of a run of ``sim`` to ``t_end`` [s] on ``stream`` (stderr).

    ``enabled``: None or True shown, False silent.  ``log_interval`` [s]: wall time
    between status lines off a terminal (0: one per frame).  ``max_cells``: the run
    stops at the first of the frame times ``frames`` [s] with that many cells (the ETA
    counts on it).  Call :meth:`update` often
    (``frame=True`` after each frame), :meth:`note` for a message, :meth:`close` at the
    end.  Reads only ``sim.time``, ``sim.n_cells`` and ``sim.stats["steps"]``.
    """

    def __init__(self, sim: Any, t_end: float, enabled: bool | None,
                 log_interval: float = 30.0, stream: Any = None,
                 max_cells: int | None = None, frames: Sequence[float] | None = None) -> None:
        self.sim = sim
        self.max_cells = max_cells
        self.frames = None if frames is None else [float(f) for f in frames]
        self.t_end = float(t_end)
        self.t0 = float(sim.time)
        self.stream = sys.stderr if stream is None else stream
        try:
            tty = bool(self.stream.isatty())
        except (AttributeError, ValueError):
            tty = False
        self.enabled = True if enabled is None else bool(enabled)
        self.log_interval = max(float(log_interval), 0.0)
        self.wall0 = _time.perf_counter()
        self.last_line = -math.inf
        self.printed = math.nan  # simulated time of the last plain line
        self.steps0 = int(sim.stats["steps"])
        self.samples: list[tuple[float, float, int, int]] = [
            (0.0, self.t0, int(sim.n_cells), self.steps0)]
        self.bar = None
        self.poll = 0.5
        self.compiling_said = False
        _Compiling.install()
        if self.enabled and tty:
            from tqdm import tqdm

            width = self._terminal_width()
            # A terminal of 0 x 0 also makes tqdm take -1 rows and draw nothing at all.
            self.bar = tqdm(total=round((self.t_end - self.t0) / 60.0, 3), unit="min",
                            desc="simulated", file=self.stream, leave=True,
                            dynamic_ncols=width is None, ncols=width,
                            nrows=None if width is None else DEFAULT_ROWS,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} "
                                       "min [{elapsed}{postfix}]")
        elif self.enabled:
            self.poll = min(1.0, self.log_interval) if self.log_interval > 0 else 1.0

    def _terminal_width(self) -> int | None:
        """None when the terminal reports a usable width (the bar follows it), else
        :data:`DEFAULT_WIDTH`."""
        try:
            cols = os.get_terminal_size(self.stream.fileno()).columns
        except (AttributeError, ValueError, OSError, TypeError):
            # Not a real file (a test's stream): take the environment's or the default.
            cols = int(os.environ.get("COLUMNS", "0") or 0) if \
                os.environ.get("COLUMNS", "").isdigit() else 0
        return None if cols >= 20 else DEFAULT_WIDTH

    # --- measurements ---------------------------------------------------------------------
    def _sample(self) -> tuple[float, float, int, int]:
        wall = _time.perf_counter() - self.wall0
        point = (wall, float(self.sim.time), int(self.sim.n_cells), int(self.sim.stats["steps"]))
        if point[1] > self.samples[-1][1] or point[0] - self.samples[-1][0] > 5.0:
            self.samples.append(point)
            if len(self.samples) > 4000:  # a long run: keep every other old sample
                self.samples = self.samples[:-1000:2] + self.samples[-1000:]
        return point

    def _steps_per_s(self, now: tuple[float, float, int, int]) -> float:
        # Over the last ~5 s of wall time.
        ref = self.samples[0]
        for sample in reversed(self.samples):
            if now[0] - sample[0] >= 5.0:
                ref = sample
                break
        dt = now[0] - ref[0]
        return (now[3] - ref[3]) / dt if dt > 0 else 0.0

    def eta(self, now: tuple[float, float, int, int] | None = None) -> float:
        """Estimated wall seconds left (NaN when too early to tell); see
        :func:`estimate_remaining`."""
        now = self._sample() if now is None else now
        samples = self.samples if self.samples[-1] == now else [*self.samples, now]
        return estimate_remaining(samples, self.t_end, max_cells=self.max_cells,
                                  frames=self.frames)

    @staticmethod
    def compiling() -> bool:
        """True while numba compiles a kernel."""
        return _Compiling.depth > 0

    # --- output -----------------------------------------------------------------------------
    def update(self, frame: bool = True) -> None:
        if not self.enabled:
            return
        now = self._sample()
        compiling = self.compiling()
        if compiling:
            status = COMPILING
        else:
            status = (f"{self._steps_per_s(now):.0f} steps/s, "
                      f"ETA ~{format_duration(self.eta(now), 'clock')}")
        if self.bar is not None:
            self.bar.n = min(round((now[1] - self.t0) / 60.0, 3), self.bar.total)
            self.bar.set_postfix_str(f"{self.sim.n_cells} cells, {status}", refresh=True)
            return
        if compiling and not self.compiling_said:
            self.compiling_said = True
            self.note(f"run: {COMPILING}")
            return
        if now[0] - self.last_line < self.log_interval:
            return
        if not frame and self.log_interval <= 0:
            return
        self._line(now, status)

    def _line(self, now: tuple[float, float, int, int], status: str) -> None:
        self.last_line = now[0]
        self.printed = now[1]
        done = (now[1] - self.t0) / max(self.t_end - self.t0, 1e-300)
        print(f"run: t = {now[1] / 60.0:.1f}/{self.t_end / 60.0:.1f} min ({100.0 * done:.0f}%), "
              f"{self.sim.n_cells} cells, elapsed {format_duration(now[0], 'clock')}, "
              f"{status}", file=self.stream, flush=True)

    def note(self, text: str) -> None:
        """Print a message (above the bar on a terminal)."""
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        elif self.enabled:
            now = self._sample()
            if self.printed != now[1]:
                self._line(now, f"{self._steps_per_s(now):.0f} steps/s, "
                                f"ETA ~{format_duration(self.eta(now), 'clock')}")
