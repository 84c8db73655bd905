"""One force evaluation of the step loop, with the pair-list guarantee.

:func:`evaluate` is what every stage of every stepper calls (the substeps of rkc-mr's
refinement evaluate their few cells with :mod:`.multirate`'s own guard): it refuses
(returns False) a state at which the current pair list might miss an interacting pair
(:func:`.neighbours.list_covers`, unless the ``list_guard`` slot is 0), checks the list
against brute force in the debug mode (slot ``check_pairs``: counters ``pair_checks``
and ``missed_pairs``), and assembles the velocities (:func:`.forces.assemble`).
"""

from __future__ import annotations

from .._jit import kernel
from .forces import assemble, pair_range
from .layout import P_CHECK, P_GUARD, P_PARMIN, P_SKIN, S_CHECKS, S_EVALS, S_MISSED, S_N, S_NPAIRS
from .neighbours import list_covers, missed_pairs

__all__ = ["evaluate", "covered"]


@kernel
def covered(st, pos, dirn, length):
    """Whether the pair list holds every interacting pair of the state (pos, dirn, length)."""
    if st.prm[P_GUARD] < 0.5:
        return True
    return list_covers(pos, dirn, length, st.ref_pos, st.ref_dir, st.ref_len, st.ist[S_N],
                       st.prm[P_SKIN], st.cell_buf[:, 7], st.ist[S_N] >= st.prm[P_PARMIN])


@kernel
def evaluate(st, pos, dirn, length, v, diag):
    """Velocities ``v`` (C, 6) and diagnostics ``diag`` at (pos, dirn, length) with the
    step's noise ``st.noise``; False (nothing evaluated) if the list does not cover it."""
    n = st.ist[S_N]
    if not covered(st, pos, dirn, length):
        return False
    npairs = st.ist[S_NPAIRS]
    if st.prm[P_CHECK] > 0.5:
        st.ist[S_CHECKS] += 1
        st.ist[S_MISSED] += missed_pairs(pos, dirn, length, n, st.pairs, npairs,
                                         pair_range(st.prm))
    assemble(pos, dirn, length, n, st.pairs, npairs, st.pair_start, st.pair_entry,
             st.pair_out, st.prm, st.noise, v, diag, st.cell_buf)
    st.ist[S_EVALS] += 1
    return True
