"""Sweep files: a base configuration, a grid and explicit state points.

A sweep file is a run configuration (the TOML of ``verticalization run --config``: ``preset``,
``[params]``, ``[run]``, ``[derived]``) plus::

    [grid]                          # every combination of these values is a state point
    l0 = [1.0, 2.0]                 # any model parameter (µm, s, pN, as in [params])
    seed = "1..10"                  # an inclusive integer range, or a list
    preset = ["paper", "paper-3d"]  # the preset, or any [run] option but out
    t_end = ["3h", "6h"]

    [[points]]                      # explicit state points, added to the grid's
    l0 = 0.8
    seed = 1

    [slurm]                         # options of --scheduler slurm (see execute.py)
    partition = "short"
    walltime = "02:00:00"

A state point's directory is named from its grid and point keys in sorted order,
``l0=1_seed=2`` whatever order the file writes them in (numbers in shortest form, other
characters than letters, digits and ``.+-`` replaced by ``-``).  Folders that an earlier
version named in the file's key order are still found (see
:func:`verticalization.sweeps.layout.locate`).  A key that no configuration knows is an error
of the file; a value a parameter does not allow makes only that point fail.
"""

from __future__ import annotations

import itertools
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..config import RUN_DEFAULTS, RunConfig, check_config, duration, resolve
from ..errors import ConfigError, did_you_mean
from ..params import ModelParams

__all__ = ["SweepSpec", "load_sweep", "parse_sweep", "point_name", "SLURM_KEYS"]

_TOP = ("preset", "params", "run", "derived", "grid", "points", "slurm")
_RUN_KEYS = tuple(k for k in RUN_DEFAULTS if k != "out")
_DURATIONS = ("t_end", "frame_interval", "checkpoint_every", "checkpoint_wall", "log_interval")
#: Keys of the ``[slurm]`` table (each also a ``sweep`` flag).
SLURM_KEYS = ("partition", "account", "walltime", "memory", "cores", "jobs", "job_extra",
              "interface", "python", "local_directory", "log_directory")


def _valid_keys() -> list[str]:
    return ["preset", *_RUN_KEYS, *ModelParams.__dataclass_fields__, "division_length"]


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file.

    ``base`` is the checked run configuration (:func:`~verticalization.config.check_config`),
    ``points`` the state points as ``(name, {key: value})`` in order, ``slurm`` the
    ``[slurm]`` table and ``source`` the file's text (stored in the manifest).
    """

    base: dict[str, Any]
    points: list[tuple[str, dict[str, Any]]]
    slurm: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    def resolve(self, values: Mapping[str, Any], out: str | Path) -> RunConfig:
        """The :class:`RunConfig` of one state point, writing to ``out``.

        Raises ConfigError (one line naming the parameter) for a value not allowed."""
        run: dict[str, Any] = {"out": str(out)}
        params: dict[str, Any] = {}
        preset = None
        for key, value in values.items():
            if key == "preset":
                preset = value
            elif key in _DURATIONS:
                run[key] = duration(value, key, key == "log_interval")
            elif key == "seed":
                if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                    raise ConfigError(f"seed={value!r} is not allowed: use an integer >= 0")
                run[key] = value
            else:
                params[key] = value
        return resolve(self.base, preset=preset, overrides=params, run=run)


def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, int):
        text = str(value)
    elif isinstance(value, float):
        text = f"{value:g}" if float(f"{value:g}") == value else repr(value)
    else:
        text = str(value)
    return re.sub(r"[^A-Za-z0-9.+\-]", "-", text)


def point_name(values: Mapping[str, Any]) -> str:
    """Directory name of a state point: ``key=value`` joined by ``_``, keys sorted (so that
    the order in which a sweep file writes its keys does not change the name)."""
    return "_".join(f"{k}={_fmt(values[k])}" for k in sorted(values)) or "base"


def _values(key: str, value: Any, where: str) -> list[Any]:
    if isinstance(value, str):
        m = re.fullmatch(r"\s*(-?\d+)\s*\.\.\s*(-?\d+)\s*", value)
        if m:
            lo, hi = int(m.group(1)), int(m.group(2))
            if hi < lo:
                raise ConfigError(f"{where}: [grid] {key} = {value!r} is an empty range: write "
                                  f"\"a..b\" with a <= b")
            return list(range(lo, hi + 1))
        return [value]
    if isinstance(value, list):
        if not value:
            raise ConfigError(f"{where}: [grid] {key} is an empty list: give at least one value")
        for v in value:
            if isinstance(v, (list, Mapping)):
                raise ConfigError(f"{where}: [grid] {key} holds {v!r}: values must be numbers, "
                                  f"booleans or strings")
        return list(value)
    if isinstance(value, Mapping):
        raise ConfigError(f"{where}: [grid] {key} must be a value, a list or \"a..b\"")
    return [value]


def _check_key(key: str, where: str, table: str) -> None:
    valid = _valid_keys()
    if key == "out":
        raise ConfigError(f"{where}: [{table}] out cannot vary: the sweep names each point's "
                          f"file itself (DIR/<point>/run.h5)")
    if key not in valid:
        raise ConfigError(f"{where}: unknown parameter {key!r}{did_you_mean(key, valid, 0.5)} "
                          f"in [{table}] (allowed: preset, the [run] options but out, and the "
                          f"model parameters of `verticalization params`)")


def parse_sweep(data: Mapping[str, Any], where: str = "sweep file",
                source: str = "") -> SweepSpec:
    """Check a parsed sweep mapping and expand its grid into state points."""
    for key in data:
        if key not in _TOP:
            raise ConfigError(f"{where}: unknown key {key!r}{did_you_mean(key, _TOP, 0.5)} "
                              f"(allowed: preset, [params], [run], [derived], [grid], "
                              f"[[points]], [slurm])")
    base = check_config({k: data[k] for k in ("preset", "params", "run", "derived")
                         if k in data}, where)
    if "out" in base["run"]:
        raise ConfigError(f"{where}: [run] out is not used in a sweep: each point writes "
                          f"DIR/<point>/run.h5 under --out DIR")
    grid = data.get("grid", {})
    if not isinstance(grid, Mapping):
        raise ConfigError(f"{where}: grid must be a table ([grid])")
    explicit = data.get("points", [])
    if not isinstance(explicit, list) or not all(isinstance(p, Mapping) for p in explicit):
        raise ConfigError(f"{where}: points must be an array of tables ([[points]])")
    axes = []
    for key, value in grid.items():
        _check_key(key, where, "grid")
        axes.append((key, _values(key, value, where)))
    points: list[dict[str, Any]] = []
    if axes:
        for combo in itertools.product(*(vals for _, vals in axes)):
            points.append(dict(zip((k for k, _ in axes), combo)))
    for i, p in enumerate(explicit):
        for key, value in p.items():
            _check_key(key, where, "points")
            if isinstance(value, (list, Mapping)):
                raise ConfigError(f"{where}: [[points]] #{i + 1} {key} = {value!r}: a point "
                                  f"takes one value per parameter")
        points.append(dict(p))
    if not points:
        points = [{}]
    named: list[tuple[str, dict[str, Any]]] = []
    seen: dict[str, dict[str, Any]] = {}
    for p in points:
        name = point_name(p)
        if name in seen:
            if seen[name] == p:
                continue
            raise ConfigError(f"{where}: state points {seen[name]} and {p} get the same "
                              f"directory name {name!r}: write their values differently")
        seen[name] = p
        named.append((name, p))
    slurm = data.get("slurm", {})
    if not isinstance(slurm, Mapping):
        raise ConfigError(f"{where}: slurm must be a table ([slurm])")
    for key in slurm:
        if key not in SLURM_KEYS:
            raise ConfigError(f"{where}: unknown key {key!r}{did_you_mean(key, SLURM_KEYS, 0.5)}"
                              f" in [slurm] (allowed: {', '.join(SLURM_KEYS)})")
    return SweepSpec(base=base, points=named, slurm=dict(slurm), source=source)


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep file (see the module docstring)."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"sweep file {p} does not exist" if not p.exists() else
                          f"sweep file {p} is a directory, not a TOML file")
    try:
        text = p.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"sweep file {p} is not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read sweep file {p}: {exc}") from None
    return parse_sweep(data, str(p), text)

