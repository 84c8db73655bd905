"""Friction of one cell and the constrained mobility solve.

Supplementary "Viscosity": the dissipation function of cell i is

    P_i = 1/2 ∫_{-l/2}^{l/2} ( η0 |v(s)|² + (η1 a(s) / R) |v(s) - (v(s)·ẑ) ẑ|² ) ds,
    v(s) = ṙ + s ṅ,

with a(s) the contact-area density of the surface contact.  With the moments
A_k = ∫ s^k a(s) ds and the in-plane projector P = I - ẑẑ, ∂P_i/∂(ṙ, ṅ) = Z (ṙ, ṅ)
with the symmetric 6×6 friction matrix

    Z_rr = η0 l I        + (η1 A0 / R) P
    Z_rn =                 (η1 A1 / R) P
    Z_nn = η0 l³/12 I    + (η1 A2 / R) P .

The equations of motion (Supplementary "Equations of motion") are
Z q̇ = F + λ (0, n) with the Lagrange multiplier λ enforcing n·ṅ = 0.  Because
P is diagonal, Z splits into one 2×2 block per in-plane axis (the same block
for x and y) and two scalars for z, so the solve is closed-form:

    u = Z⁻¹ F,   w = Z⁻¹ (0, n),   λ = -(n·u_n)/(n·w_n),   q̇ = u + λ w .

The result satisfies n·ṅ = 0 exactly (up to rounding) for any positive A0,
A2 with A0 A2 >= A1² (Cauchy-Schwarz for a(s) >= 0).
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel

__all__ = ["constrained_velocity", "velocity", "velocity_matrix", "friction_matrix"]


@kernel
def constrained_velocity(n, F_r, F_n, l, eta0, eta1_over_R, A0, A1, A2, v_r, v_n):
    """Velocities (ṙ, ṅ) of one cell under generalized forces (F_r, F_n).

    Parameters
    ----------
    n : (3,) unit director.
    F_r, F_n : (3,) generalized forces -dE/dr [pN] and -dE/dn [pN µm].
    l : cylinder length [µm]; eta0 : ambient viscosity [pN s/µm²];
    eta1_over_R : η1 / R [pN s/µm³]; A0, A1, A2 : contact-area moments
    [µm², µm³, µm⁴].
    v_r, v_n : (3,) outputs, ṙ [µm/s] and ṅ [1/s].
    """
    vr0, vr1, vr2, vn0, vn1, vn2 = velocity(n[0], n[1], n[2], F_r[0], F_r[1], F_r[2], F_n[0],
                                            F_n[1], F_n[2], l, eta0, eta1_over_R, A0, A1, A2)
    v_r[0] = vr0
    v_r[1] = vr1
    v_r[2] = vr2
    v_n[0] = vn0
    v_n[1] = vn1
    v_n[2] = vn2


@kernel(inline="always")
def velocity(n0, n1, n2, fr0, fr1, fr2, fn0, fn1, fn2, l, eta0, eta1_over_R, A0, A1, A2):
    """:func:`constrained_velocity` on scalars: ``(ṙ_x, ṙ_y, ṙ_z, ṅ_x, ṅ_y, ṅ_z)``."""
    a = eta0 * l + eta1_over_R * A0
    b = eta1_over_R * A1
    c = eta0 * l * l * l / 12.0 + eta1_over_R * A2
    inv_det = 1.0 / (a * c - b * b)
    zr = 1.0 / (eta0 * l)
    zn = 12.0 / (eta0 * l * l * l)
    # n·u_n and n·w_n (the in-plane axes first, then z, in this order)
    nu = n0 * (a * fn0 - b * fr0) * inv_det
    nw = n0 * n0 * a * inv_det
    nu += n1 * (a * fn1 - b * fr1) * inv_det
    nw += n1 * n1 * a * inv_det
    nu += n2 * fn2 * zn
    nw += n2 * n2 * zn
    lam = -nu / nw
    g0 = fn0 + lam * n0
    g1 = fn1 + lam * n1
    return ((c * fr0 - b * g0) * inv_det, (c * fr1 - b * g1) * inv_det, fr2 * zr,
            (a * g0 - b * fr0) * inv_det, (a * g1 - b * fr1) * inv_det, (fn2 + lam * n2) * zn)


def friction_matrix(l: float, eta0: float, eta1_over_R: float, A0: float, A1: float,
                    A2: float) -> np.ndarray:
    """The dense 6×6 friction matrix Z of the module docstring (reference, numpy)."""
    P = np.diag([1.0, 1.0, 0.0])
    eye = np.eye(3)
    Z = np.zeros((6, 6))
    Z[:3, :3] = eta0 * l * eye + eta1_over_R * A0 * P
    Z[:3, 3:] = eta1_over_R * A1 * P
    Z[3:, :3] = eta1_over_R * A1 * P
    Z[3:, 3:] = eta0 * l**3 / 12.0 * eye + eta1_over_R * A2 * P
    return Z


@kernel
def velocity_matrix(Z, n0, n1, n2, F):
    """Constrained velocities ``(ṙ, ṅ)`` (6,) for a general symmetric positive-definite
    6×6 friction matrix Z (a curved substrate's, :mod:`.curved`) and generalized forces
    F = (F_r, F_n): ``u = Z⁻¹ F``, ``w = Z⁻¹ (0, n)``, ``λ = -(n·u_n)/(n·w_n)``,
    ``q̇ = u + λ w``, by a Cholesky factorisation of Z."""
    L = np.zeros((6, 6))
    for j in range(6):
        d = Z[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        d = np.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, 6):
            t = Z[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
    rhs = np.zeros((6, 2))
    for k in range(6):
        rhs[k, 0] = F[k]
    rhs[3, 1] = n0
    rhs[4, 1] = n1
    rhs[5, 1] = n2
    for c in range(2):  # forward, then backward substitution
        for i in range(6):
            t = rhs[i, c]
            for k in range(i):
                t -= L[i, k] * rhs[k, c]
            rhs[i, c] = t / L[i, i]
        for i in range(5, -1, -1):
            t = rhs[i, c]
            for k in range(i + 1, 6):
                t -= L[k, i] * rhs[k, c]
            rhs[i, c] = t / L[i, i]
    nu = n0 * rhs[3, 0] + n1 * rhs[4, 0] + n2 * rhs[5, 0]
    nw = n0 * rhs[3, 1] + n1 * rhs[4, 1] + n2 * rhs[5, 1]
    lam = -nu / nw
    out = np.empty(6)
    for k in range(6):
        out[k] = rhs[k, 0] + lam * rhs[k, 1]
    return out
