"""Assembly of the generalized forces and velocities of all cells.

Total energy (Supplementary "Equations of motion"):

    E = Σ_i (E_el,i + E_ad,i) + Σ_{i<j} E_cell-cell,ij ,

so that for each cell F_r = -∂E/∂r and F_n = -∂E/∂n.  The pair terms come
from :func:`.contact.pair_contact` over the Verlet list, the surface terms
from :func:`.surface.surface_all`; the fixed per-step noise is added,
and :func:`.drag.constrained_velocity` turns the forces into velocities with
the surface-contact moments computed in the same pass.

The model parameters travel as one float64 vector ``prm`` whose slots are the
module constants below (built by :func:`pack_params`), so that the compiled
loop has a fixed signature.

Per-cell contact diagnostics (docs/architecture.md) are accumulated on the way:
the sum of in-plane contact-force magnitudes, the net contact force, the
contact part of F_n (for the torque of the z components of contact forces,
``|F_n,z| sqrt(1 - n_z²)``) and the number of contacts.
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel
from .contact import pair_contact
from .drag import constrained_velocity
from .surface import surface_all

__all__ = ["pack_params", "velocities", "N_PRM"]

# Slots of the parameter vector.
P_R, P_E0, P_ECYL, P_ESPH, P_SCYL, P_SSPH, P_EPS = 0, 1, 2, 3, 4, 5, 6
P_ETA0, P_ETA1R, P_LAW, P_PHIC, P_SKIN = 7, 8, 9, 10, 11
P_ATOL, P_RTOL, P_DTMIN, P_DTMAX, P_QUASI3D = 12, 13, 14, 15, 16
P_L0, P_LDIV, P_ALPHA, P_ALPHA_SD, P_NOISE_F, P_NOISE_T = 17, 18, 19, 20, 21, 22
N_PRM = 23

LAW_CODES = {"exact": 0, "smooth": 1}


def pack_params(p) -> np.ndarray:
    """The parameter vector of a :class:`~verticalization.params.ModelParams`."""
    v = np.zeros(N_PRM)
    v[P_R] = p.radius
    v[P_E0] = p.E0
    v[P_ECYL] = p.E_cyl
    v[P_ESPH] = p.E_sph
    v[P_SCYL] = p.sigma_cyl
    v[P_SSPH] = p.sigma_sph
    v[P_EPS] = p.adhesion_cutoff * p.radius
    v[P_ETA0] = p.eta0
    v[P_ETA1R] = p.eta1 / p.radius
    v[P_LAW] = LAW_CODES[p.contact_law]
    v[P_PHIC] = p.smooth_angle
    v[P_SKIN] = p.skin * p.radius
    v[P_ATOL] = p.atol
    v[P_RTOL] = p.rtol
    v[P_DTMIN] = p.dt_min
    v[P_DTMAX] = p.dt_max
    v[P_QUASI3D] = 1.0 if p.quasi_3d else 0.0
    v[P_L0] = p.l0
    v[P_LDIV] = p.division_length
    v[P_ALPHA] = p.mean_growth_rate
    v[P_ALPHA_SD] = p.growth_noise * p.mean_growth_rate
    v[P_NOISE_F] = p.noise_force
    v[P_NOISE_T] = p.noise_torque
    return v


@kernel
def velocities(pos, dirn, length, n, pairs, npairs, prm, noise, v, diag, pair_buf):
    """Velocities of all cells and their contact diagnostics; returns the energy.

    Parameters
    ----------
    pos, dirn : (C, 3) centres [µm] and unit directors; only the first n rows are used.
    length : (C,) cylinder lengths [µm].
    pairs : (P, 2) int32 Verlet pairs, the first ``npairs`` used.
    prm : (N_PRM,) parameter vector of :func:`pack_params`.
    noise : (C, 6) fixed noise forces of this step (F_r [pN], F_n [pN µm]).
    v : (C, 6) output: ṙ [µm/s] and ṅ [1/s].
    diag : (C, 8) output: in-plane contact-force magnitude sum [pN], net
        contact force (3) [pN], contact F_n (3) [pN µm], number of contacts.
    pair_buf : (4, 3) scratch.
    """
    R = prm[P_R]
    E0 = prm[P_E0]
    law = int(prm[P_LAW])
    phi_c = prm[P_PHIC]
    energy = 0.0
    F = np.zeros((n, 6))
    for i in range(n):
        for k in range(8):
            diag[i, k] = 0.0
    for p in range(npairs):
        i = pairs[p, 0]
        j = pairs[p, 1]
        e = pair_contact(pos[i], dirn[i], length[i], pos[j], dirn[j], length[j], R, E0, law,
                         phi_c, pair_buf)
        if e <= 0.0:
            continue
        energy += e
        for k in range(3):
            F[i, k] += pair_buf[0, k]
            F[i, 3 + k] += pair_buf[1, k]
            F[j, k] += pair_buf[2, k]
            F[j, 3 + k] += pair_buf[3, k]
            diag[i, 1 + k] += pair_buf[0, k]
            diag[i, 4 + k] += pair_buf[1, k]
            diag[j, 1 + k] += pair_buf[2, k]
            diag[j, 4 + k] += pair_buf[3, k]
        diag[i, 0] += np.sqrt(pair_buf[0, 0] ** 2 + pair_buf[0, 1] ** 2)
        diag[j, 0] += np.sqrt(pair_buf[2, 0] ** 2 + pair_buf[2, 1] ** 2)
        diag[i, 7] += 1.0
        diag[j, 7] += 1.0
    Fr = np.empty(3)
    Fn = np.empty(3)
    vr = np.empty(3)
    vn = np.empty(3)
    for i in range(n):
        nz = dirn[i, 2]
        es, dz, dnz, A0, A1, A2 = surface_all(pos[i, 2], nz, length[i], R, prm[P_ECYL],
                                              prm[P_ESPH], prm[P_SCYL], prm[P_SSPH],
                                              prm[P_EPS])
        energy += es
        for k in range(3):
            Fr[k] = F[i, k] + noise[i, k]
            Fn[k] = F[i, 3 + k] + noise[i, 3 + k]
        Fr[2] -= dz
        Fn[2] -= dnz
        constrained_velocity(dirn[i], Fr, Fn, length[i], prm[P_ETA0], prm[P_ETA1R], A0, A1, A2,
                             vr, vn)
        for k in range(3):
            v[i, k] = vr[k]
            v[i, 3 + k] = vn[k]
    return energy
