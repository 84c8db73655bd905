"""Rigid spherical pistons around a model cell, and the compression threshold.

Supplementary "Instability of model cell to compression" (Fig. 2a inset, magenta curve).

Geometry.  The cell starts horizontal along x, centre ``(0, 0, z0)`` with ``z0 = R - delta0``.
Pistons are rigid spheres of radius ``R`` whose centres lie at the height ``z0`` of the initial
mid-line, a distance ``2R`` from the centre line, spread uniformly around the footprint:

* side pistons at ``(s, ±2R, z0)``, ``s in [-l/2, l/2]``, perimeter element ``ds``, moving
  along ``∓y``;
* cap pistons at ``(±(l/2 + 2R sin phi), 2R cos phi, z0)``, ``phi in [0, pi]``, perimeter
  element ``R dphi`` (the footprint's semicircle, so that the total perimeter is
  ``2 l + 2 pi R`` as in the engine's pressure), moving towards the end of the centre line.

Each piston moves along its initial line of action ``u`` (from its centre to its closest point
on the initial centre line) by the displacement ``Delta`` [µm] that keeps it touching the cell:
the distance from its centre to the centre-line *segment* equals ``2R``.  This is the
Supplement's ``|d_side| = 2R`` (distance to the line) and ``|d_end| = 2R`` (distance to the
end point) in one rule; its printed ``m = (sin phi, 0, cos phi)`` must be read
``(sin phi, cos phi, 0)`` (an in-plane direction) and its cap integral ``∫ dphi`` as
``∫ R dphi`` (equal at R = 1).  The pistons push with the pressure ``p`` [pN/µm] (force per
unit length of perimeter) and do the work ``W_p = p sum_i w_i Delta_i``.

Threshold.  ``E_cp(z, theta) = E_s - W_p``.  Its Hessian is ``H_s - p H_w`` with ``H_w`` the
Hessian of ``W_p / p`` (second differences, Richardson-extrapolated); ``p_t`` is the root of
its smallest eigenvalue, by Brent's method.  The mobility-weighted matrix of the Supplement,
``D = -diag(1/(eta0 l), 12/(eta0 l³)) H``, has the same sign structure (a congruence), so
its first eigenvalue crosses zero at the same ``p``; :func:`stiffness_matrix` returns it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..errors import ConfigError
from .model_cell import ModelCell

__all__ = ["Pistons", "CompressionResult", "compression_threshold", "stiffness_matrix",
           "tilted_branch", "verticalization_pressure"]

_RULES = ("gauss", "uniform")


@dataclass(frozen=True)
class Pistons:
    """Piston centres ``P0`` (n, 3) [µm], inward directions ``u`` (n, 3), weights ``w`` (n,) [µm].

    ``n_side`` pistons per side, ``n_cap`` per cap; ``rule`` ``'gauss'`` (Gauss-Legendre
    positions and weights) or ``'uniform'`` (equally spaced pistons, mid-point weights: the
    literal discrete piston ring, error O(n⁻²)).
    """

    P0: np.ndarray
    u: np.ndarray
    w: np.ndarray
    z0: float
    l: float
    R: float

    @classmethod
    def around(cls, cell: ModelCell, n_side: int = 24, n_cap: int = 24,
               rule: str = "gauss") -> "Pistons":
        if rule not in _RULES:
            raise ConfigError(f"rule={rule!r} is not known: allowed {', '.join(_RULES)}")
        if n_side < 1 or n_cap < 1:
            raise ConfigError(f"n_side={n_side!r} and n_cap={n_cap!r} must be >= 1")
        l, R, z0 = cell.l, cell.R, cell.z0
        L = 0.5 * l
        if rule == "gauss":
            xs, ws = np.polynomial.legendre.leggauss(n_side)
            xc, wc = np.polynomial.legendre.leggauss(n_cap)
        else:
            xs = -1.0 + (2.0 * np.arange(n_side) + 1.0) / n_side
            ws = np.full(n_side, 2.0 / n_side)
            xc = -1.0 + (2.0 * np.arange(n_cap) + 1.0) / n_cap
            wc = np.full(n_cap, 2.0 / n_cap)
        s, ds = L * xs, L * ws
        phi, dphi = 0.5 * math.pi * (xc + 1.0), 0.5 * math.pi * wc
        P, U, W = [], [], []
        for sign in (1.0, -1.0):  # the two sides, y = ±2R
            P.append(np.column_stack([s, np.full_like(s, sign * 2.0 * R), np.full_like(s, z0)]))
            U.append(np.tile([0.0, -sign, 0.0], (s.size, 1)))
            W.append(ds)
        sp, cp = np.sin(phi), np.cos(phi)
        for sign in (1.0, -1.0):  # the two caps, x = ±(l/2 + ...)
            P.append(np.column_stack([sign * (L + 2.0 * R * sp), 2.0 * R * cp,
                                      np.full_like(sp, z0)]))
            U.append(np.column_stack([-sign * sp, -cp, np.zeros_like(sp)]))
            W.append(R * dphi)
        return cls(np.vstack(P), np.vstack(U), np.concatenate(W), z0, l, R)

    @property
    def perimeter(self) -> float:
        """Sum of the weights: the footprint perimeter ``2 l + 2 pi R`` [µm]."""
        return float(self.w.sum())

    def displacements(self, z: float, theta: float) -> np.ndarray:
        """Inward displacement ``Delta_i`` [µm] of each piston at cell state ``(z, theta)``."""
        n = np.array([math.cos(theta), 0.0, math.sin(theta)])
        C = np.array([0.0, 0.0, z])
        L, R2 = 0.5 * self.l, 4.0 * self.R**2
        w = self.P0 - C
        # distance to the infinite centre line: |w_perp + Delta u_perp|² = 4R²
        wp = w - np.outer(w @ n, n)
        up = self.u - np.outer(self.u @ n, n)
        a = np.einsum("ij,ij->i", up, up)
        b = np.einsum("ij,ij->i", wp, up)
        c = np.einsum("ij,ij->i", wp, wp) - R2
        # A piston moving along the cell's axis (a purely axial load at an end) never meets
        # the infinite line: it always touches the end point.
        line = a > 1e-12
        delta = np.full(a.size, np.nan)
        delta[line] = _first_root(a[line], b[line], c[line])
        t = np.full(a.size, np.nan)
        t[line] = np.einsum("ij,j->i", w[line] + delta[line, None] * self.u[line], n)
        t[~line] = w[~line] @ n
        out = ~line | (np.abs(t) > L)
        if np.any(out):  # closest point is an end of the segment: |w_e + Delta u|² = 4R²
            E = C + np.sign(t[out])[:, None] * L * n
            we = self.P0[out] - E
            ue = self.u[out]
            delta[out] = _first_root(np.ones(we.shape[0]), np.einsum("ij,ij->i", we, ue),
                                     np.einsum("ij,ij->i", we, we) - R2)
        return delta

    def work(self, z: float, theta: float) -> float:
        """Piston work per unit pressure, ``W_p / p = sum_i w_i Delta_i`` [µm²]."""
        return float(self.w @ self.displacements(z, theta))

    def work_hessian(self, step: float, delta0: float) -> np.ndarray:
        """Hessian of ``W_p / p`` at the rest state in ``(z, theta)`` [1, µm, µm²].

        Second central differences with steps ``step * delta0`` and
        ``step * 2 delta0 / max(l, 2R)`` (the caps set the angular scale of short cells),
        Richardson-extrapolated from ``h`` and ``h/2``.
        """
        z0 = self.z0
        hz, ht = step * delta0, step * 2.0 * delta0 / max(self.l, 2.0 * self.R)
        W = self.work

        def fd(k: float) -> np.ndarray:
            a, b = hz * k, ht * k
            w0 = W(z0, 0.0)
            wzz = (W(z0 + a, 0.0) - 2.0 * w0 + W(z0 - a, 0.0)) / (a * a)
            wtt = (W(z0, b) - 2.0 * w0 + W(z0, -b)) / (b * b)
            wzt = (W(z0 + a, b) - W(z0 + a, -b) - W(z0 - a, b) + W(z0 - a, -b)) / (4.0 * a * b)
            return np.array([[wzz, wzt], [wzt, wtt]])

        return (4.0 * fd(0.5) - fd(1.0)) / 3.0


def _first_root(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Smaller root of ``a x² + 2 b x + c = 0`` with ``b < 0`` (first contact), stably."""
    disc = np.sqrt(np.maximum(b * b - a * c, 0.0))
    return c / (-b + disc)


@dataclass(frozen=True)
class CompressionResult:
    """Numerical compression threshold of one model cell.

    ``p_t`` [pN/µm] (negative: the horizontal cell is unstable even without load, it would
    need tension); ``H_s`` and ``H_w`` the Hessians of ``E_s`` and of ``W_p / p`` at rest in
    ``(z, theta)``; ``mode`` the eigenvector that goes unstable (``(z, theta)`` components).
    """

    p_t: float
    H_s: np.ndarray
    H_w: np.ndarray
    mode: np.ndarray

    @property
    def unstable_at_rest(self) -> bool:
        return bool(self.p_t <= 0.0)

    def hessian(self, p: float) -> np.ndarray:
        """Hessian of ``E_cp = E_s - W_p`` at pressure ``p`` [pN/µm]."""
        return self.H_s - p * self.H_w


def compression_threshold(cell: ModelCell, step: float = 1.0e-2, n_side: int = 24,
                          n_cap: int = 24, rule: str = "gauss",
                          pistons: Pistons | None = None,
                          piston_step: float = 0.2) -> CompressionResult:
    """Pressure [pN/µm] at which the first eigenvalue of the Hessian of ``E_cp`` crosses zero.

    Hessians at the rest state ``(z0, 0)`` by Richardson-extrapolated differences: of the
    exact energy gradient with ``step`` (see :meth:`ModelCell.hessian`; error O(step⁴)) and of
    the piston work with ``piston_step`` (second differences of values, so a larger step:
    truncation O(step⁴) against round-off O(1/step²), best near 0.1-0.3); pistons from
    :meth:`Pistons.around`; the root of
    ``lambda_min(H_s - p H_w)`` in ``p`` by Brent's method on a bracket grown from ``p = 0``.
    """
    pistons = pistons or Pistons.around(cell, n_side, n_cap, rule)
    H_s = cell.hessian(cell.z0, 0.0, step)
    H_w = pistons.work_hessian(piston_step, cell.delta0)
    lam = lambda p: float(np.linalg.eigvalsh(H_s - p * H_w)[0])  # noqa: E731
    scale = abs(H_s[1, 1]) / max(H_w[1, 1], 1e-300) + 1e-300
    lo, hi = 0.0, scale
    if lam(0.0) > 0.0:
        while lam(hi) > 0.0:
            lo, hi = hi, 2.0 * hi
    else:
        lo, hi = -scale, 0.0
        while lam(lo) <= 0.0:
            lo, hi = 2.0 * lo, lo
    p_t = brentq(lam, lo, hi, xtol=1e-14 * scale, rtol=1e-13)
    _, vecs = np.linalg.eigh(H_s - p_t * H_w)
    return CompressionResult(float(p_t), H_s, H_w, vecs[:, 0])


def stiffness_matrix(result: CompressionResult, p: float, l: float, eta0: float) -> np.ndarray:
    """The Supplement's ``D`` [1/s]: ``-diag(1/(eta0 l), 12/(eta0 l³)) . Hess E_cp(p)``.

    ``eta0`` [pN s/µm²] ambient viscosity (the Supplement's leading-order mobilities of
    ``z`` and ``theta``).  Stable when both eigenvalues are negative.
    """
    M = np.diag([1.0 / (eta0 * l), 12.0 / (eta0 * l**3)])
    return -M @ result.hessian(p)


def _work_gradient(pistons: Pistons, z: float, theta: float, hz: float,
                   ht: float) -> np.ndarray:
    W = pistons.work
    return np.array([(W(z + hz, theta) - W(z - hz, theta)) / (2.0 * hz),
                     (W(z, theta + ht) - W(z, theta - ht)) / (2.0 * ht)])


def tilted_branch(cell: ModelCell, thetas, n_pistons: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """Equilibria of ``E_cp`` off the horizontal: the pressure ``p(theta)`` and height ``z``.

    Not in the paper.  For each angle ``theta`` [rad] > 0 solve ``dE_s/dz = p dW/dz`` and
    ``dE_s/dtheta = p dW/dtheta`` for ``(z, p)``: the second gives ``p`` for given ``z``, the
    first is then a root in ``z``.  As ``theta -> 0``, ``p -> p_t``; if ``p(theta)`` rises the
    pitchfork at ``p_t`` is supercritical (the cell tilts to a new stable angle) and it
    verticalizes only past the branch's first maximum, :func:`verticalization_pressure`.
    Returns ``(p [pN/µm], z [µm])``, ``nan`` where no root is found.
    """
    pistons = Pistons.around(cell, n_pistons, n_pistons)
    d0 = cell.delta0
    hz, ht = 1e-6 * d0, 1e-6 * 2.0 * d0 / cell.l
    ps, zs = [], []
    z_prev = cell.z0
    for th in np.atleast_1d(np.asarray(thetas, dtype=float)):
        def p_of(z: float) -> float:
            return cell.gradient(z, th)[1] / _work_gradient(pistons, z, th, hz, ht)[1]

        def g(z: float) -> float:
            return cell.gradient(z, th)[0] - p_of(z) * _work_gradient(pistons, z, th, hz, ht)[0]

        root = math.nan
        for width in (0.05, 0.2, 0.5, 1.0, 2.0):  # bracket around the previous height
            lo, hi = z_prev - width * d0, z_prev + width * d0
            if g(lo) * g(hi) < 0.0:
                root = brentq(g, lo, hi, xtol=1e-13 * cell.R)
                break
        if math.isfinite(root):
            z_prev = root
            ps.append(p_of(root))
        else:
            ps.append(math.nan)
        zs.append(root)
    return np.array(ps), np.array(zs)


def verticalization_pressure(cell: ModelCell, theta_max_factor: float = 3.0, n: int = 120,
                             n_pistons: int = 24) -> tuple[float, float]:
    """First maximum of the tilted branch, ``(p_v [pN/µm], theta_v [rad])``.

    Scanned on ``n`` angles up to ``theta_max_factor`` times the detachment angle
    ``2 delta0 / l``.  ``(nan, nan)`` if the branch has no maximum in the scan.
    """
    th = np.linspace(0.0, theta_max_factor * 2.0 * cell.delta0 / cell.l, n + 1)[1:]
    p, _ = tilted_branch(cell, th, n_pistons)
    ok = np.isfinite(p)
    drops = np.nonzero(ok[:-1] & ok[1:] & (np.diff(p) < 0.0))[0]
    if drops.size == 0:
        return math.nan, math.nan
    i = int(drops[0])
    lo, hi = th[max(i - 1, 0)], th[i + 1]
    res = minimize_scalar(lambda t: -tilted_branch(cell, [t], n_pistons)[0][0],
                          bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-6 * (hi - lo)})
    if np.isfinite(res.fun) and -res.fun > p[i]:
        return float(-res.fun), float(res.x)
    return float(p[i]), float(th[i])
