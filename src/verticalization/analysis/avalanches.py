"""Correlations among reorientation events and cell avalanches (Fig. 2d, Supplementary Figs. 8, 9).

Pair distribution (Supplementary Fig. 8).  For every pair of events i < j of
one biofilm, ``Δr = |r_i - r_j|`` (in-plane positions at the events) and
``Δt = |t_i - t_j|``; ``P(Δr, Δt)`` is their joint histogram normalised by the
number of pairs and the bin area (a density in 1/(µm min)), and the paper
shows ``P(Δr, Δt) / Δr`` (bin centres).  Several biofilms pool their pairs.

Null model: "the spatiotemporal separations between verticalization events
from a given biofilm to those in ten copies of the same biofilm that have been
randomly rotated around its center": pairs (i, j') with i ≠ j, j' the event
j of a copy rotated by a uniform random angle about the colony centre (the
centre at each event's time), normalised by their number N (N - 1) per copy.

Facilitation time t_f: "the time scale of the decay of P(Δr, Δt)/Δr after the
peak".  Measured by :mod:`.facilitation` without bins: exact ties (Δt = 0,
sisters reorienting at their common birth) counted apart, an unbinned
maximum-likelihood fit of an exponential excess over the null model to the
near pairs (Δr < ℓ_f) with Δt > 0, a status ("measured" or "unresolved",
with the reason) and a standard error.  The near-pair profiles below (binned,
data and null) are for the picture only.

Avalanches: events are proximal when ``Δr < ℓ_f`` (the division length, i.e.
the cylinder length at division ``2 l0 + 2R``) and ``Δt < t_f``; the connected
components of that graph are the avalanches.  The null model's avalanches
come from ``n_null`` copies of each biofilm in which every event is rotated
about the centre by its own random angle ("randomizing the angular positions
of cells within the biofilm"), which keeps each event's radius and time and
destroys the angular correlations.  ``exponential_scale`` is the decay scale
s of ``P(N) ∝ exp(-N/s)`` from a count-weighted least-squares fit of ln P(N)
(the straight lines of Supplementary Fig. 9).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..errors import ConfigError
from .base import Analysis, check_positive, linear_fit, new_axes, result
from .facilitation import TIE_TOLERANCE, FacilitationFit, measure_facilitation
from .orientation import RED
from .reorientation import EventSet, ReorientationEvents

__all__ = ["EventCorrelation", "Avalanches", "avalanche_labels", "rotate_about",
           "as_event_sets"]


def as_event_sets(data) -> list[EventSet]:
    """Event sets from a computed :class:`ReorientationEvents`, EventSet(s) or runs."""
    if isinstance(data, ReorientationEvents):
        return data.event_sets
    if isinstance(data, EventSet):
        return [data]
    if isinstance(data, (list, tuple)) and data and all(isinstance(d, EventSet) for d in data):
        return list(data)
    return ReorientationEvents().compute(data).event_sets


def rotate_about(positions, centres, angles) -> np.ndarray:
    """Rotate in-plane ``positions`` (n, 2) about ``centres`` (n, 2) by ``angles`` (n,) [rad]."""
    d = np.asarray(positions, float) - centres
    c, s = np.cos(angles), np.sin(angles)
    return centres + np.stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]], axis=1)


def avalanche_labels(times, positions, distance: float, time_window: float) -> np.ndarray:
    """Avalanche label of each event: connected components of the graph with edges
    ``|r_i - r_j| < distance`` and ``|t_i - t_j| < time_window``."""
    t = np.asarray(times, dtype=np.float64)
    n = t.size
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    tree = cKDTree(np.asarray(positions, float)[:, :2])
    pairs = tree.query_pairs(distance * (1.0 - 1e-12), output_type="ndarray")
    if pairs.size:
        pairs = pairs[np.abs(t[pairs[:, 0]] - t[pairs[:, 1]]) < time_window]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)) \
        if len(pairs) else coo_matrix((n, n))
    return connected_components(graph, directed=False)[1].astype(np.int64)


def _sizes(labels: np.ndarray) -> np.ndarray:
    return np.bincount(labels) if labels.size else np.zeros(0, dtype=np.int64)


def _rng(seed):
    return np.random.default_rng(seed)


class EventCorrelation(Analysis):
    """Joint distribution P(Δr, Δt)/Δr of pairs of events, the null model and t_f.

    Parameters
    ----------
    dr_bin : width of the Δr bins [µm].
    dt_bin : width of the Δt bins [s].
    r_max, t_max : extent of the histogram [µm], [s].
    n_null : number of randomly rotated copies in the null model.
    seed : seed of the rotations.
    near_distance : Δr below which pairs enter the near-pair profile [µm];
        default the runs' division length ℓ_f.
    tie : pairs closer in time than this are exact ties [s].
    fit : keyword arguments of :func:`.facilitation.fit_facilitation`
        (``min_lr``, ``max_rel_err``, ``t_min``, ``min_pairs``).

    Results: ``r_edges`` [µm], ``t_edges`` [s], ``density`` and
    ``null_density`` (n_r, n_t; P/Δr in 1/(µm² min)), ``profile_times`` [s],
    ``near_profile``, ``near_profile_null``, ``excess`` [1/min] (Δt = 0 ties
    included, for the picture), ``facilitation`` (the
    :class:`.facilitation.FacilitationFit`), ``facilitation_time`` [s] (NaN
    unless measured), ``facilitation_time_se`` [s], ``facilitation_status``,
    ``n_pairs``, ``near_distance_used`` [µm].  The bins do not enter t_f.
    """

    def __init__(self, dr_bin: float = 0.5, dt_bin: float = 60.0, r_max: float = 20.0,
                 t_max: float = 60.0 * 60.0, n_null: int = 10, seed: int = 0,
                 near_distance: float | None = None, tie: float = TIE_TOLERANCE,
                 fit: dict | None = None) -> None:
        self.dr_bin = check_positive("dr_bin", dr_bin, "µm")
        self.dt_bin = check_positive("dt_bin", dt_bin, "s")
        self.r_max = check_positive("r_max", r_max, "µm")
        self.t_max = check_positive("t_max", t_max, "s")
        if isinstance(n_null, bool) or not isinstance(n_null, int) or n_null < 1:
            raise ConfigError(f"n_null={n_null!r} must be an integer >= 1")
        self.n_null = n_null
        self.seed = seed
        self.near_distance = check_positive("near_distance", near_distance, "µm",
                                            allow_none=True)
        self.tie = float(tie)
        self.fit_options = dict(fit or {})

    def compute(self, data) -> "EventCorrelation":
        sets = as_event_sets(data)
        r_edges = np.arange(0.0, self.r_max + 0.5 * self.dr_bin, self.dr_bin)
        t_edges = np.arange(0.0, self.t_max + 0.5 * self.dt_bin, self.dt_bin)
        h = np.zeros((r_edges.size - 1, t_edges.size - 1))
        h0 = np.zeros_like(h)
        total = total0 = 0.0
        rng = _rng(self.seed)
        for es in sets:
            n = len(es)
            if n < 2:
                continue
            tree = cKDTree(es.positions)
            pairs = tree.query_pairs(self.r_max, output_type="ndarray")
            if pairs.size:
                dr = np.hypot(*(es.positions[pairs[:, 0]] - es.positions[pairs[:, 1]]).T)
                dt = np.abs(es.times[pairs[:, 0]] - es.times[pairs[:, 1]])
                h += np.histogram2d(dr, dt, bins=(r_edges, t_edges))[0]
            total += n * (n - 1) / 2.0
            for _ in range(self.n_null):
                angle = np.full(n, rng.uniform(0.0, 2.0 * np.pi))
                rotated = rotate_about(es.positions, es.centres, angle)
                sdm = tree.sparse_distance_matrix(cKDTree(rotated), self.r_max,
                                                  output_type="ndarray")
                sdm = sdm[sdm["i"] != sdm["j"]]
                if sdm.size:
                    dt = np.abs(es.times[sdm["i"]] - es.times[sdm["j"]])
                    h0 += np.histogram2d(sdm["v"], dt, bins=(r_edges, t_edges))[0]
                total0 += float(n * (n - 1))
        area = self.dr_bin * self.dt_bin / 60.0
        rc = 0.5 * (r_edges[1:] + r_edges[:-1])
        dens = h / (max(total, 1.0) * area) / rc[:, None]
        dens0 = h0 / (max(total0, 1.0) * area) / rc[:, None]
        lf = self.near_distance
        if lf is None:
            lfs = [es.division_length for es in sets if math.isfinite(es.division_length)]
            lf = float(np.mean(lfs)) if lfs else math.nan
        near = rc < lf if math.isfinite(lf) else np.zeros(rc.size, dtype=bool)
        g = (dens[near] * rc[near, None]).sum(axis=0) * self.dr_bin
        g0 = (dens0[near] * rc[near, None]).sum(axis=0) * self.dr_bin
        self._r_edges, self._t_edges = r_edges, t_edges
        self._dens, self._dens0 = dens, dens0
        self._g, self._g0 = g, g0
        self._lf = lf
        self._n_pairs = int(total)
        if math.isfinite(lf) and any(len(es) >= 2 for es in sets):
            self._fit = measure_facilitation(sets, lf if self.near_distance is not None
                                             else None, self.t_max, self.n_null,
                                             None if self.seed is None else self.seed + 7,
                                             self.tie, **self.fit_options)
        else:
            self._fit = FacilitationFit("unresolved", reason="no pairs of events with a known "
                                        "near-pair distance", t_max=self.t_max)
        self._tf = self._fit.tau
        return self._done()

    @result
    def r_edges(self) -> np.ndarray:
        return self._r_edges

    @result
    def t_edges(self) -> np.ndarray:
        return self._t_edges

    @result
    def density(self) -> np.ndarray:
        """``P(Δr, Δt)/Δr`` of the data [1/(µm² min)], (n_r, n_t)."""
        return self._dens

    @result
    def null_density(self) -> np.ndarray:
        return self._dens0

    @result
    def profile_times(self) -> np.ndarray:
        return 0.5 * (self._t_edges[1:] + self._t_edges[:-1])

    @result
    def near_profile(self) -> np.ndarray:
        """Probability density of Δt for pairs with Δr < ℓ_f, per all pairs [1/min]."""
        return self._g

    @result
    def near_profile_null(self) -> np.ndarray:
        return self._g0

    @result
    def excess(self) -> np.ndarray:
        return self._g - self._g0

    @result
    def facilitation_time(self) -> float:
        """t_f [s]; NaN unless ``facilitation_status == "measured"``."""
        return self._tf

    @result
    def facilitation_time_se(self) -> float:
        """Standard error of t_f [s]."""
        return self._fit.tau_se if self._fit.status == "measured" else math.nan

    @result
    def facilitation_status(self) -> str:
        """'measured' or 'unresolved' (``facilitation.reason`` says why)."""
        return self._fit.status

    @result
    def facilitation(self) -> FacilitationFit:
        """The unbinned fit (:class:`.facilitation.FacilitationFit`)."""
        return self._fit

    @result
    def near_distance_used(self) -> float:
        return self._lf

    @result
    def n_pairs(self) -> int:
        return self._n_pairs

    def plot(self, ax=None, which: str = "data", vmax: float | None = None, colorbar=True):
        """``P(Δr, Δt)/Δr`` (``which='data'`` or ``'null'``) over Δr [µm] and Δt [min]."""
        self._require()
        if which not in ("data", "null"):
            raise ConfigError(f"which={which!r}: allowed 'data', 'null'")
        ax = new_axes(ax)
        d = self._dens if which == "data" else self._dens0
        from matplotlib.colors import PowerNorm

        vmax = vmax or (float(np.nanmax(self._dens)) if self._dens.size else 1.0)
        mesh = ax.pcolormesh(self._r_edges, self._t_edges / 60.0, d.T, cmap="inferno",
                             norm=PowerNorm(0.5, vmin=0.0, vmax=vmax), shading="flat",
                             rasterized=True)
        if math.isfinite(self._lf):
            ax.axvline(self._lf, color="white", ls=":", lw=1.0)
        if math.isfinite(self._tf):
            ax.axhline(self._tf / 60.0, color="white", ls="--", lw=1.0)
        ax.set_xlabel(r"$\Delta r_{ij}$ [µm]")
        ax.set_ylabel(r"$\Delta t_{r,ij}$ [min]")
        ax.set_title("events" if which == "data" else "null model (rotated copies)", fontsize=9)
        if colorbar:
            ax.figure.colorbar(mesh, ax=ax, label=r"$P(\Delta r,\Delta t)/\Delta r$ "
                                                  r"[µm$^{-2}$ min$^{-1}$]")
        return ax

    def plot_profile(self, ax=None):
        """Near-pair Δt profiles of data and null model, and t_f."""
        self._require()
        ax = new_axes(ax)
        t = self.profile_times / 60.0
        ax.plot(t, self._g, "o-", color=RED, ms=3, label="events")
        ax.plot(t, self._g0, "o-", color="k", ms=3, label="null model")
        if math.isfinite(self._tf):
            ax.axvline(self._tf / 60.0, color="0.4", ls="--",
                       label=rf"$t_f$ = {self._tf / 60.0:.2f} min (unbinned fit)")
        else:
            ax.plot([], [], " ", label=r"$t_f$ unresolved")
        ax.set_xlabel(r"$\Delta t_{r,ij}$ [min]")
        ax.set_ylabel(rf"$P(\Delta t,\ \Delta r < {self._lf:.1f}$ µm$)$ [min$^{{-1}}$]")
        ax.set_yscale("log")
        ax.legend(fontsize=7, frameon=False)
        return ax


class Avalanches(Analysis):
    """Cell avalanches: connected groups of proximal events (Fig. 2d, Supplementary Fig. 9).

    Parameters
    ----------
    distance : proximity in space ℓ_f [µm]; default each run's division length.
    facilitation_time : proximity in time t_f [s]; default measured by
        :class:`EventCorrelation` (configured by ``correlation``) on the same events.
    n_null : copies in the null model; ``seed`` its random angles.
    correlation : keyword arguments of the :class:`EventCorrelation` used for t_f.

    Results: ``sizes`` (pooled over runs) and ``null_sizes``; ``labels`` (one
    array per run), ``mean_size``, ``null_mean_size``, ``size_values`` and
    ``size_distribution`` (P(N)), ``null_size_distribution``,
    ``exponential_scale``, ``null_exponential_scale`` [cells],
    ``facilitation_time`` [s], ``distances`` [µm] per run, ``correlation``
    (the :class:`EventCorrelation`, or None when t_f was given).
    """

    def __init__(self, distance: float | None = None, facilitation_time: float | None = None,
                 n_null: int = 10, seed: int = 0, correlation: dict | None = None) -> None:
        self.distance = check_positive("distance", distance, "µm", allow_none=True)
        self.facilitation_time = check_positive("facilitation_time", facilitation_time, "s",
                                                allow_none=True)
        if isinstance(n_null, bool) or not isinstance(n_null, int) or n_null < 1:
            raise ConfigError(f"n_null={n_null!r} must be an integer >= 1")
        self.n_null = n_null
        self.seed = seed
        self.correlation_options = dict(correlation or {})

    def compute(self, data) -> "Avalanches":
        sets = as_event_sets(data)
        corr = None
        tf = self.facilitation_time
        if tf is None:
            corr = EventCorrelation(**{"seed": self.seed, **self.correlation_options})
            corr.compute(sets)
            tf = corr.facilitation_time
        rng = _rng(None if self.seed is None else self.seed + 1)
        labels, sizes, null_sizes, dists = [], [], [], []
        for es in sets:
            lf = self.distance if self.distance is not None else es.division_length
            if not math.isfinite(lf):
                raise ConfigError(f"{es.name}: the avalanche distance (division length) is "
                                  "unknown; pass distance=... [µm]")
            dists.append(lf)
            if not math.isfinite(tf):
                lab = np.arange(len(es))
            else:
                lab = avalanche_labels(es.times, es.positions, lf, tf)
            labels.append(lab)
            sizes.append(_sizes(lab))
            for _ in range(self.n_null):
                angles = rng.uniform(0.0, 2.0 * np.pi, len(es))
                pos = rotate_about(es.positions, es.centres, angles)
                lab0 = avalanche_labels(es.times, pos, lf, tf) if math.isfinite(tf) \
                    else np.arange(len(es))
                null_sizes.append(_sizes(lab0))
        self._labels = labels
        self._sizes = np.concatenate(sizes) if sizes else np.zeros(0, np.int64)
        self._null = np.concatenate(null_sizes) if null_sizes else np.zeros(0, np.int64)
        self._tf, self._dists, self._corr = tf, dists, corr
        return self._done()

    @staticmethod
    def _distribution(sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if sizes.size == 0:
            return np.zeros(0, np.int64), np.zeros(0)
        counts = np.bincount(sizes)[1:]
        return np.arange(1, counts.size + 1), counts / counts.sum()

    @staticmethod
    def _scale(sizes: np.ndarray) -> float:
        if sizes.size == 0:
            return math.nan
        counts = np.bincount(sizes)[1:].astype(float)
        n = np.arange(1, counts.size + 1)
        ok = counts > 0
        slope = linear_fit(n[ok], np.log(counts[ok] / counts.sum()), counts[ok])[0]
        return float(-1.0 / slope) if math.isfinite(slope) and slope < 0 else math.nan

    @result
    def labels(self) -> list[np.ndarray]:
        return self._labels

    @result
    def sizes(self) -> np.ndarray:
        return self._sizes

    @result
    def null_sizes(self) -> np.ndarray:
        return self._null

    @result
    def mean_size(self) -> float:
        """⟨N⟩, the mean number of events per avalanche."""
        return float(self._sizes.mean()) if self._sizes.size else math.nan

    @result
    def null_mean_size(self) -> float:
        return float(self._null.mean()) if self._null.size else math.nan

    @result
    def size_values(self) -> np.ndarray:
        return self._distribution(self._sizes)[0]

    @result
    def size_distribution(self) -> np.ndarray:
        """P(N) for N = 1, 2, ... (``size_values``)."""
        return self._distribution(self._sizes)[1]

    @result
    def null_size_distribution(self) -> tuple[np.ndarray, np.ndarray]:
        """(N, P(N)) of the null model."""
        return self._distribution(self._null)

    @result
    def exponential_scale(self) -> float:
        """s of P(N) ∝ exp(-N/s) [cells] (NaN when P(N) does not decay)."""
        return self._scale(self._sizes)

    @result
    def null_exponential_scale(self) -> float:
        return self._scale(self._null)

    @result
    def facilitation_time_used(self) -> float:
        """t_f [s] used for proximity in time."""
        return self._tf

    @result
    def distances(self) -> list[float]:
        return self._dists

    @result
    def correlation(self) -> EventCorrelation | None:
        return self._corr

    def plot(self, ax=None):
        """P(N) on a log scale: data red, null model black, exponential references grey."""
        self._require()
        ax = new_axes(ax)
        n, p = self._distribution(self._sizes)
        n0, p0 = self._distribution(self._null)
        ax.semilogy(n0, p0, "o", color="k", ms=4, mfc="none", label="null model")
        ax.semilogy(n, p, "o", color=RED, ms=5, label="events")
        for s, style in ((self.exponential_scale, "--"), (self.null_exponential_scale, ":")):
            if math.isfinite(s) and n.size:
                x = np.arange(1, max(n.max(), n0.max() if n0.size else 1) + 1)
                ax.semilogy(x, (1 - math.exp(-1 / s)) * np.exp(-(x - 1) / s), style,
                            color="0.55", lw=1.0, label=f"exp(-N/{s:.2f})")
        ax.set_xlabel("avalanche size $N$ [cells]")
        ax.set_ylabel("$P(N)$")
        ax.set_title(rf"$\langle N\rangle$ = {self.mean_size:.2f} (null "
                     f"{self.null_mean_size:.2f})", fontsize=9)
        ax.legend(fontsize=7, frameon=False)
        return ax

    def plot_events(self, events, ax=None, run: int = 0):
        """Events of one run as x position [µm] against time [h], coloured by avalanche
        (singletons grey), as in the inset of Fig. 2d."""
        self._require()
        es = as_event_sets(events)[run]
        lab = self._labels[run]
        ax = new_axes(ax)
        sizes = np.bincount(lab) if lab.size else np.zeros(0)
        single = sizes[lab] == 1 if lab.size else np.zeros(0, bool)
        x = es.positions[:, 0] - es.centres[:, 0]
        ax.scatter(x[single], es.times[single] / 3600.0, s=6, color="0.75", lw=0)
        groups = np.flatnonzero(sizes > 1)
        from matplotlib import colormaps

        cmap = colormaps["tab20"]
        for g, lbl in enumerate(groups):
            sel = lab == lbl
            ax.scatter(x[sel], es.times[sel] / 3600.0, s=10, color=cmap(g % 20), lw=0)
        ax.set_xlabel(r"$x$ [µm]")
        ax.set_ylabel("time $t_r$ [h]")
        return ax
