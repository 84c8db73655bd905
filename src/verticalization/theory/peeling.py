"""Peeling of a model cell under a torque, centre fixed (Supplementary "Instability of model
cell to peeling"; Fig. 2b, orange curve).

With the centre held at its rest height ``z0 = R - delta0``, a torque ``tau`` [pN µm] about
the in-plane axis perpendicular to the cell tilts it to the stable angle ``theta0`` solving
``tau = dE_s/dtheta (z0, theta0)`` (the Supplement's equation), ``dE_s/dtheta`` being the
engine kernel's exact gradient.  The Supplement linearises, ``theta0 = tau / b3``, and sets
``theta0`` equal to the detachment angle ``2 delta0 / l`` to get ``tau_t = 2 b3 delta0 / l``.

Numerically, two torques characterise the end of the stable branch:

* ``tau_detach = dE_s/dtheta`` at ``sin theta_t = 2 delta0 / l``, where the end of the
  centre line reaches ``delta = 0``: "the torque at which one end of the cell leaves the
  surface".  With the exact adhesion law the response stiffens without bound just before
  (``d²E/dtheta² ~ ∫ s² delta^(-3/2) ds``), so ``tau_detach > 2 b3 delta0 / l``: by
  ``2 (1 + sqrt 2) / 3 = 1.61`` for long cells
  (:func:`~verticalization.theory.closed_forms.peeling_threshold_long_cell_exact`);
* ``tau_fold``, the first maximum of ``dE_s/dtheta`` along the branch: past it no angle holds
  the torque and the cell peels.  It lies just past ``theta_t`` (partial contact: the lifted
  end's adhesion is lost) and exceeds ``tau_detach`` by a few per cent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from .model_cell import ModelCell

__all__ = ["PeelingResult", "stable_angle", "peeling_threshold"]


@dataclass(frozen=True)
class PeelingResult:
    """Peeling of one cell at fixed centre.

    ``b3`` numerical ``d²E/dtheta²`` at rest [pN µm]; ``theta_detach`` [rad];
    ``tau_detach`` and ``tau_fold`` [pN µm] (see module); ``theta_fold`` [rad].
    Both torques are 0 when ``b3 <= 0``: the horizontal cell is unstable without torque.
    """

    b3: float
    theta_detach: float
    tau_detach: float
    theta_fold: float
    tau_fold: float

    @property
    def unstable_at_rest(self) -> bool:
        return bool(self.b3 <= 0.0)


def stable_angle(cell: ModelCell, tau: float, z: float | None = None) -> float:
    """Stable angle [rad] under the torque ``tau`` [pN µm] at fixed centre height ``z``.

    The root of ``dE_s/dtheta = tau`` on ``[0, theta_detach]`` (``nan`` if the torque is past
    the detachment torque, or the horizontal state is unstable).
    """
    z = cell.z0 if z is None else z
    th_t = cell.theta_detach
    g = lambda th: cell.torque(z, th) - tau  # noqa: E731
    if tau < 0.0 or g(0.0) > 0.0 or g(th_t) < 0.0 or cell.hessian(z, 0.0)[1, 1] <= 0.0:
        return math.nan
    return float(brentq(g, 0.0, th_t, xtol=1e-15, rtol=1e-14))


def peeling_threshold(cell: ModelCell, step: float = 1.0e-2, n_scan: int = 400) -> PeelingResult:
    """Detachment and fold torques of ``cell`` at fixed centre ``z0`` [pN µm].

    ``b3`` from :meth:`ModelCell.hessian` (``step``); the fold is bracketed on a scan of
    ``n_scan`` angles up to ``3 theta_t`` and refined by a bounded scalar search.
    """
    z0 = cell.z0
    b3 = float(cell.hessian(z0, 0.0, step)[1, 1])
    th_t = cell.theta_detach
    if b3 <= 0.0:
        return PeelingResult(b3, th_t, 0.0, 0.0, 0.0)
    tau_detach = cell.torque(z0, th_t)
    grid = np.linspace(0.0, 3.0 * th_t, n_scan + 1)
    tq = np.array([cell.torque(z0, th) for th in grid])
    drop = np.nonzero(np.diff(tq) < 0.0)[0]
    if drop.size == 0:  # no fold within the scan: the branch holds to 3 theta_t
        return PeelingResult(b3, th_t, tau_detach, math.nan, math.nan)
    i = int(drop[0])
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, n_scan)]
    res = minimize_scalar(lambda th: -cell.torque(z0, th), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-10 * th_t})
    th_f = float(res.x)
    tau_f = max(-float(res.fun), float(tq[i]))
    return PeelingResult(b3, th_t, float(tau_detach), th_f, tau_f)
