"""Segment-segment closest points (:mod:`verticalization.abm.geometry`).

The reference is a slow, obviously correct numpy minimisation: for a fixed ``s`` the
best ``t`` is a clamped projection, and ``s -> min_t |...|`` is convex (a partial
minimum of a convex function), so a golden-section search over ``s`` finds the
global minimum; a dense ``(s, t)`` grid checks that nothing beats the kernel.
"""

import numpy as np
import pytest

from verticalization.abm.geometry import (
    point_segment_closest,
    segment_closest,
    segment_distance,
)

GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


# --- numpy reference ----------------------------------------------------------------------

def _inner(p1, d1, p2, d2, h2, s):
    """min over |t| <= h2 of |p1 + s d1 - p2 - t d2| for arrays of pairs (N, 3), s (N,)."""
    q = p1 + s[:, None] * d1 - p2
    g = np.einsum("ij,ij->i", d2, d2)
    t = np.clip(np.einsum("ij,ij->i", q, d2) / np.where(g > 0, g, 1.0), -h2, h2)
    t = np.where(g > 0, t, 0.0)
    return np.linalg.norm(q - t[:, None] * d2, axis=1), t


def reference_distance(p1, d1, h1, p2, d2, h2, iterations=200):
    """Vectorised golden-section search: (distance, s, t) of N pairs."""
    lo = -np.asarray(h1, dtype=float).copy()
    hi = np.asarray(h1, dtype=float).copy()
    for _ in range(iterations):
        a = hi - GOLDEN * (hi - lo)
        b = lo + GOLDEN * (hi - lo)
        fa, _ = _inner(p1, d1, p2, d2, h2, a)
        fb, _ = _inner(p1, d1, p2, d2, h2, b)
        left = fa <= fb
        hi = np.where(left, b, hi)
        lo = np.where(left, lo, a)
    s = 0.5 * (lo + hi)
    # the ends of the interval are candidates too (the search never evaluates them)
    best, t = _inner(p1, d1, p2, d2, h2, s)
    for cand in (-np.asarray(h1, float), np.asarray(h1, float)):
        f, tc = _inner(p1, d1, p2, d2, h2, cand)
        better = f < best
        best = np.where(better, f, best)
        s = np.where(better, cand, s)
        t = np.where(better, tc, t)
    return best, s, t


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _kernel_all(p1, d1, h1, p2, d2, h2):
    st = np.array([segment_closest(p1[k], d1[k], h1[k], p2[k], d2[k], h2[k])
                   for k in range(len(p1))])
    dist = np.linalg.norm(p1 + st[:, :1] * d1 - p2 - st[:, 1:] * d2, axis=1)
    return dist, st[:, 0], st[:, 1]


def _random_pairs(rng, n):
    """Random segment pairs: generic, nearly parallel, parallel/antiparallel, points."""
    p1 = rng.uniform(-1.0, 1.0, (n, 3))
    p2 = p1 + rng.uniform(-2.0, 2.0, (n, 3))
    d1 = _unit(rng.normal(size=(n, 3)))
    d2 = _unit(rng.normal(size=(n, 3)))
    h1 = rng.uniform(0.0, 2.0, n)
    h2 = rng.uniform(0.0, 2.0, n)
    kind = rng.integers(0, 5, n)
    # nearly parallel and (anti)parallel subsets
    e = _unit(np.cross(d1, rng.normal(size=(n, 3))))
    phi = 10.0 ** rng.uniform(-7.0, -1.0, n)
    near = _unit(np.cos(phi)[:, None] * d1 + np.sin(phi)[:, None] * e)
    sign = np.where(rng.random(n) < 0.5, 1.0, -1.0)[:, None]
    d2 = np.where((kind == 1)[:, None], sign * near, d2)
    d2 = np.where((kind == 2)[:, None], sign * d1, d2)
    h1 = np.where(kind == 3, 0.0, h1)
    h2 = np.where(kind == 4, 0.0, h2)
    # non-unit directions (the engine differentiates in unconstrained n)
    scale = rng.uniform(0.7, 1.3, (n, 1))
    return p1, d1 * scale, h1 / scale[:, 0], p2, d2, h2


# --- random pairs against the reference ---------------------------------------------------

def test_random_pairs_match_reference():
    rng = np.random.default_rng(20180101)
    p1, d1, h1, p2, d2, h2 = _random_pairs(rng, 4000)
    dist, s, t = _kernel_all(p1, d1, h1, p2, d2, h2)
    ref, _, _ = reference_distance(p1, d1, h1, p2, d2, h2)
    assert np.all(np.abs(s) <= h1 * (1 + 1e-15)) and np.all(np.abs(t) <= h2 * (1 + 1e-15))
    # the kernel is a minimiser: never worse than the reference, and the reference
    # (converged to ~1e-9 in s, i.e. ~1e-16 in a smooth minimum) is never better
    assert np.max(dist - ref) < 1e-12
    assert np.max(ref - dist) < 1e-9
    for k in (0, 1, 2):   # and segment_distance returns the same number
        assert segment_distance(p1[k], d1[k], h1[k], p2[k], d2[k], h2[k]) == pytest.approx(
            dist[k], abs=1e-15)


def test_generic_pairs_have_the_reference_minimiser():
    """Non-parallel segments have a unique minimiser: the parameters agree too."""
    rng = np.random.default_rng(7)
    n = 2000
    p1 = rng.uniform(-1.0, 1.0, (n, 3))
    p2 = p1 + rng.uniform(-1.5, 1.5, (n, 3))
    d1 = _unit(rng.normal(size=(n, 3)))
    d2 = _unit(rng.normal(size=(n, 3)))
    h1 = rng.uniform(0.1, 2.0, n)
    h2 = rng.uniform(0.1, 2.0, n)
    keep = np.linalg.norm(np.cross(d1, d2), axis=1) > 0.1
    args = [a[keep] for a in (p1, d1, h1, p2, d2, h2)]
    dist, s, t = _kernel_all(*args)
    ref, sr, tr = reference_distance(*args)
    np.testing.assert_allclose(dist, ref, atol=1e-10)
    np.testing.assert_allclose(s, sr, atol=1e-6)
    np.testing.assert_allclose(t, tr, atol=1e-6)


def test_monolayer_like_pairs_match_reference():
    """Nearly coplanar, nearly parallel neighbours side by side and end to end (the pairs
    of a packed monolayer): the stationary point of the lines lies far outside the
    rectangle and only the edges whose bound it violates are searched."""
    rng = np.random.default_rng(31)
    n = 3000
    ang = rng.normal(0.0, 0.2, (n, 2))
    d1 = _unit(np.column_stack([np.cos(ang[:, 0]), np.sin(ang[:, 0]),
                                rng.normal(0.0, 0.01, n)]))
    d2 = _unit(np.column_stack([np.cos(ang[:, 1]), np.sin(ang[:, 1]),
                                rng.normal(0.0, 0.01, n)]))
    h1 = rng.uniform(0.4, 1.5, n)
    h2 = rng.uniform(0.4, 1.5, n)
    p1 = np.zeros((n, 3))
    side = rng.random(n) < 0.5
    off = np.where(side[:, None], np.column_stack([rng.uniform(-1.5, 1.5, n),
                                                   rng.uniform(1.4, 1.8, n),
                                                   rng.normal(0.0, 0.02, n)]),
                   np.column_stack([h1 + h2 + rng.uniform(1.2, 1.8, n),
                                    rng.uniform(-0.8, 0.8, n), rng.normal(0.0, 0.02, n)]))
    p2 = p1 + off * np.where(rng.random(n) < 0.5, 1.0, -1.0)[:, None]
    dist, s, t = _kernel_all(p1, d1, h1, p2, d2, h2)
    ref, _, _ = reference_distance(p1, d1, h1, p2, d2, h2)
    assert np.max(dist - ref) < 1e-12
    assert np.max(ref - dist) < 1e-9


def test_dense_grid_never_beats_kernel():
    rng = np.random.default_rng(11)
    p1, d1, h1, p2, d2, h2 = _random_pairs(rng, 200)
    dist, _, _ = _kernel_all(p1, d1, h1, p2, d2, h2)
    u = np.linspace(-1.0, 1.0, 161)
    for k in range(len(p1)):
        pts1 = p1[k] + (u * h1[k])[:, None] * d1[k]
        pts2 = p2[k] + (u * h2[k])[:, None] * d2[k]
        grid = np.min(np.linalg.norm(pts1[:, None, :] - pts2[None, :, :], axis=2))
        assert dist[k] <= grid + 1e-14


@pytest.mark.parametrize("phi", [1e-8, 1e-6, 1e-4, 1e-2, 0.3])
def test_nearly_parallel_overlapping(phi):
    """Side-by-side pair at small angles: the minimum is at an end of the overlap and
    approaches the perpendicular offset as phi -> 0."""
    rng = np.random.default_rng(int(phi * 1e9) % 2**32)
    for _ in range(50):
        d1 = _unit(rng.normal(size=3))
        e = _unit(np.cross(d1, rng.normal(size=3)))
        d2 = np.cos(phi) * d1 + np.sin(phi) * e
        p1 = rng.normal(size=3)
        off = _unit(np.cross(d1, rng.normal(size=3)))
        p2 = p1 + rng.uniform(-0.5, 0.5) * d1 + rng.uniform(0.2, 1.5) * off
        h1, h2 = rng.uniform(0.5, 1.5, 2)
        args = [np.array([a]) for a in (p1, d1, h1, p2, d2, h2)]
        dist, _, _ = _kernel_all(*args)
        ref, _, _ = reference_distance(*args)
        assert dist[0] <= ref[0] + 1e-13
        assert abs(dist[0] - ref[0]) < 1e-10


# --- special configurations ---------------------------------------------------------------

X = np.array([1.0, 0.0, 0.0])
Y = np.array([0.0, 1.0, 0.0])
Z = np.array([0.0, 0.0, 1.0])
O = np.zeros(3)


def _dist(p1, d1, h1, p2, d2, h2):
    return segment_distance(p1, d1, h1, p2, d2, h2)


def test_parallel_and_antiparallel_side_by_side():
    for d2 in (X, -X):
        s, t = segment_closest(O, X, 1.0, 0.5 * X + 0.7 * Y, d2, 1.0)
        assert _dist(O, X, 1.0, 0.5 * X + 0.7 * Y, d2, 1.0) == pytest.approx(0.7, abs=1e-15)
        # a minimiser inside the overlap [-0.5, 1] of the first segment
        assert -0.5 - 1e-15 <= s <= 1.0 + 1e-15


def test_parallel_without_overlap_uses_facing_ends():
    s, t = segment_closest(O, X, 1.0, 3.0 * X + 0.5 * Y, X, 1.0)
    assert (s, t) == (1.0, -1.0)
    assert _dist(O, X, 1.0, 3.0 * X + 0.5 * Y, X, 1.0) == pytest.approx(np.hypot(1.0, 0.5))
    s, t = segment_closest(O, X, 1.0, 3.0 * X + 0.5 * Y, -X, 1.0)
    assert (s, t) == (1.0, 1.0)


def test_collinear():
    assert _dist(O, X, 1.0, 1.5 * X, X, 1.0) == 0.0          # overlapping
    assert _dist(O, X, 1.0, 2.5 * X, -X, 1.0) == pytest.approx(0.5)   # end to end
    s, t = segment_closest(O, X, 1.0, 3.5 * X, X, 1.0)
    assert (s, t) == (1.0, -1.0)


def test_crossing():
    s, t = segment_closest(O, X, 1.0, 0.3 * X + 0.2 * Y + 0.4 * Z, Y, 1.0)
    assert s == pytest.approx(0.3) and t == pytest.approx(-0.2)
    assert _dist(O, X, 1.0, 0.3 * X + 0.2 * Y + 0.4 * Z, Y, 1.0) == pytest.approx(0.4)
    # exact intersection
    assert _dist(O, X, 1.0, 0.3 * X + 0.2 * Y, Y, 1.0) == pytest.approx(0.0, abs=1e-15)
    # crossing at a small angle, still inside both segments
    phi = 1e-5
    d2 = np.array([np.cos(phi), np.sin(phi), 0.0])
    s, t = segment_closest(O, X, 1.0, 0.1 * Z, d2, 1.0)
    assert s == pytest.approx(0.0, abs=1e-12) and t == pytest.approx(0.0, abs=1e-12)
    assert _dist(O, X, 1.0, 0.1 * Z, d2, 1.0) == pytest.approx(0.1, rel=1e-14)


def test_end_to_end_and_t_shape():
    # T: the end of segment 2 touches the middle of segment 1
    s, t = segment_closest(O, X, 1.0, 0.2 * X + 1.5 * Y, Y, 1.0)
    assert s == pytest.approx(0.2) and t == -1.0
    assert _dist(O, X, 1.0, 0.2 * X + 1.5 * Y, Y, 1.0) == pytest.approx(0.5)
    # L: end to end at a right angle
    assert _dist(O, X, 1.0, 1.0 * X + 1.3 * Y, Y, 1.0) == pytest.approx(0.3)


def test_zero_length_segments():
    q = np.array([0.4, 0.9, -0.3])
    assert segment_closest(q, X, 0.0, O, X, 1.0) == (0.0, pytest.approx(0.4))
    assert _dist(q, Y, 0.0, O, X, 1.0) == pytest.approx(np.hypot(0.9, 0.3))
    assert _dist(q, Y, 0.0, O, X, 0.0) == pytest.approx(np.linalg.norm(q))
    assert segment_closest(O, X, 1.0, q, Z, 0.0) == (pytest.approx(0.4), 0.0)
    assert point_segment_closest(q, O, X, 1.0) == pytest.approx(0.4)
    assert point_segment_closest(3.0 * X, O, X, 1.0) == 1.0
    # a zero direction vector is a point
    assert segment_closest(q, np.zeros(3), 1.0, O, X, 1.0) == (0.0, pytest.approx(0.4))


def test_symmetries():
    rng = np.random.default_rng(3)
    for _ in range(200):
        p1, p2 = rng.normal(size=(2, 3))
        d1, d2 = _unit(rng.normal(size=(2, 3)))
        h1, h2 = rng.uniform(0.1, 2.0, 2)
        s, t = segment_closest(p1, d1, h1, p2, d2, h2)
        t2, s2 = segment_closest(p2, d2, h2, p1, d1, h1)
        assert s2 == pytest.approx(s, abs=1e-12) and t2 == pytest.approx(t, abs=1e-12)
        s3, t3 = segment_closest(p1, -d1, h1, p2, d2, h2)
        assert s3 == pytest.approx(-s, abs=1e-12) and t3 == pytest.approx(t, abs=1e-12)


def test_tiny_positive_determinant():
    """det = |d1 x d2|^2 > 0 but subnormal, so that 1/det overflows: the stationary point
    is at +-inf and the edge it violates holds the minimum (collinear segments end to
    end, 1 µm apart)."""
    d1 = np.array([1.0, 0.0, 0.0])
    d2 = np.array([1.0, 1e-160, 0.0])     # |d1 x d2|^2 = 1e-320 (subnormal)
    p1 = np.zeros(3)
    p2 = np.array([-3.0, 0.0, 0.0])       # w0 along the lines: ns ~ -3e-320, nt = 0
    s, t = segment_closest(p1, d1, 1.0, p2, d2, 1.0)
    assert segment_distance(p1, d1, 1.0, p2, d2, 1.0) == pytest.approx(1.0, abs=1e-12)
    assert (s, t) == (-1.0, 1.0)
