"""Optional dependencies: import on first use, with an error that says what to install."""

from __future__ import annotations

import importlib
from types import ModuleType

from ...errors import ConfigError

__all__ = ["require"]


def require(module: str, extra: str, purpose: str) -> ModuleType:
    """Import ``module`` or raise a one-line ConfigError naming the extra that provides it.

    ``purpose`` completes the sentence "... needs <package> for <purpose>".
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        top = module.split(".")[0]
        raise ConfigError(f"{purpose} needs the optional package {top!r}, which is not "
                          f"installed: pip install 'verticalization[{extra}]'") from None
