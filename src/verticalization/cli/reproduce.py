"""``verticalization reproduce --size quick|paper --out DIR``: every available figure and a
report (``DIR/report.md``, ``DIR/report.html``), sharing one sweep in ``DIR/runs``.

Rerunning the same command resumes it: finished runs are kept and partial ones continue
from their checkpoints (``--checkpoint-wall`` bounds the work a kill can lose).
"""

from __future__ import annotations

import click

from ._common import OneLineCommand


@click.command("reproduce", cls=OneLineCommand)
@click.option("--size", default="quick", show_default=True,
              help="quick (minutes on 2 cores) or paper (the paper's ensemble)")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False),
              help="directory for runs/, figures/ and the report")
@click.option("--figure", "figures", multiple=True, metavar="NAME",
              help="only these figures (repeatable) [default: every available one]")
@click.option("--scheduler", default="local", show_default=True,
              help="local, slurm or a scheduler ADDRESS")
@click.option("--workers", type=int, default=None, help="local workers [default: one per core]")
@click.option("--checkpoint-wall", default=None, metavar="DURATION",
              help="wall-clock time between checkpoints of the runs, e.g. 10min")
@click.option("--quiet", is_flag=True, help="no progress output")
def command(size, out, figures, scheduler, workers, checkpoint_wall, quiet):
    """Reproduce the paper's figures and write a report."""
    if checkpoint_wall is not None:
        from ..config import duration

        duration(checkpoint_wall, "--checkpoint-wall")
    from ..figures.report import reproduce

    res = reproduce(size, out, figures=list(figures) or None, scheduler=scheduler,
                    workers=workers, checkpoint_wall=checkpoint_wall,
                    progress=False if quiet else None)
    click.echo(f"report: {res['report']} and {res['html']}", err=True)
