"""Multirate refinement of an RKC step (``integrator = "rkc-mr"``).

Why: in a large full-3D colony the common step is held by a few cells at a time (a newborn
relaxing against its contacts, a detached cell pushed by a rearrangement), while most
cells' errors are orders of magnitude below the tolerance; ``benchmarks/step_holders.py``
bounds what per-cell steps could save at 2-5x at 500 cells and 4-10x at 1,800
(docs/performance.md).  This module lets the common step pass over those cells and
integrates them again with substeps, in the manner of component-wise refinement for stiff
ODEs (Savcenco, Hundsdorfer and Verwer, BIT 2007)::

    1. one RKC trial of size h for all cells (:func:`.rkc.rkc_step`): end state y_s,
       velocities F(y_n), F(y_s), per-cell error ratios e_i;
    2. if max e_i > 1: the fast set F = {i: e_i > 1} plus every listed pair partner of
       those cells (a buffer); every other cell keeps its end state, its error being
       within the tolerance;
    3. the cells of F are integrated over [t, t + h] again, with RKC substeps of their
       own (error control per substep, the same error norm and tolerance), while every
       other cell they interact with moves along the cubic Hermite interpolant of its
       step, p(th) = H00 y_n + H10 h F(y_n) + H01 y_s + H11 h F(y_s) (the interpolation
       itself third-order accurate; the end state carries the common step's own error,
       within the tolerance); only the cells of F and their pair rows are evaluated
       (:func:`.forces.assemble_subset`);
    4. the halo check (:func:`_halo_consistent`): the cells of the halo (the partners of
       F outside F) kept the end states the common step gave them, computed while their
       partners in F moved along the common step's inaccurate paths.  The fast cells and
       the halo are assembled at the end state; where a halo cell's end velocity differs
       from the common step's by dv with ``h |dv| / 2`` above the tolerance (the error a
       velocity change growing linearly over the step would leave, in the same norm), that
       ratio becomes the cell's error ratio and steps 2-4 are repeated with the wider fast
       set (at most ``MR_WIDEN`` times; then the step is refused).  Without the check, the
       end states of such cells carried errors above the tolerance unseen;
    5. the step is accepted with both (the check's assembly holds the end state's pair
       sums for every cell, so that the next k1 reuses the end evaluation as after a plain
       step).  The next common step is proposed, with RKC's
       controller, from the error ratio that a share ``MR_QUANTILE`` of the cells
       exceeds (at most 1; growth at most ``MR_GROWTH``): it aims at refining about that
       share of the colony (with partners, several times more) in every step.

The common step is refused, as in plain RKC, when the fast set would exceed ``MR_SHARE``
of the colony (then the next trial aims at the ``MR_QUANTILE`` share's error if that
exceeds 1, else at the largest, as plain RKC does),
when a substep would fall below ``dt_min`` or take more than ``MR_SUBSTEPS``, or when
any value is not finite.  Exact growth, the noise of the step, the clipping to
divisions and the list guard are those of the common step: lengths are exact at every
substep time, the substeps use the step's noise, and every subset evaluation checks that
the pair list covers it (the two largest end displacements: among the fast cells at the
stage, and a bound for every other cell along its interpolant, :func:`_halo_displacement`;
the check is always made, whatever the ``list_guard`` slot, and the debug slot
``check_pairs`` is not applied to these evaluations).

The fast set is refined one connected component (under the listed pairs) at a time, each
with substeps of its own, whose stages come from that component's own spectral radius (a
power iteration on subset evaluations at the step's start, :func:`_fast_radius`), not from
the colony's estimate, which the stiffest cell anywhere sets.

Every loop of a refinement is serial and fixed in order, so the result does not depend on
the thread count, and a resume repeats it bit for bit (it keeps no state between steps).
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel
from .chebyshev import (RHO_ITER, error_ratio, mismatch_ratio, power_update,
                        rho_estimate, rkc_coefficients, stage_count)
from .forces import assemble_subset, listed_entries, subset_pairs
from .layout import (C_ALPHA, I_STIFF, P_ATOL, P_DTMIN, P_R, P_RTOL, P_SKIN, S_N,
                     S_SUB_CELLS, S_SUB_EVALS, S_WIDENED)
from .neighbours import _end_displacement2
from .topology import grown_length

__all__ = ["refine", "fast_set", "hermite", "MR_SHARE", "MR_WIDEN", "MR_GROWTH", "MR_SUBSTEPS",
           "MR_QUANTILE", "REFINED", "REFUSED", "NOT_COVERED"]

MR_SHARE = 0.25      # refine only if the fast set is at most this share of the cells
MR_GROWTH = 2.0      # largest growth of the common step after a refined step
MR_SUBSTEPS = 5000   # most substeps (accepted and rejected) of one refinement
MR_QUANTILE = 0.03   # the next common step aims at the error of this share's rank
MR_WIDEN = 3         # most widenings of the fast set by halo cells that fail the end check

REFINED, REFUSED, NOT_COVERED = 0, 1, 2


@kernel
def fast_set(cell_err, n, pairs, start, entry):
    """``(mark, fast)``: ``mark[i]`` 2 for a cell whose error ratio exceeds 1, 1 for its
    listed pair partners, 3 for the partners of those (the halo, interpolated), 0 else;
    ``fast``: the indices of marks 1 and 2, ascending."""
    mark = np.zeros(n, dtype=np.int64)
    for i in range(n):
        if cell_err[i] > 1.0:
            mark[i] = 2
    for ring in range(2):
        want = 2 if ring == 0 else 1
        for i in range(n):
            if mark[i] == want or (ring == 1 and mark[i] == 2):
                for q in range(start[i], start[i + 1]):
                    e = entry[q]
                    j = pairs[e >> 1, 1] if e & 1 == 0 else pairs[e >> 1, 0]
                    if mark[j] == 0:
                        mark[j] = 1 if ring == 0 else 3
    m = 0
    for i in range(n):
        if mark[i] == 1 or mark[i] == 2:
            m += 1
    fast = np.empty(m, dtype=np.int64)
    m = 0
    for i in range(n):
        if mark[i] == 1 or mark[i] == 2:
            fast[m] = i
            m += 1
    return mark, fast


@kernel
def hermite(y0, f0, y1, f1, h, theta):
    """The cubic Hermite interpolant at ``t + theta h`` of values y0, y1 and slopes f0, f1
    at t and t + h (one component)."""
    t2 = theta * theta
    t3 = t2 * theta
    return ((2.0 * t3 - 3.0 * t2 + 1.0) * y0 + (t3 - 2.0 * t2 + theta) * h * f0
            + (3.0 * t2 - 2.0 * t3) * y1 + (t3 - t2) * h * f1)


@kernel
def _halo_displacement(i, y0, f0, ys, fs, h, st):
    """An upper bound of cell i's end displacement since the list was built along its
    Hermite interpolant: the larger of its two ends' values plus the interpolant's largest
    departure from the chord, per component at most
    ``max_theta theta (1 - theta) ((1 - theta) |a| + theta |b|) <= max(|a|, |b|) / 4`` with
    a, b the slope mismatches ``h f - (y1 - y0)`` at the two ends, and for the director the
    normalisation's pull toward the chord, at most ``half |n1 - n0|² / 8``."""
    d0 = np.sqrt(_end_displacement2(i, st.pos, st.dirn, st.length, st.ref_pos, st.ref_dir,
                                    st.ref_len))
    d1 = np.sqrt(_end_displacement2(i, st.stage_pos, st.stage_dir, st.stage_len,
                                    st.ref_pos, st.ref_dir, st.ref_len))
    half = 0.5 * st.stage_len[i]
    over = 0.0
    turn = 0.0
    for k in range(6):
        chord = ys[i, k] - y0[i, k]
        dev = 0.25 * max(abs(h * f0[i, k] - chord), abs(h * fs[i, k] - chord))
        over += dev if k < 3 else half * dev
        if k >= 3:
            turn += chord * chord
    return max(d0, d1) + over + half * turn / 8.0


@kernel
def _set_stage(st, fast, halo, nh, z, y0, f0, ys, fs, h, off):
    """The stage state at t + off: the fast cells at ``z`` (compact rows, directors
    normalised), the halo cells on their interpolants; lengths exact at t + off."""
    third = 4.0 * st.prm[P_R] / 3.0
    for k in range(fast.size):
        i = fast[k]
        nn = 0.0
        for c in range(3):
            st.stage_pos[i, c] = z[k, c]
            nn += z[k, 3 + c] * z[k, 3 + c]
        nn = 1.0 / np.sqrt(nn)
        for c in range(3):
            st.stage_dir[i, c] = z[k, 3 + c] * nn
        st.stage_len[i] = grown_length(st.length[i], st.cf[i, C_ALPHA], off, third)
    theta = off / h
    for k in range(nh):
        i = halo[k]
        nn = 0.0
        for c in range(3):
            st.stage_pos[i, c] = hermite(y0[i, c], f0[i, c], ys[i, c], fs[i, c], h, theta)
            u = hermite(y0[i, 3 + c], f0[i, 3 + c], ys[i, 3 + c], fs[i, 3 + c], h, theta)
            st.stage_dir[i, c] = u
            nn += u * u
        nn = 1.0 / np.sqrt(nn)
        for c in range(3):
            st.stage_dir[i, c] *= nn
        st.stage_len[i] = grown_length(st.length[i], st.cf[i, C_ALPHA], off, third)


@kernel
def _subset_velocities(st, fast, plist, g, others, cap):
    """Velocities of the fast cells at the stage state into compact ``g``; False if the
    pair list might miss a pair of theirs (``others``: the bound for every other cell) or
    a fast cell moved farther than ``cap`` since the build."""
    d1 = 0.0
    d2 = 0.0
    for k in range(fast.size):
        i = fast[k]
        d = np.sqrt(_end_displacement2(i, st.stage_pos, st.stage_dir, st.stage_len,
                                       st.ref_pos, st.ref_dir, st.ref_len))
        if d > d1:
            d2 = d1
            d1 = d
        elif d > d2:
            d2 = d
    if not (d1 <= cap and d1 + max(d2, others) < st.prm[P_SKIN]):
        return False
    st.ist[S_SUB_EVALS] += 1
    st.ist[S_SUB_CELLS] += fast.size
    v = st.work[7]
    assemble_subset(st.stage_pos, st.stage_dir, st.stage_len, fast, fast.size, plist,
                    st.pairs, st.pair_start, st.pair_entry, st.pair_out, st.prm, st.noise, v,
                    st.work[9], st.cell_buf)
    for k in range(fast.size):
        for c in range(6):
            g[k, c] = v[fast[k], c]
    return True


@kernel
def _fast_radius(st, fast, halo, nh, plist, y0, f0, ys, fs, h, others, cap):
    """Upper estimate of the spectral radius of the fast cells' principal block of the
    Jacobian at the step's start (the halo at its start state), by the power iteration of
    :func:`.rkc.spectral_radius` on subset evaluations, started from the fast cells' rows
    of F(y_n); -1 if a perturbed state might leave the region the list covers."""
    m = fast.size
    z = np.empty((m, 6))
    v = np.empty((m, 6))
    g = np.empty((m, 6))
    base = np.empty((m, 6))
    ynorm = 0.0
    for k in range(m):
        i = fast[k]
        for c in range(6):
            z[k, c] = y0[i, c]
            v[k, c] = f0[i, c]
            ynorm += y0[i, c] * y0[i, c]
    delta = np.sqrt(2.2e-16) * max(1.0, np.sqrt(ynorm))
    _set_stage(st, fast, halo, nh, z, y0, f0, ys, fs, h, 0.0)
    if not _subset_velocities(st, fast, plist, base, others, cap):
        return -1.0
    vn = _project_norm(v, y0, fast)
    if not vn > 0.0 or not np.isfinite(vn):
        for k in range(m):
            for c in range(6):
                v[k, c] = 1.0 if (k + c) % 2 == 0 else -1.0
        vn = _project_norm(v, y0, fast)
    rho = 0.0
    state = 0
    for it in range(RHO_ITER):
        scale = delta / vn
        for k in range(m):
            i = fast[k]
            for c in range(6):
                z[k, c] = y0[i, c] + scale * v[k, c]
        _set_stage(st, fast, halo, nh, z, y0, f0, ys, fs, h, 0.0)
        if not _subset_velocities(st, fast, plist, g, others, cap):
            return -1.0
        for k in range(m):
            for c in range(6):
                v[k, c] = g[k, c] - base[k, c]
        vn = _project_norm(v, y0, fast)
        rho, state = power_update(vn, delta, rho, it)
        if state != 0:
            break
    return rho_estimate(rho, state)


@kernel
def _project_norm(v, y0, fast):
    """Remove from each compact row of ``v`` its director part along the cell's director
    (``y0``'s, unit at the step's start); the norm of the result."""
    s = 0.0
    for k in range(fast.size):
        i = fast[k]
        d = v[k, 3] * y0[i, 3] + v[k, 4] * y0[i, 4] + v[k, 5] * y0[i, 5]
        for c in range(3):
            v[k, 3 + c] -= d * y0[i, 3 + c]
        for c in range(6):
            s += v[k, c] * v[k, c]
    return np.sqrt(s)


@kernel
def _quantile_error(st, cell_err, n):
    """The error ratio exceeded by a share ``MR_QUANTILE`` of the cells outside the stiff
    set (rkc-ms: a stiff cell's ratio only marks it for refinement; rkc-mr: all cells)."""
    m = 0
    for i in range(n):
        if st.ci[i, I_STIFF] == 0:
            m += 1
    if m == 0:
        return 1.0
    e = np.empty(m)
    m = 0
    for i in range(n):
        if st.ci[i, I_STIFF] == 0:
            e[m] = cell_err[i]
            m += 1
    k = min(m - 1, max(0, int((1.0 - MR_QUANTILE) * m)))
    return np.partition(e, k)[k]


@kernel
def _components(fast, mark, n, pairs, start, entry):
    """The connected components of the fast set under the listed pairs: ``(order,
    bounds)``, component c the cells ``order[bounds[c]:bounds[c + 1]]``, ascending (the
    components in the order of their smallest cell)."""
    m = fast.size
    slot = np.full(n, -1, dtype=np.int64)
    for k in range(m):
        slot[fast[k]] = k
    label = np.full(m, -1, dtype=np.int64)
    stack = np.empty(m, dtype=np.int64)
    nc = 0
    for k0 in range(m):
        if label[k0] >= 0:
            continue
        label[k0] = nc
        top = 0
        stack[0] = k0
        while top >= 0:
            i = fast[stack[top]]
            top -= 1
            for q in range(start[i], start[i + 1]):
                e = entry[q]
                j = pairs[e >> 1, 1] if e & 1 == 0 else pairs[e >> 1, 0]
                kj = slot[j]
                if kj >= 0 and label[kj] < 0:
                    label[kj] = nc
                    top += 1
                    stack[top] = kj
        nc += 1
    bounds = np.zeros(nc + 1, dtype=np.int64)
    for k in range(m):
        bounds[label[k] + 1] += 1
    for c in range(nc):
        bounds[c + 1] += bounds[c]
    fill = bounds[:nc].copy()
    order = np.empty(m, dtype=np.int64)
    for k in range(m):
        order[fill[label[k]]] = fast[k]
        fill[label[k]] += 1
    return order, bounds


@kernel
def _component_halo(fast, mark, stamp, tag, pairs, start, entry):
    """The halo cells (mark 3) that are listed partners of ``fast``, ascending; ``stamp``
    (one entry per cell) is marked with ``tag``."""
    out = np.empty(listed_entries(fast, fast.size, start), dtype=np.int64)
    count = 0
    for k in range(fast.size):
        i = fast[k]
        for q in range(start[i], start[i + 1]):
            e = entry[q]
            j = pairs[e >> 1, 1] if e & 1 == 0 else pairs[e >> 1, 0]
            if mark[j] == 3 and stamp[j] != tag:
                stamp[j] = tag
                out[count] = j
                count += 1
    return np.sort(out[:count])


@kernel
def _substeps(st, h, y0, ys, f0, fs, cell_err, fast, halo, plist, others, cap):
    """Integrate the cells of one component of the fast set over the step with RKC
    substeps of their own, its halo on the Hermite interpolants: ``(status, the largest
    error ratio of its cells in the common step)``.  On REFINED their end states are in
    ``st.stage_pos``/``stage_dir`` (the halo rows are overwritten: the caller restores
    them)."""
    m = fast.size
    nh = halo.size
    R = st.prm[P_R]
    third = 4.0 * R / 3.0
    atol = st.prm[P_ATOL]
    rtol = st.prm[P_RTOL]
    # the substeps' stages: the component's own spectral radius, not the colony's
    status = REFINED
    rho = _fast_radius(st, fast, halo, nh, plist, y0, f0, ys, fs, h, others, cap)
    if rho < 0.0:
        status = NOT_COVERED
    # z[0]: the substep's start Y_0; z[1..3] rotate as Y_{j-2}, Y_{j-1}, Y_j (as in .rkc)
    z = np.empty((4, m, 6))
    g0 = np.empty((m, 6))
    gj = np.empty((m, 6))
    emax = 0.0
    for k in range(m):
        i = fast[k]
        emax = max(emax, cell_err[i])
        for c in range(6):
            z[0, k, c] = y0[i, c]
            g0[k, c] = f0[i, c]
    tau = 0.0
    dt = h * min(0.5, 0.8 * emax ** (-1.0 / 3.0))
    coef = np.empty((3, 5))
    s_coef = 0
    tries = 0
    while tau < h and status == REFINED:
        tries += 1
        if tries > MR_SUBSTEPS or dt < st.prm[P_DTMIN]:
            status = REFUSED
            break
        last = tau + dt >= h * (1.0 - 1e-12)
        d = h - tau if last else dt
        s = stage_count(d, rho)
        if s != s_coef:
            coef = np.empty((s + 1, 5))
            rkc_coefficients(s, coef)
            s_coef = s
        for k in range(m):
            for c in range(6):
                z[1, k, c] = z[0, k, c] + coef[1, 2] * d * g0[k, c]
        i_m2, i_m1, i_new = 0, 1, 2
        ok = True
        for j in range(2, s + 1):
            _set_stage(st, fast, halo, nh, z[i_m1], y0, f0, ys, fs, h,
                       tau + coef[j - 1, 4] * d)
            if not _subset_velocities(st, fast, plist, gj, others, cap):
                ok = False
                break
            mu, nu, mut, gam = coef[j, 0], coef[j, 1], coef[j, 2], coef[j, 3]
            a0 = 1.0 - mu - nu
            for k in range(m):
                for c in range(6):
                    z[i_new, k, c] = (a0 * z[0, k, c] + mu * z[i_m1, k, c]
                                      + nu * z[i_m2, k, c]
                                      + d * (mut * gj[k, c] + gam * g0[k, c]))
            i_m2, i_m1 = i_m1, i_new
            i_new = 6 - i_m1 - i_m2
        if not ok:
            status = NOT_COVERED
            break
        ye = z[i_m1]
        _set_stage(st, fast, halo, nh, ye, y0, f0, ys, fs, h, tau + d)
        if not _subset_velocities(st, fast, plist, gj, others, cap):
            status = NOT_COVERED
            break
        # the substep's error, per fast cell, with the norm of .rkc
        err = 0.0
        finite = True
        for k in range(m):
            e, bad = error_ratio(ye[k], z[0, k], g0[k], gj[k], d, 0.5 * st.stage_len[fast[k]],
                                 atol, rtol)
            err = max(err, e)
            finite = finite and bad < 0 and np.isfinite(e)
        if not finite:
            status = REFUSED
            break
        if err <= 1.0:
            tau = h if last else tau + d
            for k in range(m):
                i = fast[k]
                for c in range(3):
                    z[0, k, c] = st.stage_pos[i, c]
                    z[0, k, 3 + c] = st.stage_dir[i, c]
                for c in range(6):
                    g0[k, c] = gj[k, c]
            fac = 10.0 if err == 0.0 else 0.8 * err ** (-1.0 / 3.0)
            dt = d * min(10.0, max(0.1, fac))
        else:
            dt = d * max(0.1, 0.8 * err ** (-1.0 / 3.0))
    return status, emax


@kernel
def _refine_once(st, h, y0, ys, f0, fs, cell_err, n):
    """The substeps of :func:`refine` for the fast set of ``cell_err``, one connected
    component after the other (each with its own spectral radius and substeps):
    ``(status, the largest error ratio of the fast cells (the quantile error if refused
    for size), the marks of fast_set)``.

    The list guard of the subset evaluations: every cell not in the fast set stays within
    ``others`` (its Hermite bound, :func:`_halo_displacement`) and every fast cell, at
    every stage, within ``budget = min(skin / 2, skin - others)`` (checked), so that no
    two cells' displacements since the build add up to the skin while the components are
    integrated one at a time."""
    mark, fast = fast_set(cell_err, n, st.pairs, st.pair_start, st.pair_entry)
    m = fast.size
    if m == 0 or m > MR_SHARE * n:
        return REFUSED, _quantile_error(st, cell_err, n), mark
    nh = 0
    for i in range(n):
        if mark[i] == 3:
            nh += 1
    halo = np.empty(nh, dtype=np.int64)
    nh = 0
    others = 0.0
    for i in range(n):
        if mark[i] == 3:
            halo[nh] = i
            nh += 1
        if mark[i] == 0 or mark[i] == 3:
            others = max(others, _halo_displacement(i, y0, f0, ys, fs, h, st))
    skin = st.prm[P_SKIN]
    budget = min(0.5 * skin, skin - others) * (1.0 - 1e-12)
    # the end states of the halo cells, to restore after the substeps
    keep = np.empty((nh, 7))
    for k in range(nh):
        i = halo[k]
        for c in range(3):
            keep[k, c] = st.stage_pos[i, c]
            keep[k, 3 + c] = st.stage_dir[i, c]
        keep[k, 6] = st.stage_len[i]
    order, bounds = _components(fast, mark, n, st.pairs, st.pair_start, st.pair_entry)
    stamp = np.full(n, -1, dtype=np.int64)
    status = REFINED
    emax = 0.0
    for c in range(bounds.size - 1):
        fc = order[bounds[c]:bounds[c + 1]]
        hc = _component_halo(fc, mark, stamp, c, st.pairs, st.pair_start, st.pair_entry)
        pc = subset_pairs(fc, fc.size, st.pair_start, st.pair_entry)
        status, e = _substeps(st, h, y0, ys, f0, fs, cell_err, fc, hc, pc,
                              max(others, budget), budget)
        emax = max(emax, e)
        if status != REFINED:
            break
    # restore the halo's end states (the fast cells' rows hold theirs on success)
    for k in range(nh):
        i = halo[k]
        for c in range(3):
            st.stage_pos[i, c] = keep[k, c]
            st.stage_dir[i, c] = keep[k, 3 + c]
        st.stage_len[i] = keep[k, 6]
    if status != REFINED:
        return status, emax, mark
    third = 4.0 * st.prm[P_R] / 3.0
    for k in range(m):
        i = fast[k]
        st.stage_len[i] = grown_length(st.length[i], st.cf[i, C_ALPHA], h, third)
    return REFINED, emax, mark


@kernel
def _marked(mark, n):
    """The cells with a nonzero mark (fast cells and halo), ascending."""
    m = 0
    for i in range(n):
        if mark[i] != 0:
            m += 1
    idx = np.empty(m, dtype=np.int64)
    m = 0
    for i in range(n):
        if mark[i] != 0:
            idx[m] = i
            m += 1
    return idx


@kernel
def _halo_consistent(st, h, y0, ys, fs, cell_err, mark, n):
    """Assemble the fast cells and the halo at the end state of a refinement (the stage
    arrays) into ``st.work[7]``, ``st.work[9]``, ``st.cell_buf`` (with the common step's
    end evaluation: the pair sums of the end state, for every cell) and check the halo.  A
    halo cell kept the end state the common step gave it while its fast partners moved
    along other paths, so its end velocity changed from ``fs`` by dv; where ``h |dv| / 2``
    exceeds the tolerance (:func:`.chebyshev.mismatch_ratio`), that ratio becomes the
    cell's error ratio (a fast cell at the next attempt) and the result is False."""
    idx = _marked(mark, n)
    m = idx.size
    plist = subset_pairs(idx, m, st.pair_start, st.pair_entry)
    v = st.work[7]
    assemble_subset(st.stage_pos, st.stage_dir, st.stage_len, idx, m, plist, st.pairs,
                    st.pair_start, st.pair_entry, st.pair_out, st.prm, st.noise, v,
                    st.work[9], st.cell_buf)
    st.ist[S_SUB_EVALS] += 1
    st.ist[S_SUB_CELLS] += m
    atol = st.prm[P_ATOL]
    rtol = st.prm[P_RTOL]
    ok = True
    for k in range(m):
        i = idx[k]
        if mark[i] == 3:
            e = mismatch_ratio(v[i], fs[i], ys[i], y0[i], h, 0.5 * st.stage_len[i], atol,
                               rtol)
            if not e <= 1.0:
                cell_err[i] = max(cell_err[i], e) if np.isfinite(e) else 1e10
                ok = False
    return ok


@kernel
def refine(st, h, y0, ys, f0, fs, cell_err):
    """Integrate the fast cells of a failed common step again (module docstring).

    ``y0``, ``ys``: (C, >= 6) start and end states of the step (raw directors), ``f0``,
    ``fs`` their velocities; ``cell_err`` the per-cell ratios (a halo cell that fails the
    end check gets its ratio raised).  On REFINED
    the fast cells' end states are in ``st.stage_pos``/``stage_dir`` (every other cell's
    row holds its end state as the common step left it), and ``st.cell_buf``/``work[9]``
    the end state's pair sums and diagnostics for every cell (the next k1 reuses them);
    the second value is the error ratio the next common step is proposed from
    (:func:`_quantile_error`, at most 1 after a refined step)."""
    n = st.ist[S_N]
    for attempt in range(MR_WIDEN + 1):
        status, value, mark = _refine_once(st, h, y0, ys, f0, fs, cell_err, n)
        if status != REFINED:
            return status, value
        if _halo_consistent(st, h, y0, ys, fs, cell_err, mark, n):
            return REFINED, min(_quantile_error(st, cell_err, n), 1.0)
        st.ist[S_WIDENED] += 1
    return REFUSED, _quantile_error(st, cell_err, n)
