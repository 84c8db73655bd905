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

import os
import sys

import click

from ..config import load_config, parse_set, resolve
from ..errors import ConfigError
from ._common import OneLineCommand, duration_option


def parse_overrides(items: tuple[str, ...]) -> dict:
    """``key=value`` strings into a dict of typed parameter overrides (see ``parse_set``)."""
    return parse_set(items)


def _interrupted(exc, path) -> None:
    """Report an interrupted run and exit with 128 + the signal number (130, 143)."""
    from ..units import format_duration

    if exc.immediate:
        click.echo(f"left at once: {path} keeps its complete frames (the last at t = "
                   f"{format_duration(exc.time)}) and the checkpoint written before, if any; "
                   f"`verticalization run --resume {path}` continues from there", err=True)
        # The integrating thread may still be inside a compiled call, which would keep
        # the process alive until it returns; the file is closed, so leave now.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(exc.exit_status)
    click.echo(f"stopped: {path} has the frame at t = {format_duration(exc.time)} and a "
               f"checkpoint there; continue with `verticalization run --resume {path}`",
               err=True)
    sys.exit(exc.exit_status)


def _execute(work, path, quiet: bool) -> None:
    from ..runs import RunInterrupted, summary

    try:
        sim = work()
    except RunInterrupted as exc:
        _interrupted(exc, path)
    except KeyboardInterrupt:  # before the frame loop installed its handlers
        click.echo("interrupted before the frame loop started", err=True)
        sys.exit(130)
    if sim is not None and not quiet:
        click.echo(summary(sim, path), err=True)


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
@click.option("--max-cells", type=int, default=None, metavar="N",
              help="stop at the first frame with at least N cells (e.g. 700, the published "
                   "program's cap)")
@click.option("--record", "record", default=None, metavar="SPEC",
              help="event recorder (per-event traces and contact records): 'off', or "
                   "CADENCE,WINDOW,AFTER ('step' as cadence: every accepted step, the window "
                   "then a number of samples) [default: 2s,10min,10min]")
@click.option("--out", "out", default=None, type=click.Path(),
              help="trajectory file to write [default: run.h5]")
@click.option("--overwrite", is_flag=True, help="replace an existing output file")
@click.option("--quiet", is_flag=True, help="no progress output")
@click.option("--threads", type=int, default=None, metavar="N",
              help="threads of the engine's parallel loops (results do not depend on it) "
                   "[default: NUMBA_NUM_THREADS, all cores]")
def command(config, resume, preset_name, l0, t_end, frame_interval, seed, contact_law,
            overrides, checkpoint_every, checkpoint_wall, log_interval, max_cells, out, overwrite,
            quiet, threads=None, record=None):
    """Grow a biofilm from one founder cell and write its trajectory (HDF5).

    With --resume RUN.h5, continue that run from its latest checkpoint instead
    (optionally to a later --t-end); the result is bit-identical to a run that was
    never interrupted.

    Ctrl-C (SIGINT) or SIGTERM finishes the current frame, saves it and a checkpoint,
    and exits with status 130 (SIGINT) or 143 (SIGTERM); a second Ctrl-C a second or
    more later leaves at once.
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
    if max_cells is not None and max_cells < 1:
        raise ConfigError(f"--max-cells={max_cells} is not allowed: use an integer >= 1")
    progress = False if quiet else None
    if resume is not None:
        given = [name for name, value in (
            ("--config", config), ("--preset", preset_name), ("--l0", l0),
            ("--contact-law", contact_law), ("--set", overrides or None), ("--seed", seed),
            ("--out", out), ("--overwrite", overwrite or None), ("--record", record))
            if value is not None]
        if given:
            raise ConfigError(f"--resume continues {resume} with its stored parameters, seed and "
                              f"file: {', '.join(given)} cannot be combined with it")
        from ..runs import continue_run

        _execute(lambda: continue_run(resume, max_cells=max_cells, progress=progress,
                                      **run_opts), resume, quiet)
        return
    run_opts.update(seed=seed, out=out, max_cells=max_cells, record=record)
    cfg = resolve(load_config(config) if config else None, preset=preset_name, l0=l0,
                  contact_law=contact_law, overrides=parse_set(overrides), run=run_opts)
    from ..runs import start

    _execute(lambda: start(cfg, overwrite=overwrite, progress=progress,
                           meta={"command": " ".join(sys.argv)}), cfg.out, quiet)
