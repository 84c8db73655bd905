"""The phase diagram of Supplementary Fig. 11a, by simulation.

:class:`PhaseDiagram` runs the solver on a grid of ``(alpha/beta, xi)`` (alpha,
gamma, rho0 and rho_t fixed by a base parameter set), classifies every run with
:func:`~verticalization.continuum.measure.classify_regime`, and plots the
classes over the analytic boundaries ``alpha/beta = 1 - xi`` (isobaric |
non-isobaric) and ``alpha/beta = 1`` (non-isobaric | no steady front).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from .measure import classify_regime
from .params import ContinuumParams, SolverConfig
from .solver import ContinuumSolver
from .theory import PHASES, phase

__all__ = ["PhaseDiagram"]

_STYLE = {"isobaric": ("o", "tab:blue"), "non-isobaric": ("s", "tab:orange"),
          "no-steady-front": ("^", "tab:red")}


class PhaseDiagram:
    """Simulated phases on a grid of ``ratios`` (alpha/beta) x ``xis``.

    ``config``: solver settings for every run (default: planar, dx = 0.1,
    t_end = 30/alpha).  ``compute(base)`` returns ``self``; results:
    ``simulated`` and ``predicted`` (n_xi, n_ratio) arrays of phase names,
    ``agreement`` (fraction of points where they match).
    """

    def __init__(self, ratios=None, xis=None, config: SolverConfig | None = None):
        self.ratios = np.asarray(ratios if ratios is not None
                                 else [0.2, 0.4, 0.6, 0.8, 0.92, 1.1, 1.3, 1.5], float)
        self.xis = np.asarray(xis if xis is not None else [0.1, 0.3, 0.5, 0.7, 0.9], float)
        if np.any(self.ratios <= 0):
            raise ConfigError("ratios (alpha/beta) must all be positive")
        if np.any((self.xis <= 0) | (self.xis >= 1)):
            raise ConfigError("xis must all lie in 0 < xi < 1")
        self.config = config
        self._done = False

    def compute(self, base: ContinuumParams, progress=None) -> "PhaseDiagram":
        cfg = self.config or SolverConfig(dx=0.1, t_end=30.0 / base.alpha, n_snapshots=3)
        sim = np.empty((self.xis.size, self.ratios.size), dtype=object)
        pred = np.empty_like(sim)
        total = sim.size
        for i, xi in enumerate(self.xis):
            for j, ratio in enumerate(self.ratios):
                p = base.replace(xi=float(xi), beta=base.alpha / float(ratio))
                sim[i, j] = classify_regime(ContinuumSolver(p, cfg).run())
                pred[i, j] = phase(p.alpha, p.beta, p.xi)
                if progress is not None:
                    progress(i * self.ratios.size + j + 1, total)
        self.simulated, self.predicted = sim, pred
        self.base = base
        self._done = True
        return self

    @property
    def agreement(self) -> float:
        if not self._done:
            raise ConfigError("PhaseDiagram.agreement was read before compute()")
        return float(np.mean(self.simulated == self.predicted))

    def to_dict(self) -> dict:
        if not self._done:
            raise ConfigError("PhaseDiagram.to_dict was called before compute()")
        return dict(ratios=self.ratios.tolist(), xis=self.xis.tolist(),
                    simulated=self.simulated.tolist(), predicted=self.predicted.tolist(),
                    agreement=self.agreement, base=self.base.to_dict())

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if not self._done:
            raise ConfigError("PhaseDiagram.plot was called before compute()")
        ax = ax if ax is not None else plt.figure().add_subplot()
        xmax = max(1.6, float(self.ratios.max()) * 1.08)
        xi_line = np.linspace(0.0, 1.0, 200)
        ax.fill_betweenx(xi_line, 0, 1 - xi_line, color="tab:blue", alpha=0.08, lw=0)
        ax.fill_betweenx(xi_line, 1 - xi_line, 1, color="tab:orange", alpha=0.08, lw=0)
        ax.fill_betweenx(xi_line, 1, xmax, color="tab:red", alpha=0.08, lw=0)
        ax.plot(1 - xi_line, xi_line, color="k", lw=1.5, label=r"$\alpha = \beta(1-\xi)$")
        ax.axvline(1.0, color="k", lw=1.5, ls="--", label=r"$\alpha = \beta$")
        for name in PHASES:
            m = self.simulated == name
            if m.any():
                jj, ii = np.nonzero(m.T)
                marker, color = _STYLE[name]
                ax.scatter(self.ratios[jj], self.xis[ii], marker=marker, color=color, s=55,
                           edgecolor="k", zorder=3, label=f"simulated: {name}")
        wrong = self.simulated != self.predicted
        if wrong.any():
            jj, ii = np.nonzero(wrong.T)
            ax.scatter(self.ratios[jj], self.xis[ii], marker="x", color="k", s=120, zorder=4,
                       label="disagrees with theory")
        ax.text(0.03, 0.19, "isobaric", color="tab:blue")
        ax.text(0.45, 0.79, "non-isobaric", color="tab:orange")
        ax.text(1.02, 0.79, "no steady front", color="tab:red")
        ax.set_xlim(0, xmax)
        ax.set_ylim(0, 1)
        ax.set_xlabel(r"growth rate / verticalization rate $\alpha/\beta$")
        ax.set_ylabel(r"footprint ratio $\xi$ (vertical / horizontal)")
        ax.set_title(rf"$\tilde\rho_t/\tilde\rho_0$ = {self.base.rho_t / self.base.rho0:g}; "
                     f"agreement {100 * self.agreement:.0f}%", fontsize="medium")
        ax.legend(frameon=False, fontsize="small", loc="upper left", bbox_to_anchor=(1.02, 1.0))
        return ax
