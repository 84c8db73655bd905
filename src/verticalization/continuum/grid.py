"""Finite-volume grids for the continuum model: planar (symmetric) and radial.

Cell ``i`` spans ``[i dx, (i + 1) dx]``.  The *measure* of a cell is what a
density is multiplied by to count cells, and the *area* of a face what a flux
is multiplied by:

* ``planar``: a biofilm symmetric about ``x = 0``, solved on ``x >= 0``.  A cell
  stands for both mirror images, so its measure is ``2 dx`` and each face area
  is 2 (per unit length in y): sums over the grid count the whole biofilm.
* ``radial``: axisymmetric; measure ``pi (r_out^2 - r_in^2)``, face area
  ``2 pi r``.

The face at the origin has zero flux (symmetry); so does the outer face of
the grid, which lies in empty space.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Grid"]


class Grid:
    """A uniform 1D grid of ``n`` cells of width ``dx`` in ``geometry``.

    Attributes (all float64): ``faces`` (n+1,), ``centres`` (n,), ``measure``
    (n,), ``area`` (n+1,).
    """

    def __init__(self, geometry: str, dx: float, n: int):
        self.geometry = geometry
        self.dx = float(dx)
        self.n = int(n)
        self.faces = np.arange(self.n + 1, dtype=float) * self.dx
        self.centres = 0.5 * (self.faces[1:] + self.faces[:-1])
        if geometry == "planar":
            self.measure = np.full(self.n, 2.0 * self.dx)
            self.area = np.full(self.n + 1, 2.0)
        else:
            self.measure = math.pi * (self.faces[1:] ** 2 - self.faces[:-1] ** 2)
            self.area = 2.0 * math.pi * self.faces
        self.area[0] = 0.0

    def __repr__(self) -> str:
        return f"Grid({self.geometry!r}, dx={self.dx:g}, n={self.n})"

    @property
    def length(self) -> float:
        return self.n * self.dx

    def extended(self, n: int) -> "Grid":
        """The same grid with ``n >= self.n`` cells."""
        return Grid(self.geometry, self.dx, max(n, self.n))

    def covered_fraction(self, radius: float) -> np.ndarray:
        """Fraction of each cell's measure lying within ``radius`` of the origin."""
        lo, hi = self.faces[:-1], self.faces[1:]
        if self.geometry == "planar":
            return np.clip((radius - lo) / (hi - lo), 0.0, 1.0)
        return np.clip((radius**2 - lo**2) / (hi**2 - lo**2), 0.0, 1.0)

    def position_in_cell(self, i: int, fraction: float) -> float:
        """Position that encloses ``fraction`` of cell ``i``'s measure."""
        lo, hi = self.faces[i], self.faces[i + 1]
        if self.geometry == "planar":
            return lo + fraction * (hi - lo)
        return math.sqrt(lo * lo + fraction * (hi * hi - lo * lo))

    def front(self, u: np.ndarray, rho0: float) -> float:
        """Edge of the close-packed region of the density ``u`` (n,) [L].

        With ``j`` the last cell at ``u >= rho0`` (to 1e-9) and the next cell
        filled to ``u_{j+1} < rho0``, the edge encloses cells ``0..j`` and the
        fraction ``u_{j+1}/rho0`` of cell ``j+1``: the sub-cell front of the
        volume-of-fluid reading of the enthalpy method.  Before any cell is
        close-packed, the outer face of the outermost occupied cell.
        """
        full = np.flatnonzero(u >= rho0 * (1.0 - 1e-9))
        if full.size == 0:
            occ = np.flatnonzero(u > 0.0)
            return float(self.faces[occ[-1] + 1]) if occ.size else 0.0
        j = int(full[-1])
        if j + 1 >= self.n:
            return float(self.faces[-1])
        frac = min(max(u[j + 1] / rho0, 0.0), 1.0)
        return self.position_in_cell(j + 1, frac)
