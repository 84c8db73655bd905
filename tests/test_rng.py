import numpy as np

from verticalization.abm.rng import normal, seed_state, uniform


def test_reproducible_and_distinct_seeds():
    a, b, c = seed_state(7), seed_state(7), seed_state(8)
    xa = [normal(a) for _ in range(100)]
    xb = [normal(b) for _ in range(100)]
    xc = [normal(c) for _ in range(100)]
    assert xa == xb
    assert xa != xc


def test_moments_of_normal_and_uniform():
    s = seed_state(3)
    x = np.array([normal(s) for _ in range(100_000)])
    assert abs(x.mean()) < 0.015
    assert abs(x.std() - 1.0) < 0.015
    u = np.array([uniform(s) for _ in range(100_000)])
    assert 0.0 < u.min() and u.max() < 1.0
    assert abs(u.mean() - 0.5) < 0.005


def test_state_is_the_only_memory():
    s = seed_state(11)
    for _ in range(10):
        normal(s)
    saved = s.copy()
    first = [normal(s) for _ in range(5)]
    assert [normal(saved) for _ in range(5)] == first
