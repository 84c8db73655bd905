"""Event correlations and avalanches (Fig. 2d, Supplementary Figs. 8, 9): clusters of known
size and known temporal decay planted against a uniform background."""

from __future__ import annotations

import math

import numpy as np
import pytest

from verticalization.analysis.avalanches import (Avalanches, EventCorrelation, avalanche_labels,
                                                 rotate_about)
from verticalization.analysis.reorientation import EventSet

L_F = 3.6          # avalanche distance [µm] (the division length of l0 = 1 µm)
T_F = 120.0        # facilitation time [s]
DISK = 30.0        # colony radius [µm]
T_END = 10 * 3600.0


def _uniform_in_disk(rng, n, radius=DISK):
    r = radius * np.sqrt(rng.uniform(0, 1, n))
    phi = rng.uniform(0, 2 * np.pi, n)
    return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=1)


def _isolated(xy, t, pts, times, dist, dt):
    if not len(times):
        return True
    near = np.hypot(*(np.asarray(pts) - xy).T) < dist
    return not np.any(near & (np.abs(np.asarray(times) - t) < dt))


def planted_clusters(seed=1, sizes=(1, 2, 3, 4, 5) * 20, n_background=300):
    """Clusters (members within 0.4 µm and 0.4 T_F of each other) and isolated background
    events: every avalanche is known."""
    rng = np.random.default_rng(seed)
    pts, times, truth = [], [], []
    centres, ctimes = [], []
    for size in sizes:
        while True:
            c = _uniform_in_disk(rng, 1, DISK - 1)[0]
            tc = rng.uniform(0, T_END)
            if _isolated(c, tc, centres, ctimes, L_F + 2.0, 3 * T_F):
                break
        centres.append(c)
        ctimes.append(tc)
        for _ in range(size):
            pts.append(c + rng.uniform(-0.2, 0.2, 2))
            times.append(tc + rng.uniform(0, 0.4 * T_F))
        truth.append(size)
    while len(truth) < len(sizes) + n_background:
        xy = _uniform_in_disk(rng, 1)[0]
        t = rng.uniform(0, T_END)
        if _isolated(xy, t, pts, times, L_F + 0.5, T_F + 30.0):
            pts.append(xy)
            times.append(t)
            truth.append(1)
    es = EventSet(np.array(times), np.array(pts), np.zeros(2), L_F, name="planted")
    return es, np.array(truth)


def test_rotation_keeps_radius_and_time():
    rng = np.random.default_rng(0)
    xy = _uniform_in_disk(rng, 50) + [3.0, -2.0]
    centres = np.tile([3.0, -2.0], (50, 1))
    out = rotate_about(xy, centres, rng.uniform(0, 2 * np.pi, 50))
    assert np.allclose(np.hypot(*(out - centres).T), np.hypot(*(xy - centres).T))


def test_labels_connect_transitively_and_need_both_proximities():
    t = np.array([0.0, 100.0, 200.0, 300.0, 0.0])
    xy = np.array([[0.0, 0.0], [3.0, 0.0], [6.0, 0.0], [9.0, 0.0], [50.0, 0.0]])
    lab = avalanche_labels(t, xy, L_F, T_F)
    assert len(set(lab[:4])) == 1 and lab[4] != lab[0]     # a chain is one avalanche
    lab = avalanche_labels(t * 2, xy, L_F, T_F)             # too far apart in time
    assert len(set(lab)) == 5


def test_planted_avalanches_and_null_model():
    es, truth = planted_clusters()
    av = Avalanches(facilitation_time=T_F, seed=3).compute(es)
    assert sorted(av.sizes.tolist()) == sorted(truth.tolist())
    assert av.mean_size == pytest.approx(truth.mean())
    assert av.distances == [L_F]
    assert av.size_values.tolist() == [1, 2, 3, 4, 5]
    counts = np.bincount(truth)[1:]
    assert av.size_distribution == pytest.approx(counts / counts.sum())
    # Rotating every event about the centre by its own angle breaks the clusters.
    assert av.null_sizes.sum() == 10 * len(es)
    assert av.null_mean_size < 1.1 < av.mean_size
    assert math.isfinite(av.exponential_scale)
    ax = av.plot()
    assert ax.get_yscale() == "log" and "N" in ax.get_xlabel()
    assert av.plot_events(es).get_ylabel().startswith("time")


def test_exponential_scale_of_geometric_sizes():
    rng = np.random.default_rng(7)
    q = math.exp(-1 / 1.5)
    sizes = rng.geometric(1 - q, 300)
    es, _ = planted_clusters(seed=2, sizes=tuple(int(s) for s in sizes), n_background=0)
    av = Avalanches(facilitation_time=T_F, n_null=1).compute(es)
    assert av.exponential_scale == pytest.approx(1.5, rel=0.25)


def test_facilitation_time_from_an_exponential_excess():
    """Members of a cluster reorient at iid exponential delays (scale tau), so |Δt| of near
    pairs is exponential with scale tau: t_f = tau."""
    rng = np.random.default_rng(11)
    tau = 180.0
    xy, t = [], []
    for c, tc in zip(_uniform_in_disk(rng, 300, DISK - 1), rng.uniform(0, T_END, 300)):
        xy.append(c + rng.uniform(-0.4, 0.4, (4, 2)))
        t.append(tc + rng.exponential(tau, 4))
    xy.append(_uniform_in_disk(rng, 600))
    t.append(rng.uniform(0, T_END, 600))
    es = EventSet(np.concatenate(t), np.concatenate(xy), np.zeros(2), L_F)
    corr = EventCorrelation(dt_bin=30.0, t_max=3600.0, seed=0).compute(es)
    assert corr.facilitation_time == pytest.approx(tau, rel=0.15)
    assert corr.near_distance_used == L_F
    assert corr.excess[0] > 10 * abs(corr.excess[-20:]).mean()
    assert corr.density.shape == (40, 120)
    # The rotated copies keep a cluster together, so a copy rotated by a small angle still
    # lands near the original: the null model has some short-range pairs, far fewer.
    assert corr.near_profile_null[:5].mean() < 0.5 * corr.near_profile[:5].mean()
    for which in ("data", "null"):
        assert "Delta" in corr.plot(which=which).get_xlabel()
    assert corr.plot_profile().get_yscale() == "log"
    # Avalanches with the measured t_f.
    av = Avalanches(correlation={"dt_bin": 30.0, "t_max": 3600.0}).compute(es)
    assert av.facilitation_time_used == pytest.approx(corr.facilitation_time, rel=1e-6)
    assert av.correlation is not None
    assert av.mean_size > av.null_mean_size


def test_no_excess_gives_no_facilitation_time():
    rng = np.random.default_rng(4)
    es = EventSet(rng.uniform(0, T_END, 200), _uniform_in_disk(rng, 200), np.zeros(2), L_F)
    corr = EventCorrelation(seed=1).compute(es)
    tf = corr.facilitation_time
    assert math.isnan(tf) or tf < 600.0      # at most a noise bump
