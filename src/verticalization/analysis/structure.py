"""The three-dimensional shape of a biofilm: height, volume, layers, aspect ratio (Fig. 4c).

The full-3D model keeps every cell, so a colony grows into the third dimension and
the quantities of Fig. 4c can be measured on it.  Everything here is computed on
vertical *columns*: the lines ``x = x_i, y = y_j`` of a square grid of spacing
``h`` that covers the colony.  A spherocylinder (capsule) of centre ``c``, unit
axis ``n``, cylinder length ``l`` and radius ``R`` is convex, so a column meets it
in one interval ``[z_lo, z_hi]`` (or not at all), which has a closed form
(:func:`column_intervals`).  From the intervals of every cell:

* ``union_volume``: ``h² Σ_columns |∪ intervals|``, the volume of the union of
  the cells (overlaps counted once), a midpoint rule in x and y that is exact in
  z.  It converges to the true union volume as ``h → 0``
  (the tests check a capsule, two overlapping spheres and Monte Carlo
  sampling of a random pile).  The error of one cell is a lattice error, as likely
  positive as negative: rms over random positions, for a 2-µm cell at the default
  ``h = R/4``, 1 % lying along a grid axis, 2 % upright and about 0.3 % at random
  orientations (0.3-0.7 % and 0.1-0.2 % at R/8 and R/16).  Over a colony the
  errors of cells at unrelated positions partly cancel.
* ``layers``: the number of cells a column passes through.  ``layers_max`` is
  its maximum over the columns, ``layers_mean`` its mean over the covered
  columns (area-weighted).  Both are counts of cells, not of arbitrary slabs of
  height.
* ``top_height`` ``H_top``: the highest point of any cell,
  ``max(z + (l/2)|n_z| + R)`` (closed form, no grid).

``cell_volume_sum`` is ``Σ (π R² l + 4/3 π R³)``: the summed cell volumes, which
exceed the union volume by the cells' overlaps.  The paper's height of Fig. 4c is
``H = 3 V / (2 R_B²)`` (as printed; :func:`.expansion.aspect_ratio`), the
height of "a semi-ellipsoid with a circular base of radius R_B and volume V";
``fit_height`` uses the union volume for V.  ``top_height / R_B`` is the
directly measured aspect ratio.  R_B is the basal radius of the surface-adhered
cells' footprints (:func:`.expansion.frame_basal_radius`).

:class:`OrientationProfile` gives P(|n_z|) against the distance from the
colony's centre (surface-adhered cells) or against the height of the cell
centre (all cells).

These analyses need a plane substrate.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..errors import ConfigError
from .base import Analysis, check_positive, new_axes, result
from .cells import VERTICAL_NZ, cell_volume, in_plane_radius, on_surface, verticality
from .data import as_runs
from .expansion import aspect_ratio, frame_basal_radius

__all__ = ["column_intervals", "columns", "union_volume", "ColonyStructure",
           "OrientationProfile"]

_TINY = 1e-14


def column_intervals(x, y, centre, director, length, radius: float):
    """Where the vertical line through ``(x, y)`` meets a spherocylinder.

    All arguments broadcast against each other: ``x``, ``y`` (m,) column
    positions; ``centre``, ``director`` (m, 3) the capsule's centre and unit
    axis; ``length`` (m,) its cylinder length [µm].  Returns ``(lo, hi, hit)``:
    the interval ``lo <= z <= hi`` inside the capsule and whether there is one.

    The capsule is the set of points within R of the segment ``a + s n``,
    ``0 <= s <= l``, ``a = c - (l/2) n``; it is the union of the finite
    cylinder and the two end spheres, all convex, and so is its intersection with
    the line ``p(z) = (x, y, z)``: the interval is the hull of the three pieces.
    With ``w = (x, y, 0) - a``:

    * cylinder: ``|A + z B|² <= R²`` with ``A = w - (w·n) n`` and
      ``B = e_z - n_z n`` (a quadratic in z), and ``0 <= w·n + z n_z <= l``;
    * spheres at ``a`` and ``a + l n``: ``|z - e_z| <= sqrt(R² - d²)``, d the
      in-plane distance of the column from the end point.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    c = np.asarray(centre, dtype=np.float64)
    n = np.asarray(director, dtype=np.float64)
    ln = np.asarray(length, dtype=np.float64)
    half = 0.5 * ln
    a = c - half[..., None] * n
    b = c + half[..., None] * n
    wx, wy, wz = x - a[..., 0], y - a[..., 1], -a[..., 2]
    nx, ny, nz = n[..., 0], n[..., 1], n[..., 2]
    wn = wx * nx + wy * ny + wz * nz
    Ax, Ay, Az = wx - wn * nx, wy - wn * ny, wz - wn * nz
    Bx, By, Bz = -nz * nx, -nz * ny, 1.0 - nz * nz
    b2 = Bx * Bx + By * By + Bz * Bz                 # = 1 - n_z²
    b1 = Ax * Bx + Ay * By + Az * Bz
    b0 = Ax * Ax + Ay * Ay + Az * Az - radius * radius
    inf = np.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        upright = b2 < _TINY
        disc = b1 * b1 - b2 * b0
        root = np.sqrt(np.maximum(disc, 0.0))
        safe_b2 = np.where(upright, 1.0, b2)
        c_lo = np.where(upright, np.where(b0 <= 0.0, -inf, inf), (-b1 - root) / safe_b2)
        c_hi = np.where(upright, np.where(b0 <= 0.0, inf, -inf), (-b1 + root) / safe_b2)
        c_ok = np.where(upright, b0 <= 0.0, disc >= 0.0)
        # the slab 0 <= w·n + z n_z <= l
        flat = np.abs(nz) < _TINY
        safe_nz = np.where(flat, 1.0, nz)
        s0, s1 = -wn / safe_nz, (ln - wn) / safe_nz
        in_slab = (wn >= 0.0) & (wn <= ln)
        s_lo = np.where(flat, np.where(in_slab, -inf, inf), np.minimum(s0, s1))
        s_hi = np.where(flat, np.where(in_slab, inf, -inf), np.maximum(s0, s1))
        cyl_lo = np.maximum(c_lo, s_lo)
        cyl_hi = np.minimum(c_hi, s_hi)
        cyl_ok = c_ok & (cyl_lo <= cyl_hi)
        lo = np.where(cyl_ok, cyl_lo, inf)
        hi = np.where(cyl_ok, cyl_hi, -inf)
        for e in (a, b):
            d2 = (x - e[..., 0]) ** 2 + (y - e[..., 1]) ** 2
            ok = d2 <= radius * radius
            r = np.sqrt(np.maximum(radius * radius - d2, 0.0))
            lo = np.where(ok, np.minimum(lo, e[..., 2] - r), lo)
            hi = np.where(ok, np.maximum(hi, e[..., 2] + r), hi)
    hit = lo <= hi
    return lo, hi, hit


def columns(position, director, length, radius: float, spacing: float,
            chunk: int = 2_000_000):
    """The column intervals of a set of cells on a square grid of spacing ``spacing``.

    The grid is ``x_i = (i + 1/2) h`` (and the same in y) for integer i, so it
    does not depend on the cells.  Returns a dict: ``ix``, ``iy`` (int64 column
    indices), ``lo``, ``hi`` (the interval [µm]) and ``cell`` (the cell's row), one
    entry per column that meets a cell, sorted by column and then ``lo``;
    ``spacing``.
    """
    check_positive("spacing", spacing)
    h = float(spacing)
    p = np.asarray(position, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(director, dtype=np.float64).reshape(-1, 3)
    ln = np.asarray(length, dtype=np.float64).reshape(-1)
    half = 0.5 * ln[:, None] * np.abs(d[:, :2])
    lo_xy = p[:, :2] - half - radius
    hi_xy = p[:, :2] + half + radius
    i0 = np.floor(lo_xy / h - 0.5).astype(np.int64)
    i1 = np.ceil(hi_xy / h - 0.5).astype(np.int64)
    nxy = np.maximum(i1 - i0 + 1, 0)
    per_cell = nxy[:, 0] * nxy[:, 1]
    out = {k: [] for k in ("ix", "iy", "lo", "hi", "cell")}
    start = 0
    n_cells = p.shape[0]
    while start < n_cells:
        # cells of this chunk: as many as keep the (cell, column) pairs below ``chunk``
        acc = np.cumsum(per_cell[start:])
        stop = start + max(1, int(np.searchsorted(acc, chunk, side="right")))
        rows = np.arange(start, stop)
        counts = per_cell[rows]
        cell = np.repeat(rows, counts)
        offset = np.arange(cell.size) - np.repeat(np.cumsum(counts) - counts, counts)
        width = nxy[cell, 0]
        ix = i0[cell, 0] + offset % np.maximum(width, 1)
        iy = i0[cell, 1] + offset // np.maximum(width, 1)
        lo, hi, hit = column_intervals((ix + 0.5) * h, (iy + 0.5) * h, p[cell], d[cell],
                                       ln[cell], radius)
        for key, val in (("ix", ix), ("iy", iy), ("lo", lo), ("hi", hi), ("cell", cell)):
            out[key].append(val[hit])
        start = stop
    res = {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in out.items()}
    for key in ("ix", "iy", "cell"):
        res[key] = res[key].astype(np.int64)
    if res["ix"].size:
        order = np.lexsort((res["lo"], res["iy"], res["ix"]))
        res = {k: v[order] for k, v in res.items()}
    res["spacing"] = h
    return res


def _column_keys(col: dict) -> tuple[np.ndarray, np.ndarray]:
    """Start index of each column's run of intervals, and the run lengths."""
    if col["ix"].size == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    new = np.ones(col["ix"].size, dtype=bool)
    new[1:] = (col["ix"][1:] != col["ix"][:-1]) | (col["iy"][1:] != col["iy"][:-1])
    starts = np.flatnonzero(new)
    return starts, np.diff(np.append(starts, col["ix"].size))


def _union_lengths(col: dict, starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Length of the union of each column's intervals (sorted by ``lo`` within a column;
    ``starts``, ``counts`` from :func:`_column_keys`)."""
    lo, hi = col["lo"], col["hi"]
    if lo.size == 0:
        return np.zeros(0)
    group = np.repeat(np.arange(starts.size), counts)
    # shift each column by a multiple of a span larger than any interval, so that one
    # running maximum over all columns restarts at every column
    span = 4.0 * (max(np.abs(lo).max(), np.abs(hi).max()) + 1.0)
    shift = group * span
    run_max = np.maximum.accumulate(hi + shift)
    prev = np.empty_like(run_max)
    prev[0] = -np.inf
    prev[1:] = run_max[:-1]
    piece = np.maximum(hi + shift - np.maximum(lo + shift, prev), 0.0)
    return np.add.reduceat(piece, starts)


def union_volume(position, director, length, radius: float, spacing: float) -> float:
    """Volume of the union of the cells [µm³] on columns of spacing ``spacing``."""
    col = columns(position, director, length, radius, spacing)
    return float(_union_lengths(col, *_column_keys(col)).sum() * spacing * spacing)


def _check_plane(run) -> None:
    if run.substrate.kind != "plane":
        raise ConfigError(f"substrate={run.substrate.kind!r}: the structure analyses need "
                          "the plane substrate")


def _check_frames(frames: str) -> str:
    if frames not in ("all", "last"):
        raise ConfigError(f"frames={frames!r}: allowed 'all', 'last'")
    return frames


def _frame_indices(run, frames: str):
    """The frames of ``run`` an analysis reads: every one, or the last."""
    return range(run.n_frames) if frames == "all" else [run.n_frames - 1]


class ColonyStructure(Analysis):
    """Height, volume, layers and aspect ratio of each frame (Fig. 4c; see the module docstring).

    Parameters
    ----------
    spacing : column spacing h [µm]; default R/4.
    surface_tolerance, resolution : the surface cells and the footprint grid of R_B
        (as in :class:`~verticalization.analysis.expansion.ExpansionSpeed`).
    frames : ``"all"`` or ``"last"``: which frames of each run to measure.

    Results (lists, one array per run, one value per measured frame): ``times`` [s],
    ``top_height`` [µm], ``union_volume`` and ``cell_volume_sum`` [µm³],
    ``basal_radius`` [µm], ``fit_height`` (``3 V/(2 R_B²)``, V the union volume) [µm],
    ``aspect_ratio`` (``H_top/R_B``), ``fit_aspect_ratio`` (``3V/(2 R_B³)``),
    ``layers_max``, ``layers_mean``, ``n_cells``.
    """

    _FIELDS = ("times", "top_height", "union_volume", "cell_volume_sum", "basal_radius",
               "layers_max", "layers_mean", "n_cells")

    def __init__(self, spacing: float | None = None, surface_tolerance: float | None = 0.25,
                 resolution: float | None = None, frames: str = "all") -> None:
        if spacing is not None:
            check_positive("spacing", spacing)
        self.spacing = spacing
        self.surface_tolerance = surface_tolerance
        self.resolution = resolution
        self.frames = _check_frames(frames)

    def compute(self, data, basal_radii: Sequence | None = None) -> "ColonyStructure":
        """``basal_radii``: R_B [µm] of every frame of each run, already measured with this
        analysis' ``surface_tolerance`` and ``resolution`` (the ``basal_radii`` of an
        :class:`~verticalization.analysis.expansion.ExpansionSpeed` of the same runs);
        None measures them here."""
        runs = as_runs(data)
        if basal_radii is not None and len(basal_radii) != len(runs):
            raise ConfigError(f"basal_radii: {len(basal_radii)} arrays given for {len(runs)} "
                              "runs")
        self._out = {k: [] for k in self._FIELDS}
        for j, run in enumerate(runs):
            _check_plane(run)
            h = self.spacing if self.spacing is not None else 0.25 * run.radius
            rows = {k: [] for k in self._FIELDS}
            for k in _frame_indices(run, self.frames):
                cells = run.frame(k)
                rows["times"].append(run.times[k])
                rows["basal_radius"].append(
                    basal_radii[j][k] if basal_radii is not None else frame_basal_radius(
                        cells, run.radius, self.surface_tolerance, self.resolution,
                        run.substrate))
                for key, val in frame_structure(cells, run.radius, h).items():
                    rows[key].append(val)
            for key in self._FIELDS:
                self._out[key].append(np.asarray(rows[key], dtype=np.float64))
        return self._done()

    @result
    def times(self) -> list[np.ndarray]:
        """Frame times [s]."""
        return self._out["times"]

    @result
    def top_height(self) -> list[np.ndarray]:
        """Highest point of any cell, ``max(z + (l/2)|n_z| + R)`` [µm]."""
        return self._out["top_height"]

    @result
    def union_volume(self) -> list[np.ndarray]:
        """Volume of the union of the cells on the columns [µm³]."""
        return self._out["union_volume"]

    @result
    def cell_volume_sum(self) -> list[np.ndarray]:
        """Summed cell volumes ``Σ (π R² l + 4/3 π R³)`` [µm³]."""
        return self._out["cell_volume_sum"]

    @result
    def basal_radius(self) -> list[np.ndarray]:
        """Basal radius R_B of the surface cells' footprints [µm]."""
        return self._out["basal_radius"]

    @result
    def layers_max(self) -> list[np.ndarray]:
        """Largest number of cells a column passes through."""
        return self._out["layers_max"]

    @result
    def layers_mean(self) -> list[np.ndarray]:
        """Mean number of cells a covered column passes through."""
        return self._out["layers_mean"]

    @result
    def n_cells(self) -> list[np.ndarray]:
        """Number of cells."""
        return self._out["n_cells"]

    @property
    def fit_height(self) -> list[np.ndarray]:
        """``3 V / (2 R_B²)`` with the union volume [µm]."""
        return [rb * a for rb, a in zip(self.basal_radius, self.fit_aspect_ratio)]

    @property
    def fit_aspect_ratio(self) -> list[np.ndarray]:
        """``H/R_B`` with ``H = 3V/(2 R_B²)`` (Fig. 4c as printed), V the union volume."""
        return [aspect_ratio(v, rb) for v, rb in zip(self.union_volume, self.basal_radius)]

    @property
    def aspect_ratio(self) -> list[np.ndarray]:
        """``H_top / R_B``: the highest cell point over the basal radius."""
        out = []
        for ht, rb in zip(self.top_height, self.basal_radius):
            with np.errstate(divide="ignore", invalid="ignore"):
                out.append(np.where(rb > 0, ht / rb, np.nan))
        return out

    def plot(self, ax=None, labels: Sequence[str] | None = None, min_cells: int = 8):
        """Aspect ratio against the union volume (Fig. 4c's axes): measured ``H_top/R_B``
        (solid) and the semi-ellipsoid reading ``3V/(2R_B³)`` (dashed), one colour a run,
        from ``min_cells`` cells on (a few cells have no basal disc to speak of)."""
        ax = new_axes(ax, figsize=(4.6, 3.6))
        for j, (v, a, f, n) in enumerate(zip(self.union_volume, self.aspect_ratio,
                                             self.fit_aspect_ratio, self.n_cells)):
            ok = (v > 0) & (n >= min_cells)
            label = labels[j] if labels is not None else f"run {j + 1}"
            line, = ax.plot(v[ok], a[ok], "-", lw=1.4, label=label)
            ax.plot(v[ok], f[ok], "--", lw=1.0, color=line.get_color())
        ax.set_xscale("log")
        ax.set_xlabel("biofilm volume V [µm³] (union of cells)")
        ax.set_ylabel("aspect ratio H / R_B")
        ax.set_title(f"solid: H = top height; dashed: H = 3V/(2R_B²); from {min_cells} cells",
                     fontsize=8)
        ax.legend(fontsize=7, frameon=False)
        return ax


def frame_structure(cells: dict, radius: float, spacing: float) -> dict[str, float]:
    """``top_height``, ``union_volume``, ``cell_volume_sum``, ``layers_max``,
    ``layers_mean`` and ``n_cells`` of one frame (see the module docstring)."""
    pos = np.asarray(cells["position"], dtype=np.float64).reshape(-1, 3)
    n = pos.shape[0]
    if n == 0:
        return {"top_height": 0.0, "union_volume": 0.0, "cell_volume_sum": 0.0,
                "layers_max": 0.0, "layers_mean": 0.0, "n_cells": 0}
    ln = np.asarray(cells["length"], dtype=np.float64)
    col = columns(pos, cells["director"], ln, radius, spacing)
    starts, counts = _column_keys(col)
    return {"top_height": float(np.max(pos[:, 2] + 0.5 * ln * verticality(cells["director"])
                                       + radius)),
            "union_volume": float(_union_lengths(col, starts, counts).sum()
                                  * spacing * spacing),
            "cell_volume_sum": float(cell_volume(ln, radius).sum()),
            # (a spacing much wider than the cells can leave every column empty)
            "layers_max": float(counts.max()) if counts.size else 0.0,
            "layers_mean": float(counts.mean()) if counts.size else 0.0,
            "n_cells": n}


class OrientationProfile(Analysis):
    """P(|n_z|) against the radius (surface-adhered cells) or the height (all cells).

    Parameters
    ----------
    axis : ``"radius"``: in-plane distance of the centre of a surface-adhered cell
        from the colony's centre; ``"height"``: height z of the cell centre (every cell).
    bin_width : width of the radius or height bins [µm]; default 2R (a cell diameter).
    nz_bins : number of |n_z| bins on [0, 1].
    frames : ``"last"`` (default) or ``"all"``: the frames pooled.
    surface_tolerance : as :func:`~verticalization.analysis.cells.on_surface`.

    Results: ``edges`` (bins of the axis [µm]), ``nz_edges``, ``counts``
    (n_bins, nz_bins) pooled over runs and frames, ``density`` (each row a
    normalized P(|n_z|), NaN where a bin is empty), ``vertical_fraction`` and
    ``mean_nz`` per bin, ``n`` cells per bin.
    """

    def __init__(self, axis: str = "height", bin_width: float | None = None,
                 nz_bins: int = 20, frames: str = "last",
                 surface_tolerance: float = 0.25) -> None:
        if axis not in ("radius", "height"):
            raise ConfigError(f"axis={axis!r}: allowed 'radius', 'height'")
        if bin_width is not None:
            check_positive("bin_width", bin_width)
        if int(nz_bins) < 2:
            raise ConfigError(f"nz_bins={nz_bins!r}: allowed an integer >= 2")
        self.axis = axis
        self.bin_width = bin_width
        self.nz_bins = int(nz_bins)
        self.frames = _check_frames(frames)
        self.surface_tolerance = surface_tolerance

    def compute(self, data) -> "OrientationProfile":
        runs = as_runs(data)
        xs, nzs = [], []
        radius = runs[0].radius
        for run in runs:
            _check_plane(run)
            for k in _frame_indices(run, self.frames):
                cells = run.frame(k)
                nz = verticality(cells["director"])
                if self.axis == "height":
                    xs.append(np.asarray(cells["position"], dtype=np.float64)[:, 2])
                    nzs.append(nz)
                else:
                    keep = on_surface(cells, run.radius, self.surface_tolerance)
                    xs.append(in_plane_radius(cells["position"][keep], run.centre(k)))
                    nzs.append(nz[keep])
        x = np.concatenate(xs) if xs else np.zeros(0)
        nz = np.concatenate(nzs) if nzs else np.zeros(0)
        w = self.bin_width if self.bin_width is not None else 2.0 * radius
        top = max(float(x.max()) if x.size else 0.0, w)
        n_bins = max(1, int(math.ceil(top / w + 1e-12)))
        self._edges = np.arange(n_bins + 1) * w
        self._nz_edges = np.linspace(0.0, 1.0, self.nz_bins + 1)
        self._counts, _, _ = np.histogram2d(np.clip(x, 0.0, None), np.clip(nz, 0.0, 1.0),
                                            bins=(self._edges, self._nz_edges))
        idx = np.clip(np.searchsorted(self._edges, x, side="right") - 1, 0, n_bins - 1)
        self._n = np.bincount(idx, minlength=n_bins).astype(np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            self._vf = np.bincount(idx, weights=(nz > VERTICAL_NZ).astype(float),
                                   minlength=n_bins) / self._n
            self._mean = np.bincount(idx, weights=nz, minlength=n_bins) / self._n
        return self._done()

    @result
    def edges(self) -> np.ndarray:
        return self._edges

    @result
    def nz_edges(self) -> np.ndarray:
        return self._nz_edges

    @result
    def counts(self) -> np.ndarray:
        return self._counts

    @result
    def n(self) -> np.ndarray:
        return self._n

    @result
    def density(self) -> np.ndarray:
        """P(|n_z|) per bin (integrates to 1 over |n_z| in each non-empty row)."""
        width = np.diff(self._nz_edges)
        with np.errstate(divide="ignore", invalid="ignore"):
            return self._counts / (self._counts.sum(axis=1, keepdims=True) * width)

    @result
    def vertical_fraction(self) -> np.ndarray:
        return self._vf

    @result
    def mean_nz(self) -> np.ndarray:
        return self._mean

    def plot(self, ax=None, min_count: int = 5):
        """P(|n_z|) as a colour map against the radius or the height; rows with fewer
        than ``min_count`` cells are grey, and each row's cell count is written at its
        right."""
        ax = new_axes(ax, figsize=(4.8, 3.6))
        dens = np.array(self.density, dtype=np.float64)
        dens[self._n < min_count] = np.nan
        import matplotlib as mpl

        cmap = mpl.colormaps["viridis"].with_extremes(bad="0.85")
        mesh = ax.pcolormesh(self._nz_edges, self._edges, np.ma.masked_invalid(dens),
                             cmap=cmap, shading="flat")
        ax.figure.colorbar(mesh, ax=ax, label="P(|n_z|)", pad=0.12)
        for k in range(self._n.size):
            ax.text(1.01, 0.5 * (self._edges[k] + self._edges[k + 1]), f"{int(self._n[k])}",
                    transform=ax.get_yaxis_transform(), fontsize=6, va="center")
        ax.set_title(f"grey: fewer than {min_count} cells; right: cells per row", fontsize=7)
        ax.set_xlabel("|n_z|")
        ax.set_ylabel("distance from the centre [µm] (surface cells)" if self.axis == "radius"
                      else "height of the cell centre z [µm]")
        return ax
