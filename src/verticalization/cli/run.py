"""``verticalization run``: grow a model biofilm into a trajectory file, or resume one.

A new run takes its parameters from a preset, an optional TOML file (``--config``) and
command-line overrides (``--l0``, ``--contact-law``, ``--set name=value``), in that order
of precedence (see :mod:`verticalization.config`).  Everything is validated before any
file is touched.  The resolved configuration is stored in the trajectory (its
parameters and derived values, and the full TOML text in ``meta["config"]``).

``--resume run.h5`` continues a run from its latest checkpoint with the stored
parameters and seed: frames written after the checkpoint are dropped and computed
again, and the result is bit-identical to a run that was never interrupted.
``--t-end`` extends a finished run.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from ..config import RUN_DEFAULTS, config_dict, load_config, parse_set, resolve
from ..errors import ConfigError, TrajectoryError
from ._common import OneLineCommand, duration_option


def parse_overrides(items: tuple[str, ...]) -> dict:
    """``key=value`` strings into a dict of typed parameter overrides (see ``parse_set``)."""
    return parse_set(items)


def _when(seconds: float) -> str:
    return f"{seconds / 3600.0:g} h" if seconds >= 3600.0 else f"{seconds / 60.0:g} min"


def _summary(sim, out: str) -> str:
    return json.dumps({"out": str(out), "t_end_min": sim.time / 60.0, "n_cells": sim.n_cells,
                       **sim.stats})


def _new_run(config, preset_name, l0, contact_law, overrides, run_opts, overwrite, quiet):
    from ..abm.simulation import Simulation
    from ..io import TrajectoryWriter

    cfg = resolve(load_config(config) if config else None, preset=preset_name, l0=l0,
                  contact_law=contact_law, overrides=parse_set(overrides), run=run_opts)
    out = Path(cfg.out)
    if out.is_dir():
        raise ConfigError(f"trajectory file {out} is a directory: give a file name with --out")
    if out.exists() and not overwrite:
        raise ConfigError(f"trajectory file {out} already exists: choose another --out, pass "
                          f"--overwrite to replace it, or --resume {out} to continue it")
    if not out.parent.is_dir():
        raise ConfigError(f"cannot write trajectory {out}: directory {out.parent} does not "
                          f"exist")
    sim = Simulation(cfg.params, seed=cfg.seed)
    meta = {"preset": cfg.preset, "command": " ".join(sys.argv), **config_dict(cfg),
            "config": cfg.to_toml()}
    with TrajectoryWriter(out, cfg.params, cfg.seed, meta=meta, overwrite=overwrite) as writer:
        sim.run(cfg.t_end, frame_interval=cfg.frame_interval, writer=writer,
                progress=False if quiet else None, checkpoint_interval=cfg.checkpoint_every,
                checkpoint_wall=cfg.checkpoint_wall, log_interval=cfg.log_interval)
    if not quiet:
        click.echo(_summary(sim, out), err=True)


def _resume(path: str, t_end, frame_interval, run_opts, quiet) -> None:
    from ..abm.simulation import Simulation
    from ..io import Trajectory, TrajectoryWriter

    with Trajectory(path) as traj:
        ckpt = traj.checkpoint()
        if ckpt is None:
            raise TrajectoryError(
                f"cannot resume {path}: it holds no checkpoint (the run stopped before its "
                f"first one, or the file was imported); start it again with --overwrite")
        params, seed, meta = traj.params, traj.seed, traj.meta
    time, arrays, attrs = ckpt
    if attrs.get("params") not in (None, params.to_json()) or attrs.get("seed", seed) != seed:
        raise TrajectoryError(f"cannot resume {path}: its checkpoint was written with other "
                              f"parameters or another seed than the file records")
    stored = dict(meta.get("run", {})) if isinstance(meta.get("run"), dict) else {}
    plan_end = attrs.get("t_end", stored.get("t_end"))
    plan_frame = attrs.get("frame_interval", stored.get("frame_interval"))
    end = t_end if t_end is not None else plan_end
    interval = frame_interval if frame_interval is not None else plan_frame
    if end is None or interval is None:
        raise ConfigError(f"{path} does not record its run's t_end and frame interval: give "
                          f"--t-end and --frame-interval to resume it")
    if end <= time:
        if t_end is not None:
            raise ConfigError(f"--t-end {_when(end)} is not after the checkpoint of {path} at "
                              f"{_when(time)}: give a later time to extend the run")
        click.echo(f"{path} is complete (t = {_when(time)}, its t_end): nothing to do; pass "
                   f"--t-end to extend it", err=True)
        return
    every = run_opts.get("checkpoint_every") or stored.get("checkpoint_every")
    wall = run_opts.get("checkpoint_wall") or stored.get("checkpoint_wall")
    log = next((v for v in (run_opts.get("log_interval"), stored.get("log_interval"))
                if v is not None), RUN_DEFAULTS["log_interval"])
    sim = Simulation.from_checkpoint(params, seed, arrays)
    with TrajectoryWriter.resume(path, rewind=True) as writer:
        if not quiet:
            click.echo(f"resuming {path} at t = {time / 60.0:.1f} min ({writer.n_frames} frames "
                       f"kept) to t = {end / 60.0:.1f} min", err=True)
        sim.run(end, frame_interval=interval, writer=writer, progress=False if quiet else None,
                checkpoint_interval=every, checkpoint_wall=wall, log_interval=log)
    if not quiet:
        click.echo(_summary(sim, path), err=True)


@click.command("run", cls=OneLineCommand)
@click.option("--config", "config", default=None, metavar="TOML",
              help="configuration file (preset, [params], [run]; see `verticalization params`)")
@click.option("--resume", "resume", default=None, metavar="RUN.h5",
              help="continue this trajectory from its last checkpoint (same parameters, seed)")
@click.option("--preset", "preset_name", default=None,
              help="parameter preset: paper, paper-3d or code-compat [default: paper]")
@click.option("--l0", type=float, default=None, help="birth cylinder length l0 [µm]")
@click.option("--t-end", default=None, help="simulated time to stop at (s, min, h) [default: 6h]")
@click.option("--frame-interval", default=None,
              help="simulated time between frames (s, min, h) [default: 10min]")
@click.option("--seed", type=int, default=None, help="random seed (>= 0) [default: 1]")
@click.option("--contact-law", default=None,
              help="cell-cell contact law: smooth or exact (default: the preset's, smooth)")
@click.option("--set", "overrides", multiple=True, metavar="NAME=VALUE",
              help="override any model parameter, e.g. --set eta1=1e5 (repeatable)")
@click.option("--checkpoint-every", default=None, metavar="DURATION",
              help="simulated time between checkpoints, e.g. 30min [default: every frame]")
@click.option("--checkpoint-wall", default=None, metavar="DURATION",
              help="wall-clock time between checkpoints, e.g. 15min")
@click.option("--log-interval", default=None, metavar="DURATION",
              help="time between status lines when stderr is not a terminal; 0s: one per frame "
                   "[default: 30s]")
@click.option("--out", "out", default=None, type=click.Path(),
              help="trajectory file to write [default: run.h5]")
@click.option("--overwrite", is_flag=True, help="replace an existing output file")
@click.option("--quiet", is_flag=True, help="no progress output")
@click.option("--threads", type=int, default=None, metavar="N",
              help="threads of the engine's parallel loops (results do not depend on it) "
                   "[default: NUMBA_NUM_THREADS, all cores]")
def command(config, resume, preset_name, l0, t_end, frame_interval, seed, contact_law,
            overrides, checkpoint_every, checkpoint_wall, log_interval, out, overwrite, quiet,
            threads=None):
    """Grow a biofilm from one founder cell and write its trajectory (HDF5).

    With --resume RUN.h5, continue that run from its latest checkpoint instead
    (optionally to a later --t-end); the result is bit-identical to a run that was
    never interrupted.
    """
    if threads is not None:
        from ..abm.simulation import set_threads

        set_threads(threads)
    run_opts = {
        "t_end": duration_option(t_end, "--t-end"),
        "frame_interval": duration_option(frame_interval, "--frame-interval"),
        "checkpoint_every": duration_option(checkpoint_every, "--checkpoint-every"),
        "checkpoint_wall": duration_option(checkpoint_wall, "--checkpoint-wall"),
        "log_interval": duration_option(log_interval, "--log-interval", allow_zero=True),
    }
    if seed is not None and seed < 0:
        raise ConfigError(f"--seed={seed} is not allowed: use an integer >= 0")
    if resume is not None:
        given = [name for name, value in (
            ("--config", config), ("--preset", preset_name), ("--l0", l0),
            ("--contact-law", contact_law), ("--set", overrides or None), ("--seed", seed),
            ("--out", out), ("--overwrite", overwrite or None)) if value is not None]
        if given:
            raise ConfigError(f"--resume continues {resume} with its stored parameters, seed and "
                              f"file: {', '.join(given)} cannot be combined with it")
        _resume(resume, run_opts["t_end"], run_opts["frame_interval"], run_opts, quiet)
        return
    run_opts.update(seed=seed, out=out)
    _new_run(config, preset_name, l0, contact_law, overrides, run_opts, overwrite, quiet)
