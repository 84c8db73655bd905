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


def _exponential_clusters(seed=11, tau=180.0, n_clusters=300, size=4, n_background=600):
    """Members of a cluster reorient at iid exponential delays (scale tau) after its start,
    so |Δt| of pairs within a cluster is exponential with scale tau."""
    rng = np.random.default_rng(seed)
    xy, t = [], []
    for c, tc in zip(_uniform_in_disk(rng, n_clusters, DISK - 1),
                     rng.uniform(0, T_END, n_clusters)):
        xy.append(c + rng.uniform(-0.4, 0.4, (size, 2)))
        t.append(tc + rng.exponential(tau, size))
    xy.append(_uniform_in_disk(rng, n_background))
    t.append(rng.uniform(0, T_END, n_background))
    return EventSet(np.concatenate(t), np.concatenate(xy), np.zeros(2), L_F)


@pytest.mark.parametrize("dt_bin", [10.0, 30.0, 60.0, 120.0])
def test_planted_exponential_facilitation_is_recovered_at_every_bin_width(dt_bin):
    tau = 180.0
    es = _exponential_clusters(tau=tau)
    corr = EventCorrelation(dt_bin=dt_bin, t_max=3600.0, seed=0).compute(es)
    assert corr.facilitation_status == "measured"
    assert corr.facilitation_time == pytest.approx(tau, rel=0.15)
    # the error is honest: within 3 standard errors of the truth, and not tiny
    se = corr.facilitation_time_se
    assert 0.01 * tau < se < 0.2 * tau
    assert abs(corr.facilitation_time - tau) < 3 * se
    assert corr.facilitation.n_ties == 0
    # the binned picture: a strong excess at short Δt over the null
    assert corr.excess[0] > 10 * abs(corr.excess[-20:]).mean()


def test_correlation_histograms_and_avalanches_with_the_measured_t_f():
    es = _exponential_clusters(tau=180.0)
    corr = EventCorrelation(dt_bin=30.0, t_max=3600.0, seed=0).compute(es)
    assert corr.near_distance_used == L_F
    assert corr.density.shape == (40, 120)
    # The rotated copies keep a cluster together, so a copy rotated by a small angle still
    # lands near the original: the null model has some short-range pairs, far fewer.
    assert corr.near_profile_null[:5].mean() < 0.5 * corr.near_profile[:5].mean()
    for which in ("data", "null"):
        assert "Delta" in corr.plot(which=which).get_xlabel()
    assert corr.plot_profile().get_yscale() == "log"
    av = Avalanches(correlation={"dt_bin": 30.0, "t_max": 3600.0}).compute(es)
    assert av.facilitation_time_used == pytest.approx(corr.facilitation_time, rel=1e-6)
    assert av.correlation is not None
    assert av.mean_size > 1.5 * av.null_mean_size


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_uniform_random_events_leave_t_f_unresolved(seed):
    rng = np.random.default_rng(seed)
    es = EventSet(rng.uniform(0, T_END, 400), _uniform_in_disk(rng, 400), np.zeros(2), L_F)
    corr = EventCorrelation(seed=seed).compute(es)
    assert corr.facilitation_status == "unresolved"
    assert math.isnan(corr.facilitation_time) and "not resolved" in corr.facilitation.reason
    assert corr.facilitation.n_near > 10                      # there were pairs to test


def test_a_spike_of_exact_ties_alone_leaves_t_f_unresolved():
    """Sisters that both reorient at their common birth: identical t_r, no decay."""
    rng = np.random.default_rng(9)
    n_pairs = 300
    t_pair = rng.uniform(0, T_END, n_pairs)
    xy_pair = _uniform_in_disk(rng, n_pairs, DISK - 1)
    times = np.concatenate([t_pair, t_pair, rng.uniform(0, T_END, 400)])
    xy = np.concatenate([xy_pair, xy_pair + [1.0, 0.0], _uniform_in_disk(rng, 400)])
    parents = np.concatenate([np.arange(n_pairs), np.arange(n_pairs), np.full(400, -1)])
    births = np.concatenate([t_pair, t_pair, np.zeros(400)])
    es = EventSet(times, xy, np.zeros(2), L_F, birth_times=births)
    es.extra["parent"] = parents
    corr = EventCorrelation(dt_bin=60.0, seed=2).compute(es)
    fit = corr.facilitation
    assert fit.n_ties == n_pairs and fit.n_tie_sisters == n_pairs
    assert fit.sister_share == 1.0
    assert corr.facilitation_status == "unresolved"
    # the binned estimate of old saw the spike in bin 0 and returned a fraction of a bin
    assert corr.excess[0] > 20 * abs(corr.excess[5:]).mean()
