import math

import pytest

from verticalization import ConfigError, ModelParams, preset
from verticalization.params import growth_rate_from_doubling_time


def test_paper_derived_values():
    p = preset("paper")
    assert math.isclose(p.E0, 450.0 / (2 - 2 * 0.49**2))
    # delta0 = (1/R) (R² Sigma0 / (4 E0))^(2/3) = 0.04 R
    assert math.isclose(p.delta0, 0.04 * 0.8, rel_tol=1e-12)
    assert math.isclose(p.division_length, 2 * 1.0 + 2 * 0.8)
    td = math.log((10 * 0.8 + 6 * 1.0) / (4 * 0.8 + 3 * 1.0)) / p.mean_growth_rate
    assert math.isclose(td, 35 * 60.0, rel_tol=1e-12)
    assert math.isclose(p.noise_force, 1e-8 * p.E0 * 0.8**2)
    assert p.quasi_3d and p.eta0 == pytest.approx(1e-2 * p.eta1)


def test_paper_3d_and_code_compat():
    p = preset("paper-3d")
    assert p.eta0 == 20.0 and not p.quasi_3d and p.integrator == "rkc"
    assert preset("paper").integrator == "rkc" and preset("code-compat").integrator == "rkc"
    assert preset("code-compat", integrator="rkf45").integrator == "rkf45"
    assert preset("code-compat").atol == pytest.approx(1e-6 * 0.8)  # the program's, 1e-6 R
    # code-compat: the published program's ratios in physical units (R = 0.8 µm,
    # 35 min); tests/test_runs.py checks every ratio.
    c = preset("code-compat")
    R, E0, alpha = c.radius, c.E0, c.mean_growth_rate
    assert (R, c.doubling_time) == (0.8, 35 * 60.0) and math.isclose(E0, p.E0)
    ratios = (c.E_cyl / E0, c.E_sph / E0, c.sigma_cyl / (E0 * R), c.sigma_sph / (E0 * R))
    assert ratios == pytest.approx((1.0, 100.0, 0.1, 0.1))
    assert (c.eta1 * alpha / E0, c.eta0 * alpha / E0) == pytest.approx((0.1, 0.001))
    assert (c.founder_l / R, c.division_length / R) == pytest.approx((2.0, 4.5))
    assert preset("code-compat", division_length=5.0).l0 == pytest.approx(1.5 * R)


def test_growth_rate_formula():
    assert math.isclose(growth_rate_from_doubling_time(1.0, 1.0, 1.0), math.log(16 / 7))


@pytest.mark.parametrize("change", [
    {"radius": -1.0}, {"radius": 0.0}, {"l0": float("nan")}, {"eta1": float("inf")},
    {"growth_noise": -0.1}, {"poisson_ratio": 0.6}, {"rest_penetration": 0.0},
    {"atol": 1.0}, {"contact_law": "soft"}, {"dt_min": 100.0}, {"radius": "big"},
    {"quasi_3d": 1},
])
def test_bad_values_name_the_parameter(change):
    with pytest.raises(ConfigError) as info:
        ModelParams(**change)
    msg = str(info.value)
    assert next(iter(change)) in msg and "\n" not in msg


def test_unknown_key_suggests_nearest():
    with pytest.raises(ConfigError, match="did you mean 'eta1'"):
        ModelParams.from_dict({"eta_1": 1.0})
    with pytest.raises(ConfigError, match="did you mean 'paper'"):
        preset("papr")


def test_round_trip_and_replace():
    p = preset("paper", l0=2.0)
    assert ModelParams.from_dict(p.to_dict()) == p
    assert p.replace(eta1=1e5).eta1 == 1e5
