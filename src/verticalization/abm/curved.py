"""Cell-to-surface elasticity, adhesion and drag of one spherocylinder on a curved substrate.

Beyond the paper, which has only the plane (docs/substrates.md derives what follows).  The
substrate is a sphere or a cylinder of radius ``Rs`` (:mod:`verticalization.substrate`):
with ``c = (0, 0, -sigma Rs)``, ``q(p) = P (p - c)`` (``P = I`` for the sphere, ``I - y y``
for the cylinder, axis along y), ``rho = |q|`` and ``sigma = +1`` (cells outside) or
``-1`` (inside), a point ``p`` lies at the signed distance ``d(p) = sigma (rho - Rs)``
from the surface, whose local normal is ``nu(p) = sigma q / rho``.

The paper's surface law (:mod:`.surface`) is applied along the centre line
``p(s) = r + s n``, s in [-l/2, l/2], with the local geometry in place of the plane's:

    delta(s) = R - d(p(s)),        m(s) = n . nu(p(s))   (the plane's n_z, sin theta),

    E = ∫ [(1 - m^2) f_c(delta) + m^2 f_s(delta)] ds,
    f_c = E_cyl delta^2 - S_cyl R^(1/2) G(delta),
    f_s = (4/3) E_sph R^(1/2) delta^(3/2) - S_sph pi R H(delta),

with G, H the regularised delta^(1/2) and Θ(delta) of :mod:`.surface` (eps > 0), counted
where delta > 0.  The Hertz prefactors keep the cell radius: corrections of relative order
R / Rs to the contact of a cylinder with a curved surface are neglected (documented), so
the plane is recovered exactly as Rs -> infinity.  The generalized forces are minus the
exact gradient of the integrand, integrated:

    dE/dr = ∫ [-e'(delta) nu + 2 m Δ dm/dp] ds,
    dE/dn = ∫ [s (-e'(delta) nu + 2 m Δ dm/dp) + 2 m Δ nu] ds,
    e' = f_c' + m^2 (f_s' - f_c'),  Δ = f_s - f_c,  dm/dp = sigma (b - (q.b) q / rho^2) / rho,

with ``b = P n``; for eps = 0 the Heaviside term adds, at each contact edge s* (delta = 0),
``S_sph pi R |m(s*)| nu(s*)`` to dE/dr and ``s*`` times it to dE/dn (the plane's Dirac
term).  The surface drag acts in the local tangent plane: the dissipation
``1/2 ∫ (eta0 |v|^2 + (eta1 a(s)/R) |(I - nu nu) v|^2) ds`` (``v = ṙ + s ṅ``, a(s) the
contact-area density) gives the friction matrix

    Z_rr = eta0 l I + (eta1/R) (A0 I - M0),   Z_rn = (eta1/R) (A1 I - M1),
    Z_nn = eta0 l^3/12 I + (eta1/R) (A2 I - M2),
    A_k = ∫ s^k a ds,  M_k = ∫ s^k a nu nu^T ds,

solved with the constraint n . ṅ = 0 as on the plane (:func:`.drag.velocity_matrix`).

Quadrature.  delta(s) = level is a quadratic in s for both shapes (|q(s)|^2 is), so the
points where delta crosses 0 and eps are found in closed form; [-l/2, l/2] is cut there and
each piece integrated with Gauss-Legendre nodes.  Next to a delta = 0 edge the integrand
goes like delta^(1/2) (eps = 0) or delta^(3/2): the substitution s = s* + L u^2 makes it
smooth in u, so the nodes converge geometrically (tests: against adaptive quadrature of
the same integrand, to 1e-10 relative).  The gradient is the quadrature of the exact
gradient integrand (not the derivative of the quadrature sum); both agree to the
quadrature error.

Units: µm, pN, Pa = pN/µm^2, pN/µm, pN µm, pN s/µm^2.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel
from .drag import velocity_matrix
from .layout import (P_ECYL, P_EPS, P_ESPH, P_ETA0, P_ETA1R, P_R, P_SCYL, P_SSPH, P_SUB_R,
                     P_SUB_SIDE, P_SUBSTRATE)

__all__ = ["N_NODES", "surface_grad", "surface_drag", "finish", "max_penetration",
           "local_nz", "normal_at", "lifting_torque"]

#: Gauss-Legendre nodes per piece of the centre line.
N_NODES = 12
_X, _W = np.polynomial.legendre.leggauss(N_NODES)
GL_U = 0.5 * (_X + 1.0)  # nodes on [0, 1]
GL_W = 0.5 * _W          # their weights
SPHERE, CYLINDER = 1, 2
_GRADE_MAX = 30  # levels of the geometric mesh about near-real branch points (3^29 b > l)


@kernel
def _q(px, py, pz, kind, Rs, sig):
    """``q = P (p - c)``, c = (0, 0, -sigma Rs)."""
    return px, (0.0 if kind == CYLINDER else py), pz + sig * Rs


@kernel
def normal_at(px, py, pz, prm):
    """Local unit normal (nx, ny, nz) of the substrate at the foot of p (the plane's z)."""
    kind = int(prm[P_SUBSTRATE])
    if kind == 0:
        return 0.0, 0.0, 1.0
    sig = prm[P_SUB_SIDE]
    qx, qy, qz = _q(px, py, pz, kind, prm[P_SUB_R], sig)
    r = sig / math.sqrt(qx * qx + qy * qy + qz * qz)
    return qx * r, qy * r, qz * r


@kernel
def local_nz(px, py, pz, nx, ny, nz, prm):
    """|n . nu| at the cell centre: the verticality relative to the local normal
    (``|n_z|`` on the plane, bit for bit)."""
    if int(prm[P_SUBSTRATE]) == 0:
        return abs(nz)
    ux, uy, uz = normal_at(px, py, pz, prm)
    return abs(nx * ux + ny * uy + nz * uz)


@kernel
def _pn(nx, ny, nz, kind):
    """``b = P n``."""
    return nx, (0.0 if kind == CYLINDER else ny), nz


@kernel
def lifting_torque(px, py, pz, nx, ny, nz, fx, fy, fz, prm):
    """``(|n . nu|, |F_n . nu| (1 - (n . nu)^2)^(1/2))`` at the cell centre: the
    verticality and the torque that lifts the cell off the substrate (the plane:
    ``|F_n,z| cos theta``)."""
    if int(prm[P_SUBSTRATE]) == 0:
        u = abs(nz)
        return u, abs(fz) * np.sqrt(max(0.0, 1.0 - u * u))
    ux, uy, uz = normal_at(px, py, pz, prm)
    u = abs(nx * ux + ny * uy + nz * uz)
    return u, abs(fx * ux + fy * uy + fz * uz) * np.sqrt(max(0.0, 1.0 - u * u))


@kernel
def _quad(rx, ry, rz, nx, ny, nz, kind, Rs, sig):
    """``|q(s)|^2 = A + 2 B s + C s^2`` along the centre line."""
    qx, qy, qz = _q(rx, ry, rz, kind, Rs, sig)
    bx, by, bz = _pn(nx, ny, nz, kind)
    return (qx * qx + qy * qy + qz * qz, qx * bx + qy * by + qz * bz,
            bx * bx + by * by + bz * bz)


@kernel
def max_penetration(rx, ry, rz, nx, ny, nz, h, prm):
    """Largest penetration max_s delta(s) [µm] over the centre line (quasi-3D removal:
    the cell has lost contact when it is negative).  On the plane: R - (z - h |n_z|)."""
    R = prm[P_R]
    kind = int(prm[P_SUBSTRATE])
    if kind == 0:
        return R - (rz - h * abs(nz))
    Rs = prm[P_SUB_R]
    sig = prm[P_SUB_SIDE]
    A, B, C = _quad(rx, ry, rz, nx, ny, nz, kind, Rs, sig)
    best = -math.inf
    # delta = R - sigma (|q| - Rs) is extreme at the ends or where |q| is smallest
    for k in range(3):
        if k == 0:
            s = -h
        elif k == 1:
            s = h
        else:
            s = min(h, max(-h, -B / C)) if C > 0.0 else 0.0
        rho = math.sqrt(max(A + 2.0 * B * s + C * s * s, 0.0))
        best = max(best, R - sig * (rho - Rs))
    return best


@kernel
def _roots(A, B, C, target, out):
    """The real s where |q(s)| = target (``A + 2 B s + C s^2 = target^2``), into ``out``
    (2,) in ascending order; returns how many (0 or 2; a double root counts as none).
    Without real roots (and C > 0), ``out`` holds the real and imaginary parts of the
    complex pair."""
    if C <= 0.0 or target <= 0.0:
        return 0
    c0 = A - target * target
    disc = B * B - C * c0
    if disc <= 0.0:
        # the complex pair -B/C +- i sqrt(-disc)/C: the branch points of the integrand
        # nearest to the line, for the caller's grading
        out[0] = -B / C
        out[1] = math.sqrt(-disc) / C
        return 0
    sq = math.sqrt(disc)
    # stable pair: t1 = -(B + sign(B) sq) / C, t2 = c0 / (C t1)
    t1 = -(B + math.copysign(sq, B)) / C
    t2 = c0 / (C * t1) if t1 != 0.0 else -t1
    out[0] = min(t1, t2)
    out[1] = max(t1, t2)
    return 2


@kernel
def _gh(delta, eps):
    """Regularised ``G = delta^(1/2)``, ``H = Θ(delta)`` and their derivatives
    (:mod:`.surface`): ``(G, G', H, H')``."""
    if eps > 0.0 and delta < eps:
        x = delta / eps
        re = math.sqrt(eps)
        return (re * (2.5 * x * x - 1.5 * x * x * x), (5.0 * x - 4.5 * x * x) / re,
                3.0 * x * x - 2.0 * x * x * x, 6.0 * (x - x * x) / eps)
    rd = math.sqrt(delta)
    return rd, 0.5 / rd, 1.0, 0.0


@kernel
def _integrate(rx, ry, rz, nx, ny, nz, l, prm, want_drag):
    """Energy, gradient and drag moments of one cell (module docstring): returns
    ``(E, dE/dr (3), dE/dn (3), A0, A1, A2, M0 (6), M1 (6), M2 (6))`` with the symmetric
    M_k as (xx, yy, zz, xy, xz, yz); the drag moments only when ``want_drag``."""
    R = prm[P_R]
    kind = int(prm[P_SUBSTRATE])
    Rs = prm[P_SUB_R]
    sig = prm[P_SUB_SIDE]
    eps = prm[P_EPS]
    Ec = prm[P_ECYL]
    Es = prm[P_ESPH]
    Sc = prm[P_SCYL]
    sR = math.pi * R * prm[P_SSPH]
    rR = math.sqrt(R)
    h = 0.5 * l
    E = 0.0
    gr = np.zeros(3)
    gn = np.zeros(3)
    A = np.zeros(3)
    M = np.zeros((3, 6))
    A2q, Bq, Cq = _quad(rx, ry, rz, nx, ny, nz, kind, Rs, sig)
    # the contact edges delta = 0 (anywhere on the line: also the near-singular points
    # just beyond a piece) and the cuts: the ends, the edges and delta = eps inside
    zeros = np.zeros(2)
    n_zero = _roots(A2q, Bq, Cq, Rs + sig * R, zeros)
    levels = np.empty(2)
    n_eps = _roots(A2q, Bq, Cq, Rs + sig * (R - eps), levels) if eps > 0.0 else 0
    cuts = np.empty(6 + 2 * _GRADE_MAX)
    cuts[0] = -h
    k = 1
    if n_zero == 0 and Cq > 0.0 and zeros[1] < h:
        # delta > 0 with a minimum close to 0 (a cell lying along a concave wall): the
        # complex branch points sc +- i b of delta^(1/2) lie near the line; a geometric
        # mesh sc +- b 3^j keeps every piece as long as its distance to them
        sc = zeros[0]
        b = zeros[1]
        if -h < sc < h:
            cuts[k] = sc
            k += 1
        step = b
        for _ in range(_GRADE_MAX):
            if not (-h < sc - step or sc + step < h):
                break
            if -h < sc - step < h:
                cuts[k] = sc - step
                k += 1
            if -h < sc + step < h:
                cuts[k] = sc + step
                k += 1
            step *= 3.0
    for t in range(n_zero):
        if -h < zeros[t] < h:
            cuts[k] = zeros[t]
            k += 1
    for t in range(n_eps):
        if -h < levels[t] < h:
            cuts[k] = levels[t]
            k += 1
    cuts[k] = h
    k += 1
    for j in range(1, k):  # insertion sort of the few cuts
        x = cuts[j]
        i = j - 1
        while i >= 0 and cuts[i] > x:
            cuts[i + 1] = cuts[i]
            i -= 1
        cuts[i + 1] = x
    bx, by, bz = _pn(nx, ny, nz, kind)
    for j in range(k - 1):
        a = cuts[j]
        b = cuts[j + 1]
        if b - a <= 0.0:
            continue
        # the nearest contact edge at or beyond each end: the integrand has a
        # delta^(1/2) branch point there, which s = s0 +- t^2 removes
        zl = -math.inf
        zr = math.inf
        for t in range(n_zero):
            if zeros[t] <= a:
                zl = max(zl, zeros[t])
            if zeros[t] >= b:
                zr = min(zr, zeros[t])
        near_l = a - zl < b - a
        near_r = zr - b < b - a
        halves = 2 if (near_l and near_r) else 1
        for half in range(halves):
            lo = a if (halves == 1 or half == 0) else 0.5 * (a + b)
            hi = b if (halves == 1 or half == 1) else 0.5 * (a + b)
            left = near_l and (halves == 1 or half == 0)
            right = near_r and not left
            if left:
                t0 = math.sqrt(lo - zl)
                t1 = math.sqrt(hi - zl)
            elif right:
                t0 = math.sqrt(zr - hi)
                t1 = math.sqrt(zr - lo)
            else:
                t0 = lo
                t1 = hi
            L = t1 - t0
            for node in range(N_NODES):
                t = t0 + L * GL_U[node]
                if left:
                    s = zl + t * t
                    w = 2.0 * t * L * GL_W[node]
                elif right:
                    s = zr - t * t
                    w = 2.0 * t * L * GL_W[node]
                else:
                    s = t
                    w = L * GL_W[node]
                px = rx + s * nx
                py = ry + s * ny
                pz = rz + s * nz
                qx, qy, qz = _q(px, py, pz, kind, Rs, sig)
                rho = math.sqrt(qx * qx + qy * qy + qz * qz)
                delta = R - sig * (rho - Rs)
                if delta <= 0.0:
                    continue
                ir = 1.0 / rho
                ux = sig * qx * ir
                uy = sig * qy * ir
                uz = sig * qz * ir
                m = nx * ux + ny * uy + nz * uz
                m2 = m * m
                G, Gp, H, Hp = _gh(delta, eps)
                rd = math.sqrt(delta)
                fc = Ec * delta * delta - Sc * rR * G
                fs = (4.0 / 3.0) * Es * rR * delta * rd - sR * H
                fcp = 2.0 * Ec * delta - Sc * rR * Gp
                fsp = 2.0 * Es * rR * rd - sR * Hp
                dlt = fs - fc
                E += w * (fc + m2 * dlt)
                ep = fcp + m2 * (fsp - fcp)
                # dm/dp = sigma (b - (q.b) q / rho^2) / rho
                qb = (qx * bx + qy * by + qz * bz) * ir * ir
                c2 = 2.0 * m * dlt * sig * ir
                g0 = -ep * ux + c2 * (bx - qb * qx)
                g1 = -ep * uy + c2 * (by - qb * qy)
                g2 = -ep * uz + c2 * (bz - qb * qz)
                d2 = 2.0 * m * dlt
                gr[0] += w * g0
                gr[1] += w * g1
                gr[2] += w * g2
                gn[0] += w * (s * g0 + d2 * ux)
                gn[1] += w * (s * g1 + d2 * uy)
                gn[2] += w * (s * g2 + d2 * uz)
                if want_drag:
                    a_s = rR * (1.0 - m2) * G + math.pi * R * m2 * H
                    sk = 1.0
                    for p in range(3):
                        wa = w * a_s * sk
                        A[p] += wa
                        M[p, 0] += wa * ux * ux
                        M[p, 1] += wa * uy * uy
                        M[p, 2] += wa * uz * uz
                        M[p, 3] += wa * ux * uy
                        M[p, 4] += wa * ux * uz
                        M[p, 5] += wa * uy * uz
                        sk *= s
    if eps <= 0.0:
        # the Heaviside term's Dirac part at each contact edge s*
        for t in range(n_zero):
            s = zeros[t]
            if not -h < s < h:
                continue
            px = rx + s * nx
            py = ry + s * ny
            pz = rz + s * nz
            ux, uy, uz = normal_at(px, py, pz, prm)
            f = sR * abs(nx * ux + ny * uy + nz * uz)
            gr[0] += f * ux
            gr[1] += f * uy
            gr[2] += f * uz
            gn[0] += f * s * ux
            gn[1] += f * s * uy
            gn[2] += f * s * uz
    return E, gr, gn, A, M


@kernel
def surface_grad(rx, ry, rz, nx, ny, nz, l, prm):
    """``(E, dE/dr (3,), dE/dn (3,))`` [pN µm, pN, pN µm] of one cell on a curved
    substrate (module docstring); ``prm`` the engine's parameter vector."""
    E, gr, gn, _, _ = _integrate(rx, ry, rz, nx, ny, nz, l, prm, False)
    return E, gr, gn


@kernel
def surface_drag(rx, ry, rz, nx, ny, nz, l, prm):
    """The 6x6 friction matrix Z of one cell on a curved substrate (module docstring)."""
    _, _, _, A, M = _integrate(rx, ry, rz, nx, ny, nz, l, prm, True)
    return _friction(A, M, l, prm[P_ETA0], prm[P_ETA1R])


@kernel
def _friction(A, M, l, eta0, e1R):
    """``Z`` from the moments: blocks rr, rn, nn are ``ambient + (eta1/R)(A_k I - M_k)``
    with k = 0, 1, 2 and the ambient drag ``eta0 l I``, 0, ``eta0 l^3/12 I``."""
    Z = np.zeros((6, 6))
    ambient = (eta0 * l, 0.0, eta0 * l * l * l / 12.0)
    for k in range(3):  # rr, rn, nn
        r0 = 3 if k == 2 else 0
        c0 = 0 if k == 0 else 3
        mm = M[k]
        sym = ((mm[0], mm[3], mm[4]), (mm[3], mm[1], mm[5]), (mm[4], mm[5], mm[2]))
        for a in range(3):
            for b in range(3):
                v = -e1R * sym[a][b]
                if a == b:
                    v += e1R * A[k]
                    v += ambient[k]
                Z[r0 + a, c0 + b] = v
                Z[c0 + b, r0 + a] = v
    return Z


@kernel
def finish(rx, ry, rz, nx, ny, nz, l, prm, f0, f1, f2, f3, f4, f5):
    """Surface term and mobility solve of one cell on a curved substrate, given its other
    generalized forces (pairs, noise, loads) ``f`` = (F_r, F_n): returns
    ``(E, ṙ (3), ṅ (3))``."""
    E, gr, gn, A, M = _integrate(rx, ry, rz, nx, ny, nz, l, prm, True)
    Z = _friction(A, M, l, prm[P_ETA0], prm[P_ETA1R])
    F = np.empty(6)
    F[0] = f0 - gr[0]
    F[1] = f1 - gr[1]
    F[2] = f2 - gr[2]
    F[3] = f3 - gn[0]
    F[4] = f4 - gn[1]
    F[5] = f5 - gn[2]
    v = velocity_matrix(Z, nx, ny, nz, F)
    return E, v[0], v[1], v[2], v[3], v[4], v[5]
