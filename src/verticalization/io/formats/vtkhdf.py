"""A standalone VTKHDF file for ParaView: every cell as a line segment with cell data.

The trajectory file itself is VTKHDF (one point per cell, fields as point data), which
ParaView opens as points.  This export is shaped for drawing cells: each cell is a VTK
line cell from ``r - (l/2) n`` to ``r + (l/2) n`` (its centre line), and every
per-cell field is cell data.  In ParaView: open the ``.vtkhdf`` file, apply *Tube*
(radius R, e.g. 0.8 µm; 16 sides, *Capping* on) and colour by ``vertical``, ``nz_abs``
or any field; the time slider steps through the frames (time in seconds).

Layout: VTKHDF 2.2 temporal PolyData (``/VTKHDF``, ``Type = "PolyData"``), one part per
frame; ``Lines`` holds the cells, ``Vertices``/``Polygons``/``Strips`` are empty.
Cell data: ``id``, ``parent``, ``centre`` (3), ``director`` (3), ``length``,
``growth_rate``, ``birth_time``, ``force_inplane_sum``, ``contact_force`` (3),
``contact_torque``, ``n_contacts``, ``nz_abs`` = |n_z| and ``vertical`` (0/1).
"""

from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np

from ...errors import ConfigError
from ...params import VERTICAL_NZ
from ..layout import FRAME_FIELDS
from ..trajectory import Trajectory
from ._source import FrameSelection, atomic_output, open_source, select_frames

__all__ = ["write_vtkhdf", "CELL_FIELDS"]

_TOPOLOGIES = ("Vertices", "Lines", "Polygons", "Strips")

#: Cell-data arrays of the export: name -> (components, dtype).
CELL_FIELDS: dict[str, tuple[int, np.dtype]] = {
    **{("centre" if name == "position" else name): ((shape[0] if shape else 1), dtype)
       for name, (shape, dtype) in FRAME_FIELDS.items()},
    "nz_abs": (1, np.dtype(np.float64)),
    "vertical": (1, np.dtype(np.int8)),
}


def _ascii(obj: h5py.HLObject, name: str, text: str) -> None:
    data = text.encode("ascii")
    obj.attrs.create(name, np.bytes_(data), dtype=h5py.string_dtype("ascii", len(data)))


def write_vtkhdf(source: Trajectory | str | os.PathLike, out: str | os.PathLike,
                 frames: FrameSelection = None, overwrite: bool = False) -> Path:
    """Write the selected frames as a temporal VTKHDF PolyData file of cell segments."""
    with open_source(source) as traj:
        index = select_frames(traj.n_frames, frames)
        counts = np.array([traj.n_cells[k] for k in index], dtype=np.int64)
        cells_before = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64) \
            if len(counts) else np.zeros(0, np.int64)
        total = int(counts.sum())
        nf = len(index)
        with atomic_output(out, overwrite, "VTKHDF file") as tmp:
            try:
                f = h5py.File(tmp, "w")
            except OSError as exc:
                raise ConfigError(f"cannot create VTKHDF file {out}: {exc}") from None
            with f:
                vtk = f.create_group("VTKHDF")
                vtk.attrs["Version"] = np.array([2, 2], dtype=np.int64)
                _ascii(vtk, "Type", "PolyData")
                vtk.create_dataset("NumberOfPoints", data=2 * counts)
                points = vtk.create_dataset("Points", shape=(2 * total, 3), dtype=np.float64)
                topo = {}
                for name in _TOPOLOGIES:
                    g = vtk.create_group(name)
                    n_cells = counts if name == "Lines" else np.zeros(nf, np.int64)
                    g.create_dataset("NumberOfCells", data=n_cells)
                    g.create_dataset("NumberOfConnectivityIds", data=2 * n_cells)
                    topo[name] = g
                lines = topo["Lines"]
                offsets = lines.create_dataset("Offsets", shape=(total + nf,), dtype=np.int64)
                conn = lines.create_dataset("Connectivity", shape=(2 * total,), dtype=np.int64)
                for name in ("Vertices", "Polygons", "Strips"):
                    topo[name].create_dataset("Offsets", data=np.zeros(nf, np.int64))
                    topo[name].create_dataset("Connectivity", shape=(0,), dtype=np.int64)
                vtk.create_group("PointData")
                vtk.create_group("FieldData")
                cell_data = vtk.create_group("CellData")
                arrays = {}
                for name, (comps, dtype) in CELL_FIELDS.items():
                    shape = (total,) if comps == 1 else (total, comps)
                    arrays[name] = cell_data.create_dataset(name, shape=shape, dtype=dtype)
                arrays["director"].attrs.create("Attribute", np.bytes_(b"Vectors"))
                for j, k in enumerate(index):
                    cells = traj.frame(k)
                    n, c0 = int(counts[j]), int(cells_before[j])
                    half = 0.5 * cells["length"][:, None] * cells["director"]
                    ends = np.empty((2 * n, 3))
                    ends[0::2] = cells["position"] - half
                    ends[1::2] = cells["position"] + half
                    points[2 * c0: 2 * (c0 + n)] = ends
                    offsets[c0 + j: c0 + j + n + 1] = 2 * np.arange(n + 1)
                    conn[2 * c0: 2 * (c0 + n)] = np.arange(2 * n)
                    for name, values in cells.items():
                        arrays["centre" if name == "position" else name][c0: c0 + n] = values
                    nz = np.abs(cells["director"][:, 2])
                    arrays["nz_abs"][c0: c0 + n] = nz
                    arrays["vertical"][c0: c0 + n] = (nz > VERTICAL_NZ).astype(np.int8)
                steps = vtk.create_group("Steps")
                steps.attrs["NSteps"] = np.int64(nf)
                steps.create_dataset("Values", data=np.array([traj.time(k) for k in index],
                                                             dtype=np.float64))
                steps.create_dataset("PartOffsets", data=np.arange(nf, dtype=np.int64))
                steps.create_dataset("NumberOfParts", data=np.ones(nf, dtype=np.int64))
                steps.create_dataset("PointOffsets", data=2 * cells_before)
                cell_offsets = np.zeros((nf, 4), dtype=np.int64)
                cell_offsets[:, 1] = cells_before
                conn_offsets = np.zeros((nf, 4), dtype=np.int64)
                conn_offsets[:, 1] = 2 * cells_before
                steps.create_dataset("CellOffsets", data=cell_offsets)
                steps.create_dataset("ConnectivityIdOffsets", data=conn_offsets)
                steps.create_group("PointDataOffsets")
                g = steps.create_group("CellDataOffsets")
                for name in CELL_FIELDS:
                    g.create_dataset(name, data=cells_before)
    return Path(out)
