"""The finite-volume solver of the two-fluid model against conservation laws and theory.

Parameters of Supplementary Fig. 11b: rho0 = 1, rho_t = 1.5, xi = 0.5,
beta = 2.5 alpha (isobaric) or 1.25 alpha (non-isobaric), alpha = gamma = 1.
"""

import math

import numpy as np
import pytest

from verticalization.continuum import (
    ContinuumSolver,
    FrontProfile,
    FrontSpeed,
    SolverConfig,
    TravellingWave,
    classify_regime,
    continuum_preset,
    solve,
    speed_history,
)
from verticalization.continuum.reaction import reaction_step, reaction_step_reference
from verticalization.errors import ConfigError

ISO = continuum_preset("fig11b-isobaric")
NON = continuum_preset("fig11b-nonisobaric")


@pytest.fixture(scope="module")
def iso_run():
    return solve(ISO, dx=0.05, dt=0.01, t_end=20.0)


@pytest.fixture(scope="module")
def non_run():
    return solve(NON, dx=0.05, dt=0.01, t_end=20.0)


# --- the exact reaction -----------------------------------------------------------------
@pytest.mark.parametrize("params", [ISO, NON, ISO.replace(beta=0.5)])
def test_exact_reaction_matches_fine_explicit_integration(params):
    h0 = np.array([0.2, 1.2, 1.0, 0.3, 0.05, 1.6, 0.0])
    v0 = np.array([0.0, 0.0, 1.0, 2.0, 2.9, 0.5, 1.0])
    h, v = h0.copy(), v0.copy()
    born, active = np.zeros_like(h), np.zeros_like(h)
    reaction_step(h, v, 0.7, params.alpha, params.beta, params.xi, params.rho_t, born, active)
    hr, vr, br = reaction_step_reference(h0, v0, 0.7, params.alpha, params.beta, params.xi,
                                         params.rho_t, n_sub=20_000)
    assert np.allclose(h, hr, atol=3e-4) and np.allclose(v, vr, atol=3e-4)
    assert np.allclose(born, br, atol=3e-4)
    # cell number changes by exactly the cells born
    assert np.allclose((h + v) - (h0 + v0), born, rtol=1e-13, atol=1e-15)


def test_sliding_mode_holds_the_threshold_with_fraction_kappa():
    kappa = ISO.alpha / (ISO.beta * (1 - ISO.xi))
    h = np.array([1.0, 0.4])
    v = (ISO.rho_t - h) / ISO.xi                     # exactly at threshold
    born, active = np.zeros(2), np.zeros(2)
    reaction_step(h, v, 2.0, ISO.alpha, ISO.beta, ISO.xi, ISO.rho_t, born, active)
    assert np.allclose(h + ISO.xi * v, ISO.rho_t, rtol=1e-14)
    assert np.allclose(active / 2.0, kappa, rtol=1e-14)
    # rho_h decays at alpha xi / (1 - xi) (= mu c*)
    assert np.allclose(h, np.array([1.0, 0.4]) * math.exp(-2.0 * ISO.alpha * ISO.xi
                                                          / (1 - ISO.xi)), rtol=1e-13)


# --- conservation ------------------------------------------------------------------------
@pytest.mark.parametrize("geometry", ["planar", "radial"])
@pytest.mark.parametrize("vertical_transport", [False, True])
def test_cell_number_grows_exactly_by_the_growth_term(geometry, vertical_transport):
    sol = solve(NON, dx=0.1, dt=0.02, t_end=8.0, geometry=geometry,
                vertical_transport=vertical_transport)
    grown = sol.cell_number - sol.cell_number[0]
    assert np.allclose(grown, sol.born, rtol=1e-11, atol=1e-12 * sol.cell_number[-1])
    # and born is alpha times the time integral of the horizontal cell number
    trapezoid = NON.alpha * np.concatenate(
        [[0.0], np.cumsum(0.5 * (sol.horizontal_number[1:] + sol.horizontal_number[:-1])
                          * np.diff(sol.times))])
    assert np.allclose(sol.born, trapezoid, rtol=2e-3)
    assert sol.stats["min_rho_h"] >= 0.0


def test_initial_patch_is_exact_and_sub_close_packed_patch_grows_in_place():
    cfg = SolverConfig(dx=0.1, dt=0.01, t_end=0.2, patch_width=1.05, patch_density=0.5)
    sol = ContinuumSolver(ISO, cfg).run()
    assert sol.cell_number[0] == pytest.approx(2 * 1.05 * 0.5, rel=1e-12)
    # nothing is close-packed yet: no cell moved, every occupied cell grew at alpha
    assert sol.front[-1] == pytest.approx(1.1)
    assert sol.cell_number[-1] == pytest.approx(sol.cell_number[0] * math.exp(0.2), rel=1e-12)


# --- interior: Supplementary Fig. 11b ------------------------------------------------------
def test_isobaric_interior_sits_at_threshold(iso_run):
    prof = FrontProfile().compute(iso_run)
    assert prof.is_isobaric
    assert prof.interior_excess < 1e-9
    assert prof.interior_total_density == pytest.approx(ISO.rho_t, rel=1e-9)
    assert classify_regime(iso_run) == "isobaric"
    # cells there verticalize a fraction kappa = alpha / (beta (1 - xi)) of the time
    assert prof.kappa == pytest.approx(ISO.alpha / (ISO.beta * (1 - ISO.xi)), rel=1e-9)


def test_nonisobaric_interior_rises_above_threshold(non_run):
    prof = FrontProfile().compute(non_run)
    tw = TravellingWave.solve(NON)
    assert not prof.is_isobaric
    assert prof.interior_max_total_density > 1.5 * NON.rho_t
    # approaches, from below, the far-interior density of the travelling wave
    assert prof.interior_max_total_density < tw.interior_density
    assert prof.interior_max_total_density > 0.9 * tw.interior_density
    assert classify_regime(non_run) == "non-isobaric"
    # the interior pressure decreases monotonically outwards (Supplementary Fig. 11a) in
    # the part laid down by the steady front (nearer the centre the initial transient leaves
    # a shallow maximum off the origin)
    outer = (non_run.x > 0.5 * prof.interface) & (non_run.x < prof.interface)
    assert np.all(np.diff(non_run.rho_tot[-1][outer]) <= 1e-12)


def test_interior_decay_rate_matches_mu(iso_run):
    prof = FrontProfile().compute(iso_run)
    c = FrontSpeed().compute(iso_run).speed
    mu = ISO.alpha * ISO.xi / (c * (1 - ISO.xi))       # Supplementary eq. (dec)
    assert prof.decay_rate == pytest.approx(mu, rel=5e-3)


def test_nonisobaric_periphery_and_decay_match_travelling_wave(non_run):
    prof = FrontProfile().compute(non_run)
    tw = TravellingWave.solve(NON)
    assert prof.periphery_width == pytest.approx(tw.periphery_width, rel=0.03)
    assert prof.decay_rate == pytest.approx(tw.decay_rate, rel=0.1)


def test_alpha_above_beta_has_no_steady_front():
    sol = solve(ISO.replace(beta=0.6), dx=0.1, t_end=20.0)
    assert classify_regime(sol) == "no-steady-front"
    assert sol.horizontal_number[-1] > 10 * sol.horizontal_number[len(sol.times) // 2]


# --- front speed ---------------------------------------------------------------------------
def test_front_speed_converges_to_travelling_wave_under_refinement():
    c_tw = TravellingWave.solve(ISO).speed
    errors = []
    for dx in (0.2, 0.1, 0.05, 0.025):
        sol = solve(ISO, dx=dx, dt=dx / 5, t_end=16.0)
        fs = FrontSpeed().compute(sol)
        errors.append(abs(fs.speed / c_tw - 1))
        assert fs.uncertainty < 1e-3 * c_tw
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert errors[-1] < 2e-3
    assert errors[0] / errors[-1] > 4                     # at least first order


def test_nonisobaric_front_speed_matches_travelling_wave(non_run):
    assert FrontSpeed().compute(non_run).speed == pytest.approx(
        TravellingWave.solve(NON).speed, rel=5e-3)


def test_vof_edge_beats_plain_enthalpy():
    c_tw = TravellingWave.solve(ISO).speed
    err = {edge: abs(FrontSpeed().compute(solve(ISO, dx=0.2, dt=0.005, t_end=16.0, edge=edge))
                     .speed / c_tw - 1) for edge in ("vof", "enthalpy")}
    assert err["vof"] < 0.5 * err["enthalpy"]
    assert err["vof"] < 2e-3


def test_large_time_steps_stay_stable_and_conservative():
    sol = solve(ISO, dx=0.05, dt=0.08, t_end=10.0)      # edge crosses > 1 cell per step
    assert np.allclose(sol.cell_number - sol.cell_number[0], sol.born, rtol=1e-11)
    c = FrontSpeed().compute(sol).speed
    assert c == pytest.approx(TravellingWave.solve(ISO).speed, rel=0.08)


def test_radial_geometry_approaches_planar_at_large_radius():
    planar = solve(ISO, dx=0.1, dt=0.02, t_end=36.0)
    radial = solve(ISO, dx=0.1, dt=0.02, t_end=36.0, geometry="radial")
    c_planar = FrontSpeed().compute(planar).speed
    _, radius, c_radial = speed_history(radial, 6.0)
    gap = c_planar - c_radial[1:]
    assert np.all(gap > 0) and np.all(np.diff(gap) < 0)      # slower, converging
    assert gap[-1] < 0.012 * c_planar
    # the curvature correction falls off like 1/R
    scaled = gap * radius[1:]
    assert scaled.max() / scaled.min() < 1.6


# --- vertical transport (Supplementary "The effect of vertical cell transport") ----------
def _shifted_difference(a, b):
    pa, pb = FrontProfile().compute(a), FrontProfile().compute(b)
    ub = np.interp(pa.shifted, pb.shifted, b.rho_tot[-1])
    m = (pa.shifted < 0) & (a.x > 0.3 * pa.interface)
    return np.max(np.abs(ub[m] - a.rho_tot[-1][m]) / ub[m])


def test_vertical_transport_barely_changes_isobaric_solution(iso_run):
    moving = solve(ISO, dx=0.05, dt=0.01, t_end=20.0, vertical_transport=True)
    assert _shifted_difference(iso_run, moving) < 0.01
    assert FrontSpeed().compute(moving).speed == pytest.approx(
        FrontSpeed().compute(iso_run).speed, rel=1e-4)


def test_vertical_transport_changes_nonisobaric_solution_by_a_few_percent(non_run):
    moving = solve(NON, dx=0.05, dt=0.01, t_end=20.0, vertical_transport=True)
    diff = _shifted_difference(non_run, moving)
    assert 0.01 < diff < 0.1
    assert moving.stats["min_rho_h"] >= 0.0


def test_reading_results_before_compute_fails_clearly():
    # the same base class and error as every analysis of verticalization.analysis
    from verticalization.analysis.base import Analysis, NotComputedError

    assert isinstance(FrontSpeed(), Analysis)
    with pytest.raises(NotComputedError, match="before compute"):
        FrontSpeed().speed


# --- cross-check with FiPy, the paper's tool ---------------------------------------------
def test_fipy_cross_check():
    fp = pytest.importorskip("fipy")
    p, dx, dt, t_end = ISO, 0.2, 0.01, 4.0
    mesh = fp.Grid1D(dx=dx, nx=40)
    x = mesh.cellCenters[0].value
    h = fp.CellVariable(mesh=mesh, value=np.where(x < 1.0, p.rho0, 0.0))
    v = np.zeros(x.size)
    P = fp.CellVariable(mesh=mesh, value=0.0)
    theta = fp.CellVariable(mesh=mesh, value=0.0)
    # explicit pressure flux, implicit growth/verticalization with lagged switches
    eq = fp.TransientTerm(var=h) == (p.gamma * P.faceGrad).divergence \
        + fp.ImplicitSourceTerm(coeff=p.alpha - p.beta * theta, var=h)
    for _ in range(int(round(t_end / dt))):
        u = h.value + p.xi * v
        P.setValue(np.maximum(u - p.rho0, 0.0))
        th = (u > p.rho_t).astype(float)
        theta.setValue(th)
        eq.solve(dt=dt)
        v = v + dt * p.beta * th * h.value
    u = h.value + p.xi * v
    j = np.flatnonzero(u >= p.rho0)[-1]
    front_fipy = (j + 1 + u[j + 1] / p.rho0) * dx
    n_fipy = 2 * dx * np.sum(h.value + v)
    ours = solve(p, dx=0.05, dt=0.005, t_end=t_end)
    assert front_fipy == pytest.approx(ours.front[-1], rel=0.02)
    assert n_fipy == pytest.approx(ours.cell_number[-1], rel=0.02)
