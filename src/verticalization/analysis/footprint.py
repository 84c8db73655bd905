"""Cell footprints on the surface and the colony's basal area.

The footprint of a surface-attached spherocylinder (centre ``r``, unit
director ``n``, cylinder length ``l``, radius ``R``) is its projection onto the
surface ``z = 0``: a 2D stadium, the set of points within ``R`` of the
segment of half-length

    a = (l / 2) sqrt(1 - n_z²)

through the projected centre along the in-plane direction ``(n_x, n_y)``.  A
horizontal cell's footprint has area ``2 R l + π R²``; a vertical cell's is a
disc of radius ``R``.  This is the footprint whose perimeter
``2 l sqrt(1 - n_z²) + 2 π R`` normalises the reorientation pressure (main text,
Fig. 2a), and whose shrinking upon verticalization the paper invokes for the
continuum model's ξ (Fig. 3a).

The colony's basal area is the area of the *union* of the footprints,
measured by sampling: a pixel of side ``h`` counts when its centre lies in at
least one footprint.  Each stadium meets a horizontal row of pixel centres in
one interval, computed in closed form; the union per row is then a sorted
sweep over intervals, so the cost is O(N (2R + l)/h log) with no image in
memory.  The error is O(h × perimeter) at worst and much smaller on average
(the boundary errors of the pixels cancel); ``basal_radius`` is
``sqrt(area / π)``.

Curved substrates (``substrate=`` a :class:`~verticalization.substrate.Substrate`; the
cells then in the surface coordinates of :func:`~verticalization.substrate.to_surface_frame`):

* cylinder: the unrolled surface is an isometric map, so the computation is the plane's in
  the coordinates ``(Rs phi, y)`` (exact up to the cells' own curvature, ``O(l / Rs)``);
* sphere: the azimuthal equidistant map about the origin keeps lengths along the radius from
  the origin and stretches those across it by ``k = a / sin a`` (``a = |x_s| / Rs``).  Each
  footprint is the stadium S of the plane in the tangent plane at the cell's foot, drawn in
  the map as ``c + J S`` with ``J = r r^T + k t t^T`` the map's Jacobian there (r, t the
  radial and across-radius unit vectors; the image of a disc of radius R is an ellipse of
  semi-axes R and k R).  A pixel centre p is covered when ``J^-1 (p - c)`` lies in S: along
  a pixel row that point moves on a line, which meets S in one interval, in closed form
  (two quadratics, two slabs), so the sweep over rows is the plane's.  The pixels are
  weighted by the map's area element ``sin a / a`` (:meth:`~verticalization.substrate.Substrate.area_factor`): a pixel
  row's covered intervals are integrated with 16-point Gauss–Legendre quadrature of that
  weight, so that the union's *surface* area is measured; a geodesic disc about the origin
  gives exactly its cap area ``2 pi Rs² (1 - cos(g / Rs))`` (up to the pixel error).  The
  basal radius is then the geodesic radius of a cap of that area,
  ``Rs arccos(1 - A / (2 pi Rs²))`` (:func:`~verticalization.substrate.cap_geodesic_radius`).
  Approximate: J is taken at the cell's centre, so a footprint's map image is exact to
  first order in its size over Rs (a vertical cell's area is the cap area of radius R to
  ~0.1 % for R/Rs = 0.13, tests/test_substrate_analysis.py); the map is centred on the
  origin, not on the colony centre.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from ..substrate import Substrate, cap_geodesic_radius, map_stretch

__all__ = ["footprint_area", "basal_radius", "footprint_geometry"]

#: Default pixel size relative to the cell radius.
DEFAULT_PIXELS_PER_RADIUS = 20


def footprint_geometry(position, director, length) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """In-plane centre (N, 2), unit in-plane direction (N, 2) and half-axis a (N,) [µm].

    ``a = (l/2) sqrt(1 - n_z²)`` with ``n`` normalised; a vertical cell gets
    direction (1, 0) and ``a = 0``.
    """
    pos = np.asarray(position, dtype=np.float64)
    n = np.asarray(director, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ConfigError(f"position must have shape (N, 3), got {pos.shape}")
    if n.shape != pos.shape:
        raise ConfigError(f"director must have shape {pos.shape} like position, got {n.shape}")
    ell = np.broadcast_to(np.asarray(length, dtype=np.float64), (pos.shape[0],)) \
        if np.ndim(length) == 0 else np.asarray(length, dtype=np.float64)
    if ell.shape != (pos.shape[0],):
        raise ConfigError(f"length must have shape ({pos.shape[0]},), got {ell.shape}")
    norm = np.linalg.norm(n, axis=1)
    norm = np.where(norm > 0.0, norm, 1.0)
    inplane = n[:, :2] / norm[:, None]
    sin_phi = np.hypot(inplane[:, 0], inplane[:, 1])  # = sqrt(1 - n_z²)
    flat = sin_phi > 1e-15
    u = np.where(flat[:, None], inplane / np.where(flat, sin_phi, 1.0)[:, None], [1.0, 0.0])
    a = 0.5 * ell * np.minimum(sin_phi, 1.0)
    return pos[:, :2].copy(), u, a


def _slab(alpha: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solutions X of ``lo <= alpha X <= hi`` as an interval (possibly empty or infinite)."""
    zero = alpha == 0.0
    safe = np.where(zero, 1.0, alpha)
    x1, x2 = lo / safe, hi / safe
    left, right = np.minimum(x1, x2), np.maximum(x1, x2)
    inside = (lo <= 0.0) & (0.0 <= hi)
    left = np.where(zero, np.where(inside, -np.inf, np.inf), left)
    right = np.where(zero, np.where(inside, np.inf, -np.inf), right)
    return left, right


def _row_intervals(centre, u, a, radius, h, y0, x0):
    """For every (cell, pixel row) pair: the row index and the covered column range
    (``radius``: one value, or one per cell)."""
    cx, cy = centre[:, 0], centre[:, 1]
    ux, uy = u[:, 0], u[:, 1]
    radius = np.broadcast_to(np.asarray(radius, dtype=np.float64), cx.shape)
    half_height = a * np.abs(uy) + radius
    r0 = np.ceil((cy - half_height - y0) / h - 0.5).astype(np.int64)
    r1 = np.floor((cy + half_height - y0) / h - 0.5).astype(np.int64)
    count = np.maximum(r1 - r0 + 1, 0)
    total = int(count.sum())
    cell = np.repeat(np.arange(centre.shape[0]), count)
    first = np.cumsum(count) - count
    row = r0[cell] + (np.arange(total) - first[cell])
    dy = y0 + (row + 0.5) * h - cy[cell]
    ux, uy, a, radius = ux[cell], uy[cell], a[cell], radius[cell]
    big = np.inf
    lo = np.full(total, big)
    hi = np.full(total, -big)
    # The two end caps: discs of radius R around c ± a u.
    for sign in (-1.0, 1.0):
        ex, ey = sign * a * ux, sign * a * uy
        q = radius**2 - (dy - ey) ** 2
        hit = q >= 0.0
        w = np.sqrt(np.where(hit, q, 0.0))
        lo = np.where(hit, np.minimum(lo, ex - w), lo)
        hi = np.where(hit, np.maximum(hi, ex + w), hi)
    # The rectangle |s| <= a, |t| <= R with s = X ux + dy uy, t = -X uy + dy ux.
    s_lo, s_hi = _slab(ux, -a - dy * uy, a - dy * uy)
    t_lo, t_hi = _slab(uy, dy * ux - radius, dy * ux + radius)
    rect_lo, rect_hi = np.maximum(s_lo, t_lo), np.minimum(s_hi, t_hi)
    hit = rect_lo <= rect_hi
    lo = np.where(hit, np.minimum(lo, rect_lo), lo)
    hi = np.where(hit, np.maximum(hi, rect_hi), hi)
    ok = lo <= hi
    xc = cx[cell]
    with np.errstate(invalid="ignore"):
        j0 = np.ceil((xc + lo - x0) / h - 0.5)
        j1 = np.floor((xc + hi - x0) / h - 0.5)
    ok &= j0 <= j1
    return row[ok], j0[ok].astype(np.int64), j1[ok].astype(np.int64)


def _resolution(radius: float, resolution: float | None) -> float:
    if not (isinstance(radius, (int, float, np.floating, np.integer)) and math.isfinite(radius)
            and radius > 0):
        raise ConfigError(f"radius={radius!r} must be a positive number [µm]")
    h = radius / DEFAULT_PIXELS_PER_RADIUS if resolution is None else resolution
    if not (math.isfinite(h) and h > 0):
        raise ConfigError(f"resolution={resolution!r} must be a positive pixel size [µm]")
    return float(h)


def _map_jacobians(centre, substrate):
    """Per cell: radial unit vector (N, 2) of the map at its centre and the stretch k."""
    k = map_stretch(substrate, centre)
    g = np.hypot(centre[:, 0], centre[:, 1])
    far = g > 0.0
    rx = np.where(far, centre[:, 0] / np.where(far, g, 1.0), 1.0)
    ry = np.where(far, centre[:, 1] / np.where(far, g, 1.0), 0.0)
    return np.column_stack([rx, ry]), k


def _apply(rhat, k, v, inverse=False):
    """``J v`` (or ``J^-1 v``) with ``J = r r^T + k t t^T`` (t = r rotated by +90°)."""
    along = v[..., 0] * rhat[:, 0] + v[..., 1] * rhat[:, 1]
    across = -v[..., 0] * rhat[:, 1] + v[..., 1] * rhat[:, 0]
    across = across / k if inverse else across * k
    return np.stack([along * rhat[:, 0] - across * rhat[:, 1],
                     along * rhat[:, 1] + across * rhat[:, 0]], axis=-1)


def _mapped_extents(centre, u, a, radius, substrate):
    """Half extents in x and y of each footprint's map image ``c + J S`` (J symmetric:
    the support of ``J (disc R)`` in direction e is ``R |J e|``)."""
    rhat, k = _map_jacobians(centre, substrate)
    ju = _apply(rhat, k, u)
    ex = _apply(rhat, k, np.tile([1.0, 0.0], (len(k), 1)))
    ey = _apply(rhat, k, np.tile([0.0, 1.0], (len(k), 1)))
    return (a * np.abs(ju[:, 0]) + radius * np.hypot(ex[:, 0], ex[:, 1]),
            a * np.abs(ju[:, 1]) + radius * np.hypot(ey[:, 0], ey[:, 1]))


def _mapped_row_intervals(centre, u, a, radius, substrate, h, y0, x0):
    """As :func:`_row_intervals` for the map images ``c + J S`` of the footprints S (the
    stadium in the tangent plane, J the map's Jacobian at the cell's centre): a pixel
    centre p is covered when ``J^-1 (p - c)`` lies in S; along a pixel row that point moves
    on a straight line, which meets the stadium (convex) in one interval: the union of its
    intersections with the two end discs (quadratics) and the rectangle (slabs)."""
    _, ext_y = _mapped_extents(centre, u, a, radius, substrate)
    cy = centre[:, 1]
    r0 = np.ceil((cy - ext_y - y0) / h - 0.5).astype(np.int64)
    r1 = np.floor((cy + ext_y - y0) / h - 0.5).astype(np.int64)
    count = np.maximum(r1 - r0 + 1, 0)
    total = int(count.sum())
    cell = np.repeat(np.arange(centre.shape[0]), count)
    first = np.cumsum(count) - count
    row = r0[cell] + (np.arange(total) - first[cell])
    rhat, k = _map_jacobians(centre[cell], substrate)
    dy = y0 + (row + 0.5) * h - cy[cell]
    # tangent-plane point of map offset (X, dy): q0 + X v
    q0 = _apply(rhat, k, np.column_stack([np.zeros(total), dy]), inverse=True)
    v = _apply(rhat, k, np.tile([1.0, 0.0], (total, 1)), inverse=True)
    uu, aa = u[cell], a[cell]
    lo = np.full(total, np.inf)
    hi = np.full(total, -np.inf)
    vv = np.sum(v * v, axis=1)
    for sign in (-1.0, 1.0):
        w = q0 - sign * aa[:, None] * uu
        b = np.sum(v * w, axis=1)
        disc = b * b - vv * (np.sum(w * w, axis=1) - radius ** 2)
        hit = disc >= 0.0
        root = np.sqrt(np.where(hit, disc, 0.0))
        lo = np.where(hit, np.minimum(lo, (-b - root) / vv), lo)
        hi = np.where(hit, np.maximum(hi, (-b + root) / vv), hi)
    perp = np.column_stack([-uu[:, 1], uu[:, 0]])
    q0s, vs = np.sum(q0 * uu, axis=1), np.sum(v * uu, axis=1)
    q0t, vt = np.sum(q0 * perp, axis=1), np.sum(v * perp, axis=1)
    s_lo, s_hi = _slab(vs, -aa - q0s, aa - q0s)
    t_lo, t_hi = _slab(vt, -radius - q0t, radius - q0t)
    rect_lo, rect_hi = np.maximum(s_lo, t_lo), np.minimum(s_hi, t_hi)
    hit = rect_lo <= rect_hi
    lo = np.where(hit, np.minimum(lo, rect_lo), lo)
    hi = np.where(hit, np.maximum(hi, rect_hi), hi)
    ok = lo <= hi
    xc = centre[cell, 0]
    with np.errstate(invalid="ignore"):
        j0 = np.ceil((xc + lo - x0) / h - 0.5)
        j1 = np.floor((xc + hi - x0) / h - 0.5)
    ok &= j0 <= j1
    return row[ok], j0[ok].astype(np.int64), j1[ok].astype(np.int64)


#: Gauss–Legendre nodes and weights on [0, 1] for the area-element integrals.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W


def _weighted_length(substrate, y, xa, xb) -> np.ndarray:
    """``int_xa^xb sin(a)/a dx`` at map height ``y`` (a = sqrt(x² + y²) / Rs), per interval."""
    x = xa[:, None] + (xb - xa)[:, None] * _GL_X[None, :]
    a = np.hypot(x, y[:, None]) / substrate.radius
    safe = np.where(a > 1e-12, a, 1.0)
    w = np.where(a > 1e-12, np.sin(safe) / safe, 1.0)
    return (xb - xa) * (w @ _GL_W)


def footprint_area(position, director, length, radius: float,
                   resolution: float | None = None,
                   substrate: Substrate | None = None) -> float:
    """Area [µm²] of the union of the cells' footprints on the surface.

    Parameters
    ----------
    position : (N, 3) cell centres [µm].
    director : (N, 3) unit directors.
    length : (N,) cylinder lengths [µm] (or one value for all).
    radius : cell radius R [µm].
    resolution : pixel size h [µm]; default R/20.
    substrate : a curved :class:`~verticalization.substrate.Substrate` with positions and
        directors in its surface coordinates (module docstring); None: the plane.

    Returns 0 for no cells.  One cell gives ``2 R L + π R²`` with
    ``L = l sqrt(1 - n_z²)``, up to the sampling error.
    """
    h = _resolution(radius, resolution)
    centre, u, a = footprint_geometry(position, director, length)
    if centre.shape[0] == 0:
        return 0.0
    radius = float(radius)
    sphere = substrate is not None and substrate.kind == "sphere"
    if sphere:
        extent_x, extent_y = _mapped_extents(centre, u, a, radius, substrate)
    else:
        extent_x = a * np.abs(u[:, 0]) + radius
        extent_y = a * np.abs(u[:, 1]) + radius
    # The pixel lattice is anchored at the origin, so that a cell's sampled footprint
    # does not depend on the other cells: disjoint cells add exactly.
    x0 = (math.floor(float(np.min(centre[:, 0] - extent_x)) / h) - 1) * h
    y0 = (math.floor(float(np.min(centre[:, 1] - extent_y)) / h) - 1) * h
    width = int(math.ceil((float(np.max(centre[:, 0] + extent_x)) - x0) / h)) + 2
    row, j0, j1 = _mapped_row_intervals(centre, u, a, radius, substrate, h, y0, x0) \
        if sphere else _row_intervals(centre, u, a, radius, h, y0, x0)
    if row.size == 0:
        return 0.0
    # Union of integer intervals per row: sort by start, sweep with a running max of
    # the ends.  Rows are kept apart by offsetting them by more than a row's width.
    start = row * (width + 2) + j0
    end = row * (width + 2) + j1
    order = np.argsort(start)
    start, end = start[order], end[order]
    reach = np.maximum.accumulate(end)
    before = np.concatenate(([start[0] - 1], reach[:-1]))
    covered = np.maximum(end - np.maximum(start - 1, before), 0)
    if not sphere:
        return float(covered.sum()) * h * h
    # Surface area: integrate the map's area element over each newly covered run.
    new = covered > 0
    rows = row[order][new]
    offset = rows * (width + 2)
    first = np.maximum(start[new], before[new] + 1) - offset
    last = end[new] - offset
    y = y0 + (rows + 0.5) * h
    xa, xb = x0 + first * h, x0 + (last + 1) * h
    return float(_weighted_length(substrate, y, xa, xb).sum()) * h


def basal_radius(position, director, length, radius: float,
                 resolution: float | None = None, substrate: Substrate | None = None
                 ) -> float:
    """Radius [µm] of the disc with the colony's basal area, ``sqrt(area / π)``; on a
    sphere the geodesic radius of the cap with that surface area,
    ``Rs arccos(1 - A / (2 pi Rs²))`` (module docstring)."""
    area = footprint_area(position, director, length, radius, resolution, substrate)
    if substrate is not None and substrate.kind == "sphere":
        return float(cap_geodesic_radius(substrate, area))
    return math.sqrt(area / math.pi)
