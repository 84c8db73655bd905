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
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError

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
    """For every (cell, pixel row) pair: the row index and the covered column range."""
    cx, cy = centre[:, 0], centre[:, 1]
    ux, uy = u[:, 0], u[:, 1]
    half_height = a * np.abs(uy) + radius
    r0 = np.ceil((cy - half_height - y0) / h - 0.5).astype(np.int64)
    r1 = np.floor((cy + half_height - y0) / h - 0.5).astype(np.int64)
    count = np.maximum(r1 - r0 + 1, 0)
    total = int(count.sum())
    cell = np.repeat(np.arange(centre.shape[0]), count)
    first = np.cumsum(count) - count
    row = r0[cell] + (np.arange(total) - first[cell])
    dy = y0 + (row + 0.5) * h - cy[cell]
    ux, uy, a = ux[cell], uy[cell], a[cell]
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


def footprint_area(position, director, length, radius: float,
                   resolution: float | None = None) -> float:
    """Area [µm²] of the union of the cells' footprints on the surface.

    Parameters
    ----------
    position : (N, 3) cell centres [µm].
    director : (N, 3) unit directors.
    length : (N,) cylinder lengths [µm] (or one value for all).
    radius : cell radius R [µm].
    resolution : pixel size h [µm]; default R/20.

    Returns 0 for no cells.  One cell gives ``2 R L + π R²`` with
    ``L = l sqrt(1 - n_z²)``, up to the sampling error.
    """
    h = _resolution(radius, resolution)
    centre, u, a = footprint_geometry(position, director, length)
    if centre.shape[0] == 0:
        return 0.0
    radius = float(radius)
    extent_x = a * np.abs(u[:, 0]) + radius
    extent_y = a * np.abs(u[:, 1]) + radius
    # The pixel lattice is anchored at the origin, so that a cell's sampled footprint
    # does not depend on the other cells: disjoint cells add exactly.
    x0 = (math.floor(float(np.min(centre[:, 0] - extent_x)) / h) - 1) * h
    y0 = (math.floor(float(np.min(centre[:, 1] - extent_y)) / h) - 1) * h
    width = int(math.ceil((float(np.max(centre[:, 0] + extent_x)) - x0) / h)) + 2
    row, j0, j1 = _row_intervals(centre, u, a, radius, h, y0, x0)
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
    return float(covered.sum()) * h * h


def basal_radius(position, director, length, radius: float,
                 resolution: float | None = None) -> float:
    """Radius [µm] of the disc with the colony's basal area, ``sqrt(area / π)``."""
    return math.sqrt(footprint_area(position, director, length, radius, resolution) / math.pi)
