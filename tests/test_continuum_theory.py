"""Analytic side of the two-fluid model: parameters, phases, travelling wave, pressure fields."""

import math

import numpy as np
import pytest

from verticalization.continuum import (
    ContinuumParams,
    SolverConfig,
    TravellingWave,
    continuum_preset,
    flat_pressure,
    incompressible_front_speed,
    interior_root,
    maximum_wave_speed,
    origin_pressure,
    phase,
    slow_expansion_speed,
    spherical_pressure,
    verticalizable_fraction,
)
from verticalization.continuum.incompressible import spherical_velocity
from verticalization.continuum.theory import periphery_profile
from verticalization.errors import ConfigError

ISO = continuum_preset("fig11b-isobaric")
NON = continuum_preset("fig11b-nonisobaric")


# --- parameters -------------------------------------------------------------------------
@pytest.mark.parametrize("field, value, text", [
    ("xi", 1.5, "xi=1.5 is out of range"),
    ("alpha", 0.0, "alpha=0.0 is out of range"),
    ("gamma", float("nan"), "gamma=nan is not finite"),
    ("rho_t", 0.9, "rho_t=0.9 must exceed rho0"),
    ("beta", "fast", "beta='fast' is not a number"),
])
def test_params_reject_bad_values_with_one_line(field, value, text):
    with pytest.raises(ConfigError, match=text) as err:
        ISO.replace(**{field: value})
    assert "\n" not in str(err.value)


def test_params_from_dict_suggests_nearest_name():
    with pytest.raises(ConfigError, match="did you mean 'rho_t'"):
        ContinuumParams.from_dict({"rho_th": 2.0})
    with pytest.raises(ConfigError, match="did you mean 'fig11b-isobaric'"):
        continuum_preset("fig11b-isobar")


def test_solver_config_validation_and_scaled_defaults():
    with pytest.raises(ConfigError, match="geometry='spherical' is not known"):
        SolverConfig(geometry="spherical")
    with pytest.raises(ConfigError, match="patch_width=0.01 is smaller than dx"):
        SolverConfig(dx=0.1, patch_width=0.01)
    p = continuum_preset("paper")                      # µm and hours
    cfg = SolverConfig().resolved(p)
    assert cfg.dx == pytest.approx(0.025 * math.sqrt(p.gamma / p.alpha))
    assert cfg.t_end == pytest.approx(20.0 / p.alpha)


def test_paper_preset_uses_supplementary_values():
    p = continuum_preset("paper")
    assert p.alpha == 1.4 and p.beta == 2.5               # 1/h
    assert p.gamma == pytest.approx(360.0 / 1e5 * 3600)   # lambda/eta in µm²/h
    assert p.regime == "isobaric"                         # with the geometric xi ~ 0.40


# --- phases and closed forms -----------------------------------------------------------
def test_phase_boundaries():
    assert phase(1.0, 2.5, 0.5) == "isobaric"            # alpha < beta (1 - xi)
    assert phase(1.0, 1.25, 0.5) == "non-isobaric"        # beta (1 - xi) < alpha < beta
    assert phase(1.0, 0.9, 0.5) == "no-steady-front"      # alpha > beta
    assert ISO.regime == "isobaric" and NON.regime == "non-isobaric"
    assert verticalizable_fraction(ISO) == pytest.approx(1.0 / (2.5 * 0.5))
    with pytest.raises(ConfigError, match="no steady travelling wave"):
        TravellingWave.solve(ISO.replace(beta=0.5))


def test_periphery_profile_solves_the_ode_with_edge_conditions():
    c = 0.7
    x = np.linspace(-2.0, 0.0, 4001)
    f, df = periphery_profile(ISO, c, x)
    h = x[1] - x[0]
    d2 = (f[2:] - 2 * f[1:-1] + f[:-2]) / h**2
    residual = ISO.gamma * d2 + c * df[1:-1] + ISO.alpha * f[1:-1]
    assert np.max(np.abs(residual)) < 1e-5
    assert f[-1] == pytest.approx(ISO.rho0)
    assert df[-1] == pytest.approx(-c * ISO.rho0 / ISO.gamma)            # Stefan condition
    assert np.allclose(np.gradient(f, h)[5:-5], df[5:-5], atol=1e-5)


@pytest.mark.parametrize("params", [ISO, NON, continuum_preset("paper")])
def test_closed_form_and_shooting_agree(params):
    a = TravellingWave.solve(params, "closed-form")
    b = TravellingWave.solve(params, "shooting")
    assert a.speed == pytest.approx(b.speed, rel=1e-9)
    assert a.interface == pytest.approx(b.interface, rel=1e-8)


def test_isobaric_wave_meets_the_interior_with_zero_slope():
    tw = TravellingWave.solve(ISO)
    f, df = periphery_profile(ISO, tw.speed, np.array([tw.interface]))
    assert f[0] == pytest.approx(ISO.rho_t, rel=1e-10)
    assert abs(df[0]) < 1e-8                       # pressure gradient continuous with 0
    assert tw.decay_rate == pytest.approx(ISO.alpha * ISO.xi / (tw.speed * (1 - ISO.xi)))
    assert tw.interior_density == ISO.rho_t


def test_nonisobaric_wave_matches_the_interior_pressure_gradient():
    tw = TravellingWave.solve(NON)
    f, df = periphery_profile(NON, tw.speed, np.array([tw.interface]))
    g_plus = interior_root(NON, tw.speed)
    assert f[0] == pytest.approx(NON.rho_t, rel=1e-10)
    assert df[0] == pytest.approx(NON.rho_t * (g_plus - NON.xi * NON.beta / tw.speed), rel=1e-8)
    # g+ solves the interior equation; the interior rises above rho_t
    c = tw.speed
    assert NON.gamma * g_plus**2 + (c - NON.gamma * NON.beta * NON.xi / c) * g_plus \
        + (NON.alpha - NON.beta) == pytest.approx(0.0, abs=1e-12)
    assert tw.interior_density > NON.rho_t
    # the profile is continuous and rho_tot monotone behind the edge
    x = np.linspace(-30, 0, 3001)
    rh, rv = tw.profile(x)
    tot = rh + NON.xi * rv
    assert np.all(np.diff(tot) <= 1e-9)


def test_isobaric_speed_is_independent_of_beta_and_xi():
    c = TravellingWave.solve(ISO).speed
    for beta, xi in [(5.0, 0.5), (10.0, 0.2), (3.0, 0.6)]:
        assert TravellingWave.solve(ISO.replace(beta=beta, xi=xi)).speed == pytest.approx(c)


def test_speed_is_continuous_across_the_isobaric_boundary():
    # alpha = beta (1 - xi): both interior solutions coincide
    beta = 2.0
    below = TravellingWave.solve(ISO.replace(beta=beta, xi=0.5 - 1e-7)).speed
    above = TravellingWave.solve(ISO.replace(beta=beta, xi=0.5 + 1e-7)).speed
    assert below == pytest.approx(above, rel=1e-5)
    assert TravellingWave.solve(NON).speed > TravellingWave.solve(ISO).speed


def test_slow_limit_formula_agrees_as_rho_t_approaches_rho0():
    errors = []
    for ratio in (1.2, 1.05, 1.01, 1.001):
        p = ISO.replace(rho_t=ratio)
        errors.append(abs(slow_expansion_speed(p) / TravellingWave.solve(p).speed - 1))
    assert errors[-1] < 1e-4
    assert all(b < a for a, b in zip(errors, errors[1:]))
    # first-order behaviour: error ~ (rho_t - rho0)
    assert errors[-1] / errors[-2] == pytest.approx(0.1, rel=0.2)


def test_isobaric_speed_saturates_at_twice_sqrt_alpha_gamma():
    speeds = [TravellingWave.solve(ISO.replace(rho_t=r)).speed for r in (2, 10, 100, 1e4)]
    assert all(b > a for a, b in zip(speeds, speeds[1:]))
    assert speeds[-1] < maximum_wave_speed(ISO)
    assert speeds[-1] > 0.9 * maximum_wave_speed(ISO)
    assert speeds[-1] > ISO.c0 * 1.2              # beyond the saturation of eq. 2


def test_speed_scales_with_sqrt_alpha_gamma():
    c = TravellingWave.solve(ISO).speed
    p = ISO.replace(alpha=4.0, beta=10.0, gamma=9.0)
    assert TravellingWave.solve(p).speed == pytest.approx(6.0 * c, rel=1e-9)


# --- incompressible models ---------------------------------------------------------------
def test_flat_pressure_balances_drag():
    r = np.linspace(0, 2, 2001)
    p = flat_pressure(r, 2.0, alpha=1.3, eta=0.7)
    assert p[-1] == pytest.approx(0.0)
    assert np.allclose(np.gradient(p, r)[1:-1], -0.7 * 1.3 * r[1:-1] / 2, atol=1e-3)


def test_spherical_pressure_geometry_and_flat_limit():
    R, alpha, eta = 3.0, 1.0, 2.0
    r = np.linspace(0, 5.0, 5001)
    # velocity carries the growth of the cap: 2 pi R sin(r/R) v = alpha A(r)
    v = spherical_velocity(r[1:], alpha, R)
    area = 2 * math.pi * R**2 * (1 - np.cos(r[1:] / R))
    assert np.allclose(2 * math.pi * R * np.sin(r[1:] / R) * v, alpha * area, rtol=1e-12)
    p = spherical_pressure(r, 5.0, alpha, eta, R)
    assert np.allclose(np.gradient(p, r)[1:-1], -eta * spherical_velocity(r[1:-1], alpha, R),
                       rtol=1e-3, atol=1e-4)
    # curvature raises the pressure at the origin; flat limit for R >> R_B
    rb = np.linspace(0.1, 0.9 * math.pi * R, 50)
    assert np.all(origin_pressure(rb, alpha, eta, R) > origin_pressure(rb, alpha, eta))
    assert origin_pressure(1.0, alpha, eta, 1e4) == pytest.approx(
        origin_pressure(1.0, alpha, eta), rel=1e-8)
    with pytest.raises(ConfigError, match="extent"):
        spherical_pressure(r, math.pi * R, alpha, eta, R)


def test_incompressible_front_speed():
    assert incompressible_front_speed(2.0, 4.0, 1.0) == pytest.approx(4.0)
