"""Online event tracking at each accepted state: the peak in-plane contact force of every
cell since it was armed, the reorientation events, and the recorder of per-event traces
and contact records.

A cell is *armed* at birth if it is born lying down (|n_z| <= 0.25) and otherwise once it
first lies down (a daughter of a tilted mother is not an event).  While armed, its peak
in-plane contact-force sum (diagnostic ``force_inplane_sum``) and the state at the peak
(time, centre, length, pressure = force / footprint perimeter ``2 l sqrt(1 - n_z²) + 2πR``,
contact torque, |n_z|) are kept in its bookkeeping columns; when |n_z| first exceeds 0.25
the event row is written from them (Fig. 2a-c and Supplementary Fig. 5).

The recorder (slot ``record`` = 1; settings :class:`.recording.RecordSettings`) works on the
same states and the same diagnostics, without evaluating anything again:

* **trace samples** (``force_inplane_sum``, pressure, torque, |n_z| as above) of every cell
  that has not yet reoriented go into its ring buffer ``State.trace[i]`` (float32, time
  kept as the time since the cell's birth), at the first accepted state at or after each
  multiple of the cadence (slot ``record_cadence``; 0: every accepted state), at the
  cell's birth (its first state) and at the event (the state where |n_z| first exceeds
  0.25).  The engine's steps are not shortened for the samples (the dynamics do not depend
  on the recorder), so a sample lies up to one step after its multiple of the cadence;
  the peak itself (t_r) is a state of every accepted step, kept in the event row;
* **the contact record** is taken whenever the armed cell's force sum reaches a new peak,
  from the pair law at the evaluated state (:func:`.forces.pair_law` over the cell's listed
  pairs, the same arithmetic as the assembly, so the forces are those of k1): per
  interacting neighbour the magnitude of the in-plane part of the contact force on the
  cell, its direction from the cell's in-plane axis (``atan2``, radians), its point of
  application along the axis ``s = F_n·F_r / |F_r|²`` (exact for the point contact; the
  torque-equivalent point for the smooth law), clipped to ``±l/2``, and the neighbour id;
* **commit**: when the event fires, the ring buffer (oldest sample first; the current
  state included) goes to the ``traces`` rows and the contact record to the ``contacts``
  rows, and the cell's trace stays open: its samples at the cadence go straight to the
  ``traces`` rows until ``record_after`` seconds after the event.

Division ends a cell: its daughters start empty buffers (a mother's open after-trace ends
at the division; the buffer of a mother that never reoriented is dropped, as her
event can no longer happen).  A removed cell's buffer is dropped with it
(the removal moves the last cell's buffer into the freed slot with its row).

Rows are buffered in ``State.ev_trace`` / ``State.ev_contact``; when a commit might not fit,
:func:`track_events` returns ``FLUSH_EVENTS`` and the driver flushes and calls it again:
the pass is idempotent for the cells it has already handled.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel
from ..shapes import footprint_perimeter
from .curved import lifting_torque
from .layout import (BORN_TILTED, C_BIRTH, C_PK_F, C_PK_L, C_PK_NZ, C_PK_P, C_PK_T, C_PK_TAU,
                     C_PK_X, C_TR_NEXT, C_TR_STOP, D_FN, D_FSUM, EVC_ANGLE, EVC_FORCE, EVC_ID,
                     EVC_NB, EVC_POS, EVO_FORCE, EVO_ID, EVO_LEN, EVO_NZ, EVO_POS, EVO_PRESSURE,
                     EVO_TIME, EVO_TORQUE, EVO_TVERT, EVT_FORCE, EVT_ID, EVT_NZ, EVT_PRESSURE,
                     EVT_TIME, EVT_TORQUE, I_CREC, I_ID, I_REORIENTED, I_TR_COUNT, I_TR_HEAD,
                     P_R, P_REC_AFTER, P_REC_CADENCE, P_RECORD, R_T, S_CDROP, S_NCONTACT,
                     S_NREO, S_NTRACE, S_N, P_LAW)
from .forces import pair_law
from .topology import DONE, FLUSH_EVENTS, TILT

__all__ = ["track_events", "record_contacts", "next_sample_time"]


@kernel
def next_sample_time(t, cadence):
    """The time of the next trace sample after one taken at ``t`` [s]."""
    if cadence <= 0.0:
        return t + 1e-12 * max(1.0, abs(t))  # every later accepted state
    return (math.floor(t / cadence + 1e-6) + 1.0) * cadence


@kernel
def record_contacts(st, i):
    """The contact record of cell ``i`` at the current (k1) state into
    ``st.contact_rec[i]`` (module docstring); returns the number of contacts."""
    cap = st.contact_rec.shape[1]
    ci = st.ci
    pos, dirn, length = st.pos, st.dirn, st.length
    law = int(st.prm[P_LAW])
    ax0, ax1 = dirn[i, 0], dirn[i, 1]
    norm = math.sqrt(ax0 * ax0 + ax1 * ax1)
    if norm > 1e-12:
        ax0, ax1 = ax0 / norm, ax1 / norm
    else:
        ax0, ax1 = 1.0, 0.0
    half = 0.5 * length[i]
    m = 0
    for q in range(st.pair_start[i], st.pair_start[i + 1]):
        e = st.pair_entry[q]
        p = e >> 1
        a = st.pairs[p, 0]
        b = st.pairs[p, 1]
        energy, f, gri, gni, gnj = pair_law(
            law, pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1], pos[a, 2] - pos[b, 2],
            dirn[a, 0], dirn[a, 1], dirn[a, 2], 0.5 * length[a],
            dirn[b, 0], dirn[b, 1], dirn[b, 2], 0.5 * length[b], st.prm)
        if energy == 0.0:
            continue  # not interacting
        if (e & 1) == 0:
            fr0, fr1, fr2 = f * gri[0], f * gri[1], f * gri[2]
            fn0, fn1, fn2 = f * gni[0], f * gni[1], f * gni[2]
        else:
            fr0, fr1, fr2 = -f * gri[0], -f * gri[1], -f * gri[2]
            fn0, fn1, fn2 = f * gnj[0], f * gnj[1], f * gnj[2]
        mag = math.sqrt(fr0 * fr0 + fr1 * fr1)
        if mag <= 0.0:
            continue
        if m >= cap:
            st.ist[S_CDROP] += 1
            continue
        f2 = fr0 * fr0 + fr1 * fr1 + fr2 * fr2
        s = (fn0 * fr0 + fn1 * fr1 + fn2 * fr2) / f2
        j = b if (e & 1) == 0 else a
        rec = st.contact_rec[i, m]
        rec[0] = ci[j, I_ID]
        rec[1] = mag
        rec[2] = math.atan2(fr0 * (-ax1) + fr1 * ax0, fr0 * ax0 + fr1 * ax1)
        rec[3] = min(max(s, -half), half)
        m += 1
    return m


@kernel
def _trace_row(st, cid, t, f, p, tau, nz):
    e = st.ev_trace[st.ist[S_NTRACE]]
    e[EVT_ID] = cid
    e[EVT_TIME] = t
    e[EVT_FORCE] = f
    e[EVT_PRESSURE] = p
    e[EVT_TORQUE] = tau
    e[EVT_NZ] = nz
    st.ist[S_NTRACE] += 1


@kernel
def _push(st, i, t, f, p, tau, nz):
    """One sample into cell ``i``'s ring buffer (the oldest is overwritten when full)."""
    L = st.trace.shape[1]
    h = st.ci[i, I_TR_HEAD]
    s = st.trace[i, h]
    s[0] = t - st.cf[i, C_BIRTH]
    s[1] = f
    s[2] = p
    s[3] = tau
    s[4] = nz
    st.ci[i, I_TR_HEAD] = (h + 1) % L
    if st.ci[i, I_TR_COUNT] < L:
        st.ci[i, I_TR_COUNT] += 1


@kernel
def _commit(st, i, cid):
    """The ring buffer (oldest first) and the contact record of cell ``i`` to the rows."""
    L = st.trace.shape[1]
    count = st.ci[i, I_TR_COUNT]
    start = st.ci[i, I_TR_HEAD] - count
    if start < 0:
        start += L
    birth = st.cf[i, C_BIRTH]
    for k in range(count):
        s = st.trace[i, (start + k) % L]
        _trace_row(st, cid, birth + np.float64(s[0]), s[1], s[2], s[3], s[4])
    st.ci[i, I_TR_COUNT] = 0
    st.ci[i, I_TR_HEAD] = 0
    for k in range(st.ci[i, I_CREC]):
        rec = st.contact_rec[i, k]
        e = st.ev_contact[st.ist[S_NCONTACT]]
        e[EVC_ID] = cid
        e[EVC_NB] = rec[0]
        e[EVC_FORCE] = rec[1]
        e[EVC_ANGLE] = rec[2]
        e[EVC_POS] = rec[3]
        st.ist[S_NCONTACT] += 1
    st.ci[i, I_CREC] = 0


@kernel
def track_events(st):
    """Update the peaks from ``st.diag`` (the diagnostics of the current state), write the
    reorientation rows due and run the recorder (module docstring).

    The caller guarantees room for ``n`` reorientation rows.  Returns ``DONE``, or
    ``FLUSH_EVENTS`` when the trace or contact rows might not fit (call again after
    flushing them)."""
    cf, ci, ist, diag = st.cf, st.ci, st.ist, st.diag
    t = st.rst[R_T]
    R = st.prm[P_R]
    record = st.prm[P_RECORD] > 0.5
    cadence = st.prm[P_REC_CADENCE]
    after = st.prm[P_REC_AFTER]
    L = st.trace.shape[1]
    tol = 1e-9 * max(1.0, abs(t))
    for i in range(ist[S_N]):
        if record and (ist[S_NTRACE] + L + 1 > st.ev_trace.shape[0]
                       or ist[S_NCONTACT] + st.contact_rec.shape[1] > st.ev_contact.shape[0]):
            return FLUSH_EVENTS
        # verticality and lifting torque relative to the local normal of the substrate
        # (the plane: |n_z| and |F_n,z| cos theta)
        nz, tau = lifting_torque(st.pos[i, 0], st.pos[i, 1], st.pos[i, 2], st.dirn[i, 0],
                                 st.dirn[i, 1], st.dirn[i, 2], diag[i, D_FN],
                                 diag[i, D_FN + 1], diag[i, D_FN + 2], st.prm)
        f = diag[i, D_FSUM]
        sampled = False
        if record and t >= cf[i, C_TR_NEXT] - (tol if cadence > 0.0 else 0.0):
            sampled = True
            cf[i, C_TR_NEXT] = next_sample_time(t, cadence)
            p = f / footprint_perimeter(st.length[i], nz, R)
            if ci[i, I_REORIENTED] == 1:
                if cf[i, C_TR_STOP] >= 0.0:  # the open trace after the event
                    _trace_row(st, ci[i, I_ID], t, f, p, tau, nz)
                    if t >= cf[i, C_TR_STOP] - tol:
                        cf[i, C_TR_STOP] = -1.0
            else:
                _push(st, i, t, f, p, tau, nz)
        if ci[i, I_REORIENTED] == BORN_TILTED:
            # Born above the threshold (daughter of a tilted mother): not an event;
            # armed once the cell lies down, with its peak counted from then on.
            if nz > TILT:
                continue
            ci[i, I_REORIENTED] = 0
            cf[i, C_PK_F] = -1.0
        if ci[i, I_REORIENTED] != 0:
            continue
        if f > cf[i, C_PK_F]:
            cf[i, C_PK_F] = f
            cf[i, C_PK_T] = t
            for k in range(3):
                cf[i, C_PK_X + k] = st.pos[i, k]
            cf[i, C_PK_L] = st.length[i]
            cf[i, C_PK_P] = f / footprint_perimeter(st.length[i], nz, R)
            cf[i, C_PK_TAU] = tau
            cf[i, C_PK_NZ] = nz
            if record:
                ci[i, I_CREC] = record_contacts(st, i)
        if nz > TILT:
            e = st.ev_reo[ist[S_NREO]]
            e[EVO_ID] = ci[i, I_ID]
            e[EVO_TIME] = cf[i, C_PK_T]
            for k in range(3):
                e[EVO_POS + k] = cf[i, C_PK_X + k]
            e[EVO_LEN] = cf[i, C_PK_L]
            e[EVO_FORCE] = max(cf[i, C_PK_F], 0.0)
            e[EVO_PRESSURE] = cf[i, C_PK_P]
            e[EVO_TORQUE] = cf[i, C_PK_TAU]
            e[EVO_NZ] = cf[i, C_PK_NZ]
            e[EVO_TVERT] = t
            ist[S_NREO] += 1
            ci[i, I_REORIENTED] = 1
            if record:
                if not sampled:  # the trace always holds the event's own state
                    _push(st, i, t, f, f / footprint_perimeter(st.length[i], nz, R),
                          tau, nz)
                _commit(st, i, ci[i, I_ID])
                cf[i, C_TR_STOP] = t + after if after > 0.0 else -1.0
    return DONE
