"""Single-cell instability theory (Supplementary "Models for cell instabilities").

The theory's three models stand beside the engine and share its energy:

* :mod:`.closed_forms` the Supplement's formulas (delta0, b3, p_t and its approximations,
  tau_t and its limit), in dimensionally consistent form, and the printed versions;
* :mod:`.toy` the rod on an elastic foundation (compression and peeling, Supplementary
  Fig. 4) with its own numerics;
* :mod:`.cell_line` Euler buckling (Case I) and the line of cells (Case II), continuum form
  and a discrete line built from the model cell (Supplementary Fig. 3);
* :mod:`.model_cell`, :mod:`.piston`, :mod:`.peeling` the numerics of the real model cell:
  the engine's surface energy, the piston work, the stiffness matrix and the thresholds;
* :mod:`.thresholds` the side-by-side summary used by ``verticalization theory``;
* :mod:`.dynamics` a slowly squeezed cell integrated in time (the dynamic check);
* :mod:`.plots` the p_t(l) and tau_t(l) curves of Fig. 2a,b.

Units: µm, pN (pressure pN/µm of footprint perimeter, torque pN µm).
"""

from . import cell_line, closed_forms, toy
from .model_cell import ModelCell
from .peeling import PeelingResult, peeling_threshold, stable_angle
from .piston import CompressionResult, Pistons, compression_threshold, stiffness_matrix
from .thresholds import threshold_table, thresholds

__all__ = [
    "cell_line",
    "closed_forms",
    "toy",
    "ModelCell",
    "Pistons",
    "CompressionResult",
    "compression_threshold",
    "stiffness_matrix",
    "PeelingResult",
    "peeling_threshold",
    "stable_angle",
    "thresholds",
    "threshold_table",
]
