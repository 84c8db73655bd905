"""One row per cell per frame: the table behind the CSV and Parquet exports and the
pandas view.

Columns (units in :data:`COLUMN_UNITS`)::

    frame, time, id, parent, x, y, z, nx, ny, nz, length, growth_rate, birth_time,
    force_inplane_sum, contact_force_x, contact_force_y, contact_force_z,
    contact_torque, n_contacts, vertical

``x, y, z`` is the cell centre and ``nx, ny, nz`` the unit director (the cell's
axis; ``n`` and ``-n`` are the same cell); ``length`` is the cylinder length ``l``
without the two caps (tip to tip: ``l + 2R``); ``vertical`` is the classification
``|n_z| > 0.5`` (1) against horizontal (0).  The same names, less ``frame`` and
``vertical``, are what :func:`verticalization.io.formats.import_csv` reads by default, so
an exported CSV imports back unchanged.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np

from ...errors import ConfigError
from ..trajectory import Trajectory
from ._optional import require
from ._source import FrameSelection, atomic_output, open_source, select_frames, vertical

__all__ = ["COLUMNS", "COLUMN_UNITS", "cell_table", "to_dataframe", "write_csv",
           "write_parquet"]

#: Column name -> (unit, meaning).
COLUMN_UNITS: dict[str, tuple[str, str]] = {
    "frame": ("-", "frame index in the trajectory"),
    "time": ("s", "frame time"),
    "id": ("-", "stable cell id"),
    "parent": ("-", "id of the mother cell, -1 if none or unknown"),
    "x": ("um", "centre x"),
    "y": ("um", "centre y"),
    "z": ("um", "centre height above the surface z = 0"),
    "nx": ("-", "director x (unit vector along the cell axis)"),
    "ny": ("-", "director y"),
    "nz": ("-", "director z"),
    "length": ("um", "cylinder length l, caps excluded (tip to tip l + 2R)"),
    "growth_rate": ("1/s", "volume growth rate alpha"),
    "birth_time": ("s", "time of birth"),
    "force_inplane_sum": ("pN", "sum over contacts of the in-plane contact-force magnitude"),
    "contact_force_x": ("pN", "net cell-cell contact force x"),
    "contact_force_y": ("pN", "net cell-cell contact force y"),
    "contact_force_z": ("pN", "net cell-cell contact force z"),
    "contact_torque": ("pN um", "torque of the z contact forces about the centre"),
    "n_contacts": ("-", "number of cell-cell contacts (-1: unknown)"),
    "vertical": ("-", "1 if |nz| > 0.5 (vertical), 0 if horizontal"),
}
COLUMNS = tuple(COLUMN_UNITS)

_SPLIT = {"position": ("x", "y", "z"), "director": ("nx", "ny", "nz"),
          "contact_force": ("contact_force_x", "contact_force_y", "contact_force_z")}


def cell_table(source: Trajectory | str | os.PathLike, frames: FrameSelection = None
               ) -> dict[str, np.ndarray]:
    """The table as numpy columns (a dict in :data:`COLUMNS` order)."""
    with open_source(source) as traj:
        index = select_frames(traj.n_frames, frames)
        parts: dict[str, list[np.ndarray]] = {name: [] for name in COLUMNS}
        for k in index:
            cells = traj.frame(k)
            n = len(cells["id"])
            parts["frame"].append(np.full(n, k, dtype=np.int64))
            parts["time"].append(np.full(n, traj.time(k)))
            for name, values in cells.items():
                if name in _SPLIT:
                    for j, col in enumerate(_SPLIT[name]):
                        parts[col].append(values[:, j])
                else:
                    parts[name].append(values)
            parts["vertical"].append(vertical(cells["director"]).astype(np.int8))
    dtypes = {"frame": np.int64, "id": np.int64, "parent": np.int64, "n_contacts": np.int32,
              "vertical": np.int8}
    return {name: (np.concatenate(chunks) if chunks else
                   np.zeros(0, dtype=dtypes.get(name, np.float64)))
            for name, chunks in parts.items()}


def _describe(traj: Trajectory) -> dict[str, str]:
    return {"source": str(traj.path), "params": json.dumps(traj.params_dict),
            "seed": str(traj.seed), "units": json.dumps({k: v[0] for k, v in
                                                         COLUMN_UNITS.items()})}


def to_dataframe(source: Trajectory | str | os.PathLike, frames: FrameSelection = None):
    """A pandas DataFrame with one row per cell per frame (columns: :data:`COLUMNS`).

    ``df.attrs`` holds the units of the columns, the run's parameters (JSON), seed and
    cell radius.  Needs pandas (``pip install 'verticalization[data]'``)::

        df = to_dataframe("run.h5")
        df.groupby("time").vertical.mean()          # fraction of vertical cells
    """
    pd = require("pandas", "data", "the DataFrame view of a trajectory")
    with open_source(source) as traj:
        table = cell_table(traj, frames)
        df = pd.DataFrame(table)
        df.attrs.update(units={k: v[0] for k, v in COLUMN_UNITS.items()},
                        params=json.dumps(traj.params_dict), seed=traj.seed,
                        radius=float(traj.params_dict.get("radius", float("nan"))),
                        source=str(traj.path))
    df["vertical"] = df["vertical"].astype(bool)
    return df


def write_csv(source: Trajectory | str | os.PathLike, out: str | os.PathLike,
              frames: FrameSelection = None, overwrite: bool = False) -> Path:
    """Write the table as CSV (a header row, then one row per cell per frame).

    Floats are written as the shortest text that reads back as the same double (so
    the file holds the stored values exactly, and float columns always read as
    floats); ``vertical`` is 0/1; unknown values (imported data) are ``nan``.  Units
    are in the module docstring (and :data:`COLUMN_UNITS`): µm, s, pN.
    """
    with open_source(source) as traj:
        index = select_frames(traj.n_frames, frames)
        with atomic_output(out, overwrite, "CSV file") as tmp:
            with open(tmp, "w", newline="", encoding="utf-8") as fh:
                writer = csv.writer(fh)
                writer.writerow(COLUMNS)
                for k in index:
                    table = cell_table(traj, [k])
                    cols = []
                    for name in COLUMNS:
                        values = table[name]
                        if values.dtype.kind == "f":
                            cols.append([repr(v) for v in values.tolist()])
                        else:
                            cols.append([str(v) for v in values.tolist()])
                    writer.writerows(zip(*cols))
    return Path(out)


def write_parquet(source: Trajectory | str | os.PathLike, out: str | os.PathLike,
                  frames: FrameSelection = None, overwrite: bool = False) -> Path:
    """Write the table as Parquet (pyarrow): typed columns, units as field metadata, and
    the run's parameters and seed in the schema metadata.  Read it with pandas, polars,
    pyarrow, R's arrow or MATLAB's ``parquetread``."""
    pa = require("pyarrow", "export", "the Parquet export")
    pq = require("pyarrow.parquet", "export", "the Parquet export")
    with open_source(source) as traj:
        table = cell_table(traj, frames)
        fields = [pa.field(name, pa.from_numpy_dtype(table[name].dtype),
                           metadata={"unit": COLUMN_UNITS[name][0],
                                     "description": COLUMN_UNITS[name][1]})
                  for name in COLUMNS]
        fields[COLUMNS.index("vertical")] = pa.field(
            "vertical", pa.bool_(), metadata={"unit": "-", "description":
                                              COLUMN_UNITS["vertical"][1]})
        arrays = [pa.array(table[name].astype(bool) if name == "vertical" else table[name])
                  for name in COLUMNS]
        schema = pa.schema(fields, metadata={f"verticalization.{k}": v
                                             for k, v in _describe(traj).items()})
        with atomic_output(out, overwrite, "Parquet file") as tmp:
            try:
                pq.write_table(pa.Table.from_arrays(arrays, schema=schema), tmp)
            except OSError as exc:
                raise ConfigError(f"cannot write Parquet file {out}: {exc}") from None
    return Path(out)
