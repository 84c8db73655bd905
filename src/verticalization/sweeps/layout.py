"""The sweep directory: one folder per state point and a manifest, readable without the package.

::

    DIR/
      manifest.json          every state point: name, params (its grid/point values), path
      sweep.log              status lines of every sweep session (appended)
      l0=1_seed=1/
        point.json           resolved parameters, status, error, wall time, package version
        run.h5               its trajectory
      l0=1_seed=2/ ...

``point.json`` holds ``name``, ``params`` (the point's own values), ``resolved`` (preset,
every model parameter, the run table), ``status`` (pending, running, done, failed),
``error`` (None or one line), ``wall_time`` [s] (of the session that finished it),
``version``, ``host`` and ``pid`` (of the process running it), ``started`` and
``finished`` (ISO 8601, UTC).  Files are replaced atomically (written beside, then
renamed), so a reader never sees half a record.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import socket
from pathlib import Path
from typing import Any

from ..errors import ConfigError

__all__ = ["STATUSES", "TRAJECTORY", "read_point", "running_here", "write_point", "read_manifest",
           "update_manifest", "sweep_status", "trajectories", "is_sweep_dir", "now"]

STATUSES = ("done", "running", "pending", "failed")
TRAJECTORY = "run.h5"
MANIFEST = "manifest.json"
POINT = "point.json"
FORMAT = "verticalization-sweep"


def now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _write_json(path: Path, data: Any) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def read_point(point_dir: str | os.PathLike) -> dict[str, Any] | None:
    """The record of a point directory, or None if it has none (or an unreadable one)."""
    path = Path(point_dir) / POINT
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def write_point(point_dir: str | os.PathLike, **changes: Any) -> dict[str, Any]:
    """Update (or create) the record of a point directory; returns the new record."""
    d = Path(point_dir)
    record = read_point(d) or {}
    record.update(changes)
    _write_json(d / POINT, record)
    return record


def is_sweep_dir(path: str | os.PathLike) -> bool:
    return (Path(path) / MANIFEST).is_file()


def read_manifest(directory: str | os.PathLike) -> dict[str, Any]:
    path = Path(directory) / MANIFEST
    if not Path(directory).is_dir():
        raise ConfigError(f"sweep directory {directory} does not exist")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{directory} is not a sweep directory: it has no {MANIFEST} "
                          f"(make one with `verticalization sweep SWEEP.toml --out "
                          f"{directory}`)") from None
    except (OSError, ValueError) as exc:
        raise ConfigError(f"cannot read {path}: {exc}") from None
    if data.get("format") != FORMAT:
        raise ConfigError(f"{path} is not a sweep manifest (format {data.get('format')!r})")
    return data


def update_manifest(directory: Path, points: list[tuple[str, dict[str, Any]]], source: str,
                    version: str) -> dict[str, Any]:
    """Add ``points`` (and the sweep file's text) to the manifest, keeping earlier points:
    several sweeps (e.g. the figures of ``reproduce``) may share one directory."""
    try:
        data = read_manifest(directory)
    except ConfigError:
        if (directory / MANIFEST).exists():
            raise
        data = {"format": FORMAT, "format_version": 1, "created": now(), "points": [],
                "sweep_files": []}
    known = {p["name"] for p in data["points"]}
    for name, params in points:
        if name not in known:
            data["points"].append({"name": name, "params": params,
                                   "path": f"{name}/{TRAJECTORY}"})
            known.add(name)
    if source and source not in data["sweep_files"]:
        data["sweep_files"].append(source)
    data["version"] = version
    data["updated"] = now()
    _write_json(directory / MANIFEST, data)
    return data


def running_here(record: dict[str, Any]) -> bool:
    """Whether a "running" record's process is alive on this host (so it must not be
    started a second time)."""
    return (record.get("status") == "running" and record.get("host") == socket.gethostname()
            and isinstance(record.get("pid"), int) and record["pid"] != os.getpid()
            and _alive(record))


def _alive(record: dict[str, Any]) -> bool:
    """Whether a "running" record's process can still be running (unknown elsewhere: True)."""
    if record.get("host") != socket.gethostname() or not isinstance(record.get("pid"), int):
        return True
    try:
        os.kill(record["pid"], 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a zombie (killed, not yet reaped) is not running
        stat = Path(f"/proc/{record['pid']}/stat").read_text()
        return stat.rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def sweep_status(directory: str | os.PathLike, names: list[str] | None = None
                 ) -> dict[str, Any]:
    """``{"counts": {done, running, pending, failed}, "points": [...]}`` of a sweep directory.

    Each point: ``name``, ``params``, ``status``, ``path`` (of its trajectory, None until
    it exists), ``error``, ``wall_time`` [s].  A point recorded as running whose process
    (on this host) is gone was interrupted: it is reported as pending, with
    ``interrupted: true``; rerunning the sweep resumes it from its checkpoint.
    """
    d = Path(directory)
    data = read_manifest(d)
    counts = {s: 0 for s in STATUSES}
    out = []
    for entry in data["points"]:
        if names is not None and entry["name"] not in names:
            continue
        rec = read_point(d / entry["name"]) or {}
        status = rec.get("status", "pending")
        interrupted = status == "running" and not _alive(rec)
        if interrupted:
            status = "pending"
        traj = d / entry["name"] / TRAJECTORY
        counts[status] = counts.get(status, 0) + 1
        out.append({"name": entry["name"], "params": entry["params"], "status": status,
                    "path": str(traj) if traj.exists() else None,
                    "error": rec.get("error"), "wall_time": rec.get("wall_time"),
                    "interrupted": interrupted})
    return {"directory": str(d), "counts": counts, "points": out}


def trajectories(directory: str | os.PathLike, names: list[str] | None = None) -> list[Path]:
    """The trajectory files of a sweep's finished points (manifest order)."""
    status = sweep_status(directory, names)
    return [Path(p["path"]) for p in status["points"] if p["status"] == "done" and p["path"]]
