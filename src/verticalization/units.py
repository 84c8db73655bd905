"""Parsing of quantities with units given on the command line or in files."""

from __future__ import annotations

import math
import re

from .errors import ConfigError

__all__ = ["parse_duration"]

_TIME_UNITS = {"s": 1.0, "sec": 1.0, "min": 60.0, "m": 60.0, "h": 3600.0, "hr": 3600.0}
_PATTERN = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z]*)\s*$")


def parse_duration(text: str | float, name: str = "duration") -> float:
    """Seconds in ``text``: a number with a unit s, min or h (e.g. ``6h``, ``90min``).

    A bare number is refused, so that no run silently lasts 6 s instead of 6 h.
    """
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value = float(text)
    else:
        match = _PATTERN.match(str(text))
        if not match or not match.group(2):
            raise ConfigError(f"{name}={text!r} needs a number and a unit: s, min or h "
                              f"(e.g. 6h, 90min, 30s)")
        unit = match.group(2).lower()
        if unit not in _TIME_UNITS:
            raise ConfigError(f"{name}={text!r} has an unknown unit {unit!r}: allowed s, min, h")
        value = float(match.group(1)) * _TIME_UNITS[unit]
    if not math.isfinite(value) or value <= 0:
        raise ConfigError(f"{name}={text!r} must be a positive, finite duration")
    return value
