"""The package's exceptions.

Each carries a message that says what was expected, what was found and what to
do.  The command line turns them into one line on stderr and exit status 2.
"""

from __future__ import annotations

__all__ = ["VerticalizationError", "ConfigError", "IntegrationError", "TrajectoryError",
           "did_you_mean"]


class VerticalizationError(Exception):
    """Base class of every error the package raises on purpose."""


class ConfigError(VerticalizationError, ValueError):
    """A parameter, option or input value is invalid."""


class IntegrationError(VerticalizationError, RuntimeError):
    """The time integration could not continue (step collapse, NaN, ...)."""


class TrajectoryError(VerticalizationError, OSError):
    """A trajectory file is missing, corrupt, or of an unknown schema."""


def did_you_mean(name: object, valid, cutoff: float = 0.6) -> str:
    """``"; did you mean 'x'?"`` for the valid name nearest to ``name``, else ``""``."""
    import difflib

    near = difflib.get_close_matches(str(name), [str(v) for v in valid], n=1, cutoff=cutoff)
    return f"; did you mean {near[0]!r}?" if near else ""
