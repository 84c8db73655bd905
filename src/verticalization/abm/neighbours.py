"""Verlet pair list with a skin, built through a cell list: O(N) per step.

Two cells interact only when the distance between their centre-line segments
is below the pair law's range ``r_c`` (2R for the Hertz laws).  The list holds
every pair closer than ``r_c + skin`` when it is built.  The point at parameter
``lam`` of a segment is a convex combination of its two ends, so it moves by at
most the larger of their displacements, and the distance between two segments
changes by at most ``D_i + D_j``, ``D_i`` the largest end-point displacement of
cell i since the build (growth included).  Hence a pair missing from the list is
still farther apart than ``r_c`` at any state where

    D_(1) + D_(2) < skin      (the two largest displacements over all cells),

which :func:`list_covers` checks.  With ``a = r - r0`` and ``b = h n - h0 n0`` the two
ends move by ``a + b`` and ``a - b``, so ``D_i^2 = |a|^2 + |b|^2 + 2 |a.b|`` (exactly the
larger of the two): one pass over the cells, the two largest kept, two square roots in
all.  The integrator checks it before *every* force evaluation, Runge-Kutta stages
included (a trial step whose stage fails it is abandoned: the list is rebuilt, or the
step shortened when the list is already fresh), so no evaluation can miss a pair.  (A
single check per step cannot replace the per-stage ones: a stage's state depends on the
velocities of the earlier stages, unknown before they are evaluated, so no bound on it
exists in advance without an assumed bound on the velocities; the per-stage check costs
a few per cent of an evaluation.)  Independently it rebuilds after an
accepted step when an end point has moved more than ``0.45 skin``, which keeps
such abandoned steps rare.  :func:`missed_pairs` is the brute-force check of the
debug mode (``Simulation.check_pairs``).

The build bins centres in a uniform 3D grid of bin edge
``w = max(l) + 2R + skin``: the centres of two cells whose segments are closer
than ``2R + skin`` are closer than ``l_i/2 + l_j/2 + 2R + skin <= w``, so only the
27 surrounding bins need to be searched, for any cell length.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from .._jit import kernel
from .geometry import closest_params, segment_distance

__all__ = ["build_pairs", "max_end_displacement", "list_covers", "missed_pairs"]


@kernel
def build_pairs(pos, dirn, length, n, R, skin, pairs):
    """Fill ``pairs`` (P, 2) int32 with the close pairs i < j; return their count.

    Returns ``-count`` when ``pairs`` is too small to hold them (the caller
    grows the buffer and calls again).
    """
    if n < 2:
        return 0
    cutoff = 2.0 * R + skin
    lmax = 0.0
    lo = np.empty(3)
    hi = np.empty(3)
    for k in range(3):
        lo[k] = pos[0, k]
        hi[k] = pos[0, k]
    for i in range(n):
        if length[i] > lmax:
            lmax = length[i]
        for k in range(3):
            if pos[i, k] < lo[k]:
                lo[k] = pos[i, k]
            if pos[i, k] > hi[k]:
                hi[k] = pos[i, k]
    w = lmax + cutoff
    # Keep the grid O(N): widen bins if the cloud is very sparse.
    while True:
        nb0 = int((hi[0] - lo[0]) / w) + 1
        nb1 = int((hi[1] - lo[1]) / w) + 1
        nb2 = int((hi[2] - lo[2]) / w) + 1
        if nb0 * nb1 * nb2 <= 8 * n + 64:
            break
        w *= 1.5
    nbins = nb0 * nb1 * nb2
    head = np.full(nbins, -1, dtype=np.int64)
    nxt = np.empty(n, dtype=np.int64)
    cell_bin = np.empty((n, 3), dtype=np.int64)
    for i in range(n):
        b0 = min(int((pos[i, 0] - lo[0]) / w), nb0 - 1)
        b1 = min(int((pos[i, 1] - lo[1]) / w), nb1 - 1)
        b2 = min(int((pos[i, 2] - lo[2]) / w), nb2 - 1)
        cell_bin[i, 0] = b0
        cell_bin[i, 1] = b1
        cell_bin[i, 2] = b2
        b = (b0 * nb1 + b1) * nb2 + b2
        nxt[i] = head[b]
        head[b] = i
    count = 0
    cap = pairs.shape[0]
    for i in range(n):
        hi_ = 0.5 * length[i]
        for d0 in range(-1, 2):
            c0 = cell_bin[i, 0] + d0
            if c0 < 0 or c0 >= nb0:
                continue
            for d1 in range(-1, 2):
                c1 = cell_bin[i, 1] + d1
                if c1 < 0 or c1 >= nb1:
                    continue
                for d2 in range(-1, 2):
                    c2 = cell_bin[i, 2] + d2
                    if c2 < 0 or c2 >= nb2:
                        continue
                    j = head[(c0 * nb1 + c1) * nb2 + c2]
                    while j >= 0:
                        if j > i:
                            hj = 0.5 * length[j]
                            dx = pos[j, 0] - pos[i, 0]
                            dy = pos[j, 1] - pos[i, 1]
                            dz = pos[j, 2] - pos[i, 2]
                            reach = hi_ + hj + cutoff
                            if dx * dx + dy * dy + dz * dz < reach * reach:
                                s, t = closest_params(-dx, -dy, -dz, dirn[i, 0],
                                                      dirn[i, 1], dirn[i, 2], hi_, dirn[j, 0],
                                                      dirn[j, 1], dirn[j, 2], hj)
                                ex = dx + t * dirn[j, 0] - s * dirn[i, 0]
                                ey = dy + t * dirn[j, 1] - s * dirn[i, 1]
                                ez = dz + t * dirn[j, 2] - s * dirn[i, 2]
                                if ex * ex + ey * ey + ez * ez < cutoff * cutoff:
                                    if count < cap:
                                        pairs[count, 0] = i
                                        pairs[count, 1] = j
                                    count += 1
                        j = nxt[j]
    if count > cap:
        return -count
    return count


@kernel
def _end_displacement2(i, pos, dirn, length, ref_pos, ref_dir, ref_len):
    """Square of the larger displacement of cell i's two end points since the reference:
    with ``a = r - r0`` and ``b = h n - h0 n0`` the ends move by ``a + b`` and ``a - b``,
    and ``max |a +- b|^2 = |a|^2 + |b|^2 + 2 |a.b|`` (one pass, no square root)."""
    h = 0.5 * length[i]
    h0 = 0.5 * ref_len[i]
    aa = 0.0
    bb = 0.0
    ab = 0.0
    for k in range(3):
        a = pos[i, k] - ref_pos[i, k]
        b = h * dirn[i, k] - h0 * ref_dir[i, k]
        aa += a * a
        bb += b * b
        ab += a * b
    return aa + bb + 2.0 * abs(ab)


@kernel
def max_end_displacement(pos, dirn, length, ref_pos, ref_dir, ref_len, n):
    """Largest displacement of a cell end point since the reference state [µm]."""
    worst = 0.0
    for i in range(n):
        d2 = _end_displacement2(i, pos, dirn, length, ref_pos, ref_dir, ref_len)
        if d2 > worst:
            worst = d2
    return np.sqrt(worst)


@kernel(parallel=True)
def _end_displacements_par(pos, dirn, length, ref_pos, ref_dir, ref_len, n, out):
    for i in prange(n):
        out[i] = _end_displacement2(i, pos, dirn, length, ref_pos, ref_dir, ref_len)


@kernel
def list_covers(pos, dirn, length, ref_pos, ref_dir, ref_len, n, skin, buf, par=False):
    """Whether a list built at the reference state holds every interacting pair of the
    state (pos, dirn, length): the two largest end-point displacements sum to < skin.

    ``buf`` (C,) is scratch (parallel path: receives each cell's squared largest end
    displacement [µm²]); ``par``: run the per-cell loop on all threads.  The serial path
    is one loop that keeps the two largest; both paths compare the same numbers.
    """
    if n < 2:
        return True
    d1 = 0.0
    d2 = 0.0
    if par:
        _end_displacements_par(pos, dirn, length, ref_pos, ref_dir, ref_len, n, buf)
        for i in range(n):
            d = buf[i]
            if d > d1:
                d2 = d1
                d1 = d
            elif d > d2:
                d2 = d
    else:
        for i in range(n):
            d = _end_displacement2(i, pos, dirn, length, ref_pos, ref_dir, ref_len)
            if d > d1:
                d2 = d1
                d1 = d
            elif d > d2:
                d2 = d
    return np.sqrt(d1) + np.sqrt(d2) < skin


@kernel
def missed_pairs(pos, dirn, length, n, pairs, npairs, r_c):
    """Pairs closer than ``r_c`` (centre-line segment distance) absent from the list:
    brute force over all N(N-1)/2 pairs (debug mode; O(N²) memory and time)."""
    listed = np.zeros((n, n), dtype=np.bool_)
    for p in range(npairs):
        listed[pairs[p, 0], pairs[p, 1]] = True
    missed = 0
    for i in range(n):
        for j in range(i + 1, n):
            if listed[i, j]:
                continue
            d = segment_distance(pos[i], dirn[i], 0.5 * length[i], pos[j], dirn[j],
                                 0.5 * length[j])
            if d < r_c:
                missed += 1
    return missed
