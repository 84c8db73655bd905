"""Start and resume runs from Python: the library side of ``verticalization run``.

:func:`run_config` grows a biofilm from a resolved :class:`~verticalization.config.RunConfig`
into its trajectory file; :func:`resume` continues a trajectory from its latest checkpoint
with the stored parameters and seed, bit-identically to a run that was never interrupted.
Both validate before touching any file and raise
:class:`~verticalization.errors.ConfigError` / :class:`~verticalization.errors.TrajectoryError`
with one clear line.  Pass ``progress=False`` from worker threads (no progress bar, no
signal handlers).
"""

from __future__ import annotations

import pathlib
import sys

from .config import RUN_DEFAULTS, RunConfig, config_dict
from .errors import ConfigError, TrajectoryError

__all__ = ["run_config", "resume"]


def _when(seconds: float) -> str:
    return f"{seconds / 3600.0:g} h" if seconds >= 3600.0 else f"{seconds / 60.0:g} min"


def run_config(cfg: RunConfig, *, overwrite: bool = False, progress: bool | None = None,
               meta: dict | None = None) -> pathlib.Path:
    """Start a new run from a resolved RunConfig (config.resolve); writes cfg.out; returns its path.

    ``meta`` entries are stored in the trajectory's metadata next to the resolved
    configuration (``preset``, ``params``, ``run``, ``config``: the full TOML).
    """
    from .abm.simulation import Simulation
    from .io import TrajectoryWriter

    out = pathlib.Path(cfg.out)
    if out.is_dir():
        raise ConfigError(f"trajectory file {out} is a directory: give a file name as out")
    if out.exists() and not overwrite:
        raise ConfigError(f"trajectory file {out} already exists: choose another out, pass "
                          f"overwrite to replace it, or resume it")
    if not out.parent.is_dir():
        raise ConfigError(f"cannot write trajectory {out}: directory {out.parent} does not "
                          f"exist")
    sim = Simulation(cfg.params, seed=cfg.seed)
    full = {"preset": cfg.preset, "command": " ".join(sys.argv), **(meta or {}),
            **config_dict(cfg), "config": cfg.to_toml()}
    with TrajectoryWriter(out, cfg.params, cfg.seed, meta=full, overwrite=overwrite) as writer:
        sim.run(cfg.t_end, frame_interval=cfg.frame_interval, writer=writer, progress=progress,
                checkpoint_interval=cfg.checkpoint_every, checkpoint_wall=cfg.checkpoint_wall,
                log_interval=cfg.log_interval)
    return out


def resume(path, *, t_end: float | None = None, frame_interval: float | None = None,
           checkpoint_every: float | None = None, checkpoint_wall: float | None = None,
           log_interval: float | None = None, progress: bool | None = None) -> pathlib.Path:
    """Continue from the last checkpoint, bit-identically; an already complete run is left untouched;
    TrajectoryError if there is no checkpoint."""
    from .abm.simulation import Simulation
    from .io import Trajectory, TrajectoryWriter

    path = pathlib.Path(path)
    with Trajectory(path) as traj:
        ckpt = traj.checkpoint()
        if ckpt is None:
            raise TrajectoryError(
                f"cannot resume {path}: it holds no checkpoint (the run stopped before its "
                f"first one, or the file was imported); start it again with overwrite")
        params, seed, meta = traj.params, traj.seed, traj.meta
    time, arrays, attrs = ckpt
    if attrs.get("params") not in (None, params.to_json()) or attrs.get("seed", seed) != seed:
        raise TrajectoryError(f"cannot resume {path}: its checkpoint was written with other "
                              f"parameters or another seed than the file records")
    stored = dict(meta.get("run", {})) if isinstance(meta.get("run"), dict) else {}
    end = t_end if t_end is not None else attrs.get("t_end", stored.get("t_end"))
    interval = frame_interval if frame_interval is not None else \
        attrs.get("frame_interval", stored.get("frame_interval"))
    if end is None or interval is None:
        raise ConfigError(f"{path} does not record its run's t_end and frame interval: give "
                          f"t_end and frame_interval to resume it")
    if end <= time:
        if t_end is not None:
            raise ConfigError(f"t_end {_when(end)} is not after the checkpoint of {path} at "
                              f"{_when(time)}: give a later time to extend the run")
        return path
    every = checkpoint_every or stored.get("checkpoint_every")
    wall = checkpoint_wall or stored.get("checkpoint_wall")
    log = next((v for v in (log_interval, stored.get("log_interval")) if v is not None),
               RUN_DEFAULTS["log_interval"])
    sim = Simulation.from_checkpoint(params, seed, arrays)
    with TrajectoryWriter.resume(path, rewind=True) as writer:
        sim.run(end, frame_interval=interval, writer=writer, progress=progress,
                checkpoint_interval=every, checkpoint_wall=wall, log_interval=log)
    return path
