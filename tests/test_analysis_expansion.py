"""Basal radius, expansion speed and aspect ratio (Fig. 4b,c) on disks of known radius."""

from __future__ import annotations

import math

import numpy as np
import pytest

from verticalization.analysis.data import RunData
from verticalization.analysis.expansion import (AspectRatio, ExpansionSpeed, aspect_ratio,
                                                basal_radius_series)
from verticalization.analysis.footprint import footprint_area

RADIUS = 0.25   # small discs, so that their union approximates a disk closely
SPACING = 0.3


def disk_frame(radius_b: float, n_vertical: int = 0) -> dict[str, np.ndarray]:
    """Disc-shaped footprints on a square lattice filling a disk of radius ``radius_b``;
    the ``n_vertical`` cells nearest the centre stand vertical."""
    m = int(math.ceil(radius_b / SPACING)) + 1
    g = np.arange(-m, m + 1) * SPACING
    x, y = np.meshgrid(g, g)
    x, y = x.ravel(), y.ravel()
    keep = np.hypot(x, y) <= radius_b - RADIUS
    x, y = x[keep], y[keep]
    n = x.size
    order = np.argsort(np.hypot(x, y))
    director = np.tile([1.0, 0.0, 0.0], (n, 1))
    director[order[:n_vertical]] = [0.0, 0.0, 1.0]
    pos = np.stack([x, y, np.full(n, RADIUS * 0.95)], axis=1)
    return {"position": pos, "director": director, "length": np.zeros(n)}


def expanding_run(speed: float, t_on: float = 3 * 3600.0, r_on: float = 6.0,
                  t_end: float = 6 * 3600.0, dt: float = 600.0) -> RunData:
    """R_B = r_on exp((t - t_on)/tau) before t_on (horizontal), r_on + speed (t - t_on) after
    (with a vertical core): speed in µm/s."""
    times = np.arange(0.0, t_end + 1e-9, dt)
    frames = []
    for t in times:
        if t < t_on:
            rb = max(r_on * math.exp((t - t_on) / 3600.0), 1.2)
            frames.append(disk_frame(rb))
        else:
            frames.append(disk_frame(r_on + speed * (t - t_on), n_vertical=10))
    return RunData(times, frames, RADIUS, name=f"disk {speed * 3600:g} um/h")


def test_basal_radius_of_a_disk():
    run = RunData([0.0], [disk_frame(8.0)], RADIUS)
    rb = basal_radius_series(run)[0]
    area = footprint_area(run.frame(0)["position"], run.frame(0)["director"],
                          run.frame(0)["length"], RADIUS)
    assert rb == pytest.approx(math.sqrt(area / math.pi))
    assert rb == pytest.approx(8.0, abs=0.2)


def test_speed_of_a_disk_expanding_linearly_after_the_onset():
    c = 3.0 / 3600.0
    e = ExpansionSpeed().compute(expanding_run(c))
    assert e.window_kinds == ["onset"]
    assert e.windows[0][0] == pytest.approx(3 * 3600.0 + 1800.0)
    assert e.speeds[0] == pytest.approx(c, rel=0.02)
    assert 0 < e.speed_errors[0] < 0.02 * c
    assert e.speed_error == e.speed_errors[0]       # one run: the fit's standard error
    assert math.isnan(e.sem)
    # Fitting the whole run instead mixes in the exponential phase: a different slope.
    whole = ExpansionSpeed(window=(0.0, 6 * 3600.0)).compute(expanding_run(c))
    assert abs(whole.speeds[0] - c) > 0.05 * c


def test_mean_and_sem_over_runs():
    speeds = np.array([2.0, 3.0, 4.0]) / 3600.0
    e = ExpansionSpeed().compute([expanding_run(c) for c in speeds])
    assert e.speeds == pytest.approx(speeds, rel=0.03)
    assert e.mean_speed == pytest.approx(speeds.mean(), rel=0.03)
    expected_sem = np.std(e.speeds, ddof=1) / math.sqrt(3)
    assert e.sem == pytest.approx(expected_sem)
    assert e.speed_error == e.sem
    ax = e.plot()
    assert "R_B" in ax.get_ylabel() and "[h]" in ax.get_xlabel()


def test_run_without_verticalization_is_fitted_over_its_second_half():
    times = np.arange(0.0, 7200.0 + 1, 600.0)
    frames = [disk_frame(4.0 + 2.0 / 3600.0 * t) for t in times]
    e = ExpansionSpeed().compute(RunData(times, frames, RADIUS))
    assert e.window_kinds == ["second half"]
    assert e.speeds[0] == pytest.approx(2.0 / 3600.0, rel=0.05)


def test_aspect_ratio_of_given_volumes_and_of_cells():
    assert aspect_ratio(2.0 / 3.0 * 1000.0, 10.0) == pytest.approx(1.0)  # H = 3V/(2 R_B^2)
    run = RunData([0.0, 600.0], [disk_frame(5.0), disk_frame(6.0)], RADIUS)
    a = AspectRatio().compute(run, volumes=[np.array([100.0, 200.0])])
    rb = a.basal_radii[0]
    assert a.aspect_ratios[0] == pytest.approx(1.5 * np.array([100.0, 200.0]) / rb**3)
    assert a.heights[0] == pytest.approx(1.5 * np.array([100.0, 200.0]) / rb**2)
    cells = AspectRatio().compute(run)
    n = run.frame(0)["position"].shape[0]
    assert cells.volumes[0][0] == pytest.approx(n * 4 / 3 * math.pi * RADIUS**3)
    assert cells.plot().get_xscale() == "log"
