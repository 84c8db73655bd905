"""Exact local growth and verticalization: the Filippov flow of the reaction terms.

Without transport each grid cell obeys (Supplementary Note, "Compressible,
two-fluid model")::

    d rho_h/dt = (alpha - beta theta) rho_h,   d rho_v/dt = beta theta rho_h,
    theta = Theta(rho_tot - rho_t),            rho_tot = rho_h + xi rho_v,

so ``d rho_tot/dt = (alpha - (1 - xi) beta theta) rho_h``.  The right-hand side
jumps at ``rho_tot = rho_t``.  If ``alpha < (1 - xi) beta`` (the isobaric
condition) the flow points into the threshold from both sides and the solution
*slides* on it (Filippov): ``theta`` takes the value ``kappa = alpha/((1 - xi)
beta)`` that keeps ``rho_tot = rho_t``.  This is the "fraction of time kappa
spent in the verticalizable state" of the Supplementary "For high
verticalization rates, dynamical isobaricity determines the cell density
profiles", obtained here as the exact limit of the chattering instead of being
resolved by tiny time steps.

Each phase (below, above, sliding) is linear with constant coefficients, so
the flow over a step ``tau`` is exact: at most three exponential phases, with
the crossing times in closed form.  The kernel also returns the exact
``alpha int rho_h dt`` (the cells born, used for the mass balance) and
``int theta dt`` (time spent verticalizing).

:func:`reaction_step` is the compiled kernel; :func:`reaction_step_reference`
an obviously correct, slow explicit integration with switching at every
sub-step, used only in tests.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel

__all__ = ["reaction_step", "reaction_step_reference"]


@kernel
def _phi(r, t):
    """``(exp(r t) - 1)/r``, continuous at ``r = 0``."""
    x = r * t
    if abs(x) < 1e-10:
        return t * (1.0 + 0.5 * x)
    return math.expm1(x) / r


@kernel
def reaction_step(h, v, tau, alpha, beta, xi, rho_t, born, active):
    """Advance ``h`` = rho_h and ``v`` = rho_v (n,) by ``tau`` in place, exactly.

    ``born`` (n,) += ``alpha int rho_h dt`` and ``active`` (n,) += ``int theta
    dt`` over the step.  Cells with ``rho_h <= 0`` keep ``theta`` frozen at
    ``Theta(rho_tot - rho_t)`` (only reachable without vertical transport).
    """
    d = (1.0 - xi) * beta
    tol = 1e-12 * rho_t
    for i in range(h.size):
        hi = h[i]
        vi = v[i]
        if hi == 0.0:
            continue
        u = hi + xi * vi
        if hi < 0.0:
            th = 1.0 if u > rho_t else 0.0
            r = alpha - beta * th
            ph = _phi(r, tau)
            born[i] += alpha * hi * ph
            active[i] += th * tau
            v[i] = vi + beta * th * hi * ph
            h[i] = hi * math.exp(r * tau)
            continue
        left = tau
        grown = 0.0
        act = 0.0
        for _phase in range(3):
            if left <= 0.0:
                break
            if u < rho_t - tol:
                # below threshold: pure growth until rho_tot reaches rho_t
                t_cross = math.log1p((rho_t - u) / hi) / alpha
                t = min(t_cross, left)
                ph = _phi(alpha, t)
                grown += hi * ph
                u = rho_t if t == t_cross else u + alpha * hi * ph
                hi = hi * math.exp(alpha * t)
                left -= t
            elif u > rho_t + tol or alpha >= d:
                # verticalizing at full rate; rho_tot falls back to rho_t only
                # if alpha < (1 - xi) beta
                r = alpha - beta
                t_cross = math.inf
                if alpha < d and u > rho_t:
                    arg = r * (u - rho_t) / ((d - alpha) * hi)
                    if arg > -1.0:
                        t_cross = math.log1p(arg) / r
                t = min(t_cross, left)
                ph = _phi(r, t)
                grown += hi * ph
                vi += beta * hi * ph
                act += t
                u = rho_t if t == t_cross else u + (alpha - d) * hi * ph
                hi = hi * math.exp(r * t)
                left -= t
            else:
                # sliding on rho_tot = rho_t with theta = kappa
                kap = alpha / d
                r = alpha - beta * kap
                ph = _phi(r, left)
                grown += hi * ph
                vi += beta * kap * hi * ph
                act += kap * left
                hi = hi * math.exp(r * left)
                left = 0.0
        h[i] = hi
        v[i] = vi
        born[i] += alpha * grown
        active[i] += act


def reaction_step_reference(h, v, tau, alpha, beta, xi, rho_t, n_sub=200_000):
    """Slow reference: explicit midpoint steps with ``theta`` switched every sub-step.

    Chatters around ``rho_t`` with an amplitude ``O(tau / n_sub)`` and converges
    to the Filippov solution.  Returns new ``(h, v, born)`` arrays.
    """
    h = np.array(h, dtype=float)
    v = np.array(v, dtype=float)
    born = np.zeros_like(h)
    dt = tau / n_sub

    def rates(hh, vv):
        theta = (hh + xi * vv > rho_t).astype(float)
        return (alpha - beta * theta) * hh, beta * theta * hh

    for _ in range(n_sub):
        dh, dv = rates(h, v)
        hm, vm = h + 0.5 * dt * dh, v + 0.5 * dt * dv
        dh, dv = rates(hm, vm)
        born += alpha * hm * dt
        h, v = h + dt * dh, v + dt * dv
    return h, v, born
