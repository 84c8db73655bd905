"""Dynamic check: a single model cell squeezed by slowly pushed pistons verticalizes.

The pistons hold the cell's in-plane position and push along fixed lines of action, a
constraint the engine's driver (:class:`verticalization.abm.simulation.Simulation`, whose
external loads are fixed forces, see ``tests/test_engine_peeling.py`` for the torque-driven
peeling check run in the engine) does not offer, so this check integrates one cell itself,
with the engine's own kernels for
everything physical:

* energy and forces: :func:`verticalization.abm.surface.surface_energy_grad`;
* drag: the friction matrix of the dissipation function (Supplementary "Viscosity"),
  :func:`verticalization.abm.drag.friction_matrix`, with the contact-area moments of
  :func:`verticalization.abm.surface.contact_moments`;
* load: the pistons of :mod:`.piston` at the pressure ``p(t) = p_rate t`` [pN/µm], whose
  generalized forces are ``p dW/d(z, theta)`` (central differences of the exact piston
  displacements).

The pistons also hold the cell's in-plane position (their net in-plane force vanishes by
symmetry and any in-plane drift would be pushed back), so the cell keeps ``r = (0, 0, z)``
and ``n = (cos theta, 0, sin theta)``; its equations of motion are the dissipation function
restricted to ``(z, theta)``: ``Z_q q_dot = F`` with ``Z_q = J^T Z J``,
``J = d(r, n)/d(z, theta)``.  A constant torque ``bias`` [pN µm] (by default the engine's
noise amplitude ``1e-8 E0 R^3``) is the imperfection that picks the direction of the tilt.

What it shows (``docs/theory.md``): the horizontal state loses stability at the linear
threshold ``p_t`` (the tilt grows to half the detachment angle at ``p_onset ~ p_t``, late by
the delay of a finite ramp), but the pitchfork is supercritical: the cell settles at a small
tilt near the angle where its end leaves the surface and verticalizes (``n_z`` reaches
``nz_stop = 0.25``, the paper's criterion) only at ``p_cross ~ p_v``, the first maximum of the
branch of tilted equilibria (:func:`~verticalization.theory.piston.verticalization_pressure`),
1.3-1.8 ``p_t`` for the paper's cells of 1-2 µm.  Both delays vanish as the ramp slows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import ConfigError, IntegrationError
from .model_cell import ModelCell
from .piston import Pistons

__all__ = ["SqueezeResult", "squeeze", "Overshoot", "overshoot"]


@dataclass(frozen=True)
class SqueezeResult:
    """Outcome of :func:`squeeze`: ``t`` [s], ``z`` [µm], ``theta`` [rad], ``p`` [pN/µm] along
    the run; ``p_cross`` [pN/µm] when ``n_z`` reached the stop value (``nan`` if never);
    ``p_onset`` [pN/µm] when ``theta`` first exceeded half the detachment angle (the linear
    instability has grown to finite amplitude)."""

    t: np.ndarray
    z: np.ndarray
    theta: np.ndarray
    p: np.ndarray
    p_cross: float
    t_cross: float
    p_onset: float

    @property
    def verticalized(self) -> bool:
        return bool(math.isfinite(self.p_cross))


def squeeze(cell: ModelCell, eta0: float, eta1: float, p_rate: float, p_max: float,
            bias: float | None = None, nz_stop: float = 0.25, n_pistons: int = 16,
            rtol: float = 1e-8) -> SqueezeResult:
    """Integrate one cell under the ramp ``p = p_rate t`` up to ``p_max`` [pN/µm].

    ``eta0``, ``eta1`` [Pa s] ambient viscosity and surface drag coefficient; ``p_rate``
    [pN/µm/s]; ``bias`` [pN µm] imperfection torque (default ``1e-8 E0 R^3``); ``rtol``
    relative tolerance of the adaptive Runge-Kutta (Dormand-Prince) integration.
    """
    from ..abm.drag import friction_matrix
    from ..abm.surface import contact_moments

    if not (p_rate > 0 and p_max > 0):
        raise ConfigError(f"p_rate={p_rate!r}, p_max={p_max!r}: both must be positive")
    pistons = Pistons.around(cell, n_pistons, n_pistons)
    bias = 1e-8 * cell.E_cyl * cell.R**3 if bias is None else float(bias)
    l, R = cell.l, cell.R
    hz, ht = 1e-5 * cell.delta0, 1e-5 * 2.0 * cell.delta0 / l

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        z, th = y
        p = p_rate * t
        gE = cell.gradient(z, th)
        W = pistons.work
        gW = np.array([(W(z + hz, th) - W(z - hz, th)) / (2 * hz),
                       (W(z, th + ht) - W(z, th - ht)) / (2 * ht)])
        F = -gE + p * gW + np.array([0.0, bias])
        A0, A1, A2 = contact_moments(z, math.sin(th), l, R, cell.eps)
        Z = friction_matrix(l, eta0, eta1 / R, A0, A1, A2)
        J = np.zeros((6, 2))
        J[2, 0] = 1.0
        J[3, 1], J[5, 1] = -math.sin(th), math.cos(th)
        return np.linalg.solve(J.T @ Z @ J, F)

    def reached(t: float, y: np.ndarray) -> float:
        return math.sin(y[1]) - nz_stop

    reached.terminal = True
    reached.direction = 1.0
    th_half = 0.5 * cell.theta_detach

    def onset(t: float, y: np.ndarray) -> float:
        return y[1] - th_half

    onset.direction = 1.0
    sol = solve_ivp(rhs, (0.0, p_max / p_rate), np.array([cell.z0, 0.0]), method="RK45",
                    rtol=rtol, atol=[1e-9 * R, 1e-10], events=[reached, onset])
    if sol.status == -1:
        raise IntegrationError(f"single-cell squeeze failed at t={sol.t[-1]:g} s: {sol.message}")
    t_cross = float(sol.t_events[0][0]) if sol.t_events[0].size else math.nan
    t_on = float(sol.t_events[1][0]) if sol.t_events[1].size else math.nan
    return SqueezeResult(sol.t, sol.y[0], sol.y[1], p_rate * sol.t, p_rate * t_cross, t_cross,
                         p_rate * t_on)


@dataclass(frozen=True)
class Overshoot:
    """Outcome of :func:`overshoot`: per loading rate ``rates`` [pN/µm/s], the pressure
    ``p_cross`` [pN/µm] at which ``n_z`` reaches the stop value (the ``p_r`` the engine would
    log for a monotone ramp: the force peak since birth is the last sample before the
    crossing) and ``p_onset`` [pN/µm] (tilt at half the detachment angle), NaN where the
    ramp reached ``p_max`` first; the linear threshold ``p_t`` and the quasi-static
    verticalization pressure ``p_v`` [pN/µm] of the same cell."""

    rates: np.ndarray
    p_cross: np.ndarray
    p_onset: np.ndarray
    p_t: float
    p_v: float

    @property
    def ratio(self) -> np.ndarray:
        """Predicted ``p_r / p_t`` at each rate."""
        return self.p_cross / self.p_t

    @property
    def onset_ratio(self) -> np.ndarray:
        """``p_onset / p_t`` at each rate."""
        return self.p_onset / self.p_t


def overshoot(cell: ModelCell, eta0: float, eta1: float, rates, p_max_factor: float = 8.0,
              **kwargs) -> Overshoot:
    """Dynamic overshoot of the reorientation pressure: :func:`squeeze` at each loading rate.

    ``rates`` [pN/µm/s] loading rates ``dp/dt`` (positive); each run ramps ``p = rate t`` from
    zero to ``p_max_factor p_t``.  The cell is loaded faster than its instability grows when
    the ramp crosses ``p_t`` in less than the tilt's growth time (seconds for the paper's
    drag ``eta0``, ``eta1`` [Pa s]): ``p_cross`` then exceeds its quasi-static value ``p_v``
    (the first maximum of the tilted branch, 1.3-1.8 ``p_t``; main text Fig. 2a compares the
    observed p_r with ``p_t``).  Other keywords go to :func:`squeeze`.  Returns :class:`Overshoot`.
    """
    from .piston import compression_threshold, verticalization_pressure

    r = np.asarray(rates, dtype=np.float64).reshape(-1)
    if r.size == 0 or not np.all(np.isfinite(r) & (r > 0)):
        raise ConfigError(f"rates={rates!r}: loading rates must be positive and finite [pN/µm/s]")
    if not (math.isfinite(p_max_factor) and p_max_factor > 1):
        raise ConfigError(f"p_max_factor={p_max_factor!r} must be > 1")
    p_t = float(compression_threshold(cell).p_t)
    p_v = float(verticalization_pressure(cell)[0])
    cross, onset = np.full(r.size, np.nan), np.full(r.size, np.nan)
    for k, rate in enumerate(r):
        res = squeeze(cell, eta0, eta1, float(rate), p_max_factor * p_t, **kwargs)
        cross[k], onset[k] = res.p_cross, res.p_onset
    return Overshoot(r, cross, onset, p_t, p_v)
