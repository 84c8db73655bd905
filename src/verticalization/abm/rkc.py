"""The second-order Runge-Kutta-Chebyshev stepper (``integrator = "rkc"``).

Why: the engine's dynamics is overdamped (velocities = a symmetric positive-definite
mobility times minus the energy gradient), so its Jacobian has real, non-positive
eigenvalues, and late in a run a few local modes (a cell's surface spring, the tilt of a
squeezed vertical cell under the ambient drag) reach -30/s in quasi-3D and -350/s in full
3D.  RKF45's real stability interval is about [-3, 0] in units of 1/h, so those modes set
its step (0.1-0.2 s in quasi-3D, 0.01 s in 3D) far below what the accuracy asks for.  A
Chebyshev method with s stages is stable on [-0.65 s², 0]: the stages grow like the
square root of the stiffness, with no linear solve and no Jacobian.

The method (s >= 2 stages, damping eps = 2/13; T_j the Chebyshev polynomials)::

    w0 = 1 + eps/s²,  w1 = T_s'(w0) / T_s''(w0),
    b_j = T_j''(w0) / T_j'(w0)²  (j >= 2),  b_0 = b_1 = b_2,  a_j = 1 - b_j T_j(w0)
    Y_0 = y_n,   Y_1 = Y_0 + mu~_1 h F(Y_0),   mu~_1 = b_1 w1
    Y_j = (1 - mu_j - nu_j) Y_0 + mu_j Y_{j-1} + nu_j Y_{j-2}
          + mu~_j h F(Y_{j-1}) + gamma~_j h F(Y_0),                      j = 2..s
    mu_j = 2 w0 b_j / b_{j-1},  nu_j = -b_j / b_{j-2},  mu~_j = 2 w1 b_j / b_{j-1},
    gamma~_j = -a_{j-1} mu~_j,       y_{n+1} = Y_s.

Stage Y_j belongs to the time t + c_j h with c_0 = 0, c_1 = mu~_1,
``c_j = mu_j c_{j-1} + nu_j c_{j-2} + mu~_j + gamma~_j`` (what the recurrence gives for
y' = 1; c_s = 1): cylinder lengths are evaluated there exactly,
``l(t + c h) = (l + 4R/3) e^{alpha c h} - 4R/3``, as in RKF45, so they carry no
integration error.  Directors enter the recurrence as the raw combination and are
normalised only where the forces are evaluated (and on acceptance).

Error estimate (second order; one extra evaluation at the end point, with the step's
noise)::

    est = [12 (y_n - y_{n+1}) + 6 h (F(y_n) + F(y_{n+1}))] / 15

per cell as in RKF45: ``max(|est_r|, |est_n| l/2) / (atol + rtol |displacement|)``, the
step's error ratio the largest over cells.  Step control: after a rejection
``h_next = h max(0.1, 0.8 err^(-1/3))``; after an accepted step the smaller of that and
Gustafsson's predictive proposal, which also uses the last accepted step (h_old, err_old;
slots ``accepted_dt``, ``accepted_error``, so that a resume keeps them)::

    h_next = h min(10, max(0.1, min(0.8 err^(-1/3), 0.8 (h / h_old) err_old^(1/3) / err^(2/3))))

(10 after an error-free step; the standard factor alone before the first accepted step, or
after a resume from a checkpoint without the slots; err_old is floored at 1e-10.  RADAU5
floors it at 1e-2, which would keep a quiet step from cutting the next one below the
standard proposal; that variant is not measured here.)

The predictive factor sees a rising error coming and shortens the step before it is
rejected: in ``paper-3d`` to 4 h (seeds 1-3) the rejections fall from 9 % to 6 % of the
steps; over ten seeds of the quasi-3D standard run the evaluations fall by 4 % at atol 1e-6
and 6 % at 1e-5 (docs/performance.md).

Stage count: s = 1 + floor(sqrt(1 + 1.54 h rho)) (so that 0.65 s² >= h rho, at least 2,
at most ``S_MAX``; a step that would need more is refused with a shorter proposal),
where rho is an upper estimate of the spectral radius of the Jacobian: a nonlinear power
iteration ``v <- F(y + d v/|v|) - F(y)`` (at most 20 evaluations, to 1 % relative
change, times 1.2), started from F(y_n) with its director parts projected off the
directors.  It is refreshed every ``RHO_EVERY`` accepted steps and after every rejection;
rho and its age live in the integrator's state slots, so a checkpoint resumes bit for bit.

Every per-cell loop runs serially or in parallel (``parallel_min``) with the same bits;
norms are taken serially over per-cell arrays.

``integrator = "rkc-mr"`` runs the same common step; a finite trial whose error ratio
exceeds 1 is handed to :func:`.multirate.refine`, which integrates the failing cells and
their partners again with substeps and accepts the step if it can (status ``ACCEPT_REFINED``:
the end evaluation is then not at the end state of the refined cells and of their
partners, whose pair sums the halo check of :func:`.multirate.refine` assembles again, so
that the next k1 reuses them as after a plain step; the error it returns, and keeps as
``accepted_error``, is the quantile error the next step aims at, not the step's largest).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .._jit import kernel
from .chebyshev import (EPS_DAMP, RHO_ITER, RHO_SAFETY, error_ratio, power_update,
                        rho_estimate, rkc_coefficients, stage_count)
from .evaluation import evaluate
from .layout import (C_ALPHA, I_STIFF, P_ATOL, P_INTEGRATOR, P_PARMIN, P_R, P_RTOL,
                     R_EACC, R_HACC, R_RHO, R_RHO_SLOW, S_ERR_CELL, S_ERR_WHAT, S_N,
                     S_RHO_AGE, S_SPLIT, S_STIFF_EST)
from .multirate import MR_GROWTH, MR_SHARE, NOT_COVERED, REFINED, refine
from .topology import grown_length
from .rkf45 import (ACCEPT, ACCEPT_REFINED, REJECT, STALE, WHAT_DIRECTOR, WHAT_POSITION,
                    step_error)

__all__ = ["rkc_step", "rkc_coefficients", "stage_count", "spectral_radius", "choose_stiff",
           "RHO_SAFETY", "EPS_DAMP",
           "S_MAX", "RHO_EVERY"]

S_MAX = 250             # most stages of one step
RHO_EVERY = 25          # accepted steps between spectral-radius estimates
STIFF_SHARE = 0.01      # rkc-ms: largest share of the colony in the stiff set
STIFF_PICK = 8          # rkc-ms: most cells taken from one mode estimate
STIFF_MIN_SHARE = 0.01  # rkc-ms: least share of the mode's norm² a cell taken carries
STIFF_ROUNDS = 6        # rkc-ms: most masked power iterations per estimate
STIFF_RESET = 8         # rkc-ms: the set is emptied every this many estimates
STIFF_GAIN = 1.5        # rkc-ms: split only when the others' radius is this much lower
STIFF_MARK = 1.0 + 1e-9  # rkc-ms: the error ratio a stiff cell gets in the common step


@kernel
def _eval_cell(i, y, length, cf, c, h, third, pos_s, dir_s, len_s):
    nn = 0.0
    for k in range(3):
        pos_s[i, k] = y[i, k]
        nn += y[i, 3 + k] * y[i, 3 + k]
    nn = 1.0 / np.sqrt(nn)
    for k in range(3):
        dir_s[i, k] = y[i, 3 + k] * nn
    len_s[i] = grown_length(length[i], cf[i, C_ALPHA] * c, h, third)


@kernel(parallel=True)
def _eval_state_par(y, length, cf, n, c, h, R, pos_s, dir_s, len_s):
    third = 4.0 * R / 3.0
    for i in prange(n):
        _eval_cell(i, y, length, cf, c, h, third, pos_s, dir_s, len_s)


@kernel(lean=True)
def _eval_state_ser(y, length, cf, n, c, h, R, pos_s, dir_s, len_s):
    third = 4.0 * R / 3.0
    for i in range(n):
        _eval_cell(i, y, length, cf, c, h, third, pos_s, dir_s, len_s)


@kernel
def _eval_state(y, length, cf, n, c, h, R, pos_s, dir_s, len_s, par):
    """The state at which a stage is evaluated: y's centres, its directors normalised, the
    lengths exact at t + c h."""
    if par:
        _eval_state_par(y, length, cf, n, c, h, R, pos_s, dir_s, len_s)
    else:
        _eval_state_ser(y, length, cf, n, c, h, R, pos_s, dir_s, len_s)


@kernel
def _stage_cell(i, y0, y1, y2, f1, f0, a0, mu, nu, mut, gam, h, out):
    for k in range(6):
        out[i, k] = (a0 * y0[i, k] + mu * y1[i, k] + nu * y2[i, k]
                     + h * (mut * f1[i, k] + gam * f0[i, k]))


@kernel(parallel=True)
def _stage_par(y0, y1, y2, f1, f0, n, a0, mu, nu, mut, gam, h, out):
    for i in prange(n):
        _stage_cell(i, y0, y1, y2, f1, f0, a0, mu, nu, mut, gam, h, out)


@kernel(lean=True)
def _stage_ser(y0, y1, y2, f1, f0, n, a0, mu, nu, mut, gam, h, out):
    for i in range(n):
        _stage_cell(i, y0, y1, y2, f1, f0, a0, mu, nu, mut, gam, h, out)


@kernel
def _stage(y0, y1, y2, f1, f0, n, a0, mu, nu, mut, gam, h, out, par):
    """``out = a0 y0 + mu y1 + nu y2 + h (mut f1 + gam f0)`` (6 columns per cell)."""
    if par:
        _stage_par(y0, y1, y2, f1, f0, n, a0, mu, nu, mut, gam, h, out)
    else:
        _stage_ser(y0, y1, y2, f1, f0, n, a0, mu, nu, mut, gam, h, out)


@kernel
def _error_cell(i, y0, ys, f0, fs, length, cf, h, R, atol, rtol, err, what):
    half = 0.5 * (length[i] + 4.0 * R / 3.0) * np.exp(cf[i, C_ALPHA] * h) - 2.0 * R / 3.0
    err[i], bad = error_ratio(ys[i], y0[i], f0[i], fs[i], h, half, atol, rtol)
    what[i] = -1.0 if bad < 0 else (WHAT_POSITION if bad < 3 else WHAT_DIRECTOR)


@kernel(parallel=True)
def _error_par(y0, ys, f0, fs, length, cf, n, h, R, atol, rtol, err, what):
    for i in prange(n):
        _error_cell(i, y0, ys, f0, fs, length, cf, h, R, atol, rtol, err, what)


@kernel(lean=True)
def _error_ser(y0, ys, f0, fs, length, cf, n, h, R, atol, rtol, err, what):
    for i in range(n):
        _error_cell(i, y0, ys, f0, fs, length, cf, h, R, atol, rtol, err, what)


@kernel
def _error(y0, ys, f0, fs, length, cf, n, h, R, atol, rtol, err, what, par):
    """Each cell's error ratio of the embedded estimate into ``err``; ``what[i]``: -1 or
    what was first non-finite."""
    if par:
        _error_par(y0, ys, f0, fs, length, cf, n, h, R, atol, rtol, err, what)
    else:
        _error_ser(y0, ys, f0, fs, length, cf, n, h, R, atol, rtol, err, what)


@kernel
def _project(v, dirn, n):
    """Remove from each cell's director rows of ``v`` their component along the director."""
    for i in range(n):
        d = v[i, 3] * dirn[i, 0] + v[i, 4] * dirn[i, 1] + v[i, 5] * dirn[i, 2]
        for k in range(3):
            v[i, 3 + k] -= d * dirn[i, k]


@kernel
def _norm(v, n):
    s = 0.0
    for i in range(n):
        for k in range(6):
            s += v[i, k] * v[i, k]
    return np.sqrt(s)


@kernel
def _zero_stiff(v, ci, n):
    """Zero the rows of the cells of the stiff set (rkc-ms)."""
    for i in range(n):
        if ci[i, I_STIFF] != 0:
            for k in range(6):
                v[i, k] = 0.0


@kernel
def _perturbed(st, v, scale, n, par):
    """Evaluate F at ``y_n + scale v`` into ``work[5]``; False if the list does not cover it."""
    yp = st.work[3]
    for i in range(n):
        for k in range(3):
            yp[i, k] = st.pos[i, k] + scale * v[i, k]
            yp[i, 3 + k] = st.dirn[i, k] + scale * v[i, 3 + k]
    _eval_state(yp, st.length, st.cf, n, 0.0, 0.0, st.prm[P_R], st.stage_pos, st.stage_dir,
                st.stage_len, par)
    return evaluate(st, st.stage_pos, st.stage_dir, st.stage_len, st.work[5], st.work[9])


@kernel
def _difference_scale(st, n):
    """The perturbation size of the difference quotients: sqrt(eps) max(1, |y_n|)."""
    ynorm = 0.0
    for i in range(n):
        for k in range(3):
            ynorm += st.pos[i, k] ** 2 + st.dirn[i, k] ** 2
    return math.sqrt(2.2e-16) * max(1.0, math.sqrt(ynorm))


@kernel
def _power_iteration(st, masked, warm):
    """Upper estimate of the spectral radius of dF/dy at the current state (1/s); with
    ``masked``, of the principal block of the cells outside the stiff set (those held at
    y_n).  The iteration starts from k1 = F(y_n), or with ``warm`` from the mode estimate
    that ``work[4]`` holds, and leaves its mode estimate there.  -1 if a perturbed state
    left the region the pair list covers."""
    n = st.ist[S_N]
    par = n >= st.prm[P_PARMIN]
    work = st.work
    f0 = work[0]
    v = work[4]
    fv = work[5]
    delta = _difference_scale(st, n)
    if not warm:
        for i in range(n):
            for k in range(6):
                v[i, k] = f0[i, k]
    _project(v, st.dirn, n)
    if masked:
        _zero_stiff(v, st.ci, n)
    vn = _norm(v, n)
    if not vn > 0.0 or not np.isfinite(vn):
        for i in range(n):
            for k in range(6):
                v[i, k] = 1.0 if (i + k) % 2 == 0 else -1.0
        _project(v, st.dirn, n)
        if masked:
            _zero_stiff(v, st.ci, n)
        vn = _norm(v, n)
    rho = 0.0
    state = 0
    for it in range(RHO_ITER):
        if not _perturbed(st, v, delta / vn, n, par):
            return -1.0
        for i in range(n):
            for k in range(6):
                v[i, k] = fv[i, k] - f0[i, k]
        _project(v, st.dirn, n)
        if masked:
            _zero_stiff(v, st.ci, n)
        vn = _norm(v, n)
        rho, state = power_update(vn, delta, rho, it)
        if state != 0:
            break
    return rho_estimate(rho, state)


@kernel
def spectral_radius(st):
    """Upper estimate of the spectral radius of the Jacobian dF/dy at the current state
    (1/s), from a nonlinear power iteration on k1 = F(y_n); -1 if a perturbed state left
    the region the pair list covers."""
    return _power_iteration(st, False, False)


@kernel
def _take_carriers(st, v, n, room):
    """Add to the stiff set the cells that carry the largest shares of the mode estimate
    ``v`` (share |v_i|² / |v|² at least ``STIFF_MIN_SHARE``, at most ``STIFF_PICK`` and
    ``room`` cells, not yet in the set); the number added."""
    share = np.zeros(n)
    total = 0.0
    for i in range(n):
        if st.ci[i, I_STIFF] == 0:
            for k in range(6):
                share[i] += v[i, k] * v[i, k]
            total += share[i]
    if not total > 0.0:
        return 0
    order = np.argsort(-share)
    added = 0
    for r in range(min(STIFF_PICK, room, n)):
        i = order[r]
        if not share[i] >= STIFF_MIN_SHARE * total:
            break
        st.ci[i, I_STIFF] = 1
        added += 1
    return added


@kernel
def choose_stiff(st, rho):
    """rkc-ms: update the stiff set and return the spectral radius of the other cells'
    principal block (1/s; -1 if a perturbed state left the list's region).

    Greedy on the dominant mode: after the full power iteration (``rho``, its mode in
    ``work[4]``), or the masked one of the set kept from the last estimate, the cells that
    carry the mode (:func:`_take_carriers`) join the set and the masked iteration runs
    again, at most ``STIFF_ROUNDS`` times per estimate, until a round does not lower the
    radius (its cells stay in the set) or the set is full; the set
    holds at most ``STIFF_SHARE`` of the colony and is emptied every ``STIFF_RESET``-th
    estimate (cells that have stopped being stiff leave it).  When the other cells'
    radius is not at least ``STIFF_GAIN`` times below ``rho``, the set is emptied and
    ``rho`` returned: plain rkc-mr."""
    n = st.ist[S_N]
    st.ist[S_STIFF_EST] += 1
    count = 0
    for i in range(n):
        if st.ist[S_STIFF_EST] % STIFF_RESET == 0:
            st.ci[i, I_STIFF] = 0
        count += st.ci[i, I_STIFF]
    kmax = max(1, int(STIFF_SHARE * n))
    slow = rho
    if count > 0:
        slow = _power_iteration(st, True, False)
        if slow < 0.0:
            return -1.0
    for r in range(STIFF_ROUNDS):
        added = _take_carriers(st, st.work[4], n, kmax - count)
        if added == 0:
            break
        new = _power_iteration(st, True, True)
        if new < 0.0:
            return -1.0
        count += added
        improved = new < slow
        slow = new
        if not improved:
            break
    if not slow * STIFF_GAIN < rho or _with_partners(st, n) > 0.5 * MR_SHARE * n:
        for i in range(n):
            st.ci[i, I_STIFF] = 0
        return rho
    return slow


@kernel
def _with_partners(st, n):
    """The number of cells in the stiff set or listed partners of one (the fast set the
    stiff set alone makes; a small colony cannot hold one within MR_SHARE)."""
    seen = np.zeros(n, dtype=np.bool_)
    count = 0
    for i in range(n):
        if st.ci[i, I_STIFF] != 0:
            if not seen[i]:
                seen[i] = True
                count += 1
            for q in range(st.pair_start[i], st.pair_start[i + 1]):
                e = st.pair_entry[q]
                j = st.pairs[e >> 1, 1] if e & 1 == 0 else st.pairs[e >> 1, 0]
                if not seen[j]:
                    seen[j] = True
                    count += 1
    return count


@kernel
def _hold_stiff(st, fj, f0, n):
    """rkc-ms: the stiff cells' stage derivatives are F(y_n): their stages lie on the Euler
    path y_n + c_j h F(y_n) (the recurrence is exact for a constant F)."""
    for i in range(n):
        if st.ci[i, I_STIFF] != 0:
            for k in range(6):
                fj[i, k] = f0[i, k]


@kernel
def _mark_stiff(st, cell_err, n):
    """rkc-ms: every stiff cell fails the common step, so that it is refined."""
    for i in range(n):
        if st.ci[i, I_STIFF] != 0 and not cell_err[i] > STIFF_MARK:
            cell_err[i] = STIFF_MARK


@kernel
def rkc_step(st, h):
    """One RKC trial step of size ``h`` (the stepper interface of :mod:`.rkf45`)."""
    n = st.ist[S_N]
    R = st.prm[P_R]
    par = n >= st.prm[P_PARMIN]
    rst, ist = st.rst, st.ist
    which = int(st.prm[P_INTEGRATOR])
    split = which == 3
    if ist[S_RHO_AGE] <= 0 or not rst[R_RHO] >= 0.0 or (split and not rst[R_RHO_SLOW] > 0.0):
        rho = spectral_radius(st)
        if rho < 0.0:
            return STALE, np.inf, h
        rst[R_RHO] = rho
        if split:
            slow = choose_stiff(st, rho)
            if slow < 0.0:
                return STALE, np.inf, h
            rst[R_RHO_SLOW] = max(slow, 1e-300)
        ist[S_RHO_AGE] = RHO_EVERY
    rho = rst[R_RHO]
    rho_c = rst[R_RHO_SLOW] if split else rho   # the common step's stages
    s = stage_count(h, rho_c)
    if s > S_MAX:
        # the step would need more stages than allowed: propose the longest that does not
        ist[S_ERR_CELL] = -1
        return REJECT, np.inf, 0.95 * 0.65 * (S_MAX - 1) ** 2 / rho_c
    work = st.work
    f0 = work[0]
    fj = work[4]
    fs = work[5]
    pos_s = st.stage_pos
    dir_s = st.stage_dir
    len_s = st.stage_len
    y0 = work[8]
    coef = np.empty((s + 1, 5))
    rkc_coefficients(s, coef)
    for i in range(n):
        for k in range(3):
            y0[i, k] = st.pos[i, k]
            y0[i, 3 + k] = st.dirn[i, k]
    # Y_1 = Y_0 + mu~_1 h F0 into buffer 1; buffers 1..3 rotate (j-2, j-1, j)
    _stage(y0, y0, y0, f0, f0, n, 1.0, 0.0, 0.0, coef[1, 2], 0.0, h, work[1], par)
    i_m2, i_m1, i_new = 8, 1, 2   # Y_0 lives in work[8]
    for j in range(2, s + 1):
        _eval_state(work[i_m1], st.length, st.cf, n, coef[j - 1, 4], h, R, pos_s, dir_s,
                    len_s, par)
        if not evaluate(st, pos_s, dir_s, len_s, fj, work[9]):
            return STALE, np.inf, h
        if split:
            _hold_stiff(st, fj, f0, n)
        mu, nu, mut, gam = coef[j, 0], coef[j, 1], coef[j, 2], coef[j, 3]
        _stage(y0, work[i_m1], work[i_m2], fj, f0, n, 1.0 - mu - nu, mu, nu, mut, gam, h,
               work[i_new], par)
        i_m2, i_m1 = i_m1, i_new
        i_new = 6 - i_m1 - i_m2     # the one of buffers 1, 2, 3 not in use
    ys = work[i_m1]
    _eval_state(ys, st.length, st.cf, n, 1.0, h, R, pos_s, dir_s, len_s, par)
    if not evaluate(st, pos_s, dir_s, len_s, fs, work[9]):
        return STALE, np.inf, h
    cell_err = st.cell_buf[:, 7]
    what = st.cell_buf[:, 6]
    _error(y0, ys, f0, fs, st.length, st.cf, n, h, R, st.prm[P_ATOL], st.prm[P_RTOL],
           cell_err, what, par)
    if split:
        _mark_stiff(st, cell_err, n)
    err, bad, bad_what = step_error(cell_err, what, n)
    refined = False
    aim = err
    if err > 1.0 and bad < 0 and which >= 2:
        # rkc-mr: integrate the failing cells and their partners again (.multirate; it
        # leaves the stage buffers y0, ys, f0, fs as they are)
        code, value = refine(st, h, y0, ys, f0, fs, cell_err)
        if code == NOT_COVERED:
            return STALE, np.inf, h
        if code == REFINED:
            refined = True
            err = value
        else:
            aim = value
    if err <= 1.0:
        third = 4.0 * R / 3.0
        for i in range(n):
            for k in range(3):
                st.pos[i, k] = pos_s[i, k]
                st.dirn[i, k] = dir_s[i, k]
            st.length[i] = grown_length(st.length[i], st.cf[i, C_ALPHA], h, third)
        ist[S_RHO_AGE] -= 1
        fac = 10.0 if err == 0.0 else 0.8 * err ** (-1.0 / 3.0)
        h_old = rst[R_HACC]
        e_old = rst[R_EACC]
        if h_old > 0.0 and e_old > 0.0 and err > 0.0:
            pred = 0.8 * (h / h_old) * e_old ** (1.0 / 3.0) / err ** (2.0 / 3.0)
            fac = min(fac, pred)
        rst[R_HACC] = h
        rst[R_EACC] = max(err, 1e-10)
        if split and rho_c < rho:
            ist[S_SPLIT] += 1
        if refined:
            return ACCEPT_REFINED, err, h * min(MR_GROWTH, max(0.1, fac))
        return ACCEPT, err, h * min(10.0, max(0.1, fac))
    if ist[S_RHO_AGE] < RHO_EVERY:
        ist[S_RHO_AGE] = 0  # re-estimate rho before the retry (unless made at this state)
    ist[S_ERR_CELL] = bad
    ist[S_ERR_WHAT] = bad_what
    # rkc-mr, a fast set too large: aim at the error of the MR_QUANTILE share if it fails
    aim = aim if 1.0 < aim < err else err
    return REJECT, err, h * max(0.1, 0.8 * aim ** (-1.0 / 3.0))
