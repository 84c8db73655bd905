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

The time column's unit is ``time_unit`` when given, else the one its name states
(``t_min``, ``time_h``, ``time [min]``, ``t (s)``; such a column is found without a
mapping), else seconds; a time span under 5 minutes, frames less than 1 s apart or a
span over 30 days is implausible for a growing biofilm and raises a :class:`DataWarning`
that names the unit used (a time column in minutes read as seconds, say).

Orientations are normalised silently when they are unit vectors to the rounding of
their printed digits (``0.9999`` has 4 decimals: ``| |n| - 1 |`` up to
``sqrt(3) * 5e-5``); beyond that and up to ``unit_tolerance`` (default 5 %) off they are
normalised with a :class:`DataWarning`; beyond that, or zero, the row is refused.
A cell centre below the substrate (z < 0) is refused; a cell whose lowest point
``z - l |n_z| / 2 - R`` lies more than 0.5 R under z = 0 raises a warning naming its line.
Every other problem (a missing column, a value that is not a number, a duplicate id at
one time point, a negative length) raises :class:`~verticalization.errors.ConfigError`
naming the file's line (comment and blank lines counted) and the column.  Extra columns
are ignored.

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
import math
import os
import re
import warnings
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ...errors import ConfigError, did_you_mean
from ...params import preset
from ._source import atomic_output

__all__ = ["DataWarning", "CANONICAL", "read_segmentation_csv", "import_csv",
           "parse_columns", "unknown_fields", "time_unit_of", "describe_times"]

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


def _read_rows(path: Path, delimiter: str | None
               ) -> tuple[list[str], list[list[str]], list[int]]:
    """Header, data rows and each data row's line number in the file (1-based; comment
    and blank lines are skipped but counted)."""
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
    kept = [(k + 1, line) for k, line in enumerate(text.splitlines())
            if line.strip() and not line.lstrip().startswith("#")]
    if not kept:
        raise ConfigError(f"segmentation file {path} is empty: expected a header row and one "
                          f"row per cell per time point")
    if delimiter is None:
        try:
            delimiter = csv.Sniffer().sniff(kept[0][1], delimiters=",;\t ").delimiter
        except csv.Error:
            delimiter = ","
    rows = [next(csv.reader([line], delimiter=delimiter, skipinitialspace=True))
            for _, line in kept]
    header = [h.strip() for h in rows[0]]
    return header, rows[1:], [k for k, _ in kept[1:]]


#: ``t_min``, ``time_h``, ``time [min]``, ``t (s)``: a time column whose name states its unit.
_TIME_NAME = re.compile(r"^(?:t|time)\s*(?:[_\-\s]\s*|[\[(]\s*)(?P<unit>s|sec|secs|seconds?|"
                        r"min|mins|minutes?|h|hr|hrs|hours?)\s*[\])]?$", re.IGNORECASE)
_UNIT_ALIASES = {"s": "s", "sec": "s", "secs": "s", "second": "s", "seconds": "s",
                 "min": "min", "mins": "min", "minute": "min", "minutes": "min",
                 "h": "h", "hr": "h", "hrs": "h", "hour": "h", "hours": "h"}


def time_unit_of(name: str) -> str | None:
    """The unit (``s``, ``min`` or ``h``) a time column's name states (``t_min``,
    ``time_h``, ``time [min]``, ``t (s)``), or None."""
    m = _TIME_NAME.match(name.strip())
    return None if m is None else _UNIT_ALIASES[m.group("unit").lower()]


def _decimals_bound(texts: list[str]) -> float:
    """The rounding error of numbers printed as ``texts``: half a unit of the last digit
    of the most precise of them (``"0.9999"``: 5e-5; ``"1.01", "0"``: 5e-3), taken as the
    precision the writer used for all (a writer may print an exact 0 or 1 short)."""
    best = math.inf
    for text in texts:
        mant, _, exp = text.strip().lower().partition("e")
        digits = len(mant.partition(".")[2])
        try:
            power = int(exp) if exp else 0
        except ValueError:
            power = 0
        best = min(best, 0.5 * 10.0 ** (power - digits))
    return best


def read_segmentation_csv(path: str | os.PathLike, columns: str | Mapping[str, str] | None = None,
                          time_unit: str | None = None, delimiter: str | None = None,
                          unit_tolerance: float = 0.05, radius: float = 0.8
                          ) -> tuple[np.ndarray, list[dict[str, np.ndarray]]]:
    """Read the table into ``(times [s], frames)``; frames hold ``id``, ``position``,
    ``director`` and ``length`` (cylinder length [µm]) per cell."""
    table = _read(Path(path), columns, time_unit, delimiter, unit_tolerance, radius)
    return table.times, table.frames


class _Table:
    """What :func:`_read` found: the frames and how the file was read."""

    def __init__(self, times, frames, has_id, time_unit, time_column, unit_from):
        self.times, self.frames, self.has_id = times, frames, has_id
        self.time_unit, self.time_column, self.unit_from = time_unit, time_column, unit_from


#: A cell whose lowest point lies deeper than this (in R) under the substrate z = 0 is
#: reported: the model's own cells sink into the surface, tilted ones by up to 0.41 R
#: (the standard 6 h run, paper preset, l0 = 1 µm, seed 1, all frames).
SUBSTRATE_TOLERANCE = 0.5
#: Time spans and frame spacings outside these [s] are implausible for a growing
#: biofilm (a doubling takes tens of minutes): probably a wrong time unit.
PLAUSIBLE_SPAN = 300.0
PLAUSIBLE_SPACING = 1.0
PLAUSIBLE_LONGEST = 30 * 86400.0


def _time_unit(path: Path, column: str, time_unit: str | None) -> tuple[str, str]:
    """The unit of the time column and where it came from (given / column name /
    default)."""
    if time_unit is not None and time_unit not in _TIME_UNITS:
        raise ConfigError(f"time unit {time_unit!r} is not known: allowed s, min, h")
    named = time_unit_of(column)
    if time_unit is not None:
        if named is not None and named != time_unit:
            raise ConfigError(f"{path}: the time column {column!r} says {named} but "
                              f"--time-unit is {time_unit}: drop --time-unit or map another "
                              f"column with --columns time=COLUMN")
        return time_unit, "given"
    if named is not None:
        return named, f"from the column name {column!r}"
    return "s", "default; set --time-unit s|min|h"


def _fmt_duration(seconds: float) -> str:
    if seconds >= 3600.0:
        return f"{seconds / 3600.0:.3g} h"
    if seconds >= 60.0:
        return f"{seconds / 60.0:.3g} min"
    return f"{seconds:.3g} s"


def describe_times(times: np.ndarray) -> str:
    """``"3 frames over 20 min, 10 min apart"`` for sorted unique ``times`` [s]."""
    n = len(times)
    if n < 2:
        return f"{n} frame" + ("" if n == 1 else "s")
    gaps = np.diff(times)
    lo, hi = float(gaps.min()), float(gaps.max())
    spacing = (f"{_fmt_duration(lo)} apart" if hi - lo <= 1e-9 * max(hi, 1.0)
               else f"{_fmt_duration(lo)} to {_fmt_duration(hi)} apart")
    return f"{n} frames over {_fmt_duration(float(times[-1] - times[0]))}, {spacing}"


def _check_times(path: Path, times: np.ndarray, unit: str, unit_from: str) -> None:
    """Warn when the time span or spacing is implausible for a growing biofilm."""
    if len(times) < 2:
        return
    span, gap = float(times[-1] - times[0]), float(np.diff(times).min())
    problem = None
    if span < PLAUSIBLE_SPAN:
        problem = f"a span under {PLAUSIBLE_SPAN / 60:g} min"
    elif gap < PLAUSIBLE_SPACING:
        problem = f"frames less than {PLAUSIBLE_SPACING:g} s apart"
    elif span > PLAUSIBLE_LONGEST:
        problem = f"a span over {PLAUSIBLE_LONGEST / 86400:g} days"
    if problem:
        others = ", ".join(u for u in _TIME_UNITS if u != unit)
        warnings.warn(f"{path}: read with times in {unit} ({unit_from}): "
                      f"{describe_times(times)}; {problem} is implausible for a growing "
                      f"biofilm: is the time column in another unit (--time-unit {others})?",
                      DataWarning, stacklevel=3)


def _read(path: Path, columns, time_unit, delimiter, unit_tolerance, radius) -> _Table:
    mapping = parse_columns(columns)
    if time_unit is not None and time_unit not in _TIME_UNITS:
        raise ConfigError(f"time unit {time_unit!r} is not known: allowed s, min, h")
    if not (isinstance(radius, (int, float)) and math.isfinite(radius) and radius > 0):
        raise ConfigError(f"--radius-um {radius!r} must be a positive, finite cell radius [µm]")
    header, rows, line_of = _read_rows(path, delimiter)
    where = {name: i for i, name in enumerate(header)}

    def locate(key: str, required: bool) -> int | None:
        name = mapping.get(key, key)
        if name in where:
            return where[name]
        if key == "time" and key not in mapping:
            named = [h for h in header if time_unit_of(h) is not None]
            if len(named) == 1:
                return where[named[0]]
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
    time_column = header[idx["time"]]
    unit, unit_from = _time_unit(path, time_column, time_unit)
    width = len(header)
    values = {key: np.empty(len(rows)) for key in idx}
    precision = np.empty(len(rows))
    for r, row in enumerate(rows):
        line = line_of[r]
        if len(row) != width:
            raise ConfigError(f"{path}, line {line}: {len(row)} values but the header has "
                              f"{width} columns")
        for key, i in idx.items():
            text = row[i].strip()
            try:
                v = float(text)
            except ValueError:
                raise ConfigError(f"{path}, line {line}, column {header[i]!r} ({key}): "
                                  f"{text!r} is not a number") from None
            if not math.isfinite(v):
                raise ConfigError(f"{path}, line {line}, column {header[i]!r} ({key}): "
                                  f"{text!r} is not finite")
            values[key][r] = v
        precision[r] = _decimals_bound([row[idx[k]] for k in ("nx", "ny", "nz")])
    if not rows:
        raise ConfigError(f"{path} has a header but no rows: expected one row per cell per "
                          f"time point")
    times = values["time"] * _TIME_UNITS[unit]
    director = np.column_stack([values["nx"], values["ny"], values["nz"]])
    norm = np.linalg.norm(director, axis=1)
    off = np.abs(norm - 1.0)
    bad = np.flatnonzero(off > unit_tolerance)
    if bad.size:
        r = int(bad[0])
        raise ConfigError(f"{path}, line {line_of[r]}: orientation ({director[r, 0]:g}, "
                          f"{director[r, 1]:g}, {director[r, 2]:g}) has length {norm[r]:.4g}; "
                          f"it must be a unit vector (within {unit_tolerance:g}; "
                          f"{bad.size} such rows)")
    # Rounding at the printed precision moves |n| by at most sqrt(3) half-units of the
    # last digit: normalise that silently; warn about anything larger.
    silent = np.maximum(math.sqrt(3.0) * precision, 1e-6)
    fix = off > silent
    if fix.any():
        r = int(np.flatnonzero(fix)[np.argmax(off[fix])])
        warnings.warn(f"{path}: {int(fix.sum())} of {len(rows)} orientations were not unit "
                      f"vectors beyond the rounding of their printed digits (largest "
                      f"deviation {off.max():.2g}, line {line_of[r]}) and were normalised",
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
        raise ConfigError(f"{path}, line {line_of[r]}: {what}")
    _check_substrate(path, values["z"], director, length, radius, line_of)
    if "id" in values:
        ids = values["id"]
        if np.any(ids != np.round(ids)):
            r = int(np.flatnonzero(ids != np.round(ids))[0])
            raise ConfigError(f"{path}, line {line_of[r]}: id {ids[r]!r} is not an integer")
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
                rows_at = sorted(line_of[k] for k in sel[dup[0]:dup[0] + 2])
                raise ConfigError(f"{path}, lines {rows_at[0]} and {rows_at[1]}: id "
                                  f"{int(ids[sel][dup[0]])} appears twice at time "
                                  f"{t / _TIME_UNITS[unit]:g} {unit}: ids must be "
                                  f"unique within a time point")
        frames.append({"id": ids[sel], "position": position[sel], "director": director[sel],
                       "length": length[sel]})
    _check_times(path, unique, unit, unit_from)
    return _Table(unique, frames, "id" in values, unit, time_column, unit_from)


def _check_substrate(path: Path, z: np.ndarray, director: np.ndarray, length: np.ndarray,
                     radius: float, line_of: list[int]) -> None:
    """Refuse centres below the substrate z = 0; warn about cells reaching deeper than
    :data:`SUBSTRATE_TOLERANCE` R under it (lowest point ``z - l |n_z| / 2 - R``)."""
    below = np.flatnonzero(z < 0.0)
    if below.size:
        r = int(below[0])
        raise ConfigError(f"{path}, line {line_of[r]}: cell centre z = {z[r]:g} µm is below "
                          f"the substrate (the plane z = 0; {below.size} such rows): shift "
                          f"the z column so that the substrate is at z = 0")
    lowest = z - 0.5 * length * np.abs(director[:, 2]) - radius
    deep = np.flatnonzero(lowest < -SUBSTRATE_TOLERANCE * radius)
    if deep.size:
        r = int(deep[np.argmin(lowest[deep])])
        warnings.warn(f"{path}: {deep.size} of {len(z)} cells reach more than "
                      f"{SUBSTRATE_TOLERANCE:g} R into the substrate z = 0 (deepest: line "
                      f"{line_of[r]}, centre z = {z[r]:g} µm, lowest point {lowest[r]:.3g} "
                      f"µm; a cell lying on the surface has z = R = {radius:g} µm)",
                      DataWarning, stacklevel=3)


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
               columns: str | Mapping[str, str] | None = None, time_unit: str | None = None,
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
    table = _read(Path(path), columns, time_unit, delimiter, unit_tolerance, params.radius)
    times, frames, has_id = table.times, table.frames, table.has_id
    given = [name for name, value in (("doubling_time", doubling_time), ("l0", l0))
             if value is not None]
    meta = {"imported": "segmentation-csv", "source": str(path),
            "columns": parse_columns(columns), "time_unit": table.time_unit,
            "time_column": table.time_column, "time_unit_from": table.unit_from,
            "given": ["radius"] + given,
            "unknown": ["parent", "growth_rate", "birth_time", "force_inplane_sum",
                        "contact_force", "contact_torque", "n_contacts"],
            "ids": "from the file" if has_id else "one per row (no tracking)"}
    with atomic_output(out, overwrite, "trajectory file") as tmp:
        with TrajectoryWriter(tmp, params, seed=0, meta=meta) as writer:
            for t, frame in zip(times, frames):
                writer.write_frame(float(t), unknown_fields(frame))
    return Path(out)

