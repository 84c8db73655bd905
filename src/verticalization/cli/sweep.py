"""``verticalization sweep SWEEP.toml --out DIR`` and ``verticalization sweep status DIR``.

A sweep file is a run configuration plus a ``[grid]`` of values and optional
``[[points]]`` (see :mod:`verticalization.sweeps.spec` and ``docs/sweep.md``).  Every
state point runs in its own folder of DIR; rerunning the same command resumes the sweep
(finished points skipped, partial ones continued bit-identically, failed ones retried
with ``--retry-failed``).  A point that another sweep holds (its ``lock.json``) or that a
live worker runs is left to it; ``--steal-locks`` takes over those of other hosts.  The exit status is 0 when no point failed (points another
process is running are counted and left to it), 1 when some failed (each listed with its
error), 2 for bad input.
"""

from __future__ import annotations

import json
import sys

import click

from ._common import OneLineCommand, OneLineGroup, duration_option


class _SweepGroup(OneLineGroup):
    """``sweep FILE ...`` runs a sweep; ``sweep status DIR`` reports one."""

    def parse_args(self, ctx, args):
        if args and args[0] not in self.commands and args[0] not in ("-h", "--help"):
            args = ["run", *args]
        return super().parse_args(ctx, args)


@click.group("sweep", cls=_SweepGroup)
def command() -> None:
    """Run a parameter sweep (sweep SWEEP.toml --out DIR) or report one (sweep status DIR).

    Rerunning a sweep resumes it: finished runs are skipped and partial ones continue
    from their checkpoints.
    """


def _print_failures(status: dict) -> None:
    for p in status["points"]:
        if p["status"] == "failed":
            click.echo(f"failed: {p['name']}: {p['error']}", err=True)


@command.command("run", cls=OneLineCommand)
@click.argument("sweep_file", metavar="SWEEP.toml")
@click.option("--out", "out", required=True, type=click.Path(), help="sweep directory")
@click.option("--scheduler", default="local", show_default=True,
              help="local (a LocalCluster), slurm (dask-jobqueue) or a scheduler ADDRESS")
@click.option("--workers", type=int, default=None,
              help="local workers (single-threaded processes) [default: one per core]")
@click.option("--retry-failed", is_flag=True, help="run the failed state points again")
@click.option("--steal-locks", is_flag=True,
              help="take over the points that a sweep or worker on another host holds "
                   "(for when it is known to be gone; a live process on this host is never "
                   "overridden)")
@click.option("--partition", default=None, help="SLURM partition (#SBATCH -p)")
@click.option("--account", default=None, help="SLURM account (#SBATCH -A)")
@click.option("--walltime", default=None, help="SLURM time limit per job, HH:MM:SS")
@click.option("--memory", default=None, help="SLURM memory per job, e.g. 8GB")
@click.option("--cores", type=int, default=None,
              help="cores per SLURM job (one single-threaded worker each) [default: 1]")
@click.option("--jobs", type=int, default=None, help="SLURM jobs to keep queued")
@click.option("--job-extra", multiple=True, metavar="LINE",
              help="extra #SBATCH option, e.g. --job-extra=--qos=low (repeatable)")
@click.option("--log-interval", default="30s", show_default=True, metavar="DURATION",
              help="wall-clock time between status lines in DIR/sweep.log")
@click.option("--quiet", is_flag=True, help="no progress output")
def run_command(sweep_file, out, scheduler, workers, retry_failed, steal_locks, partition,
                account, walltime, memory, cores, jobs, job_extra, log_interval, quiet):
    """Run every missing state point of SWEEP.toml under --out DIR."""
    from ..errors import ConfigError
    from ..sweeps import load_sweep, run_sweep

    if workers is not None and workers < 1:
        raise ConfigError(f"--workers={workers} is not allowed: use an integer >= 1")
    for name, value in (("--cores", cores), ("--jobs", jobs)):
        if value is not None and value < 1:
            raise ConfigError(f"{name}={value} is not allowed: use an integer >= 1")
    interval = duration_option(log_interval, "--log-interval", allow_zero=True)
    spec = load_sweep(sweep_file)
    slurm = {"partition": partition, "account": account, "walltime": walltime,
             "memory": memory, "cores": cores, "jobs": jobs, "job_extra": list(job_extra)}
    status = run_sweep(spec, out, scheduler=scheduler, workers=workers, slurm=slurm,
                       retry_failed=retry_failed, progress=False if quiet else None,
                       log_interval=interval, steal_locks=steal_locks)
    c = status["counts"]
    running = (f", {c['running']} running in another process (not started twice)"
               if c["running"] else "")
    for p in status["points"]:
        if p["status"] == "running" and p.get("locked_by"):
            click.echo(f"running elsewhere: {p['name']}: locked by the sweep "
                       f"{p['locked_by']}", err=True)
    click.echo(f"sweep {out}: {c['done']} done, {c['failed']} failed, {c['pending']} pending"
               f"{running} of {len(status['points'])} state points", err=True)
    if c["failed"]:
        _print_failures(status)
        click.echo("rerun with --retry-failed to run the failed points again", err=True)
        sys.exit(1)


@command.command("status", cls=OneLineCommand)
@click.argument("directory", metavar="DIR")
@click.option("--json", "as_json", is_flag=True, help="print the status as JSON")
def status_command(directory, as_json):
    """Report the state points of the sweep directory DIR."""
    from ..sweeps import sweep_status

    status = sweep_status(directory)
    if as_json:
        click.echo(json.dumps(status, indent=2, allow_nan=False))
        return
    c = status["counts"]
    queued = sum(1 for p in status["points"] if p.get("queued"))
    click.echo(f"{directory}: " + ", ".join(f"{c[k]} {k}" for k in c)
               + (f" ({queued} of the running queued: locked by a sweep, no worker yet)"
                  if queued else ""))
    width = max((len(p["name"]) for p in status["points"]), default=4)
    for p in status["points"]:
        wall = "" if p["wall_time"] is None else f"{p['wall_time']:8.1f} s"
        note = " (interrupted)" if p.get("interrupted") else ""
        if p.get("locked_by"):
            note += f" (locked by {p['locked_by']})"
        err = f"  {p['error']}" if p["error"] else ""
        shown = "queued" if p.get("queued") else p["status"]
        click.echo(f"{p['name']:<{width}}  {shown:<8}{wall}{note}{err}")
