"""Cell-to-surface elasticity and adhesion of one spherocylinder, in closed form.

Supplementary "Cell-to-surface interactions": the surface is the plane z = 0.
A cell with centre height ``z``, director z-component ``nz``, cylinder length
``l`` and radius ``R`` has, along its centre line s in [-l/2, l/2] (the paper's
"±s/2" limits are a typo for ±l/2), the penetration

    delta(s) = R - (z + s nz),            counted where positive,

and, with cos^2 theta = 1 - nz^2 and sin^2 theta = nz^2 treated as these
polynomials in nz (so that d/dnz is the gradient in the director's z
component, as the engine's generalized force -dE/dn requires),

    E_el = R^(1/2) ∫ [E_cyl R^(-1/2) (1 - nz^2) delta^2 + E_sph (4/3) nz^2 delta^(3/2)] ds
    E_ad = -∫ [S_cyl R^(1/2) (1 - nz^2) delta^(1/2) + S_sph pi R nz^2 Θ(delta)] ds.

The paper has one modulus E0 and one adhesion energy Sigma0; here the
cylindrical and spherical terms have their own (so that other published parameter
sets can be run; docs/surface.md), equal by default.
Units: µm, pN, Pa = pN/µm^2, adhesion energies pN/µm, energies pN µm.  The
geometric contact-area density (it also sets the surface drag eta1 a(s)/R of
the dissipation function, Supplementary "Viscosity") is

    a(s) = R^(1/2) (1 - nz^2) delta^(1/2) + pi R nz^2 Θ(delta).

How the integrals are done (derivation in docs/surface.md)
----------------------------------------------------------
delta is linear in s, so every integral is elementary; there is no
quadrature.  The energy is even in nz (s -> -s), so the kernels work with
u = |nz| and restore the sign of the odd quantities (dE/dnz, A1).  [-l/2, l/2]
is cut where delta crosses 0 and eps; on each piece [s1, s2] (centre sm,
half-width w, centre penetration dm, rho = u w / dm in [0, 1]) the moments of
a power law are

    ∫ s^k delta^p ds = dm^p w ∑_i C(k, i) sm^(k-i) w^i K_i^p(rho),
    K_i^p(rho) = ∫_{-1}^{1} tau^i (1 - rho tau)^p dtau,   i = 0, 1, 2.

For the integer powers (0..3) K is a short sum of terms of one sign.  For
p = -1/2, 1/2, 3/2 it is the binomial series of K^(-1/2) (to i = 4) followed by
K_i^(p+1) = K_i^p - rho K_(i+1)^p when rho < 1/4, and the antiderivative
otherwise (where it loses at most ~1.5 digits).  So no digits are lost to the
cancellation [F(delta_max) - F(delta_min)] / |nz| that the naive closed form
suffers as nz -> 0: nz = 0, 1e-12 and 1 are all evaluated to a few ulp.

Regularisation (``eps`` [µm], 0 = the paper's exact law)
--------------------------------------------------------
With the exact law, the adhesion force density ~ delta^(-1/2) diverges at the
contact edge (a horizontal cell feels an unbounded force as it detaches) and
the Heaviside term makes the force jump by S_sph pi R |nz| where the lifted
end leaves the surface (full/partial-contact boundary); both collapse an
explicit adaptive integrator's step (docs/engine.md, "Non-smooth points of the paper's
model").  For eps > 0 and x = delta/eps < 1 we use

    delta^(1/2) -> eps^(1/2) g(x),  g(x) = (5 x^2 - 3 x^3) / 2,
    Θ(delta)    -> h(x),            h(x) = 3 x^2 - 2 x^3,

g and h match value and slope both at x = 1 (sqrt(x): 1 and 1/2; Θ: 1 and 0)
and at x = 0 (the zero outside contact), so the energy is C^1 in (z, nz)
everywhere and the forces are continuous, with a slope bounded by
~ S_cyl R^(1/2) l eps^(-3/2) whatever nz.  (The choice g = (3x - x^2)/2,
with slope 3/2 at x = 0, would leave a force jump of 1.5 S_cyl (R/eps)^(1/2) l
at the detachment of a horizontal cell, and for nearly horizontal cells a
force slope growing like 1/|nz|.)  g <= sqrt(x) and h <= 1 on [0, 1]: a
segment loses at most 0.37 S_cyl (R eps)^(1/2) of adhesion energy per unit
length, and the adhesion force density peaks at (25/18) S_cyl (R/eps)^(1/2)
(at x = 5/9) instead of diverging.  The rest point delta0 = 0.04 R of the paper lies far above
eps = 1e-3 R, where nothing changes.  The elastic terms need no
regularisation: their force densities 2 delta and (3/2) delta^(1/2) vanish at
the contact edge, so their integrated forces are continuous.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel

__all__ = [
    "contact_moments",
    "horizontal_curvature",
    "surface_all",
    "surface_energy",
    "surface_energy_grad",
]

_RHO_SERIES = 0.25  # below: binomial series of K; above: antiderivative (loses < 1.5 digits)
_SERIES_TOL = 1.0e-17
_SERIES_MAX = 200  # even: the series takes two terms an iteration
_INF = math.inf


def _series_tables(nmax: int) -> tuple[np.ndarray, np.ndarray]:
    """The rho-independent factors of the binomial series of :func:`_khalf`:
    ``coef[n] = 2 C(-1/2, n) (1/(n+1), 1/(n+3), 1/(n+5))`` for even n (K_0, K_2, K_4) and
    ``2 C(-1/2, n) (1/(n+2), 1/(n+4), 0)`` for odd n (K_1, K_3); ``absc[n] = |C(-1/2, n)|``
    (the stopping test).  Tabulated once, so the series needs no division."""
    coef = np.zeros((nmax, 3))
    absc = np.zeros(nmax + 1)
    c = 1.0
    for n in range(nmax):
        absc[n] = abs(c)
        if n % 2 == 0:
            coef[n] = (2.0 * c / (n + 1.0), 2.0 * c / (n + 3.0), 2.0 * c / (n + 5.0))
        else:
            coef[n] = (2.0 * c / (n + 2.0), 2.0 * c / (n + 4.0), 0.0)
        c = c * (-0.5 - n) / (n + 1.0)
    absc[nmax] = abs(c)
    return coef, absc


assert _SERIES_MAX % 2 == 0
_SERIES_COEF, _SERIES_ABSC = _series_tables(_SERIES_MAX)


@kernel
def _khalf(rho):
    """``K_i^p(rho) = ∫_{-1}^{1} tau^i (1 - rho tau)^p dtau`` for p = -1/2, 1/2, 3/2, i = 0, 1, 2.

    Nine values, p-major, 0 <= rho <= 1.  For rho < 1/4: the binomial series
    ``K_i^(-1/2) = ∑_{n + i even} C(-1/2, n) (-rho)^n 2 / (n + i + 1)`` to i = 4,
    then ``K_i^(p+1) = K_i^p - rho K_(i+1)^p`` (from (1 - rho tau)^(p+1) =
    (1 - rho tau)^p (1 - rho tau)), which loses at most a bit here.  Otherwise,
    with y = 1 - rho tau, ``K_i^p = rho^(-i-1) ∫_{1-rho}^{1+rho} (1 - y)^i y^p dy``
    from antiderivatives (powers by square roots; no pow).
    """
    if rho < _RHO_SERIES:
        k0 = 0.0
        k1 = 0.0
        k2 = 0.0
        k3 = 0.0
        k4 = 0.0
        r = 1.0  # (-rho)^n
        tol = _SERIES_TOL * rho
        # two terms an iteration (even n, then odd n), with the even and odd powers of
        # -rho in two chains; stop when the next term is below tol relative to the odd
        # K ~ rho (the even ones are ~ 1)
        r2 = rho * rho
        for n in range(0, _SERIES_MAX, 2):
            ro = -r * rho
            k0 += _SERIES_COEF[n, 0] * r
            k2 += _SERIES_COEF[n, 1] * r
            k4 += _SERIES_COEF[n, 2] * r
            if _SERIES_ABSC[n + 1] * abs(ro) <= tol:
                break
            k1 += _SERIES_COEF[n + 1, 0] * ro
            k3 += _SERIES_COEF[n + 1, 1] * ro
            r = r * r2
            if _SERIES_ABSC[n + 2] * r <= tol:
                break
        m0 = k0 - rho * k1
        m1 = k1 - rho * k2
        m2 = k2 - rho * k3
        m3 = k3 - rho * k4
        return k0, k1, k2, m0, m1, m2, m0 - rho * m1, m1 - rho * m2, m2 - rho * m3
    a = 1.0 + rho
    b = 1.0 - rho
    a1 = math.sqrt(a)
    b1 = math.sqrt(b)
    a3 = a1 * a
    b3 = b1 * b
    a5 = a3 * a
    b5 = b3 * b
    a7 = a5 * a
    b7 = b5 * b
    # f_j = (a^(j/2) - b^(j/2)) / (j/2)
    f1 = 2.0 * (a1 - b1)
    f3 = (a3 - b3) / 1.5
    f5 = (a5 - b5) / 2.5
    f7 = (a7 - b7) / 3.5
    f9 = (a7 * a - b7 * b) / 4.5
    r1 = 1.0 / rho
    r2 = r1 * r1
    r3 = r2 * r1
    return (f1 * r1, (f1 - f3) * r2, (f1 - 2.0 * f3 + f5) * r3,
            f3 * r1, (f3 - f5) * r2, (f3 - 2.0 * f5 + f7) * r3,
            f5 * r1, (f5 - f7) * r2, (f5 - 2.0 * f7 + f9) * r3)


@kernel(inline="always")
def _kint(j, rho):
    """``(K_0, K_1, K_2)`` for the integer powers p = j = 0..3 (finite sums, all one sign)."""
    r2 = rho * rho
    if j == 0:
        return 2.0, 0.0, 2.0 / 3.0
    if j == 1:
        return 2.0, -2.0 * rho / 3.0, 2.0 / 3.0
    if j == 2:
        return 2.0 + 2.0 * r2 / 3.0, -4.0 * rho / 3.0, 2.0 / 3.0 + 0.4 * r2
    return 2.0 + 2.0 * r2, -2.0 * rho * (1.0 + 0.2 * r2), 2.0 / 3.0 + 1.2 * r2


@kernel(inline="always")
def _piece(d0, u, h, lo, hi):
    """The part of s in [-h, h] where lo <= delta(s) = d0 - s u <= hi (u >= 0).

    Returns ``(sm, w, dm, rho)``: centre, half-width, delta(sm) and
    u w / dm; ``w = 0`` when the part is empty.  A cut (d0 - level)/u is only
    formed when the level lies strictly between delta(h) and delta(-h), so it
    is finite and inside (-h, h) even for tiny u.
    """
    top = d0 + h * u  # delta(-h), the largest
    bot = d0 - h * u  # delta(h), the smallest
    if h <= 0.0 or top <= lo or bot >= hi:
        return 0.0, 0.0, 0.0, 0.0
    s1 = -h if top <= hi else (d0 - hi) / u
    s2 = h if bot >= lo else (d0 - lo) / u
    w = 0.5 * (s2 - s1)
    sm = 0.5 * (s1 + s2)
    dm = d0 - sm * u
    if w <= 0.0 or dm <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    rho = min(u * w / dm, 1.0)
    return sm, w, dm, rho


@kernel(inline="always")
def _mom(sm, w, f, k0, k1, k2):
    """``∫ s^k delta^p ds``, k = 0, 1, 2, over one piece, from f = dm^p and K_i^p:
    ``dm^p w ∑_i C(k, i) sm^(k-i) w^i K_i``."""
    t0 = f * w
    t1 = t0 * w * k1
    t2 = t0 * w * w * k2
    t0 = t0 * k0
    return t0, sm * t0 + t1, sm * sm * t0 + 2.0 * sm * t1 + t2


@kernel(inline="always")
def _integrals(d0, u, h, eps, grad):
    """Every centre-line integral the kernels need, for u = |nz| >= 0.

    Returns 16 values: elastic ``∫delta^2, ∫delta^(3/2), ∫delta, ∫s delta,
    ∫delta^(1/2), ∫s delta^(1/2)`` (delta > 0); adhesion ``G0, G1, G2, H0, H1, H2``
    (``∫ s^k G``, ``∫ s^k H`` with G, H the regularised delta^(1/2), Θ); and
    ``Gp0, Gp1`` (``∫ s^k G'``), ``Hq0, Hq1`` (``u^2 ∫ s^k H'``, finite also
    for eps = 0, where H' is a Dirac delta at the contact edge s* = d0/u:
    Hq0 = u, Hq1 = d0).  ``∫delta, ∫s delta, Gp, Hq`` only when ``grad``.
    The power-law piece of the adhesion (delta >= eps) coincides with the
    elastic one when eps = 0 or in full contact deeper than eps; its
    half-integer moments are then shared.
    """
    e2 = e32 = e1_0 = e1_1 = e12_0 = e12_1 = 0.0
    G0 = G1 = G2 = H0 = H1 = H2 = Gp0 = Gp1 = Hq0 = Hq1 = 0.0
    sm, w, dm, rho = _piece(d0, u, h, 0.0, _INF)
    if w <= 0.0:
        return (e2, e32, e1_0, e1_1, e12_0, e12_1,
                G0, G1, G2, H0, H1, H2, Gp0, Gp1, Hq0, Hq1)
    k = _khalf(rho)
    rd = math.sqrt(dm)
    e32 = _mom(sm, w, dm * rd, k[6], k[7], k[8])[0]
    e12_0, e12_1, e12_2 = _mom(sm, w, rd, k[3], k[4], k[5])
    j0, j1, j2 = _kint(2, rho)
    e2 = _mom(sm, w, dm * dm, j0, j1, j2)[0]
    if grad:
        j0, j1, j2 = _kint(1, rho)
        e1_0, e1_1, _ = _mom(sm, w, dm, j0, j1, j2)
    # power-law part of the adhesion, delta >= eps
    if eps > 0.0 and d0 - h * u < eps:
        sm, w, dm, rho = _piece(d0, u, h, eps, _INF)
        if w > 0.0:
            k = _khalf(rho)
            rd = math.sqrt(dm)
            G0, G1, G2 = _mom(sm, w, rd, k[3], k[4], k[5])
    else:
        G0, G1, G2 = e12_0, e12_1, e12_2
    if w > 0.0:
        H0 = 2.0 * w
        H1 = H0 * sm
        H2 = H1 * sm + H0 * w * w / 3.0
        if grad:
            Gp0, Gp1, _ = _mom(sm, w, 0.5 / rd, k[0], k[1], k[2])
    if eps > 0.0:
        # polynomial part 0 < x = delta/eps < 1: moments of x^j, exact
        sm, w, dm, rho = _piece(d0, u, h, 0.0, eps)
        if w > 0.0:
            x = dm / eps
            j0, j1, j2 = _kint(1, rho)
            x1 = _mom(sm, w, x, j0, j1, j2)
            j0, j1, j2 = _kint(2, rho)
            x2 = _mom(sm, w, x * x, j0, j1, j2)
            j0, j1, j2 = _kint(3, rho)
            x3 = _mom(sm, w, x * x * x, j0, j1, j2)
            re = math.sqrt(eps)
            G0 += re * (2.5 * x2[0] - 1.5 * x3[0])
            G1 += re * (2.5 * x2[1] - 1.5 * x3[1])
            G2 += re * (2.5 * x2[2] - 1.5 * x3[2])
            H0 += 3.0 * x2[0] - 2.0 * x3[0]
            H1 += 3.0 * x2[1] - 2.0 * x3[1]
            H2 += 3.0 * x2[2] - 2.0 * x3[2]
            if grad:
                Gp0 += (5.0 * x1[0] - 4.5 * x2[0]) / re
                Gp1 += (5.0 * x1[1] - 4.5 * x2[1]) / re
                Hq0 = u * u * 6.0 * (x1[0] - x2[0]) / eps
                Hq1 = u * u * 6.0 * (x1[1] - x2[1]) / eps
    elif grad and u > 0.0 and d0 - h * u < 0.0:
        Hq0 = u
        Hq1 = d0
    return (e2, e32, e1_0, e1_1, e12_0, e12_1,
            G0, G1, G2, H0, H1, H2, Gp0, Gp1, Hq0, Hq1)


@kernel
def surface_energy(z, nz, l, R, E_cyl, E_sph, S_cyl, S_sph, eps):
    """Cell-surface energy E_el + E_ad [pN µm] of one cell (see the module docstring).

    z: centre height [µm]; nz: director z-component [-]; l: cylinder length
    [µm]; R: radius [µm]; E_cyl, E_sph: moduli of the cylindrical and
    spherical terms [Pa]; S_cyl, S_sph: adhesion energies [pN/µm]; eps:
    regularisation depth [µm] (0: the paper's law).
    """
    u = abs(nz)
    d0 = R - z
    h = 0.5 * l
    if d0 + h * u <= 0.0 or h <= 0.0:
        return 0.0
    c = 1.0 - u * u
    q = u * u
    rR = math.sqrt(R)
    e2, e32, _, _, _, _, G0, _, _, H0, _, _, _, _, _, _ = _integrals(d0, u, h, eps, False)
    return (c * (E_cyl * e2 - S_cyl * rR * G0)
            + q * ((4.0 / 3.0) * E_sph * rR * e32 - S_sph * math.pi * R * H0))


@kernel
def surface_energy_grad(z, nz, l, R, E_cyl, E_sph, S_cyl, S_sph, eps):
    """Energy and gradient ``(E, dE/dz, dE/dnz)`` of the cell-surface interaction.

    Arguments as :func:`surface_energy`.  The generalized forces on the cell
    are ``F_r = (0, 0, -dE/dz)`` [pN] and ``F_n = (0, 0, -dE/dnz)`` [pN µm]
    (gradient in n_z with cos^2 theta = 1 - nz^2).  With d0 = R - z,
    c = 1 - nz^2, q = nz^2 and d delta/dz = -1, d delta/dnz = -s:

        dE/dz   = -c [2 E_cyl ∫delta - S_cyl R^(1/2) ∫G'] - q [2 E_sph R^(1/2) ∫delta^(1/2)
                  - S_sph pi R ∫H']
        dE/dnz  = -2 nz [cylindrical bracket of E] + 2 nz [spherical bracket of E]
                  - c [2 E_cyl ∫s delta - S_cyl R^(1/2) ∫s G'] - q [2 E_sph R^(1/2)
                  ∫s delta^(1/2) - S_sph pi R ∫s H']

    with G, H the (regularised) delta^(1/2) and Θ.  For eps = 0 in partial
    contact ∫ s^k H' ds = s*^k / |nz| at the contact edge s* = (R - z)/|nz|: the
    force jumps there, as in the paper.
    """
    u = abs(nz)
    d0 = R - z
    h = 0.5 * l
    if d0 + h * u <= 0.0 or h <= 0.0:
        return 0.0, 0.0, 0.0
    c = 1.0 - u * u
    q = u * u
    rR = math.sqrt(R)
    sR = math.pi * R * S_sph
    (e2, e32, e1_0, e1_1, e12_0, e12_1,
     G0, _, _, H0, _, _, Gp0, Gp1, Hq0, Hq1) = _integrals(d0, u, h, eps, True)
    cyl = E_cyl * e2 - S_cyl * rR * G0
    sph = (4.0 / 3.0) * E_sph * rR * e32 - sR * H0
    dd0 = c * (2.0 * E_cyl * e1_0 - S_cyl * rR * Gp0) + q * 2.0 * E_sph * rR * e12_0 - sR * Hq0
    du = (2.0 * u * (sph - cyl) - c * (2.0 * E_cyl * e1_1 - S_cyl * rR * Gp1)
          - q * 2.0 * E_sph * rR * e12_1 + sR * Hq1)
    return c * cyl + q * sph, -dd0, math.copysign(1.0, nz) * du


@kernel
def contact_moments(z, nz, l, R, eps):
    """Moments ``(A0, A1, A2) = ∫ s^k a(s) ds`` [µm^2, µm^3, µm^4] of the contact-area density.

    a(s) = R^(1/2) (1 - nz^2) delta^(1/2) + pi R nz^2 Θ(delta) (Supplementary
    "Cell-to-surface interactions"), with the same regularisation as the
    energy for eps > 0; it weights the surface drag eta1 a(s)/R in the
    dissipation function (Supplementary "Viscosity").  A0 = A_i is the
    contact area; A0, A2 are even and A1 odd in nz.
    """
    u = abs(nz)
    d0 = R - z
    h = 0.5 * l
    if d0 + h * u <= 0.0 or h <= 0.0:
        return 0.0, 0.0, 0.0
    c = 1.0 - u * u
    q = u * u
    rR = math.sqrt(R)
    pR = math.pi * R
    _, _, _, _, _, _, G0, G1, G2, H0, H1, H2, _, _, _, _ = _integrals(d0, u, h, eps, False)
    A1 = c * rR * G1 + q * pR * H1
    return c * rR * G0 + q * pR * H0, -A1 if nz < 0.0 else A1, c * rR * G2 + q * pR * H2


@kernel(inline="always")
def surface_all(z, nz, l, R, E_cyl, E_sph, S_cyl, S_sph, eps):
    """``(E, dE/dz, dE/dnz, A0, A1, A2)``: :func:`surface_energy_grad` and
    :func:`contact_moments` in one pass (the adhesion integrals are shared)."""
    u = abs(nz)
    d0 = R - z
    h = 0.5 * l
    if d0 + h * u <= 0.0 or h <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    c = 1.0 - u * u
    q = u * u
    rR = math.sqrt(R)
    pR = math.pi * R
    sR = pR * S_sph
    (e2, e32, e1_0, e1_1, e12_0, e12_1,
     G0, G1, G2, H0, H1, H2, Gp0, Gp1, Hq0, Hq1) = _integrals(d0, u, h, eps, True)
    cyl = E_cyl * e2 - S_cyl * rR * G0
    sph = (4.0 / 3.0) * E_sph * rR * e32 - sR * H0
    dd0 = c * (2.0 * E_cyl * e1_0 - S_cyl * rR * Gp0) + q * 2.0 * E_sph * rR * e12_0 - sR * Hq0
    du = (2.0 * u * (sph - cyl) - c * (2.0 * E_cyl * e1_1 - S_cyl * rR * Gp1)
          - q * 2.0 * E_sph * rR * e12_1 + sR * Hq1)
    A1 = c * rR * G1 + q * pR * H1
    return (c * cyl + q * sph, -dd0, math.copysign(1.0, nz) * du,
            c * rR * G0 + q * pR * H0, -A1 if nz < 0.0 else A1, c * rR * G2 + q * pR * H2)


@kernel
def horizontal_curvature(z, l, R, E_cyl, E_sph, S_cyl, S_sph, eps):
    """``d^2E/dnz^2`` at nz = 0 [pN µm], closed form, for the single-cell theory.

    For small nz every segment stays in contact (d0 = R - z > 0) and
    ∫ f(d0 - s nz) ds = l f(d0) + f''(d0) l^3 nz^2 / 24 + O(nz^4), so

        d^2E/dnz^2 = 2 l [-(E_cyl d0^2 - S_cyl R^(1/2) G(d0)) + E_cyl l^2/12
                          - S_cyl R^(1/2) G''(d0) l^2/24 + (4/3) E_sph R^(1/2) d0^(3/2)
                          - S_sph pi R H(d0)],

    G, H the regularised delta^(1/2), Θ (G'' = -d0^(-3/2)/4 above eps).  At
    the rest point d0 = delta0 (S_cyl R^(1/2) = 4 E_cyl delta0^(3/2), delta0 > eps)
    the bracket is 3 E_cyl delta0^2 + E_cyl l^2/8 + (4/3) E_sph R^(1/2) delta0^(3/2)
    - pi R S_sph: the horizontal cell is stable only for l > l_c (0.825 R with
    the paper's single modulus and delta0 = 0.04 R).  Zero when d0 <= 0.
    """
    d0 = R - z
    if d0 <= 0.0:
        return 0.0
    rR = math.sqrt(R)
    if d0 >= eps:
        G = math.sqrt(d0)
        G2 = -0.25 / (d0 * G)
        H = 1.0
    else:
        x = d0 / eps
        G = math.sqrt(eps) * x * x * (2.5 - 1.5 * x)
        G2 = (5.0 - 9.0 * x) / (eps * math.sqrt(eps))
        H = x * x * (3.0 - 2.0 * x)
    br = (-(E_cyl * d0 * d0 - S_cyl * rR * G) + E_cyl * l * l / 12.0
          - S_cyl * rR * G2 * l * l / 24.0 + (4.0 / 3.0) * E_sph * rR * d0 * math.sqrt(d0)
          - S_sph * math.pi * R * H)
    return 2.0 * l * br
