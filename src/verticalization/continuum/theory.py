"""Analytic predictions of the two-fluid model: phases, speeds, the travelling wave.

Everything here follows the Supplementary Note, sections "Solving for
steady-state motion" to "Phase diagram for verticalizing biofilms", in one
dimension.  Coordinates: the wave moves towards +x at speed ``c``; ``x = 0`` is
the edge of the biofilm and the horizontal periphery occupies ``x_t < x < 0``
(``x_t < 0`` is the interface with the mixed interior, ``x - x_t`` the shifted
coordinate of Fig. 3b).

Periphery (no verticalization, ``rho_tot = rho_h``), in the co-moving frame::

    gamma f'' + c f' + alpha f = 0,   f(0) = rho0,   gamma f'(0) = -c rho0,

the second condition being the Stefan condition (the edge moves at the speed
of the cells there).  With ``k = c/(2 gamma)`` and ``s^2 = k^2 - alpha/gamma``,

    f(x)/rho0 = exp(-k x) [C(x) - k S(x)],   C = cosh(s x), S = sinh(s x)/s

(``C = cos(w x)``, ``S = sin(w x)/w`` with ``w^2 = -s^2`` when ``s^2 < 0``), the
Supplementary's rho_h^(P) written for both signs of ``s^2``.  The profile must
reach ``rho_t`` at ``x_t`` with a slope that matches the pressure gradient of
the interior (Supplementary "Boundary conditions")::

    f(x_t) = rho_t,   f'(x_t) = rho_t * sigma(c)

* isobaric interior (``alpha < beta (1 - xi)``, "For high verticalization
  rates, dynamical isobaricity ..."): ``rho_tot = rho_t`` throughout, so
  ``sigma = 0``: the periphery profile has its maximum at the interface.  The
  interior holds ``rho_h = rho_t exp(mu (x - x_t))`` with
  ``mu = alpha xi / (c (1 - xi))`` and ``rho_v = (rho_t - rho_h)/xi``; cells
  there spend the fraction ``kappa = alpha / (beta (1 - xi))`` of the time
  verticalizing.
* non-isobaric interior (``beta (1 - xi) < alpha < beta``, "The density of
  horizontal cells in the mixed interior must be given by a single,
  exponentially-decaying term"): ``rho_h = rho_t exp(g+ (x - x_t))`` with
  ``g+`` the positive root of ``gamma g^2 + (c - gamma beta xi / c) g +
  (alpha - beta) = 0``, ``rho_v = beta rho_t (1 - exp(g+ (x - x_t)))/(c g+)``
  and ``sigma = g+ - xi beta / c < 0``; the interior density rises inwards to
  ``rho_t xi beta / (c g+)``.

The speed is the root ``c`` of this two-point problem, found by
:func:`scipy.optimize.brentq` on the mismatch of the interface slope, with the
periphery either in closed form or integrated numerically (``method=
"shooting"``, a check of the closed form).

Derived results quoted in the docs:

* slow limit: ``rho_t/rho0 = 1 + c^2/(2 alpha gamma) + O(c^4)``, which agrees
  to leading order with main text eq. 2, ``c = sqrt(2 alpha gamma)
  sqrt(1 - rho0/rho_t)``;
* in the isobaric phase the speed increases with ``rho_t/rho0`` towards
  ``2 sqrt(alpha gamma)`` (critical damping of the periphery equation), not
  towards ``c0 = sqrt(2 alpha gamma)``, the limit of eq. 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..errors import ConfigError
from .params import ContinuumParams

__all__ = [
    "PHASES",
    "phase",
    "slow_expansion_speed",
    "maximum_wave_speed",
    "verticalizable_fraction",
    "isobaric_decay_rate",
    "interior_root",
    "periphery_profile",
    "TravellingWave",
    "travelling_wave_speed",
]

PHASES = ("isobaric", "non-isobaric", "no-steady-front")


def phase(alpha: float, beta: float, xi: float) -> str:
    """Phase of a parameter set (Supplementary Fig. 11a).

    ``isobaric`` for ``alpha < beta (1 - xi)``; ``non-isobaric`` for
    ``beta (1 - xi) <= alpha < beta``; ``no-steady-front`` for ``alpha >= beta``
    (Supplementary "Existence of a linearly-expanding front": the number of
    horizontal cells then grows exponentially).
    """
    if alpha >= beta:
        return "no-steady-front"
    if alpha < beta * (1.0 - xi):
        return "isobaric"
    return "non-isobaric"


def slow_expansion_speed(params: ContinuumParams) -> float:
    """Main text eq. 2: ``c* = sqrt(2 alpha gamma) sqrt(1 - rho0/rho_t)`` [L/T].

    Valid for ``c* << sqrt(alpha gamma)``, i.e. ``rho_t -> rho0``, in the
    isobaric phase.
    """
    return params.c0 * math.sqrt(1.0 - params.rho0 / params.rho_t)


def maximum_wave_speed(params: ContinuumParams) -> float:
    """``2 sqrt(alpha gamma)``: the isobaric wave speed as ``rho_t/rho0 -> inf`` [L/T]."""
    return 2.0 * math.sqrt(params.alpha * params.gamma)


def verticalizable_fraction(params: ContinuumParams) -> float:
    """Fraction of time ``kappa = alpha / (beta (1 - xi))`` that cells of an
    isobaric interior spend verticalizing (Supplementary "For high
    verticalization rates ..."); 1 outside the isobaric phase."""
    if params.regime != "isobaric":
        return 1.0
    return params.alpha / (params.beta * (1.0 - params.xi))


def isobaric_decay_rate(params: ContinuumParams, speed: float) -> float:
    """Supplementary eq. (dec): ``mu = alpha xi / (c* (1 - xi))`` [1/L].

    Spatial decay rate of rho_h into an isobaric mixed interior behind a front
    moving at ``speed``.
    """
    return params.alpha * params.xi / (speed * (1.0 - params.xi))


def interior_root(params: ContinuumParams, speed: float) -> float:
    """Positive root ``gamma_+`` of ``gamma g^2 + (c - gamma beta xi/c) g + (alpha - beta) = 0``.

    Spatial decay rate of rho_h into a non-isobaric interior (Supplementary
    "The density of horizontal cells in the mixed interior ..."); requires
    ``alpha < beta``.
    """
    a, b, xi, g, c = params.alpha, params.beta, params.xi, params.gamma, speed
    if not a < b:
        raise ConfigError(f"alpha={a!r} must be below beta={b!r} for a decaying interior")
    half = (b * xi / c - c / g) / 2.0
    return half + math.sqrt(half * half - (a - b) / g)


def _interface_slope(params: ContinuumParams, speed: float) -> float:
    """``sigma(c)``: required ``f'(x_t)/rho_t``; 0 in the isobaric phase."""
    if params.regime == "isobaric":
        return 0.0
    return min(0.0, interior_root(params, speed) - params.xi * params.beta / speed)


def periphery_profile(params: ContinuumParams, speed: float, x: np.ndarray):
    """Closed-form periphery density ``f(x)`` and slope ``f'(x)`` for ``x <= 0``.

    Solves ``gamma f'' + c f' + alpha f = 0`` with ``f(0) = rho0`` and
    ``gamma f'(0) = -c rho0`` (Supplementary "Solving for the expansion speed").
    ``x``: array of positions [L] (edge at 0).  Returns ``(f, df)``.
    """
    x = np.asarray(x, dtype=float)
    k = speed / (2.0 * params.gamma)
    s2 = k * k - params.alpha / params.gamma
    if s2 > 0.0:
        s = math.sqrt(s2)
        C, S = np.cosh(s * x), np.sinh(s * x) / s
    elif s2 < 0.0:
        w = math.sqrt(-s2)
        C, S = np.cos(w * x), np.sin(w * x) / w
    else:
        C, S = np.ones_like(x), x.copy()
    e = np.exp(-k * x)
    f = params.rho0 * e * (C - k * S)
    df = params.rho0 * e * (-2.0 * k * C + (k * k + s2) * S)
    return f, df


def _closed_form_interface(params: ContinuumParams, speed: float):
    """``(x_t, f'(x_t), True)`` if the periphery reaches rho_t, else
    ``(x_max, f_max, False)`` at its first maximum."""
    k = speed / (2.0 * params.gamma)
    s2 = k * k - params.alpha / params.gamma
    target = params.rho_t

    def g(x):
        return float(periphery_profile(params, speed, np.array(x))[0]) - target

    x_max = -math.inf
    if s2 < 0.0:
        w = math.sqrt(-s2)
        phi = math.atan2(2.0 * k * w, w * w - k * k)   # first maximum at x = -phi/w
        x_max = -phi / w
    lo = max(-params.length_scale, x_max)
    while g(lo) < 0.0:
        if lo == x_max:                                  # peaks below rho_t
            return x_max, g(x_max) + target, False
        lo = max(2.0 * lo, x_max)
    x_t = brentq(g, lo, 0.0, xtol=1e-15, rtol=1e-15, maxiter=500)
    return x_t, float(periphery_profile(params, speed, np.array(x_t))[1]), True


def _shooting_interface(params: ContinuumParams, speed: float):
    """As :func:`_closed_form_interface`, integrating the periphery ODE numerically."""
    g = params.gamma

    def rhs(x, y):
        return [y[1], -(speed * y[1] + params.alpha * y[0]) / g]

    def reach(x, y):
        return y[0] - params.rho_t

    def peak(x, y):
        return y[1]

    reach.terminal = True
    peak.terminal = True
    peak.direction = 1.0   # f' goes from negative to positive going towards -x
    span = 200.0 * params.length_scale
    sol = solve_ivp(rhs, (0.0, -span), [params.rho0, -speed * params.rho0 / g],
                    events=(reach, peak), rtol=1e-12, atol=1e-14 * params.rho_t,
                    method="DOP853")
    if sol.t_events[0].size:
        x_t = float(sol.t_events[0][0])
        return x_t, float(sol.y_events[0][0][1]), True
    if sol.t_events[1].size:
        return float(sol.t_events[1][0]), float(sol.y_events[1][0][0]), False
    raise ConfigError(f"periphery of speed {speed!r} neither reached rho_t nor peaked")


@dataclass(frozen=True)
class TravellingWave:
    """The steady travelling wave of the Supplementary Note, in one dimension.

    Construct with :meth:`solve`.  Attributes: ``speed`` c* [L/T];
    ``interface`` x_t < 0 [L] (edge at 0); ``periphery_width = -x_t`` [L];
    ``decay_rate`` of rho_h into the interior [1/L] (``mu`` or ``gamma_+``);
    ``interior_density`` far-interior rho_tot [1/L^2]; ``regime``.
    """

    params: ContinuumParams
    speed: float
    interface: float
    decay_rate: float
    interior_density: float
    regime: str
    method: str

    @property
    def periphery_width(self) -> float:
        return -self.interface

    @classmethod
    def solve(cls, params: ContinuumParams, method: str = "closed-form") -> "TravellingWave":
        """Solve the boundary-value problem for the speed with a root finder.

        ``method``: ``"closed-form"`` (periphery in closed form) or
        ``"shooting"`` (periphery integrated with an 8th-order Runge-Kutta).
        Raises :class:`ConfigError` in the ``no-steady-front`` phase.
        """
        if method not in ("closed-form", "shooting"):
            raise ConfigError(f"method={method!r} is not known: allowed closed-form, shooting")
        regime = params.regime
        if regime == "no-steady-front":
            raise ConfigError(
                f"alpha={params.alpha!r} >= beta={params.beta!r}: no steady travelling wave "
                "exists (phase no-steady-front); allowed alpha < beta")
        interface = _closed_form_interface if method == "closed-form" else _shooting_interface

        def mismatch(c):
            _, val, crossed = interface(params, c)
            sigma = _interface_slope(params, c)
            if not crossed:           # periphery peaks below rho_t: too slow
                return (params.rho_t - val) / params.rho_t - sigma
            return val / params.rho_t - sigma

        c_max = maximum_wave_speed(params)
        lo = 1e-9 * c_max
        hi = c_max * (1.0 - 1e-9)
        while mismatch(hi) > 0.0:
            lo, hi = hi, 2.0 * hi
            if hi > 1e6 * c_max:
                raise ConfigError("no travelling-wave speed found below 1e6 sqrt(alpha gamma)")
        c = brentq(mismatch, lo, hi, xtol=1e-14 * c_max, rtol=1e-13, maxiter=500)
        x_t, _, _ = interface(params, c)
        if regime == "isobaric":
            rate = isobaric_decay_rate(params, c)
            interior = params.rho_t
        else:
            rate = interior_root(params, c)
            interior = params.rho_t * params.xi * params.beta / (c * rate)
        return cls(params=params, speed=float(c), interface=float(x_t),
                   decay_rate=float(rate), interior_density=float(interior), regime=regime,
                   method=method)

    def profile(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Densities ``(rho_h, rho_v)`` of the wave at positions ``x`` [L] (edge at 0).

        Zero ahead of the edge; periphery in closed form; interior exponential.
        """
        x = np.asarray(x, dtype=float)
        p = self.params
        rho_h = np.zeros_like(x)
        rho_v = np.zeros_like(x)
        per = (x <= 0.0) & (x >= self.interface)
        rho_h[per] = periphery_profile(p, self.speed, x[per])[0]
        inner = x < self.interface
        e = np.exp(self.decay_rate * (x[inner] - self.interface))
        rho_h[inner] = p.rho_t * e
        if self.regime == "isobaric":
            rho_v[inner] = p.rho_t * (1.0 - e) / p.xi
        else:
            rho_v[inner] = p.beta * p.rho_t * (1.0 - e) / (self.speed * self.decay_rate)
        return rho_h, rho_v


def travelling_wave_speed(params: ContinuumParams) -> float:
    """Speed of the steady travelling wave (:meth:`TravellingWave.solve`) [L/T]."""
    return TravellingWave.solve(params).speed
