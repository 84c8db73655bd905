"""Force terms and the assembly of the generalized forces and velocities of all cells.

Total energy (Supplementary "Equations of motion"):

    E = Σ_i E_surface,i + Σ_{i<j} E_pair,ij ,

so that for each cell F_r = -∂E/∂r and F_n = -∂E/∂n.  Each term is one function with
one signature, chosen by a parameter slot:

* a **pair law** ``pair_term(law, ri, ni, li, rj, nj, lj, prm, out) -> E_ij`` writes the
  generalized forces ``F_ri, F_ni, F_rj, F_nj`` into ``out`` (4, 3) (slot ``pair_law``:
  0 the paper's point-contact Hertz law, 1 the smooth near-parallel Hertz law of
  :mod:`.contact`, 2 an attractive test law, below; with slot ``adhesion_cc`` non-zero,
  laws 0 and 1 add the cell-cell adhesion of :func:`.contact.pair_contact_adhesive`).  The
  energy may have either sign: every listed pair with a non-zero energy contributes (an
  attractive pair is kept);
* a **surface law** ``surface_term(law, z, nz, l, prm) -> (E, dE/dz, dE/dnz, A0, A1, A2)``
  (slot ``surface_law``: 0 the paper's elasticity and adhesion, :func:`.surface.surface_all`),
  which also returns the contact-area moments of the surface drag.

The fixed per-step noise (and external load) is added, and :func:`.drag.constrained_velocity`
turns the forces into velocities.

Assembly, deterministic on any number of threads (numba ``prange``):

1. per pair p (parallel): energy and the four generalized forces into row p of
   ``pair_out`` (P, 5, 3) (row 0: energy; rows 1-4: F_ri, F_ni, F_rj, F_nj);
2. per cell i (parallel): the cell's pair rows are gathered in ascending pair order through
   the list's index (``pair_start``, ``pair_entry``, built with the list), then its surface
   term and mobility solve.  Every sum has a fixed order, so the result does not depend on
   the thread count, and it equals that of a serial loop over the pairs in list order;
3. the total energy is summed serially (pairs in order, then cells).

Colonies below the ``parallel_min`` slot run both passes serially (``*_ser``), with the same
per-element arithmetic and hence the same bits as the parallel ones (``*_par``).

Per-cell contact diagnostics (columns ``D_*`` of :mod:`.layout`): the sum of the in-plane
magnitudes of the pair forces, the net pair force, the pair part of F_n (for the torque of the
z components of contact forces, ``|F_n,z| sqrt(1 - n_z²)``) and the number of interacting pairs.

Attractive test law (``pair_law = 2``; for tests of the assembly, not a model of cells):
the smooth Hertz law plus a well ``E_w(d) = -A (1 - s²)²``, ``s = (d - 2R)/w`` for
``|s| < 1`` (0 outside), with ``A`` = slot ``well_depth`` [pN µm] and ``w`` = ``well_width``
[µm]: negative energy, and attraction for ``2R < d < 2R + w``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .._jit import kernel
from .contact import (_distance_and_gradient, pair_contact, pair_contact_adhesive,
                      write_pair_forces)
from .drag import constrained_velocity
from .layout import (D_FN, D_FORCE, D_FSUM, D_NCONTACT, LAW_CODES, N_DIAG, N_PRM, P_ADH_CC,
                     P_E0, P_ECYL, P_EPS, P_ESPH, P_ETA0, P_ETA1R, P_LAW, P_PARMIN, P_PHIC, P_R,
                     P_SCYL, P_SSPH, P_SURFACE, P_WELL_DEPTH, P_WELL_WIDTH, pack_params)
from .surface import surface_all

__all__ = ["pack_params", "velocities", "assemble", "pair_term", "surface_term", "pair_range",
           "pair_index", "N_PRM", "LAW_CODES"]

LAW_WELL = 2


@kernel
def pair_range(prm):
    """Largest centre-line distance d_p [µm] at which the selected pair law interacts.

    Hertz laws: 2R (the smooth law's blended d is >= d_p; the cell-cell adhesion acts only
    in contact, so it adds no range); the test law: 2R + w."""
    r = 2.0 * prm[P_R]
    if int(prm[P_LAW]) == LAW_WELL:
        r += prm[P_WELL_WIDTH]
    return r


@kernel
def pair_term(law, ri, ni, li, rj, nj, lj, prm, out):
    """Energy [pN µm] of one pair under pair law ``law``; forces into ``out`` (4, 3)."""
    R = prm[P_R]
    if law != LAW_WELL:
        gamma = prm[P_ADH_CC]
        if gamma != 0.0:  # cell-cell adhesion (contact.pair_contact_adhesive)
            return pair_contact_adhesive(ri, ni, li, rj, nj, lj, R, prm[P_E0], law,
                                         prm[P_PHIC], gamma, prm[P_EPS], out)
        return pair_contact(ri, ni, li, rj, nj, lj, R, prm[P_E0], law, prm[P_PHIC], out)
    w = prm[P_WELL_WIDTH]
    two_r = 2.0 * R
    d, gri, gni, gnj = _distance_and_gradient(ri, ni, 0.5 * li, rj, nj, 0.5 * lj, 1,
                                              prm[P_PHIC], two_r + w)
    energy = 0.0
    f = 0.0  # -dE/dd [pN]
    if d < two_r:
        delta = two_r - d
        c = prm[P_E0] * math.sqrt(R)
        sd = math.sqrt(delta)
        energy += c * delta * delta * sd
        f += 2.5 * c * delta * sd
    s = (d - two_r) / w
    if abs(s) < 1.0:
        A = prm[P_WELL_DEPTH]
        q = 1.0 - s * s
        energy -= A * q * q
        f -= 4.0 * A * s * q / w
    write_pair_forces(f, gri, gni, gnj, out)
    return energy


@kernel
def surface_term(law, z, nz, l, prm):
    """``(E, dE/dz, dE/dnz, A0, A1, A2)`` of one cell under surface law ``law``."""
    # law 0, the only one so far: the paper's elasticity and adhesion (Supplementary
    # "Cell-to-surface interactions").
    return surface_all(z, nz, l, prm[P_R], prm[P_ECYL], prm[P_ESPH], prm[P_SCYL],
                       prm[P_SSPH], prm[P_EPS])


@kernel
def pair_index(pairs, npairs, n, start, entry):
    """Each cell's pairs in ascending pair order: ``entry[start[i]:start[i+1]]`` holds
    ``2 p + side`` (side 0: the cell is ``pairs[p, 0]``, 1: ``pairs[p, 1]``)."""
    for i in range(n + 1):
        start[i] = 0
    for p in range(npairs):
        start[pairs[p, 0] + 1] += 1
        start[pairs[p, 1] + 1] += 1
    for i in range(n):
        start[i + 1] += start[i]
    fill = np.empty(n, dtype=np.int64)
    for i in range(n):
        fill[i] = start[i]
    for p in range(npairs):
        a = pairs[p, 0]
        b = pairs[p, 1]
        entry[fill[a]] = 2 * p
        fill[a] += 1
        entry[fill[b]] = 2 * p + 1
        fill[b] += 1


@kernel
def _pair(p, pos, dirn, length, pairs, law, prm, out):
    i = pairs[p, 0]
    j = pairs[p, 1]
    row = out[p]
    row[0, 0] = pair_term(law, pos[i], dirn[i], length[i], pos[j], dirn[j], length[j], prm,
                          row[1:5])


@kernel(parallel=True)
def _pair_pass_par(pos, dirn, length, pairs, npairs, prm, out):
    law = int(prm[P_LAW])
    for p in prange(npairs):
        _pair(p, pos, dirn, length, pairs, law, prm, out)


@kernel
def _pair_pass_ser(pos, dirn, length, pairs, npairs, prm, out):
    law = int(prm[P_LAW])
    for p in range(npairs):
        _pair(p, pos, dirn, length, pairs, law, prm, out)


@kernel
def _pair_pass(pos, dirn, length, pairs, npairs, prm, out, par):
    if par:
        _pair_pass_par(pos, dirn, length, pairs, npairs, prm, out)
    else:
        _pair_pass_ser(pos, dirn, length, pairs, npairs, prm, out)


@kernel
def _cell(i, pos, dirn, length, start, entry, pout, prm, noise, v, diag, buf):
    """Gather cell i's pair forces in list order, add its surface term, solve its mobility."""
    for k in range(N_DIAG):
        diag[i, k] = 0.0
    F = buf[i]
    for k in range(6):
        F[k] = 0.0
    for q in range(start[i], start[i + 1]):
        e = entry[q]
        p = e >> 1
        if pout[p, 0, 0] == 0.0:
            continue  # not interacting
        side = 2 * (e & 1)
        fr = pout[p, 1 + side]
        fn = pout[p, 2 + side]
        for k in range(3):
            F[k] += fr[k]
            F[3 + k] += fn[k]
            diag[i, D_FORCE + k] += fr[k]
            diag[i, D_FN + k] += fn[k]
        diag[i, D_FSUM] += np.sqrt(fr[0] ** 2 + fr[1] ** 2)
        diag[i, D_NCONTACT] += 1.0
    es, dz, dnz, A0, A1, A2 = surface_term(int(prm[P_SURFACE]), pos[i, 2], dirn[i, 2],
                                           length[i], prm)
    buf[i, 6] = es
    for k in range(6):
        F[k] += noise[i, k]
    F[2] -= dz
    F[5] -= dnz
    constrained_velocity(dirn[i], F[0:3], F[3:6], length[i], prm[P_ETA0], prm[P_ETA1R], A0, A1,
                         A2, v[i, 0:3], v[i, 3:6])


@kernel(parallel=True)
def _cell_pass_par(pos, dirn, length, n, start, entry, pout, prm, noise, v, diag, buf):
    for i in prange(n):
        _cell(i, pos, dirn, length, start, entry, pout, prm, noise, v, diag, buf)


@kernel
def _cell_pass_ser(pos, dirn, length, n, start, entry, pout, prm, noise, v, diag, buf):
    for i in range(n):
        _cell(i, pos, dirn, length, start, entry, pout, prm, noise, v, diag, buf)


@kernel
def _cell_pass(pos, dirn, length, n, start, entry, pout, prm, noise, v, diag, buf, par):
    if par:
        _cell_pass_par(pos, dirn, length, n, start, entry, pout, prm, noise, v, diag, buf)
    else:
        _cell_pass_ser(pos, dirn, length, n, start, entry, pout, prm, noise, v, diag, buf)


@kernel
def assemble(pos, dirn, length, n, pairs, npairs, start, entry, pout, prm, noise, v, diag,
             buf):
    """Velocities of all cells and their contact diagnostics; returns the energy [pN µm].

    Parameters
    ----------
    pos, dirn : (C, 3) centres [µm] and unit directors; only the first n rows are used.
    length : (C,) cylinder lengths [µm].
    pairs : (P, 2) int32 pair list, the first ``npairs`` used; ``start`` (C + 1,) and
        ``entry`` (2P,) its per-cell index (:func:`pair_index`).
    pout : (P, 5, 3) scratch: per-pair energy and generalized forces.
    prm : (N_PRM,) parameter vector of :func:`pack_params`.
    noise : (C, 6) fixed generalized forces of this step (F_r [pN], F_n [pN µm]).
    v : (C, 6) output: ṙ [µm/s] and ṅ [1/s].
    diag : (C, N_DIAG) output: diagnostics (module docstring).
    buf : (C, >= 7) scratch.
    """
    par = n >= prm[P_PARMIN]
    _pair_pass(pos, dirn, length, pairs, npairs, prm, pout, par)
    _cell_pass(pos, dirn, length, n, start, entry, pout, prm, noise, v, diag, buf, par)
    energy = 0.0
    for p in range(npairs):
        energy += pout[p, 0, 0]
    for i in range(n):
        energy += buf[i, 6]
    return energy


@kernel
def velocities(pos, dirn, length, n, pairs, npairs, prm, noise, v, diag, pair_buf):
    """:func:`assemble` for a bare pair list (builds its index and scratch; for tests and
    one-off evaluations).  ``pair_buf`` is unused (kept for the signature)."""
    start = np.empty(n + 1, dtype=np.int64)
    entry = np.empty(max(2 * npairs, 1), dtype=np.int64)
    pair_index(pairs, npairs, n, start, entry)
    pout = np.zeros((max(npairs, 1), 5, 3))
    buf = np.zeros((max(n, 1), 8))
    return assemble(pos, dirn, length, n, pairs, npairs, start, entry, pout, prm, noise, v,
                    diag, buf)
