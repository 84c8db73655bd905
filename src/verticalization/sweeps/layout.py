"""The sweep directory: one folder per state point and a manifest, readable without the package.

::

    DIR/
      manifest.json          every state point: name, params (its grid/point values), path
      sweep.log              status lines of every sweep session (appended)
      l0=1_seed=1/
        point.json           resolved parameters, status, error, wall time, package version
        run.h5               its trajectory
        lock.json            while a sweep has the point in hand (see .locks)
        heartbeat.json       while a worker runs the point (see .locks)
      l0=1_seed=2/ ...

``point.json`` holds ``name``, ``params`` (the point's own values), ``resolved`` (preset,
every model parameter, the run table), ``status`` (pending, running, done, failed),
``error`` (None or one line), ``wall_time`` [s] (of the session that finished it),
``version``, ``host``, ``pid`` and ``pid_start`` (of the process running it),
``started`` and ``finished`` (ISO 8601, UTC).  Files are replaced atomically (written
beside, then renamed), so a reader never sees half a record.

Folder names are canonical (:func:`.spec.point_name`: keys sorted); :func:`locate` finds
the folder of a state point also where an earlier version named it in another key order,
or under another name that resolves to the same run.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import socket
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from .locks import LOCK, describe, lock_held, worker_alive

__all__ = ["STATUSES", "TRAJECTORY", "read_point", "running_elsewhere", "write_point",
           "read_manifest", "update_manifest", "sweep_status", "trajectories", "is_sweep_dir",
           "now", "locate"]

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


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def read_point(point_dir: str | os.PathLike) -> dict[str, Any] | None:
    """The record of a point directory, or None if it has none (or an unreadable one)."""
    return _read_json(Path(point_dir) / POINT)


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
    several sweeps (e.g. the figures of ``reproduce``) may share one directory, and may
    run at once (the read-modify-write holds an advisory lock of ``.manifest.lock``)."""
    with _manifest_lock(directory):
        return _update_manifest(directory, points, source, version)


@contextlib.contextmanager
def _manifest_lock(directory: Path):
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    with open(directory / ".manifest.lock", "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _update_manifest(directory: Path, points, source: str, version: str) -> dict[str, Any]:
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


def running_elsewhere(record: dict[str, Any], point_dir: Path) -> bool:
    """Whether a "running" record's worker may still be running it (so it must not be
    started a second time): alive on this host (PID and start time), or with a fresh
    heartbeat on another host (see :func:`.locks.worker_alive`).  This process's own
    records do not count."""
    if record.get("host") == socket.gethostname() and record.get("pid") == os.getpid():
        return False
    return worker_alive(record, point_dir)


def _trajectory_key(resolved: dict[str, Any] | None):
    """What a trajectory's content depends on: the preset, the model parameters, the seed,
    t_end, the frame interval and max_cells (not out or the checkpoint cadence)."""
    if not resolved:
        return None
    run = resolved.get("run") or {}
    return json.dumps([resolved.get("preset"), resolved.get("params"),
                       [run.get(k) for k in ("seed", "t_end", "frame_interval", "max_cells")]],
                      sort_keys=True, default=str)


def locate(directory: Path, points: list[tuple[str, dict[str, Any]]],
           resolved: dict[str, dict[str, Any]] | None = None) -> list[str]:
    """The folder of each state point ``(canonical name, values)`` in ``directory`` (a
    list in the order of ``points``).

    A point's folder is its canonical name, unless the directory has no such folder and
    holds the point under another name: a manifest entry whose values are the same (a
    folder named in the key order of an earlier version, ``seed=1_l0=2``), or else a
    point record whose resolved run is the same (``resolved``: canonical name -> the
    point's resolved configuration; e.g. ``t_end = "480min"`` for a folder ``t_end=8h``).
    Two points may get one folder: they are one run."""
    from .spec import point_name

    try:
        entries = read_manifest(directory)["points"]
    except ConfigError:
        entries = []
    names = {e["name"] for e in entries}
    by_values: dict[str, str] = {}
    for e in entries:
        canon = point_name(e.get("params") or {})
        if canon != e["name"] and (directory / e["name"]).is_dir():
            by_values.setdefault(canon, e["name"])
    by_run: dict[str, str] | None = None
    wanted = {n for n, _ in points}
    out = []
    for name, _ in points:
        folder = name
        if name not in names and not (directory / name).exists():
            folder = by_values.get(name, name)
            if folder == name and resolved and resolved.get(name):
                if by_run is None:  # read the records only when needed
                    by_run = {}
                    for e in entries:
                        if e["name"] in wanted or not (directory / e["name"]).is_dir():
                            continue
                        rec = read_point(directory / e["name"]) or {}
                        key = _trajectory_key(rec.get("resolved"))
                        if key is not None:
                            by_run.setdefault(key, e["name"])
                folder = by_run.get(_trajectory_key(resolved[name]), name)
        out.append(folder)
    return out


def sweep_status(directory: str | os.PathLike, names: list[str] | None = None
                 ) -> dict[str, Any]:
    """``{"counts": {done, running, pending, failed}, "points": [...]}`` of a sweep directory.

    Each point: ``name``, ``params``, ``status``, ``path`` (of its trajectory, None until
    it exists), ``error``, ``wall_time`` [s], ``interrupted`` and ``locked_by``.  A point
    recorded as running whose worker is gone (this host: its process, by PID and start
    time; another host: no heartbeat for :data:`.locks.STALE_AFTER`) was interrupted: it
    is reported as pending, with ``interrupted: true``; rerunning the sweep resumes it
    from its checkpoint.  ``locked_by`` names the sweep holding the point's lock
    (``host:pid (started ..., last heartbeat ...)``), None when there is none; a point
    not yet running whose lock is held (a live sweep of this host, or any of another
    host) is reported as running, with ``queued: true``: a sweep has it in hand but no
    worker has started it.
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
        lock = _read_json(d / entry["name"] / LOCK)
        held = lock is not None and lock_held(lock)
        interrupted = status == "running" and not worker_alive(rec, d / entry["name"])
        if interrupted:
            status = "pending"
        queued = status == "pending" and held
        if queued:  # queued or being resumed by another sweep
            status, interrupted = "running", False
        traj = d / entry["name"] / TRAJECTORY
        counts[status] = counts.get(status, 0) + 1
        out.append({"name": entry["name"], "params": entry["params"], "status": status,
                    "path": str(traj) if traj.exists() else None,
                    "error": rec.get("error"), "wall_time": rec.get("wall_time"),
                    "interrupted": interrupted, "queued": queued,
                    "locked_by": describe(lock) if lock is not None else None})
    return {"directory": str(d), "counts": counts, "points": out}


def trajectories(directory: str | os.PathLike, names: list[str] | None = None) -> list[Path]:
    """The trajectory files of a sweep's finished points (manifest order)."""
    status = sweep_status(directory, names)
    return [Path(p["path"]) for p in status["points"] if p["status"] == "done" and p["path"]]
