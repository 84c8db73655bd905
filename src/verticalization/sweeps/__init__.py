"""Parameter sweeps: many state points, each its own run, on a laptop or a SLURM cluster.

:func:`sweep` is the Python entry point (``verticalization sweep`` the command)::

    import verticalization as vz
    table = vz.sweep({"preset": "paper", "run": {"t_end": "3h"},
                      "grid": {"l0": [1.0, 2.0], "seed": "1..2"}}, out="runs")
    table[["l0", "seed", "status", "n_cells", "wall_time"]]

The sweep file and the directory layout are described in :mod:`.spec` and
:mod:`.layout`, execution in :mod:`.execute`, and all of it in ``docs/sweep.md``.
Importing this package is cheap: Dask and pandas load when a sweep runs.
"""

from __future__ import annotations

import os
import socket
from pathlib import Path
from typing import Any, Mapping

from ..errors import ConfigError
from .layout import (STATUSES, TRAJECTORY, is_sweep_dir, locate, read_point,
                     running_elsewhere, sweep_status, trajectories, update_manifest,
                     write_point)
from .spec import SweepSpec, load_sweep, parse_sweep

__all__ = ["sweep", "run_sweep", "SweepSpec", "load_sweep", "parse_sweep", "sweep_status",
           "trajectories", "is_sweep_dir", "sweep_table", "STATUSES"]


def _spec(spec: SweepSpec | Mapping[str, Any] | str | os.PathLike) -> SweepSpec:
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, Mapping):
        import json

        return parse_sweep(spec, "sweep", json.dumps(spec, sort_keys=True, default=str))
    return load_sweep(spec)


def _prepare(spec: SweepSpec, directory: Path, retry_failed: bool, token: str,
             session_started: str, steal_locks: bool = False):
    """Lock the points to run, write the manifest and each point's record.

    Returns ``(jobs, counts, notes, locks, folders)``: the ``(folder, RunConfig)`` to run,
    the counts over the sweep, ``(folder, line for the log)``, the held locks by folder
    and the folders of all the points (in order, each once).
    ``spec.points`` are mapped to their folders first (:func:`.layout.locate`)."""
    from .. import __version__
    from ..config import config_dict

    directory.mkdir(exist_ok=True)
    configs: dict[str, Any] = {}
    for name, values in spec.points:
        try:
            configs[name] = spec.resolve(values, directory / name / TRAJECTORY)
        except ConfigError as exc:
            configs[name] = exc
    folders = locate(directory, spec.points,
                     {n: config_dict(c) for n, c in configs.items()
                      if not isinstance(c, ConfigError)})
    points, seen = [], set()
    for (name, values), folder in zip(spec.points, folders):
        if folder not in seen:  # two points of one run (one folder): run once
            seen.add(folder)
            points.append((folder, name, values))
    update_manifest(directory, [(f, v) for f, _, v in points], spec.source, __version__)
    jobs, notes, locks = [], [], {}
    counts = {s: 0 for s in STATUSES}
    try:
        _check_points(spec, directory, points, configs, retry_failed, token, session_started,
                      steal_locks, jobs, counts, notes, locks)
    except BaseException:
        for lock in locks.values():
            lock.release()
        raise
    return jobs, counts, notes, locks, [f for f, _, _ in points]


def _check_points(spec, directory, points, configs, retry_failed, token, session_started,
                  steal_locks, jobs, counts, notes, locks) -> None:
    """The loop of :func:`_prepare` over the points (fills its lists)."""
    from .. import __version__
    from ..config import config_dict
    from .locks import acquire

    for folder, name, values in points:
        d = directory / folder
        d.mkdir(exist_ok=True)
        rec = read_point(d) or {}
        cfg = configs[name]
        if isinstance(cfg, ConfigError):
            write_point(d, name=folder, params=values, status="failed", error=str(cfg),
                        resolved=None, version=__version__, wall_time=None)
            counts["failed"] += 1
            notes.append((folder, f"failed: {cfg}"))
            continue
        if folder != name:  # found under an older name: it writes there
            cfg = spec.resolve(values, d / TRAJECTORY)
        status = rec.get("status")
        if status == "done" and (d / TRAJECTORY).exists():
            why = _other_run(rec, cfg, d, folder)
            if why:
                # recorded, so that the status, the exit code and the table say so (the
                # old run stays as it is; --retry-failed checks it again)
                write_point(d, status="failed", error=why)
                notes.append((folder, f"failed: {why}"))
                counts["failed"] += 1
                continue
            counts["done"] += 1
            continue
        if status == "failed" and not retry_failed:
            counts["failed"] += 1
            continue
        lock, holder, why = acquire(d, token, session_started, steal=steal_locks)
        if lock is None:  # another sweep has this point in hand
            counts["running"] += 1
            notes.append((folder, why))
            continue
        if why:
            notes.append((folder, why))
        rec = read_point(d) or {}  # as it is now that the point is ours
        if rec.get("status") == "done" and (d / TRAJECTORY).exists():
            lock.release()  # finished by another sweep meanwhile
            counts["done"] += 1
            continue
        if rec.get("status") == "running" and running_elsewhere(rec, d):
            other_host = rec.get("host") != socket.gethostname()
            if not (steal_locks and other_host):
                lock.release()
                counts["running"] += 1
                where = ("on another host, heartbeat fresh" if other_host else
                         "alive on this host")
                notes.append((folder, f"is being run by the worker {rec.get('host')}:"
                                      f"{rec.get('pid')} ({where}): not started a second "
                                      f"time" + (" (if it is gone, rerun with "
                                                 "--steal-locks)" if other_host else "")))
                continue
            notes.append((folder, f"its worker {rec.get('host')}:{rec.get('pid')} on another "
                                  f"host cannot be checked from here: run again "
                                  f"(--steal-locks)"))
        locks[folder] = lock
        write_point(d, name=folder, params=values, status="pending", error=None,
                    resolved=config_dict(cfg), version=__version__,
                    wall_time=rec.get("wall_time"))
        counts["pending"] += 1
        jobs.append((folder, cfg))


def _effective(params: Any) -> Any:
    """A point record's resolved parameters as this version reads them: parameters added
    since the record was written take their defaults (which keep the old physics: a new
    parameter's default is what the model did before it existed), so a finished run is not
    taken for another because the package grew a parameter.  Records this version cannot
    read are returned as they are (and so differ)."""
    if not isinstance(params, dict):
        return params
    from ..params import ModelParams

    try:
        return ModelParams.from_dict(params).to_dict()
    except ConfigError:
        return params


def _other_run(rec: dict[str, Any], cfg, d: Path, folder: str) -> str | None:
    """Why the finished run in ``d`` is not the point's (None if it is)."""
    from ..config import config_dict

    old = rec.get("resolved") or {}
    new = config_dict(cfg)
    if (_effective(old.get("params")), (old.get("run") or {}).get("seed")) != \
            (new["params"], new["run"]["seed"]):
        return (f"{d} holds a finished run of other parameters than this sweep file "
                f"gives the point {folder} (was the sweep file changed?): move it away "
                f"or use another --out")
    return None


def run_sweep(spec, out: str | os.PathLike, *, scheduler: str = "local",
              workers: int | None = None, slurm: Mapping[str, Any] | None = None,
              retry_failed: bool = False, progress: bool | None = None,
              log_interval: float = 30.0, steal_locks: bool = False) -> dict[str, Any]:
    """Run every missing state point of ``spec`` under ``out``; returns :func:`sweep_status`.

    ``spec``: a sweep file path, a parsed mapping or a :class:`SweepSpec`.  Finished points
    are skipped, partial ones resumed (bit-identically), failed ones retried only with
    ``retry_failed``.  ``slurm`` overrides the file's ``[slurm]`` table.  Points that
    another sweep holds (its lock: see :mod:`.locks`) or that a live worker is running
    are left to it and counted as running; ``steal_locks`` takes over the locks and
    running marks of other hosts, which cannot be checked from here (a live process of
    this host is never overridden).
    """
    import uuid

    from .execute import execute

    from ..io.formats._source import check_new_dir
    from .layout import now

    s = _spec(spec)
    directory = Path(out).absolute()
    if directory.exists() and not directory.is_dir():
        raise ConfigError(f"--out {directory} is a file: give a directory for the sweep")
    # the output rule of every command: only the last directory of the path is created
    check_new_dir(directory, "sweep directory")
    token = uuid.uuid4().hex
    jobs, counts, notes, locks, folders = _prepare(s, directory, retry_failed, token, now(),
                                                   steal_locks)
    try:
        if notes:
            with (directory / "sweep.log").open("a", encoding="utf-8") as fh:
                for name, line in notes:
                    fh.write(f"{now()} sweep: {name} {line}\n")
        options = {"log_directory": str(directory / "slurm-logs"), **s.slurm,
                   **{k: v for k, v in (slurm or {}).items() if v not in (None, [], ())}}
        if jobs:
            execute(directory, jobs, counts, len(s.points), scheduler=scheduler,
                    workers=workers, slurm=options, progress=progress,
                    log_interval=log_interval, locks=locks)
    finally:
        for lock in locks.values():
            lock.release()
    return sweep_status(directory, folders)


def sweep_table(status: Mapping[str, Any]):
    """A pandas table of :func:`sweep_status`: one row per point, its parameters as columns,
    ``status``, ``error``, ``wall_time`` [s], ``path`` and, for finished runs, ``t_end``
    [s] and ``n_cells`` (of the last frame)."""
    import pandas as pd

    from ..io import Trajectory

    rows = []
    for p in status["points"]:
        row = {"point": p["name"], **p["params"], "status": p["status"], "error": p["error"],
               "wall_time": p["wall_time"], "path": p["path"], "t_end": None, "n_cells": None}
        if p["status"] == "done" and p["path"]:
            with Trajectory(p["path"]) as traj:
                row["t_end"] = float(traj.times[-1])
                row["n_cells"] = int(traj.frame(-1)["position"].shape[0])
        rows.append(row)
    return pd.DataFrame(rows)


def sweep(spec, out: str | os.PathLike, *, scheduler: str = "local",
          workers: int | None = None, retry_failed: bool = False,
          progress: bool | None = None, steal_locks: bool = False, **slurm: Any):
    """Run a sweep (see :func:`run_sweep`) and return its table (:func:`sweep_table`).

    Keyword arguments beyond these are ``[slurm]`` options (``partition``, ``walltime``...).
    """
    status = run_sweep(spec, out, scheduler=scheduler, workers=workers, slurm=slurm,
                       retry_failed=retry_failed, progress=progress,
                       steal_locks=steal_locks)
    return sweep_table(status)
