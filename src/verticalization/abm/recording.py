"""Settings of the engine's event recorder (run-level, not model physics).

The recorder (:func:`.events.track_events`) keeps, for every cell that has not yet
reoriented, a ring buffer of trace samples and, at its in-plane force peak, the contact
record; when the cell's reorientation event fires both are committed to the ``traces``
and ``contacts`` tables (Supplementary Figs. 5 and 6).  :class:`RecordSettings` says
whether it runs and how:

* ``cadence`` [s] between samples (samples are taken at the first accepted state at or
  after each multiple of the cadence, and at every cell's birth); 0: every accepted state;
* ``window`` [s] of history kept before ``|n_z|`` first exceeds 0.25 (the ring buffer
  holds ``ceil(window / cadence) + 1`` samples; with cadence 0 give ``samples``);
  a trace that reaches back to the cell's birth is *complete*;
* ``after`` [s] of trace kept after ``|n_z|`` first exceeds 0.25.

Memory: 20 bytes per sample per cell slot (float32: time since birth, force, pressure,
torque, |n_z|), i.e. 6 kB per cell at the defaults (2 s, 10 min), plus 1 kB for the
contact record.  ``RecordSettings.parse("2s,10min,10min")`` and ``parse("off")`` read
the ``[run] record`` option of a configuration (``verticalization run --record``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError

__all__ = ["RecordSettings", "DEFAULT_RECORD", "MAX_CONTACTS"]

#: Contacts a contact record holds (more are counted in ``stats["contacts_dropped"]``).
MAX_CONTACTS = 32
#: The default of ``[run] record``.
DEFAULT_RECORD = "2s,10min,10min"


@dataclass(frozen=True)
class RecordSettings:
    """Whether and how the engine records per-event traces (module docstring)."""

    enabled: bool = True
    cadence: float = 2.0
    window: float = 600.0
    after: float = 600.0
    samples: int | None = None

    def __post_init__(self) -> None:
        for name in ("cadence", "window", "after"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v < 0:
                raise ConfigError(f"record {name}={v!r} is not allowed: use a duration >= 0 s")
        if self.samples is not None and (isinstance(self.samples, bool)
                                         or not isinstance(self.samples, int)
                                         or not 1 <= self.samples <= 10**6):
            raise ConfigError(f"record samples={self.samples!r} is not allowed: use an "
                              f"integer from 1 to 1000000")
        if self.enabled and self.cadence == 0 and self.samples is None:
            raise ConfigError("record cadence=0 (every accepted step) needs samples= (the "
                              "ring-buffer length)")
        if self.enabled and self.buffer_length > 10**6:
            raise ConfigError(f"record window={self.window:g} s at cadence={self.cadence:g} s "
                              f"needs {self.buffer_length} samples per cell: allowed up to "
                              f"1000000")

    @property
    def buffer_length(self) -> int:
        """Samples per cell in the ring buffer (1 when recording is off)."""
        if not self.enabled:
            return 1
        if self.samples is not None:
            return int(self.samples)
        return int(math.ceil(self.window / self.cadence - 1e-9)) + 1

    @classmethod
    def parse(cls, spec) -> "RecordSettings":
        """``"off"``, ``"on"`` (the defaults) or ``"CADENCE,WINDOW,AFTER"`` with duration
        strings (``"2s,10min,10min"``; ``"step,400,2min"``: every accepted step, a buffer of
        400 samples)."""
        from ..units import parse_duration

        if isinstance(spec, RecordSettings):
            return spec
        if isinstance(spec, bool):
            return cls(enabled=spec)
        if not isinstance(spec, str):
            raise ConfigError(f"record={spec!r} is not allowed: use 'off', 'on' or "
                              f"'CADENCE,WINDOW,AFTER' (e.g. '{DEFAULT_RECORD}')")
        text = spec.strip().lower()
        if text in ("off", "false", "no", "0"):
            return cls(enabled=False)
        if text in ("on", "true", "yes", "1", ""):
            return cls()
        parts = [p.strip() for p in text.split(",")]
        if len(parts) != 3:
            raise ConfigError(f"record={spec!r} is not allowed: use 'off', 'on' or "
                              f"'CADENCE,WINDOW,AFTER' (e.g. '{DEFAULT_RECORD}')")
        after = parse_duration(parts[2], "record after")
        if parts[0] == "step":
            try:
                samples = int(parts[1])
            except ValueError:
                raise ConfigError(f"record={spec!r}: with cadence 'step' the window is a "
                                  f"number of samples, got {parts[1]!r}") from None
            return cls(cadence=0.0, window=0.0, after=after, samples=samples)
        return cls(cadence=parse_duration(parts[0], "record cadence"),
                   window=parse_duration(parts[1], "record window"), after=after)

    def spec(self) -> str:
        """The string :meth:`parse` reads back."""
        if not self.enabled:
            return "off"
        if self.cadence == 0:
            return f"step,{self.buffer_length},{self.after:g}s"
        if self.samples is not None:
            return f"{self.cadence:g}s,{(self.samples - 1) * self.cadence:g}s,{self.after:g}s"
        return f"{self.cadence:g}s,{self.window:g}s,{self.after:g}s"

    def to_array(self):
        import numpy as np

        return np.array([1.0 if self.enabled else 0.0, self.cadence, self.window, self.after,
                         float(self.buffer_length)])

    @classmethod
    def from_array(cls, a) -> "RecordSettings":
        on, cadence, window, after, length = (float(x) for x in a)
        if on < 0.5:
            return cls(enabled=False)
        if cadence == 0:
            return cls(True, cadence, window, after, int(length))
        out = cls(True, cadence, window, after)
        return out if out.buffer_length == int(length) else \
            cls(True, cadence, window, after, int(length))
