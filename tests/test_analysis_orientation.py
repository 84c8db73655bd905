"""Orientation analyses and the space-time verticality map (Fig. 1c,d) on planted data."""

from __future__ import annotations

import math

import numpy as np
import pytest

from test_analysis_synthetic import R, cells_on_ring, merge, run_from, step_colony
from verticalization.analysis.base import NotComputedError
from verticalization.analysis.cells import is_vertical, verticality
from verticalization.analysis.kymograph import VerticalityKymograph
from verticalization.analysis.orientation import (OrientationDistribution, Verticalization,
                                                  onset_time)
from verticalization.errors import ConfigError


def test_verticality_ignores_the_sign_of_the_director():
    n = np.array([[0.0, 0.6, 0.8], [0.0, -0.6, -0.8], [1.0, 0.0, 0.0], [0.0, 0.0, -2.0]])
    assert np.allclose(verticality(n), [0.8, 0.8, 0.0, 1.0])
    assert is_vertical(n).tolist() == [True, True, False, True]
    assert is_vertical(n, threshold=0.9).tolist() == [False, False, False, True]


def test_onset_requires_persistence():
    t = np.arange(10) * 600.0
    n = np.array([0, 3, 0, 0, 1, 3, 4, 6, 9, 12])  # a transient at frame 1
    assert onset_time(t, n, 3) == t[5]
    assert onset_time(t, n, 1) == t[4]
    assert math.isnan(onset_time(t, np.array([0, 0, 5, 5, 5, 5, 5, 5, 5, 2]), 3))


def _tilted_frame(nz_values):
    nz = np.asarray(nz_values, dtype=float)
    d = np.stack([np.sqrt(1 - nz**2), np.zeros_like(nz), nz], axis=1)
    pos = np.zeros((nz.size, 3))
    pos[:, 0] = np.arange(nz.size) * 3.0
    pos[:, 2] = R - 0.03 + 0.5 * 1.5 * nz
    return {"position": pos, "director": d, "length": np.full(nz.size, 1.5)}


def test_orientation_distribution_of_known_verticalities():
    nz = [0.01, 0.02, 0.03, 0.12, 0.51, 0.97, 0.98, 0.99]
    run = run_from([0.0, 18000.0], [_tilted_frame([0.0]), _tilted_frame(nz)])
    dist = OrientationDistribution(time=18000.0, bins=10).compute(run)
    assert dist.n_cells == len(nz)
    assert dist.counts.tolist() == [3, 1, 0, 0, 0, 1, 0, 0, 0, 3]
    assert np.sum(dist.density * np.diff(dist.bin_edges)) == pytest.approx(1.0)
    assert dist.vertical_fraction == pytest.approx(4 / 8)
    assert dist.frame_times.tolist() == [18000.0]
    ax = dist.plot()
    assert ax.get_xlabel().startswith("verticality")


def test_results_fail_clearly_before_compute():
    with pytest.raises(NotComputedError, match="compute"):
        _ = OrientationDistribution().density
    with pytest.raises(NotComputedError):
        VerticalityKymograph().plot()
    with pytest.raises(ConfigError):
        OrientationDistribution(bins=1)
    with pytest.raises(ConfigError):
        Verticalization(min_vertical=0)


def _planted_run(speed_um_per_frame: float, start: int, n_frames: int = 12, r2: int = 12):
    """Vertical core of radius speed * (frame - start) (whole µm), horizontal up to r2."""
    frames = []
    for k in range(n_frames):
        r1 = int(max(0, speed_um_per_frame * (k - start)))
        frame, _ = step_colony(0.5, 0.3, min(r1, r2), r2, phase=0.37 * k)
        frames.append(frame)
    return run_from(np.arange(n_frames) * 600.0, frames)


def test_planted_kymograph_fractions_onset_and_empty_bins():
    run = _planted_run(1.0, start=4)
    k = VerticalityKymograph(dr=1.0, r_max=15.0).compute(run)
    frac = k.fraction
    assert frac.shape == (12, 15)
    for i in range(12):
        r1 = max(0, i - 4)
        assert np.all(frac[i, :r1] == 1.0)
        occupied = np.isfinite(frac[i, :12])
        assert np.all(frac[i, r1:12][occupied[r1:]] == 0.0)
        assert np.all(np.isnan(frac[i, 12:]))          # beyond the colony: empty
    # Onset: first frame with >= 3 vertical cells in every later frame (r1 = 1 holds 2
    # cells at density 0.5, r1 = 2 holds 2 + 5 = 7).
    assert k.onset_time == pytest.approx(6 * 600.0)
    assert np.all(k.edge_radius > 10.0) and np.all(k.edge_radius < 13.0)
    ax = k.plot()
    assert "time" in ax.get_ylabel() and "radius" in ax.get_xlabel()


def test_kymograph_averages_runs_where_they_have_cells():
    a = _planted_run(1.0, start=4)
    b = _planted_run(1.0, start=8)
    k = VerticalityKymograph(dr=1.0, r_max=12.0).compute([a, b])
    # frame 6: run a has a 2-µm vertical core, run b none -> 0.5 in the core
    assert k.fraction[6, 0] == pytest.approx(0.5)
    assert k.run_fractions.shape == (2, 12, 12)
    assert k.onset_times.tolist() == [6 * 600.0, 10 * 600.0]
    assert k.onset_time == pytest.approx(8 * 600.0)


def test_kymograph_uses_the_colony_centre_and_surface_cells_only():
    ring = cells_on_ring(20, 3.5, False, 1.5, centre=(40.0, -7.0))
    core = cells_on_ring(6, 0.5, True, 1.5, centre=(40.0, -7.0))
    detached = cells_on_ring(4, 1.5, True, 1.5, centre=(40.0, -7.0))
    detached["position"][:, 2] += 5.0  # far above the surface: not a surface cell
    run = run_from([0.0], [merge([ring, core, detached])])
    k = VerticalityKymograph(dr=1.0, r_max=5.0, time_bin=600.0).compute(run)
    assert k.fraction[0, 0] == 1.0 and k.fraction[0, 3] == 0.0
    assert np.isnan(k.fraction[0, 1])   # only the detached cells lie there
    assert k.counts[0].sum() == 26
