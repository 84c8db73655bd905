"""Compressive instabilities of one-dimensional media (Supplementary Fig. 3).

Supplementary "Cell line instability".

**Case I, Euler buckling.**  ``E_rod = (1/2) ∫ [kappa h''² - F h'²] dx`` with
``h = sum_q h_q sin(q x)``: a mode is unstable when ``F > kappa q²``, so the first one is the
longest, ``q1 = pi / l_tot`` (:func:`euler_critical_load`).

**Case II, line of cells, continuum form of the Supplement.**  With the end-to-end
contraction ``Delta x = (1/2) ∫ [c1 h'² + c2 theta² - c3 theta h'] dx`` and the surface energy
``(1/2) ∫ [lambda1 h² + lambda2 theta²] dx``, the energy under load ``F`` is
``E_col = E_ad - F Delta x``.  (The Supplement's ``E_col`` swaps the labels: it writes
``+F c2 theta h' - F c3 theta²`` for ``+F (c3/2) theta h' - F (c2/2) theta²``; its own
statement "unstable when F > lambda2 / c2" uses the labels of ``Delta x``.)  For the
out-of-phase mode ``h = h_q sin qx``, ``theta = theta_q cos qx`` the energy per mode is the
quadratic form of::

    M(q) = [[lambda1 - F c1 q²,   F c3 q / 2],
            [F c3 q / 2,          lambda2 - F c2]]

whose determinant vanishes at the critical load ``F_c(q)``
(:func:`continuum_critical_load`).  ``F_c`` falls monotonically with ``q``: the first
unstable mode is the *highest* one the medium carries, i.e. the cell scale.

**Case II, discrete line built from the model cell** (not in the paper; the check of the
continuum form).  ``N`` stiff spherocylinders of cylinder length ``l`` and radius ``R`` touch
cap to cap (spacing ``a = l + 2R``); cell ``j`` has centre height ``h_j`` and angle
``theta_j``, restored by the model cell's own surface stiffnesses ``k_z = 3 E0 l`` and
``b3`` (:mod:`.closed_forms`).  Keeping the distance of neighbouring centre-line end points
at ``2R`` gives the exact contraction::

    Delta x = sum_j [ (l/2)(2 - cos theta_j - cos theta_{j+1}) + 2R - sqrt(4R² - dz_j²) ],
    dz_j = h_{j+1} - h_j - (l/2)(sin theta_j + sin theta_{j+1}),

whose long-wave limit is the continuum form with ``c1 = a/(2R)``, ``c2 = l/a + l²/(2 R a)``,
``c3 = l/R``, ``lambda1 = k_z/a``, ``lambda2 = b3/a`` (:func:`continuum_coefficients`).  In a
Bloch mode of phase ``q`` per cell the angular part of the contraction carries a factor
``cos²(q/2)`` that the continuum form drops; with the model cell's stiffnesses
(``k_z >> b3``) this factor wins, the band ``F_c(q)`` is lowest at ``q -> 0`` and rises by a
factor 1.5-3.5 to ``q = pi`` (:func:`discrete_critical_loads`).  The contrast with Euler
buckling survives in the form that matters for localisation: the restoring potential is
on-site, so a single tilted cell (:func:`single_cell_critical_load`) goes unstable at a load
within a factor ``(1 + l/(2R)) / (1 + l/(4R)) < 2`` of the most unstable extended mode, where
an Euler rod's localised modes cost ``kappa q²``, without bound.

Units: lengths µm, loads F pN, kappa pN µm², k_z pN/µm, b3 pN µm, lambda per unit length.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla

__all__ = [
    "euler_critical_load",
    "euler_first_mode",
    "continuum_critical_load",
    "continuum_coefficients",
    "discrete_mode_matrices",
    "discrete_critical_loads",
    "discrete_ring_modes",
    "ring_contraction",
    "single_cell_critical_load",
    "first_unstable_mode",
]


# --- Case I ---------------------------------------------------------------------------------
def euler_critical_load(q, kappa: float):
    """Critical load ``F_c(q) = kappa q²`` [pN] of the Euler mode ``sin(q x)``."""
    return kappa * np.asarray(q, dtype=float) ** 2


def euler_first_mode(l_tot: float, kappa: float) -> tuple[int, float]:
    """First mode to buckle, ``(n, F_c)`` with ``q_n = n pi / l_tot``: always ``n = 1``."""
    return 1, float(euler_critical_load(math.pi / l_tot, kappa))


# --- Case II, continuum ----------------------------------------------------------------------
def continuum_critical_load(q, lambda1: float, lambda2: float, c1: float, c2: float,
                            c3: float):
    """Smallest positive load with ``det M(q) = 0`` [pN] (see module docstring).

    ``det M = a F² + b F + c`` with ``a = q² (c1 c2 - c3²/4)``, ``b = -(lambda1 c2 + lambda2
    c1 q²)``, ``c = lambda1 lambda2``.
    """
    q = np.atleast_1d(np.asarray(q, dtype=float))
    a = q**2 * (c1 * c2 - 0.25 * c3**2)
    b = -(lambda1 * c2 + lambda2 * c1 * q**2)
    c = lambda1 * lambda2
    out = np.empty_like(q)
    for i in range(q.size):
        if abs(a[i]) < 1e-300:
            out[i] = -c / b[i]
            continue
        roots = np.roots([a[i], b[i], c]).real
        roots = roots[roots > 0.0]
        out[i] = roots.min() if roots.size else math.inf
    return out if out.size > 1 else float(out[0])


def continuum_coefficients(l: float, R: float, k_z: float, b3: float) -> dict[str, float]:
    """Long-wave coefficients of the discrete line (per unit length of line).

    ``c1 = a/(2R)``, ``c2 = l/a + l²/(2 R a)``, ``c3 = l/R`` (so that ``Delta x = (1/2) ∫
    [c1 h'² + c2 theta² - c3 theta h'] dx``), ``lambda1 = k_z/a``, ``lambda2 = b3/a``,
    with the spacing ``a = l + 2R``.
    """
    a = l + 2.0 * R
    return {"lambda1": k_z / a, "lambda2": b3 / a, "c1": a / (2.0 * R),
            "c2": l / a + l * l / (2.0 * R * a), "c3": l / R, "spacing": a}


# --- Case II, discrete line of model cells -------------------------------------------------
def discrete_mode_matrices(q: float, l: float, R: float, k_z: float,
                           b3: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-cell quadratic forms of a Bloch mode ``(h_j, theta_j) = Re[(H, T) e^(i q j)]``.

    Returns ``(K, D)`` (2x2, Hermitian): energy ``(1/2) v^H K v`` with ``K = diag(k_z, b3)``
    and contraction ``(1/2) v^H D v``, ``D = l e_T e_T^T + g* g^T / (2R)``,
    ``g = (e^(iq) - 1, -(l/2)(1 + e^(iq)))`` (the linearised ``dz_j = g . v``).
    """
    g = np.array([np.exp(1j * q) - 1.0, -0.5 * l * (1.0 + np.exp(1j * q))])
    D = np.outer(g.conj(), g) / (2.0 * R)
    D[1, 1] += l
    return np.diag([k_z, b3]).astype(complex), D


def discrete_critical_loads(q, l: float, R: float, k_z: float, b3: float):
    """Critical load ``F_c(q)`` [pN] of the discrete line: ``1 / max eig(D, K)``.

    Requires ``b3 > 0`` (a cell stable on its own); ``q`` in (0, pi] is the phase per cell.
    """
    q = np.atleast_1d(np.asarray(q, dtype=float))
    out = np.empty_like(q)
    for i, qi in enumerate(q):
        K, D = discrete_mode_matrices(qi, l, R, k_z, b3)
        mu = sla.eigh(D, K, eigvals_only=True)
        out[i] = 1.0 / mu.max()
    return out if out.size > 1 else float(out[0])


def _ring_hessians(n: int, l: float, R: float, k_z: float,
                   b3: float) -> tuple[np.ndarray, np.ndarray]:
    """Energy and contraction Hessians (2n x 2n, order h_0, th_0, h_1, ...) of a ring."""
    K = np.diag(np.tile([k_z, b3], n)).astype(float)
    D = np.zeros((2 * n, 2 * n))
    for j in range(n):
        jn = (j + 1) % n
        g = np.zeros(2 * n)
        g[2 * jn] += 1.0
        g[2 * j] -= 1.0
        g[2 * j + 1] -= 0.5 * l
        g[2 * jn + 1] -= 0.5 * l
        D += np.outer(g, g) / (2.0 * R)
        D[2 * j + 1, 2 * j + 1] += 0.5 * l
        D[2 * jn + 1, 2 * jn + 1] += 0.5 * l
    return K, D


def discrete_ring_modes(n: int, l: float, R: float, k_z: float,
                        b3: float) -> tuple[np.ndarray, np.ndarray]:
    """All critical loads [pN] and modes of a ring of ``n`` cells, lowest load first.

    Generalised eigenproblem ``K v = F D v`` of the exact linearisation of ``Delta x`` (the
    ring's two zero modes, uniform translation in height, have ``F = inf``).  Returns
    ``(F, V)`` with ``V[:, i]`` the mode of load ``F[i]`` (order ``h_0, theta_0, h_1, ...``).
    """
    K, D = _ring_hessians(n, l, R, k_z, b3)
    mu, V = sla.eigh(D, K)
    with np.errstate(divide="ignore"):
        F = np.where(mu > 1e-12 * mu.max(), 1.0 / np.where(mu > 0, mu, 1.0), np.inf)
    order = np.argsort(F)
    return F[order], V[:, order]


def ring_contraction(h, theta, l: float, R: float) -> float:
    """Exact contraction ``Delta x`` [µm] of a ring of cells (see module docstring).

    ``h`` (n,) centre heights [µm], ``theta`` (n,) angles [rad]; neighbours ``j, j+1``
    (cyclic) keep their facing centre-line end points ``2R`` apart.
    """
    h = np.asarray(h, dtype=float)
    th = np.asarray(theta, dtype=float)
    hn, tn = np.roll(h, -1), np.roll(th, -1)
    dz = hn - h - 0.5 * l * (np.sin(th) + np.sin(tn))
    return float(np.sum(0.5 * l * (2.0 - np.cos(th) - np.cos(tn))
                        + 2.0 * R - np.sqrt(4.0 * R * R - dz * dz)))


def single_cell_critical_load(l: float, R: float, b3: float) -> float:
    """Load [pN] that tilts one cell of a line whose neighbours stay put.

    ``Delta x = (l/2) theta² + 2 (l theta / 2)² / (4R)`` so ``F = b3 / (l + l²/(4R))``.
    (The height of the tilted cell decouples by symmetry.)
    """
    return b3 / (l + l * l / (4.0 * R))


def first_unstable_mode(critical_loads, q) -> tuple[float, float]:
    """``(q*, F*)``: the mode that goes unstable first as the load grows from zero."""
    F = np.asarray(critical_loads, dtype=float)
    i = int(np.argmin(F))
    return float(np.asarray(q, dtype=float)[i]), float(F[i])
