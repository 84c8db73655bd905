"""Expansion along the surface: basal radius, expansion speed c*, aspect ratio (Fig. 4b,c).

Basal radius (Fig. 4b caption): "R_B is defined at each time point as the
radius of a circle with area equal to that of the biofilm base", here the area
of the union of the surface cells' footprints
(:func:`~verticalization.analysis.footprint.basal_radius`).

Expansion speed: "determined from a linear fit of the basal radius R_B of the
biofilm versus time".  R_B grows exponentially while the colony is a
horizontal monolayer (``R_B ~ exp(alpha t / 2)``, Supplementary Note "Origin
of vertical ordering") and linearly once the vertical core has formed, so the
fit window is the linear regime: by default from ``lag`` (30 min) after the
run's onset of verticalization (:func:`.orientation.onset_time`) to the last
frame; a run that never verticalizes, or whose window holds fewer than
``min_points`` frames, is fitted over the second half of its frames (and
flagged in ``window_kinds``).  Each run gives c* with the ordinary
least-squares standard error of the slope; several runs give the mean and its
standard error (SEM, ``std(ddof=1)/sqrt(n)``).

Aspect ratio (Fig. 4c): ``H / R_B`` with ``H = 3 V / (2 R_B²)``, the height of
the semi-ellipsoid with base radius R_B and the biofilm's volume V.  For cell
data V is the summed cell volume (``volume="cells"``); imaged biofilms pass
their measured envelope volumes to :meth:`AspectRatio.compute`.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..errors import ConfigError
from .base import Analysis, check_window, linear_fit, mean_sem, new_axes, result
from .cells import cell_volume, on_surface
from .data import RunData, as_runs
from .footprint import basal_radius
from .orientation import Verticalization

__all__ = ["basal_radius_series", "frame_basal_radius", "ExpansionSpeed", "AspectRatio",
           "aspect_ratio"]


def basal_radius_series(run: RunData, surface_tolerance: float | None = 0.25,
                        resolution: float | None = None) -> np.ndarray:
    """R_B [µm] of every frame of ``run`` from the surface cells' footprints (on a sphere
    the geodesic radius of the cap with the footprints' surface area, :mod:`.footprint`)."""
    return np.array([frame_basal_radius(run.frame(k), run.radius, surface_tolerance,
                                        resolution, run.substrate)
                     for k in range(run.n_frames)], dtype=np.float64)


def frame_basal_radius(cells: dict, radius: float, surface_tolerance: float | None = 0.25,
                       resolution: float | None = None, substrate=None) -> float:
    """R_B [µm] of one frame from its surface cells' footprints (0 without any)."""
    keep = np.ones(cells["position"].shape[0], dtype=bool) if surface_tolerance is None \
        else on_surface(cells, radius, surface_tolerance)
    if not keep.any():
        return 0.0
    return float(basal_radius(cells["position"][keep], cells["director"][keep],
                              cells["length"][keep], radius, resolution, substrate))


def aspect_ratio(volume, basal_radius_um) -> np.ndarray:
    """``H / R_B`` with ``H = 3 V / (2 R_B²)`` (Fig. 4c); V [µm³], R_B [µm]."""
    v = np.asarray(volume, dtype=np.float64)
    rb = np.asarray(basal_radius_um, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(rb > 0, 1.5 * v / rb**3, np.nan)


class ExpansionSpeed(Analysis):
    """Basal radius R_B(t) and the expansion speed c* from its linear regime (Fig. 4b).

    Parameters
    ----------
    window : fit window ``(t0, t1)`` [s] used for every run; default: the
        linear regime (see the module docstring).
    lag : delay after the onset of verticalization at which the default window
        starts [s].
    min_points : fewest frames in a fit window.
    min_vertical : onset criterion.
    surface_tolerance, resolution : surface cells and pixel size [µm] for R_B.

    Results: ``times`` and ``basal_radii`` (lists, one array per run, [s] and
    [µm]), ``windows`` [s], ``window_kinds`` ('given', 'onset' or 'second
    half'), ``speeds`` and ``speed_errors`` [µm/s] (per run: slope and its
    standard error), ``mean_speed`` and ``sem`` [µm/s] over runs,
    ``speed_error`` [µm/s] (the SEM for several runs, the fit's standard error
    for one).
    """

    def __init__(self, window: tuple[float, float] | None = None, lag: float = 30.0 * 60.0,
                 min_points: int = 4, min_vertical: int = 3,
                 surface_tolerance: float | None = 0.25, resolution: float | None = None
                 ) -> None:
        self.window = check_window("window", window)
        if not (isinstance(lag, (int, float)) and math.isfinite(lag) and lag >= 0):
            raise ConfigError(f"lag={lag!r} must be a number >= 0 [s]")
        if isinstance(min_points, bool) or not isinstance(min_points, int) or min_points < 2:
            raise ConfigError(f"min_points={min_points!r} must be an integer >= 2")
        self.lag = float(lag)
        self.min_points = min_points
        self.min_vertical = min_vertical
        self.surface_tolerance = surface_tolerance
        self.resolution = resolution

    def compute(self, data) -> "ExpansionSpeed":
        runs = [r for r in as_runs(data) if r.n_frames]
        if not runs:
            raise ConfigError("ExpansionSpeed needs at least one run with frames")
        onsets = Verticalization(self.min_vertical, self.surface_tolerance).compute(runs)
        self._t, self._rb, self._win, self._kind = [], [], [], []
        self._fits = []
        for run, t_on in zip(runs, onsets.onset_times):
            t = run.times
            rb = basal_radius_series(run, self.surface_tolerance, self.resolution)
            if self.window is not None:
                win, kind = self.window, "given"
            else:
                win, kind = (t_on + self.lag, float(t[-1])), "onset"
                sel = (t >= win[0] - 1e-9) & (t <= win[1] + 1e-9)
                if not math.isfinite(t_on) or sel.sum() < self.min_points:
                    win, kind = (float(t[len(t) // 2]), float(t[-1])), "second half"
            sel = (t >= win[0] - 1e-9) & (t <= win[1] + 1e-9)
            if sel.sum() >= self.min_points:
                b, a, se_b, _ = linear_fit(t[sel], rb[sel])
            else:
                b = a = se_b = math.nan
            self._t.append(t)
            self._rb.append(rb)
            self._win.append(win)
            self._kind.append(kind)
            self._fits.append((b, a, se_b))
        return self._done()

    @result
    def times(self) -> list[np.ndarray]:
        return self._t

    @result
    def basal_radii(self) -> list[np.ndarray]:
        return self._rb

    @result
    def windows(self) -> list[tuple[float, float]]:
        return self._win

    @result
    def window_kinds(self) -> list[str]:
        return self._kind

    @result
    def speeds(self) -> np.ndarray:
        """c* of each run [µm/s]."""
        return np.array([f[0] for f in self._fits])

    @result
    def speed_errors(self) -> np.ndarray:
        """Standard error of each run's fitted slope [µm/s]."""
        return np.array([f[2] for f in self._fits])

    @result
    def mean_speed(self) -> float:
        return mean_sem(self.speeds)[0]

    @result
    def sem(self) -> float:
        """SEM of c* over the runs [µm/s] (NaN for one run)."""
        return mean_sem(self.speeds)[1]

    @result
    def speed_error(self) -> float:
        """SEM over runs, or for a single run the standard error of its fit [µm/s]."""
        mean, sem, n = mean_sem(self.speeds)
        if n == 1:
            return float(self.speed_errors[np.isfinite(self.speeds)][0])
        return sem

    def plot(self, ax=None):
        """R_B versus time [h] for each run, with its fitted line over the fit window."""
        self._require()
        ax = new_axes(ax)
        for t, rb, win, (b, a, _) in zip(self._t, self._rb, self._win, self._fits):
            ax.plot(t / 3600.0, rb, "o", ms=2.5, alpha=0.7)
            if math.isfinite(b):
                tt = np.array(win)
                ax.plot(tt / 3600.0, a + b * tt, "--", color="k", lw=1.0)
        ax.set_xlabel("time $t$ [h]")
        ax.set_ylabel(r"basal radius $R_B$ [µm]")
        if np.isfinite(self.mean_speed):
            err = self.speed_error
            ax.set_title(rf"$c^*$ = {self.mean_speed * 3600:.2f} $\pm$ {err * 3600:.2f} µm/h "
                         f"({len(self._t)} run{'s' if len(self._t) > 1 else ''})", fontsize=9)
        return ax


class AspectRatio(Analysis):
    """Aspect ratio ``H / R_B`` of a biofilm over time (Fig. 4c).

    Parameters
    ----------
    surface_tolerance, resolution : as in :class:`ExpansionSpeed` (R_B from the
        surface cells).

    ``compute(data, volumes=None)``: ``volumes`` is one array of biofilm
    volumes [µm³] per run and frame (imaged envelopes); None sums the cell
    volumes of each frame (every cell, not only the surface layer).

    Results: ``times`` [s], ``volumes`` [µm³], ``basal_radii`` [µm],
    ``heights`` [µm] and ``aspect_ratios`` (lists, one array per run).
    """

    def __init__(self, surface_tolerance: float | None = 0.25,
                 resolution: float | None = None) -> None:
        self.surface_tolerance = surface_tolerance
        self.resolution = resolution

    def compute(self, data, volumes: Sequence | None = None) -> "AspectRatio":
        runs = as_runs(data)
        if volumes is not None and len(volumes) != len(runs):
            raise ConfigError(f"volumes: {len(volumes)} arrays given for {len(runs)} runs")
        self._t, self._v, self._rb = [], [], []
        for j, run in enumerate(runs):
            rb = basal_radius_series(run, self.surface_tolerance, self.resolution)
            if volumes is None:
                v = np.array([cell_volume(run.frame(k)["length"], run.radius).sum()
                              for k in range(run.n_frames)])
            else:
                v = np.asarray(volumes[j], dtype=np.float64).reshape(-1)
                if v.size != run.n_frames:
                    raise ConfigError(f"volumes[{j}] has {v.size} values for {run.n_frames} "
                                      "frames")
            self._t.append(run.times)
            self._v.append(v)
            self._rb.append(rb)
        return self._done()

    @result
    def times(self) -> list[np.ndarray]:
        return self._t

    @result
    def volumes(self) -> list[np.ndarray]:
        return self._v

    @result
    def basal_radii(self) -> list[np.ndarray]:
        return self._rb

    @result
    def heights(self) -> list[np.ndarray]:
        """``H = 3 V / (2 R_B²)`` [µm]."""
        return [rb * a for rb, a in zip(self._rb, self.aspect_ratios)]

    @result
    def aspect_ratios(self) -> list[np.ndarray]:
        return [aspect_ratio(v, rb) for v, rb in zip(self._v, self._rb)]

    def plot(self, ax=None):
        """``H / R_B`` versus biofilm volume V (log scale), one line per run."""
        self._require()
        ax = new_axes(ax)
        for v, a in zip(self._v, self.aspect_ratios):
            ok = np.isfinite(a) & (v > 0)
            ax.plot(v[ok], a[ok], "o-", ms=2.5, lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel(r"biofilm volume $V$ [µm$^3$]")
        ax.set_ylabel(r"aspect ratio $H/R_B$")
        return ax
