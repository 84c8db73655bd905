"""The Runge-Kutta-Fehlberg 4(5) stepper.

The stepper interface (every stepper of the engine has it)::

    status, err, h_next = step(st, h)

given the state ``st`` (:class:`.layout.State`) whose k1 (``st.work[0]``, the velocities
at the current state with the step's fixed noise ``st.noise``) is valid, and a step size
proposal ``h`` [s]: on ``ACCEPT`` the state (positions, directors, lengths) is advanced
in place by ``h``; ``err`` is the error ratio (<= 1 accepted), ``h_next`` the next
proposal.  ``REJECT``: error too large, the state is unchanged.  ``STALE``: a stage left
the region where the pair list is complete (:func:`.neighbours.list_covers`); the state
is unchanged and the driver rebuilds the list or shortens the step.  The driver owns
time, clipping at divisions and frame times, and the limits dt_min, dt_max.

Stages (Fehlberg's tableau): directors at the stages are normalised before the forces
are evaluated; the accepted n is renormalised.  Cylinder lengths grow analytically,
``l(t + τ) = (l(t) + 4R/3) e^{α τ} - 4R/3``, so they carry no integration error.

The error of a cell is ``max(|Δr|, |Δn| l/2)`` (the displacement error of its centre or
of its ends, µm, with Δ = y5 - y4) against ``atol + rtol |step displacement|``; the
step's error ratio is the largest over cells.  Step control: ``h_next = h * fac``,
``fac = min(5, max(0.2, 0.9 err^(-1/5)))`` (5 when err = 0) after an accepted step and
``max(0.2, 0.9 err^(-1/5))`` after a rejection.

All per-cell loops run in parallel (numba ``prange``); the only reduction, the largest
error ratio, is taken serially over a per-cell array, so the result does not depend on
the number of threads.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from .._jit import kernel
from .evaluation import evaluate
from .layout import C_ALPHA, P_ATOL, P_PARMIN, P_R, P_RTOL, S_ERR_CELL, S_ERR_WHAT, S_N
from .topology import grown_length

__all__ = ["rkf45_step", "step_error", "ACCEPT", "REJECT", "STALE"]

ACCEPT, REJECT, STALE = 0, 1, 2
# An accepted step whose last evaluation is not at its end state (rkc-mr's refinement;
# the driver treats it as ACCEPT, without reusing the end point's pair sums).
ACCEPT_REFINED = 3
# What failed, for a non-finite state.
WHAT_POSITION, WHAT_DIRECTOR = 0, 1

# Fehlberg's coefficients.
_C2, _C3, _C4, _C5, _C6 = 0.25, 0.375, 12.0 / 13.0, 1.0, 0.5
_A21 = 0.25
_A31, _A32 = 3.0 / 32.0, 9.0 / 32.0
_A41, _A42, _A43 = 1932.0 / 2197.0, -7200.0 / 2197.0, 7296.0 / 2197.0
_A51, _A52, _A53, _A54 = 439.0 / 216.0, -8.0, 3680.0 / 513.0, -845.0 / 4104.0
_A61, _A62, _A63, _A64, _A65 = -8.0 / 27.0, 2.0, -3544.0 / 2565.0, 1859.0 / 4104.0, -11.0 / 40.0
_B1, _B3, _B4, _B5, _B6 = 16.0 / 135.0, 6656.0 / 12825.0, 28561.0 / 56430.0, -9.0 / 50.0, 2.0 / 55.0
_E1, _E3, _E4, _E5, _E6 = 1.0 / 360.0, -128.0 / 4275.0, -2197.0 / 75240.0, 1.0 / 50.0, 2.0 / 55.0


@kernel
def _stage_cell(i, pos, dirn, length, cf, h, c, third, k1, k2, k3, k4, k5,
                a1, a2, a3, a4, a5, pos_s, dir_s, len_s):
    for k in range(3):
        pos_s[i, k] = pos[i, k] + h * (a1 * k1[i, k] + a2 * k2[i, k] + a3 * k3[i, k]
                                       + a4 * k4[i, k] + a5 * k5[i, k])
    nn = 0.0
    for k in range(3):
        q = dirn[i, k] + h * (a1 * k1[i, 3 + k] + a2 * k2[i, 3 + k] + a3 * k3[i, 3 + k]
                              + a4 * k4[i, 3 + k] + a5 * k5[i, 3 + k])
        dir_s[i, k] = q
        nn += q * q
    nn = 1.0 / np.sqrt(nn)
    for k in range(3):
        dir_s[i, k] *= nn
    len_s[i] = grown_length(length[i], cf[i, C_ALPHA] * c, h, third)


@kernel(parallel=True)
def _stage_state_par(pos, dirn, length, cf, n, h, c, R, k1, k2, k3, k4, k5,
                     a1, a2, a3, a4, a5, pos_s, dir_s, len_s):
    """The stage state y + h Σ a_j k_j (directors normalised, lengths exact at t + c h)."""
    third = 4.0 * R / 3.0
    for i in prange(n):
        _stage_cell(i, pos, dirn, length, cf, h, c, third, k1, k2, k3, k4, k5,
                    a1, a2, a3, a4, a5, pos_s, dir_s, len_s)


@kernel(lean=True)
def _stage_state_ser(pos, dirn, length, cf, n, h, c, R, k1, k2, k3, k4, k5,
                     a1, a2, a3, a4, a5, pos_s, dir_s, len_s):
    """The stage state y + h Σ a_j k_j (directors normalised, lengths exact at t + c h)."""
    third = 4.0 * R / 3.0
    for i in range(n):
        _stage_cell(i, pos, dirn, length, cf, h, c, third, k1, k2, k3, k4, k5,
                    a1, a2, a3, a4, a5, pos_s, dir_s, len_s)


@kernel
def _stage_state(pos, dirn, length, cf, n, h, c, R, k1, k2, k3, k4, k5,
                 a1, a2, a3, a4, a5, pos_s, dir_s, len_s, par):
    if par:
        _stage_state_par(pos, dirn, length, cf, n, h, c, R, k1, k2, k3, k4, k5,
                         a1, a2, a3, a4, a5, pos_s, dir_s, len_s)
    else:
        _stage_state_ser(pos, dirn, length, cf, n, h, c, R, k1, k2, k3, k4, k5,
                         a1, a2, a3, a4, a5, pos_s, dir_s, len_s)


@kernel
def _solution_cell(i, pos, dirn, length, cf, h, R, atol, rtol, k1, k3, k4, k5, k6, y_new,
                   err, what):
    half = 0.5 * (length[i] + 4.0 * R / 3.0) * np.exp(cf[i, C_ALPHA] * h) - 2.0 * R / 3.0
    er = 0.0
    en = 0.0
    dr = 0.0
    bad = -1.0
    for k in range(6):
        incr = h * (_B1 * k1[i, k] + _B3 * k3[i, k] + _B4 * k4[i, k] + _B5 * k5[i, k]
                    + _B6 * k6[i, k])
        e = h * (_E1 * k1[i, k] + _E3 * k3[i, k] + _E4 * k4[i, k] + _E5 * k5[i, k]
                 + _E6 * k6[i, k])
        if k < 3:
            y_new[i, k] = pos[i, k] + incr
            er += e * e
            dr += incr * incr
        else:
            y_new[i, k] = dirn[i, k - 3] + incr
            en += e * e
            dr += (incr * half) ** 2
        if not np.isfinite(y_new[i, k]) and bad < 0.0:
            bad = WHAT_POSITION if k < 3 else WHAT_DIRECTOR
    err[i] = max(np.sqrt(er), np.sqrt(en) * half) / (atol + rtol * np.sqrt(dr))
    what[i] = bad


@kernel(parallel=True)
def _solution_par(pos, dirn, length, cf, n, h, R, atol, rtol, k1, k3, k4, k5, k6, y_new, err,
                  what):
    """5th-order solution into ``y_new`` and each cell's error ratio into ``err``;
    ``what[i]`` = -1, or what was first non-finite."""
    for i in prange(n):
        _solution_cell(i, pos, dirn, length, cf, h, R, atol, rtol, k1, k3, k4, k5, k6,
                       y_new, err, what)


@kernel(lean=True)
def _solution_ser(pos, dirn, length, cf, n, h, R, atol, rtol, k1, k3, k4, k5, k6, y_new, err,
                  what):
    """5th-order solution into ``y_new`` and each cell's error ratio into ``err``;
    ``what[i]`` = -1, or what was first non-finite."""
    for i in range(n):
        _solution_cell(i, pos, dirn, length, cf, h, R, atol, rtol, k1, k3, k4, k5, k6,
                       y_new, err, what)


@kernel
def _solution(pos, dirn, length, cf, n, h, R, atol, rtol, k1, k3, k4, k5, k6, y_new, err,
              what, par):
    if par:
        _solution_par(pos, dirn, length, cf, n, h, R, atol, rtol, k1, k3, k4, k5, k6, y_new,
                      err, what)
    else:
        _solution_ser(pos, dirn, length, cf, n, h, R, atol, rtol, k1, k3, k4, k5, k6, y_new,
                      err, what)


@kernel
def _accept_cell(i, pos, dirn, length, cf, h, third, y_new):
    nn = 0.0
    for k in range(3):
        pos[i, k] = y_new[i, k]
        nn += y_new[i, 3 + k] ** 2
    nn = 1.0 / np.sqrt(nn)
    for k in range(3):
        dirn[i, k] = y_new[i, 3 + k] * nn
    length[i] = grown_length(length[i], cf[i, C_ALPHA], h, third)


@kernel(parallel=True)
def _accept_par(pos, dirn, length, cf, n, h, R, y_new):
    third = 4.0 * R / 3.0
    for i in prange(n):
        _accept_cell(i, pos, dirn, length, cf, h, third, y_new)


@kernel(lean=True)
def _accept_ser(pos, dirn, length, cf, n, h, R, y_new):
    third = 4.0 * R / 3.0
    for i in range(n):
        _accept_cell(i, pos, dirn, length, cf, h, third, y_new)


@kernel
def _accept(pos, dirn, length, cf, n, h, R, y_new, par):
    if par:
        _accept_par(pos, dirn, length, cf, n, h, R, y_new)
    else:
        _accept_ser(pos, dirn, length, cf, n, h, R, y_new)


@kernel
def step_error(cell_err, what, n):
    """The step's error ratio, the largest of the cells' (serially, so the result does not
    depend on the thread count), and the first cell with a non-finite state and what was
    non-finite (-1, 0 if none); a non-finite state gives the ratio 1e10 (a rejection)."""
    err = 0.0
    bad = -1
    bad_what = 0
    for i in range(n):
        if cell_err[i] > err:
            err = cell_err[i]
        if bad < 0 and what[i] >= 0.0:
            bad = i
            bad_what = int(what[i])
    if bad >= 0 or not np.isfinite(err):
        err = 1.0e10
    return err, bad, bad_what


@kernel
def rkf45_step(st, h):
    """One RKF45 trial step of size ``h`` (module docstring for the interface)."""
    n = st.ist[S_N]
    R = st.prm[P_R]
    work = st.work
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    k5 = work[4]
    k6 = work[5]
    pos_s = st.stage_pos
    dir_s = st.stage_dir
    len_s = st.stage_len
    y_new = work[8]
    diag_s = work[9]
    pos, dirn, length, cf = st.pos, st.dirn, st.length, st.cf
    zero = 0.0
    par = n >= st.prm[P_PARMIN]
    _stage_state(pos, dirn, length, cf, n, h, _C2, R, k1, k1, k1, k1, k1,
                 _A21, zero, zero, zero, zero, pos_s, dir_s, len_s, par)
    if not evaluate(st, pos_s, dir_s, len_s, k2, diag_s):
        return STALE, np.inf, h
    _stage_state(pos, dirn, length, cf, n, h, _C3, R, k1, k2, k1, k1, k1,
                 _A31, _A32, zero, zero, zero, pos_s, dir_s, len_s, par)
    if not evaluate(st, pos_s, dir_s, len_s, k3, diag_s):
        return STALE, np.inf, h
    _stage_state(pos, dirn, length, cf, n, h, _C4, R, k1, k2, k3, k1, k1,
                 _A41, _A42, _A43, zero, zero, pos_s, dir_s, len_s, par)
    if not evaluate(st, pos_s, dir_s, len_s, k4, diag_s):
        return STALE, np.inf, h
    _stage_state(pos, dirn, length, cf, n, h, _C5, R, k1, k2, k3, k4, k1,
                 _A51, _A52, _A53, _A54, zero, pos_s, dir_s, len_s, par)
    if not evaluate(st, pos_s, dir_s, len_s, k5, diag_s):
        return STALE, np.inf, h
    _stage_state(pos, dirn, length, cf, n, h, _C6, R, k1, k2, k3, k4, k5,
                 _A61, _A62, _A63, _A64, _A65, pos_s, dir_s, len_s, par)
    if not evaluate(st, pos_s, dir_s, len_s, k6, diag_s):
        return STALE, np.inf, h
    cell_err = st.cell_buf[:, 7]
    what = st.cell_buf[:, 6]
    _solution(pos, dirn, length, cf, n, h, R, st.prm[P_ATOL], st.prm[P_RTOL], k1, k3, k4, k5,
              k6, y_new, cell_err, what, par)
    err, bad, bad_what = step_error(cell_err, what, n)
    if err <= 1.0:
        _accept(pos, dirn, length, cf, n, h, R, y_new, par)
        fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** -0.2))
        return ACCEPT, err, h * fac
    st.ist[S_ERR_CELL] = bad
    st.ist[S_ERR_WHAT] = bad_what
    return REJECT, err, h * max(0.2, 0.9 * err ** -0.2)
