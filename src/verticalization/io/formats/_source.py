"""What every exporter reads: a trajectory (open, or a path) and a selection of frames."""

from __future__ import annotations

import contextlib
import numbers
import os
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from ...errors import ConfigError, did_you_mean
from ...params import VERTICAL_NZ
from ..trajectory import Trajectory

__all__ = ["FrameSelection", "open_source", "select_frames", "parse_frame_spec", "atomic_output",
           "check_new_file", "check_new_dir", "check_input_file", "choose"]

#: An int (negative counts from the end), a slice, a sequence of ints, or None (all).
FrameSelection = int | slice | Sequence[int] | None


@contextlib.contextmanager
def open_source(source: Trajectory | str | os.PathLike) -> Iterator[Trajectory]:
    """The trajectory itself, or the file at a path opened (and closed afterwards)."""
    if isinstance(source, Trajectory):
        yield source
        return
    with Trajectory(source) as traj:
        yield traj


def select_frames(n_frames: int, frames: FrameSelection = None) -> list[int]:
    """Indices of the selected frames, in order, checked against ``n_frames``."""
    if frames is None:
        return list(range(n_frames))
    if isinstance(frames, slice):
        return list(range(n_frames))[frames]
    if isinstance(frames, numbers.Integral) and not isinstance(frames, bool):
        frames = [int(frames)]
    out = []
    for i in frames:
        if isinstance(i, bool) or not isinstance(i, numbers.Integral):
            raise ConfigError(f"frame index {i!r} is not an integer")
        j = int(i) + n_frames if i < 0 else int(i)
        if not 0 <= j < n_frames:
            raise ConfigError(f"frame {i} is out of range: the trajectory has {n_frames} frames "
                              f"(allowed {-n_frames} to {n_frames - 1})")
        out.append(j)
    return out


def parse_frame_spec(text: str | None) -> FrameSelection:
    """``"-1"``, ``"0,5,10"`` or ``"start:stop:step"`` (Python slice syntax) from the CLI."""
    if text is None or text.strip() in ("", ":", "all"):
        return None
    text = text.strip()
    try:
        if ":" in text:
            parts = [p.strip() for p in text.split(":")]
            if len(parts) > 3:
                raise ValueError
            values = [int(p) if p else None for p in parts]
            if len(values) == 3 and values[2] == 0:
                raise ConfigError(f"--frames {text!r}: the step of a slice cannot be 0")
            return slice(*values)
        return [int(p) for p in text.split(",")]
    except ValueError:
        raise ConfigError(f"--frames {text!r} is not a frame selection: use an index (-1), "
                          f"a list (0,5,10) or a slice (start:stop:step, e.g. ::2)") from None


def check_new_file(path: str | os.PathLike, overwrite: bool, what: str,
                   how: str = "--overwrite") -> Path:
    """``path`` as a Path, if it may be written: not a directory, in an existing folder,
    and not an existing file unless ``overwrite`` (``how`` names the way to allow it).

    The rule for every output of every command: the folder it goes into must exist;
    nothing but the output itself is created (see :func:`check_new_dir`)."""
    out = Path(path)
    if out.is_dir():
        raise ConfigError(f"{what} {out} is a directory: give a file name")
    if out.exists() and not overwrite:
        raise ConfigError(f"{what} {out} already exists: choose another path or pass "
                          f"{how} to replace it")
    if not out.parent.is_dir():
        raise ConfigError(f"cannot write {what} {out}: directory {out.parent} does not exist")
    return out


def check_new_dir(path: str | os.PathLike, what: str = "output directory") -> Path:
    """``path`` as a Path, if it may hold a command's output files: an existing
    directory, or a new one whose parent exists (created by the caller, like ``mkdir``
    without ``-p``) -- the rule of :func:`check_new_file` for directory outputs."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{what} {out} is a file, not a directory")
    parent = out.absolute().parent
    if not out.exists() and not parent.is_dir():
        raise ConfigError(f"cannot create {what} {out}: directory {parent} does not exist "
                          f"(only the last directory of the path is created)")
    return out


def check_input_file(path: str | os.PathLike, what: str) -> Path:
    """``path`` as a Path if it is an existing file: checked before any output is."""
    p = Path(path)
    if not p.exists():
        raise ConfigError(f"{what} {p} does not exist")
    if p.is_dir():
        raise ConfigError(f"{what} {p} is a directory, not a file")
    return p


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, overwrite: bool, what: str) -> Iterator[Path]:
    """A temporary path beside ``path`` that replaces it only when the block succeeds.

    An existing ``path`` is refused unless ``overwrite``; a failed export leaves it (and
    no partial file) behind.
    """
    out = check_new_file(path, overwrite, what)
    tmp = out.with_name(f".{out.stem}.partial-{os.getpid()}{out.suffix}")  # keeps the suffix
    try:
        yield tmp
        if tmp.exists():
            # Some writers (gsd) create files readable by the owner only: use the umask.
            mask = os.umask(0)
            os.umask(mask)
            os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, out)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def vertical(director: np.ndarray) -> np.ndarray:
    """The classification of docs/architecture.md: ``|n_z| > 0.5``."""
    return np.abs(np.asarray(director)[:, 2]) > VERTICAL_NZ


def choose(value: str, allowed, what: str) -> str:
    """``value`` if it is one of ``allowed``, else a ConfigError naming the nearest."""
    allowed = list(allowed)
    if value in allowed:
        return value
    raise ConfigError(f"{what} {value!r} is not known{did_you_mean(value, allowed)}: allowed "
                      f"{', '.join(allowed)}")
