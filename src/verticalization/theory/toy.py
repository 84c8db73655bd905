"""Toy models: a rigid rod on an elastic foundation (Supplementary Fig. 4).

Supplementary "Toy model for compression instability" and "Toy model for peeling
instability".  A rigid rod of length ``l`` [µm] lies on a foundation of Hookean springs of
modulus ``k`` [pN/µm², the units of E0]; the foundation energy is ``(k l³ / 2) sin² theta``.

* Compression: equal and opposite forces ``F`` [pN] on the two ends, always along the rod's
  initial direction, do the work ``F l (1 - cos theta)`` when the rod tilts, so::

      E_tot = (k l³ / 2) sin² theta + F l cos theta      (+ const)
      d²E_tot/dtheta² (0) = l (k l² - F)   ->   F_t = k l².

  The Supplement prints ``E_tot = (k l³/2) sin² theta - F l cos theta``: with that sign the
  force would stabilise the rod (``d²E/dtheta² = k l³ + F l``); the threshold it states,
  ``F_t = k l²``, and its ``theta_dot ~ (F - k l²) theta`` need ``+ F l cos theta``.

* Peeling: a torque ``tau`` [pN µm] at fixed centre, ``E_z = (k l³/2) sin² theta - tau
  theta``; equilibrium ``k l³ sin theta cos theta = tau`` (``theta0 ~ tau / (k l³)``).  Springs
  break when stretched by more than ``delta_t`` [µm]; the end spring (at ``s = l/2``) breaks
  at ``sin theta_t = 2 delta_t / l``, hence::

      tau_t = k l³ sin theta_t cos theta_t = 2 k delta_t l² sqrt(1 - (2 delta_t/l)²) ~ 2 k delta_t l².

  (The Supplement writes ``theta_t ~ delta_t / l``, i.e. ``tau_t ~ k delta_t l²``: the same
  ``l²`` scaling without the factor 2 of the half-length.)

The numerics use a foundation of ``n`` discrete springs at the mid-points of ``n`` equal
segments, each of stiffness ``12 k l / n`` [pN/µm] so that their energy tends to
``(k l³/2) sin² theta``; they reproduce the closed forms as ``n`` grows.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "compression_energy",
    "compression_threshold",
    "compression_threshold_numerical",
    "peeling_threshold",
    "peeling_torque_curve",
    "peeling_stable_angle",
    "peeling_threshold_numerical",
]


def compression_energy(theta, l: float, k: float, F: float):
    """``E_tot = (k l³/2) sin² theta + F l cos theta`` [pN µm] (sign corrected, see module)."""
    return 0.5 * k * l**3 * np.sin(theta) ** 2 + F * l * np.cos(theta)


def compression_threshold(l: float, k: float) -> float:
    """Closed form ``F_t = k l²`` [pN]."""
    return k * l * l


def compression_threshold_numerical(l: float, k: float, step: float = 1.0e-3) -> float:
    """``F`` at which the numerical ``d²E_tot/dtheta²`` at ``theta = 0`` crosses zero [pN].

    Second derivative by a Richardson-extrapolated central difference of step ``step`` [rad];
    root in ``F`` by Brent's method.
    """
    def curvature(F: float) -> float:
        def d2(h: float) -> float:
            return (compression_energy(h, l, k, F) - 2.0 * compression_energy(0.0, l, k, F)
                    + compression_energy(-h, l, k, F)) / (h * h)
        return (4.0 * d2(step / 2.0) - d2(step)) / 3.0

    hi = 1.0
    while curvature(hi) > 0.0:
        hi *= 2.0
    return brentq(curvature, 0.0, hi, xtol=1e-14 * hi, rtol=1e-13)


def peeling_threshold(l: float, k: float, delta_t: float) -> float:
    """Closed form ``tau_t = k l³ sin theta_t cos theta_t`` with ``sin theta_t = 2 delta_t/l``.

    Equals ``2 k delta_t l²`` to leading order in ``delta_t / l`` [pN µm].
    """
    st = 2.0 * delta_t / l
    return k * l**3 * st * math.sqrt(1.0 - st * st)


def _springs(l: float, k: float, n: int) -> tuple[np.ndarray, float]:
    s = (np.arange(n) + 0.5) * l / n - 0.5 * l
    return s, 12.0 * k * l / n


def peeling_torque_curve(theta, l: float, k: float, delta_t: float, n: int = 400):
    """Torque ``dE_f/dtheta`` [pN µm] of the discrete breaking foundation at angle ``theta``.

    Loading is monotone (``theta`` only grows), so a spring is broken exactly when its stretch
    ``|s_i sin theta|`` exceeds ``delta_t``; a broken spring exerts no force.
    """
    s, kappa = _springs(l, k, n)
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    intact = np.abs(s[None, :] * st) <= delta_t
    tau = np.sum(np.where(intact, kappa * s[None, :] ** 2 * st * ct, 0.0), axis=1)
    return tau if tau.size > 1 else float(tau[0])


def peeling_stable_angle(tau: float, l: float, k: float, delta_t: float, n: int = 400) -> float:
    """Stable angle [rad] under torque ``tau`` on the intact branch; ``nan`` past the threshold."""
    s, kappa = _springs(l, k, n)
    theta_break = math.asin(min(1.0, delta_t / np.max(np.abs(s))))
    g = lambda th: peeling_torque_curve(th, l, k, delta_t, n) - tau  # noqa: E731
    if g(theta_break) < 0.0:
        return math.nan
    return brentq(g, 0.0, theta_break, xtol=1e-15)


def peeling_threshold_numerical(l: float, k: float, delta_t: float, n: int = 400) -> float:
    """Largest torque the discrete foundation can hold [pN µm].

    The torque-angle curve rises until the outermost springs break, then drops: beyond the
    maximum no stable angle exists and the rod peels off.  The maximum is at the angle where
    the end springs break, found exactly (just below their breaking angle).
    """
    s, _ = _springs(l, k, n)
    theta_break = math.asin(min(1.0, delta_t / np.max(np.abs(s))))
    grid = np.linspace(0.0, theta_break, 2001)
    return float(np.max(peeling_torque_curve(grid, l, k, delta_t, n)))
