"""Radial density profiles of horizontal and vertical cells (Fig. 3b).

In annuli of width ``dr`` (1 µm in the paper) about the colony centre, the
densities of horizontal and vertical surface cells [cells/µm²] and the total
density of the continuum model ``rho_tot = rho_h + xi rho_v`` (main text eq.
1), averaged over a time window (Fig. 3b: 50 min for the experiment, 6 min for
the model) and over runs, against the radius shifted to the interface between
the mixed interior and the horizontal periphery, ``r~ = r - r_i``.

Interface ``r_i`` of a frame (:func:`interface_radius`): in 1-µm annuli from
the centre, the vertical fraction of the cells; starting from the innermost
annulus in which it reaches ``threshold`` (default 0.2), ``r_i`` is the outer
edge of the last annulus before it first drops below the threshold (empty
annuli are skipped).  For a sharp step (all vertical inside, all horizontal
outside, step on an annulus edge) this is the step radius; a frame without a
vertical core has no interface and is skipped.  The paper defines the
interface only through the continuum model, where rho_v vanishes there: a low
threshold puts r_i where vertical cells begin, as in the model.

Densities: per run, the cells counted in a shifted annulus [a, b] over the
window's frames divided by the summed areas ``pi ((r_i + b)² - (r_i + a)²)``
of those annuli (radii clipped at 0), so that frames with different r_i are
weighted correctly.  The runs' profiles are then averaged (NaN where a run has
no area).

xi, the ratio of vertical to horizontal footprints (Fig. 3a; Supplementary
"Choice of parameters for the continuum model": "the average ratio of
footprints in the mixed interior"), is the mean footprint area
``2 R L + pi R²`` of the vertical cells inside r_i divided by that of the
horizontal cells inside r_i, over the window, unless given (when no horizontal
cell lies inside, all horizontal surface cells are used).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import ConfigError
from .base import Analysis, check_fraction, check_positive, check_window, new_axes, result
from .cells import (VERTICAL_NZ, annulus_area, in_plane_radius, on_surface, stadium_area,
                    verticality)
from .data import RunData, as_runs
from .orientation import BLUE, RED

__all__ = ["interface_radius", "frame_layers", "RadialProfiles"]


def interface_radius(r, vertical, dr: float = 1.0, threshold: float = 0.2,
                     min_cells: int = 2) -> float:
    """Radius [µm] of the interface between the vertical core and the horizontal periphery.

    ``r`` (N,) in-plane distances from the centre [µm], ``vertical`` (N,) bool.
    See the module docstring; NaN when no annulus with at least ``min_cells``
    cells reaches ``threshold``.
    """
    r = np.asarray(r, dtype=np.float64)
    vertical = np.asarray(vertical, dtype=bool)
    if r.size == 0:
        return math.nan
    n_bins = int(math.floor(r.max() / dr)) + 1
    edges = np.arange(n_bins + 1) * dr
    n = np.histogram(r, bins=edges)[0]
    v = np.histogram(r[vertical], bins=edges)[0]
    occupied = np.flatnonzero(n > 0)
    frac = v[occupied] / n[occupied]
    above = (frac >= threshold) & (n[occupied] >= min_cells)
    start = np.flatnonzero(above)
    if start.size == 0:
        return math.nan
    i0 = int(start[0])
    below = np.flatnonzero(frac[i0:] < threshold)
    last = i0 + int(below[0]) - 1 if below.size else occupied.size - 1
    return float(edges[occupied[last] + 1])


def frame_layers(run: RunData, k: int, surface_tolerance: float | None = 0.25,
                 dr: float = 1.0, threshold: float = 0.2) -> dict[str, np.ndarray | float]:
    """Surface cells of frame ``k``: distance from the centre, vertical flag, interface.

    Returns ``{"r", "vertical", "interface", "keep"}``; ``keep`` selects the
    surface cells among the frame's cells, ``r`` and ``vertical`` refer to them.
    """
    cells = run.frame(k)
    keep = np.ones(cells["position"].shape[0], dtype=bool) if surface_tolerance is None \
        else on_surface(cells, run.radius, surface_tolerance)
    r = in_plane_radius(cells["position"][keep], run.centre(k)) if keep.any() else np.zeros(0)
    vertical = verticality(cells["director"][keep]) > VERTICAL_NZ
    r_i = interface_radius(r, vertical, dr, threshold)
    return {"r": r, "vertical": vertical, "interface": r_i, "keep": keep}


def _nanmean(a, axis=0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(a, axis=axis)


class RadialProfiles(Analysis):
    """rho_h, rho_v and rho_tot in annuli, against the shifted radius (Fig. 3b).

    Parameters
    ----------
    dr : annulus width [µm].
    window : time window ``(t0, t1)`` [s]; default the last ``duration`` of each run.
    duration : length of the default window [s] (30 min).
    shift : measure the radius from each frame's interface (True) or from the
        centre (False).
    r_range : range of the (shifted) radius [µm]; default (-15, 10) shifted,
        (0, 30) unshifted.
    interface_threshold : see :func:`interface_radius`.
    xi : footprint ratio for rho_tot; default measured (module docstring).
    surface_tolerance : surface cells (:func:`.cells.on_surface`).

    Results: ``r_edges`` and ``r`` (centres) [µm], ``rho_h``, ``rho_v``,
    ``rho_tot`` [1/µm²] (mean over runs), ``run_rho_h``, ``run_rho_v``
    (n_runs, n_bins), ``xi``, ``interface_radii`` (one array per run, NaN for
    frames without an interface) [µm], ``frames_used`` per run.
    """

    def __init__(self, dr: float = 1.0, window: tuple[float, float] | None = None,
                 duration: float = 30.0 * 60.0, shift: bool = True,
                 r_range: tuple[float, float] | None = None, interface_threshold: float = 0.2,
                 xi: float | None = None, surface_tolerance: float | None = 0.25) -> None:
        self.dr = check_positive("dr", dr, "µm")
        self.window = check_window("window", window)
        self.duration = check_positive("duration", duration, "s")
        self.shift = bool(shift)
        if r_range is None:
            r_range = (-15.0, 10.0) if self.shift else (0.0, 30.0)
        lo, hi = (float(v) for v in r_range)
        if not lo < hi:
            raise ConfigError(f"r_range={r_range!r} must be (low, high) with low < high [µm]")
        self.r_range = (lo, hi)
        self.interface_threshold = check_fraction("interface_threshold", interface_threshold)
        self.xi_given = None if xi is None else check_fraction("xi", xi)
        self.surface_tolerance = surface_tolerance

    def compute(self, data) -> "RadialProfiles":
        runs = [r for r in as_runs(data) if r.n_frames]
        if not runs:
            raise ConfigError("RadialProfiles needs at least one run with frames")
        lo, hi = self.r_range
        n_bins = int(math.ceil((hi - lo) / self.dr - 1e-9))
        edges = lo + np.arange(n_bins + 1) * self.dr
        rho_h = np.full((len(runs), n_bins), np.nan)
        rho_v = np.full((len(runs), n_bins), np.nan)
        a_h, a_v, a_all_h = [], [], []
        self._interfaces, self._used = [], []
        areas = np.zeros((len(runs), n_bins))
        for j, run in enumerate(runs):
            window = self.window or run.last_window(self.duration)
            ch = np.zeros(n_bins)
            cv = np.zeros(n_bins)
            area = np.zeros(n_bins)
            radii = []
            used = 0
            for k in run.frames_in(window):
                lay = frame_layers(run, int(k), self.surface_tolerance, 1.0,
                                   self.interface_threshold)
                r_i = lay["interface"]
                radii.append(r_i)
                if self.shift and not math.isfinite(r_i):
                    continue
                origin = r_i if self.shift else 0.0
                rt = lay["r"] - origin
                vert = lay["vertical"]
                ch += np.histogram(rt[~vert], bins=edges)[0]
                cv += np.histogram(rt[vert], bins=edges)[0]
                outer = np.clip(origin + edges[1:], 0.0, None)
                inner = np.clip(origin + edges[:-1], 0.0, None)
                area += annulus_area(run.substrate, inner, outer)
                used += 1
                if math.isfinite(r_i):
                    cells = run.frame(int(k))
                    inside = lay["r"] < r_i
                    fp = stadium_area(cells["length"][lay["keep"]],
                                      cells["director"][lay["keep"]], run.radius)
                    a_h.append(fp[inside & ~vert])
                    a_v.append(fp[inside & vert])
                    a_all_h.append(fp[~vert])
            with np.errstate(invalid="ignore", divide="ignore"):
                rho_h[j] = np.where(area > 0, ch / area, np.nan)
                rho_v[j] = np.where(area > 0, cv / area, np.nan)
            self._interfaces.append(np.asarray(radii, dtype=np.float64))
            self._used.append(used)
            areas[j] = area / max(used, 1)
        if self.xi_given is not None:
            xi = self.xi_given
        else:
            ah = np.concatenate(a_h) if a_h else np.zeros(0)
            av = np.concatenate(a_v) if a_v else np.zeros(0)
            if ah.size == 0 and a_all_h:  # no horizontal cell inside: use all of them
                ah = np.concatenate(a_all_h)
            xi = float(av.mean() / ah.mean()) if ah.size and av.size else math.nan
        self._edges = edges
        self._run_h, self._run_v = rho_h, rho_v
        self._area = areas.mean(axis=0)
        self._xi = xi
        return self._done()

    @result
    def bin_area(self) -> np.ndarray:
        """Mean area of each annulus per frame used [µm²] (small near the colony centre,
        where the densities are noisy)."""
        return self._area

    @result
    def well_sampled(self) -> np.ndarray:
        """Annuli with at least the area of an annulus of mean radius 3 µm (the plot
        draws the others faded and leaves them out of its y range)."""
        return self._area >= 2.0 * np.pi * 3.0 * self.dr

    @result
    def r_edges(self) -> np.ndarray:
        return self._edges

    @result
    def r(self) -> np.ndarray:
        """Annulus centres [µm] (shifted radius r~ if ``shift``)."""
        return 0.5 * (self._edges[1:] + self._edges[:-1])

    @result
    def rho_h(self) -> np.ndarray:
        """Density of horizontal cells [1/µm²], mean over runs."""
        return _nanmean(self._run_h)

    @result
    def rho_v(self) -> np.ndarray:
        """Density of vertical cells [1/µm²], mean over runs."""
        return _nanmean(self._run_v)

    @result
    def rho_tot(self) -> np.ndarray:
        """``rho_h + xi rho_v`` [1/µm²] (NaN if xi is unknown)."""
        return self.rho_h + self._xi * self.rho_v

    @result
    def run_rho_h(self) -> np.ndarray:
        return self._run_h

    @result
    def run_rho_v(self) -> np.ndarray:
        return self._run_v

    @result
    def xi(self) -> float:
        """Ratio of vertical to horizontal footprints used for rho_tot."""
        return self._xi

    @result
    def interface_radii(self) -> list[np.ndarray]:
        return self._interfaces

    @result
    def frames_used(self) -> list[int]:
        return self._used

    def plot(self, ax=None):
        """rho_v (red), rho_h (blue) and rho_tot (black) against r~, as in Fig. 3b."""
        self._require()
        ax = new_axes(ax)
        r = self.r
        good = self.well_sampled
        curves = [(self.rho_v, "-o", RED, r"$\rho_v$"), (self.rho_h, "-o", BLUE, r"$\rho_h$")]
        if math.isfinite(self._xi):
            curves.append((self.rho_tot, "-", "k",
                           rf"$\tilde\rho_{{tot}}$ ($\xi$ = {self._xi:.2f})"))
        top = 0.0
        for y, style, colour, label in curves:
            ax.plot(r, np.where(good, y, np.nan), style, color=colour, ms=2.5, lw=1.2,
                    label=label)
            if (~good).any():
                ax.plot(r, np.where(~good, y, np.nan), style, color=colour, ms=2.5, lw=0.8,
                        alpha=0.3)
            ok = good & np.isfinite(y)
            if ok.any():
                top = max(top, float(np.max(y[ok])))
        if (~good).any() and np.isfinite(self.rho_h[~good]).any():
            ax.plot([], [], "o", color="0.6", alpha=0.4, ms=2.5,
                    label="near the centre (small area)")
        if self.shift:
            ax.axvline(0.0, color="0.5", ls=":", lw=1.0)
            ax.set_xlabel(r"shifted radius $\tilde r = r - r_i$ [µm]")
        else:
            ax.set_xlabel(r"radius $r$ [µm]")
        ax.set_ylabel(r"density $\rho$ [µm$^{-2}$]")
        ax.set_ylim(0.0, 1.2 * top if top > 0 else None)
        ax.legend(fontsize=7, frameon=False)
        return ax
