"""Force terms and the assembly of the generalized forces and velocities of all cells.

Total energy (Supplementary "Equations of motion"):

    E = Σ_i E_surface,i + Σ_{i<j} E_pair,ij ,

so that for each cell F_r = -∂E/∂r and F_n = -∂E/∂n.  Each term is one function with
one signature, chosen by a parameter slot:

* a **pair law** ``pair_law(law, w0x, w0y, w0z, nix, niy, niz, hi, njx, njy, njz, hj, prm)
  -> (E, f, dd/dr_i, dd/dn_i, dd/dn_j)``, a function of one centre-line distance ``d``
  (``f = -dE/dd``; :func:`pair_term` is its array form, writing the generalized forces
  ``F_ri, F_ni, F_rj, F_nj`` into ``out`` (4, 3)) (slot ``pair_law``:
  0 the paper's point-contact Hertz law, 1 the smooth near-parallel Hertz law of
  :mod:`.contact`, 2 an attractive test law, below; with slot ``adhesion_cc`` non-zero,
  laws 0 and 1 add the cell-cell adhesion of :func:`.contact.pair_contact_adhesive`).  The
  energy may have either sign: every listed pair with a non-zero energy contributes (an
  attractive pair is kept);
* a **surface law** ``surface_term(law, z, nz, l, prm) -> (E, dE/dz, dE/dnz, A0, A1, A2)``
  (slot ``surface_law``: 0 the paper's elasticity and adhesion, :func:`.surface.surface_all`),
  which also returns the contact-area moments of the surface drag.

The fixed per-step noise (and external load) is added, and :func:`.drag.velocity` (the
scalar form of :func:`.drag.constrained_velocity`) turns the forces into velocities.

Assembly, deterministic on any number of threads (numba ``prange``):

1. per pair p (parallel): energy and the generalized forces into row p of a flat view of
   ``pair_out`` (:data:`PAIR_ROW` = 11 doubles: E, F_ri, F_ni, F_nj (F_rj = -F_ri exactly)
   and the in-plane magnitude of F_ri);
2. per cell i (parallel): the cell's pair rows are gathered in ascending pair order through
   the list's index (``pair_start``, ``pair_entry``, built with the list), then its surface
   term and mobility solve.  Every sum has a fixed order, so the result does not depend on
   the thread count, and it equals that of a serial loop over the pairs in list order;
3. the total energy is summed serially (pairs in order, then cells).

Colonies below the ``parallel_min`` slot take the serial path, :func:`_assemble_ser`: one
pass over the pairs that adds each pair's forces to both of its cells at once (no pair rows,
no index).  Each cell then receives its contributions in the same (ascending pair) order
and from the same arithmetic as in the parallel gather, so both paths give the same bits.

The pair laws run on scalars read straight from the state arrays (``w0 = r_i - r_j``, the
directors' components, half lengths): no array views are made per pair.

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
from .contact import distance_gradient, hertz_adhesive, write_pair_forces
from .drag import velocity
from .layout import (D_FN, D_FORCE, D_FSUM, D_NCONTACT, LAW_CODES, N_DIAG, N_PRM, P_ADH_CC,
                     P_ECYL, P_EPS, P_ESPH, P_ETA0, P_ETA1R, P_HERTZ_C, P_LAW, P_PARMIN, P_PHIC, P_R,
                     P_SCYL, P_SSPH, P_SUBSTRATE, P_SURFACE, P_WELL_DEPTH, P_WELL_WIDTH,
                     pack_params)
from .curved import finish as curved_finish
from .curved import normal_at
from .surface import surface_all

__all__ = ["pack_params", "velocities", "assemble", "assemble_subset", "subset_pairs",
           "refinish", "pair_law", "pair_term", "PAIR_ROW", "surface_term", "pair_range",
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
def pair_law(law, w0x, w0y, w0z, nix, niy, niz, hi, njx, njy, njz, hj, prm):
    """Pair law ``law`` on scalars (``w0 = r_i - r_j``, half lengths ``h``):
    ``(E, f, gri, gni, gnj)``, the energy [pN µm], ``f = -dE/dd`` [pN] and the distance
    gradients ``dd/dr_i`` (``dd/dr_j = -dd/dr_i``), ``dd/dn_i``, ``dd/dn_j`` (3-tuples);
    the generalized forces are ``f`` times the gradients (:func:`.contact.write_pair_forces`).
    """
    R = prm[P_R]
    if law != LAW_WELL:
        # Hertz contact plus the cell-cell adhesion of slot adhesion_cc (0: none, exact
        # zeros added; contact.hertz_adhesive)
        f, energy, gri, gni, gnj = hertz_adhesive(w0x, w0y, w0z, nix, niy, niz, hi, njx, njy,
                                                  njz, hj, R, prm[P_HERTZ_C], law, prm[P_PHIC],
                                                  prm[P_ADH_CC], prm[P_EPS])
        return energy, f, gri, gni, gnj
    w = prm[P_WELL_WIDTH]
    two_r = 2.0 * R
    d, gri, gni, gnj = distance_gradient(w0x, w0y, w0z, nix, niy, niz, hi, njx, njy, njz, hj,
                                         1, prm[P_PHIC], two_r + w)
    energy = 0.0
    f = 0.0  # -dE/dd [pN]
    if d < two_r:
        delta = two_r - d
        c = prm[P_HERTZ_C]
        sd = math.sqrt(delta)
        energy += c * delta * delta * sd
        f += 2.5 * c * delta * sd
    s = (d - two_r) / w
    if abs(s) < 1.0:
        A = prm[P_WELL_DEPTH]
        q = 1.0 - s * s
        energy -= A * q * q
        f -= 4.0 * A * s * q / w
    return energy, f, gri, gni, gnj


@kernel
def pair_term(law, ri, ni, li, rj, nj, lj, prm, out):
    """Energy [pN µm] of one pair under pair law ``law``; forces into ``out`` (4, 3)."""
    energy, f, gri, gni, gnj = pair_law(law, ri[0] - rj[0], ri[1] - rj[1], ri[2] - rj[2],
                                        ni[0], ni[1], ni[2], 0.5 * li, nj[0], nj[1], nj[2],
                                        0.5 * lj, prm)
    write_pair_forces(f, gri, gni, gnj, out)
    return energy


@kernel(inline="always")
def _pair_of(p, pos, dirn, length, pairs, law, prm):
    """:func:`pair_law` of listed pair ``p`` (read straight from the state arrays)."""
    i = pairs[p, 0]
    j = pairs[p, 1]
    return pair_law(law, pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2],
                    dirn[i, 0], dirn[i, 1], dirn[i, 2], 0.5 * length[i],
                    dirn[j, 0], dirn[j, 1], dirn[j, 2], 0.5 * length[j], prm)


@kernel(inline="always")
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


#: Doubles per pair row of the parallel assembly: E, F_ri (3), F_ni (3), F_nj (3)
#: (F_rj = -F_ri exactly), and the in-plane magnitude of F_ri on the plane substrate.
PAIR_ROW = 11


@kernel(inline="always")
def _pair_row(p, pos, dirn, length, pairs, law, prm, rows):
    energy, f, gri, gni, gnj = _pair_of(p, pos, dirn, length, pairs, law, prm)
    o = PAIR_ROW * p
    rows[o] = energy
    for k in range(3):
        rows[o + 1 + k] = f * gri[k]
        rows[o + 4 + k] = f * gni[k]
        rows[o + 7 + k] = f * gnj[k]
    rows[o + 10] = _in_plane(rows[o + 1], rows[o + 2])


@kernel(parallel=True)
def _pair_pass_par(pos, dirn, length, pairs, npairs, prm, rows):
    law = int(prm[P_LAW])
    for p in prange(npairs):
        _pair_row(p, pos, dirn, length, pairs, law, prm, rows)


@kernel(inline="always")
def _in_plane(fr0, fr1):
    """In-plane magnitude of a pair force on the plane substrate (the same bits for
    ``-F_r``: the one value both cells of the pair add)."""
    return np.sqrt(fr0 ** 2 + fr1 ** 2)


@kernel(inline="always")
def _add_contact(i, fr0, fr1, fr2, fn0, fn1, fn2, F, diag, pos, prm, curved, fplane):
    """Add one pair's generalized forces on cell i to its sums and diagnostics (the one
    order of operations both assembly paths use).  The in-plane force is the part in the
    substrate's tangent plane at the cell centre (the plane: x and y, ``fplane`` =
    :func:`_in_plane`, computed once per pair; ``curved``: slot ``substrate`` > 0, read
    once by the caller).  The net pair force and pair F_n of the
    diagnostics are the sums ``F[i, :6]`` themselves (:func:`_copy_sums`)."""
    F[i, 0] += fr0
    F[i, 1] += fr1
    F[i, 2] += fr2
    F[i, 3] += fn0
    F[i, 4] += fn1
    F[i, 5] += fn2
    if curved:
        ux, uy, uz = normal_at(pos[i, 0], pos[i, 1], pos[i, 2], prm)
        fu = fr0 * ux + fr1 * uy + fr2 * uz
        diag[i, D_FSUM] += np.sqrt(max(fr0 ** 2 + fr1 ** 2 + fr2 ** 2 - fu * fu, 0.0))
    else:
        diag[i, D_FSUM] += fplane
    diag[i, D_NCONTACT] += 1.0


@kernel(inline="always")
def _copy_sums(i, F, diag):
    """Cell i's pair sums into its diagnostics (net pair force D_FORCE, pair F_n D_FN)."""
    for k in range(3):
        diag[i, D_FORCE + k] = F[i, k]
        diag[i, D_FN + k] = F[i, 3 + k]


@kernel(inline="always")
def _clear_cell(i, F, diag):
    for k in range(N_DIAG):
        diag[i, k] = 0.0
    for k in range(6):
        F[i, k] = 0.0


@kernel
def cell_velocity(rx, ry, rz, nx, ny, nz, l, f0, f1, f2, f3, f4, f5, prm):
    """Surface term and mobility solve of one cell, given its other generalized forces
    ``f`` = (F_r, F_n) (pairs, noise, loads): ``(E_surface, ṙ (3), ṅ (3))``.  On a curved
    substrate (slot ``substrate`` > 0): :func:`.curved.finish`, the surface law along the
    local normal and the drag in the local tangent plane.  Scalars in and out: the one
    compiled copy every assembly path calls per cell."""
    if prm[P_SUBSTRATE] > 0.5:
        return curved_finish(rx, ry, rz, nx, ny, nz, l, prm, f0, f1, f2, f3, f4, f5)
    es, dz, dnz, A0, A1, A2 = surface_term(int(prm[P_SURFACE]), rz, nz, l, prm)
    vr0, vr1, vr2, vn0, vn1, vn2 = velocity(nx, ny, nz, f0, f1, f2 - dz, f3, f4, f5 - dnz, l,
                                            prm[P_ETA0], prm[P_ETA1R], A0, A1, A2)
    return es, vr0, vr1, vr2, vn0, vn1, vn2


@kernel(inline="always")
def _finish_cell(i, pos, dirn, length, prm, noise, v, buf):
    """:func:`cell_velocity` of cell i with its pair sums in ``buf[i, :6]`` plus its
    noise; velocities into ``v[i]``, its surface energy into ``buf[i, 6]``."""
    es, vr0, vr1, vr2, vn0, vn1, vn2 = cell_velocity(
        pos[i, 0], pos[i, 1], pos[i, 2], dirn[i, 0], dirn[i, 1], dirn[i, 2], length[i],
        buf[i, 0] + noise[i, 0], buf[i, 1] + noise[i, 1], buf[i, 2] + noise[i, 2],
        buf[i, 3] + noise[i, 3], buf[i, 4] + noise[i, 4], buf[i, 5] + noise[i, 5], prm)
    buf[i, 6] = es
    v[i, 0] = vr0
    v[i, 1] = vr1
    v[i, 2] = vr2
    v[i, 3] = vn0
    v[i, 4] = vn1
    v[i, 5] = vn2


@kernel(inline="always")
def _cell(i, pos, dirn, length, start, entry, rows, prm, noise, v, diag, buf):
    """Gather cell i's pair forces in list order, add its surface term, solve its mobility."""
    _clear_cell(i, buf, diag)
    curved = prm[P_SUBSTRATE] > 0.5
    for q in range(start[i], start[i + 1]):
        e = entry[q]
        o = PAIR_ROW * (e >> 1)
        if rows[o] == 0.0:
            continue  # not interacting
        if e & 1 == 0:
            _add_contact(i, rows[o + 1], rows[o + 2], rows[o + 3], rows[o + 4], rows[o + 5],
                         rows[o + 6], buf, diag, pos, prm, curved, rows[o + 10])
        else:
            _add_contact(i, -rows[o + 1], -rows[o + 2], -rows[o + 3], rows[o + 7],
                         rows[o + 8], rows[o + 9], buf, diag, pos, prm, curved, rows[o + 10])
    _copy_sums(i, buf, diag)
    _finish_cell(i, pos, dirn, length, prm, noise, v, buf)


@kernel(parallel=True)
def _cell_pass_par(pos, dirn, length, n, start, entry, rows, prm, noise, v, diag, buf):
    for i in prange(n):
        _cell(i, pos, dirn, length, start, entry, rows, prm, noise, v, diag, buf)


@kernel(lean=True)
def _assemble_ser(pos, dirn, length, n, pairs, npairs, prm, noise, v, diag, buf):
    """Serial assembly in one pass over the pairs (no pair rows): each pair's forces are
    added to both cells at once.  Every cell receives its pairs' contributions in
    ascending pair order, exactly as the parallel gather adds them, so both paths give
    the same bits.  Returns the pair energy."""
    law = int(prm[P_LAW])
    curved = prm[P_SUBSTRATE] > 0.5
    for i in range(n):
        _clear_cell(i, buf, diag)
    energy = 0.0
    for p in range(npairs):
        e, f, gri, gni, gnj = _pair_of(p, pos, dirn, length, pairs, law, prm)
        if e == 0.0:
            continue  # not interacting
        energy += e
        fr0 = f * gri[0]
        fr1 = f * gri[1]
        fr2 = f * gri[2]
        fp = 0.0 if curved else _in_plane(fr0, fr1)
        _add_contact(pairs[p, 0], fr0, fr1, fr2, f * gni[0], f * gni[1], f * gni[2], buf,
                     diag, pos, prm, curved, fp)
        _add_contact(pairs[p, 1], -fr0, -fr1, -fr2, f * gnj[0], f * gnj[1], f * gnj[2], buf,
                     diag, pos, prm, curved, fp)
    for i in range(n):
        _copy_sums(i, buf, diag)
        _finish_cell(i, pos, dirn, length, prm, noise, v, buf)
    return energy


@kernel
def assemble(pos, dirn, length, n, pairs, npairs, start, entry, pout, prm, noise, v, diag,
             buf):
    """Velocities of all cells and their contact diagnostics; returns the energy [pN µm].

    Parameters
    ----------
    pos, dirn : (C, 3) centres [µm] and unit directors; only the first n rows are used.
    length : (C,) cylinder lengths [µm].
    pairs : (P, 2) int32 pair list, the first ``npairs`` used; ``start`` (C + 1,) and
        ``entry`` (2P,) its per-cell index (:func:`pair_index`; parallel path only).
    pout : C-contiguous float64 scratch of at least ``PAIR_ROW * npairs`` elements, any
        shape (the parallel path's pair rows).
    prm : (N_PRM,) parameter vector of :func:`pack_params`.
    noise : (C, 6) fixed generalized forces of this step (F_r [pN], F_n [pN µm]).
    v : (C, 6) output: ṙ [µm/s] and ṅ [1/s].
    diag : (C, N_DIAG) output: diagnostics (module docstring).
    buf : (C, >= 7) scratch.
    """
    if n < prm[P_PARMIN]:
        energy = _assemble_ser(pos, dirn, length, n, pairs, npairs, prm, noise, v, diag, buf)
    else:
        rows = pout.reshape(pout.size)
        _pair_pass_par(pos, dirn, length, pairs, npairs, prm, rows)
        _cell_pass_par(pos, dirn, length, n, start, entry, rows, prm, noise, v, diag, buf)
        energy = 0.0
        for p in range(npairs):
            energy += rows[PAIR_ROW * p]
    for i in range(n):
        energy += buf[i, 6]
    return energy


@kernel
def listed_entries(idx, m, start):
    """The number of pair-list entries of the cells ``idx[:m]`` (a bound for the pairs and
    partners they touch)."""
    count = 0
    for k in range(m):
        count += start[idx[k] + 1] - start[idx[k]]
    return count


@kernel
def subset_pairs(idx, m, start, entry):
    """The listed pairs with at least one cell in ``idx[:m]``, each once, ascending (from
    the cells' list entries: the cost is theirs, not the whole list's)."""
    out = np.empty(listed_entries(idx, m, start), dtype=np.int64)
    count = 0
    for k in range(m):
        i = idx[k]
        for q in range(start[i], start[i + 1]):
            out[count] = entry[q] >> 1
            count += 1
    return np.unique(out)


@kernel(lean=True)
def assemble_subset(pos, dirn, length, idx, m, plist, pairs, start, entry, pout, prm, noise,
                    v, diag, buf):
    """The velocities and diagnostics of the cells ``idx[:m]`` only (serially): the pair
    rows of ``plist`` (:func:`subset_pairs` of these cells), then each cell's gather,
    surface term and mobility solve.  Other rows of ``v``, ``diag`` and ``buf`` are left
    as they are; only the rows of these cells and of their listed partners of ``pos``,
    ``dirn``, ``length`` are read.  Bit for bit the rows :func:`assemble` gives these
    cells at the same state (its parallel gather, which equals its serial path)."""
    rows = pout.reshape(pout.size)
    law = int(prm[P_LAW])
    for k in range(plist.size):
        _pair_row(plist[k], pos, dirn, length, pairs, law, prm, rows)
    for k in range(m):
        _cell(idx[k], pos, dirn, length, start, entry, rows, prm, noise, v, diag, buf)


@kernel(parallel=True)
def _refinish_par(pos, dirn, length, n, prm, noise, v, buf):
    for i in prange(n):
        _finish_cell(i, pos, dirn, length, prm, noise, v, buf)


@kernel(lean=True)
def _refinish_ser(pos, dirn, length, n, prm, noise, v, buf):
    for i in range(n):
        _finish_cell(i, pos, dirn, length, prm, noise, v, buf)


@kernel
def refinish(pos, dirn, length, n, prm, noise, v, buf):
    """The velocities of :func:`assemble` at the state of its last call, with other
    ``noise``: only each cell's surface term and mobility solve, from the pair sums the last
    call left in ``buf[:, :6]`` (the pair pass does not depend on the noise).  Bit for bit
    what :func:`assemble` would give at that state with the same list and ``noise``."""
    if n < prm[P_PARMIN]:
        _refinish_ser(pos, dirn, length, n, prm, noise, v, buf)
    else:
        _refinish_par(pos, dirn, length, n, prm, noise, v, buf)


@kernel
def velocities(pos, dirn, length, n, pairs, npairs, prm, noise, v, diag, pair_buf):
    """:func:`assemble` for a bare pair list (builds its index and scratch; for tests and
    one-off evaluations).  ``pair_buf`` is unused (kept for the signature)."""
    start = np.empty(n + 1, dtype=np.int64)
    entry = np.empty(max(2 * npairs, 1), dtype=np.int64)
    pair_index(pairs, npairs, n, start, entry)
    pout = np.zeros(max(PAIR_ROW * npairs, 1))
    buf = np.zeros((max(n, 1), 8))
    return assemble(pos, dirn, length, n, pairs, npairs, start, entry, pout, prm, noise, v,
                    diag, buf)
