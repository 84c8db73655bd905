"""Tests of the cell-surface energy kernels (Supplementary "Cell-to-surface interactions").

The closed-form kernels of :mod:`verticalization.abm.surface` are checked
against a slow, obviously-correct reference (scipy quadrature of the
integrands, written here from the paper's equations), against finite
differences of their own energy, and against the analytic limits: the free
horizontal cell rests at delta0, a vertical cell is a Hertz sphere.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import IntegrationWarning, quad
from scipy.optimize import brentq

from verticalization import preset
from verticalization.abm.surface import (
    _khalf,
    contact_moments,
    horizontal_curvature,
    surface_all,
    surface_energy,
    surface_energy_grad,
)
from verticalization.params import penetration_from_adhesion

P = preset("paper")
R = P.radius
MOD = (P.E_cyl, P.E_sph, P.sigma_cyl, P.sigma_sph)
EPS = P.adhesion_cutoff * R  # 1e-3 R
# a set with unequal moduli, so that a swapped term cannot hide
MOD2 = (1.3 * P.E_cyl, 40.0 * P.E_sph, 0.7 * P.sigma_cyl, 2.5 * P.sigma_sph)


# --------------------------------------------------------------------------- reference
def _g_ref(d, eps):
    """Regularised delta^(1/2): eps^(1/2) g(delta/eps) below eps, g(x) = (5x^2 - 3x^3)/2."""
    if d <= 0.0:
        return 0.0
    if d >= eps:
        return math.sqrt(d)
    x = d / eps
    return math.sqrt(eps) * (5.0 * x * x - 3.0 * x**3) / 2.0


def _h_ref(d, eps):
    """Regularised Θ(delta): smoothstep 3x^2 - 2x^3 below eps."""
    if d <= 0.0:
        return 0.0
    if d >= eps:
        return 1.0
    x = d / eps
    return 3.0 * x * x - 2.0 * x**3


def _quad_pieces(f, z, nz, l, eps):
    """∫_{-l/2}^{l/2} f(s) ds, split where delta(s) = R - z - s nz crosses 0 and eps."""
    h = 0.5 * l
    cuts = [-h, h]
    for level in (0.0, eps):
        if nz != 0.0:
            s = (R - z - level) / nz
            if -h < s < h:
                cuts.append(s)
    cuts = sorted(set(cuts))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IntegrationWarning)
        return sum(quad(f, a, b, epsabs=0.0, epsrel=1e-13, limit=400)[0]
                   for a, b in zip(cuts[:-1], cuts[1:]))


def _reference_energy(z, nz, l, E_cyl, E_sph, S_cyl, S_sph, eps):
    """E_el + E_ad by quadrature of the paper's integrand (signed nz, no symmetry used)."""
    c, q, rR = 1.0 - nz * nz, nz * nz, math.sqrt(R)

    def integrand(s):
        d = (R - z) - s * nz  # R - z first: exact near contact
        dp = max(d, 0.0)
        return (E_cyl * c * dp**2 + E_sph * (4.0 / 3.0) * rR * q * dp**1.5
                - S_cyl * rR * c * _g_ref(d, eps) - S_sph * math.pi * R * q * _h_ref(d, eps))

    return _quad_pieces(integrand, z, nz, l, eps)


def _reference_moments(z, nz, l, eps):
    """∫ s^k a(s) ds, k = 0, 1, 2, by quadrature."""
    c, q, rR = 1.0 - nz * nz, nz * nz, math.sqrt(R)

    def a(s, k):
        d = (R - z) - s * nz  # R - z first: exact near contact
        return s**k * (rR * c * _g_ref(d, eps) + math.pi * R * q * _h_ref(d, eps))

    return tuple(_quad_pieces(lambda s, k=k: a(s, k), z, nz, l, eps) for k in range(3))


def _reference_grad(z, nz, l, E_cyl, E_sph, S_cyl, S_sph, eps):
    """(dE/dz, dE/dnz) by quadrature of the differentiated integrand (eps > 0 only)."""
    assert eps > 0.0
    c, q, rR = 1.0 - nz * nz, nz * nz, math.sqrt(R)

    def dg(d):  # d/d delta of _g_ref
        if d <= 0.0:
            return 0.0
        if d >= eps:
            return 0.5 / math.sqrt(d)
        x = d / eps
        return (5.0 * x - 4.5 * x * x) / math.sqrt(eps)

    def dh(d):
        if d <= 0.0 or d >= eps:
            return 0.0
        x = d / eps
        return 6.0 * x * (1.0 - x) / eps

    def dens(d):  # energy density and its derivative in delta (c, q fixed)
        dp = max(d, 0.0)
        e = (E_cyl * c * dp**2 + E_sph * (4.0 / 3.0) * rR * q * dp**1.5
             - S_cyl * rR * c * _g_ref(d, eps) - S_sph * math.pi * R * q * _h_ref(d, eps))
        de = (2.0 * E_cyl * c * dp + 2.0 * E_sph * rR * q * math.sqrt(dp)
              - S_cyl * rR * c * dg(d) - S_sph * math.pi * R * q * dh(d))
        return e, de

    def dens_dnz(d):  # explicit derivative through c = 1 - nz^2, q = nz^2
        dp = max(d, 0.0)
        return 2.0 * nz * (-(E_cyl * dp**2 - S_cyl * rR * _g_ref(d, eps))
                           + (4.0 / 3.0) * E_sph * rR * dp**1.5
                           - S_sph * math.pi * R * _h_ref(d, eps))

    dz = -_quad_pieces(lambda s: dens(R - z - s * nz)[1], z, nz, l, eps)
    dn = _quad_pieces(lambda s: dens_dnz(R - z - s * nz) - s * dens(R - z - s * nz)[1],
                      z, nz, l, eps)
    return dz, dn


# --------------------------------------------------------------------------- samples
SPECIAL_NZ = (0.0, 1e-12, -1e-9, 1e-6, -1e-3, 1.0, -1.0)


def _samples(n, seed, eps, margin=0.0):
    """(z, nz, l) spread over no, partial and full contact and the special n_z.

    ``margin`` keeps delta(±l/2) at least that far from 0 and eps (for finite
    differences of the exact law).
    """
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        l = float(rng.uniform(0.05, 5.0)) * R
        nz = float(SPECIAL_NZ[rng.integers(len(SPECIAL_NZ))] if rng.random() < 0.4
                   else rng.uniform(-1.0, 1.0))
        hu = 0.5 * l * abs(nz)
        kind = rng.integers(5)
        if kind == 0:  # no contact
            d0 = -hu - float(rng.uniform(0.0, 0.2)) * R
        elif kind == 1:  # partial contact
            d0 = float(rng.uniform(-hu, hu))
        elif kind == 2:  # near the regularisation depth and the contact edge
            d0 = hu + float(rng.uniform(-3.0, 3.0)) * max(eps, 1e-4 * R)
        else:  # full contact
            d0 = hu + float(rng.uniform(0.0, 0.3)) * R
        edges = (d0 - hu, d0 + hu)
        if margin > 0.0 and any(abs(e - lev) < margin for e in edges for lev in (0.0, eps)):
            continue
        out.append((R - d0, nz, l))
    return out


def _scale(z, nz, l, mod, eps):
    """Magnitudes of the elastic and adhesive parts, summed: the natural tolerance scale."""
    el = np.abs(surface_energy_grad(z, nz, l, R, mod[0], mod[1], 0.0, 0.0, eps))
    ad = np.abs(surface_energy_grad(z, nz, l, R, 0.0, 0.0, mod[2], mod[3], eps))
    return el + ad


# --------------------------------------------------------------------------- tests
@pytest.mark.parametrize("eps", [0.0, EPS, 0.05 * R])
@pytest.mark.parametrize("mod", [MOD, MOD2])
def test_energy_matches_quadrature(eps, mod):
    for z, nz, l in _samples(120, seed=11, eps=eps):
        E = surface_energy(z, nz, l, R, *mod, eps)
        ref = _reference_energy(z, nz, l, *mod, eps)
        scale = _scale(z, nz, l, mod, eps)[0]
        assert abs(E - ref) <= 1e-11 * scale + 1e-300, (z, nz, l, E, ref)


@pytest.mark.parametrize("eps", [0.0, EPS, 0.05 * R])
def test_moments_match_quadrature(eps):
    for z, nz, l in _samples(120, seed=12, eps=eps):
        A = contact_moments(z, nz, l, R, eps)
        ref = _reference_moments(z, nz, l, eps)
        for k in range(3):
            # odd A1 is small by cancellation: measure it against A0 (l/2)^k
            tol = 1e-11 * ref[0] * (0.5 * l) ** k
            assert abs(A[k] - ref[k]) <= tol + 1e-300, (k, z, nz, l, A, ref)
        if ref[0] == 0.0:
            assert A == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("mod", [MOD, MOD2])
def test_gradient_matches_quadrature(mod):
    eps = 0.05 * R
    for z, nz, l in _samples(60, seed=13, eps=eps):
        _, dz, dn = surface_energy_grad(z, nz, l, R, *mod, eps)
        rz, rn = _reference_grad(z, nz, l, *mod, eps)
        scale = _scale(z, nz, l, mod, eps)
        assert abs(dz - rz) <= 1e-10 * scale[1] + 1e-300, (z, nz, l, dz, rz)
        assert abs(dn - rn) <= 1e-10 * (scale[2] + scale[1] * l) + 1e-300, (z, nz, l, dn, rn)


def _fd(f, x, h):
    return (f(x + h) - f(x - h)) / (2.0 * h)


@pytest.mark.parametrize("eps,margin", [(0.0, 2e-3 * R), (EPS, 0.0), (0.05 * R, 0.0)])
@pytest.mark.parametrize("mod", [MOD, MOD2])
def test_gradient_is_minus_force_finite_differences(eps, margin, mod):
    """dE/dz and dE/dnz equal central differences of the kernel's own energy.

    Exact law: away from the kinks (contact edge crossing an end); eps > 0: everywhere.
    The energy is C^1 only, and its features live on the scale of the deepest
    penetration delta_max (and of eps): the step is a millionth of that, so the
    difference errs by ~1e-6 relative wherever the stencil lies.
    """
    for z, nz, l in _samples(150, seed=14, eps=eps, margin=margin):
        dmax = (R - z) + 0.5 * l * abs(nz)
        if dmax <= 0.0:
            assert surface_energy_grad(z, nz, l, R, *mod, eps) == (0.0, 0.0, 0.0)
            continue
        if dmax < 1e-7 * R:
            continue  # features finer than z can resolve: covered by the quadrature tests
        if eps == 0.0 and abs(nz) < 1e-3 and R - z < margin:
            continue  # horizontal cell about to detach: force ~ delta^(-1/2)
        step = 1e-6 * min(dmax, eps if eps > 0.0 else R)
        _, dz, dn = surface_energy_grad(z, nz, l, R, *mod, eps)
        zp, zm = z + step, z - step
        fz = (surface_energy(zp, nz, l, R, *mod, eps)
              - surface_energy(zm, nz, l, R, *mod, eps)) / (zp - zm)
        np_, nm = nz + step / l, nz - step / l
        fn = (surface_energy(z, np_, l, R, *mod, eps)
              - surface_energy(z, nm, l, R, *mod, eps)) / (np_ - nm)
        scale = _scale(z, nz, l, mod, eps)
        roundoff = 1e-15 * scale[0] / step  # cancellation in the difference itself
        assert abs(dz - fz) <= 1e-5 * scale[1] + roundoff, (z, nz, l, dz, fz)
        assert abs(dn - fn) <= 1e-5 * (scale[2] + scale[1] * l) + roundoff * l, (z, nz, l, dn, fn)


@pytest.mark.parametrize("eps", [0.0, EPS])
def test_free_horizontal_cell_rests_at_delta0(eps):
    """Supplementary "Cell-to-surface interactions": delta0 = (1/R)(R^2 Sigma0/(4 E0))^(2/3)."""
    delta0 = penetration_from_adhesion(P.sigma_cyl, R, P.E_cyl)
    assert delta0 == pytest.approx(P.delta0, rel=1e-14)
    assert delta0 == pytest.approx(P.rest_penetration * R, rel=1e-12)
    l = P.l0
    z0 = brentq(lambda z: surface_energy_grad(z, 0.0, l, R, *MOD, eps)[1],
                R - 10.0 * delta0, R - 0.1 * delta0, xtol=1e-16, rtol=1e-15)
    assert R - z0 == pytest.approx(delta0, rel=1e-12)
    E, dz, dn = surface_energy_grad(R - delta0, 0.0, l, R, *MOD, eps)
    # at the rest point, S R^(1/2) = 4 E delta0^(3/2): E = l (E d^2 - S R^(1/2) d^(1/2)) = -3 E l d^2
    assert E == pytest.approx(-3.0 * P.E_cyl * l * delta0**2, rel=1e-12)
    assert abs(dz) <= 1e-12 * P.sigma_cyl * math.sqrt(R / delta0) * l
    assert dn == 0.0
    # a minimum in z: d^2E/dz^2 = l (2 E + S R^(1/2) d^(-3/2) / 4) = 3 E l
    kzz = _fd(lambda x: surface_energy_grad(x, 0.0, l, R, *MOD, eps)[1], R - delta0, 1e-7 * R)
    assert kzz == pytest.approx(3.0 * P.E_cyl * l, rel=1e-6)


def test_horizontal_curvature_and_tilt_instability():
    """d^2E/dnz^2 at nz = 0 (closed form) against differences of dE/dnz; the paper's
    horizontal rest point is stable only for l > l_c = 0.825 R (docs/surface.md)."""
    d0 = P.delta0
    for eps in (0.0, EPS, 3.0 * d0):  # the last puts the rest height inside the soft zone
        for mod in (MOD, MOD2):
            for l in (0.3 * R, P.l0, 4.0 * R):
                for z in (R - d0, R - 0.3 * R, R - 0.5 * d0):
                    k = horizontal_curvature(z, l, R, *mod, eps)
                    fd = _fd(lambda x: surface_energy_grad(z, x, l, R, *mod, eps)[2], 0.0, 1e-6)
                    assert k == pytest.approx(fd, rel=1e-8, abs=1e-12)
    Ec, Es, Sc, Ss = MOD
    lc = math.sqrt(8.0 * (math.pi * R * Ss - (4.0 / 3.0) * Es * math.sqrt(R) * d0**1.5
                          - 3.0 * Ec * d0**2) / Ec)
    assert lc / R == pytest.approx(0.825, abs=5e-4)
    assert horizontal_curvature(R - d0, 0.99 * lc, R, *MOD, EPS) < 0.0
    assert horizontal_curvature(R - d0, 1.01 * lc, R, *MOD, EPS) > 0.0
    assert horizontal_curvature(R - d0, P.l0, R, *MOD, EPS) > 0.0  # l0 = 1 µm > l_c = 0.66 µm


def test_even_in_nz():
    """n and -n are the same cell: E, dE/dz, A0, A2 even; dE/dnz, A1 odd (bit for bit)."""
    for eps in (0.0, EPS):
        for z, nz, l in _samples(100, seed=15, eps=eps):
            a = surface_all(z, nz, l, R, *MOD2, eps)
            b = surface_all(z, -nz, l, R, *MOD2, eps)
            assert (a[0], a[1], a[3], a[5]) == (b[0], b[1], b[3], b[5])
            assert (a[2], a[4]) == (-b[2], -b[4])


def test_convenience_kernels_agree():
    for eps in (0.0, EPS):
        for z, nz, l in _samples(60, seed=16, eps=eps):
            a = surface_all(z, nz, l, R, *MOD2, eps)
            assert a[:3] == surface_energy_grad(z, nz, l, R, *MOD2, eps)
            assert a[3:] == contact_moments(z, nz, l, R, eps)
            assert a[0] == surface_energy(z, nz, l, R, *MOD2, eps)


def test_no_contact_is_exactly_zero():
    for nz in (0.0, 0.3, -1.0):
        z = R + 0.5 * P.l0 * abs(nz) + 1e-12
        assert surface_all(z, nz, P.l0, R, *MOD, EPS) == (0.0,) * 6
        assert surface_all(z, nz, P.l0, R, *MOD, 0.0) == (0.0,) * 6


def test_horizontal_cell_closed_form():
    """nz = 0: E = l (E_cyl d^2 - S_cyl R^(1/2) d^(1/2)), A0 = l R^(1/2) d^(1/2), A2 = A0 l^2/12."""
    Ec, _, Sc, _ = MOD2
    l = 1.7
    for d in (1e-3, P.delta0, 0.2):
        E, dz, dn = surface_energy_grad(R - d, 0.0, l, R, *MOD2, 0.0)
        assert E == pytest.approx(l * (Ec * d * d - Sc * math.sqrt(R * d)), rel=1e-14)
        assert dz == pytest.approx(-l * (2.0 * Ec * d - 0.5 * Sc * math.sqrt(R / d)), rel=1e-13)
        assert dn == 0.0
        A0, A1, A2 = contact_moments(R - d, 0.0, l, R, 0.0)
        assert A0 == pytest.approx(l * math.sqrt(R * d), rel=1e-14)
        assert A1 == 0.0
        assert A2 == pytest.approx(A0 * l * l / 12.0, rel=1e-14)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_vertical_cell_is_a_hertz_sphere(sign):
    """nz = ±1, contact shallower than l: E = (8/15) E_sph R^(1/2) d^(5/2) - pi R S_sph d."""
    _, Es, _, Ss = MOD2
    l = 2.0
    for d in (1e-3, 0.03, 0.3):
        z = R + 0.5 * l - d
        E, dz, dn = surface_energy_grad(z, sign, l, R, *MOD2, 0.0)
        assert E == pytest.approx((8.0 / 15.0) * Es * math.sqrt(R) * d**2.5 - math.pi * R * Ss * d,
                                  rel=1e-13)
        assert dz == pytest.approx(-(4.0 / 3.0) * Es * math.sqrt(R) * d**1.5 + math.pi * R * Ss,
                                   rel=1e-13)
        A0, A1, A2 = contact_moments(z, sign, l, R, 0.0)
        assert A0 == pytest.approx(math.pi * R * d, rel=1e-14)  # Hertz area pi a^2, a^2 = R d
        assert A1 == pytest.approx(-sign * math.pi * R * d * (0.5 * l - 0.5 * d), rel=1e-13)


@pytest.mark.parametrize("nz", [0.05, 0.3, -0.7, 1.0])
def test_force_continuous_across_partial_contact_boundary(nz):
    """Where the lifted end leaves the surface (delta(l/2) = 0) and where it crosses eps:
    the exact law's force jumps by S_sph pi R |nz| (the Heaviside term); eps > 0 removes it."""
    l = P.l0
    zb = R - 0.5 * l * abs(nz)  # delta_min = 0
    off = 1e-11 * R
    # the cylindrical adhesion force has an infinite slope (~ delta_min^(1/2)) at the
    # boundary; leave it out to see the jump of the spherical (Heaviside) term alone
    sph = (P.E_cyl, P.E_sph, 0.0, P.sigma_sph)
    lo = surface_energy_grad(zb - off, nz, l, R, *sph, 0.0)
    hi = surface_energy_grad(zb + off, nz, l, R, *sph, 0.0)
    assert hi[1] - lo[1] == pytest.approx(P.sigma_sph * math.pi * R * abs(nz), rel=1e-6)
    for eps in (EPS, 0.05 * R):
        for edge in (zb, zb - eps):
            lo = surface_energy_grad(edge - off, nz, l, R, *MOD, eps)
            hi = surface_energy_grad(edge + off, nz, l, R, *MOD, eps)
            scale = _scale(edge, nz, l, MOD, eps)
            assert abs(hi[1] - lo[1]) <= 1e-6 * scale[1]
            assert abs(hi[2] - lo[2]) <= 1e-6 * (scale[2] + scale[1] * l)
            mlo = contact_moments(edge - off, nz, l, R, eps)
            mhi = contact_moments(edge + off, nz, l, R, eps)
            assert np.allclose(mlo, mhi, rtol=1e-6, atol=1e-9 * R * R)


def test_horizontal_detachment_is_continuous_with_eps():
    """nz = 0, d0 -> 0+: the exact force diverges like d0^(-1/2); with eps it goes to 0."""
    l = P.l0
    for z in (R - 1e-13, R - 1e-11):
        d = R - z  # exact (Sterbenz), unlike the d that z was made from
        f_exact = surface_energy_grad(z, 0.0, l, R, *MOD, 0.0)[1]
        assert f_exact == pytest.approx(0.5 * P.sigma_cyl * math.sqrt(R / d) * l, rel=1e-6)
        f_reg = surface_energy_grad(z, 0.0, l, R, *MOD, EPS)[1]
        # G'(delta) = 5 delta / eps^(3/2) + O(delta^2) near detachment, plus elasticity
        expect = (5.0 * P.sigma_cyl * math.sqrt(R) / EPS**1.5 - 2.0 * P.E_cyl) * l * d
        assert f_reg == pytest.approx(expect, rel=1e-6)
    # the largest adhesion force per length with eps is bounded: (25/18) S R^(1/2) / eps^(1/2)
    ds = np.linspace(0.0, 2.0 * EPS, 2001)[1:]
    f = np.array([surface_energy_grad(R - d, 0.0, l, R, 0.0, 0.0, P.sigma_cyl, 0.0, EPS)[1]
                  for d in ds])
    assert f.max() <= (25.0 / 18.0) * P.sigma_cyl * math.sqrt(R / EPS) * l * (1 + 1e-12)
    assert np.all(np.abs(np.diff(f)) < 0.01 * f.max())


@pytest.mark.parametrize("eps", [0.0, EPS])
def test_horizontal_limit_is_precise(eps):
    """nz -> 0: E - E(0) = k nz^2/2 and dE/dnz = k nz to full precision (k from
    horizontal_curvature): the naive [F(delta_max) - F(delta_min)]/|nz| would lose every digit."""
    l = P.l0
    for z in (R - P.delta0, R - 0.2 * R):
        E0_, dz0, _ = surface_energy_grad(z, 0.0, l, R, *MOD2, eps)
        k = horizontal_curvature(z, l, R, *MOD2, eps)
        A0, _, A2 = contact_moments(z, 0.0, l, R, eps)
        # d A1 / d nz at 0 = -∫ s^2 a'(d0) ds = -(l^3/12) R^(1/2) / (2 d0^(1/2))
        a1 = -(l**3 / 12.0) * 0.5 * math.sqrt(R / (R - z))
        for nz in (1e-12, -1e-9, 1e-6):
            E, dz, dn = surface_energy_grad(z, nz, l, R, *MOD2, eps)
            assert dn == pytest.approx(k * nz, rel=1e-9)
            assert dz == pytest.approx(dz0, rel=1e-9)
            assert E - E0_ == pytest.approx(0.5 * k * nz * nz, rel=1e-3, abs=1e-15 * abs(E0_))
            B0, B1, B2 = contact_moments(z, nz, l, R, eps)
            assert B1 == pytest.approx(a1 * nz, rel=1e-9)
            assert B0 == pytest.approx(A0, rel=1e-11)
            assert B2 == pytest.approx(A2, rel=1e-11)


def test_k_functions():
    """K_i^p(rho) = ∫ tau^i (1 - rho tau)^p dtau: against quadrature, and continuous where
    the kernel switches from series to antiderivative."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IntegrationWarning)
        for rho in (0.0, 1e-9, 0.1, 0.2499, 0.25, 0.6, 1.0):
            k = _khalf(rho)
            for a, p in enumerate((-0.5, 0.5, 1.5)):
                for i in range(3):
                    if i == 1 and rho < 0.1:  # quadrature of an odd integrand cancels
                        ref = -2.0 * p * rho / 3.0 * (1.0 + (p - 1.0) * (p - 2.0) * rho**2 / 10.0)
                        assert k[3 * a + i] == pytest.approx(ref, rel=1e-14, abs=0.0)
                        continue
                    if rho == 1.0:  # ∫_0^2 (1 - y)^i y^p dy: quadrature is poor at y^(-1/2)
                        ref = sum(math.comb(i, m) * (-1) ** m * 2.0 ** (p + m + 1) / (p + m + 1)
                                  for m in range(i + 1))
                    else:
                        ref = quad(lambda t: t**i * (1.0 - rho * t) ** p, -1.0, 1.0,
                                   epsabs=0.0, epsrel=1e-13, limit=200)[0]
                    scale = 2.0 if i != 1 else rho
                    assert abs(k[3 * a + i] - ref) <= 2e-14 * scale, (rho, p, i)
    below = np.array(_khalf(np.nextafter(0.25, 0.0)))
    above = np.array(_khalf(0.25))
    assert np.allclose(below, above, rtol=1e-13, atol=0.0)
    assert _khalf(0.0)[3:6] == (2.0, 0.0, 2.0 / 3.0)
    assert _khalf(1.0)[0] == pytest.approx(2.0 * math.sqrt(2.0), rel=1e-15)  # 2^(p+1)/(p+1)
