"""Writing a trajectory file: :class:`TrajectoryWriter`.

The layout is in :mod:`verticalization.io.layout` and ``docs/trajectory.md``.

Crash safety.  Every append is followed by a flush, and the frame index
(``/VTKHDF/Steps``) and the event row counts are written, and flushed, only
after the data they describe: a run killed at any moment (SIGKILL, a cluster's
time limit) leaves a file whose index describes complete frames only; the
reader takes the index as the truth and ignores data beyond it.  A checkpoint
is written into a fresh group, flushed, and only then made current by one
attribute write; the previous one is deleted afterwards.  HDF5's metadata cache
is told not to evict, so the file's structure changes on disk only at these
flushes.  Data are stored uncompressed on purpose: a compressed chunk moves in
the file when rewritten, which would break this guarantee.  The guarantee is
about the process dying, not the machine: nothing is fsync'ed.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import numbers
import os
from pathlib import Path
from typing import Any, Mapping

import h5py
import numpy as np

from .. import __version__
from ..errors import ConfigError, TrajectoryError, did_you_mean
from ..params import ModelParams
from ._hdf5 import (
    PKG,
    append,
    ascii_attr,
    encode_attr,
    extendable,
    h5open,
    json_default,
    no_metadata_eviction,
    seed_attr,
    truncate,
)
from .layout import (
    EVENT_COLUMNS,
    EVENT_KINDS,
    FRAME_FIELDS,
    POLY_TOPOLOGIES,
    SCHEMA,
    SCHEMA_VERSION,
    VTKHDF_VERSION,
)
from .trajectory import Trajectory

__all__ = ["TrajectoryWriter"]

_CHUNK_CELLS = 4096
_CHUNK_STEPS = 256
_CHUNK_EVENTS = 1024


def _validate_rows(rows: Mapping[str, Any], spec: dict[str, tuple[tuple[int, ...], np.dtype]],
                   what: str) -> tuple[dict[str, np.ndarray], int]:
    """Check ``rows`` against ``spec`` (names, shapes, dtypes) and cast them.

    Returns the cast arrays and the common number of rows.
    """
    if not isinstance(rows, Mapping):
        raise ConfigError(f"{what} must be a mapping of name -> array, got {type(rows).__name__}")
    unknown = [k for k in rows if k not in spec]
    if unknown:
        raise ConfigError(f"{what}: unknown field {unknown[0]!r}{did_you_mean(unknown[0], spec)} "
                          f"(valid: {', '.join(spec)})")
    missing = [k for k in spec if k not in rows]
    if missing:
        raise ConfigError(f"{what}: missing field(s) {', '.join(map(repr, missing))} "
                          f"(a row needs: {', '.join(spec)})")
    out: dict[str, np.ndarray] = {}
    n: int | None = None
    first = ""
    for name, (shape, dtype) in spec.items():
        arr = np.asarray(rows[name])
        if arr.ndim == 0 or arr.shape[1:] != shape:
            want = "(n" + "".join(f", {k}" for k in shape) + ")"
            raise ConfigError(f"{what}: field {name!r} must have shape {want}, got {arr.shape}")
        if n is None:
            n, first = arr.shape[0], name
        elif arr.shape[0] != n:
            raise ConfigError(f"{what}: field {name!r} has {arr.shape[0]} rows but {first!r} "
                              f"has {n}; all fields need the same number of rows")
        if arr.size and not np.can_cast(arr.dtype, dtype, "same_kind"):
            raise ConfigError(f"{what}: field {name!r} must be {dtype.name}, got {arr.dtype.name}")
        out[name] = np.ascontiguousarray(arr, dtype=dtype)
    assert n is not None
    return out, n


class TrajectoryWriter:
    """Write one run to a new trajectory file.

    Parameters
    ----------
    path : path of the file to create (``.h5``; name it ``.vtkhdf`` to let
        ParaView pick its reader by the extension).
    params : the run's :class:`~verticalization.params.ModelParams`.
    seed : the seed of the run's random generator.
    meta : free-form JSON-serializable information (command line, host, ...).
    overwrite : replace an existing file; by default an existing file is an error.

    Frames (:meth:`write_frame`), events (:meth:`append_events`) and the
    checkpoint (:meth:`write_checkpoint`) may be written in any order; each
    call is flushed before it returns.  Use as a context manager or call
    :meth:`close`.
    """

    def __init__(self, path: str | os.PathLike, params: ModelParams, seed: int,
                 meta: dict | None = None, overwrite: bool = False) -> None:
        if not isinstance(params, ModelParams):
            raise ConfigError(f"params must be a ModelParams, got {type(params).__name__}")
        if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
            raise ConfigError(f"seed must be an integer, got {seed!r}")
        self.path = Path(path)
        try:
            meta_json = json.dumps({} if meta is None else dict(meta), sort_keys=True,
                                   default=json_default)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"meta must be JSON-serializable: {exc}") from None
        if self.path.is_dir():
            raise TrajectoryError(f"cannot write trajectory {self.path}: it is a directory")
        if self.path.exists() and not overwrite:
            raise TrajectoryError(f"trajectory file {self.path} already exists: choose another "
                                  f"path or pass overwrite=True to replace it")
        if not self.path.parent.is_dir():
            raise TrajectoryError(f"cannot write trajectory {self.path}: directory "
                                  f"{self.path.parent} does not exist")
        try:
            f = h5open(self.path, "w" if overwrite else "w-")
        except OSError as exc:
            raise TrajectoryError(f"cannot create trajectory {self.path}: "
                                  f"{str(exc).splitlines()[0]}") from None
        self._f = f
        try:
            no_metadata_eviction(f)
            self._create_layout(params, int(seed), meta_json)
        except BaseException:
            f.close()
            raise
        self._n_frames = 0
        self._n_points = 0
        self._last_time = -math.inf
        self._n_rows = dict.fromkeys(EVENT_KINDS, 0)
        self._ckpt_counter = 0
        f.flush()

    # --- creation and reopening ---------------------------------------------------------
    def _create_layout(self, params: ModelParams, seed: int, meta_json: str) -> None:
        f = self._f
        f.attrs["schema"] = SCHEMA
        f.attrs["schema_version"] = np.int64(SCHEMA_VERSION)

        vtk = f.create_group("VTKHDF")
        vtk.attrs["Version"] = np.array(VTKHDF_VERSION, dtype=np.int64)
        ascii_attr(vtk, "Type", "PolyData")
        extendable(vtk, "NumberOfPoints", (), np.int64, _CHUNK_STEPS)
        extendable(vtk, "Points", (3,), np.float64, _CHUNK_CELLS)
        for topo in POLY_TOPOLOGIES:
            g = vtk.create_group(topo)
            extendable(g, "NumberOfCells", (), np.int64, _CHUNK_STEPS)
            extendable(g, "NumberOfConnectivityIds", (), np.int64, _CHUNK_STEPS)
            extendable(g, "Offsets", (), np.int64, _CHUNK_CELLS)
            extendable(g, "Connectivity", (), np.int64, _CHUNK_CELLS)
        point_data = vtk.create_group("PointData")
        for name, (shape, dtype) in FRAME_FIELDS.items():
            if name != "position":  # stored as /VTKHDF/Points
                extendable(point_data, name, shape, dtype, _CHUNK_CELLS)
        # The active vectors (VTKHDF 2.6 "Attribute"; older readers ignore it): glyphs
        # in ParaView then follow the cell directors by default.
        ascii_attr(point_data["director"], "Attribute", "Vectors")
        vtk.create_group("CellData")
        vtk.create_group("FieldData")
        steps = vtk.create_group("Steps")
        steps.attrs["NSteps"] = np.int64(0)
        extendable(steps, "Values", (), np.float64, _CHUNK_STEPS)
        for name in ("PartOffsets", "NumberOfParts", "PointOffsets"):
            extendable(steps, name, (), np.int64, _CHUNK_STEPS)
        for name in ("CellOffsets", "ConnectivityIdOffsets"):
            extendable(steps, name, (len(POLY_TOPOLOGIES),), np.int64, _CHUNK_STEPS)
        offsets = steps.create_group("PointDataOffsets")
        for name in point_data:
            extendable(offsets, name, (), np.int64, _CHUNK_STEPS)

        pkg = f.create_group(PKG)
        pkg.attrs["package_version"] = __version__
        pkg.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        pkg.attrs["params"] = params.to_json()
        derived = params.derived()
        pkg.attrs["derived"] = json.dumps(derived, sort_keys=True)
        pkg.attrs["seed"] = seed_attr(seed)
        pkg.attrs["meta"] = meta_json
        # The same values once more, one attribute each, for h5dump / MATLAB readers.
        g = pkg.create_group("parameters")
        for key, value in params.to_dict().items():
            if value is not None:
                g.attrs[key] = value
        g = pkg.create_group("derived")
        for key, value in derived.items():
            g.attrs[key] = value
        events = pkg.create_group("events")
        for kind, columns in EVENT_COLUMNS.items():
            g = events.create_group(kind)
            g.attrs["n_rows"] = np.int64(0)
            for name, (shape, dtype) in columns.items():
                extendable(g, name, shape, dtype, _CHUNK_EVENTS)
        ckpt = pkg.create_group("checkpoint")
        ckpt.attrs["current"] = np.int64(-1)

    @classmethod
    def resume(cls, path: str | os.PathLike, *, rewind: bool = True) -> "TrajectoryWriter":
        """Reopen an existing trajectory to continue writing it.

        With ``rewind`` (the default) the file is first cut back to the state it
        had when its checkpoint was written: frames and event rows written after
        the checkpoint are dropped, so that a run resumed from that checkpoint
        writes them again and the file reads as if the run had never stopped.
        A file without a checkpoint raises :class:`TrajectoryError`.  Without
        ``rewind`` only what a crash left incomplete is dropped.
        """
        with Trajectory(path) as traj:
            keep_frames = traj.n_frames
            keep_rows = {kind: traj._event_rows(kind) for kind in EVENT_KINDS}
            ckpt = traj._checkpoint_slot()
            if rewind:
                if ckpt is None:
                    raise TrajectoryError(f"cannot resume {traj.path}: it holds no checkpoint")
                slot = traj._f[f"{PKG}/checkpoint/slot_{ckpt}"]
                keep_frames = min(keep_frames, int(slot.attrs["n_frames"]))
                for kind in EVENT_KINDS:
                    keep_rows[kind] = min(keep_rows[kind],
                                          int(slot.attrs.get(f"n_rows_{kind}", 0)))
            counts = traj.n_cells[:keep_frames]
            last_time = float(traj.times[keep_frames - 1]) if keep_frames else -math.inf
        self = cls.__new__(cls)
        self.path = Path(path)
        try:
            self._f = h5open(self.path, "r+")
        except OSError as exc:
            raise TrajectoryError(f"cannot reopen trajectory {self.path} for writing: "
                                  f"{str(exc).splitlines()[0]}") from None
        no_metadata_eviction(self._f)
        # Tables added to the format after the file was written (the recorder's traces and
        # contacts): created empty, as a new file has them.
        events = self._f[f"{PKG}/events"]
        for kind, columns in EVENT_COLUMNS.items():
            if kind not in events:
                g = events.create_group(kind)
                g.attrs["n_rows"] = np.int64(0)
                for name, (shape, dtype) in columns.items():
                    extendable(g, name, shape, dtype, _CHUNK_EVENTS)
        n_points = int(counts.sum())
        vtk = self._f["VTKHDF"]
        # The index first, so that a crash during the trim leaves a consistent file.
        steps = vtk["Steps"]
        steps.attrs["NSteps"] = np.int64(keep_frames)
        for name in ("Values", "PartOffsets", "NumberOfParts", "PointOffsets", "CellOffsets",
                     "ConnectivityIdOffsets"):
            truncate(steps[name], keep_frames)
        for ds in steps["PointDataOffsets"].values():
            truncate(ds, keep_frames)
        for kind in EVENT_KINDS:
            self._f[f"{PKG}/events/{kind}"].attrs["n_rows"] = np.int64(keep_rows[kind])
        self._f.flush()
        truncate(vtk["NumberOfPoints"], keep_frames)
        truncate(vtk["Points"], n_points)
        for ds in vtk["PointData"].values():
            truncate(ds, n_points)
        for topo in POLY_TOPOLOGIES:
            g = vtk[topo]
            n_cells = n_points if topo == "Vertices" else 0
            truncate(g["NumberOfCells"], keep_frames)
            truncate(g["NumberOfConnectivityIds"], keep_frames)
            truncate(g["Offsets"], n_cells + keep_frames)
            truncate(g["Connectivity"], n_cells)
        for kind in EVENT_KINDS:
            for ds in self._f[f"{PKG}/events/{kind}"].values():
                truncate(ds, keep_rows[kind])
        self._f.flush()
        self._n_frames = keep_frames
        self._n_points = n_points
        self._last_time = last_time
        self._n_rows = keep_rows
        self._ckpt_counter = 0 if ckpt is None else ckpt + 1
        return self

    # --- writing ------------------------------------------------------------------------
    def _require_open(self) -> h5py.File:
        if not self._f.id.valid:
            raise TrajectoryError(f"trajectory writer for {self.path} is closed")
        return self._f

    @property
    def n_frames(self) -> int:
        """Number of frames written so far."""
        return self._n_frames

    def write_frame(self, time: float, cells: Mapping[str, np.ndarray]) -> None:
        """Append one frame.

        ``time`` [s] must be later than the previous frame's.  ``cells`` holds
        every per-cell field of ``docs/architecture.md`` (``id``, ``parent``,
        ``position``, ``director``, ``length``, ``growth_rate``, ``birth_time``,
        ``force_inplane_sum``, ``contact_force``, ``contact_torque``,
        ``n_contacts``), each with N rows (N = 0 allowed).
        """
        f = self._require_open()
        time = float(time)
        if not math.isfinite(time):
            raise ConfigError(f"frame time must be finite, got {time!r} s")
        if time <= self._last_time:
            raise ConfigError(f"frame time {time!r} s is not after the previous frame's "
                              f"{self._last_time!r} s")
        data, n = _validate_rows(cells, FRAME_FIELDS, "frame")
        vtk = f["VTKHDF"]
        k, p0 = self._n_frames, self._n_points
        # Phase 1: the data, then a flush.
        append(vtk["Points"], data["position"])
        point_data = vtk["PointData"]
        for name, arr in data.items():
            if name != "position":
                append(point_data[name], arr)
        append(vtk["NumberOfPoints"], np.array([n], np.int64))
        local = np.arange(n + 1, dtype=np.int64)
        for topo in POLY_TOPOLOGIES:
            g = vtk[topo]
            m = n if topo == "Vertices" else 0
            append(g["NumberOfCells"], np.array([m], np.int64))
            append(g["NumberOfConnectivityIds"], np.array([m], np.int64))
            append(g["Offsets"], local[: m + 1])
            append(g["Connectivity"], local[:m])
        f.flush()
        # Phase 2: the index that makes the frame visible, then a flush.
        steps = vtk["Steps"]
        append(steps["Values"], np.array([time]))
        append(steps["PartOffsets"], np.array([k], np.int64))
        append(steps["NumberOfParts"], np.array([1], np.int64))
        append(steps["PointOffsets"], np.array([p0], np.int64))
        # Cells and connectivity ids before this step, per topology (one vertex per cell).
        append(steps["CellOffsets"], np.array([[p0, 0, 0, 0]], np.int64))
        append(steps["ConnectivityIdOffsets"], np.array([[p0, 0, 0, 0]], np.int64))
        for ds in steps["PointDataOffsets"].values():
            append(ds, np.array([p0], np.int64))
        steps.attrs["NSteps"] = np.int64(k + 1)
        f.flush()
        self._n_frames = k + 1
        self._n_points = p0 + n
        self._last_time = time

    def append_events(self, kind: str, rows: Mapping[str, np.ndarray]) -> None:
        """Append rows to the event table ``kind``.

        ``kind`` is ``'divisions'``, ``'removals'``, ``'reorientations'``, or one of the
        recorder's tables ``'traces'`` and ``'contacts'``;
        ``rows`` holds every column of that table (``docs/architecture.md``)
        with the same number of rows (zero allowed).
        """
        f = self._require_open()
        if kind not in EVENT_COLUMNS:
            raise ConfigError(f"unknown event table {kind!r}{did_you_mean(kind, EVENT_KINDS)} "
                              f"(valid: {', '.join(EVENT_KINDS)})")
        data, n = _validate_rows(rows, EVENT_COLUMNS[kind], f"{kind} events")
        if n == 0:
            return
        g = f[f"{PKG}/events/{kind}"]
        start = self._n_rows[kind]
        for name, arr in data.items():
            ds = g[name]
            truncate(ds, start)  # drop rows a failed earlier append may have left
            append(ds, arr)
        f.flush()
        g.attrs["n_rows"] = np.int64(start + n)
        f.flush()
        self._n_rows[kind] = start + n

    def write_checkpoint(self, time: float, arrays: Mapping[str, np.ndarray],
                         attrs: Mapping[str, int | float | str | bytes]) -> None:
        """Replace the checkpoint with ``(time, arrays, attrs)``.

        ``arrays`` are numeric or boolean arrays of any shape (an RNG state as a
        uint64/uint8 blob included), stored bit for bit; ``attrs`` are ints
        (any size), floats, strings or bytes.  The new checkpoint is complete
        on disk before it replaces the old one, so a crash at any point leaves
        one of the two intact.
        """
        f = self._require_open()
        time = float(time)
        checked: dict[str, np.ndarray] = {}
        for name, value in arrays.items():
            _check_name(name, "checkpoint array")
            arr = np.asarray(value)
            if arr.dtype.kind not in "biufc":
                raise ConfigError(f"checkpoint array {name!r} must be numeric or boolean, "
                                  f"got dtype {arr.dtype}")
            checked[name] = arr
        encoded: dict[str, tuple[Any, str]] = {}
        for name, value in attrs.items():
            _check_name(name, "checkpoint attribute")
            if name == "__types__":
                raise ConfigError("checkpoint attribute name '__types__' is reserved")
            encoded[name] = encode_attr(name, value)

        ckpt = f[f"{PKG}/checkpoint"]
        k = self._ckpt_counter
        name = f"slot_{k}"
        if name in ckpt:  # left over from a crash during an earlier attempt
            del ckpt[name]
        slot = ckpt.create_group(name)
        group = slot.create_group("arrays")
        for key, arr in checked.items():
            group.create_dataset(key, data=arr)
        group = slot.create_group("attrs")
        for key, (value, _) in encoded.items():
            group.attrs[key] = value
        group.attrs["__types__"] = json.dumps({key: kind for key, (_, kind) in encoded.items()})
        slot.attrs["time"] = np.float64(time)
        slot.attrs["n_frames"] = np.int64(self._n_frames)
        for kind in EVENT_KINDS:
            slot.attrs[f"n_rows_{kind}"] = np.int64(self._n_rows[kind])
        slot.attrs["complete"] = np.int64(1)
        f.flush()
        ckpt.attrs["current"] = np.int64(k)
        f.flush()
        for old in [key for key in ckpt if key != name]:
            del ckpt[old]
        f.flush()
        self._ckpt_counter = k + 1

    def flush(self) -> None:
        self._require_open().flush()

    def close(self) -> None:
        """Flush and close the file (idempotent)."""
        if self._f.id.valid:
            self._f.flush()
            self._f.close()

    def __enter__(self) -> "TrajectoryWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "open" if self._f.id.valid else "closed"
        return f"TrajectoryWriter({str(self.path)!r}, {self._n_frames} frames, {state})"


def _check_name(name: Any, what: str) -> None:
    if not isinstance(name, str) or not name or "/" in name or name == ".":
        raise ConfigError(f"{what} name {name!r} must be a non-empty string without '/'")
