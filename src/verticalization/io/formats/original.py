"""Import the output of the paper's published C++ program as a trajectory.

The program writes a text file of frames.  Each frame is a header line ``t N`` followed
by N lines, one per cell::

    x y z nx ny nz l a contact fmag Fx Fy lineage

in its reduced units: lengths in R, time in 1/<alpha>, forces in E0 R² (the program sets
R = E0 = <alpha> = 1; the ``code-compat`` preset is its parameter set in physical units).  The lines of the first frame may lack
the ``lineage`` column.  Columns, as read here:

* ``x y z`` centre, ``nx ny nz`` director, ``l`` cylinder length;
* ``a``: the cell's growth rate in units of <alpha> (stored as ``growth_rate``);
* ``contact``: its number of cell-cell contacts (``n_contacts``);
* ``fmag``: the sum of the in-plane contact-force magnitudes (``force_inplane_sum``);
* ``Fx Fy``: the in-plane net contact force (``contact_force``; z unknown, NaN);
* ``lineage``: read and checked, not stored (the trajectory has no field for it).

Conversion to physical units takes the cell radius R [µm] and the doubling time: the
mean growth rate follows from the paper's formula
``<alpha> = ln((10 R + 6 l0) / (4 R + 3 l0)) / t_double`` with the program's birth length
``l0 = (division_length - 2) R / 2`` (``division_length`` in R, default 4.5 as in the
``code-compat`` preset), and forces need the cell stiffness E0 [Pa] (default: the paper's
``Y / (2 - 2 nu²)`` = 296 Pa).  Then lengths scale by R, times by 1/<alpha>, forces by
E0 R² [pN] and torques by E0 R³.  The parameters stored are those of ``code-compat``
converted to the same units.

The program's cells carry no stable ids: every cell record gets its own id, and
``parent``, ``birth_time`` and ``contact_torque`` are unknown (-1, NaN).  A last frame cut
short (a run that was killed while writing) is dropped with a :class:`DataWarning`; any
other malformed line raises :class:`~verticalization.errors.ConfigError` naming the line.
Directors that are unit vectors to the rounding of their printed digits are normalised
silently; larger deviations (up to 5 %) with a warning.
"""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path

import numpy as np

from ...errors import ConfigError
from ...params import ModelParams
from ._source import atomic_output
from .segmentation import DataWarning, _decimals_bound, unknown_fields

__all__ = ["ORIGINAL_COLUMNS", "read_original", "original_params", "import_original"]

ORIGINAL_COLUMNS = ("x", "y", "z", "nx", "ny", "nz", "l", "a", "contact", "fmag", "Fx", "Fy",
                    "lineage")
_FORMAT = " ".join(ORIGINAL_COLUMNS[:-1]) + " [lineage]"


def read_original(path: str | os.PathLike) -> list[tuple[float, np.ndarray]]:
    """The frames of the file as ``(t, values)`` in reduced units; ``values`` is (N, 13)
    with NaN for a missing lineage column."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"input file {path} does not exist")
    if path.is_dir():
        raise ConfigError(f"input file {path} is a directory, not the program's text output")
    try:
        with path.open("r", encoding="ascii", errors="strict") as fh:
            lines = fh.read().splitlines()
    except UnicodeDecodeError:
        raise ConfigError(f"{path} is not a text file of frames ('t N' headers, then "
                          f"'{_FORMAT}' per cell)") from None
    except OSError as exc:
        raise ConfigError(f"cannot read {path}: {exc}") from None
    entries = [(k + 1, line.split()) for k, line in enumerate(lines) if line.strip()]
    frames: list[tuple[float, np.ndarray]] = []
    pos = 0
    while pos < len(entries):
        lineno, head = entries[pos]
        where = f"{path}, line {lineno}"
        if len(head) != 2:
            raise ConfigError(f"{where}: expected a frame header 't N' (two numbers), found "
                              f"{len(head)} values")
        try:
            t, count = float(head[0]), float(head[1])
        except ValueError:
            raise ConfigError(f"{where}: frame header {' '.join(head)!r} is not 't N' "
                              f"(two numbers)") from None
        if not math.isfinite(t) or not math.isfinite(count) or count != int(count) \
                or count < 0:
            raise ConfigError(f"{where}: frame header {' '.join(head)!r}: t must be finite "
                              f"and N a whole number >= 0")
        if frames and not t > frames[-1][0]:
            raise ConfigError(f"{where}: frame time {t:g} is not after the previous frame's "
                              f"{frames[-1][0]:g}")
        n = int(count)
        body = entries[pos + 1: pos + 1 + n]
        cut = len(body) < n
        values = np.full((n, 13), np.nan)
        for j, (k, parts) in enumerate(body):
            if len(parts) not in (12, 13):
                if pos + 1 + j == len(entries) - 1 and len(parts) < 12:
                    cut = True  # the file ends in a cut line
                    break
                hint = " (is the frame's N too large?)" if len(parts) == 2 else ""
                raise ConfigError(f"{path}, line {k}: cell {j + 1} of {n} at t = {t:g}: "
                                  f"expected 12 or 13 numbers ({_FORMAT}), found "
                                  f"{len(parts)}{hint}")
            try:
                values[j, :len(parts)] = [float(p) for p in parts]
            except ValueError:
                bad = next(p for p in parts if not _is_number(p))
                raise ConfigError(f"{path}, line {k}: {bad!r} is not a number") from None
            if not np.all(np.isfinite(values[j, :len(parts)])):
                raise ConfigError(f"{path}, line {k}: non-finite value in {' '.join(parts)!r}")
            # A director unit to the rounding of its printed digits is normalised here,
            # silently (as in the CSV importer); larger deviations are left to the check of
            # import_original, which warns or refuses.
            norm = float(np.linalg.norm(values[j, 3:6]))
            if norm > 0 and abs(norm - 1.0) <= math.sqrt(3.0) * _decimals_bound(parts[3:6]):
                values[j, 3:6] /= norm
        if cut:
            got = sum(1 for _, parts in body if len(parts) in (12, 13))
            warnings.warn(f"{where}: the last frame (t = {t:g}) is incomplete ({got} of {n} "
                          f"cells, the file ends): dropped", DataWarning, stacklevel=2)
            break
        frames.append((t, values))
        pos += 1 + n
    if not frames:
        raise ConfigError(f"{path} holds no frame: expected 't N' header lines, each followed "
                          f"by N lines '{_FORMAT}'")
    return frames


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def original_params(radius: float, doubling_time: float, division_length: float = 4.5,
                    stiffness: float | None = None) -> ModelParams:
    """The ``code-compat`` parameters in physical units for the given R [µm], doubling
    time [s], division length [R] and E0 [Pa] (:func:`verticalization.params.code_compat`)."""
    from ...params import code_compat

    # Messages name the command's options (the Python arguments map one to one).
    for option, value, low, unit in (("--radius-um", radius, 0.0, "µm"),
                                     ("--doubling-time", doubling_time, 0.0, "s"),
                                     ("--division-length", division_length, 2.0, "R")):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(value) or value <= low:
            raise ConfigError(f"{option} {value!r} is out of range: allowed above {low:g} "
                              f"{unit}".rstrip())
    if stiffness is not None and (isinstance(stiffness, bool) or not isinstance(
            stiffness, (int, float)) or not math.isfinite(stiffness) or stiffness <= 0):
        raise ConfigError(f"--stiffness-pa {stiffness!r} is out of range: allowed above 0 Pa")
    return code_compat(radius, doubling_time, division_length, stiffness)


def import_original(path: str | os.PathLike, out: str | os.PathLike, radius: float,
                    doubling_time: float, division_length: float = 4.5,
                    stiffness: float | None = None, unit_tolerance: float = 0.05,
                    overwrite: bool = False) -> Path:
    """Convert the program's output ``path`` (module docstring) into the trajectory ``out``.

    ``radius`` [µm], ``doubling_time`` [s], ``division_length`` [R], ``stiffness`` E0 [Pa].
    Returns the path written.
    """
    from ..writer import TrajectoryWriter

    params = original_params(radius, doubling_time, division_length, stiffness)
    frames = read_original(path)
    R, alpha, e0 = params.radius, params.mean_growth_rate, params.E0
    force = e0 * R * R
    next_id = 0
    converted = []
    for t, v in frames:
        n = len(v)
        director = v[:, 3:6]
        norm = np.linalg.norm(director, axis=1)
        off = np.abs(norm - 1.0)
        if n and off.max() > unit_tolerance:
            j = int(np.argmax(off))
            raise ConfigError(f"{path}: frame t = {t:g}, cell {j + 1}: director has length "
                              f"{norm[j]:.4g}, not 1 (within {unit_tolerance:g})")
        if n and off.max() > 1e-6:
            warnings.warn(f"{path}: frame t = {t:g}: directors up to {off.max():.2g} off unit "
                          f"length were normalised", DataWarning, stacklevel=2)
        if n and np.any(v[:, 6] < 0):
            raise ConfigError(f"{path}: frame t = {t:g}: negative cylinder length "
                              f"{v[:, 6].min():g} R")
        contacts = v[:, 8]
        cells = {
            "id": np.arange(next_id, next_id + n, dtype=np.int64),
            "position": v[:, 0:3] * R,
            "director": np.where((off > 1e-12)[:, None],
                                 director / np.where(norm > 0, norm, 1.0)[:, None], director),
            "length": v[:, 6] * R,
            "growth_rate": v[:, 7] * alpha,
            "force_inplane_sum": v[:, 9] * force,
            "contact_force": np.column_stack([v[:, 10] * force, v[:, 11] * force,
                                              np.full(n, np.nan)]),
            "n_contacts": np.where(contacts == np.round(contacts), contacts, -1).astype(
                np.int32),
        }
        next_id += n
        converted.append((t / alpha, unknown_fields(cells)))
    meta = {"imported": "original-program", "source": str(path),
            "conversion": {"radius_um": R, "doubling_time_s": float(doubling_time),
                           "division_length_R": float(division_length), "E0_Pa": e0,
                           "mean_growth_rate_per_s": alpha, "time_unit_s": 1.0 / alpha,
                           "force_unit_pN": force},
            "unknown": ["parent", "birth_time", "contact_torque", "contact_force z"],
            "ids": "one per cell record (the program has no stable ids)"}
    with atomic_output(out, overwrite, "trajectory file") as tmp:
        with TrajectoryWriter(tmp, params, seed=0, meta=meta) as writer:
            for t, cells in converted:
                writer.write_frame(t, cells)
    return Path(out)
