"""The facilitation time t_f, measured without bins (Supplementary Figs. 8, 9).

The Supplement defines t_f as "the time scale of the decay of P(Δr, Δt)/Δr
after the peak", the peak being an excess of pairs of reorientation events
close in space and time over the null model of rotated copies.  This module
measures that decay on the *near pairs* (``Δr < ℓ_f``, the division length),
in three steps:

1. **Ties.**  Pairs with ``Δt <= tie`` (default 1 µs) are exact ties: two
   sisters whose force peaks are both at their common birth, or a cell whose
   peak is at a neighbour's division instant.  They say nothing about a
   decay time; they are counted (``n_ties``) with the share of sister pairs
   (same parent and birth time) and left out of the fit.
2. **Null model.**  The Δt of near pairs between each biofilm and ``n_null``
   copies in which every event is rotated about the colony centre by its own
   random angle (radius and time kept, angular correlations destroyed: the
   Supplement's "randomizing the angular positions of cells"), ties excluded,
   give the density
   ``b(Δt)`` of chance pairs on ``(0, T]`` (``T = t_max``).  It varies on the
   scale of the colony's growth (tens of minutes) and is estimated from a fine
   histogram (``T/400``) smoothed by a Gaussian of width ``T/40``, reflected at
   0 and T; this smoothing is far wider than any bin of ``P`` and far narrower
   than the null's own variation.  The rigidly rotated copies of
   :class:`.avalanches.EventCorrelation` (the Supplement's null for the
   panels of Supplementary Fig. 8) are not used here: a copy rotated by a small
   angle puts a cluster back onto itself, so their near pairs carry part of the
   clusters' own Δt structure and would absorb part of the excess.
3. **Unbinned fit.**  The data's near-pair delays ``x_k`` in ``(tie, T]`` are
   fitted by maximum likelihood with the mixture

       f(x) = (1 - w) b(x) + w exp(-x/τ) / (τ (1 - exp(-T/τ))),

   ``0 <= w < 1`` the share of excess pairs and τ the decay time: t_f = τ.
   Only the *shape* of b enters, so a mismatch of the null's overall
   normalisation does not bias τ.  The standard error of τ is from the
   observed information (numerical Hessian of ln L in ``(w, ln τ)``).

Status.  ``"measured"`` when the excess is resolved; ``"unresolved"`` (τ
NaN, with the reason) when there are fewer than ``min_pairs`` near pairs
with Δt > 0, when the likelihood ratio of the excess against the null alone,
``2 Δ ln L``, is below ``min_lr`` (default 9: a 3-sigma excess), when τ sits
at the bounds of its range ``[t_min, T/3]``, or when its relative error
exceeds ``max_rel_err``.  There are no bins in the estimate: the bin width of
``P(Δr, Δt)`` does not enter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.optimize import minimize
from scipy.spatial import cKDTree

from ..errors import ConfigError

__all__ = ["FacilitationFit", "near_pair_delays", "null_pair_delays", "fit_facilitation",
           "measure_facilitation", "TIE_TOLERANCE"]

#: Pairs closer in time than this [s] are exact ties (the engine logs t_r exactly).
TIE_TOLERANCE = 1.0e-6


@dataclass
class FacilitationFit:
    """Result of :func:`fit_facilitation` (times in s).

    ``tau`` the decay time t_f (NaN unless ``status == "measured"``),
    ``tau_se`` its standard error, ``tau_fit`` the maximum-likelihood value
    whatever the status; ``weight`` the share ``w`` of excess pairs among the
    near pairs with Δt > 0 and ``n_excess = w n_near``; ``lr`` = ``2 Δ ln L``
    of the excess against the null alone; ``n_near`` near pairs with
    ``tie < Δt <= t_max``; ``n_null`` null near pairs (weighted count per
    copy); ``n_ties``, ``n_tie_sisters``; ``reason`` why it is unresolved.
    """

    status: str
    tau: float = math.nan
    tau_se: float = math.nan
    tau_fit: float = math.nan
    weight: float = math.nan
    n_excess: float = math.nan
    lr: float = math.nan
    n_near: int = 0
    n_null: float = 0.0
    n_ties: int = 0
    n_tie_sisters: int = 0
    reason: str | None = None
    t_max: float = math.nan
    extra: dict = field(default_factory=dict)

    @property
    def sister_share(self) -> float:
        """Share of the exact ties that are sister pairs (NaN without ties)."""
        return self.n_tie_sisters / self.n_ties if self.n_ties else math.nan

    def as_dict(self) -> dict:
        return {"status": self.status, "tau_s": self.tau, "tau_se_s": self.tau_se,
                "tau_fit_s": self.tau_fit, "excess_share": self.weight,
                "n_excess_pairs": self.n_excess, "likelihood_ratio": self.lr,
                "n_near_pairs": self.n_near, "n_null_pairs_per_copy": self.n_null,
                "n_ties": self.n_ties, "n_tie_sisters": self.n_tie_sisters,
                "tie_sister_share": self.sister_share, "reason": self.reason}


def near_pair_delays(times, positions, distance: float, t_max: float,
                     tie: float = TIE_TOLERANCE, parents=None, births=None,
                     exclude_sisters: bool = False) -> tuple[np.ndarray, int, int]:
    """Delays Δt of the pairs with ``Δr < distance`` and ``tie < Δt <= t_max`` [s],
    the number of exact ties (``Δt <= tie``) among the near pairs, and how many of
    those are sisters (equal known ``parents`` >= 0 and equal ``births``).
    ``exclude_sisters`` leaves sister pairs out of the delays."""
    t = np.asarray(times, dtype=np.float64)
    if t.size < 2:
        return np.zeros(0), 0, 0
    pairs = cKDTree(np.asarray(positions, float)[:, :2]).query_pairs(
        distance * (1.0 - 1e-12), output_type="ndarray")
    if not pairs.size:
        return np.zeros(0), 0, 0
    dt = np.abs(t[pairs[:, 0]] - t[pairs[:, 1]])
    ties = dt <= tie
    sisters = np.zeros(dt.size, dtype=bool)
    if parents is not None:
        par = np.asarray(parents, dtype=np.int64)
        b = np.asarray(births, dtype=np.float64) if births is not None else np.zeros(t.size)
        i, j = pairs[:, 0], pairs[:, 1]
        sisters = (par[i] >= 0) & (par[i] == par[j]) & (b[i] == b[j])
    n_sis = int(np.sum(ties & sisters))
    keep = ~ties & (dt <= t_max)
    if exclude_sisters:
        keep &= ~sisters
    return dt[keep], int(ties.sum()), n_sis


def null_pair_delays(times, positions, centres, distance: float, t_max: float,
                     n_null: int, rng, tie: float = TIE_TOLERANCE) -> np.ndarray:
    """Delays of the near pairs (i, j') between the events and ``n_null`` copies in which
    each event is rotated about the colony centre by its own uniform random angle
    (``i != j``, ties and ``Δt > t_max`` left out)."""
    from .avalanches import rotate_about

    t = np.asarray(times, dtype=np.float64)
    pos = np.asarray(positions, dtype=np.float64)[:, :2]
    if t.size < 2:
        return np.zeros(0)
    tree = cKDTree(pos)
    out = []
    for _ in range(n_null):
        angle = rng.uniform(0.0, 2.0 * np.pi, t.size)
        rot = rotate_about(pos, centres, angle)
        sdm = tree.sparse_distance_matrix(cKDTree(rot), distance * (1.0 - 1e-12),
                                          output_type="ndarray")
        sdm = sdm[sdm["i"] != sdm["j"]]
        dt = np.abs(t[sdm["i"]] - t[sdm["j"]])
        out.append(dt[(dt > tie) & (dt <= t_max)])
    return np.concatenate(out) if out else np.zeros(0)


def _null_density(null_dt: np.ndarray, t_max: float):
    """Smoothed density of the null delays on (0, t_max] as a callable (see module doc)."""
    n_bins = 400
    edges = np.linspace(0.0, t_max, n_bins + 1)
    h = np.histogram(null_dt, bins=edges)[0].astype(float)
    if h.sum() == 0:
        h[:] = 1.0  # no null pairs at all: a flat null
    sigma = n_bins / 40.0
    h = gaussian_filter1d(h, sigma, mode="reflect")
    h = np.maximum(h, 1e-12 * h.max())
    dens = h / (h.sum() * (edges[1] - edges[0]))
    centres = 0.5 * (edges[1:] + edges[:-1])
    return lambda x: np.interp(x, centres, dens)


def fit_facilitation(data_dt, null_dt, t_max: float, t_min: float = 1.0,
                     min_pairs: int = 10, min_lr: float = 9.0, max_rel_err: float = 0.5,
                     n_ties: int = 0, n_tie_sisters: int = 0, n_copies: int = 1
                     ) -> FacilitationFit:
    """Maximum-likelihood decay time of the excess of near-pair delays over the null.

    ``data_dt`` [s] delays of the data's near pairs in ``(tie, t_max]``, ``null_dt``
    those of the null copies (``n_copies`` of them, for the reported count).  See
    the module docstring for the model and the status rules.
    """
    x = np.asarray(data_dt, dtype=np.float64)
    x = x[(x > 0) & (x <= t_max)]
    null_dt = np.asarray(null_dt, dtype=np.float64)
    base = dict(n_near=int(x.size), n_null=float(null_dt.size) / max(n_copies, 1),
                n_ties=int(n_ties), n_tie_sisters=int(n_tie_sisters), t_max=float(t_max))
    if x.size < min_pairs:
        return FacilitationFit("unresolved", reason=f"only {x.size} near pairs with Δt > 0 "
                               f"(fewer than {min_pairs})", **base)
    b = _null_density(null_dt, t_max)(x)
    tau_hi = t_max / 3.0

    def nll(params):
        w = 1.0 / (1.0 + math.exp(-params[0]))
        tau = math.exp(params[1])
        e = np.exp(-x / tau) / (tau * -math.expm1(-t_max / tau))
        return -float(np.sum(np.log((1.0 - w) * b + w * e)))

    nll0 = -float(np.sum(np.log(b)))
    best = None
    for tau0 in np.geomspace(max(t_min, 1e-3), tau_hi, 12):
        for w0 in (0.05, 0.3):
            res = minimize(nll, [math.log(w0 / (1 - w0)), math.log(tau0)], method="L-BFGS-B",
                           bounds=[(-12.0, 12.0), (math.log(t_min), math.log(tau_hi))])
            if best is None or res.fun < best.fun:
                best = res
    u, v = best.x
    w, tau = 1.0 / (1.0 + math.exp(-u)), math.exp(v)
    lr = 2.0 * (nll0 - best.fun)
    # Observed information in (w, ln tau) by central differences.
    def nll_wt(wv, lt):
        wv = min(max(wv, 1e-9), 1 - 1e-9)
        return nll([math.log(wv / (1 - wv)), lt])
    hw, ht = max(1e-4, 1e-3 * w), 1e-3
    f0 = nll_wt(w, v)
    fww = (nll_wt(w + hw, v) - 2 * f0 + nll_wt(w - hw, v)) / hw**2
    ftt = (nll_wt(w, v + ht) - 2 * f0 + nll_wt(w, v - ht)) / ht**2
    fwt = (nll_wt(w + hw, v + ht) - nll_wt(w + hw, v - ht) - nll_wt(w - hw, v + ht)
           + nll_wt(w - hw, v - ht)) / (4 * hw * ht)
    det = fww * ftt - fwt**2
    se_lt = math.sqrt(fww / det) if det > 0 and fww > 0 else math.nan
    tau_se = tau * se_lt if math.isfinite(se_lt) else math.nan
    out = FacilitationFit("measured", tau=tau, tau_se=tau_se, tau_fit=tau, weight=w,
                          n_excess=w * x.size, lr=lr, **base)
    reason = None
    if not lr >= min_lr:
        reason = (f"the excess of near pairs over the null model is not resolved "
                  f"(2 Δln L = {lr:.1f} < {min_lr:g})")
    elif tau <= t_min * 1.05:
        reason = f"the excess decays faster than the lower bound t_min = {t_min:g} s"
    elif tau >= tau_hi / 1.05:
        reason = f"the excess decays no faster than t_max/3 = {tau_hi:g} s"
    elif not (math.isfinite(tau_se) and tau_se <= max_rel_err * tau):
        reason = (f"t_f = {tau:.3g} s is uncertain by more than {max_rel_err:.0%} "
                  f"(± {tau_se:.3g} s)")
    if reason is not None:
        out.status, out.tau, out.reason = "unresolved", math.nan, reason
    return out


def measure_facilitation(event_sets, distance: float | None = None, t_max: float = 3600.0,
                         n_null: int = 10, seed: int | None = 0, tie: float = TIE_TOLERANCE,
                         exclude_sisters: bool = False, **fit_options) -> FacilitationFit:
    """t_f of the pooled near pairs of several biofilms (:class:`.reorientation.EventSet`).

    ``distance`` [µm]: default each set's division length.  ``exclude_sisters``: leave
    the pairs of sisters (same parent and birth) out of the data's delays (a sister
    pair is near by construction; the null keeps them at its own chance rate).
    ``fit_options`` go to :func:`fit_facilitation`.
    """
    rng = np.random.default_rng(seed)
    data, null = [], []
    n_ties = n_sis = 0
    for es in event_sets:
        lf = es.division_length if distance is None else float(distance)
        if not math.isfinite(lf) or lf <= 0:
            raise ConfigError(f"{es.name}: the near-pair distance (division length) is unknown;"
                              " pass distance=... [µm]")
        d, nt, ns = near_pair_delays(es.times, es.positions, lf, t_max, tie,
                                     es.extra.get("parent"), es.birth_times, exclude_sisters)
        data.append(d)
        n_ties += nt
        n_sis += ns
        null.append(null_pair_delays(es.times, es.positions, es.centres, lf, t_max, n_null,
                                     rng, tie))
    cat = (lambda a: np.concatenate(a) if a else np.zeros(0))
    return fit_facilitation(cat(data), cat(null), t_max, n_ties=n_ties, n_tie_sisters=n_sis,
                            n_copies=n_null, **fit_options)
