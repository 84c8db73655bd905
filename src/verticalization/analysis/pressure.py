"""Surface pressure on cells (Supplementary Figs. 10a and 12).

Per cell, from the engine's contact diagnostics (``force_inplane_sum``, the sum
over its cell-cell contacts of the magnitudes of the in-plane contact forces):

* surface pressure ``p = F / (2 L + 2 pi R)`` [pN/µm], the force sum over the
  footprint perimeter (Supplementary Fig. 12b; the definition the paper adopts
  because the force sum scales with the perimeter);
* force per footprint area ``f = F / (2 R L + pi R²)`` [pN/µm² = Pa]
  (Supplementary Fig. 12a),

with ``L = l sqrt(1 - n_z²)`` the projected cylinder length.

:class:`PressureField` is the joint distribution of p and the distance r from
the colony centre, as the fraction of all cells per (r, p) bin, and the mean p
per annulus (Supplementary Fig. 10a).  :class:`PressureVsLength` averages f
and p of the horizontal cells in the mixed interior (inside the interface of
:func:`.profiles.interface_radius`) in bins of projected length, and of the
vertical cells there as one point (Supplementary Fig. 12); ``slope_p`` and
``slope_f`` are the relative slopes ``d ln <x> / dL`` of the horizontal
cells' binned means, ~0 for the quantity that does not depend on size.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import ConfigError
from .base import (Analysis, check_fraction, check_positive, check_window, linear_fit, new_axes,
                   result)
from .cells import footprint_perimeter, projected_length, stadium_area
from .data import RunData, as_runs
from .orientation import BLUE, RED
from .profiles import frame_layers

__all__ = ["surface_pressure", "force_per_area", "PressureField", "PressureVsLength"]


def surface_pressure(cells: dict, radius: float) -> np.ndarray:
    """``force_inplane_sum / (2 L + 2 pi R)`` of each cell [pN/µm]."""
    if "force_inplane_sum" not in cells:
        raise ConfigError("surface pressure needs the per-cell field 'force_inplane_sum' "
                          "(the engine writes it; imaged data have no forces)")
    return np.asarray(cells["force_inplane_sum"], dtype=np.float64) / footprint_perimeter(
        cells["length"], cells["director"], radius)


def force_per_area(cells: dict, radius: float) -> np.ndarray:
    """``force_inplane_sum / (2 R L + pi R²)`` of each cell [pN/µm²]."""
    if "force_inplane_sum" not in cells:
        raise ConfigError("force per area needs the per-cell field 'force_inplane_sum'")
    return np.asarray(cells["force_inplane_sum"], dtype=np.float64) / stadium_area(
        cells["length"], cells["director"], radius)


def _check_forces(runs: list[RunData], what: str) -> None:
    for run in runs:
        if run.n_frames and not run.has_field("force_inplane_sum"):
            raise ConfigError(f"{what}: run {run.name} has no 'force_inplane_sum' field; "
                              "pressures need the engine's contact diagnostics")


class PressureField(Analysis):
    """Joint distribution of surface pressure p and radius r (Supplementary Fig. 10a).

    Parameters
    ----------
    dr : radial bin width [µm].
    p_bins : number of pressure bins on [0, p_max].
    p_max : upper pressure [pN/µm]; default the 99th percentile of the data.
    window : frames ``(t0, t1)`` [s]; default the last ``duration`` (30 min) of each run.
    surface_tolerance : surface cells.

    Results: ``r_edges`` [µm], ``p_edges`` [pN/µm], ``fraction`` (n_r, n_p,
    fraction of all pooled cells), ``mean_pressure`` (n_r,) [pN/µm],
    ``radii``, ``pressures`` (pooled per-cell values).
    """

    def __init__(self, dr: float = 1.0, p_bins: int = 40, p_max: float | None = None,
                 window: tuple[float, float] | None = None, duration: float = 30.0 * 60.0,
                 surface_tolerance: float | None = 0.25) -> None:
        self.dr = check_positive("dr", dr, "µm")
        if isinstance(p_bins, bool) or not isinstance(p_bins, int) or p_bins < 2:
            raise ConfigError(f"p_bins={p_bins!r} must be an integer >= 2")
        self.p_bins = p_bins
        self.p_max = check_positive("p_max", p_max, "pN/µm", allow_none=True)
        self.window = check_window("window", window)
        self.duration = check_positive("duration", duration, "s")
        self.surface_tolerance = surface_tolerance

    def compute(self, data) -> "PressureField":
        runs = [r for r in as_runs(data) if r.n_frames]
        _check_forces(runs, "PressureField")
        rs, ps = [], []
        for run in runs:
            for k in run.frames_in(self.window or run.last_window(self.duration)):
                lay = frame_layers(run, int(k), self.surface_tolerance)
                cells = run.frame(int(k))
                sub = {name: cells[name][lay["keep"]] for name in
                       ("length", "director", "force_inplane_sum")}
                rs.append(lay["r"])
                ps.append(surface_pressure(sub, run.radius))
        r = np.concatenate(rs) if rs else np.zeros(0)
        p = np.concatenate(ps) if ps else np.zeros(0)
        p_max = self.p_max or (float(np.percentile(p, 99)) if p.size else 1.0)
        p_max = p_max if p_max > 0 else 1.0
        n_r = max(1, int(math.ceil((r.max() if r.size else 1.0) / self.dr)))
        r_edges = np.arange(n_r + 1) * self.dr
        p_edges = np.linspace(0.0, p_max, self.p_bins + 1)
        hist = np.histogram2d(r, np.clip(p, 0.0, p_max * (1 - 1e-12)),
                              bins=(r_edges, p_edges))[0]
        n_in = np.histogram(r, bins=r_edges)[0]
        p_sum = np.histogram(r, bins=r_edges, weights=p)[0]
        with np.errstate(invalid="ignore", divide="ignore"):
            self._mean = np.where(n_in > 0, p_sum / n_in, np.nan)
        self._frac = hist / max(r.size, 1)
        self._r_edges, self._p_edges = r_edges, p_edges
        self._r, self._p = r, p
        return self._done()

    @result
    def r_edges(self) -> np.ndarray:
        return self._r_edges

    @result
    def p_edges(self) -> np.ndarray:
        return self._p_edges

    @result
    def fraction(self) -> np.ndarray:
        """Fraction of the pooled cells in each (r, p) bin, (n_r, n_p)."""
        return self._frac

    @result
    def mean_pressure(self) -> np.ndarray:
        """Mean p in each annulus [pN/µm] (NaN: empty)."""
        return self._mean

    @result
    def radii(self) -> np.ndarray:
        return self._r

    @result
    def pressures(self) -> np.ndarray:
        return self._p

    def plot(self, ax=None, colorbar: bool = True):
        """Cell fraction in colour over (r, p); white dashed: <p>(r)."""
        self._require()
        ax = new_axes(ax)
        frac = np.ma.masked_equal(self._frac.T, 0.0)
        mesh = ax.pcolormesh(self._r_edges, self._p_edges, frac, cmap="viridis",
                             shading="flat", rasterized=True)
        ax.set_facecolor("#20123a")
        centres = 0.5 * (self._r_edges[1:] + self._r_edges[:-1])
        ax.plot(centres, self._mean, "--", color="white", lw=1.5, label=r"$\langle p\rangle$")
        ax.set_xlabel(r"radius $r$ [µm]")
        ax.set_ylabel(r"surface pressure $p$ [pN/µm]")
        ax.set_ylim(self._p_edges[0], self._p_edges[-1])
        if colorbar:
            ax.figure.colorbar(mesh, ax=ax, label="cell fraction")
        ax.legend(fontsize=7, frameon=False, labelcolor="white", loc="upper right")
        return ax


class PressureVsLength(Analysis):
    """Force per area f and pressure p versus projected length in the mixed interior
    (Supplementary Fig. 12).

    Parameters
    ----------
    length_bins : edges of the projected-length bins [µm]; default 0.25 µm wide up to
        the largest projected length.
    window, duration : frames, as in :class:`PressureField`.
    interface_threshold : interface detection (:func:`.profiles.interface_radius`).
    min_count : fewest cells in a bin for its mean to be reported.
    surface_tolerance : surface cells.

    Results: ``length_centres`` [µm]; for horizontal cells ``mean_f_h``,
    ``mean_p_h`` and ``count_h`` per bin; for vertical cells ``length_v``,
    ``mean_f_v``, ``mean_p_v`` (single values); ``slope_p``, ``slope_f``
    [1/µm]; ``mean_p``, ``mean_f`` (over all interior cells).
    """

    def __init__(self, length_bins=None, window: tuple[float, float] | None = None,
                 duration: float = 30.0 * 60.0, interface_threshold: float = 0.2,
                 min_count: int = 5, surface_tolerance: float | None = 0.25) -> None:
        self.length_bins = None if length_bins is None else np.asarray(length_bins, float)
        if self.length_bins is not None and (self.length_bins.ndim != 1
                                             or self.length_bins.size < 2
                                             or np.any(np.diff(self.length_bins) <= 0)):
            raise ConfigError("length_bins must be increasing bin edges [µm] (at least two)")
        self.window = check_window("window", window)
        self.duration = check_positive("duration", duration, "s")
        self.interface_threshold = check_fraction("interface_threshold", interface_threshold)
        self.min_count = int(min_count)
        self.surface_tolerance = surface_tolerance

    def compute(self, data) -> "PressureVsLength":
        runs = [r for r in as_runs(data) if r.n_frames]
        _check_forces(runs, "PressureVsLength")
        L, f, p, vert = [], [], [], []
        for run in runs:
            for k in run.frames_in(self.window or run.last_window(self.duration)):
                lay = frame_layers(run, int(k), self.surface_tolerance, 1.0,
                                   self.interface_threshold)
                if not math.isfinite(lay["interface"]):
                    continue
                cells = run.frame(int(k))
                inside = lay["r"] < lay["interface"]
                sub = {name: cells[name][lay["keep"]][inside] for name in
                       ("length", "director", "force_inplane_sum")}
                L.append(projected_length(sub["length"], sub["director"]))
                f.append(force_per_area(sub, run.radius))
                p.append(surface_pressure(sub, run.radius))
                vert.append(lay["vertical"][inside])
        cat = (lambda a: np.concatenate(a) if a else np.zeros(0))
        L, f, p, vert = cat(L), cat(f), cat(p), cat(vert).astype(bool)
        edges = self.length_bins
        if edges is None:
            top = float(L[~vert].max()) if (~vert).any() else 1.0
            edges = np.arange(0.0, top + 0.25, 0.25)
            edges = edges if edges.size >= 2 else np.array([0.0, 0.25])
        h = ~vert
        count = np.histogram(L[h], bins=edges)[0]
        with np.errstate(invalid="ignore", divide="ignore"):
            mf = np.histogram(L[h], bins=edges, weights=f[h])[0] / count
            mp = np.histogram(L[h], bins=edges, weights=p[h])[0] / count
        few = count < self.min_count
        mf[few] = np.nan
        mp[few] = np.nan
        self._edges, self._count = edges, count
        self._mf, self._mp = mf, mp
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            self._v = (float(np.mean(L[vert])) if vert.any() else math.nan,
                       float(np.mean(f[vert])) if vert.any() else math.nan,
                       float(np.mean(p[vert])) if vert.any() else math.nan)
            self._all = (float(np.mean(p)) if p.size else math.nan,
                         float(np.mean(f)) if f.size else math.nan)
        c = 0.5 * (edges[1:] + edges[:-1])
        ok = np.isfinite(mp) & (mp > 0) & np.isfinite(mf) & (mf > 0)
        self._slope_p = linear_fit(c[ok], np.log(mp[ok]), count[ok])[0]
        self._slope_f = linear_fit(c[ok], np.log(mf[ok]), count[ok])[0]
        return self._done()

    @result
    def length_centres(self) -> np.ndarray:
        return 0.5 * (self._edges[1:] + self._edges[:-1])

    @result
    def count_h(self) -> np.ndarray:
        return self._count

    @result
    def mean_f_h(self) -> np.ndarray:
        """Mean force per footprint area of horizontal interior cells per bin [pN/µm²]."""
        return self._mf

    @result
    def mean_p_h(self) -> np.ndarray:
        """Mean surface pressure of horizontal interior cells per bin [pN/µm]."""
        return self._mp

    @result
    def length_v(self) -> float:
        return self._v[0]

    @result
    def mean_f_v(self) -> float:
        return self._v[1]

    @result
    def mean_p_v(self) -> float:
        return self._v[2]

    @result
    def mean_p(self) -> float:
        """Mean surface pressure of all interior cells [pN/µm]."""
        return self._all[0]

    @result
    def mean_f(self) -> float:
        return self._all[1]

    @result
    def slope_p(self) -> float:
        """``d ln <p> / dL`` of the horizontal cells [1/µm]."""
        return self._slope_p

    @result
    def slope_f(self) -> float:
        """``d ln <f> / dL`` of the horizontal cells [1/µm]."""
        return self._slope_f

    def plot(self, ax=None, quantity: str = "pressure"):
        """Supplementary Fig. 12b (``quantity='pressure'``) or 12a (``'force'``)."""
        self._require()
        if quantity not in ("pressure", "force"):
            raise ConfigError(f"quantity={quantity!r}: allowed 'pressure', 'force'")
        ax = new_axes(ax)
        c = self.length_centres
        if quantity == "pressure":
            yh, yv, ya = self._mp, self._v[2], self._all[0]
            ax.set_ylabel(r"surface pressure $\langle p\rangle$ [pN/µm]")
        else:
            yh, yv, ya = self._mf, self._v[1], self._all[1]
            ax.set_ylabel(r"force per area $\langle f\rangle$ [pN/µm$^2$]")
        ax.plot(c, yh, "o", color=BLUE, ms=4, label="horizontal")
        ax.plot([self._v[0]], [yv], "o", color=RED, ms=5, label="vertical")
        if math.isfinite(ya):
            ax.axhline(ya, color="k", ls="--", lw=1.0, label="all interior cells")
        ax.set_xlabel(r"projected cylinder length $\ell$ [µm]")
        ax.set_ylim(bottom=0.0)
        ax.legend(fontsize=7, frameon=False)
        return ax
