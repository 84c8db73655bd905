"""The compiled step loop: a short driver over topology, neighbour maintenance, the
stepper and event tracking.

One call of :func:`advance` runs, without returning to Python, the loop

    repeat
        topology(st)          divide every cell whose division time has come (exact
                              length); remove every cell that has lost surface contact
                              (quasi-3D only)                          (.topology)
        if t == t_end: return DONE
        maintain_list(st)     rebuild the pair list when flagged or when it does not
                              cover the current state                  (.neighbours)
        if the state is new:  draw the step's noise (plus any external load), evaluate
                              k1 (after an accepted RKC step with no division and no
                              rebuild since: from the pair sums of its end-point
                              evaluation, .forces.refinish), track events (peak
                              in-plane force, reorientations when |n_z| first
                              exceeds 0.25)                            (.events)
        h = min(dt, t_end - t, next division time - t)
        status, err, h_next = step(st, h)                              (.rkf45)
            ACCEPT: advance time (exactly to t_end / the division time when clipped),
                    flag a rebuild when an end point moved > 0.45 skin since the build
            REJECT: dt = h_next; fail below dt_min
            STALE:  a stage left the region where the list is complete: rebuild the
                    list, or halve the step when the list is already fresh

and returns early with a status code when Python has to act (grow the cell arrays, grow
the pair buffer, flush full event buffers) or an error occurred.  Every piece takes the
state structure :class:`.layout.State`.  The stepper is chosen by the ``integrator``
slot (0: RKF45, :mod:`.rkf45`).

The noise (Methods: 1e-8 E0 R² on F_r, 1e-8 E0 R³ on F_n) is drawn once per accepted
state and held through the stages and any retries of that step, together with any
external generalized force a user applied to the cell (columns ``external_force``,
``external_director_force``; zero for newborn cells).
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel
from . import layout as _layout
from .evaluation import covered, evaluate
from .forces import pair_index, pair_range, refinish, velocities
from .layout import (C_EXT, C_EXT_N, C_TDIV, N_DIAG, P_DTMAX, P_DTMIN, P_INTEGRATOR,
                     P_NOISE_F, P_NOISE_T, P_REUSE, P_SKIN, R_DT, R_ERR, R_T, S_ERR_CELL,
                     S_FRESH, S_K1, S_N, S_NDIV, S_NPAIRS, S_NREM, S_NREO, S_REBUILD, S_TRACK,
                     S_REBUILDS, S_REFINED, S_REJECTED, S_STALE, S_STEPS)
from .neighbours import build_pairs, max_end_displacement
from .rkc import rkc_step
from .rkf45 import ACCEPT, ACCEPT_REFINED, STALE, WHAT_DIRECTOR, WHAT_POSITION, rkf45_step
from .rng import normal
from .topology import DONE, FLUSH_EVENTS, NEED_CAPACITY, topology
from .events import track_events

__all__ = ["advance", "evaluate_frame", "rebuild", "step", "DONE",
           "NEED_CAPACITY", "NEED_PAIRS", "FLUSH_EVENTS", "ERR_STEP", "ERR_NAN",
           "WHAT_POSITION", "WHAT_DIRECTOR", "covered", "pair_range", "reindex"]

# The layout's constants, re-exported for Python callers (ig.S_STEPS, ig.C_ALPHA, ...).
globals().update({k: v for k, v in vars(_layout).items()
                  if k.isupper() and isinstance(v, int) and k not in globals()})

# Status codes returned by advance().
# (DONE, NEED_CAPACITY, FLUSH_EVENTS from .topology.)
NEED_PAIRS, ERR_STEP, ERR_NAN = 2, 4, 5


@kernel
def rebuild(st):
    """Build the pair list at the current state; 0, or the number of pairs needed when
    the buffer is too small."""
    n = st.ist[S_N]
    r_c = pair_range(st.prm)
    count = build_pairs(st.pos, st.dirn, st.length, n, 0.5 * r_c, st.prm[P_SKIN], st.pairs)
    if count < 0:
        return -count
    pair_index(st.pairs, count, n, st.pair_start, st.pair_entry)
    st.ist[S_NPAIRS] = count
    st.ist[S_REBUILD] = 0
    st.ist[S_REBUILDS] += 1
    st.ist[S_FRESH] = 1
    for i in range(n):
        for k in range(3):
            st.ref_pos[i, k] = st.pos[i, k]
            st.ref_dir[i, k] = st.dirn[i, k]
        st.ref_len[i] = st.length[i]
    return 0


@kernel
def reindex(st):
    """Rebuild the per-cell index of the current pair list (after a restore)."""
    pair_index(st.pairs, st.ist[S_NPAIRS], st.ist[S_N], st.pair_start, st.pair_entry)


@kernel
def maintain_list(st):
    """Rebuild the list when flagged or when it does not cover the current state."""
    if st.ist[S_REBUILD] == 0 and st.ist[S_K1] == 0 \
            and not covered(st, st.pos, st.dirn, st.length):
        st.ist[S_REBUILD] = 1
    if st.ist[S_REBUILD] != 0:
        need = rebuild(st)
        if need > 0:
            st.ist[S_NPAIRS] = need
            return NEED_PAIRS
    return DONE


@kernel
def draw_noise(st):
    """The fixed generalized forces of the next step: noise plus external load."""
    nf = st.prm[P_NOISE_F]
    nt = st.prm[P_NOISE_T]
    for i in range(st.ist[S_N]):
        for k in range(3):
            st.noise[i, k] = st.cf[i, C_EXT + k] + nf * normal(st.rng)
        for k in range(3):
            st.noise[i, 3 + k] = st.cf[i, C_EXT_N + k] + nt * normal(st.rng)


@kernel
def step(st, h):
    """The selected stepper (slot ``integrator``): ``(status, err, h_next)``."""
    # INTEGRATOR_CODES: 0 RKF45 (.rkf45), 1 RKC (.rkc), 2 RKC with multirate refinement
    # (.rkc and .multirate); a new stepper adds a branch here.
    if int(st.prm[P_INTEGRATOR]) >= 1:
        return rkc_step(st, h)
    return rkf45_step(st, h)


@kernel
def ends_at_end(prm):
    """Whether the selected stepper leaves the pair sums and diagnostics of an accepted
    step's new state in ``cell_buf`` and ``work[9]`` (RKC's error estimate: yes; rkc-mr
    after a refined step: the halo check of :func:`.multirate.refine`; RKF45: no), so that
    the next step's k1 can reuse its pair sums (slot ``reuse_end``)."""
    return int(prm[P_INTEGRATOR]) >= 1 and prm[P_REUSE] > 0.5


@kernel
def first_evaluation(st, reuse):
    """k1 = F(y_n) with the step's noise into ``work[0]``, its diagnostics into ``diag``.
    ``reuse``: the last evaluation was at this very state, with this list and these cells
    (an accepted step's end point): only the per-cell pass runs again, with the new noise
    (:func:`.forces.refinish`, the same bits as a full evaluation)."""
    if not reuse:
        return evaluate(st, st.pos, st.dirn, st.length, st.work[0], st.diag)
    n = st.ist[S_N]
    refinish(st.pos, st.dirn, st.length, n, st.prm, st.noise, st.work[0], st.cell_buf)
    d = st.work[9]
    for i in range(n):
        for k in range(N_DIAG):
            st.diag[i, k] = d[i, k]
    return True


@kernel
def advance(t_end, st, max_steps):
    """Integrate to ``t_end`` [s], or until the accepted-step counter reaches
    ``max_steps``; return a status code (module constants: DONE in both cases)."""
    ist, rst, prm = st.ist, st.rst, st.prm
    reuse = False   # the last evaluation was an accepted step's end point (ends_at_end)
    while True:
        changes = ist[S_NDIV] + ist[S_NREM]
        status = topology(st)
        if status != DONE:
            return status
        t = rst[R_T]
        n = ist[S_N]
        if t >= t_end:
            return DONE
        builds = ist[S_REBUILDS]
        status = maintain_list(st)
        if status != DONE:
            return status
        if ist[S_NDIV] + ist[S_NREM] != changes or ist[S_REBUILDS] != builds:
            reuse = False   # other cells or another list: the pair sums are not this state's
        if ist[S_K1] == 0:
            if ist[S_NREO] + n > st.ev_reo.shape[0]:
                return FLUSH_EVENTS
            draw_noise(st)
            if not first_evaluation(st, reuse):
                return ERR_STEP  # unreachable: maintain_list made the list cover the state
            ist[S_K1] = 1
            ist[S_TRACK] = 1
        if ist[S_TRACK] != 0:  # event tracking and the recorder (.events)
            if track_events(st) != DONE:
                return FLUSH_EVENTS  # trace rows full: flushed, then tracking resumes
            ist[S_TRACK] = 0
        # Step size, clipped to the next division and to t_end.
        h = min(rst[R_DT], prm[P_DTMAX])
        to_end = False   # the step ends exactly at t_end ...
        to_div = False   # ... or at the next division time (t_end may be inf)
        if t + h >= t_end:
            h = t_end - t
            to_end = True
        t_div = np.inf
        for i in range(n):
            if st.cf[i, C_TDIV] < t_div:
                t_div = st.cf[i, C_TDIV]
        if t + h > t_div:
            h = t_div - t
            to_div = True
            to_end = False
        clipped = to_end or to_div
        status, err, h_next = step(st, h)
        rst[R_ERR] = err
        reuse = (status == ACCEPT or status == ACCEPT_REFINED) and ends_at_end(prm)
        if status == ACCEPT_REFINED:
            ist[S_REFINED] += 1
        if status == ACCEPT or status == ACCEPT_REFINED:
            if to_div:
                rst[R_T] = t_div
            elif to_end:
                rst[R_T] = t_end
            else:
                rst[R_T] = t + h
            ist[S_STEPS] += 1
            ist[S_K1] = 0
            ist[S_FRESH] = 0
            if not clipped:
                rst[R_DT] = min(h_next, prm[P_DTMAX])
            else:
                rst[R_DT] = min(max(rst[R_DT], h_next), prm[P_DTMAX])
            if max_end_displacement(st.pos, st.dirn, st.length, st.ref_pos, st.ref_dir,
                                    st.ref_len, n) > 0.45 * prm[P_SKIN]:
                ist[S_REBUILD] = 1
            if ist[S_STEPS] >= max_steps:
                return DONE   # the next call begins with this state's topology, as here
        elif status == STALE:
            ist[S_STALE] += 1
            if ist[S_FRESH] != 0:
                rst[R_DT] = 0.5 * h
                if rst[R_DT] < prm[P_DTMIN]:
                    ist[S_ERR_CELL] = -1
                    return ERR_STEP
            else:
                ist[S_REBUILD] = 1  # k1 stays valid: it was evaluated with a covering list
        else:
            ist[S_REJECTED] += 1
            rst[R_DT] = h_next
            if rst[R_DT] < prm[P_DTMIN]:
                if ist[S_ERR_CELL] >= 0:
                    return ERR_NAN
                return ERR_STEP


@kernel
def evaluate_frame(pos, dirn, length, n, pairs, npairs, prm, diag):
    """Energy and contact diagnostics of a state, without noise (for frames)."""
    noise = np.zeros((n, 6))
    v = np.empty((n, 6))
    return velocities(pos, dirn, length, n, pairs, npairs, prm, noise, v, diag, noise)
