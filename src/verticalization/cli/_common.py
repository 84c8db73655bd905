"""Shared pieces of the command modules: one-line usage errors, output checks, choices.

Click reports a bad option (an unknown name, a value of the wrong type, a missing
argument) as a usage block of several lines.  The command classes here turn it into the
package's :class:`~verticalization.errors.ConfigError`, which the command group prints as
one line on stderr with exit status 2, like every other bad input.
"""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import ConfigError
from ..io.formats._source import check_new_file
from ..io.formats._source import choose  # noqa: F401 - re-exported for the commands

__all__ = ["OneLineCommand", "OneLineGroup", "check_output", "choose", "duration_option"]


def _one_line(ctx_name: str, exc: click.UsageError) -> ConfigError:
    text = " ".join(exc.format_message().split())
    return ConfigError(f"{ctx_name}: {text} (see --help)")


class _OneLineUsage:
    """Mixin: click usage errors raised while parsing become one-line ConfigErrors."""

    def make_context(self, info_name, args, parent=None, **extra):
        try:
            return super().make_context(info_name, args, parent=parent, **extra)
        except click.exceptions.NoArgsIsHelpError:
            raise
        except click.UsageError as exc:
            path = f"{parent.command_path} {info_name}" if parent is not None else info_name
            raise _one_line(path or "verticalization", exc) from None


class OneLineCommand(_OneLineUsage, click.Command):
    """A click command whose usage errors are one-line :class:`ConfigError`."""


class OneLineGroup(_OneLineUsage, click.Group):
    """A click group (``verticalization import``) with one-line usage errors."""

    command_class = OneLineCommand

    def resolve_command(self, ctx, args):
        try:
            return super().resolve_command(ctx, args)
        except click.UsageError as exc:
            raise _one_line(ctx.command_path, exc) from None


def check_output(path: str | Path, overwrite: bool, what: str = "output file") -> Path:
    """Refuse to replace an existing ``path`` unless ``overwrite``; check its folder exists.

    Called before any work is done, so that a refused command leaves every file as it was.
    """
    return check_new_file(path, overwrite, what, how="--overwrite")


def duration_option(text: str | None, option: str, allow_zero: bool = False) -> float | None:
    """Seconds in a duration option (``6h``, ``90min``), or None when not given."""
    if text is None:
        return None
    from ..config import duration

    return duration(text, option, allow_zero)
