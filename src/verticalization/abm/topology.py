"""Topology of the colony: growth bookkeeping, division and quasi-3D removal.

Growth (Supplementary "Cell model"): the volume grows exponentially at the cell's rate
alpha, so the cylinder length follows ``l(t + τ) = (l(t) + 4R/3) e^{α τ} - 4R/3`` and a
cell of length ``l`` reaches the division length ``l_div = 2 l0 + 2R`` after
:func:`division_delay`.  The integrator clips its steps at the next division time, so
division happens at exactly ``l_div``.

Division (Methods): the mother (centre r, director n) is replaced by two daughters of
length l0 at ``r ± (R + l0/2) n`` with the mother's director, each with a growth rate
drawn from N(<alpha>, sd²) (redrawn until positive).  Removal (quasi-3D model only): a
cell whose lowest point ``z - (l/2)|n_z|`` is above R has lost surface contact and is
removed (the last live row moves into its slot).  Both write an event row.
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel
from .curved import local_nz, max_penetration
from .layout import (BORN_TILTED, C_ALPHA, C_BIRTH, C_TDIV, EVD_A, EVD_B, EVD_DIR,
                     EVD_PARENT, EVD_POS, EVD_TIME, EVR_DIR, EVR_ID, EVR_LEN, EVR_POS,
                     EVR_TIME, I_ID, I_PARENT, I_REORIENTED, P_ALPHA, P_ALPHA_SD, P_L0,
                     P_LDIV, P_QUASI3D, P_R, R_T, S_K1, S_N, S_NDIV, S_NEXT_ID, S_NREM,
                     S_REBUILD)
from .rng import normal

__all__ = ["division_delay", "draw_growth_rate", "grown_length", "init_cell", "topology", "DONE",
           "NEED_CAPACITY", "FLUSH_EVENTS"]

# Status codes (shared with the integrator).
DONE, NEED_CAPACITY, FLUSH_EVENTS = 0, 1, 3
#: |n_z| above which a cell counts as tilted for the reorientation events.
TILT = 0.25



@kernel(inline="always")
def grown_length(l, rate, t, third):
    """The cylinder length a time t after it was ``l``: ``(l + third) e^(rate t) - third``,
    ``third`` = 4R/3 (exact growth; the steppers evaluate their stages' lengths with it, so
    that lengths carry no integration error).  ``rate t`` is multiplied in this order."""
    return (l + third) * np.exp(rate * t) - third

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
def init_cell(st, i, cid, parent, t, l, alpha):
    """Fill the bookkeeping of a newborn cell in slot ``i`` (declared ``init`` values,
    then its length, growth rate, birth and division times, id and parent)."""
    for k in range(st.cf.shape[1]):
        st.cf[i, k] = st.cf_init[k]
    for k in range(st.ci.shape[1]):
        st.ci[i, k] = st.ci_init[k]
    st.length[i] = l
    st.cf[i, C_ALPHA] = alpha
    st.cf[i, C_BIRTH] = t
    st.cf[i, C_TDIV] = t + division_delay(l, alpha, st.prm[P_R], st.prm[P_LDIV])
    st.ci[i, I_ID] = cid
    st.ci[i, I_PARENT] = parent


@kernel
def _move_cell(st, dst, src):
    for k in range(3):
        st.pos[dst, k] = st.pos[src, k]
        st.dirn[dst, k] = st.dirn[src, k]
        st.ref_pos[dst, k] = st.ref_pos[src, k]
        st.ref_dir[dst, k] = st.ref_dir[src, k]
    st.length[dst] = st.length[src]
    st.ref_len[dst] = st.ref_len[src]
    for k in range(st.cf.shape[1]):
        st.cf[dst, k] = st.cf[src, k]
    for k in range(st.ci.shape[1]):
        st.ci[dst, k] = st.ci[src, k]
    # The recorder's ring buffer and contact record move with the row (.events); with the
    # recorder off they are one placeholder row.
    if st.trace.shape[0] > max(dst, src):
        st.trace[dst] = st.trace[src]
        st.contact_rec[dst] = st.contact_rec[src]


@kernel
def _divide(st, i, t):
    pos, dirn, ist, prm = st.pos, st.dirn, st.ist, st.prm
    n = ist[S_N]
    shift = prm[P_R] + 0.5 * prm[P_L0]
    mother = st.ci[i, I_ID]
    a = ist[S_NEXT_ID]
    b = a + 1
    ist[S_NEXT_ID] += 2
    e = st.ev_div[ist[S_NDIV]]
    e[EVD_TIME] = t
    e[EVD_PARENT] = mother
    e[EVD_A] = a
    e[EVD_B] = b
    for k in range(3):
        e[EVD_POS + k] = pos[i, k]
        e[EVD_DIR + k] = dirn[i, k]
        pos[n, k] = pos[i, k] - shift * dirn[i, k]
        pos[i, k] = pos[i, k] + shift * dirn[i, k]
        dirn[n, k] = dirn[i, k]
    ist[S_NDIV] += 1
    alpha_a = draw_growth_rate(st.rng, prm[P_ALPHA], prm[P_ALPHA_SD])
    alpha_b = draw_growth_rate(st.rng, prm[P_ALPHA], prm[P_ALPHA_SD])
    init_cell(st, i, a, mother, t, prm[P_L0], alpha_a)
    init_cell(st, n, b, mother, t, prm[P_L0], alpha_b)
    # a daughter born tilted relative to the local normal at its own centre (the plane:
    # both daughters share the mother's |n_z|)
    for k in (i, n):
        if local_nz(pos[k, 0], pos[k, 1], pos[k, 2], dirn[k, 0], dirn[k, 1], dirn[k, 2],
                    prm) > TILT:
            st.ci[k, I_REORIENTED] = BORN_TILTED
    ist[S_N] = n + 1


@kernel
def _remove(st, i, t):
    ist = st.ist
    e = st.ev_rem[ist[S_NREM]]
    e[EVR_TIME] = t
    e[EVR_ID] = st.ci[i, I_ID]
    for k in range(3):
        e[EVR_POS + k] = st.pos[i, k]
        e[EVR_DIR + k] = st.dirn[i, k]
    e[EVR_LEN] = st.length[i]
    ist[S_NREM] += 1
    last = ist[S_N] - 1
    if i != last:
        _move_cell(st, i, last)
    ist[S_N] = last


@kernel
def topology(st):
    """Divisions and removals due at the current time; returns a status code.

    Returns ``NEED_CAPACITY`` (cell arrays full) or ``FLUSH_EVENTS`` (event buffer
    full) before changing anything that the retry would repeat.  A change of the
    population invalidates the pair list and k1.
    """
    ist = st.ist
    t = st.rst[R_T]
    tol = 1e-12 * max(1.0, abs(t))
    changed = False
    i = 0
    while i < ist[S_N]:
        if st.cf[i, C_TDIV] <= t + tol:
            if ist[S_N] >= st.pos.shape[0]:
                return NEED_CAPACITY
            if ist[S_NDIV] >= st.ev_div.shape[0]:
                return FLUSH_EVENTS
            _divide(st, i, t)
            changed = True
        i += 1
    if st.prm[P_QUASI3D] > 0.5:
        R = st.prm[P_R]
        i = 0
        while i < ist[S_N]:
            # no point of the centre line within R of the substrate (the plane:
            # the lowest point above R)
            if max_penetration(st.pos[i, 0], st.pos[i, 1], st.pos[i, 2], st.dirn[i, 0],
                               st.dirn[i, 1], st.dirn[i, 2], 0.5 * st.length[i],
                               st.prm) < 0.0:
                if ist[S_NREM] >= st.ev_rem.shape[0]:
                    return FLUSH_EVENTS
                _remove(st, i, t)
                changed = True
            else:
                i += 1
    if changed:
        ist[S_REBUILD] = 1
        ist[S_K1] = 0
    return DONE
