"""Radial density profiles (Fig. 3b) and surface pressures (Supplementary Figs. 10a, 12)
on colonies with a known density step."""

from __future__ import annotations

import math

import numpy as np
import pytest

from test_analysis_synthetic import R, run_from, step_colony
from verticalization.analysis.cells import footprint_perimeter
from verticalization.analysis.pressure import (PressureField, PressureVsLength,
                                               force_per_area, surface_pressure)
from verticalization.analysis.profiles import RadialProfiles, interface_radius
from verticalization.errors import ConfigError

RHO_V, RHO_H = 0.45, 0.2
L_H, L_V = 1.6, 1.2


def _step_run(r1_of_frame, r2=14, n_frames=3):
    frames = [step_colony(RHO_V, RHO_H, r1_of_frame(k), r2, L_H, L_V, phase=0.3 * k)[0]
              for k in range(n_frames)]
    return run_from(np.arange(n_frames) * 300.0, frames)


def test_interface_of_a_step_and_robustness():
    r = np.array([0.5] * 3 + [1.5] * 5 + [2.5] * 8 + [3.5] * 10 + [4.5] * 12)
    vert = r < 3.0
    assert interface_radius(r, vert) == 3.0
    stray = vert.copy()
    stray[-1] = True                      # one vertical cell in the periphery
    assert interface_radius(r, stray) == 3.0
    assert math.isnan(interface_radius(r, np.zeros_like(vert)))
    assert math.isnan(interface_radius(np.zeros(0), np.zeros(0, bool)))


def test_profiles_recover_a_density_step_with_and_without_shift():
    run = _step_run(lambda k: 6 + k)        # the interface moves outwards: 6, 7, 8 µm
    prof = RadialProfiles(dr=1.0, r_range=(-6.0, 6.0)).compute(run)
    assert [float(v) for v in prof.interface_radii[0]] == [6.0, 7.0, 8.0]
    inside, outside = prof.r < 0, prof.r > 0
    # Densities from whole cell counts per annulus: within rounding of one cell per annulus.
    assert prof.rho_v[inside] == pytest.approx(RHO_V, abs=0.03)
    assert np.all(prof.rho_h[inside] == 0.0)
    assert prof.rho_h[outside] == pytest.approx(RHO_H, abs=0.02)
    assert np.all(prof.rho_v[outside] == 0.0)
    xi = math.pi * R**2 / (2 * R * L_H + math.pi * R**2)
    assert prof.xi == pytest.approx(xi)
    assert prof.rho_tot == pytest.approx(prof.rho_h + xi * prof.rho_v)
    # Unshifted, the step is smeared over the three interface radii.
    plain = RadialProfiles(dr=1.0, shift=False, r_range=(0.0, 14.0)).compute(run)
    assert plain.rho_v[1:6] == pytest.approx(RHO_V, abs=0.03)  # annulus 0: one cell
    assert plain.rho_v[9:].max() == 0.0
    assert 0 < plain.rho_v[6] < RHO_V
    ax = prof.plot()
    assert "shifted" in ax.get_xlabel() and "µm" in ax.get_ylabel()


def test_profiles_average_over_runs_and_take_a_given_xi():
    a = _step_run(lambda k: 5)
    b = _step_run(lambda k: 8)
    prof = RadialProfiles(r_range=(-5.0, 5.0), xi=0.5).compute([a, b])
    assert prof.run_rho_v.shape == (2, 10)
    assert prof.xi == 0.5
    # (the innermost annulus of run a holds a single cell: excluded)
    assert prof.rho_v[(prof.r < 0) & (prof.r > -4)] == pytest.approx(RHO_V, abs=0.03)
    with pytest.raises(ConfigError):
        RadialProfiles(r_range=(1.0, 0.0))


def _pressured(frame, pressure_of_r):
    r = np.hypot(frame["position"][:, 0], frame["position"][:, 1])
    per = footprint_perimeter(frame["length"], frame["director"], R)
    return {**frame, "force_inplane_sum": pressure_of_r(r) * per}


def test_surface_pressure_and_force_per_area_of_one_cell():
    cell = {"length": np.array([2.0]), "director": np.array([[0.6, 0.0, 0.8]]),
            "force_inplane_sum": np.array([100.0])}
    L = 2.0 * 0.6
    assert surface_pressure(cell, R)[0] == pytest.approx(100.0 / (2 * L + 2 * math.pi * R))
    assert force_per_area(cell, R)[0] == pytest.approx(100.0 / (2 * R * L + math.pi * R**2))
    with pytest.raises(ConfigError, match="force_inplane_sum"):
        surface_pressure({"length": cell["length"], "director": cell["director"]}, R)


def test_pressure_field_recovers_a_radial_pressure_profile():
    frame, _ = step_colony(RHO_V, RHO_H, 5, 12, L_H, L_V)
    run = run_from([0.0], [_pressured(frame, lambda r: 40.0 - 2.0 * r)])
    field = PressureField(dr=1.0, p_bins=20, p_max=50.0).compute(run)
    centres = 0.5 * (field.r_edges[1:] + field.r_edges[:-1])
    assert field.mean_pressure == pytest.approx(40.0 - 2.0 * centres, abs=1e-9)
    assert field.fraction.sum() == pytest.approx(1.0)
    assert field.fraction.shape == (12, 20)
    assert "pressure" in field.plot().get_ylabel()


def test_force_sum_proportional_to_perimeter_gives_constant_pressure():
    rng = np.random.default_rng(3)
    frame, _ = step_colony(RHO_V, RHO_H, 7, 12, L_H, L_V)
    frame["length"] = rng.uniform(0.8, 3.0, frame["length"].size)
    frame["position"][:, 2] = np.where(frame["director"][:, 2] > 0.5,
                                       R - 0.03 + 0.5 * frame["length"], R - 0.03)
    run = run_from([0.0], [_pressured(frame, lambda r: np.full(r.size, 25.0))])
    pvl = PressureVsLength(length_bins=np.arange(0.75, 3.1, 0.25), min_count=1).compute(run)
    ok = np.isfinite(pvl.mean_p_h)
    assert ok.sum() == 0  # only vertical cells inside the interface: no horizontal bins
    assert pvl.mean_p_v == pytest.approx(25.0)
    # Mix horizontal cells into the interior: a mixed core of alternating orientations.
    mixed = dict(frame)
    inner = np.hypot(frame["position"][:, 0], frame["position"][:, 1]) < 5.0
    flip = inner & (np.arange(inner.size) % 3 == 0)
    d = frame["director"].copy()
    d[flip] = [1.0, 0.0, 0.0]
    z = frame["position"].copy()
    z[flip, 2] = R - 0.03
    mixed.update(director=d, position=z)
    run = run_from([0.0], [_pressured(mixed, lambda r: np.full(r.size, 25.0))])
    pvl = PressureVsLength(length_bins=np.arange(0.75, 3.1, 0.25), min_count=1).compute(run)
    ok = np.isfinite(pvl.mean_p_h)
    assert ok.sum() >= 4
    assert pvl.mean_p_h[ok] == pytest.approx(25.0)
    assert pvl.slope_p == pytest.approx(0.0, abs=1e-9)
    assert pvl.slope_f < -0.05           # force per area falls with length
    # f = p x perimeter / area per cell: in each length bin [a, b] the ratio of the bin
    # means lies between g(b) and g(a), g(L) = (2L + 2 pi R) / (2 R L + pi R²) decreasing
    g = (lambda L: (2 * L + 2 * np.pi * R) / (2 * R * L + np.pi * R**2))
    edges = np.arange(0.75, 3.1, 0.25)
    ratio = pvl.mean_f_h[ok] / pvl.mean_p_h[ok]
    assert np.all(ratio <= g(edges[:-1][ok]) + 1e-12)
    assert np.all(ratio >= g(edges[1:][ok]) - 1e-12)
    axes = pvl.plot(quantity="force")
    assert "area" in axes.get_ylabel()
