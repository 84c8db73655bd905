"""Run configuration: TOML files, presets and overrides merged into one validated set.

A configuration file (``verticalization run --config run.toml``) has up to four parts::

    preset = "paper"            # the base parameter set: paper, paper-3d, code-compat

    [params]                    # any ModelParams field, in the package's units
    l0 = 1.2                    # µm
    eta1 = 1e5                  # Pa s
    doubling_time = "35min"     # time-valued fields also take a duration string

    [run]                       # how to run it
    seed = 1
    t_end = "6h"                # durations need a unit: s, min or h
    frame_interval = "10min"
    checkpoint_every = "30min"  # simulated time between checkpoints (default: every frame)
    checkpoint_wall = "15min"   # wall-clock time between checkpoints
    log_interval = "30s"        # status lines when the output is not a terminal
    max_cells = 700             # stop at the first frame with this many cells (optional)
    record = "2s,10min,10min"    # per-event traces: cadence, window before, time after; "off"
    out = "run.h5"

    [derived]                   # optional, informational: what `verticalization params`
    E0 = 296.3                  # prints; a value that disagrees with [params] is an error

Precedence, lowest first: the preset, the file's ``[params]``, then the command line
(``--l0``, ``--contact-law``, ``--set name=value``); for ``[run]`` keys, the file, then the
command-line option of the same name.  Unknown keys anywhere are rejected with the nearest
valid name suggested.  Units: µm, s, pN (so Pa = pN/µm², Pa s, pN/µm), as in
:mod:`verticalization.params`.

:func:`resolve` does the merge and returns a :class:`RunConfig`; :meth:`RunConfig.to_toml`
(and :func:`params_to_toml`) writes the full resolved set back as a TOML file that
:func:`load_config` reads, so ``verticalization params ... > run.toml`` followed by
``verticalization run --config run.toml`` reproduces the same run.
"""

from __future__ import annotations

import json
import math
import os
import re
import textwrap
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping

from . import __version__
from .errors import ConfigError, did_you_mean
from .params import PRESETS, ModelParams, describe_preset, preset as make_preset
from .units import format_duration, parse_duration

__all__ = [
    "RunConfig",
    "RUN_DEFAULTS",
    "load_config",
    "parse_set",
    "resolve",
    "params_to_toml",
]

#: Defaults of the ``[run]`` table (durations in seconds; None: not used).
RUN_DEFAULTS: dict[str, Any] = {
    "seed": 1,
    "t_end": 6 * 3600.0,
    "frame_interval": 600.0,
    "checkpoint_every": None,
    "checkpoint_wall": None,
    "log_interval": 30.0,
    "max_cells": None,
    "record": "2s,10min,10min",
    "out": "run.h5",
}
_RUN_DOCS = {
    "seed": "seed of the random generator (integer >= 0)",
    "t_end": "simulated time to stop at",
    "frame_interval": "simulated time between frames",
    "checkpoint_every": "simulated time between checkpoints (unset: every frame)",
    "checkpoint_wall": "wall-clock time between checkpoints (unset: off)",
    "log_interval": "wall-clock time between status lines off a terminal (0s: every frame)",
    "max_cells": "stop at the first frame with at least this many cells (unset: no limit)",
    "record": "event recorder: 'off', or CADENCE,WINDOW,AFTER of the per-event traces "
              "(cadence 'step': every accepted step, window then in samples)",
    "out": "trajectory file to write",
}
_DURATIONS = ("t_end", "frame_interval", "checkpoint_every", "checkpoint_wall", "log_interval")
_TOP_KEYS = ("preset", "params", "run", "derived")

#: For a derived value: the primary parameter(s) that set it.
_DERIVED_FROM = {
    "E0": "stiffness (or youngs_modulus and poisson_ratio)",
    "E_cyl": "surface_stiffness_cyl",
    "E_sph": "surface_stiffness_sph",
    "sigma_cyl": "adhesion_cyl (or rest_penetration)",
    "sigma_sph": "adhesion_sph",
    "delta0": "rest_penetration",
    "division_length": "l0",
    "founder_l": "founder_length",
    "mean_growth_rate": "growth_rate (or doubling_time)",
    "noise_force": "noise",
    "noise_torque": "noise",
}


def duration(value: Any, name: str, allow_zero: bool = False) -> float:
    """Seconds in a duration (``"6h"``, ``"90min"``; a number is seconds); zero only for
    ``allow_zero`` (``log_interval``: a status line at every frame)."""
    if allow_zero and isinstance(value, str) and re.fullmatch(
            r"\s*0+(\.0*)?\s*(s|sec|min|m|h|hr)\s*", value.lower()):
        return 0.0
    if allow_zero and isinstance(value, (int, float)) and not isinstance(value, bool) \
            and value == 0:
        return 0.0
    return parse_duration(value, name)


def _suggest(name: str, valid) -> str:
    return did_you_mean(name, valid, cutoff=0.5)


def _field_unit(name: str) -> str:
    doc = ModelParams.field_docs().get(name, "")
    return doc[doc.rfind("[") + 1: doc.rfind("]")] if "[" in doc else ""


def _time_fields() -> set[str]:
    return {f.name for f in fields(ModelParams) if _field_unit(f.name) == "s"}


# --- command-line overrides ------------------------------------------------------------
def _coerce(key: str, text: str) -> Any:
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None
    try:
        return float(text)
    except ValueError:
        return text.strip()


def parse_set(items) -> dict[str, Any]:
    """``name=value`` strings (``--set``) into typed parameter overrides.

    Numbers become floats, ``true``/``false`` booleans, ``none`` None; anything else
    stays a string (a contact law, or a duration such as ``doubling_time=35min``).
    """
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set {item!r} must look like name=value (e.g. eta1=1e5)")
        key, value = (part.strip() for part in item.split("=", 1))
        if not key:
            raise ConfigError(f"--set {item!r} has no parameter name before '='")
        out[key] = _coerce(key, value)
    return out


# --- files -------------------------------------------------------------------------------
def load_config(path: str | os.PathLike) -> dict[str, Any]:
    """Read and check the structure of a configuration file.

    Returns ``{"preset": str | None, "params": dict, "run": dict, "derived": dict,
    "source": str}``
    with the ``[run]`` durations converted to seconds.  Raises
    :class:`~verticalization.errors.ConfigError` for a missing or unreadable file,
    invalid TOML, unknown tables or keys (with the nearest valid one) and values of the
    wrong type.
    """
    p = Path(path)
    if not p.exists():
        raise ConfigError(f"configuration file {p} does not exist")
    if p.is_dir():
        raise ConfigError(f"configuration file {p} is a directory, not a TOML file")
    try:
        with p.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"configuration file {p} is not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read configuration file {p}: {exc}") from None
    return check_config(data, str(p))


def check_config(data: Mapping[str, Any], where: str = "configuration") -> dict[str, Any]:
    """Validate the structure of an already parsed configuration mapping."""
    for key in data:
        if key not in _TOP_KEYS:
            raise ConfigError(f"{where}: unknown key {key!r}{_suggest(key, _TOP_KEYS)} "
                              f"(allowed: preset, [params], [run], [derived])")
    name = data.get("preset")
    if name is not None and not isinstance(name, str):
        raise ConfigError(f"{where}: preset must be a string, one of {', '.join(PRESETS)}")
    out: dict[str, Any] = {"preset": name, "source": where}
    for table in ("params", "run", "derived"):
        value = data.get(table, {})
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: {table!r} must be a table ([{table}]), "
                              f"got {type(value).__name__}")
        out[table] = dict(value)
    for key, value in out["params"].items():
        if isinstance(value, (Mapping, list)):
            raise ConfigError(f"{where}: [params] {key} must be a number, boolean or string, "
                              f"got a {type(value).__name__}")
    out["run"] = _check_run(out["run"], where)
    for key, value in out["derived"].items():
        if key not in _DERIVED_FROM:
            raise ConfigError(f"{where}: unknown derived value {key!r}"
                              f"{_suggest(key, _DERIVED_FROM)} in [derived]")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: [derived] {key} must be a number, got {value!r}")
    return out


def _check_run(run: Mapping[str, Any], where: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in run.items():
        if key not in RUN_DEFAULTS:
            raise ConfigError(f"{where}: unknown key {key!r}{_suggest(key, RUN_DEFAULTS)} in "
                              f"[run] (allowed: {', '.join(RUN_DEFAULTS)})")
        if key in _DURATIONS:
            if not isinstance(value, str):
                raise ConfigError(f"{where}: [run] {key} = {value!r} needs a unit: write it "
                                  f"as a string such as \"6h\", \"10min\" or \"30s\"")
            out[key] = duration(value, f"[run] {key}", key == "log_interval")
        elif key == "seed":
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"{where}: [run] seed = {value!r} must be an integer >= 0")
            out[key] = value
        elif key == "max_cells":
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"{where}: [run] max_cells = {value!r} must be an integer "
                                  f">= 1")
            out[key] = value
        elif key == "record":
            out[key] = _record_spec(value, f"{where}: [run] record")
        else:  # out
            if not isinstance(value, str) or not value:
                raise ConfigError(f"{where}: [run] out must be a file name, got {value!r}")
            out[key] = value
    return out


# --- merging -----------------------------------------------------------------------------
@dataclass(frozen=True)
class RunConfig:
    """A fully resolved run: the model parameters and how to run them.

    Durations are in seconds.  ``checkpoint_every`` (simulated) and ``checkpoint_wall``
    (wall clock) are None when unused; with both None a checkpoint follows every frame.
    ``max_cells`` (None: no limit) stops the run at the first frame with that many cells.
    """

    params: ModelParams
    preset: str
    seed: int
    t_end: float
    frame_interval: float
    checkpoint_every: float | None
    checkpoint_wall: float | None
    log_interval: float
    out: str
    max_cells: int | None = None
    record: str = RUN_DEFAULTS["record"]

    def run_table(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in RUN_DEFAULTS}

    def to_toml(self, header: str | None = None) -> str:
        """The resolved configuration as TOML (read back by :func:`load_config`)."""
        return params_to_toml(self.params, self.preset, run=self.run_table(), header=header)


def resolve(config: Mapping[str, Any] | None = None, *, preset: str | None = None,
            l0: float | None = None, contact_law: str | None = None,
            overrides: Mapping[str, Any] | None = None,
            run: Mapping[str, Any] | None = None) -> RunConfig:
    """Merge a configuration (from :func:`load_config`, or None) with command-line values.

    ``preset``, ``l0``, ``contact_law`` and ``overrides`` (``--set``) override the file's
    preset and ``[params]``; ``run`` (values already in seconds; None entries ignored)
    overrides its ``[run]``.  Everything is validated here, before any file is touched.
    """
    cfg = check_config({}) if config is None else config
    name = preset if preset is not None else (cfg.get("preset") or "paper")
    if name not in PRESETS:
        raise ConfigError(f"preset={name!r} is not known{_suggest(name, PRESETS)}: allowed "
                          f"{', '.join(PRESETS)}")
    changes: dict[str, Any] = dict(cfg.get("params", {}))
    if changes:
        try:
            build_params(name, changes)
        except ConfigError as exc:
            raise ConfigError(f"{cfg.get('source', 'configuration')}: [params] {exc}") from None
    changes.update(dict(overrides or {}))
    if l0 is not None:
        changes["l0"] = l0
    if contact_law is not None:
        changes["contact_law"] = contact_law
    params = build_params(name, changes)
    if cfg.get("derived"):
        _check_derived(params, cfg["derived"])
    values = dict(RUN_DEFAULTS)
    values.update(cfg.get("run", {}))
    values.update({k: v for k, v in (run or {}).items() if v is not None})
    for key in values:
        if key not in RUN_DEFAULTS:
            raise ConfigError(f"unknown run option {key!r}{_suggest(key, RUN_DEFAULTS)}")
    seed = values["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"seed={seed!r} is not allowed: use an integer >= 0")
    for key in _DURATIONS:
        if values[key] is not None:
            values[key] = duration(values[key], key, key == "log_interval")
    values["record"] = _record_spec(values["record"], "record")
    cells = values["max_cells"]
    if cells is not None and (isinstance(cells, bool) or not isinstance(cells, int) or cells < 1):
        raise ConfigError(f"max_cells={cells!r} is not allowed: use an integer >= 1")
    return RunConfig(params=params, preset=name, **values)


def _record_spec(value: Any, where: str) -> str:
    """The recorder setting in its canonical form (:class:`~.abm.recording.RecordSettings`)."""
    from .abm.recording import RecordSettings

    if isinstance(value, bool):
        value = "on" if value else "off"
    try:
        return RecordSettings.parse(value).spec()
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def build_params(name: str, changes: Mapping[str, Any]) -> ModelParams:
    """``preset(name, **changes)`` after converting duration strings and checking the
    consistency that :class:`ModelParams` leaves to the boundary (founder vs division
    length, ``code-compat``'s division length)."""
    valid = set(ModelParams.__dataclass_fields__)
    if name == "code-compat":
        valid.add("division_length")
    for key in changes:
        if key not in valid:
            raise ConfigError(f"unknown parameter {key!r}{_suggest(key, sorted(valid))}")
    out = dict(changes)
    for key in _time_fields():
        if isinstance(out.get(key), str):
            out[key] = parse_duration(out[key], key)
    div = out.get("division_length")
    if div is not None:
        if isinstance(div, bool) or not isinstance(div, (int, float)) or not math.isfinite(div):
            raise ConfigError(f"division_length={div!r} is not a finite number: allowed "
                              f"2 < division_length (cylinder length at division, in R)")
        if div <= 2.0:
            raise ConfigError(f"division_length={div!r} is out of range: allowed 2 < "
                              f"division_length [R], so that the birth length "
                              f"l0 = (division_length - 2)/2 is positive")
    params = make_preset(name, **out)
    if params.founder_l >= params.division_length:
        raise ConfigError(
            f"founder_length={params.founder_l!r} µm is out of range: allowed 0 < founder_length "
            f"< {params.division_length:g} µm, the division length 2 l0 + 2 R")
    if params.l0 >= params.division_length:  # pragma: no cover - 2 l0 + 2 R > l0 always
        raise ConfigError(f"division length {params.division_length:g} µm is below the birth "
                          f"length l0 = {params.l0:g} µm")
    return params


def _check_derived(params: ModelParams, derived: Mapping[str, Any]) -> None:
    actual = params.derived()
    for key, value in derived.items():
        want = actual[key]
        if not math.isclose(float(value), want, rel_tol=1e-9, abs_tol=1e-300):
            raise ConfigError(
                f"[derived] {key} = {value!r} disagrees with {want!r} computed from the "
                f"parameters: derived values are not settings; set {_DERIVED_FROM[key]} in "
                f"[params] instead, or delete the [derived] table")


# --- writing -----------------------------------------------------------------------------
def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _lines(rows: list[tuple[str, str]]) -> list[str]:
    width = max((len(a) for a, _ in rows), default=0)
    return [f"{a:<{width}}  # {b}" if b else a for a, b in rows]


def params_to_toml(params: ModelParams, preset_name: str = "paper",
                   run: Mapping[str, Any] | None = None, header: str | None = None) -> str:
    """The full parameter set, with units and the derived values, as a TOML document.

    Every field is written with its value and a comment giving its meaning and unit;
    fields left unset (None: the paper's derived value) appear commented out.  With
    ``run`` (a ``[run]`` table, durations in seconds) the document is a complete
    configuration for ``verticalization run --config``.
    """
    out = [f"# verticalization {__version__}: resolved parameters (preset {preset_name!r})."]
    if preset_name in PRESETS:
        out += [f"# {line}" for line in textwrap.wrap(describe_preset(preset_name, params) + ".",
                                                       88)]
    if header:
        out += [f"# {line}" for line in header.splitlines()]
    out += ["# Units: lengths µm, times s, forces pN; so moduli Pa (pN/µm²), viscosities Pa s,",
            "# adhesion energies pN/µm.  Use it with: verticalization run --config FILE.toml",
            "", f"preset = {_toml_value(preset_name)}", "", "[params]"]
    rows: list[tuple[str, str]] = []
    docs = ModelParams.field_docs()
    for f in fields(ModelParams):
        value = getattr(params, f.name)
        if value is None:
            rows.append((f"# {f.name} = (unset)", docs[f.name]))
        else:
            rows.append((f"{f.name} = {_toml_value(value)}", docs[f.name]))
    out += _lines(rows)
    if run is not None:
        out += ["", "[run]"]
        rows = []
        for key, default in RUN_DEFAULTS.items():
            value = run.get(key, default)
            if value is None:
                rows.append((f"# {key} = (unset)", _RUN_DOCS[key]))
            elif key in _DURATIONS:
                rows.append((f"{key} = {_toml_value(format_duration(float(value), 'exact'))}",
                             _RUN_DOCS[key]))
            else:
                rows.append((f"{key} = {_toml_value(value)}", _RUN_DOCS[key]))
        out += _lines(rows)
    out += ["", "[derived]",
            "# Computed from [params], for reference: editing one here does not change the",
            "# model (a value that disagrees with [params] is an error)."]
    rows = []
    for key, value in params.derived().items():
        doc = (getattr(ModelParams, key).__doc__ or "").strip().rstrip(".")
        rows.append((f"{key} = {_toml_value(value)}", doc))
    out += _lines(rows)
    return "\n".join(out) + "\n"


def config_dict(cfg: RunConfig) -> dict[str, Any]:
    """A JSON-ready description of ``cfg`` (stored in the trajectory's ``meta``)."""
    return {"preset": cfg.preset, "params": cfg.params.to_dict(),
            "run": {k: v for k, v in cfg.run_table().items()}}

