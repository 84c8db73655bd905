"""Per-cell geometric quantities shared by the analyses.

A cell is a spherocylinder of radius ``R``, cylinder length ``l`` and unit
director ``n``.  Because ``n`` and ``-n`` are the same cell, every observable
uses the verticality ``|n_z|``.  Its footprint on the surface (its projection
onto ``z = 0``, see :mod:`.footprint`) is a stadium with projected cylinder
length ``L = l sqrt(1 - n_z²)``:

* footprint perimeter ``2 L + 2 π R`` (the normalisation of the surface
  pressure, main text Fig. 2a and Supplementary Fig. 12b);
* footprint area ``2 R L + π R²`` (Supplementary Fig. 12a and the ratio ξ
  of vertical to horizontal footprints, Fig. 3a).
"""

from __future__ import annotations

import numpy as np

from .. import shapes
from .summary import VERTICAL_NZ

__all__ = ["VERTICAL_NZ", "verticality", "is_vertical", "projected_length",
           "footprint_perimeter", "stadium_area", "in_plane_radius", "on_surface",
           "cell_volume", "annulus_area"]


def verticality(director) -> np.ndarray:
    """``|n_z|`` of each (normalised) director, shape (N,)."""
    d = np.asarray(director, dtype=np.float64).reshape(-1, 3)
    norm = np.linalg.norm(d, axis=1)
    return np.abs(d[:, 2]) / np.where(norm > 0, norm, 1.0)


def is_vertical(director, threshold: float = VERTICAL_NZ) -> np.ndarray:
    """Vertical cells: ``|n_z| > threshold`` (the paper's 0.5, Fig. 1)."""
    return verticality(director) > threshold


def projected_length(length, director) -> np.ndarray:
    """Projected cylinder length ``L = l sqrt(1 - n_z²)`` [µm]."""
    nz = verticality(director)
    return np.asarray(length, dtype=np.float64) * np.sqrt(np.clip(1.0 - nz**2, 0.0, None))


def footprint_perimeter(length, director, radius: float) -> np.ndarray:
    """Perimeter of the footprint stadium ``2 L + 2 π R`` [µm]
    (:func:`verticalization.shapes.footprint_perimeter`, the engine's own)."""
    return shapes.footprint_perimeter(np.asarray(length, dtype=np.float64).reshape(-1),
                                      verticality(director), float(radius))


def stadium_area(length, director, radius: float) -> np.ndarray:
    """Area of one cell's footprint ``2 R L + π R²`` [µm²]."""
    return 2.0 * radius * projected_length(length, director) + np.pi * radius**2


def annulus_area(substrate, inner, outer) -> np.ndarray:
    """Surface area [µm²] between the distances ``inner`` and ``outer`` [µm] of a point:
    ``pi (outer² - inner²)`` on the plane and the (developable) cylinder; on a sphere the
    difference of cap areas ``2 pi Rs² (cos(inner / Rs) - cos(outer / Rs))``, exact for
    geodesic distances from the centre of the surface coordinates' map (the origin) and
    approximate, like the radii themselves, about a colony centre off the origin
    (:mod:`.data`).  ``substrate`` None is the plane."""
    inner = np.asarray(inner, dtype=np.float64)
    outer = np.asarray(outer, dtype=np.float64)
    if substrate is not None and substrate.kind == "sphere":
        return substrate.cap_area(outer) - substrate.cap_area(inner)
    return np.pi * (outer**2 - inner**2)


def cell_volume(length, radius: float) -> np.ndarray:
    """Spherocylinder volume ``π R² l + 4/3 π R³`` [µm³]."""
    return np.pi * radius**2 * np.asarray(length, dtype=np.float64) + 4.0 / 3.0 * np.pi * radius**3


def in_plane_radius(position, centre) -> np.ndarray:
    """Distance of each in-plane cell centre from ``centre`` (2,) [µm]."""
    p = np.asarray(position, dtype=np.float64).reshape(-1, 3)
    return np.hypot(p[:, 0] - centre[0], p[:, 1] - centre[1])


def on_surface(cells: dict, radius: float, tolerance: float = 0.25) -> np.ndarray:
    """Surface-attached cells: the lowest point of the centre line below ``R (1 + tolerance)``.

    The lowest centre-line point is at height ``z - (l/2) |n_z|``; a cell
    touches the surface when it is below ``R``.  The tolerance (in units of R)
    admits imaged cells whose heights carry segmentation errors.  Every cell of
    the quasi-3D model touches the surface.
    """
    pos = np.asarray(cells["position"], dtype=np.float64).reshape(-1, 3)
    low = pos[:, 2] - 0.5 * np.asarray(cells["length"], dtype=np.float64) * \
        verticality(cells["director"])
    return low < radius * (1.0 + tolerance)
