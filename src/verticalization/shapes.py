"""Geometry of one cell's footprint, shared by the engine, the analyses and the theory.

A cell is a spherocylinder of radius ``R`` and cylinder length ``l`` whose director has
vertical component ``n_z``.  Its footprint on the surface (the projection of the cell on
the substrate plane) is a stadium: a rectangle of length ``L = l sqrt(1 - n_z^2)`` (the
projected cylinder length) and width ``2R``, closed by two half discs of radius ``R``.

The footprint perimeter ``2 L + 2 pi R`` is the length over which the in-plane contact
forces of a cell are spread when the paper turns their sum into a pressure (main text,
"the compression felt by a cell"; Supplementary Fig. 12b): ``p = sum |F| / perimeter``.
"""

from __future__ import annotations

import numpy as np

from ._jit import kernel

__all__ = ["footprint_perimeter"]


@kernel
def footprint_perimeter(l, nz, R):
    """Footprint perimeter ``2 l sqrt(1 - n_z^2) + 2 pi R`` [µm].

    ``l`` cylinder length [µm], ``nz`` the director's z component (its sign does not
    matter), ``R`` radius [µm]; float64 scalars, or arrays of one shape for ``l`` and
    ``nz`` (numpy broadcasting).  ``1 - n_z^2`` is clipped at 0 against round-off.
    """
    return 2.0 * l * np.sqrt(np.maximum(1.0 - nz * nz, 0.0)) + 2.0 * np.pi * R
