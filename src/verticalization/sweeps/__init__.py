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
from pathlib import Path
from typing import Any, Mapping

from ..errors import ConfigError
from .layout import (STATUSES, TRAJECTORY, is_sweep_dir, read_point, running_here,
                     sweep_status, trajectories, update_manifest, write_point)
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


def _prepare(spec: SweepSpec, directory: Path, retry_failed: bool):
    """Write the manifest and each point's record; returns (jobs, counts, notes: (point, line for the log))."""
    from .. import __version__
    from ..config import config_dict

    directory.mkdir(parents=True, exist_ok=True)
    update_manifest(directory, spec.points, spec.source, __version__)
    jobs, notes = [], []
    counts = {s: 0 for s in STATUSES}
    for name, values in spec.points:
        d = directory / name
        d.mkdir(exist_ok=True)
        rec = read_point(d) or {}
        try:
            cfg = spec.resolve(values, d / TRAJECTORY)
        except ConfigError as exc:
            write_point(d, name=name, params=values, status="failed", error=str(exc),
                        resolved=None, version=__version__, wall_time=None)
            counts["failed"] += 1
            notes.append((name, str(exc)))
            continue
        status = rec.get("status")
        if status == "done" and (d / TRAJECTORY).exists():
            old = rec.get("resolved") or {}
            new = config_dict(cfg)
            if (old.get("params"), (old.get("run") or {}).get("seed")) != \
                    (new["params"], new["run"]["seed"]):
                err = (f"{d} holds a finished run of other parameters than this sweep file "
                       f"gives the point {name} (was the sweep file changed?): move it away "
                       f"or use another --out")
                notes.append((name, err))
                counts["failed"] += 1
                continue
            counts["done"] += 1
            continue
        if status == "failed" and not retry_failed:
            counts["failed"] += 1
            continue
        if running_here(rec):  # another sweep on this machine is running it now
            counts["running"] += 1
            notes.append((name, f"is being run by process {rec['pid']} (another sweep of "
                                  f"this directory): not started a second time"))
            continue
        write_point(d, name=name, params=values, status="pending", error=None,
                    resolved=config_dict(cfg), version=__version__,
                    wall_time=rec.get("wall_time"))
        counts["pending"] += 1
        jobs.append((name, cfg))
    return jobs, counts, notes


def run_sweep(spec, out: str | os.PathLike, *, scheduler: str = "local",
              workers: int | None = None, slurm: Mapping[str, Any] | None = None,
              retry_failed: bool = False, progress: bool | None = None,
              log_interval: float = 30.0) -> dict[str, Any]:
    """Run every missing state point of ``spec`` under ``out``; returns :func:`sweep_status`.

    ``spec``: a sweep file path, a parsed mapping or a :class:`SweepSpec`.  Finished points
    are skipped, partial ones resumed (bit-identically), failed ones retried only with
    ``retry_failed``.  ``slurm`` overrides the file's ``[slurm]`` table.
    """
    from .execute import execute

    s = _spec(spec)
    directory = Path(out).absolute()
    if directory.exists() and not directory.is_dir():
        raise ConfigError(f"--out {directory} is a file: give a directory for the sweep")
    jobs, counts, notes = _prepare(s, directory, retry_failed)
    if notes:
        from .layout import now

        with (directory / "sweep.log").open("a", encoding="utf-8") as fh:
            for name, err in notes:
                fh.write(f"{now()} sweep: {name} "
                         f"{err if err.startswith('is being run') else 'failed: ' + err}\n")
    options = {"log_directory": str(directory / "slurm-logs"), **s.slurm,
               **{k: v for k, v in (slurm or {}).items() if v not in (None, [], ())}}
    if jobs:
        execute(directory, jobs, counts, len(s.points), scheduler=scheduler, workers=workers,
                slurm=options, progress=progress, log_interval=log_interval)
    return sweep_status(directory, [name for name, _ in s.points])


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
          progress: bool | None = None, **slurm: Any):
    """Run a sweep (see :func:`run_sweep`) and return its table (:func:`sweep_table`).

    Keyword arguments beyond these are ``[slurm]`` options (``partition``, ``walltime``...).
    """
    status = run_sweep(spec, out, scheduler=scheduler, workers=workers, slurm=slurm,
                       retry_failed=retry_failed, progress=progress)
    return sweep_table(status)
