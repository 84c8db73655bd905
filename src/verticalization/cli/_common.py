"""Shared pieces of the command modules: one-line usage errors, output checks, choices.

Click reports a bad option (an unknown name, a value of the wrong type, a missing
argument) as a usage block of several lines.  The command classes here turn it into the
package's :class:`~verticalization.errors.ConfigError`, which the command group prints as
one line on stderr with exit status 2, like every other bad input.
"""

from __future__ import annotations

import inspect
from pathlib import Path

import click

from ..errors import ConfigError
from ..io.formats._source import check_input_file, check_new_dir, check_new_file
from ..io.formats._source import choose  # noqa: F401 - re-exported for the commands

__all__ = ["FullSummaries", "OneLineCommand", "OneLineGroup", "summary_line", "check_input",
           "check_output", "check_output_dir", "choose", "duration_option"]


def _one_line(ctx_name: str, exc: click.UsageError) -> ConfigError:
    text = " ".join(exc.format_message().split())
    return ConfigError(f"{ctx_name}: {text} (see --help)")


def summary_line(command: click.Command) -> str:
    """The command's one-line summary for its group's ``--help``: ``short_help``, else
    the first paragraph of its docstring, whole (click cuts it at 45-60 characters or at
    the first ". ", which broke ``Draw p_t(l) and tau_t(l) (Fig.``)."""
    if command.short_help:
        return command.short_help
    text = inspect.cleandoc(command.help or "")
    return " ".join(text.split("\n\n")[0].split())


class FullSummaries:
    """Mixin for groups: list the subcommands with :func:`summary_line` (wrapped, never
    cut mid-sentence)."""

    def format_commands(self, ctx, formatter):
        rows = []
        for name in self.list_commands(ctx):
            cmd = self.get_command(ctx, name)
            if cmd is not None and not cmd.hidden:
                rows.append((name, summary_line(cmd)))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)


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


class OneLineGroup(FullSummaries, _OneLineUsage, click.Group):
    """A click group (``verticalization import``) with one-line usage errors."""

    command_class = OneLineCommand

    def resolve_command(self, ctx, args):
        try:
            return super().resolve_command(ctx, args)
        except click.UsageError as exc:
            raise _one_line(ctx.command_path, exc) from None


def check_input(path: str | Path, what: str = "input file") -> Path:
    """Refuse a missing input ``path``: inputs are checked before outputs, so that the
    error names what is wrong (``render cells.csv`` with an old ``frame.png``)."""
    return check_input_file(path, what)


def check_output(path: str | Path, overwrite: bool, what: str = "output file") -> Path:
    """Refuse to replace an existing ``path`` unless ``overwrite``; check its folder exists.

    Called before any work is done (and after the inputs are checked), so that a refused
    command leaves every file as it was.  The one rule for outputs of every command:
    the folder an output goes into must exist; nothing but the output is created.
    """
    return check_new_file(path, overwrite, what, how="--overwrite")


def check_output_dir(path: str | Path, what: str = "output directory") -> Path:
    """The rule of :func:`check_output` for an output directory (``analyze --plots
    DIR``): DIR may be new, but its parent must exist (DIR alone is created)."""
    return check_new_dir(path, what)


def duration_option(text: str | None, option: str, allow_zero: bool = False) -> float | None:
    """Seconds in a duration option (``6h``, ``90min``), or None when not given."""
    if text is None:
        return None
    from ..config import duration

    return duration(text, option, allow_zero)
