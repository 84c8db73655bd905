"""The ETA of ``verticalization run`` replayed on the recorded progress of a real run.

    python benchmarks/eta_record.py [tests/data/progress_paper_10h.csv]

At a few points of the run (by share of the wall time) the estimator sees the samples so far
and predicts the wall time left; the record gives the truth.  Prints, per point: simulated
time, cells, the wall time actually left, the estimate of
:func:`verticalization.progress.estimate_remaining` and that of the estimator it replaced
(the cost per simulated second extrapolated exponentially from the first and second halves
of the run so far), each with its ratio to the truth.  Also: the worst ratio over every
sample from 20 % and from 50 % of the wall time on, for the recent-window fractions 0.1,
0.25 (the default) and 0.5, to show how much the choice matters.

The same again with a machine-independent clock, the work ``sum N dsteps`` (cells times
accepted steps, to which the force evaluations are proportional): on a shared machine the
wall time per step and cell changes with the load of other jobs, which no estimator can
foresee; the work shows how well the model itself fits.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from verticalization.progress import estimate_remaining, read_record

DEFAULT = Path(__file__).resolve().parent.parent / "tests" / "data" / "progress_paper_10h.csv"


def previous_eta(wall, t, t_end):
    """The estimator before this change (exponential growth of the cost)."""
    t0 = t[0]
    span, left = t[-1] - t0, t_end - t[-1]
    if left <= 0:
        return 0.0
    mid_t = t0 + 0.5 * span
    j = int(np.argmin(np.abs(t - mid_t)))
    if not t0 < t[j] < t[-1]:
        return wall[-1] / span * left
    r1 = wall[j] / (t[j] - t0)
    r2 = (wall[-1] - wall[j]) / (t[-1] - t[j])
    h = max(0.0, math.log(r2 / r1) / (0.5 * span)) if r1 > 0 and r2 > 0 else 0.0
    rate = r2 * math.exp(min(h * 0.5 * (t[-1] - t[j]), 50.0))
    x = h * left
    return rate * left if x < 1e-9 else rate * math.expm1(min(x, 50.0)) / h


def load(path, clock="wall"):
    return read_record(path, clock)


def main() -> None:
    path = sys.argv[1] if len(sys.argv) > 1 else DEFAULT
    for clock in ("wall", "work"):
        table(path, clock)
        print()


def table(path, clock) -> None:
    wall, t, n = load(path, clock)
    total, t_end = wall[-1], t[-1]
    unit = "s" if clock == "wall" else "cell-steps"
    print(f"{path} with the {clock} clock: {t_end / 3600:g} h, {int(n[-1])} cells, "
          f"{total:.4g} {unit} in all")
    print(f"{clock + ' %':>7} {'t [h]':>6} {'cells':>6} {'left':>10} {'new':>10} {'ratio':>6} "
          f"{'old':>11} {'ratio':>7}")
    for share in (0.2, 0.3, 0.5, 0.63, 0.8, 0.9, 0.97):
        i = int(np.searchsorted(wall, share * total))
        left = total - wall[i]
        new = estimate_remaining(list(zip(wall[:i + 1], t[:i + 1], n[:i + 1])), t_end)
        old = previous_eta(wall[:i + 1], t[:i + 1], t_end)
        print(f"{100 * wall[i] / total:7.0f} {t[i] / 3600:6.2f} {int(n[i]):6d} {left:10.4g} "
              f"{new:10.4g} {new / left:6.2f} {old:11.4g} {old / left:7.1f}")
    print("worst ratio max(est/true, true/est) over every sample, by recent-window fraction")
    print(f"{'fraction':>8} {'from 20 %':>10} {'from 50 %':>10}")
    for fraction in (0.1, 0.25, 0.5):
        worst = {0.2: 1.0, 0.5: 1.0}
        for i in range(len(t) - 1):
            left = total - wall[i]
            if wall[i] < 0.2 * total or left < 0.001 * total:
                continue
            est = estimate_remaining(list(zip(wall[:i + 1], t[:i + 1], n[:i + 1])), t_end,
                                     fraction=fraction)
            r = max(est / left, left / est)
            for start in worst:
                if wall[i] >= start * total:
                    worst[start] = max(worst[start], r)
        print(f"{fraction:8.2f} {worst[0.2]:10.2f} {worst[0.5]:10.2f}")


if __name__ == "__main__":
    main()
