"""Cell orientation: verticality, the distribution P(|n_z|) and the onset of verticalization.

Main text Fig. 1: a cell is vertical when ``|n_z| > 0.5`` (``n`` and ``-n``
are the same cell, so the verticality is ``|n_z|``); the insets of Fig. 1c,d
and Supplementary Fig. 2e-h show the distribution of ``|n_z|`` over the
surface-attached cells at one time (300 and 250 min).

Onset of verticalization (the pink dashed line of Fig. 1c,d).  The paper
states "after about three hours, progeny near the biofilm center begin to
reorient" without an operational definition.  Here:

    t_on = the earliest frame time from which on the number of vertical
           surface cells is at least ``min_vertical`` (default 3) in every
           later frame.

Requiring several cells rejects a lone cell that stands up early and is
removed, and requiring persistence rejects fluctuations of a cell about
``|n_z| = 0.5``.  It needs no colony centre and no radial binning, so it works
for runs of any size and for imaged data (its resolution is the frame
interval).  Runs that never reach the criterion have ``t_on = NaN``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from .base import Analysis, mean_sem, new_axes, result
from .cells import VERTICAL_NZ, on_surface, verticality
from .data import as_runs

__all__ = ["OrientationDistribution", "Verticalization", "onset_time", "BLUE", "RED"]

#: Colours of horizontal and vertical cells in the paper's figures.
BLUE, RED = "#3b6fb6", "#c8373d"


def _tolerance(value):
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) \
            or not math.isfinite(value) or value < 0:
        raise ConfigError(f"surface_tolerance={value!r} must be None or a number >= 0 "
                          "(in units of the cell radius)")
    return float(value)


def onset_time(times, n_vertical, min_vertical: int = 3) -> float:
    """Earliest time from which ``n_vertical >= min_vertical`` holds in every later frame.

    ``times`` [s] and ``n_vertical`` (counts) are per frame; NaN if the last
    frame does not satisfy the criterion.
    """
    t = np.asarray(times, dtype=np.float64)
    n = np.asarray(n_vertical)
    if t.shape != n.shape:
        raise ConfigError(f"times {t.shape} and n_vertical {n.shape} must have the same shape")
    ok = n >= min_vertical
    if not ok.size or not ok[-1]:
        return math.nan
    bad = np.flatnonzero(~ok)
    first = int(bad[-1]) + 1 if bad.size else 0
    return float(t[first])


class OrientationDistribution(Analysis):
    """P(|n_z|) of the surface cells at one time (Fig. 1c,d insets, Supplementary Fig. 2e-h).

    Parameters
    ----------
    time : time [s] of the distribution; the frame nearest to it is used in
        every run (default 300 min, the time of the Fig. 1 insets; None: the
        last frame).
    bins : number of bins on [0, 1].
    surface_tolerance : cells count as surface-attached when their lowest
        centre-line point is below ``R (1 + surface_tolerance)``
        (:func:`~verticalization.analysis.cells.on_surface`); None keeps all
        cells.

    Results: ``bin_edges``, ``density`` (P, normalised so that its integral is
    1), ``counts``, ``n_cells``, ``vertical_fraction``, ``frame_times`` [s].
    """

    def __init__(self, time: float | None = 300.0 * 60.0, bins: int = 20,
                 surface_tolerance: float | None = 0.25) -> None:
        if time is not None:
            time = float(time)
        if isinstance(bins, bool) or not isinstance(bins, (int, np.integer)) or bins < 2:
            raise ConfigError(f"bins={bins!r} must be an integer >= 2")
        self.time = time
        self.bins = int(bins)
        self.surface_tolerance = _tolerance(surface_tolerance)

    def compute(self, data) -> "OrientationDistribution":
        runs = as_runs(data)
        edges = np.linspace(0.0, 1.0, self.bins + 1)
        counts = np.zeros(self.bins)
        times, widths = [], []
        for run in runs:
            if run.n_frames == 0:
                continue
            k = run.n_frames - 1 if self.time is None else run.nearest_frame(self.time)
            cells = run.frame(k)
            keep = np.ones(cells["position"].shape[0], dtype=bool) if self.surface_tolerance \
                is None else on_surface(cells, run.radius, self.surface_tolerance)
            nz = verticality(cells["director"])[keep]
            counts += np.histogram(nz, bins=edges)[0]
            times.append(float(run.times[k]))
            vert = nz[nz > VERTICAL_NZ]
            widths.append(float(np.std(vert, ddof=1)) if vert.size > 1 else math.nan)
        self._edges = edges
        self._counts = counts
        self._times = np.asarray(times)
        self._widths = np.asarray(widths)
        total = counts.sum()
        self._density = counts / (total * np.diff(edges)) if total else np.full(self.bins, np.nan)
        centres = 0.5 * (edges[1:] + edges[:-1])
        self._vfrac = float(counts[centres > VERTICAL_NZ].sum() / total) if total else math.nan
        return self._done()

    @result
    def bin_edges(self) -> np.ndarray:
        return self._edges

    @result
    def bin_centres(self) -> np.ndarray:
        return 0.5 * (self._edges[1:] + self._edges[:-1])

    @result
    def counts(self) -> np.ndarray:
        return self._counts

    @result
    def density(self) -> np.ndarray:
        """P(|n_z|), integrating to 1."""
        return self._density

    @result
    def n_cells(self) -> int:
        return int(self._counts.sum())

    @result
    def vertical_fraction(self) -> float:
        """Fraction of the cells with |n_z| > 0.5 (bins wholly above 0.5; bins straddle
        0.5 only for an odd number of bins)."""
        return self._vfrac

    @result
    def frame_times(self) -> np.ndarray:
        """Time [s] of the frame used in each run."""
        return self._times

    @result
    def vertical_peak_widths(self) -> np.ndarray:
        """Per run: the standard deviation of |n_z| over its vertical cells (|n_z| > 0.5),
        the width of the vertical peak of P(|n_z|) (NaN with fewer than two)."""
        return self._widths

    def plot(self, ax=None):
        """Bar histogram, horizontal bins blue and vertical red, as in the Fig. 1 insets."""
        self._require()
        ax = new_axes(ax, (3.2, 2.6))
        centres = self.bin_centres
        colours = [RED if c > VERTICAL_NZ else BLUE for c in centres]
        ax.bar(centres, self._density, width=np.diff(self._edges), color=colours,
               edgecolor="white", linewidth=0.5)
        ax.set_xlim(0.0, 1.0)
        ax.set_xlabel(r"verticality $|n_z|$")
        ax.set_ylabel(r"$P(|n_z|)$")
        if self._times.size:
            ax.set_title(f"t = {np.mean(self._times) / 60.0:.0f} min, {self.n_cells} cells",
                         fontsize=9)
        return ax


class Verticalization(Analysis):
    """Vertical cells over time and the onset of verticalization (see the module docstring).

    Parameters
    ----------
    min_vertical : number of vertical cells that defines the onset.
    surface_tolerance : as in :class:`OrientationDistribution`.

    Results (per run, in the order given): ``times`` [s], ``n_cells``,
    ``n_vertical``, ``onset_times`` [s]; ``onset_time``, ``onset_sem`` [s]
    (mean and SEM over the runs that verticalized).
    """

    def __init__(self, min_vertical: int = 3, surface_tolerance: float | None = 0.25) -> None:
        if isinstance(min_vertical, bool) or not isinstance(min_vertical, (int, np.integer)) \
                or min_vertical < 1:
            raise ConfigError(f"min_vertical={min_vertical!r} must be an integer >= 1")
        self.min_vertical = int(min_vertical)
        self.surface_tolerance = _tolerance(surface_tolerance)

    def compute(self, data) -> "Verticalization":
        self._times, self._n, self._nv, self._onsets = [], [], [], []
        for run in as_runs(data):
            n = np.zeros(run.n_frames, dtype=np.int64)
            nv = np.zeros(run.n_frames, dtype=np.int64)
            for k in range(run.n_frames):
                cells = run.frame(k)
                keep = np.ones(cells["position"].shape[0], dtype=bool) \
                    if self.surface_tolerance is None \
                    else on_surface(cells, run.radius, self.surface_tolerance)
                n[k] = keep.sum()
                nv[k] = int(np.count_nonzero(verticality(cells["director"])[keep] > VERTICAL_NZ))
            self._times.append(run.times)
            self._n.append(n)
            self._nv.append(nv)
            self._onsets.append(onset_time(run.times, nv, self.min_vertical))
        return self._done()

    @result
    def times(self) -> list[np.ndarray]:
        return self._times

    @result
    def n_cells(self) -> list[np.ndarray]:
        return self._n

    @result
    def n_vertical(self) -> list[np.ndarray]:
        return self._nv

    @result
    def onset_times(self) -> np.ndarray:
        """Onset of verticalization of each run [s] (NaN: none)."""
        return np.asarray(self._onsets, dtype=np.float64)

    @result
    def onset_time(self) -> float:
        """Mean onset over the runs that verticalized [s]."""
        return mean_sem(self._onsets)[0]

    @result
    def onset_sem(self) -> float:
        """Standard error of the mean onset [s] (NaN for fewer than two runs)."""
        return mean_sem(self._onsets)[1]

    def plot(self, ax=None):
        """Fraction of vertical cells versus time, one line per run, onsets dashed."""
        self._require()
        ax = new_axes(ax)
        labelled = False
        for t, n, nv, t_on in zip(self._times, self._n, self._nv, self._onsets):
            frac = np.where(n > 0, nv / np.maximum(n, 1), np.nan)
            line, = ax.plot(t / 60.0, frac, lw=1.2)
            if math.isfinite(t_on):
                ax.axvline(t_on / 60.0, color=line.get_color(), ls="--", lw=0.8,
                           label=None if labelled else
                           f"onset (>= {self.min_vertical} vertical cells from then on)")
                labelled = True
        ax.set_xlabel("time t [min]")
        ax.set_ylabel("fraction of vertical cells")
        ax.set_ylim(0.0, 1.0)
        if labelled:
            ax.legend(fontsize=7, frameon=False, loc="upper left")
        return ax
