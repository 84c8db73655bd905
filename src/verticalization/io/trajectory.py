"""The trajectory file: one self-describing HDF5 file per run.

A run is written by :class:`TrajectoryWriter` and read by :class:`Trajectory`
(or :func:`open_trajectory`, exported as ``verticalization.io.open``).  The
layout is documented in ``docs/trajectory.md``; in short::

    /                       attrs: schema, schema_version
    /VTKHDF                 VTK's temporal PolyData (Version 2.2): ParaView opens it
        Points              (sum N, 3)  cell centres, all frames concatenated
        PointData/<field>   (sum N, ...) the per-cell fields of docs/architecture.md
        NumberOfPoints      (n_frames,)  cells per frame
        Vertices/...        one vertex per cell; Lines, Polygons, Strips empty
        Steps/              the frame index: Values (time [s]), PointOffsets, ...
    /verticalization        attrs: package version, creation time, parameters (JSON),
                            derived values (JSON), seed, meta (JSON)
        parameters, derived attrs only: the same values, one attribute each
        events/<kind>/<col> divisions, removals, reorientations (attr n_rows)
        checkpoint/slot_<k> the latest checkpoint (attr ``current`` names k)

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
import difflib
import json
import math
import numbers
import os
from pathlib import Path
from typing import Any, Iterator, Mapping

import h5py
import numpy as np

from .. import __version__
from ..errors import ConfigError, TrajectoryError
from ..params import ModelParams
from .layout import (
    EVENT_COLUMNS,
    EVENT_KINDS,
    FRAME_FIELDS,
    POLY_TOPOLOGIES,
    SCHEMA,
    SCHEMA_VERSION,
    VTKHDF_VERSION,
)

__all__ = ["TrajectoryWriter", "Trajectory", "open_trajectory"]

_PKG = "verticalization"  # the package's own group beside /VTKHDF
_CHUNK_CELLS = 4096
_CHUNK_STEPS = 256
_CHUNK_EVENTS = 1024
_INT64 = (-(2**63), 2**63 - 1)


# --- small helpers ------------------------------------------------------------------
def _ascii_attr(obj: h5py.HLObject, name: str, text: str) -> None:
    # VTK reads Type and similar attributes as fixed-length ASCII strings.
    data = text.encode("ascii")
    obj.attrs.create(name, np.bytes_(data), dtype=h5py.string_dtype("ascii", len(data)))


def _str_attr(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.bytes_):
        return bytes(value).decode("utf-8")
    return str(value)


def _extendable(group: h5py.Group, name: str, shape: tuple[int, ...], dtype: np.dtype,
                chunk: int) -> h5py.Dataset:
    return group.create_dataset(name, shape=(0, *shape), maxshape=(None, *shape),
                                dtype=dtype, chunks=(chunk, *shape))


def _append(ds: h5py.Dataset, data: np.ndarray) -> None:
    k = data.shape[0]
    if k == 0:
        return
    n0 = ds.shape[0]
    ds.resize((n0 + k, *ds.shape[1:]))
    ds[n0:] = data


def _truncate(ds: h5py.Dataset, n: int) -> None:
    if ds.shape[0] != n:
        ds.resize((n, *ds.shape[1:]))


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serializable")


def _h5open(path: Path, mode: str) -> h5py.File:
    """Open without HDF5's file lock, so that a running simulation's file can be read.

    Within one process HDF5 refuses to open a file twice with different locking
    settings; if the file is already open with the lock, open it that way too.
    """
    try:
        return h5py.File(path, mode, locking=False)
    except OSError as exc:
        if "locking flag" not in str(exc):
            raise
    return h5py.File(path, mode)


def _no_metadata_eviction(f: h5py.File) -> None:
    """Keep dirty HDF5 metadata in memory until the next flush.

    Without this the metadata cache may write parts of the file's structure at
    any moment, and a kill between two flushes could leave it inconsistent.
    """
    config = f.id.get_mdc_config()
    config.evictions_enabled = False
    config.incr_mode = 0  # H5C_incr__off
    config.flash_incr_mode = 0  # H5C_flash_incr__off
    config.decr_mode = 0  # H5C_decr__off
    f.id.set_mdc_config(config)


def _validate_rows(rows: Mapping[str, Any], spec: dict[str, tuple[tuple[int, ...], np.dtype]],
                   what: str) -> tuple[dict[str, np.ndarray], int]:
    """Check ``rows`` against ``spec`` (names, shapes, dtypes) and cast them.

    Returns the cast arrays and the common number of rows.
    """
    if not isinstance(rows, Mapping):
        raise ConfigError(f"{what} must be a mapping of name -> array, got {type(rows).__name__}")
    unknown = [k for k in rows if k not in spec]
    if unknown:
        near = difflib.get_close_matches(str(unknown[0]), list(spec), n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise ConfigError(f"{what}: unknown field {unknown[0]!r}{hint} "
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
            raise ConfigError(f"{what}: field {name!r} must have shape (n, {', '.join(map(str, shape))})"
                              .replace(", )", ")") + f", got {arr.shape}")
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


def _encode_attr(name: str, value: Any) -> tuple[Any, str]:
    if isinstance(value, (bool, np.bool_)):
        return np.bool_(value), "bool"
    if isinstance(value, numbers.Integral):
        value = int(value)
        if _INT64[0] <= value <= _INT64[1]:
            return np.int64(value), "int"
        return str(value), "bigint"
    if isinstance(value, numbers.Real):
        return np.float64(value), "float"
    if isinstance(value, str):
        return value, "str"
    if isinstance(value, (bytes, bytearray, memoryview)):
        data = bytes(value)
        return (np.frombuffer(data, np.uint8) if data else h5py.Empty("u1")), "bytes"
    raise ConfigError(f"checkpoint attribute {name!r} must be int, float, str or bytes, "
                      f"got {type(value).__name__}")


def _decode_attr(value: Any, kind: str) -> Any:
    if kind == "bool":
        return bool(value)
    if kind == "int":
        return int(value)
    if kind == "bigint":
        return int(_str_attr(value))
    if kind == "float":
        return float(value)
    if kind == "str":
        return _str_attr(value)
    if kind == "bytes":
        return b"" if isinstance(value, h5py.Empty) else np.asarray(value, np.uint8).tobytes()
    raise TrajectoryError(f"checkpoint attribute of unknown kind {kind!r}")


def _seed_attr(seed: int) -> Any:
    return np.int64(seed) if _INT64[0] <= seed <= _INT64[1] else str(seed)


# --- writer --------------------------------------------------------------------------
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
                                   default=_json_default)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"meta must be JSON-serializable: {exc}") from None
        if self.path.is_dir():
            raise TrajectoryError(f"cannot write trajectory {self.path}: it is a directory")
        if self.path.exists() and not overwrite:
            raise TrajectoryError(f"trajectory file {self.path} already exists: choose another "
                                  f"path or pass overwrite=True (--overwrite) to replace it")
        if not self.path.parent.is_dir():
            raise TrajectoryError(f"cannot write trajectory {self.path}: directory "
                                  f"{self.path.parent} does not exist")
        try:
            f = _h5open(self.path, "w" if overwrite else "w-")
        except OSError as exc:
            raise TrajectoryError(f"cannot create trajectory {self.path}: "
                                  f"{str(exc).splitlines()[0]}") from None
        self._f = f
        try:
            _no_metadata_eviction(f)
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
        _ascii_attr(vtk, "Type", "PolyData")
        _extendable(vtk, "NumberOfPoints", (), np.int64, _CHUNK_STEPS)
        _extendable(vtk, "Points", (3,), np.float64, _CHUNK_CELLS)
        for topo in POLY_TOPOLOGIES:
            g = vtk.create_group(topo)
            _extendable(g, "NumberOfCells", (), np.int64, _CHUNK_STEPS)
            _extendable(g, "NumberOfConnectivityIds", (), np.int64, _CHUNK_STEPS)
            _extendable(g, "Offsets", (), np.int64, _CHUNK_CELLS)
            _extendable(g, "Connectivity", (), np.int64, _CHUNK_CELLS)
        point_data = vtk.create_group("PointData")
        for name, (shape, dtype) in FRAME_FIELDS.items():
            if name != "position":  # stored as /VTKHDF/Points
                _extendable(point_data, name, shape, dtype, _CHUNK_CELLS)
        # The active vectors (VTKHDF 2.6 "Attribute"; older readers ignore it): glyphs
        # in ParaView then follow the cell directors by default.
        _ascii_attr(point_data["director"], "Attribute", "Vectors")
        vtk.create_group("CellData")
        vtk.create_group("FieldData")
        steps = vtk.create_group("Steps")
        steps.attrs["NSteps"] = np.int64(0)
        _extendable(steps, "Values", (), np.float64, _CHUNK_STEPS)
        for name in ("PartOffsets", "NumberOfParts", "PointOffsets"):
            _extendable(steps, name, (), np.int64, _CHUNK_STEPS)
        for name in ("CellOffsets", "ConnectivityIdOffsets"):
            _extendable(steps, name, (len(POLY_TOPOLOGIES),), np.int64, _CHUNK_STEPS)
        offsets = steps.create_group("PointDataOffsets")
        for name in point_data:
            _extendable(offsets, name, (), np.int64, _CHUNK_STEPS)

        pkg = f.create_group(_PKG)
        pkg.attrs["package_version"] = __version__
        pkg.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        pkg.attrs["params"] = params.to_json()
        derived = params.derived()
        pkg.attrs["derived"] = json.dumps(derived, sort_keys=True)
        pkg.attrs["seed"] = _seed_attr(seed)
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
                _extendable(g, name, shape, dtype, _CHUNK_EVENTS)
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
                slot = traj._f[f"{_PKG}/checkpoint/slot_{ckpt}"]
                keep_frames = min(keep_frames, int(slot.attrs["n_frames"]))
                for kind in EVENT_KINDS:
                    keep_rows[kind] = min(keep_rows[kind], int(slot.attrs[f"n_rows_{kind}"]))
            counts = traj.n_cells[:keep_frames]
            last_time = float(traj.times[keep_frames - 1]) if keep_frames else -math.inf
        self = cls.__new__(cls)
        self.path = Path(path)
        try:
            self._f = _h5open(self.path, "r+")
        except OSError as exc:
            raise TrajectoryError(f"cannot reopen trajectory {self.path} for writing: "
                                  f"{str(exc).splitlines()[0]}") from None
        _no_metadata_eviction(self._f)
        n_points = int(counts.sum())
        vtk = self._f["VTKHDF"]
        # The index first, so that a crash during the trim leaves a consistent file.
        steps = vtk["Steps"]
        steps.attrs["NSteps"] = np.int64(keep_frames)
        for name in ("Values", "PartOffsets", "NumberOfParts", "PointOffsets", "CellOffsets",
                     "ConnectivityIdOffsets"):
            _truncate(steps[name], keep_frames)
        for ds in steps["PointDataOffsets"].values():
            _truncate(ds, keep_frames)
        for kind in EVENT_KINDS:
            self._f[f"{_PKG}/events/{kind}"].attrs["n_rows"] = np.int64(keep_rows[kind])
        self._f.flush()
        _truncate(vtk["NumberOfPoints"], keep_frames)
        _truncate(vtk["Points"], n_points)
        for ds in vtk["PointData"].values():
            _truncate(ds, n_points)
        for topo in POLY_TOPOLOGIES:
            g = vtk[topo]
            n_cells = n_points if topo == "Vertices" else 0
            _truncate(g["NumberOfCells"], keep_frames)
            _truncate(g["NumberOfConnectivityIds"], keep_frames)
            _truncate(g["Offsets"], n_cells + keep_frames)
            _truncate(g["Connectivity"], n_cells)
        for kind in EVENT_KINDS:
            for ds in self._f[f"{_PKG}/events/{kind}"].values():
                _truncate(ds, keep_rows[kind])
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
        _append(vtk["Points"], data["position"])
        point_data = vtk["PointData"]
        for name, arr in data.items():
            if name != "position":
                _append(point_data[name], arr)
        _append(vtk["NumberOfPoints"], np.array([n], np.int64))
        local = np.arange(n + 1, dtype=np.int64)
        for topo in POLY_TOPOLOGIES:
            g = vtk[topo]
            m = n if topo == "Vertices" else 0
            _append(g["NumberOfCells"], np.array([m], np.int64))
            _append(g["NumberOfConnectivityIds"], np.array([m], np.int64))
            _append(g["Offsets"], local[: m + 1])
            _append(g["Connectivity"], local[:m])
        f.flush()
        # Phase 2: the index that makes the frame visible, then a flush.
        steps = vtk["Steps"]
        _append(steps["Values"], np.array([time]))
        _append(steps["PartOffsets"], np.array([k], np.int64))
        _append(steps["NumberOfParts"], np.array([1], np.int64))
        _append(steps["PointOffsets"], np.array([p0], np.int64))
        # Cells and connectivity ids before this step, per topology (one vertex per cell).
        _append(steps["CellOffsets"], np.array([[p0, 0, 0, 0]], np.int64))
        _append(steps["ConnectivityIdOffsets"], np.array([[p0, 0, 0, 0]], np.int64))
        for ds in steps["PointDataOffsets"].values():
            _append(ds, np.array([p0], np.int64))
        steps.attrs["NSteps"] = np.int64(k + 1)
        f.flush()
        self._n_frames = k + 1
        self._n_points = p0 + n
        self._last_time = time

    def append_events(self, kind: str, rows: Mapping[str, np.ndarray]) -> None:
        """Append rows to the event table ``kind``.

        ``kind`` is ``'divisions'``, ``'removals'`` or ``'reorientations'``;
        ``rows`` holds every column of that table (``docs/architecture.md``)
        with the same number of rows (zero allowed).
        """
        f = self._require_open()
        if kind not in EVENT_COLUMNS:
            near = difflib.get_close_matches(str(kind), EVENT_KINDS, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise ConfigError(f"unknown event table {kind!r}{hint} (valid: {', '.join(EVENT_KINDS)})")
        data, n = _validate_rows(rows, EVENT_COLUMNS[kind], f"{kind} events")
        if n == 0:
            return
        g = f[f"{_PKG}/events/{kind}"]
        start = self._n_rows[kind]
        for name, arr in data.items():
            ds = g[name]
            _truncate(ds, start)  # drop rows a failed earlier append may have left
            _append(ds, arr)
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
            encoded[name] = _encode_attr(name, value)

        ckpt = f[f"{_PKG}/checkpoint"]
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


# --- reader --------------------------------------------------------------------------
class Trajectory:
    """Read a trajectory file (read-only; the file stays open until :meth:`close`).

    Raises :class:`~verticalization.errors.TrajectoryError` for a missing or
    corrupt file, an HDF5 file that is not a trajectory, and a schema version
    newer than this package reads.  A file still being written, or left by a
    killed run, reads as its complete frames.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise TrajectoryError(f"trajectory file {self.path} does not exist")
        if self.path.is_dir():
            raise TrajectoryError(f"trajectory {self.path} is a directory, not a file")
        try:
            is_hdf5 = h5py.is_hdf5(self.path)
        except OSError:
            is_hdf5 = False
        if not is_hdf5:
            raise TrajectoryError(f"{self.path} is not an HDF5 file, so not a trajectory")
        try:
            self._f = _h5open(self.path, "r")
        except OSError as exc:
            raise TrajectoryError(f"cannot open trajectory {self.path}: "
                                  f"{str(exc).splitlines()[0]}") from None
        try:
            self._check_schema()
            self._load_index()
        except TrajectoryError:
            self._f.close()
            raise
        except (KeyError, ValueError, TypeError, OSError) as exc:
            self._f.close()
            raise TrajectoryError(f"trajectory {self.path} is corrupt: "
                                  f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                                  ) from None

    def _check_schema(self) -> None:
        attrs = self._f.attrs
        schema = _str_attr(attrs["schema"]) if "schema" in attrs else None
        if schema != SCHEMA:
            found = "no 'schema' attribute" if schema is None else f"schema {schema!r}"
            raise TrajectoryError(f"{self.path} is an HDF5 file but not a verticalization "
                                  f"trajectory ({found}, expected {SCHEMA!r})")
        try:
            version = int(attrs["schema_version"])
        except (KeyError, TypeError, ValueError):
            raise TrajectoryError(f"trajectory {self.path} has no valid 'schema_version' "
                                  f"attribute") from None
        if not 1 <= version <= SCHEMA_VERSION:
            raise TrajectoryError(f"trajectory {self.path} has schema version {version}; this "
                                  f"verticalization {__version__} reads versions 1 to "
                                  f"{SCHEMA_VERSION}: upgrade the package")
        self._schema_version = version

    def _load_index(self) -> None:
        vtk = self._f["VTKHDF"]
        steps = vtk["Steps"]
        n = min(int(steps.attrs["NSteps"]), steps["Values"].shape[0],
                steps["PartOffsets"].shape[0], steps["PointOffsets"].shape[0])
        times = np.asarray(steps["Values"][:n], dtype=np.float64)
        parts = np.asarray(steps["PartOffsets"][:n], dtype=np.int64)
        offsets = np.asarray(steps["PointOffsets"][:n], dtype=np.int64)
        counts_all = np.asarray(vtk["NumberOfPoints"][()], dtype=np.int64)
        # The index is the truth; keep the longest prefix of frames whose data is complete.
        limit = min([vtk["Points"].shape[0]] + [ds.shape[0] for ds in vtk["PointData"].values()])
        ok = (parts >= 0) & (parts < counts_all.shape[0])
        counts = np.zeros(n, dtype=np.int64)
        counts[ok] = counts_all[parts[ok]]
        ok &= (offsets >= 0) & (counts >= 0) & (offsets + counts <= limit)
        bad = np.flatnonzero(~ok)
        n = int(bad[0]) if bad.size else n
        self._times = times[:n]
        self._offsets = offsets[:n]
        self._counts = counts[:n].astype(np.int64)
        self._pkg = self._f[_PKG]

    # --- metadata -------------------------------------------------------------------------
    @property
    def schema_version(self) -> int:
        return self._schema_version

    @property
    def package_version(self) -> str:
        """Version of verticalization that wrote the file."""
        return _str_attr(self._pkg.attrs.get("package_version", "unknown"))

    @property
    def created(self) -> str:
        """Creation time, ISO 8601 (UTC)."""
        return _str_attr(self._pkg.attrs.get("created", ""))

    @property
    def params_dict(self) -> dict[str, Any]:
        """The parameter set as stored (a dict, not validated)."""
        return json.loads(_str_attr(self._pkg.attrs["params"]))

    @property
    def params(self) -> ModelParams:
        """The run's :class:`~verticalization.params.ModelParams`."""
        try:
            return ModelParams.from_dict(self.params_dict)
        except ConfigError as exc:
            raise TrajectoryError(f"parameters stored in {self.path} are not valid for this "
                                  f"version of verticalization: {exc}") from None

    @property
    def derived(self) -> dict[str, float]:
        """The derived parameter values stored with the run (``ModelParams.derived()``)."""
        return json.loads(_str_attr(self._pkg.attrs["derived"]))

    @property
    def seed(self) -> int:
        value = self._pkg.attrs["seed"]
        return int(_str_attr(value)) if isinstance(value, (str, bytes)) else int(value)

    @property
    def meta(self) -> dict[str, Any]:
        return json.loads(_str_attr(self._pkg.attrs["meta"]))

    # --- frames ---------------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return int(self._times.shape[0])

    def __len__(self) -> int:
        return self.n_frames

    @property
    def times(self) -> np.ndarray:
        """Frame times [s], shape (n_frames,)."""
        return self._times.copy()

    @property
    def n_cells(self) -> np.ndarray:
        """Number of cells in each frame, shape (n_frames,)."""
        return self._counts.copy()

    def frame(self, i: int, fields: list[str] | tuple[str, ...] | None = None
              ) -> dict[str, np.ndarray]:
        """The per-cell fields of frame ``i`` (negative ``i`` counts from the end).

        ``fields`` selects a subset of the names of ``docs/architecture.md``
        (default: all).
        """
        n = self.n_frames
        if isinstance(i, bool) or not isinstance(i, numbers.Integral):
            raise TypeError(f"frame index must be an integer, got {i!r}")
        j = int(i) + n if i < 0 else int(i)
        if not 0 <= j < n:
            raise IndexError(f"frame {i} out of range for a trajectory with {n} frames")
        names = list(FRAME_FIELDS) if fields is None else list(fields)
        for name in names:
            if name not in FRAME_FIELDS:
                near = difflib.get_close_matches(str(name), list(FRAME_FIELDS), n=1)
                hint = f"; did you mean {near[0]!r}?" if near else ""
                raise KeyError(f"unknown field {name!r}{hint}")
        lo = int(self._offsets[j])
        hi = lo + int(self._counts[j])
        vtk = self._f["VTKHDF"]
        out = {}
        for name in names:
            ds = vtk["Points"] if name == "position" else vtk["PointData"][name]
            out[name] = np.asarray(ds[lo:hi])
        return out

    def time(self, i: int) -> float:
        """Time of frame ``i`` [s]."""
        return float(self._times[i])

    def iter_frames(self, fields: list[str] | tuple[str, ...] | None = None
                    ) -> Iterator[tuple[float, dict[str, np.ndarray]]]:
        """Yield ``(time, cells)`` for every frame in order."""
        for i in range(self.n_frames):
            yield float(self._times[i]), self.frame(i, fields)

    # --- events ---------------------------------------------------------------------------
    def _event_rows(self, kind: str) -> int:
        g = self._pkg["events"][kind]
        return min([int(g.attrs["n_rows"])] + [ds.shape[0] for ds in g.values()])

    def events(self, kind: str) -> dict[str, np.ndarray]:
        """The event table ``kind`` as columns (empty arrays of the right shape if none)."""
        if kind not in EVENT_COLUMNS:
            near = difflib.get_close_matches(str(kind), EVENT_KINDS, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise KeyError(f"unknown event table {kind!r}{hint} (valid: {', '.join(EVENT_KINDS)})")
        n = self._event_rows(kind)
        g = self._pkg["events"][kind]
        return {name: np.asarray(g[name][:n]) for name in EVENT_COLUMNS[kind]}

    def n_events(self, kind: str) -> int:
        """Number of rows in the event table ``kind``."""
        if kind not in EVENT_COLUMNS:
            raise KeyError(f"unknown event table {kind!r} (valid: {', '.join(EVENT_KINDS)})")
        return self._event_rows(kind)

    # --- checkpoint -----------------------------------------------------------------------
    def _checkpoint_slot(self) -> int | None:
        ckpt = self._pkg["checkpoint"]
        k = int(ckpt.attrs.get("current", -1))
        if k >= 0 and f"slot_{k}" in ckpt and "complete" in ckpt[f"slot_{k}"].attrs:
            return k
        return None

    def checkpoint(self) -> tuple[float, dict[str, np.ndarray], dict[str, Any]] | None:
        """The latest checkpoint as ``(time, arrays, attrs)``, or None if there is none."""
        k = self._checkpoint_slot()
        if k is None:
            return None
        slot = self._pkg["checkpoint"][f"slot_{k}"]
        arrays = {name: np.asarray(ds[()]) for name, ds in slot["arrays"].items()}
        group = slot["attrs"]
        kinds = json.loads(_str_attr(group.attrs["__types__"]))
        attrs = {name: _decode_attr(group.attrs[name], kind) for name, kind in kinds.items()}
        return float(slot.attrs["time"]), arrays, attrs

    # --- lifetime -------------------------------------------------------------------------
    def close(self) -> None:
        if self._f.id.valid:
            self._f.close()

    def __enter__(self) -> "Trajectory":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Trajectory({str(self.path)!r}, {self.n_frames} frames)"


def open_trajectory(path: str | os.PathLike) -> Trajectory:
    """Open a trajectory file for reading (``verticalization.io.open``)."""
    return Trajectory(path)
