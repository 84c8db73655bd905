"""The space-time verticality map of Fig. 1c,d.

For every bin of (in-plane distance r from the colony centre, time t) the map
holds the fraction of the surface cells in that bin that are vertical
(``|n_z| > 0.5``).  Per run, a bin pools the cells of all frames that fall in
its time interval; the map of several runs is the mean over the runs that have
cells in the bin ("each spatiotemporal bin is averaged over ten simulated
biofilms", Fig. 1d).  Bins with no cells in any run are NaN and drawn grey.

On a curved substrate r is measured along the surface and the verticality is
``|n . nu|`` with nu the local normal (:mod:`.data`: the frames are in surface
coordinates).  The colony centre of a frame is the mean in-plane position of its cells.  The
biofilm edge drawn on the map (black dashed) is the basal radius R_B(t) of
:mod:`.footprint` averaged over the runs; the onset of verticalization (pink
dashed) is the mean of the runs' onsets (:func:`.orientation.onset_time`).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import ConfigError
from .base import Analysis, check_positive, new_axes, result
from .cells import VERTICAL_NZ, in_plane_radius, on_surface, verticality
from .data import as_runs
from .footprint import basal_radius
from .orientation import BLUE, RED, Verticalization

__all__ = ["VerticalityKymograph", "verticality_colormap", "PINK"]

#: Colour of the onset line (Fig. 1c,d).
PINK = "#f06eaa"


def verticality_colormap():
    """Blue (all horizontal) through light grey to red (all vertical); NaN grey."""
    from matplotlib.colors import LinearSegmentedColormap

    cmap = LinearSegmentedColormap.from_list("verticality", [BLUE, "#f4f0ec", RED])
    return cmap.with_extremes(bad="#9a9a9a")


def _nanmean(a: np.ndarray, axis: int) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(a, axis=axis)


class VerticalityKymograph(Analysis):
    """Fraction of vertical cells per (radius, time) bin, averaged over runs (Fig. 1c,d).

    Parameters
    ----------
    dr : radial bin width [µm].
    r_max : outer radius of the map [µm]; default: the largest cell distance seen.
    time_bin : width of the time bins [s]; default one bin per frame of the first run
        (bin edges halfway between its frames; the frames of the other runs fall
        into the bin that contains their time).
    min_vertical : onset criterion (:func:`.orientation.onset_time`).
    surface_tolerance : which cells count as surface cells (:func:`.cells.on_surface`);
        None keeps all.
    resolution : pixel size [µm] of the basal-area measurement (default R/20).

    Results: ``r_edges`` [µm], ``t_edges`` [s], ``fraction`` (n_t, n_r; NaN for
    empty bins), ``counts`` (cells per bin, summed over runs and frames),
    ``run_fractions`` (n_runs, n_t, n_r), ``edge_radius`` (n_t,) [µm],
    ``onset_time`` [s] (mean over runs), ``onset_times`` [s].
    """

    def __init__(self, dr: float = 1.0, r_max: float | None = None,
                 time_bin: float | None = None, min_vertical: int = 3,
                 surface_tolerance: float | None = 0.25, resolution: float | None = None
                 ) -> None:
        self.dr = check_positive("dr", dr, "µm")
        self.r_max = check_positive("r_max", r_max, "µm", allow_none=True)
        self.time_bin = check_positive("time_bin", time_bin, "s", allow_none=True)
        self.min_vertical = min_vertical
        self.surface_tolerance = surface_tolerance
        self.resolution = resolution

    def _time_edges(self, runs) -> np.ndarray:
        if self.time_bin is not None:
            t_end = max(float(r.times[-1]) for r in runs if r.n_frames)
            n = int(math.floor(t_end / self.time_bin)) + 1
            return np.arange(n + 1) * self.time_bin
        t = runs[0].times
        if t.size == 1:
            return np.array([t[0] - 0.5, t[0] + 0.5])
        mid = 0.5 * (t[1:] + t[:-1])
        return np.concatenate(([t[0] - (mid[0] - t[0])], mid, [t[-1] + (t[-1] - mid[-1])]))

    def compute(self, data) -> "VerticalityKymograph":
        runs = [r for r in as_runs(data) if r.n_frames]
        if not runs:
            raise ConfigError("VerticalityKymograph needs at least one run with frames")
        t_edges = self._time_edges(runs)
        n_t = t_edges.size - 1
        per_frame = []
        r_far = 0.0
        for run in runs:
            rows = []
            for k in range(run.n_frames):
                cells = run.frame(k)
                keep = np.ones(cells["position"].shape[0], dtype=bool) \
                    if self.surface_tolerance is None \
                    else on_surface(cells, run.radius, self.surface_tolerance)
                pos = cells["position"][keep]
                r = in_plane_radius(pos, run.centre(k)) if pos.shape[0] else np.zeros(0)
                vert = verticality(cells["director"][keep]) > VERTICAL_NZ
                edge = basal_radius(pos, cells["director"][keep], cells["length"][keep],
                                    run.radius, self.resolution, run.substrate) \
                    if pos.shape[0] else 0.0
                rows.append((float(run.times[k]), r, vert, edge))
                if r.size:
                    r_far = max(r_far, float(r.max()))
            per_frame.append(rows)
        r_max = self.r_max if self.r_max is not None else max(self.dr, r_far + 1e-9)
        n_r = int(math.ceil(r_max / self.dr - 1e-9))
        r_edges = np.arange(n_r + 1) * self.dr
        n_all = np.zeros((len(runs), n_t, n_r))
        v_all = np.zeros((len(runs), n_t, n_r))
        edge_sum = np.zeros((len(runs), n_t))
        edge_n = np.zeros((len(runs), n_t))
        for j, rows in enumerate(per_frame):
            for t, r, vert, edge in rows:
                i = int(np.searchsorted(t_edges, t, side="right")) - 1
                if not 0 <= i < n_t:
                    continue
                n_all[j, i] += np.histogram(r, bins=r_edges)[0]
                v_all[j, i] += np.histogram(r[vert], bins=r_edges)[0]
                edge_sum[j, i] += edge
                edge_n[j, i] += 1
        with np.errstate(invalid="ignore", divide="ignore"):
            run_frac = np.where(n_all > 0, v_all / n_all, np.nan)
            run_edge = np.where(edge_n > 0, edge_sum / edge_n, np.nan)
        self._r_edges, self._t_edges = r_edges, t_edges
        self._run_frac = run_frac
        self._frac = _nanmean(run_frac, 0)
        self._counts = n_all.sum(axis=0)
        self._edge = _nanmean(run_edge, 0)
        onset = Verticalization(self.min_vertical, self.surface_tolerance).compute(runs)
        self._onsets = onset.onset_times
        self._onset = onset.onset_time
        return self._done()

    @result
    def r_edges(self) -> np.ndarray:
        return self._r_edges

    @result
    def t_edges(self) -> np.ndarray:
        return self._t_edges

    @result
    def fraction(self) -> np.ndarray:
        """Vertical fraction, (n_t, n_r); NaN where no run has cells."""
        return self._frac

    @result
    def counts(self) -> np.ndarray:
        """Cells per bin, summed over frames and runs, (n_t, n_r)."""
        return self._counts

    @result
    def run_fractions(self) -> np.ndarray:
        return self._run_frac

    @result
    def edge_radius(self) -> np.ndarray:
        """Mean basal radius R_B in each time bin [µm]."""
        return self._edge

    @result
    def onset_times(self) -> np.ndarray:
        return self._onsets

    @result
    def onset_time(self) -> float:
        return self._onset

    def plot(self, ax=None, colorbar: bool = True):
        """Radius on x, time [min] on y; grey: no cells; pink: onset; black: edge R_B."""
        self._require()
        ax = new_axes(ax, (4.2, 3.6))
        t_min = self._t_edges / 60.0
        frac = np.ma.masked_invalid(self._frac)
        mesh = ax.pcolormesh(self._r_edges, t_min, frac, cmap=verticality_colormap(),
                             vmin=0.0, vmax=1.0, shading="flat", rasterized=True)
        t_mid = 0.5 * (t_min[1:] + t_min[:-1])
        ok = np.isfinite(self._edge)
        ax.plot(self._edge[ok], t_mid[ok], "k--", lw=1.2, label="edge $R_B$")
        if math.isfinite(self._onset):
            ax.axhline(self._onset / 60.0, color=PINK, ls="--", lw=1.5,
                       label=f"onset {self._onset / 60.0:.0f} min")
        ax.set_xlim(self._r_edges[0], self._r_edges[-1])
        ax.set_ylim(t_min[0], t_min[-1])
        ax.set_xlabel(r"radius $r$ [µm]")
        ax.set_ylabel("time $t$ [min]")
        if colorbar:
            ax.figure.colorbar(mesh, ax=ax, label="fraction of vertical cells")
        ax.legend(loc="lower right", fontsize=7, frameon=False, labelcolor="white")
        return ax
