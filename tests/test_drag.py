"""The constrained mobility solve against a dense solve of the KKT system."""

import numpy as np
import pytest

from verticalization.abm.drag import constrained_velocity, friction_matrix


def _dense(n, Fr, Fn, l, eta0, eta1R, A0, A1, A2):
    # [Z  -e] [q̇]   [F]
    # [eᵀ  0] [λ] = [0],  e = (0, n): Z q̇ = F + λ e with n·ṅ = 0.
    Z = friction_matrix(l, eta0, eta1R, A0, A1, A2)
    e = np.concatenate([np.zeros(3), n])
    K = np.zeros((7, 7))
    K[:6, :6] = Z
    K[:6, 6] = -e
    K[6, :6] = e
    rhs = np.concatenate([Fr, Fn, [0.0]])
    sol = np.linalg.solve(K, rhs)
    return sol[:3], sol[3:6]


def _random_case(rng):
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    l = rng.uniform(0.2, 4.0)
    # Moments of a non-negative density on [-l/2, l/2]: A0 A2 >= A1².
    s = np.linspace(-l / 2, l / 2, 201)
    a = np.clip(rng.normal(size=3) @ np.vstack([np.ones_like(s), s, s**2]), 0, None) + 1e-3
    A0, A1, A2 = (np.trapezoid(a * s**k, s) for k in range(3))
    return n, rng.normal(size=3), rng.normal(size=3), l, A0, A1, A2


@pytest.mark.parametrize("eta0,eta1R", [(2000.0, 2.5e5), (20.0, 2.5e5), (1e-3, 0.1)])
def test_matches_dense_kkt_and_keeps_n_unit(eta0, eta1R):
    rng = np.random.default_rng(1)
    for _ in range(200):
        n, Fr, Fn, l, A0, A1, A2 = _random_case(rng)
        vr, vn = np.empty(3), np.empty(3)
        constrained_velocity(n, Fr, Fn, l, eta0, eta1R, A0, A1, A2, vr, vn)
        dr, dn = _dense(n, Fr, Fn, l, eta0, eta1R, A0, A1, A2)
        scale = max(np.abs(dr).max(), np.abs(dn).max())
        assert np.allclose(vr, dr, rtol=1e-9, atol=1e-12 * scale)
        assert np.allclose(vn, dn, rtol=1e-9, atol=1e-12 * scale)
        assert abs(n @ vn) <= 1e-10 * np.linalg.norm(vn) + 1e-300


def test_dissipation_is_positive_and_equals_power():
    # For the constrained solution, power input F·q̇ equals 2 P = q̇ᵀ Z q̇ > 0.
    rng = np.random.default_rng(2)
    for _ in range(50):
        n, Fr, Fn, l, A0, A1, A2 = _random_case(rng)
        vr, vn = np.empty(3), np.empty(3)
        constrained_velocity(n, Fr, Fn, l, 2000.0, 2.5e5, A0, A1, A2, vr, vn)
        q = np.concatenate([vr, vn])
        Z = friction_matrix(l, 2000.0, 2.5e5, A0, A1, A2)
        power = np.concatenate([Fr, Fn]) @ q
        assert power > 0
        assert np.isclose(power, q @ Z @ q, rtol=1e-9)


def test_free_rod_translates_with_ambient_drag():
    n = np.array([1.0, 0.0, 0.0])
    vr, vn = np.empty(3), np.empty(3)
    F = np.array([0.3, -0.2, 0.5])
    constrained_velocity(n, F, np.zeros(3), 2.0, 10.0, 0.0, 0.0, 0.0, 0.0, vr, vn)
    assert np.allclose(vr, F / (10.0 * 2.0))
    assert np.allclose(vn, 0.0)
