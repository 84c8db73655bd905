"""Numerics of the real model cell against the closed forms (engine's surface energy)."""

import math

import numpy as np
import pytest

import verticalization as v

pytest.importorskip("verticalization.abm.surface")

from verticalization.theory import (ModelCell, Pistons, compression_threshold,  # noqa: E402
                                    peeling_threshold, stable_angle, stiffness_matrix)
from verticalization.theory import closed_forms as cf  # noqa: E402

P = v.preset("paper")
R = P.radius
LENGTHS = (0.2, 0.5, 1.0, 1.25, 2.0, 3.0, 5.0, 6.0)  # in R


def cell(l_R, rest=0.04, eps=0.0):
    p = P.replace(rest_penetration=rest)
    return ModelCell.from_params(p, l=l_R * R, eps=eps)


def args(c):
    return (c.l, c.R, c.E_cyl, c.E_sph, c.S_cyl, c.S_sph)


@pytest.mark.parametrize("rest", [0.01, 0.04, 0.1])
def test_delta0_is_the_minimum_of_the_surface_energy(rest):
    c = cell(1.25, rest)
    assert R - c.rest_height() == pytest.approx(c.delta0, rel=1e-9)
    assert c.delta0 == pytest.approx(rest * R, rel=1e-12)


@pytest.mark.parametrize("rest", [0.01, 0.04, 0.1])
def test_b3_and_p_t_equal_closed_forms_for_all_lengths(rest):
    for l in LENGTHS:
        c = cell(l, rest)
        res = compression_threshold(c)
        assert res.H_s[1, 1] == pytest.approx(cf.rotational_stiffness(*args(c)), rel=1e-7)
        assert res.H_s[0, 0] == pytest.approx(cf.vertical_stiffness(c.l, R, c.E_cyl, c.S_cyl),
                                              rel=1e-7)
        assert res.p_t == pytest.approx(cf.compression_threshold(*args(c)), rel=1e-7)
        # z and theta decouple, and the mode that goes unstable is the tilt
        assert abs(res.H_s[0, 1]) < 1e-8 * abs(res.H_s[0, 0])
        assert abs(res.mode[1]) == pytest.approx(1.0, abs=1e-8)


def test_engine_regularisation_does_not_move_p_t():
    c0, c1 = cell(1.25), cell(1.25, eps=P.adhesion_cutoff * R)
    assert compression_threshold(c1).p_t == pytest.approx(compression_threshold(c0).p_t,
                                                          rel=1e-9)


def test_p_t_converges_under_step_refinement():
    c = cell(1.25)
    exact = cf.compression_threshold(*args(c))
    errs = [abs(compression_threshold(c, step=s).p_t / exact - 1) for s in (0.4, 0.2, 0.1)]
    assert errs[0] / errs[1] == pytest.approx(16.0, rel=0.2)  # Richardson: O(h^4)
    assert errs[1] / errs[2] == pytest.approx(16.0, rel=0.2)
    errs = [abs(compression_threshold(c, piston_step=s).p_t / exact - 1) for s in (8.0, 4.0, 2.0)]
    assert errs[0] > errs[1] > errs[2]
    assert abs(compression_threshold(c).p_t / exact - 1) < 1e-8


def test_p_t_converges_under_piston_refinement():
    c = cell(2.0)
    exact = cf.compression_threshold(*args(c))
    errs = [abs(compression_threshold(c, n_side=n, n_cap=n, rule="uniform").p_t / exact - 1)
            for n in (20, 40, 80)]
    assert errs[0] > errs[1] > errs[2]
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.15)  # mid-point rule: O(n^-2)
    assert errs[1] / errs[2] == pytest.approx(4.0, rel=0.15)
    g = compression_threshold(c, n_side=8, n_cap=8, rule="gauss").p_t
    assert g == pytest.approx(exact, rel=1e-7)


def test_pistons_perimeter_and_rest_contact():
    c = cell(2.0)
    pist = Pistons.around(c, 10, 10)
    assert pist.perimeter == pytest.approx(2 * c.l + 2 * math.pi * R)
    assert np.allclose(pist.displacements(c.z0, 0.0), 0.0, atol=1e-14)


def test_stiffness_matrix_eigenvalues_change_sign_at_p_t():
    c = cell(1.25)
    res = compression_threshold(c)
    below = np.linalg.eigvals(stiffness_matrix(res, 0.99 * res.p_t, c.l, P.eta0))
    above = np.linalg.eigvals(stiffness_matrix(res, 1.01 * res.p_t, c.l, P.eta0))
    assert np.all(below.real < 0) and np.sum(above.real > 0) == 1


def test_short_cells_unstable_without_load():
    c = cell(0.5)
    assert compression_threshold(c).unstable_at_rest
    assert peeling_threshold(c).unstable_at_rest


def test_stable_angle_is_linear_for_small_torque():
    c = cell(3.0)
    b3 = cf.rotational_stiffness(*args(c))
    tau = 1e-4 * cf.peeling_threshold(*args(c))
    assert stable_angle(c, tau) == pytest.approx(tau / b3, rel=1e-4)


def test_peeling_numerics_vs_closed_form():
    """tau_t ~ l² for long cells, with the exact-energy prefactor (1 + sqrt 2)/3, i.e. 1.61x
    the Supplement's delta0 E0 l² / 2; 2 b3 delta0 / l underestimates the torque."""
    t = {l: peeling_threshold(cell(l)) for l in (4.0, 5.0, 6.0)}
    slope = math.log(t[6.0].tau_detach / t[4.0].tau_detach) / math.log(6.0 / 4.0)
    assert slope == pytest.approx(2.0, abs=0.06)
    c = cell(6.0)
    assert t[6.0].tau_detach == pytest.approx(
        cf.peeling_threshold_long_cell_exact(c.l, c.delta0, c.E_cyl), rel=0.02)
    for l in (1.25, 2.0, 6.0):
        c = cell(l)
        pk = peeling_threshold(c)
        assert pk.b3 == pytest.approx(cf.rotational_stiffness(*args(c)), rel=1e-7)
        assert pk.tau_detach > 1.5 * cf.peeling_threshold(*args(c))
        # past detachment the lifted end's Heaviside adhesion is lost: the torque jumps by
        # pi R S_sph delta0 and then falls: the fold
        assert pk.tau_fold - pk.tau_detach == pytest.approx(
            math.pi * R * c.S_sph * c.delta0 * math.cos(pk.theta_detach), rel=0.02)


@pytest.mark.parametrize("rest", [0.01, 0.1])
def test_peeling_other_adhesions(rest):
    c = cell(6.0, rest)
    pk = peeling_threshold(c)
    assert pk.tau_detach == pytest.approx(
        cf.peeling_threshold_long_cell_exact(c.l, c.delta0, c.E_cyl), rel=0.05)


def test_peeling_converges_under_step_refinement():
    c = cell(2.0)
    exact = cf.rotational_stiffness(*args(c))
    errs = [abs(peeling_threshold(c, step=s).b3 / exact - 1) for s in (0.4, 0.2, 0.1)]
    assert errs[0] / errs[1] == pytest.approx(16.0, rel=0.2)
    assert errs[1] / errs[2] == pytest.approx(16.0, rel=0.2)
    assert abs(peeling_threshold(c).b3 / exact - 1) < 1e-8
