"""Continuum parameters from agent-based data (Supplementary Fig. 13, "Choice of parameters
for the continuum model") on planted colonies, and the closed forms used."""

from __future__ import annotations

import math

import numpy as np
import pytest

from test_analysis_synthetic import R, annulus_count, cells_on_ring, merge
from verticalization import preset
from verticalization.analysis.cells import footprint_perimeter, stadium_area
from verticalization.analysis.continuum_fit import (ContinuumFit, beta_from_decay, cell_drag,
                                                    slow_limit_speed)
from verticalization.analysis.data import RunData

L = 1.5
R1, R2 = 6, 12
PERIPHERY = {R1: 0.5, R1 + 1: 0.25}   # horizontal density by annulus; 0.1 further out


def mixed_colony(rho_mix, p_int, p_per, phase=0.0):
    """Interior (r < R1): every other cell vertical at total density rho_mix, surface
    pressure p_int; periphery: horizontal, peak density just outside R1, pressure p_per."""
    parts = []
    for k in range(R2):
        r = k + 0.5
        if k < R1:
            n = annulus_count(rho_mix, k)
            nv = n // 2
            parts += [cells_on_ring(nv, r, True, L, phase + 0.2 * k),
                      cells_on_ring(n - nv, r, False, L, phase + 0.2 * k + 0.05)]
        else:
            parts.append(cells_on_ring(annulus_count(PERIPHERY.get(k, 0.1), k), r, False, L,
                                       phase + 0.2 * k))
    cells = merge([p for p in parts if p["position"].shape[0]])
    radius = np.hypot(cells["position"][:, 0], cells["position"][:, 1])
    p = np.where(radius < R1, p_int, p_per)
    cells["force_inplane_sum"] = p * footprint_perimeter(cells["length"], cells["director"], R)
    return cells


def group(l0, rho_mix, p_int):
    params = preset("paper", l0=l0)
    frames = [mixed_colony(rho_mix, p_int, 10.0, phase=0.1 * k) for k in range(3)]
    times = np.arange(3) * 600.0
    return [RunData(times, frames, R, params=params, seed=s) for s in (1, 2)]


def _expected(frame):
    r = np.hypot(frame["position"][:, 0], frame["position"][:, 1])
    area = np.array([2 * R * L * math.sqrt(1 - d[2] ** 2) + math.pi * R**2
                     for d in frame["director"]])
    vert = frame["director"][:, 2] > 0.5
    phi_int = area[r < R1].sum() / (math.pi * R1**2)
    # peak of rho_h in the annulus [R1, R1 + 1]; a 2.5-µm window about its centre (the
    # default 2 µm would put its edges on the rings of cells)
    lo, hi = R1 + 0.5 - 1.25, R1 + 0.5 + 1.25
    window = (r >= lo) & (r < hi)
    phi_t = area[window].sum() / (math.pi * (hi**2 - lo**2))
    return phi_int, phi_t, area[~vert].mean()


def test_fit_recovers_planted_pressure_density_relation():
    groups = group(1.0, 0.35, 30.0) + group(2.0, 0.5, 45.0)
    fit = ContinuumFit(peak_window=2.5,
                       expansion={"window": (0.0, 1200.0), "min_points": 2}).compute(groups)
    assert fit.fit_points == "groups"
    (phi_a, phit_a, ah_a) = _expected(groups[0].frame(0))
    (phi_b, _, _) = _expected(groups[2].frame(0))
    g_a, g_b = fit.groups
    assert g_a["l0_um"] == 1.0 and g_b["l0_um"] == 2.0 and g_a["n_runs"] == 2
    assert g_a["phi_int"] == pytest.approx(phi_a, rel=1e-9)
    assert g_b["phi_int"] == pytest.approx(phi_b, rel=1e-9)
    assert g_a["p_int"] == pytest.approx(30.0)
    lam = (45.0 - 30.0) / (phi_b - phi_a)
    assert fit.lambda_phi == pytest.approx(lam)
    assert fit.phi_0 == pytest.approx(phi_a - 30.0 / lam)
    assert g_a["horizontal_footprint_um2"] == pytest.approx(ah_a)
    assert g_a["rho_0"] == pytest.approx(fit.phi_0 / ah_a)
    assert g_a["lambda_pN_um"] == pytest.approx(lam * ah_a)
    assert g_a["phi_t"] == pytest.approx(phit_a, rel=1e-9)
    assert g_a["rho_t"] == pytest.approx(phit_a / ah_a)
    # p_t: the mean planted pressure of the horizontal cells in the window around the peak
    # (interior cells at 30 pN/µm, periphery at 10), pooled over the frames
    frames = [run.frame(k) for run in groups[:2] for k in range(run.n_frames)]
    expected_pt = []
    for fr in frames:
        r = np.hypot(fr["position"][:, 0], fr["position"][:, 1])
        hor = fr["director"][:, 2] < 0.5
        win = hor & (r >= R1 + 0.5 - 1.25) & (r < R1 + 0.5 + 1.25)
        expected_pt.append(np.where(r[win] < R1, 30.0, 10.0).mean())
    assert g_a["p_t"] == pytest.approx(np.mean(expected_pt), rel=1e-9)
    xi = math.pi * R**2 / (2 * R * L + math.pi * R**2)
    assert g_a["xi"] == pytest.approx(xi)
    assert abs(g_a["mu_per_um"]) < 0.15            # flat interior rho_h (but for rounding)
    assert g_a["drag_per_cell"] == pytest.approx(cell_drag(groups[0].params, L))
    # alpha is the cell-number rate log 2 / t_d (35 min: 1.19/h), not the volume rate
    prm = groups[0].params
    assert g_a["alpha_per_s"] == pytest.approx(math.log(2.0) / prm.doubling_time, rel=1e-9)
    assert g_a["alpha_volume_per_s"] == pytest.approx(prm.mean_growth_rate)
    # the continuum chain, from the planted numbers: gamma = lambda_phi A_h / drag, eq. 2
    gamma = lam * ah_a / cell_drag(prm, L)
    assert g_a["gamma_um2_per_s"] == pytest.approx(gamma, rel=1e-9)
    phi0 = phi_a - 30.0 / lam
    c2 = math.sqrt(2 * g_a["alpha_per_s"] * gamma) * math.sqrt(1 - phi0 / phit_a)
    assert g_a["c_slow_um_per_s"] == pytest.approx(c2, rel=1e-9)
    # the pressure reading of rho_t: phi_t = phi_0 + p_t / lambda_phi
    assert g_a["phi_t_pressure"] == pytest.approx(phi0 + g_a["p_t"] / lam, rel=1e-9)
    # the travelling-wave speed is the continuum package's, with these parameters
    from verticalization.analysis.continuum_fit import wave_speed

    expected_wave = wave_speed(g_a["alpha_per_s"], g_a["beta_per_s"], g_a["xi"], gamma,
                               phi0 / ah_a, phit_a / ah_a)
    if math.isfinite(g_a["beta_per_s"]) and g_a["beta_per_s"] > 0:
        assert g_a["c_wave_um_per_s"] == pytest.approx(expected_wave, rel=1e-9, nan_ok=True)
    # two groups: a line through two points, flagged
    assert any("two points" in n for n in fit.notes)
    assert "phi" in fit.plot().get_xlabel()


def test_interior_decay_rate_of_horizontal_cells():
    mu, r_i = 0.3, 10
    parts = []
    for k in range(16):
        r = k + 0.5
        if k < r_i:
            parts.append(cells_on_ring(annulus_count(0.6 * math.exp(mu * (r - r_i)), k), r,
                                       False, L, 0.1 * k))
            parts.append(cells_on_ring(annulus_count(0.4, k), r, True, L, 0.1 * k + 0.05))
        else:
            parts.append(cells_on_ring(annulus_count(0.2, k), r, False, L, 0.1 * k))
    frame = merge([p for p in parts if p["position"].shape[0]])
    frame["force_inplane_sum"] = np.full(frame["length"].size, 50.0)
    run = RunData([0.0, 600.0], [frame, frame], R, params=preset("paper", l0=1.0))
    fit = ContinuumFit(decay_depth=6.0, expansion={"window": (0.0, 600.0), "min_points": 2})
    g = fit.compute(run).groups[0]
    assert g["mu_per_um"] == pytest.approx(mu, rel=0.1)
    c, alpha, gamma, xi = g["c_measured_um_per_s"], g["alpha_per_s"], 1.0, g["xi"]
    assert beta_from_decay(g["mu_per_um"], 1e-3, alpha, gamma, xi) > alpha
    assert math.isnan(c) or c == 0.0                 # a colony that does not grow


def test_one_group_fits_frames():
    fit = ContinuumFit(expansion={"window": (0.0, 1200.0), "min_points": 2}).compute(
        group(1.0, 0.35, 30.0))
    assert fit.fit_points == "frames"
    assert math.isnan(fit.lambda_phi)                # identical frames: no spread in phi


def test_beta_from_decay_inverts_the_interior_root():
    cont = pytest.importorskip("verticalization.continuum.theory")
    from verticalization.continuum import ContinuumParams

    p = ContinuumParams(alpha=1.0, beta=1.25, xi=0.5, gamma=1.0, rho0=1.0, rho_t=1.5)
    c = cont.travelling_wave_speed(p)
    g = cont.interior_root(p, c)
    assert beta_from_decay(g, c, p.alpha, p.gamma, p.xi) == pytest.approx(1.25, rel=1e-10)


def test_beta_from_decay_limits_and_slow_speed():
    # gamma -> 0: the interior is pure advection-reaction, beta = alpha + c mu.
    assert beta_from_decay(0.3, 2.0, 1.0, 1e-12, 0.5) == pytest.approx(1.6)
    assert math.isnan(beta_from_decay(math.nan, 2.0, 1.0, 1.0, 0.5))
    assert slow_limit_speed(1.0, 2.0, 1.0, 4.0) == pytest.approx(2.0 * math.sqrt(0.75))
    assert math.isnan(slow_limit_speed(1.0, 2.0, 1.0, 0.5))


def test_cell_drag_of_a_resting_cell():
    params = preset("paper", l0=1.0)
    a = cell_drag(params, 1.0)
    b = cell_drag(params, 2.0)
    # eta0 l + eta1 l sqrt(delta0 / R): linear in the length (regularised adhesion aside)
    expected = params.eta0 + params.eta1 * math.sqrt(params.delta0 / params.radius)
    assert a == pytest.approx(expected, rel=0.02)
    assert b == pytest.approx(2 * a, rel=0.02)
    assert stadium_area(np.array([1.0]), np.array([[1.0, 0, 0]]), R)[0] == \
        pytest.approx(2 * R + math.pi * R**2)


def test_continuum_chain_in_si_units_catches_a_unit_error(monkeypatch):
    """The predicted c* recomputed in SI units (N, m, s) from the planted colony: a unit
    error anywhere in the chain (pN/µm vs pN µm, µm² vs m², per-cell vs per-area
    friction, volume vs number rate) changes it by powers of ten or by a factor 1.2."""
    import verticalization.analysis.continuum_fit as cfm

    groups = group(1.0, 0.35, 30.0) + group(2.0, 0.5, 45.0)
    opts = dict(peak_window=2.5, expansion={"window": (0.0, 1200.0), "min_points": 2},
                n_boot=0)
    g = ContinuumFit(**opts).compute(groups).groups[0]
    (phi_a, phit_a, ah_a) = _expected(groups[0].frame(0))
    (phi_b, _, _) = _expected(groups[2].frame(0))
    lam_si = (45.0 - 30.0) * 1e-12 / 1e-6 / (phi_b - phi_a)            # N/m
    phi0 = phi_a - 30.0 / ((45.0 - 30.0) / (phi_b - phi_a))
    zeta_si = cell_drag(groups[0].params, L) * 1e-12 / 1e-6              # N s/m
    gamma_si = lam_si * ah_a * 1e-12 / zeta_si                           # m²/s
    alpha = math.log(2.0) / (35.0 * 60.0)                                # 1/s
    c_si = math.sqrt(2 * alpha * gamma_si) * math.sqrt(1 - phi0 / phit_a)
    assert g["c_slow_um_per_s"] * 1e-6 == pytest.approx(c_si, rel=1e-9)
    # Plant a unit error (a drag in pN s/nm instead of pN s/µm): it is caught.
    monkeypatch.setattr(cfm, "cell_drag", lambda params, length: zeta_si * 1e12 * 1e-3 / 1e-6)
    bad = ContinuumFit(**opts).compute(groups).groups[0]
    assert bad["c_slow_um_per_s"] * 1e-6 != pytest.approx(c_si, rel=0.1)


def _boot_groups(speeds_a):
    """Two groups of per-run frame values of the 8-h runs' magnitudes (µm, s, pN): group A
    with its runs' measured speeds ``speeds_a`` [µm/s], group B with three equal runs."""
    def frames(phi_int, p_int, phi_t, p_t, n):
        one = {"phi_int": np.array([phi_int]), "p_int": np.array([p_int]),
               "phi_t": np.array([phi_t]), "p_t": np.array([p_t])}
        return [dict(one) for _ in range(n)]

    out = []
    for phi_int, p_int, phi_t, p_t, c_runs in ((1.09, 28.9, 1.0, 18.5, speeds_a),
                                               (1.17, 40.0, 1.1, 41.0, [1.1e-3] * 3)):
        out.append({"_per_run": {1800.0: frames(phi_int, p_int, phi_t, p_t, len(c_runs))},
                    "horizontal_footprint_um2": 5.3, "drag_per_cell": 8.6e4,
                    "alpha_per_s": math.log(2.0) / 2100.0, "xi": 0.44, "mu_per_um": 0.44,
                    "c_measured_runs_um_per_s": np.array(c_runs),
                    "c_measured_um_per_s": float(np.mean(c_runs))})
    return out


def test_wave_speed_bootstrap_reproduces_the_chain_and_resamples_the_speeds():
    """Equal runs: every replicate is the point estimate of the travelling-wave speed (the
    chain lambda, phi_0, gamma, beta(mu, c), rho_t recomputed per replicate), so its SE is 0.
    Runs with different measured speeds: beta, hence the wave speed, spreads, while eq. 2's
    c* (independent of the measured speed) does not."""
    from verticalization.analysis.continuum_fit import wave_speed

    fit = ContinuumFit(durations=[1800.0], duration=1800.0, n_boot=40, seed=3)
    groups = _boot_groups([9.4e-4] * 3)
    fit._bootstrap_inner(groups, across=True)
    lam = (40.0 - 28.9) / (1.17 - 1.09)
    phi0 = 1.09 - 28.9 / lam
    g = groups[0]
    gamma = lam * 5.3 / 8.6e4
    beta = beta_from_decay(0.44, 9.4e-4, g["alpha_per_s"], gamma, 0.44)
    assert beta > g["alpha_per_s"]                     # a steady wave exists
    for key, phi_t in (("c_wave", 1.0), ("c_wave_pressure", phi0 + 18.5 / lam)):
        want = wave_speed(g["alpha_per_s"], beta, 0.44, gamma, phi0 / 5.3, phi_t / 5.3)
        assert math.isfinite(want) and want > 0
        assert g[f"{key}_lo_um_per_s"] == pytest.approx(want, rel=1e-9)
        assert g[f"{key}_hi_um_per_s"] == pytest.approx(want, rel=1e-9)
        assert g[f"{key}_se_um_per_s"] == pytest.approx(0.0, abs=1e-9 * want)
        assert g[f"{key}_void_share"] == 0.0
    # runs with different measured speeds: beta spreads.  In the isobaric phase the wave
    # speed does not depend on beta (the paper's universality), in the non-isobaric one it
    # does; eq. 2's c* never depends on the measured speed
    for mu, spreads in ((0.44, False), (0.15, True)):
        spread = _boot_groups([9.4e-4, 1.1e-3, 1.3e-3])
        spread[0]["mu_per_um"] = mu
        fit._bootstrap_inner(spread, across=True)
        g = spread[0]
        assert g["c_wave_void_share"] == 0.0
        assert (g["c_wave_se_um_per_s"] > 1e-2 * g["c_wave_lo_um_per_s"]) == spreads
        assert (g["c_wave_lo_um_per_s"] < 0.99 * g["c_wave_hi_um_per_s"]) == spreads
        assert g["c_slow_se_um_per_s"] == pytest.approx(0.0, abs=1e-12)
    # no steady wave where beta <= alpha (slow fronts, flat interior): void, not a number
    void = _boot_groups([6e-4] * 3)
    void[0]["mu_per_um"] = 0.02
    fit._bootstrap_inner(void, across=True)
    assert void[0]["c_wave_void_share"] == 1.0 and math.isnan(void[0]["c_wave_se_um_per_s"])
