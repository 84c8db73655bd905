"""Closed forms of the single-cell theory (Supplementary "Models for cell instabilities")."""

import math

import numpy as np
import pytest

import verticalization as v
from verticalization.theory import closed_forms as cf
from verticalization.theory import toy

PAPER = v.preset("paper")


def consts(p=PAPER):
    return p.radius, p.E_cyl, p.E_sph, p.sigma_cyl, p.sigma_sph


def test_printed_formulas_equal_consistent_forms_at_unit_radius():
    rng = np.random.default_rng(1)
    for _ in range(20):
        l, E0, S = rng.uniform(0.3, 6.0), rng.uniform(0.5, 3.0), rng.uniform(0.001, 0.1)
        assert cf.compression_threshold_printed(l, 1.0, E0, S) == pytest.approx(
            cf.compression_threshold(l, 1.0, E0, E0, S, S), rel=1e-12)
        assert cf.rotational_stiffness_printed(l, 1.0, E0, S) == pytest.approx(
            cf.rotational_stiffness(l, 1.0, E0, E0, S, S), rel=1e-12, abs=1e-14)


def test_printed_formulas_are_not_dimensionally_consistent():
    # R = 0.8 µm: the printed numerator mixes powers of R; the consistent one does not
    R, E, _, S, _ = consts()
    l = 1.0
    assert cf.compression_threshold_printed(l, R, E, S) != pytest.approx(
        cf.compression_threshold(l, R, E, E, S, S), rel=0.1)


@pytest.mark.parametrize("lam", [0.5, 2.0, 7.0])
def test_dimensional_scaling(lam):
    """Lengths x lam at fixed moduli (Pa) and adhesion energy x lam (pN/µm):
    pressure x lam, torque and b3 x lam³, delta0 x lam."""
    R, E, Es, S, Ss = consts()
    for l in (0.5, 1.0, 3.0):
        a = (l, R, E, Es, S, Ss)
        b = (lam * l, lam * R, E, Es, lam * S, lam * Ss)
        assert cf.compression_threshold(*b) == pytest.approx(lam * cf.compression_threshold(*a))
        assert cf.rotational_stiffness(*b) == pytest.approx(lam**3 * cf.rotational_stiffness(*a))
        assert cf.peeling_threshold(*b) == pytest.approx(lam**3 * cf.peeling_threshold(*a))
    assert cf.rest_penetration(lam * R, E, lam * S) == pytest.approx(
        lam * cf.rest_penetration(R, E, S))


def test_paper_delta0_and_critical_length():
    R, E, Es, S, Ss = consts()
    assert cf.rest_penetration(R, E, S) == pytest.approx(0.04 * R, rel=1e-12)
    lc = cf.critical_length(R, E, Es, S, Ss)
    assert lc / R == pytest.approx(0.825, abs=0.001)
    assert cf.rotational_stiffness(lc, R, E, Es, S, Ss) == pytest.approx(0.0, abs=1e-9)


def test_linear_approximation_is_the_tangent_at_l_equal_R():
    R, E = 0.8, 296.0
    f = lambda l: cf.compression_threshold(l, R, E, E, 0.0, 0.0)  # Sigma0 -> 0
    h = 1e-5 * R
    slope = (f(R + h) - f(R - h)) / (2 * h)
    assert slope == pytest.approx(cf.B1 * E, rel=1e-8)
    assert f(R) == pytest.approx(cf.compression_threshold_linear(R, R, E), rel=1e-12)
    assert cf.B1 == pytest.approx((144 + 9 * math.pi) / (25 + 3 * math.pi) ** 2)
    assert cf.B2 == pytest.approx(69 / (25 + 3 * math.pi) ** 2)


def test_long_cell_limits():
    R, E, Es, S, Ss = consts()
    l = 2000.0 * R
    assert cf.compression_threshold(l, R, E, Es, S, Ss) == pytest.approx(
        cf.compression_threshold_long_cell(R, E), rel=0.01)
    d0 = cf.rest_penetration(R, E, S)
    assert cf.peeling_threshold(l, R, E, Es, S, Ss) == pytest.approx(
        cf.peeling_threshold_small_penetration(l, d0, E), rel=1e-5)


def test_cell_reorients_before_it_lifts():
    """Height mode goes unstable at a higher pressure than the tilt (Supplement)."""
    R, E, Es, S, Ss = consts()
    for l in np.linspace(0.2, 6.0, 30) * R:
        assert cf.compression_threshold_vertical(l, R, E, S) > cf.compression_threshold(
            l, R, E, Es, S, Ss)


def test_piston_work_hessian_matches_its_geometry_on_paper_values():
    W_zz, W_tt = cf.piston_work_hessian(1.0, 1.0)
    assert W_zz == pytest.approx(1 + math.pi)
    assert W_tt == pytest.approx(1 / 12 + 2 + math.pi / 4)


# --- toy models ---------------------------------------------------------------------------
@pytest.mark.parametrize("l,k", [(0.5, 1.0), (2.0, 300.0), (5.0, 0.01)])
def test_toy_compression_threshold_numerical(l, k):
    assert toy.compression_threshold_numerical(l, k) == pytest.approx(
        toy.compression_threshold(l, k), rel=1e-6)


def test_toy_printed_sign_would_be_stable():
    # with the printed "- F l cos theta" the force stiffens the rod: no threshold
    l, k, F, h = 1.0, 1.0, 10.0, 1e-3
    e = lambda th: 0.5 * k * l**3 * math.sin(th) ** 2 - F * l * math.cos(th)
    assert (e(h) - 2 * e(0) + e(-h)) / h**2 > 0


def test_toy_peeling_converges_and_scales_as_l_squared():
    k, dt = 2.0, 0.01
    errs = []
    for n in (50, 200, 800):
        errs.append(abs(toy.peeling_threshold_numerical(3.0, k, dt, n)
                        / toy.peeling_threshold(3.0, k, dt) - 1))
    assert errs[0] > errs[1] > errs[2] and errs[2] < 2e-3
    t = [toy.peeling_threshold_numerical(l, k, dt, 800) for l in (2.0, 4.0)]
    assert math.log(t[1] / t[0]) / math.log(2) == pytest.approx(2.0, abs=0.01)
    assert toy.peeling_threshold(3.0, k, dt) == pytest.approx(2 * k * dt * 9, rel=1e-4)


def test_toy_stable_angle_linear_and_peels_past_threshold():
    l, k, dt = 3.0, 2.0, 0.01
    tau = 1e-3 * toy.peeling_threshold(l, k, dt)
    assert toy.peeling_stable_angle(tau, l, k, dt) == pytest.approx(tau / (k * l**3), rel=1e-5)
    assert math.isnan(toy.peeling_stable_angle(1.01 * toy.peeling_threshold_numerical(l, k, dt),
                                               l, k, dt))
