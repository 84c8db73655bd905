"""The compiled step loop: adaptive Runge-Kutta-Fehlberg 4(5) with growth,
division, quasi-3D removal and the online event tables.

One call of :func:`advance` runs, without returning to Python, the loop

    repeat
        divide every cell whose division time has come            (exact length)
        remove every cell that has lost surface contact          (quasi-3D only)
        if t == t_end: return DONE
        rebuild the Verlet list if any end point moved > 0.45 skin
        if the state is new: draw the step's noise, evaluate k1 (forces at the
            accepted state), update every cell's peak in-plane force and log
            reorientation events (|n_z| first above 0.25)
        h = min(dt, t_end - t, next division time - t)
        five more stages; 5th-order solution y5, error |y5 - y4|
        if error <= 1: accept (renormalise n, grow l exactly), dt *= factor
        else: reject, dt *= factor (< 1); fail below dt_min

and returns early with a status code when Python has to act (grow the cell
arrays, grow the pair buffer, flush full event buffers) or an error occurred.

The state is (r, n) per cell; cylinder lengths grow analytically,
l(t + τ) = (l(t) + 4R/3) e^{α τ} - 4R/3 (Supplementary "Cell model"), so they carry
no integration error and division happens exactly at l = 2 l0 + 2R because
steps are clipped to the next division time.  Directors at the stages are
normalised before the forces are evaluated; the accepted n is renormalised.

The error of a cell is max(|Δr|, |Δn| l/2): the displacement error of its
centre or of its ends, in µm, against ``atol + rtol |step displacement|``.
The noise (Methods: 1e-8 E0 R² on F_r, 1e-8 E0 R³ on F_n) is drawn once per
accepted state and held through the stages and any retries of that step,
together with any external generalized force a user applied to the cell
(per-cell columns ``C_EXT``; zero for newborn cells).
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel
from ..shapes import footprint_perimeter
from .forces import (P_ALPHA, P_ALPHA_SD, P_ATOL, P_DTMAX, P_DTMIN, P_L0, P_LDIV, P_NOISE_F,
                     P_NOISE_T, P_QUASI3D, P_R, P_RTOL, P_SKIN, velocities)
from .neighbours import build_pairs, max_end_displacement
from .rng import normal

# Status codes returned by advance().
DONE, NEED_CAPACITY, NEED_PAIRS, FLUSH_EVENTS, ERR_STEP, ERR_NAN = 0, 1, 2, 3, 4, 5

# Integer state slots.
S_N, S_NEXT_ID, S_REBUILD, S_K1, S_NPAIRS = 0, 1, 2, 3, 4
S_STEPS, S_REJECTED, S_EVALS, S_REBUILDS = 5, 6, 7, 8
S_NDIV, S_NREM, S_NREO, S_ERR_CELL, S_ERR_WHAT = 9, 10, 11, 12, 13
N_ISTATE = 14
# Real state slots.
R_T, R_DT, R_ERR = 0, 1, 2
N_RSTATE = 3
# Columns of the per-cell float table.
C_ALPHA, C_BIRTH, C_TDIV, C_PK_F, C_PK_T = 0, 1, 2, 3, 4
C_PK_X, C_PK_L, C_PK_P, C_PK_TAU, C_PK_NZ = 5, 8, 9, 10, 11
C_EXT = 12    # 6 columns: external F_r [pN] and F_n [pN µm], held fixed per step
N_CF = 18
# Columns of the per-cell int table.
I_ID, I_PARENT, I_REORIENTED = 0, 1, 2
N_CI = 3
BORN_TILTED = 2  # value of I_REORIENTED for a cell born with |n_z| > 0.25
# Widths of the event rows.
EV_DIV = 10   # time, parent, child_a, child_b, position (3), director (3)
EV_REM = 9    # time, id, position (3), director (3), length
EV_REO = 11   # id, time, position (3), length, force, pressure, torque, nz, time_vertical
# What failed, for ERR_NAN.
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
def division_delay(length, alpha, R, l_div):
    """Time for a cell of cylinder length ``length`` to reach ``l_div`` [s]."""
    c = 4.0 * R / 3.0
    return np.log((l_div + c) / (length + c)) / alpha


@kernel
def draw_growth_rate(rng, mean, sd):
    """A growth rate from N(mean, sd²), redrawn until positive."""
    while True:
        a = mean + sd * normal(rng)
        if a > 0.0:
            return a


@kernel
def _stage_state(pos, dirn, length, cf, n, h, c, R, k1, k2, k3, k4, k5,
                 a1, a2, a3, a4, a5, pos_s, dir_s, len_s):
    third = 4.0 * R / 3.0
    for i in range(n):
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
        len_s[i] = (length[i] + third) * np.exp(cf[i, C_ALPHA] * c * h) - third


@kernel
def _copy_cell(dst, src, pos, dirn, length, cf, ci, ref_pos, ref_dir, ref_len):
    for k in range(3):
        pos[dst, k] = pos[src, k]
        dirn[dst, k] = dirn[src, k]
        ref_pos[dst, k] = ref_pos[src, k]
        ref_dir[dst, k] = ref_dir[src, k]
    length[dst] = length[src]
    ref_len[dst] = ref_len[src]
    for k in range(cf.shape[1]):
        cf[dst, k] = cf[src, k]
    for k in range(ci.shape[1]):
        ci[dst, k] = ci[src, k]


@kernel
def init_cell(i, cid, parent, t, l, alpha, cf, ci, length, R, l_div):
    """Fill the bookkeeping of a newborn cell in slot ``i``."""
    length[i] = l
    cf[i, C_ALPHA] = alpha
    cf[i, C_BIRTH] = t
    cf[i, C_TDIV] = t + division_delay(l, alpha, R, l_div)
    cf[i, C_PK_F] = -1.0
    for k in range(C_PK_T, N_CF):
        if k != C_PK_F:
            cf[i, k] = 0.0
    ci[i, I_ID] = cid
    ci[i, I_PARENT] = parent
    ci[i, I_REORIENTED] = 0


@kernel
def _topology(pos, dirn, length, cf, ci, ref_pos, ref_dir, ref_len, ist, rst, prm, rng,
              ev_div, ev_rem):
    """Divisions and removals due at the current time; returns a status code."""
    t = rst[R_T]
    R = prm[P_R]
    l0 = prm[P_L0]
    l_div = prm[P_LDIV]
    tol = 1e-12 * max(1.0, abs(t))
    changed = False
    i = 0
    while i < ist[S_N]:
        if cf[i, C_TDIV] <= t + tol:
            n = ist[S_N]
            if n >= pos.shape[0]:
                return NEED_CAPACITY
            if ist[S_NDIV] >= ev_div.shape[0]:
                return FLUSH_EVENTS
            shift = R + 0.5 * l0
            mother = ci[i, I_ID]
            a = ist[S_NEXT_ID]
            b = a + 1
            ist[S_NEXT_ID] += 2
            e = ev_div[ist[S_NDIV]]
            e[0] = t
            e[1] = mother
            e[2] = a
            e[3] = b
            for k in range(3):
                e[4 + k] = pos[i, k]
                e[7 + k] = dirn[i, k]
                pos[n, k] = pos[i, k] - shift * dirn[i, k]
                pos[i, k] = pos[i, k] + shift * dirn[i, k]
                dirn[n, k] = dirn[i, k]
            ist[S_NDIV] += 1
            alpha_a = draw_growth_rate(rng, prm[P_ALPHA], prm[P_ALPHA_SD])
            alpha_b = draw_growth_rate(rng, prm[P_ALPHA], prm[P_ALPHA_SD])
            init_cell(i, a, mother, t, l0, alpha_a, cf, ci, length, R, l_div)
            init_cell(n, b, mother, t, l0, alpha_b, cf, ci, length, R, l_div)
            if abs(dirn[i, 2]) > 0.25:
                ci[i, I_REORIENTED] = BORN_TILTED
                ci[n, I_REORIENTED] = BORN_TILTED
            ist[S_N] = n + 1
            changed = True
        i += 1
    if prm[P_QUASI3D] > 0.5:
        i = 0
        while i < ist[S_N]:
            lowest = pos[i, 2] - 0.5 * length[i] * abs(dirn[i, 2])
            if lowest > R:
                if ist[S_NREM] >= ev_rem.shape[0]:
                    return FLUSH_EVENTS
                e = ev_rem[ist[S_NREM]]
                e[0] = t
                e[1] = ci[i, I_ID]
                for k in range(3):
                    e[2 + k] = pos[i, k]
                    e[5 + k] = dirn[i, k]
                e[8] = length[i]
                ist[S_NREM] += 1
                last = ist[S_N] - 1
                if i != last:
                    _copy_cell(i, last, pos, dirn, length, cf, ci, ref_pos, ref_dir, ref_len)
                ist[S_N] = last
                changed = True
            else:
                i += 1
    if changed:
        ist[S_REBUILD] = 1
        ist[S_K1] = 0
    return DONE


@kernel
def _track_events(pos, dirn, length, cf, ci, diag, ist, rst, R, ev_reo):
    """Peak in-plane contact force since birth; reorientation events."""
    t = rst[R_T]
    for i in range(ist[S_N]):
        nz = abs(dirn[i, 2])
        if ci[i, I_REORIENTED] == BORN_TILTED:
            # Born above the threshold (daughter of a tilted mother): not an event;
            # armed once the cell lies down, with its peak counted from then on.
            if nz > 0.25:
                continue
            ci[i, I_REORIENTED] = 0
            cf[i, C_PK_F] = -1.0
        if ci[i, I_REORIENTED] != 0:
            continue
        f = diag[i, 0]
        if f > cf[i, C_PK_F]:
            cf[i, C_PK_F] = f
            cf[i, C_PK_T] = t
            for k in range(3):
                cf[i, C_PK_X + k] = pos[i, k]
            cf[i, C_PK_L] = length[i]
            cf[i, C_PK_P] = f / footprint_perimeter(length[i], nz, R)
            cf[i, C_PK_TAU] = abs(diag[i, 6]) * np.sqrt(max(0.0, 1.0 - nz * nz))
            cf[i, C_PK_NZ] = nz
        if nz > 0.25:
            e = ev_reo[ist[S_NREO]]
            e[0] = ci[i, I_ID]
            e[1] = cf[i, C_PK_T]
            for k in range(3):
                e[2 + k] = cf[i, C_PK_X + k]
            e[5] = cf[i, C_PK_L]
            e[6] = max(cf[i, C_PK_F], 0.0)
            e[7] = cf[i, C_PK_P]
            e[8] = cf[i, C_PK_TAU]
            e[9] = cf[i, C_PK_NZ]
            e[10] = t
            ist[S_NREO] += 1
            ci[i, I_REORIENTED] = 1


@kernel
def _rebuild(pos, dirn, length, ref_pos, ref_dir, ref_len, pairs, ist, R, skin):
    n = ist[S_N]
    count = build_pairs(pos, dirn, length, n, R, skin, pairs)
    if count < 0:
        return -count
    ist[S_NPAIRS] = count
    ist[S_REBUILD] = 0
    ist[S_REBUILDS] += 1
    for i in range(n):
        for k in range(3):
            ref_pos[i, k] = pos[i, k]
            ref_dir[i, k] = dirn[i, k]
        ref_len[i] = length[i]
    return 0


@kernel
def advance(t_end, pos, dirn, length, cf, ci, ref_pos, ref_dir, ref_len, pairs, ist, rst,
            prm, rng, noise, work, diag, ev_div, ev_rem, ev_reo):
    """Integrate to ``t_end`` [s]; return a status code (module constants).

    ``work`` is a (10, C, 8) float scratch array; ``diag`` (C, 8) receives the
    contact diagnostics of the latest accepted state.
    """
    R = prm[P_R]
    skin = prm[P_SKIN]
    atol = prm[P_ATOL]
    rtol = prm[P_RTOL]
    dt_min = prm[P_DTMIN]
    dt_max = prm[P_DTMAX]
    nf = prm[P_NOISE_F]
    nt = prm[P_NOISE_T]
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    k5 = work[4]
    k6 = work[5]
    pos_s = work[6, :, 0:3]
    dir_s = work[6, :, 3:6]
    len_s = work[7, :, 0]
    y_new = work[8]
    diag_s = work[9]
    pair_buf = np.empty((4, 3))
    dummy = np.empty((4, 3))
    while True:
        status = _topology(pos, dirn, length, cf, ci, ref_pos, ref_dir, ref_len, ist, rst, prm,
                           rng, ev_div, ev_rem)
        if status != DONE:
            return status
        t = rst[R_T]
        n = ist[S_N]
        if t >= t_end:
            return DONE
        if ist[S_REBUILD] != 0:
            need = _rebuild(pos, dirn, length, ref_pos, ref_dir, ref_len, pairs, ist, R, skin)
            if need > 0:
                ist[S_NPAIRS] = need
                return NEED_PAIRS
        if ist[S_K1] == 0:
            if ist[S_NREO] + n > ev_reo.shape[0]:
                return FLUSH_EVENTS
            for i in range(n):
                for k in range(3):
                    noise[i, k] = cf[i, C_EXT + k] + nf * normal(rng)
                for k in range(3):
                    noise[i, 3 + k] = cf[i, C_EXT + 3 + k] + nt * normal(rng)
            velocities(pos, dirn, length, n, pairs, ist[S_NPAIRS], prm, noise, k1, diag, pair_buf)
            ist[S_EVALS] += 1
            ist[S_K1] = 1
            _track_events(pos, dirn, length, cf, ci, diag, ist, rst, R, ev_reo)
        # Step size, clipped to the next division and to t_end.
        h = min(rst[R_DT], dt_max)
        clipped = False
        if t + h >= t_end:
            h = t_end - t
            clipped = True
        t_div = np.inf
        for i in range(n):
            if cf[i, C_TDIV] < t_div:
                t_div = cf[i, C_TDIV]
        if t + h > t_div:
            h = t_div - t
            clipped = True
        npairs = ist[S_NPAIRS]
        zero = 0.0
        _stage_state(pos, dirn, length, cf, n, h, _C2, R, k1, k1, k1, k1, k1,
                     _A21, zero, zero, zero, zero, pos_s, dir_s, len_s)
        velocities(pos_s, dir_s, len_s, n, pairs, npairs, prm, noise, k2, diag_s, dummy)
        _stage_state(pos, dirn, length, cf, n, h, _C3, R, k1, k2, k1, k1, k1,
                     _A31, _A32, zero, zero, zero, pos_s, dir_s, len_s)
        velocities(pos_s, dir_s, len_s, n, pairs, npairs, prm, noise, k3, diag_s, dummy)
        _stage_state(pos, dirn, length, cf, n, h, _C4, R, k1, k2, k3, k1, k1,
                     _A41, _A42, _A43, zero, zero, pos_s, dir_s, len_s)
        velocities(pos_s, dir_s, len_s, n, pairs, npairs, prm, noise, k4, diag_s, dummy)
        _stage_state(pos, dirn, length, cf, n, h, _C5, R, k1, k2, k3, k4, k1,
                     _A51, _A52, _A53, _A54, zero, pos_s, dir_s, len_s)
        velocities(pos_s, dir_s, len_s, n, pairs, npairs, prm, noise, k5, diag_s, dummy)
        _stage_state(pos, dirn, length, cf, n, h, _C6, R, k1, k2, k3, k4, k5,
                     _A61, _A62, _A63, _A64, _A65, pos_s, dir_s, len_s)
        velocities(pos_s, dir_s, len_s, n, pairs, npairs, prm, noise, k6, diag_s, dummy)
        ist[S_EVALS] += 5
        # 5th-order solution and the error estimate.
        err = 0.0
        bad = -1
        bad_what = 0
        for i in range(n):
            half = 0.5 * (length[i] + 4.0 * R / 3.0) * np.exp(cf[i, C_ALPHA] * h) \
                - 2.0 * R / 3.0
            er = 0.0
            en = 0.0
            dr = 0.0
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
                if not np.isfinite(y_new[i, k]) and bad < 0:
                    bad = i
                    bad_what = WHAT_POSITION if k < 3 else WHAT_DIRECTOR
            ei = max(np.sqrt(er), np.sqrt(en) * half) / (atol + rtol * np.sqrt(dr))
            if ei > err:
                err = ei
        if bad >= 0 or not np.isfinite(err):
            err = 1.0e10
        rst[R_ERR] = err
        if err <= 1.0:
            for i in range(n):
                nn = 0.0
                for k in range(3):
                    pos[i, k] = y_new[i, k]
                    nn += y_new[i, 3 + k] ** 2
                nn = 1.0 / np.sqrt(nn)
                for k in range(3):
                    dirn[i, k] = y_new[i, 3 + k] * nn
                third = 4.0 * R / 3.0
                length[i] = (length[i] + third) * np.exp(cf[i, C_ALPHA] * h) - third
            if clipped and abs(t + h - t_end) <= 1e-12 * max(1.0, abs(t_end)):
                rst[R_T] = t_end
            elif clipped and abs(t + h - t_div) <= 1e-12 * max(1.0, abs(t_div)):
                rst[R_T] = t_div
            else:
                rst[R_T] = t + h
            ist[S_STEPS] += 1
            ist[S_K1] = 0
            fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** -0.2))
            if not clipped:
                rst[R_DT] = min(h * fac, dt_max)
            else:
                rst[R_DT] = min(max(rst[R_DT], h * fac), dt_max)
            if max_end_displacement(pos, dirn, length, ref_pos, ref_dir, ref_len, n) \
                    > 0.45 * skin:
                ist[S_REBUILD] = 1
        else:
            ist[S_REJECTED] += 1
            fac = max(0.2, 0.9 * err ** -0.2)
            rst[R_DT] = h * fac
            if rst[R_DT] < dt_min:
                if bad >= 0:
                    ist[S_ERR_CELL] = bad
                    ist[S_ERR_WHAT] = bad_what
                    return ERR_NAN
                ist[S_ERR_CELL] = -1
                return ERR_STEP


@kernel
def evaluate(pos, dirn, length, n, pairs, npairs, prm, diag):
    """Energy and contact diagnostics of a state, without noise (for frames)."""
    noise = np.zeros((n, 6))
    v = np.empty((n, 6))
    buf = np.empty((4, 3))
    return velocities(pos, dirn, length, n, pairs, npairs, prm, noise, v, diag, buf)
