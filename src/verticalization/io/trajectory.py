"""Reading a trajectory file: :class:`Trajectory` and :func:`open_trajectory`.

A run is written by :class:`~verticalization.io.writer.TrajectoryWriter`.  The
layout, readable by h5py, MATLAB and ParaView (VTKHDF), is in
:mod:`verticalization.io.layout` and ``docs/trajectory.md``.  The reader takes
the frame index (``/VTKHDF/Steps``) and the event row counts as the truth, so a
file left by a killed run, or still being written, reads as its complete
frames.
"""

from __future__ import annotations

import json
import numbers
import os
from pathlib import Path
from typing import Any, Iterator

import h5py
import numpy as np

from .. import __version__
from ..errors import ConfigError, TrajectoryError, did_you_mean
from ..params import ModelParams
from ._hdf5 import PKG, decode_attr, h5open, str_attr
from .layout import EVENT_COLUMNS, EVENT_KINDS, FRAME_FIELDS, SCHEMA, SCHEMA_VERSION

__all__ = ["Trajectory", "open_trajectory"]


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
            self._f = h5open(self.path, "r")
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
        schema = str_attr(attrs["schema"]) if "schema" in attrs else None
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
        self._pkg = self._f[PKG]

    # --- metadata -------------------------------------------------------------------------
    @property
    def schema_version(self) -> int:
        return self._schema_version

    @property
    def package_version(self) -> str:
        """Version of verticalization that wrote the file."""
        return str_attr(self._pkg.attrs.get("package_version", "unknown"))

    @property
    def created(self) -> str:
        """Creation time, ISO 8601 (UTC)."""
        return str_attr(self._pkg.attrs.get("created", ""))

    @property
    def params_dict(self) -> dict[str, Any]:
        """The parameter set as stored (a dict, not validated)."""
        return json.loads(str_attr(self._pkg.attrs["params"]))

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
        return json.loads(str_attr(self._pkg.attrs["derived"]))

    @property
    def seed(self) -> int:
        value = self._pkg.attrs["seed"]
        return int(str_attr(value)) if isinstance(value, (str, bytes)) else int(value)

    @property
    def meta(self) -> dict[str, Any]:
        return json.loads(str_attr(self._pkg.attrs["meta"]))

    # --- frames ---------------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return int(self._times.shape[0])

    def __len__(self) -> int:
        """Number of frames: ``len(traj)``."""
        return self.n_frames

    def __getitem__(self, index: int | slice) -> dict[str, np.ndarray] | list[dict]:
        """``traj[i]``: frame ``i`` as :meth:`frame` gives it (negative ``i`` counts from
        the end); ``traj[a:b:c]``: a list of those frames."""
        if isinstance(index, slice):
            return [self.frame(i) for i in range(*index.indices(self.n_frames))]
        if isinstance(index, bool) or not isinstance(index, numbers.Integral):
            raise TypeError(f"trajectory indices must be integers or slices, got "
                            f"{type(index).__name__}")
        return self.frame(index)

    def __iter__(self) -> Iterator[dict[str, np.ndarray]]:
        """``for cells in traj``: every frame in order (see :meth:`iter_frames` for the
        times as well)."""
        for i in range(self.n_frames):
            yield self.frame(i)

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
                raise KeyError(f"unknown field {name!r}{did_you_mean(name, FRAME_FIELDS)}")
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
        if kind not in self._pkg["events"]:
            return 0  # a table this file's writer did not have (traces, contacts)
        g = self._pkg["events"][kind]
        return min([int(g.attrs["n_rows"])] + [ds.shape[0] for ds in g.values()])

    def events(self, kind: str) -> dict[str, np.ndarray]:
        """The event table ``kind`` as columns (empty arrays of the right shape if none)."""
        if kind not in EVENT_COLUMNS:
            raise KeyError(f"unknown event table {kind!r}{did_you_mean(kind, EVENT_KINDS)} "
                           f"(valid: {', '.join(EVENT_KINDS)})")
        n = self._event_rows(kind)
        if n == 0:
            return {name: np.zeros((0, *shape), dtype) for name, (shape, dtype)
                    in EVENT_COLUMNS[kind].items()}
        g = self._pkg["events"][kind]
        return {name: np.asarray(g[name][:n]) for name in EVENT_COLUMNS[kind]}

    def n_events(self, kind: str) -> int:
        """Number of rows in the event table ``kind``."""
        if kind not in EVENT_COLUMNS:
            raise KeyError(f"unknown event table {kind!r} (valid: {', '.join(EVENT_KINDS)})")
        return self._event_rows(kind)

    def event_records(self):
        """The recorder's per-event traces and contact records with their events, as a
        :class:`verticalization.analysis.probe.ProbeResult` (the tables of
        ``docs/analysis.md`` "Event traces and contact records")."""
        from ..analysis.probe import ProbeResult

        return ProbeResult.from_trajectory(self)

    # --- checkpoint -----------------------------------------------------------------------
    def _checkpoint_slot(self) -> int | None:
        ckpt = self._pkg["checkpoint"]
        k = int(ckpt.attrs.get("current", -1))
        if k >= 0 and f"slot_{k}" in ckpt and "complete" in ckpt[f"slot_{k}"].attrs:
            return k
        return None

    def to_dataframe(self, frames=None):
        """One row per cell per frame as a pandas DataFrame (needs pandas).

        ``frames``: an index, a list of indices or a slice (default all); see
        :func:`verticalization.io.formats.to_dataframe` for the columns and units.
        """
        from .formats import to_dataframe

        return to_dataframe(self, frames)

    def checkpoint(self) -> tuple[float, dict[str, np.ndarray], dict[str, Any]] | None:
        """The latest checkpoint as ``(time, arrays, attrs)``, or None if there is none."""
        k = self._checkpoint_slot()
        if k is None:
            return None
        slot = self._pkg["checkpoint"][f"slot_{k}"]
        arrays = {name: np.asarray(ds[()]) for name, ds in slot["arrays"].items()}
        group = slot["attrs"]
        kinds = json.loads(str_attr(group.attrs["__types__"]))
        attrs = {name: decode_attr(group.attrs[name], kind) for name, kind in kinds.items()}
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
