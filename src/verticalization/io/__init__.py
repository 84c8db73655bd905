"""Trajectory I/O: one self-describing HDF5 file per run.

:class:`TrajectoryWriter` writes a run (frames, event tables, parameters,
checkpoint); :class:`Trajectory` (or :func:`open`) reads one.  The layout,
readable by h5py, MATLAB and ParaView (VTKHDF), is described in
``docs/trajectory.md``.
"""

from __future__ import annotations

from .layout import EVENT_COLUMNS, EVENT_KINDS, FRAME_FIELDS, SCHEMA, SCHEMA_VERSION
from .trajectory import Trajectory, open_trajectory
from .writer import TrajectoryWriter

#: ``verticalization.io.open(path)``: open a trajectory for reading.
open = open_trajectory  # noqa: A001 - the module-level name is the public API

__all__ = [
    "EVENT_COLUMNS",
    "EVENT_KINDS",
    "FRAME_FIELDS",
    "SCHEMA",
    "SCHEMA_VERSION",
    "Trajectory",
    "TrajectoryWriter",
    "open",
    "open_trajectory",
]
