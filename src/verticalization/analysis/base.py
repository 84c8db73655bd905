"""What every analysis object shares: the freud-style life cycle and small statistics.

An analysis is configured in its constructor, ``compute(data)`` fills it and
returns ``self``, its results are read-only properties, and ``plot(ax=None)``
draws it and returns the axes::

    k = VerticalityKymograph(dr=1.0).compute(runs)
    k.fraction            # (n_t, n_r) array
    k.plot()              # matplotlib Axes

Reading a result before :meth:`compute` raises :class:`NotComputedError`,
naming the analysis and the property.  Plots use whatever matplotlib backend
is active; the command line selects Agg.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

import numpy as np

from ..errors import ConfigError, VerticalizationError

__all__ = ["Analysis", "NotComputedError", "result", "mean_sem", "linear_fit", "new_axes",
           "check_positive", "check_fraction", "check_window"]


class NotComputedError(VerticalizationError, RuntimeError):
    """A result of an analysis was read before ``compute()`` was called."""


def result(method):
    """Decorate a property getter so that it fails clearly before ``compute()``."""
    name = method.__name__

    def getter(self):
        if not self._computed:
            raise NotComputedError(f"{type(self).__name__}.{name} is not available before "
                                   f"compute(): call {type(self).__name__}(...).compute(data) "
                                   "first")
        return method(self)

    getter.__name__ = name
    getter.__doc__ = method.__doc__
    return property(getter)


class Analysis:
    """Base class: holds the computed flag and the plot helper."""

    _computed = False

    def _done(self) -> "Analysis":
        self._computed = True
        return self

    def _require(self) -> None:
        if not self._computed:
            raise NotComputedError(f"{type(self).__name__} has not been computed: call "
                                   "compute(data) first")

    def __repr__(self) -> str:
        state = "computed" if self._computed else "not computed"
        return f"<{type(self).__name__} ({state})>"


def new_axes(ax=None, figsize: tuple[float, float] = (4.2, 3.4)):
    """``ax`` itself, or the axes of a new figure."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    return ax


def mean_sem(values: Iterable[float]) -> tuple[float, float, int]:
    """Mean, standard error of the mean (``std(ddof=1)/sqrt(n)``) and n of the finite values.

    The SEM is NaN for fewer than two values, the mean NaN for none.
    """
    v = np.asarray([x for x in values if x is not None], dtype=np.float64)
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return math.nan, math.nan, 0
    mean = float(v.mean())
    sem = float(v.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
    return mean, sem, n


def linear_fit(x, y, w=None) -> tuple[float, float, float, float]:
    """Least-squares line ``y = a + b x``: ``(b, a, se_b, se_a)``.

    The standard errors are the usual OLS ones, ``se_b = sqrt(s² / Sxx)`` with
    ``s² = SSR / (n - 2)`` (weighted: with weights ``w``, s² from the weighted
    residuals).  Fewer than two distinct x give NaNs; exactly two points give
    the line with NaN errors.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    w = np.ones_like(x) if w is None else np.asarray(w, dtype=np.float64)
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(w) & (w > 0)
    x, y, w = x[ok], y[ok], w[ok]
    n = x.size
    if n < 2 or np.ptp(x) == 0.0:
        return math.nan, math.nan, math.nan, math.nan
    w = w * (n / w.sum())  # relative weights, summing to n
    xm, ym = (w * x).sum() / n, (w * y).sum() / n
    sxx = (w * (x - xm) ** 2).sum()
    b = (w * (x - xm) * (y - ym)).sum() / sxx
    a = ym - b * xm
    if n < 3:
        return float(b), float(a), math.nan, math.nan
    s2 = (w * (y - a - b * x) ** 2).sum() / (n - 2)
    return float(b), float(a), math.sqrt(s2 / sxx), math.sqrt(s2 * (1.0 / n + xm**2 / sxx))


def check_positive(name: str, value: Any, unit: str = "", allow_none: bool = False) -> Any:
    """``value`` if it is a positive finite number (or None when allowed)."""
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value) or value <= 0:
        suffix = f" [{unit}]" if unit else ""
        raise ConfigError(f"{name}={value!r} must be a positive number{suffix}")
    return float(value)


def check_fraction(name: str, value: Any) -> float:
    """``value`` if it lies in (0, 1)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not 0.0 < value < 1.0:
        raise ConfigError(f"{name}={value!r} must lie strictly between 0 and 1")
    return float(value)


def check_window(name: str, window: Any) -> tuple[float, float] | None:
    """A time window ``(t0, t1)`` [s] with ``t0 < t1``, or None."""
    if window is None:
        return None
    try:
        t0, t1 = (float(v) for v in window)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}={window!r} must be a pair (t_start, t_end) in seconds") \
            from None
    if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
        raise ConfigError(f"{name}={window!r} must satisfy t_start < t_end (seconds)")
    return t0, t1
