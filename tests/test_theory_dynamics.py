"""Dynamic check: a single model cell under a slow piston ramp (own integrator on the
engine's surface and drag kernels; the engine driver has no external-force hook)."""

import numpy as np
import pytest

import verticalization as v

pytest.importorskip("verticalization.abm.surface")
pytest.importorskip("verticalization.abm.drag")

from verticalization.theory import ModelCell, compression_threshold  # noqa: E402
from verticalization.errors import ConfigError  # noqa: E402
from verticalization.theory.dynamics import overshoot, squeeze  # noqa: E402
from verticalization.theory.piston import tilted_branch, verticalization_pressure  # noqa: E402

P = v.preset("paper")


def test_tilted_branch_starts_at_p_t_and_is_supercritical():
    c = ModelCell.from_params(P, l=2.0, eps=None)
    p_t = compression_threshold(c).p_t
    p, _ = tilted_branch(c, [1e-3 * c.theta_detach, 0.5 * c.theta_detach])
    assert p[0] == pytest.approx(p_t, rel=1e-4)
    assert p[1] > p[0]


def test_slow_squeeze_tilts_at_p_t_and_verticalizes_at_the_branch_maximum():
    """Ramp to 2 p_t over 5000 s (quasi-static: relaxation times are seconds).

    Tolerances: onset (tilt = half the detachment angle) within +20 % of p_t (the delay of a
    finite ramp, always late); n_z = 0.25 within 2 % of p_v, the first maximum of the
    branch of tilted equilibria (1.32 p_t here)."""
    c = ModelCell.from_params(P, l=2.0, eps=None)  # the engine's regularised law
    p_t = compression_threshold(c).p_t
    p_v, _ = verticalization_pressure(c)
    res = squeeze(c, P.eta0, P.eta1, p_rate=2 * p_t / 5000.0, p_max=2 * p_t)
    assert res.verticalized
    assert 1.0 < res.p_onset / p_t < 1.2
    assert res.p_cross == pytest.approx(p_v, rel=0.02)
    assert p_v > 1.2 * p_t


@pytest.mark.slow
def test_ramp_delays_vanish_as_the_ramp_slows():
    c = ModelCell.from_params(P, l=1.0, eps=None)
    p_t = compression_threshold(c).p_t
    p_v, _ = verticalization_pressure(c)
    on, cross = [], []
    for T in (1000.0, 5000.0, 20000.0):
        r = squeeze(c, P.eta0, P.eta1, p_rate=2 * p_t / T, p_max=2 * p_t)
        on.append(r.p_onset / p_t - 1)
        cross.append(abs(r.p_cross / p_v - 1))
    assert on[0] > on[1] > on[2] > 0 and on[2] < 0.1
    assert cross[0] > cross[1] > cross[2] and cross[2] < 0.003


def test_overshoot_grows_with_the_loading_rate_above_the_quasi_static_p_v():
    """A ramp faster than the tilt grows crosses n_z = 0.25 late: p_cross/p_t rises with the
    rate, stays above the quasi-static p_v/p_t and above the onset (tilt at half the
    detachment angle) of the same ramp; p_t and p_v are the cell's."""
    c = ModelCell.from_params(P, l=1.0, eps=None)
    o = overshoot(c, P.eta0, P.eta1, [0.3, 1.0])
    assert o.p_t == pytest.approx(compression_threshold(c).p_t)
    assert o.p_v == pytest.approx(verticalization_pressure(c)[0])
    assert o.p_v / o.p_t > 1.5                                # l = 1 µm: p_v = 1.77 p_t
    assert o.ratio[1] > o.ratio[0] > 1.1 * o.p_v / o.p_t
    assert np.all(o.onset_ratio < o.ratio) and np.all(o.onset_ratio > 1.0)
    with pytest.raises(ConfigError, match="rates"):
        overshoot(c, P.eta0, P.eta1, [0.1, -1.0])


@pytest.mark.slow
def test_overshoot_vanishes_for_the_slow_loading_of_the_colonies():
    """At 0.01 pN/µm/s (the colonies load at 0.02-0.1) the crossing is within 1 % of p_v."""
    c = ModelCell.from_params(P, l=1.0, eps=None)
    o = overshoot(c, P.eta0, P.eta1, [0.01])
    assert o.p_cross[0] == pytest.approx(o.p_v, rel=0.01)
