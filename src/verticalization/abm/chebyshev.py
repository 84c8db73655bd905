"""The coefficients of the damped second-order Chebyshev (RKC) stages, shared by the
common steps of :mod:`.rkc` and the substeps of :mod:`.multirate` (the method and its
coefficients: the docstring of :mod:`.rkc`)."""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel

__all__ = ["EPS_DAMP", "RHO_SAFETY", "RHO_ITER", "RHO_TOL", "stage_count", "rkc_coefficients",
           "error_ratio", "mismatch_ratio", "power_update", "rho_estimate"]

EPS_DAMP = 2.0 / 13.0   # damping: stability interval [-0.653 s², 0] with a margin
# The power iterations for the spectral radius (.rkc for the colony, .multirate for a fast
# set): safety factor on the estimate, most iterations, relative change that stops them.
RHO_SAFETY = 1.2
RHO_ITER = 20
RHO_TOL = 0.01


@kernel
def stage_count(h, rho):
    """Stages for a step h with spectral radius rho: 1 + floor(sqrt(1 + 1.54 h rho)), >= 2."""
    s = 1 + int(math.floor(math.sqrt(1.0 + 1.54 * h * rho)))
    return max(s, 2)


@kernel
def power_update(vn, delta, old, it):
    """One step of a nonlinear power iteration ``v <- F(y + delta v/|v|) - F(y)``: the new
    estimate ``|v| / delta`` and a state: 0 go on, 1 converged (relative change at most
    ``RHO_TOL``), 2 the difference vanished, 3 it is not finite."""
    rho = vn / delta
    if not np.isfinite(vn):
        return rho, 3
    if not vn > 0.0:
        return rho, 2
    if it > 0 and abs(rho - old) <= RHO_TOL * rho:
        return rho, 1
    return rho, 0


@kernel
def rho_estimate(rho, state):
    """The held spectral-radius estimate after the iteration ended in ``state`` (of
    :func:`power_update`): ``RHO_SAFETY`` times the last value, 0 if the difference
    vanished, -1 if it was not finite."""
    if state == 3:
        return -1.0
    if state == 2:
        return 0.0
    return RHO_SAFETY * rho


@kernel
def rkc_coefficients(s, out):
    """Fill ``out[j] = (mu, nu, mu~, gamma~, c)`` for j = 1..s (row 0: c = 0)."""
    w0 = 1.0 + EPS_DAMP / (s * s)
    # Chebyshev values and derivatives at w0, by recurrence, to s
    t0, t1 = 1.0, w0
    d0, d1 = 0.0, 1.0
    e0, e1 = 0.0, 0.0
    tj = np.empty(s + 1)
    dj = np.empty(s + 1)
    ej = np.empty(s + 1)
    tj[0], tj[1] = t0, t1
    dj[0], dj[1] = d0, d1
    ej[0], ej[1] = e0, e1
    for j in range(2, s + 1):
        tj[j] = 2.0 * w0 * tj[j - 1] - tj[j - 2]
        dj[j] = 2.0 * tj[j - 1] + 2.0 * w0 * dj[j - 1] - dj[j - 2]
        ej[j] = 4.0 * dj[j - 1] + 2.0 * w0 * ej[j - 1] - ej[j - 2]
    w1 = dj[s] / ej[s]
    b = np.empty(s + 1)
    for j in range(2, s + 1):
        b[j] = ej[j] / (dj[j] * dj[j])
    b[0] = b[2]
    b[1] = b[2]
    out[0, 4] = 0.0
    out[1, 0] = 0.0
    out[1, 1] = 0.0
    out[1, 2] = b[1] * w1
    out[1, 3] = 0.0
    out[1, 4] = b[1] * w1
    for j in range(2, s + 1):
        mu = 2.0 * w0 * b[j] / b[j - 1]
        nu = -b[j] / b[j - 2]
        mut = 2.0 * w1 * b[j] / b[j - 1]
        gam = -(1.0 - b[j - 1] * tj[j - 1]) * mut
        out[j, 0] = mu
        out[j, 1] = nu
        out[j, 2] = mut
        out[j, 3] = gam
        out[j, 4] = mu * out[j - 1, 4] + nu * out[j - 2, 4] + mut + gam


@kernel(inline="always")
def _accumulate(k, e, d, half, er, en, dr):
    """Add component k of an estimate e and of the displacement d to the sums of squares of
    the centre part (er), the director part (en) and the end displacement (dr)."""
    if k < 3:
        return er + e * e, en, dr + d * d
    return er, en + e * e, dr + (d * half) ** 2


@kernel(inline="always")
def _ratio(er, en, dr, half, atol, rtol):
    """The per-cell norm: ``max(|est_r|, |est_n| half) / (atol + rtol |displacement|)``."""
    return max(np.sqrt(er), np.sqrt(en) * half) / (atol + rtol * np.sqrt(dr))


@kernel(inline="always")
def error_ratio(y1, y0, f0, f1, h, half, atol, rtol):
    """One cell's error ratio of the embedded estimate
    ``est = [12 (y_0 - y_1) + 6 h (F(y_0) + F(y_1))] / 15`` (rows of 6: centre, raw
    director; ``half`` the half length at the end):
    ``max(|est_r|, |est_n| half) / (atol + rtol |displacement|)``, and the first
    component of y1 that is not finite (-1: none)."""
    er = 0.0
    en = 0.0
    dr = 0.0
    bad = -1
    for k in range(6):
        d = y1[k] - y0[k]
        er, en, dr = _accumulate(k, (-12.0 * d + 6.0 * h * (f0[k] + f1[k])) / 15.0, d, half,
                                 er, en, dr)
        if bad < 0 and not np.isfinite(y1[k]):
            bad = k
    return _ratio(er, en, dr, half, atol, rtol), bad


@kernel(inline="always")
def mismatch_ratio(v1, v0, y1, y0, h, half, atol, rtol):
    """One cell's ratio of ``est = h (v1 - v0) / 2`` (rows of 6, velocities) in the norm of
    :func:`error_ratio`, the displacement ``y1 - y0``: the end-state error that a change
    of the cell's velocity from v0 to v1, growing linearly over a step h, would give."""
    er = 0.0
    en = 0.0
    dr = 0.0
    for k in range(6):
        er, en, dr = _accumulate(k, 0.5 * h * (v1[k] - v0[k]), y1[k] - y0[k], half, er, en,
                                 dr)
    return _ratio(er, en, dr, half, atol, rtol)
