"""Supplementary Fig. 3: Euler buckling (Case I) against the line of cells (Case II)."""

import math

import numpy as np
import pytest

import verticalization as v
from verticalization.theory import cell_line as cl
from verticalization.theory import closed_forms as cf

P = v.preset("paper")
R = P.radius


def stiffnesses(l):
    return (cf.vertical_stiffness(l, R, P.E_cyl, P.sigma_cyl),
            cf.rotational_stiffness(l, R, P.E_cyl, P.E_sph, P.sigma_cyl, P.sigma_sph))


def test_euler_first_mode_is_the_longest():
    kappa, L = 2.0, 50.0
    n, F1 = cl.euler_first_mode(L, kappa)
    q = np.arange(1, 30) * math.pi / L
    assert n == 1 and F1 == pytest.approx(cl.euler_critical_load(q, kappa).min())
    assert np.all(np.diff(cl.euler_critical_load(q, kappa)) > 0)


@pytest.mark.parametrize("l", [1.0, 2.0, 4.0])
def test_paper_continuum_form_selects_the_highest_mode(l):
    k_z, b3 = stiffnesses(l)
    c = cl.continuum_coefficients(l, R, k_z, b3)
    a = c["spacing"]
    q = np.linspace(0.01, math.pi / a, 60)
    F = cl.continuum_critical_load(q, c["lambda1"], c["lambda2"], c["c1"], c["c2"], c["c3"])
    assert np.all(np.diff(F) < 0)  # falls with q: first unstable at the cell scale
    assert cl.first_unstable_mode(F, q)[0] == pytest.approx(math.pi / a)
    assert F[0] == pytest.approx(c["lambda2"] / c["c2"], rel=1e-3)


def test_continuum_limits_flexible_chain_and_rotations_only():
    lam1, lam2, c1, c2 = 2.0, 3.0, 1.5, 0.7
    q = np.array([0.5, 1.0, 2.0])
    # no coupling: min of the chain mode lambda1/(c1 q²) and the rotation lambda2/c2
    F = cl.continuum_critical_load(q, lam1, lam2, c1, c2, 0.0)
    assert np.allclose(F, np.minimum(lam1 / (c1 * q**2), lam2 / c2))


def test_ring_hessian_is_the_exact_contraction_linearised():
    l, n = 1.0, 6
    k_z, b3 = stiffnesses(l)
    K, D = cl._ring_hessians(n, l, R, k_z, b3)
    rng = np.random.default_rng(3)
    v0 = rng.normal(size=2 * n)
    eps = 1e-4
    x = lambda s: cl.ring_contraction(s * v0[0::2], s * v0[1::2], l, R)
    num = (x(eps) - 2 * x(0.0) + x(-eps)) / eps**2
    assert num == pytest.approx(v0 @ D @ v0, rel=1e-6)


@pytest.mark.parametrize("l", [1.0, 2.0, 4.0])
def test_discrete_line_bloch_band_matches_ring_and_continuum(l):
    k_z, b3 = stiffnesses(l)
    n = 24
    F_ring, _ = cl.discrete_ring_modes(n, l, R, k_z, b3)
    q = 2 * math.pi * np.arange(0, n // 2 + 1) / n
    F_band = cl.discrete_critical_loads(q, l, R, k_z, b3)
    assert F_ring[0] == pytest.approx(F_band.min(), rel=1e-9)
    c = cl.continuum_coefficients(l, R, k_z, b3)
    assert cl.discrete_critical_loads(1e-4, l, R, k_z, b3) == pytest.approx(
        c["lambda2"] / c["c2"], rel=1e-6)


@pytest.mark.parametrize("l", [0.9, 1.25, 2.0, 3.0, 5.0])
def test_discrete_line_of_model_cells_band_is_flat_and_localisation_is_cheap(l):
    """With the model cell's own stiffnesses the discrete band is lowest at q -> 0 (the
    continuum form's highest-mode selection does not survive the discreteness), but it is
    flat: a single tilted cell goes unstable within a factor < 2 of the extended mode."""
    l = l * R
    k_z, b3 = stiffnesses(l)
    q = np.linspace(1e-3, math.pi, 200)
    F = cl.discrete_critical_loads(q, l, R, k_z, b3)
    assert np.argmin(F) == 0
    assert 1.3 < F[-1] / F[0] < 4.0
    single = cl.single_cell_critical_load(l, R, b3)
    assert 1.0 < single / F[0] < (1 + l / (2 * R)) / (1 + l / (4 * R)) + 1e-12
