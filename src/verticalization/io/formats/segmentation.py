"""Import single-cell segmentations of imaged biofilms (a CSV table) as a trajectory.

The table has one row per cell per time point.  Canonical columns (map other names with
``columns={"time": "t", "x": "x_um", ...}`` or ``--columns time=t,x=x_um``):

========== ======== =======================================================
column     unit     meaning
========== ======== =======================================================
time       s        time point (or ``time_unit`` = min / h)
x, y, z    µm       cell centre; the substrate is the plane z = 0
nx, ny, nz -        orientation: a unit vector along the cell axis
length     µm       cylinder length l, caps excluded ...
total_length µm     ... or the tip-to-tip length l + 2R (give exactly one of the two)
id         -        optional: a cell id, stable across time points (tracking)
========== ======== =======================================================

Orientations within ``1e-6`` of unit length are taken as they are (normalised silently
beyond rounding, ``1e-12``); up to ``unit_tolerance`` (default 5 %) off they are
normalised with a warning
(:class:`DataWarning`); beyond that, or zero, the row is refused.  Every other
problem (a missing column, a value that is not a number, a duplicate id at one time
point, a negative length) raises :class:`~verticalization.errors.ConfigError` naming the
row and the column.  Extra columns are ignored.

The trajectory written holds one frame per time point (sorted), the positions,
directors and lengths; the per-cell quantities a segmentation does not have are stored
as unknown: ``growth_rate``, ``birth_time``, ``force_inplane_sum``, ``contact_force`` and
``contact_torque`` NaN, ``n_contacts`` -1, ``parent`` -1.  Without an ``id`` column every
row gets its own id (no cell is assumed to be the same cell at two time points).  The
parameters stored are the ``paper`` preset with the given radius (and doubling time and
l0 if given), so that every analysis that needs R runs on the file.
"""

from __future__ import annotations

import csv
import difflib
import io
import math
import os
import warnings
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ...errors import ConfigError, did_you_mean
from ...params import preset
from ._source import atomic_output

__all__ = ["DataWarning", "CANONICAL", "read_segmentation_csv", "import_csv",
           "parse_columns", "unknown_fields"]

_TIME_UNITS = {"s": 1.0, "min": 60.0, "h": 3600.0}
_REQUIRED = ("time", "x", "y", "z", "nx", "ny", "nz")
_LENGTHS = ("length", "total_length")
#: Canonical column names the importer understands.
CANONICAL = _REQUIRED + _LENGTHS + ("id",)


class DataWarning(UserWarning):
    """Imported data were usable only after a correction (e.g. normalised directors)."""


def parse_columns(spec: str | Mapping[str, str] | None) -> dict[str, str]:
    """``"time=t,x=x_um"`` (or a mapping) into ``{canonical: file column}``, checked."""
    if spec is None:
        return {}
    if isinstance(spec, Mapping):
        items = list(spec.items())
    else:
        items = []
        for part in str(spec).split(","):
            if not part.strip():
                continue
            if "=" not in part:
                raise ConfigError(f"--columns {spec!r}: {part.strip()!r} must look like "
                                  f"name=COLUMN (e.g. time=t,x=x_um)")
            key, value = (p.strip() for p in part.split("=", 1))
            items.append((key, value))
    out: dict[str, str] = {}
    for key, value in items:
        if key not in CANONICAL:
            raise ConfigError(f"--columns: unknown name {key!r}{did_you_mean(key, CANONICAL)} "
                              f"(allowed: {', '.join(CANONICAL)})")
        if not value:
            raise ConfigError(f"--columns: {key}= needs a column name of the file")
        out[key] = value
    if "length" in out and "total_length" in out:
        raise ConfigError("--columns maps both length and total_length: give one (length is "
                          "the cylinder length, total_length tip to tip)")
    return out


def _read_rows(path: Path, delimiter: str | None) -> tuple[list[str], list[list[str]]]:
    if not path.exists():
        raise ConfigError(f"segmentation file {path} does not exist")
    if path.is_dir():
        raise ConfigError(f"segmentation file {path} is a directory, not a CSV file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise ConfigError(f"segmentation file {path} is not a UTF-8 text (CSV) file") from None
    except OSError as exc:
        raise ConfigError(f"cannot read segmentation file {path}: {exc}") from None
    lines = [line for line in text.splitlines() if line.strip() and
             not line.lstrip().startswith("#")]
    if not lines:
        raise ConfigError(f"segmentation file {path} is empty: expected a header row and one "
                          f"row per cell per time point")
    if delimiter is None:
        try:
            delimiter = csv.Sniffer().sniff(lines[0], delimiters=",;\t ").delimiter
        except csv.Error:
            delimiter = ","
    rows = list(csv.reader(io.StringIO("\n".join(lines)), delimiter=delimiter,
                           skipinitialspace=True))
    header = [h.strip() for h in rows[0]]
    return header, rows[1:]


def read_segmentation_csv(path: str | os.PathLike, columns: str | Mapping[str, str] | None = None,
                          time_unit: str = "s", delimiter: str | None = None,
                          unit_tolerance: float = 0.05, radius: float = 0.8
                          ) -> tuple[np.ndarray, list[dict[str, np.ndarray]]]:
    """Read the table into ``(times [s], frames)``; frames hold ``id``, ``position``,
    ``director`` and ``length`` (cylinder length [µm]) per cell."""
    times, frames, _ = _read(Path(path), columns, time_unit, delimiter, unit_tolerance, radius)
    return times, frames


def _read(path: Path, columns, time_unit, delimiter, unit_tolerance, radius):
    mapping = parse_columns(columns)
    if time_unit not in _TIME_UNITS:
        raise ConfigError(f"time unit {time_unit!r} is not known: allowed s, min, h")
    if not (isinstance(radius, (int, float)) and math.isfinite(radius) and radius > 0):
        raise ConfigError(f"radius={radius!r} µm must be a positive, finite cell radius")
    header, rows = _read_rows(path, delimiter)
    where = {name: i for i, name in enumerate(header)}

    def locate(key: str, required: bool) -> int | None:
        name = mapping.get(key, key)
        if name in where:
            return where[name]
        if key in mapping or required:
            near = difflib.get_close_matches(name, header, n=1)
            hint = f" (closest: {near[0]!r})" if near else ""
            how = f"--columns {key}=COLUMN" if key not in mapping else f"--columns {key}=..."
            raise ConfigError(f"{path}: missing column {name!r} for {key}{hint}; the file has "
                              f"{', '.join(map(repr, header))}: map it with {how}")
        return None

    idx = {key: locate(key, True) for key in _REQUIRED}
    lengths = {key: locate(key, False) for key in _LENGTHS}
    present = [key for key, i in lengths.items() if i is not None]
    if len(present) != 1:
        if not present:
            raise ConfigError(f"{path}: missing column for the cell length: map one with "
                              f"--columns length=COLUMN (cylinder length, caps excluded) or "
                              f"--columns total_length=COLUMN (tip to tip); the file has "
                              f"{', '.join(map(repr, header))}")
        raise ConfigError(f"{path}: both 'length' and 'total_length' columns exist: choose "
                          f"one with --columns length=COLUMN or --columns total_length=COLUMN")
    length_key = present[0]
    idx[length_key] = lengths[length_key]
    id_col = locate("id", False)
    if id_col is not None:
        idx["id"] = id_col
    width = len(header)
    values = {key: np.empty(len(rows)) for key in idx}
    for r, row in enumerate(rows):
        line = r + 2  # 1-based, after the header
        if len(row) != width:
            raise ConfigError(f"{path}, row {line}: {len(row)} values but the header has "
                              f"{width} columns")
        for key, i in idx.items():
            text = row[i].strip()
            try:
                v = float(text)
            except ValueError:
                raise ConfigError(f"{path}, row {line}, column {header[i]!r} ({key}): "
                                  f"{text!r} is not a number") from None
            if not math.isfinite(v):
                raise ConfigError(f"{path}, row {line}, column {header[i]!r} ({key}): "
                                  f"{text!r} is not finite")
            values[key][r] = v
    if not rows:
        raise ConfigError(f"{path} has a header but no rows: expected one row per cell per "
                          f"time point")
    times = values["time"] * _TIME_UNITS[time_unit]
    director = np.column_stack([values["nx"], values["ny"], values["nz"]])
    norm = np.linalg.norm(director, axis=1)
    off = np.abs(norm - 1.0)
    bad = np.flatnonzero(off > unit_tolerance)
    if bad.size:
        r = int(bad[0])
        raise ConfigError(f"{path}, row {r + 2}: orientation ({director[r, 0]:g}, "
                          f"{director[r, 1]:g}, {director[r, 2]:g}) has length {norm[r]:.4g}; "
                          f"it must be a unit vector (within {unit_tolerance:g}; "
                          f"{bad.size} such rows)")
    fix = off > 1e-6
    if fix.any():
        warnings.warn(f"{path}: {int(fix.sum())} of {len(rows)} orientations were not unit "
                      f"vectors (largest deviation {off.max():.2g}) and were normalised",
                      DataWarning, stacklevel=2)
    # Leave vectors that are unit to rounding as they are (bit for bit).
    director = np.where((off > 1e-12)[:, None], director / norm[:, None], director)
    length = values[length_key] - (2.0 * radius if length_key == "total_length" else 0.0)
    neg = np.flatnonzero(length < 0)
    if neg.size:
        r = int(neg[0])
        what = (f"total_length {values['total_length'][r]:g} µm is shorter than the cell's "
                f"diameter 2R = {2 * radius:g} µm" if length_key == "total_length"
                else f"length {length[r]:g} µm is negative")
        raise ConfigError(f"{path}, row {r + 2}: {what}")
    if "id" in values:
        ids = values["id"]
        if np.any(ids != np.round(ids)):
            r = int(np.flatnonzero(ids != np.round(ids))[0])
            raise ConfigError(f"{path}, row {r + 2}: id {ids[r]!r} is not an integer")
        ids = ids.astype(np.int64)
    else:
        ids = np.arange(len(rows), dtype=np.int64)
    position = np.column_stack([values["x"], values["y"], values["z"]])
    unique = np.unique(times)
    frames = []
    for t in unique:
        sel = np.flatnonzero(times == t)
        if "id" in values:
            sel = sel[np.argsort(ids[sel], kind="stable")]
            dup = np.flatnonzero(np.diff(ids[sel]) == 0)
            if dup.size:
                raise ConfigError(f"{path}: id {int(ids[sel][dup[0]])} appears twice at time "
                                  f"{t / _TIME_UNITS[time_unit]:g} {time_unit}: ids must be "
                                  f"unique within a time point")
        frames.append({"id": ids[sel], "position": position[sel], "director": director[sel],
                       "length": length[sel]})
    return unique, frames, "id" in values


def unknown_fields(frame: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Complete ``frame`` (id, position, director, length; optionally more) with every
    other per-cell field of the trajectory, marked unknown (NaN, -1)."""
    n = len(frame["id"])
    out: dict[str, Any] = {
        "parent": np.full(n, -1, dtype=np.int64),
        "growth_rate": np.full(n, np.nan), "birth_time": np.full(n, np.nan),
        "force_inplane_sum": np.full(n, np.nan), "contact_force": np.full((n, 3), np.nan),
        "contact_torque": np.full(n, np.nan), "n_contacts": np.full(n, -1, dtype=np.int32),
    }
    out.update(frame)
    return out


def import_csv(path: str | os.PathLike, out: str | os.PathLike,
               columns: str | Mapping[str, str] | None = None, time_unit: str = "s",
               radius: float = 0.8, doubling_time: float | None = None,
               l0: float | None = None, delimiter: str | None = None,
               unit_tolerance: float = 0.05, overwrite: bool = False) -> Path:
    """Import a segmentation CSV (module docstring) into the trajectory file ``out``.

    ``radius`` [µm] is the cells' common radius R; ``doubling_time`` [s] and ``l0``
    [µm] are stored in the parameters when given (analyses use them for the mean
    growth rate and the division length).  Returns the path written.
    """
    from ..writer import TrajectoryWriter

    changes: dict[str, Any] = {"radius": radius}
    if doubling_time is not None:
        changes["doubling_time"] = doubling_time
    if l0 is not None:
        changes["l0"] = l0
    params = preset("paper", **changes)  # validates radius, doubling time, l0
    times, frames, has_id = _read(Path(path), columns, time_unit, delimiter, unit_tolerance,
                                  params.radius)
    meta = {"imported": "segmentation-csv", "source": str(path),
            "columns": parse_columns(columns), "time_unit": time_unit,
            "unknown": ["parent", "growth_rate", "birth_time", "force_inplane_sum",
                        "contact_force", "contact_torque", "n_contacts"],
            "ids": "from the file" if has_id else "one per row (no tracking)"}
    with atomic_output(out, overwrite, "trajectory file") as tmp:
        with TrajectoryWriter(tmp, params, seed=0, meta=meta) as writer:
            for t, frame in zip(times, frames):
                writer.write_frame(float(t), unknown_fields(frame))
    return Path(out)

