"""Durations with units: parsing what a user types and the one formatter for printing them."""

from __future__ import annotations

import math
import re

from .errors import ConfigError

__all__ = ["parse_duration", "format_duration"]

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


def format_duration(seconds: float, style: str = "text", digits: int | None = None) -> str:
    """``seconds`` as text, in one of three styles.

    ``"text"`` (messages, captions): with ``digits`` decimals in hours from 1 h up, minutes
    from 1 min, else seconds (``2.50 h``); without, in the largest unit in which the value
    has at most two decimals (``6 h``, ``2.5 h``, ``190 min``, ``12.5 s``).

    ``"exact"`` (configuration files): the largest of h, min, s in which the value is a
    whole number, else seconds, written so that :func:`parse_duration` reads back the
    same double: ``6h``, ``90min``, ``0.1s``.

    ``"clock"`` (elapsed times, ETAs): ``H:MM:SS`` rounded to the second; ``?`` when
    unknown (NaN, negative).
    """
    if style == "clock":
        if not math.isfinite(seconds) or seconds < 0:
            return "?"
        s = int(round(seconds))
        return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"
    if style == "exact":
        for unit, scale in (("h", 3600.0), ("min", 60.0)):
            if seconds >= scale and float(seconds / scale).is_integer():
                return f"{seconds / scale:g}{unit}"
        if seconds == 0:
            return "0s"
        short = f"{seconds:g}"
        return f"{short if float(short) == seconds else repr(seconds)}s"
    if style != "text":
        raise ValueError(f"style={style!r}: allowed 'text', 'exact', 'clock'")
    if not math.isfinite(seconds):
        return "?"
    units = (("h", 3600.0), ("min", 60.0), ("s", 1.0))
    if digits is None:
        # The largest unit in which the value has at most two decimals (190 min, not
        # 3.16667 h; 2.5 h), else seconds.
        for unit, scale in units:
            value = seconds / scale
            if abs(value) >= 1.0 and abs(round(value, 2) - value) <= 1e-9 * abs(value):
                return f"{round(value, 2):g} {unit}"
        return f"{seconds:g} s"
    unit, scale = next(((u, f) for u, f in units if abs(seconds) >= f), ("s", 1.0))
    return f"{seconds / scale:.{digits}f} {unit}"
