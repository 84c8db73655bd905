"""``verticalization figure NAME --runs DIR --out DIR``: one figure of the paper.

Runs (through the sweep layer, into ``--runs``) only the simulations of ``--size`` that are
missing, then writes ``NAME.pdf``, ``NAME.png``, ``NAME.csv`` and ``NAME.md`` (the paper's
quantitative statements about the figure next to ours) into ``--out``.  ``figure --list``
names every figure, and why one is not available yet.  Existing files of the figure in
``--out`` are an error unless ``--overwrite``.  See ``docs/figures.md``.
"""

from __future__ import annotations

import click

from ._common import OneLineCommand


@click.command("figure", cls=OneLineCommand)
@click.argument("name", required=False)
@click.option("--runs", "runs", type=click.Path(file_okay=False), default=None,
              help="sweep directory of the runs (missing ones are simulated into it)")
@click.option("--out", "out", type=click.Path(file_okay=False), default=None,
              help="directory for the figure, its CSV and its table")
@click.option("--size", default="quick", show_default=True,
              help="quick (minutes on 2 cores) or paper (the paper's ensemble)")
@click.option("--scheduler", default="local", show_default=True,
              help="where missing runs go: local, slurm or a scheduler ADDRESS")
@click.option("--workers", type=int, default=None, help="local workers [default: one per core]")
@click.option("--checkpoint-wall", default=None, metavar="DURATION",
              help="wall-clock time between checkpoints of the runs, e.g. 10min")
@click.option("--overwrite", is_flag=True,
              help="replace the figure's files (NAME.pdf/.png/.csv/.md) in --out")
@click.option("--list", "list_only", is_flag=True, help="list the figures and exit")
@click.option("--quiet", is_flag=True, help="no progress output")
def command(name, runs, out, size, scheduler, workers, checkpoint_wall, overwrite, list_only,
            quiet):
    """Make figure NAME of the paper (e.g. 2c) from the runs in --runs."""
    from ..errors import ConfigError
    from ..figures import FIGURES, make_figure

    if list_only or name is None:
        for key, fig in FIGURES.items():
            state = "available" if fig.available else f"not available: {fig.unavailable}"
            click.echo(f"{key:>4}  {fig.title} ({state})")
        return
    if runs is None or out is None:
        raise ConfigError("figure: give --runs DIR (the sweep directory) and --out DIR")
    if checkpoint_wall is not None:
        from ..config import duration

        duration(checkpoint_wall, "--checkpoint-wall")
    result = make_figure(name, runs, out, size, scheduler=scheduler, workers=workers,
                         progress=False if quiet else None, checkpoint_wall=checkpoint_wall,
                         overwrite=overwrite)
    click.echo(result["table"])
    for f in result["files"]:
        click.echo(f"wrote {f}", err=True)
