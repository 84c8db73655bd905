"""Names, shapes and dtypes of everything stored in a trajectory file.

The per-cell fields and the event-table columns are the contract of
``docs/architecture.md``; the event columns come from the engine's layout declaration
(:mod:`verticalization.abm.layout`), the frame fields are declared here; the writer
validates with them and the reader builds empty tables from them.
The file layout, in full in ``docs/trajectory.md``, is in short::

    /                       attrs: schema, schema_version
    /VTKHDF                 VTK's temporal PolyData (Version 2.2): ParaView opens it
        Points              (sum N, 3)  cell centres, all frames concatenated
        PointData/<field>   (sum N, ...) the other per-cell fields
        NumberOfPoints      (n_frames,)  cells per frame
        Vertices/...        one vertex per cell; Lines, Polygons, Strips empty
        Steps/              the frame index: Values (time [s]), PointOffsets, ...
    /verticalization        attrs: package version, creation time, parameters (JSON),
                            derived values (JSON), seed, meta (JSON)
        parameters, derived attrs only: the same values, one attribute each
        events/<kind>/<col> divisions, removals, reorientations (attr n_rows)
        checkpoint/slot_<k> the latest checkpoint (attr ``current`` names k)
"""

from __future__ import annotations

import numpy as np

from ..abm.layout import EVENT_COLUMNS as _ENGINE_EVENT_COLUMNS

__all__ = [
    "SCHEMA",
    "SCHEMA_VERSION",
    "VTKHDF_VERSION",
    "FRAME_FIELDS",
    "EVENT_COLUMNS",
    "EVENT_KINDS",
    "POLY_TOPOLOGIES",
]

#: Value of the root attribute ``schema`` that marks a verticalization trajectory.
SCHEMA = "verticalization.trajectory"
#: Version of the layout below; readers refuse files with a newer version.
SCHEMA_VERSION = 1
#: VTKHDF version written to ``/VTKHDF/Version`` (2.2: temporal PolyData, and
#: groups beside ``/VTKHDF`` officially ignored by VTK).
VTKHDF_VERSION = (2, 2)

# name -> (trailing shape, dtype).  Shapes are per cell / per event row.
FRAME_FIELDS: dict[str, tuple[tuple[int, ...], np.dtype]] = {
    "id": ((), np.dtype(np.int64)),
    "parent": ((), np.dtype(np.int64)),
    "position": ((3,), np.dtype(np.float64)),
    "director": ((3,), np.dtype(np.float64)),
    "length": ((), np.dtype(np.float64)),
    "growth_rate": ((), np.dtype(np.float64)),
    "birth_time": ((), np.dtype(np.float64)),
    "force_inplane_sum": ((), np.dtype(np.float64)),
    "contact_force": ((3,), np.dtype(np.float64)),
    "contact_torque": ((), np.dtype(np.float64)),
    "n_contacts": ((), np.dtype(np.int32)),
}

#: ``{kind: {column: (trailing shape, dtype)}}``, derived from the engine's one declaration
#: of its event rows (:mod:`verticalization.abm.layout`).
EVENT_COLUMNS: dict[str, dict[str, tuple[tuple[int, ...], np.dtype]]] = _ENGINE_EVENT_COLUMNS

EVENT_KINDS = tuple(EVENT_COLUMNS)

#: The four PolyData cell categories of VTKHDF, in the order of ``Steps/CellOffsets``.
POLY_TOPOLOGIES = ("Vertices", "Lines", "Polygons", "Strips")
