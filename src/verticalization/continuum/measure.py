"""Measurements on a continuum solution: front speed, periphery, interior, phase.

Analyses are objects in the style of freud: configure in the constructor,
``compute(solution)`` returns ``self``, results are properties that raise
:class:`~verticalization.analysis.base.NotComputedError` if read before
``compute`` (the same base class and error as every analysis of
:mod:`verticalization.analysis`), and ``plot(ax=None)`` returns the axes.

* :class:`FrontSpeed`: expansion speed c* from a linear fit of the edge
  position after the transient (main text: "the biofilm front spreads
  linearly in time"), with an uncertainty.
* :class:`FrontProfile`: on one stored profile, the interface between the
  mixed interior and the horizontal periphery, the periphery width, the
  interior densities, whether the interior is isobaric (Supplementary Fig.
  11), the decay rate of rho_h into the interior (Supplementary eq. dec) and
  the measured fraction of time interior cells spend verticalizing (kappa).
* :func:`classify_regime`: the phase of Supplementary Fig. 11a read off a run.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.base import Analysis, NotComputedError
from ..errors import ConfigError
from .solver import ContinuumSolution

__all__ = ["FrontSpeed", "FrontProfile", "speed_history", "classify_regime"]


class _Analysis(Analysis):
    """The package's analysis base class, with the results kept in one dict."""

    _results: dict | None = None

    @property
    def _computed(self) -> bool:  # type: ignore[override]
        return self._results is not None

    def _get(self, name: str):
        if self._results is None:
            raise NotComputedError(
                f"{type(self).__name__}.{name} is not available before compute(): call "
                f"{type(self).__name__}(...).compute(solution) first")
        return self._results[name]


def _line_fit(t: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares ``y = a + b t``; returns ``(b, a, standard error of b)``."""
    tm = t.mean()
    dt = t - tm
    sxx = float(dt @ dt)
    b = float(dt @ (y - y.mean())) / sxx
    a = float(y.mean() - b * tm)
    res = y - (a + b * t)
    dof = max(t.size - 2, 1)
    se = math.sqrt(float(res @ res) / dof / sxx)
    return b, a, se


class FrontSpeed(_Analysis):
    """Expansion speed c* [L/T] from a linear fit of the edge position.

    Parameters
    ----------
    t_min:
        start of the fit window [T]; default ``(1 - fraction) t_end``.
    fraction:
        fraction of the run, at its end, used when ``t_min`` is not given.

    The uncertainty combines the standard error of the slope with half the
    difference between the slopes fitted to the two halves of the window,
    ``sqrt(se^2 + ((c2 - c1)/2)^2)``: the second term is what a residual
    acceleration (the transient, or curvature in radial geometry) contributes.
    """

    def __init__(self, t_min: float | None = None, fraction: float = 0.5):
        if not 0.0 < fraction <= 1.0:
            raise ConfigError(f"fraction={fraction!r} is out of range: allowed 0 < fraction <= 1")
        self.t_min = t_min
        self.fraction = fraction

    def compute(self, solution: ContinuumSolution) -> "FrontSpeed":
        t, x = solution.times, solution.front
        t_min = (1.0 - self.fraction) * t[-1] if self.t_min is None else self.t_min
        m = t >= t_min
        if m.sum() < 6:
            raise ConfigError(
                f"t_min={t_min!r} leaves {int(m.sum())} samples: allowed t_min with at "
                "least 6 steps before t_end")
        tw, xw = t[m], x[m]
        c, a, se = _line_fit(tw, xw)
        half = tw.size // 2
        c1 = _line_fit(tw[:half], xw[:half])[0]
        c2 = _line_fit(tw[half:], xw[half:])[0]
        self._results = dict(speed=c, intercept=a, stderr=se, drift=c2 - c1,
                             uncertainty=math.sqrt(se * se + 0.25 * (c2 - c1) ** 2),
                             window=(float(tw[0]), float(tw[-1])), times=t, front=x)
        return self

    speed = property(lambda self: self._get("speed"), doc="c* [L/T]")
    uncertainty = property(lambda self: self._get("uncertainty"), doc="uncertainty of c* [L/T]")
    intercept = property(lambda self: self._get("intercept"), doc="fitted position at t = 0 [L]")
    drift = property(lambda self: self._get("drift"),
                     doc="slope of the second half of the window minus the first [L/T]")
    window = property(lambda self: self._get("window"), doc="(t_start, t_end) of the fit [T]")

    def plot(self, ax=None, theory_speed: float | None = None):
        """Edge position versus time with the fit (and a line of slope ``theory_speed``)."""
        import matplotlib.pyplot as plt

        ax = ax if ax is not None else plt.figure().add_subplot()
        t, x = self._get("times"), self._get("front")
        ax.plot(t, x, color="k", lw=1.5, label="edge position")
        t0, t1 = self.window
        tt = np.array([t0, t1])
        ax.plot(tt, self.intercept + self.speed * tt, color="tab:orange", lw=2.5, alpha=0.8,
                label=f"fit: c* = {self.speed:.4g} ± {self.uncertainty:.1g}")
        if theory_speed is not None:
            ax.plot(tt, self.intercept + self.speed * t1 + theory_speed * (tt - t1), "--",
                    color="tab:green", lw=1.2, label=f"travelling wave: {theory_speed:.4g}")
        ax.set_xlabel("time t")
        ax.set_ylabel("edge position")
        ax.legend(frameon=False, fontsize="small")
        return ax


def speed_history(solution: ContinuumSolution, window: float) -> tuple[np.ndarray, ...]:
    """Local speed from linear fits over consecutive windows of length ``window`` [T].

    Returns ``(t_mid, front_mid, speed)``, one entry per window.
    """
    t, x = solution.times, solution.front
    edges = np.arange(t[0], t[-1] + 1e-12, window)
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (t >= lo) & (t <= hi)
        if m.sum() >= 3:
            c = _line_fit(t[m], x[m])[0]
            out.append((0.5 * (lo + hi), float(np.interp(0.5 * (lo + hi), t, x)), c))
    arr = np.array(out).reshape(-1, 3)
    return arr[:, 0], arr[:, 1], arr[:, 2]


class FrontProfile(_Analysis):
    """Interface, periphery and interior of one stored profile.

    Parameters
    ----------
    threshold:
        the interface is the outermost point where ``rho_v`` exceeds
        ``threshold * rho_t`` (linear interpolation between cells).
    isobaric_tol:
        the interior is isobaric if ``|rho_tot - rho_t| <= isobaric_tol rho_t``
        in every interior cell.
    fit_fraction:
        the decay rate of rho_h is fitted over the outer ``fit_fraction`` of the
        interior, ``x_interface (1 - fit_fraction) < x < x_interface - 2 dx``
        (the part laid down by the steady front, not by the initial transient),
        where ``rho_h > 1e-10 rho_t``.
    """

    def __init__(self, threshold: float = 1e-3, isobaric_tol: float = 1e-3,
                 fit_fraction: float = 0.5):
        for name, val in (("threshold", threshold), ("isobaric_tol", isobaric_tol),
                          ("fit_fraction", fit_fraction)):
            if not 0.0 < val < 1.0:
                raise ConfigError(f"{name}={val!r} is out of range: allowed 0 < {name} < 1")
        self.threshold = threshold
        self.isobaric_tol = isobaric_tol
        self.fit_fraction = fit_fraction

    def compute(self, solution: ContinuumSolution, k: int = -1) -> "FrontProfile":
        p = solution.params
        x = solution.x
        h, v = solution.rho_h[k], solution.rho_v[k]
        u = h + p.xi * v
        front = solution.snapshot_front(k)
        above = np.flatnonzero(v > self.threshold * p.rho_t)
        res = dict(x=x, rho_h=h, rho_v=v, rho_tot=u, front=front, time=solution.snapshot_times[k],
                   params=p)
        if above.size == 0:
            res.update(interface=math.nan, periphery_width=math.nan,
                       interior_total_density=math.nan, interior_max_total_density=math.nan,
                       interior_horizontal_density=math.nan, interior_vertical_density=math.nan,
                       interior_excess=math.nan, is_isobaric=False, decay_rate=math.nan,
                       decay_rate_uncertainty=math.nan, kappa=math.nan)
            self._results = res
            return self
        i = int(above[-1])
        level = self.threshold * p.rho_t
        if i + 1 < x.size and v[i] != v[i + 1]:
            interface = x[i] + (v[i] - level) / (v[i] - v[i + 1]) * (x[i + 1] - x[i])
        else:
            interface = x[i]
        inner = x < interface - solution.grid.dx
        w = solution.grid.measure[inner]
        mean = lambda f: float((f[inner] @ w) / w.sum()) if w.sum() > 0 else math.nan  # noqa: E731
        excess = float(np.max(np.abs(u[inner] / p.rho_t - 1.0))) if inner.any() else math.nan
        res.update(interface=float(interface), periphery_width=float(front - interface),
                   interior_total_density=mean(u),
                   interior_max_total_density=float(u[inner].max()) if inner.any() else math.nan,
                   interior_horizontal_density=mean(h), interior_vertical_density=mean(v),
                   interior_excess=excess, is_isobaric=bool(excess <= self.isobaric_tol))
        # decay of rho_h into the interior
        fit = ((x > interface * (1.0 - self.fit_fraction)) & (x < interface - 2 * solution.grid.dx)
               & (h > 1e-10 * p.rho_t))
        rate = err = math.nan
        if fit.sum() >= 6:
            xf, lh = x[fit], np.log(h[fit])
            rate = _line_fit(xf, lh)[0]
            half = xf.size // 2
            r1 = _line_fit(xf[:half], lh[:half])[0]
            r2 = _line_fit(xf[half:], lh[half:])[0]
            err = 0.5 * abs(r2 - r1)
        res.update(decay_rate=float(rate), decay_rate_uncertainty=float(err))
        # fraction of time spent verticalizing, between this snapshot and the previous
        kap = math.nan
        kk = k % solution.rho_h.shape[0]
        if kk > 0:
            span = solution.snapshot_times[kk] - solution.snapshot_times[kk - 1]
            da = (solution.active_time[kk] - solution.active_time[kk - 1]) / span
            prev_inner = solution.rho_v[kk - 1] > self.threshold * p.rho_t
            sel = inner & prev_inner & (h > 1e-10 * p.rho_t)
            if sel.any():
                kap = float(np.median(da[sel]))
        res["kappa"] = kap
        self._results = res
        return self

    front = property(lambda self: self._get("front"), doc="edge position [L]")
    interface = property(lambda self: self._get("interface"),
                         doc="position of the interior/periphery interface [L]")
    periphery_width = property(lambda self: self._get("periphery_width"),
                               doc="width of the horizontal periphery, edge - interface [L]")
    interior_total_density = property(lambda self: self._get("interior_total_density"),
                                      doc="mean rho_tot over the mixed interior [1/L^2]")
    interior_max_total_density = property(lambda self: self._get("interior_max_total_density"),
                                          doc="largest rho_tot in the mixed interior [1/L^2]")
    interior_horizontal_density = property(lambda self: self._get("interior_horizontal_density"),
                                           doc="mean rho_h over the mixed interior [1/L^2]")
    interior_vertical_density = property(lambda self: self._get("interior_vertical_density"),
                                         doc="mean rho_v over the mixed interior [1/L^2]")
    interior_excess = property(lambda self: self._get("interior_excess"),
                               doc="max |rho_tot/rho_t - 1| over the mixed interior [-]")
    is_isobaric = property(lambda self: self._get("is_isobaric"),
                           doc="whether the interior sits at rho_t within isobaric_tol")
    decay_rate = property(lambda self: self._get("decay_rate"),
                          doc="fitted d log rho_h / dx in the outer interior [1/L]")
    decay_rate_uncertainty = property(lambda self: self._get("decay_rate_uncertainty"),
                                      doc="half the difference of the two half-window fits [1/L]")
    kappa = property(lambda self: self._get("kappa"),
                     doc="median fraction of time interior cells spent verticalizing [-]")

    @property
    def shifted(self) -> np.ndarray:
        """Shifted coordinate ``x - interface`` of Fig. 3b [L]."""
        return self._get("x") - self.interface

    def plot(self, ax=None, theory=None, xlim: tuple[float, float] | None = None,
             legend: bool = True):
        """Densities versus the shifted coordinate, as Supplementary Fig. 11b.

        ``theory``: optional :class:`~verticalization.continuum.theory.TravellingWave`
        drawn dashed over the simulated profile.
        """
        import matplotlib.pyplot as plt

        ax = ax if ax is not None else plt.figure().add_subplot()
        p = self._get("params")
        xs = self.shifted
        ax.plot(xs, self._get("rho_h"), color="tab:blue", lw=2, label=r"$\rho_h$")
        ax.plot(xs, self._get("rho_v"), color="tab:red", lw=2, label=r"$\rho_v$")
        ax.plot(xs, self._get("rho_tot"), color="k", lw=2,
                label=r"$\tilde\rho_{\rm tot}=\rho_h+\xi\rho_v$")
        ax.axhline(p.rho_t, color="0.6", ls="--", lw=1, label=r"$\tilde\rho_t$")
        if theory is not None:
            y = np.linspace(xs.min(), self.front - self.interface, 800)
            th_h, th_v = theory.profile(y - (self.front - self.interface))
            ax.plot(y, th_h, color="tab:cyan", ls=":", lw=1.5, label="travelling wave")
            ax.plot(y, th_v, color="tab:pink", ls=":", lw=1.5)
            ax.plot(y, th_h + p.xi * th_v, color="0.4", ls=":", lw=1.5)
        if xlim is None:
            xlim = (max(xs.min(), -4.0 * max(self.periphery_width, 1e-12) - 8.0 * p.length_scale),
                    self.front - self.interface + 1.5 * p.length_scale)
        ax.set_xlim(*xlim)
        ax.set_ylim(bottom=0.0)
        ax.set_xlabel(r"shifted coordinate $\tilde r = r - r_{\rm interface}$ (length units)")
        ax.set_ylabel(r"density $\rho$ (units of $\tilde\rho_0$ = %g)" % p.rho0)
        if legend:
            ax.legend(frameon=False, fontsize="small")
        return ax


def classify_regime(solution: ContinuumSolution, isobaric_tol: float = 1e-3,
                    growth_tol: float = 0.05) -> str:
    """Phase of a run: ``isobaric``, ``non-isobaric`` or ``no-steady-front``.

    ``no-steady-front`` if the number of horizontal cells per unit edge length
    grows over the second half of the run at a rate above ``growth_tol alpha``
    (Supplementary "Existence of a linearly-expanding front": exponential growth
    at alpha - beta); otherwise ``isobaric`` if the mixed interior sits at
    rho_t within ``isobaric_tol`` (:class:`FrontProfile`), else ``non-isobaric``.
    """
    p = solution.params
    H = solution.horizontal_number
    f = solution.front
    if solution.grid.geometry == "radial":
        per_edge = H / (2.0 * math.pi * np.maximum(f, 1e-300))
    else:
        per_edge = H / 2.0
    n = per_edge.size
    half = n // 2
    t = solution.times
    rate = math.log(per_edge[-1] / per_edge[half]) / (t[-1] - t[half])
    if rate > growth_tol * p.alpha:
        return "no-steady-front"
    prof = FrontProfile(isobaric_tol=isobaric_tol).compute(solution)
    return "isobaric" if prof.is_isobaric else "non-isobaric"
