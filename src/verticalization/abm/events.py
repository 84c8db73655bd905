"""Online event tracking at each accepted state: the peak in-plane contact force of every
cell since it was armed, and the reorientation events.

A cell is *armed* at birth if it is born lying down (|n_z| <= 0.25) and otherwise once it
first lies down (a daughter of a tilted mother is not an event).  While armed, its peak
in-plane contact-force sum (diagnostic ``force_inplane_sum``) and the state at the peak
(time, centre, length, pressure = force / footprint perimeter ``2 l sqrt(1 - n_z²) + 2πR``,
contact torque, |n_z|) are kept in its bookkeeping columns; when |n_z| first exceeds 0.25
the event row is written from them (Fig. 2a-c and Supplementary Fig. 5).
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel
from ..shapes import footprint_perimeter
from .layout import (BORN_TILTED, C_PK_F, C_PK_L, C_PK_NZ, C_PK_P, C_PK_T, C_PK_TAU, C_PK_X,
                     D_FN, D_FSUM, EVO_FORCE, EVO_ID, EVO_LEN, EVO_NZ, EVO_POS, EVO_PRESSURE,
                     EVO_TIME, EVO_TORQUE, EVO_TVERT, I_ID, I_REORIENTED, P_R, R_T, S_N, S_NREO)
from .topology import TILT

__all__ = ["track_events"]


@kernel
def track_events(st):
    """Update the peaks from ``st.diag`` (the diagnostics of the current state) and write
    the reorientation rows due.  The caller guarantees room for ``n`` rows."""
    cf, ci, ist, diag = st.cf, st.ci, st.ist, st.diag
    t = st.rst[R_T]
    R = st.prm[P_R]
    for i in range(ist[S_N]):
        nz = abs(st.dirn[i, 2])
        if ci[i, I_REORIENTED] == BORN_TILTED:
            # Born above the threshold (daughter of a tilted mother): not an event;
            # armed once the cell lies down, with its peak counted from then on.
            if nz > TILT:
                continue
            ci[i, I_REORIENTED] = 0
            cf[i, C_PK_F] = -1.0
        if ci[i, I_REORIENTED] != 0:
            continue
        f = diag[i, D_FSUM]
        if f > cf[i, C_PK_F]:
            cf[i, C_PK_F] = f
            cf[i, C_PK_T] = t
            for k in range(3):
                cf[i, C_PK_X + k] = st.pos[i, k]
            cf[i, C_PK_L] = st.length[i]
            cf[i, C_PK_P] = f / footprint_perimeter(st.length[i], nz, R)
            cf[i, C_PK_TAU] = abs(diag[i, D_FN + 2]) * np.sqrt(max(0.0, 1.0 - nz * nz))
            cf[i, C_PK_NZ] = nz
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
