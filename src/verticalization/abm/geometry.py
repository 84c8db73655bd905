"""Closest points of two line segments (the centre lines of two spherocylinders).

The cell-cell overlap of the Supplementary "Cell-to-cell repulsion" is ``2R`` minus
the smallest distance between the centre lines of the two cylinders.  A centre
line is the segment ``p + s d``, ``|s| <= h`` (``h = l/2``, the half cylinder
length; ``h = 0`` is a sphere).  This module finds the parameters ``(s, t)`` of
the closest points.

Method
------
With ``w0 = p1 - p2`` the squared distance

    f(s, t) = |w0 + s d1 - t d2|^2
            = |w0|^2 + a s^2 + g t^2 - 2 b s t + 2 c s - 2 e t,
    a = d1.d1,  g = d2.d2,  b = d1.d2,  c = d1.w0,  e = d2.w0,

is a convex quadratic on the rectangle ``[-h1, h1] x [-h2, h2]``.  Its minimum is

1. the stationary point of the two infinite lines, if that point lies in the
   rectangle (it exists when ``det = a g - b^2 = |d1 x d2|^2 > 0``);
2. otherwise on the boundary, i.e. the least of the edge minima; on an edge
   ``s = +-h1`` the one-dimensional minimum is ``t = clamp((e + b s) / g)``, on
   ``t = +-h2`` it is ``s = clamp((b t - c) / a)``.  When ``det > 0`` only the
   edges whose bound the stationary point violates can hold the minimum (one or
   two of them): ``f`` is strictly convex, so from any other boundary point the
   segment towards the stationary point enters the rectangle and descends.
   When ``det = 0`` all four edges are searched.

This is exact for every configuration (parallel, antiparallel, collinear,
crossing, zero length): a minimiser in the interior of the rectangle would be a
stationary point, and for parallel lines the (non-unique) minimum is always
also attained on the boundary.  Two precautions keep nearly parallel pairs
accurate: ``det`` is computed as ``|d1 x d2|^2`` (no cancellation in
``1 - cos^2``), and the stationary point is evaluated with the equivalent
cross-product forms ``s = (d1 x d2).(d2 x w0) / det``,
``t = (d1 x d2).(d1 x w0) / det`` (Lagrange's identity).  Candidates are
compared by the squared length of the actual difference vector, not by the
expanded quadratic.

When the minimiser is not unique (parallel segments whose axial projections
overlap) the kernel returns one of the minimisers; which one can change under
round-off.  That is the kink of the paper's contact law discussed in
:mod:`.contact`.

All functions are numba kernels on float64 arrays of shape (3,), unvalidated.
``d1``, ``d2`` need not be unit vectors (the engine differentiates in the
unconstrained director), but a zero vector is treated as a point (``s = 0``).
"""

from __future__ import annotations

import math

from verticalization._jit import kernel

__all__ = ["segment_closest", "closest_params", "segment_distance", "point_segment_closest"]


@kernel(inline="always")
def _clamp(x, lo, hi):
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@kernel
def point_segment_closest(q, p, d, h):
    """Parameter ``s`` in ``[-h, h]`` of the point of ``p + s d`` closest to ``q``.

    Parameters: ``q``, ``p``, ``d`` float64 (3,); ``h >= 0``.  Returns ``s`` (float).
    """
    a = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    if a <= 0.0 or h <= 0.0:
        return 0.0
    proj = (q[0] - p[0]) * d[0] + (q[1] - p[1]) * d[1] + (q[2] - p[2]) * d[2]
    return _clamp(proj / a, -h, h)


@kernel
def segment_closest(p1, d1, h1, p2, d2, h2):
    """Parameters ``(s, t)`` of the closest points ``p1 + s d1`` and ``p2 + t d2``.

    Parameters
    ----------
    p1, d1 : float64 (3,)
        Centre [µm] and direction of the first segment (``d1`` usually a unit
        vector; any non-zero vector is allowed).
    h1 : float
        Half length [µm] in units of ``|d1|``: the segment is ``|s| <= h1``.
        ``h1 = 0`` is a point.
    p2, d2, h2 :
        The same for the second segment.

    Returns
    -------
    (s, t) : floats with ``|s| <= h1``, ``|t| <= h2`` minimising
        ``|p1 + s d1 - p2 - t d2|``.  Exact (up to round-off) in every
        configuration; see the module docstring for the method.
    """
    return closest_params(p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2], d1[0], d1[1], d1[2],
                          h1, d2[0], d2[1], d2[2], h2)


@kernel(inline="always")
def closest_params(wx, wy, wz, ax, ay, az, h1, bx, by, bz, h2):
    """:func:`segment_closest` on scalars: ``w0 = p1 - p2`` = (wx, wy, wz),
    ``d1`` = (ax, ay, az), ``d2`` = (bx, by, bz) (the kernels' form: no array views)."""
    a = ax * ax + ay * ay + az * az
    g = bx * bx + by * by + bz * bz
    if a <= 0.0:
        h1 = 0.0
    if g <= 0.0:
        h2 = 0.0
    b = ax * bx + ay * by + az * bz
    c = ax * wx + ay * wy + az * wz
    e = bx * wx + by * wy + bz * wz

    # 1. stationary point of the infinite lines, if it lies in the rectangle
    mx = ay * bz - az * by
    my = az * bx - ax * bz
    mz = ax * by - ay * bx
    det = mx * mx + my * my + mz * mz
    # edges to search: all four, or (strictly convex f) only those whose bound the
    # stationary point violates
    sp = sn = tp = tn = True
    if det > 0.0:
        # (d1 x d2).(d2 x w0) and (d1 x d2).(d1 x w0)
        ns = mx * (by * wz - bz * wy) + my * (bz * wx - bx * wz) + mz * (bx * wy - by * wx)
        nt = mx * (ay * wz - az * wy) + my * (az * wx - ax * wz) + mz * (ax * wy - ay * wx)
        inv = 1.0 / det
        s = ns * inv
        t = nt * inv
        if abs(s) <= h1 and abs(t) <= h2:
            return s, t
        sp = s > h1
        sn = s < -h1
        tp = t > h2
        tn = t < -h2
        if not (sp or sn or tp or tn):
            # defensive: s and t not numbers (1/det overflowed and a cross product was
            # exactly 0): search all four
            sp = sn = tp = tn = True

    # 2. the least of the (violated) edge minima
    inv_g = 1.0 / g if g > 0.0 else 0.0
    inv_a = 1.0 / a if a > 0.0 else 0.0
    best = math.inf
    bs = 0.0
    bt = 0.0
    for k in range(4):
        if k == 0:
            if not sp:
                continue
            s = h1
            t = _clamp((e + b * s) * inv_g, -h2, h2)
        elif k == 1:
            if not sn:
                continue
            s = -h1
            t = _clamp((e + b * s) * inv_g, -h2, h2)
        elif k == 2:
            if not tp:
                continue
            t = h2
            s = _clamp((b * t - c) * inv_a, -h1, h1)
        else:
            if not tn:
                continue
            t = -h2
            s = _clamp((b * t - c) * inv_a, -h1, h1)
        vx = wx + s * ax - t * bx
        vy = wy + s * ay - t * by
        vz = wz + s * az - t * bz
        f = vx * vx + vy * vy + vz * vz
        if f < best:
            best = f
            bs = s
            bt = t
    return bs, bt


@kernel
def segment_distance(p1, d1, h1, p2, d2, h2):
    """Smallest distance [µm] between the segments ``p1 + s d1`` (``|s| <= h1``) and
    ``p2 + t d2`` (``|t| <= h2``); arguments as in :func:`segment_closest`."""
    s, t = segment_closest(p1, d1, h1, p2, d2, h2)
    vx = p1[0] + s * d1[0] - p2[0] - t * d2[0]
    vy = p1[1] + s * d1[1] - p2[1] - t * d2[1]
    vz = p1[2] + s * d1[2] - p2[2] - t * d2[2]
    return math.sqrt(vx * vx + vy * vy + vz * vz)
