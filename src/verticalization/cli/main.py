"""Entry point of the ``verticalization`` command.

Every subcommand lives in its own module and is registered here.  Errors of
the package (:class:`~verticalization.errors.VerticalizationError`) become one
line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import sys

import click

from ..errors import VerticalizationError
from ._common import FullSummaries


class _Group(FullSummaries, click.Group):
    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except VerticalizationError as exc:
            click.echo(f"error: {exc}", err=True)
            sys.exit(2)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="verticalization")
def cli() -> None:
    """Grow, measure and model verticalizing bacterial biofilms."""


def _register() -> None:
    from importlib import import_module

    for name in ("run", "info", "continuum", "theory", "analyze", "params", "render", "movie",
                 "export", "importer", "sweep", "figure", "reproduce"):
        try:
            module = import_module(f"verticalization.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"verticalization.cli.{name}":
                continue
            raise
        cli.add_command(module.command)


_register()


def main() -> None:  # pragma: no cover - thin wrapper
    cli()
