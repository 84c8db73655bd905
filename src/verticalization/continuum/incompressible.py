"""Incompressible continuum models: pressure on flat and spherical surfaces.

Supplementary Note, "Origin of vertical ordering" and "The effect of surface
curvature" (Supplementary Fig. 14).  An incompressible biofilm whose area
grows exponentially at rate ``alpha`` from one point, driven by the
gradient of the surface pressure against the surface drag ``eta``
(``dp/dr = -eta v``):

* flat surface: ``v = alpha r / 2`` and ``p = (alpha eta / 4) (R_B^2 - r^2)``;
* sphere of radius ``R``, ``r`` and ``R_B`` geodesic distances from the origin:
  the cap of extent ``r`` has area ``A = 2 pi R^2 (1 - cos(r/R))`` and
  circumference ``2 pi R sin(r/R)``, so ``v = alpha A / (2 pi R sin(r/R)) =
  alpha R tan(r / 2R)`` and ``p = 2 eta alpha R^2 [log cos(r/2R) - log cos(R_B/2R)]``,
  defined for ``R_B < pi R``.  (The Supplement prints the velocity with
  ``sqrt(1 - R (1 - A/(2 pi R^2))^2)`` in the denominator; the geometry above
  gives ``R sqrt(1 - (1 - A/(2 pi R^2))^2) = R sin(r/R)``, with which its
  pressure follows.)

The pressure at the origin, ``p(0)``, versus ``R_B`` is Supplementary Fig. 14.
Units: ``alpha`` [1/T], ``eta`` [pressure T / L^2] so that ``p`` comes out in
the unit of ``eta alpha L^2``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError

__all__ = [
    "flat_pressure",
    "spherical_pressure",
    "spherical_velocity",
    "origin_pressure",
    "incompressible_front_speed",
    "plot_curvature_pressure",
]


def _check_positive(**values: float) -> None:
    for name, val in values.items():
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise ConfigError(f"{name}={val!r} is out of range: allowed {name} > 0")


def flat_pressure(r, extent: float, alpha: float, eta: float) -> np.ndarray:
    """``p = (alpha eta / 4) (R_B^2 - r^2)`` for ``0 <= r <= R_B``, 0 beyond."""
    _check_positive(extent=extent, alpha=alpha, eta=eta)
    r = np.asarray(r, dtype=float)
    return np.where(r <= extent, 0.25 * alpha * eta * (extent**2 - r**2), 0.0)


def spherical_velocity(r, alpha: float, radius: float) -> np.ndarray:
    """Radial (geodesic) velocity ``v = alpha R tan(r / 2R)`` on a sphere of radius R."""
    _check_positive(alpha=alpha, radius=radius)
    return alpha * radius * np.tan(np.asarray(r, dtype=float) / (2.0 * radius))


def spherical_pressure(r, extent: float, alpha: float, eta: float, radius: float) -> np.ndarray:
    """``p = 2 eta alpha R^2 [log cos(r/2R) - log cos(R_B/2R)]`` for ``r <= R_B < pi R``."""
    _check_positive(extent=extent, alpha=alpha, eta=eta, radius=radius)
    if extent >= math.pi * radius:
        raise ConfigError(
            f"extent={extent!r} covers the whole sphere of radius {radius!r}: allowed "
            f"extent < pi R = {math.pi * radius:g}")
    r = np.asarray(r, dtype=float)
    inside = np.minimum(r, extent)
    p = 2.0 * eta * alpha * radius**2 * (np.log(np.cos(inside / (2.0 * radius)))
                                         - math.log(math.cos(extent / (2.0 * radius))))
    return np.where(r <= extent, p, 0.0)


def origin_pressure(extent, alpha: float, eta: float, radius: float | None = None) -> np.ndarray:
    """Pressure at the origin versus extent ``R_B`` (Supplementary Fig. 14).

    ``radius=None``: flat surface, ``alpha eta R_B^2 / 4``; otherwise the sphere,
    ``-2 eta alpha R^2 log cos(R_B / 2R)`` (``R_B < pi R``).
    """
    extent = np.asarray(extent, dtype=float)
    if radius is None:
        return 0.25 * alpha * eta * extent**2
    _check_positive(radius=radius)
    if np.any(extent >= math.pi * radius):
        raise ConfigError(f"extent must stay below pi R = {math.pi * radius:g} on a sphere")
    return -2.0 * eta * alpha * radius**2 * np.log(np.cos(extent / (2.0 * radius)))


def incompressible_front_speed(alpha: float, p_t: float, eta: float) -> float:
    """Steady speed of the incompressible front, ``c* = sqrt(2 alpha p_t / eta)``.

    "Origin of vertical ordering" gives the scaling ``c* ~ sqrt(alpha p_t / eta)``.
    In one dimension (or at large radius) the periphery of width ``w`` grows
    at ``alpha`` behind a motionless vertical interior, so ``v = alpha (x -
    x_t)``, ``p_t = eta alpha w^2 / 2`` and ``c* = alpha w`` give the prefactor.
    """
    _check_positive(alpha=alpha, p_t=p_t, eta=eta)
    return math.sqrt(2.0 * alpha * p_t / eta)


def plot_curvature_pressure(ax=None, radius: float = 1.0, alpha: float = 1.0, eta: float = 1.0,
                            n: int = 400):
    """Supplementary Fig. 14: ``p(0)`` versus ``R_B`` on a sphere (solid) and flat (dashed)."""
    import matplotlib.pyplot as plt

    ax = ax if ax is not None else plt.figure().add_subplot()
    rb = np.linspace(0.0, 0.97 * math.pi * radius, n)
    ax.plot(rb / radius, origin_pressure(rb, alpha, eta, radius) / (eta * alpha * radius**2),
            color="k", lw=2, label="sphere of radius R")
    ax.plot(rb / radius, origin_pressure(rb, alpha, eta) / (eta * alpha * radius**2),
            color="k", lw=2, ls="--", label="flat surface")
    ax.set_xlabel(r"biofilm extent $R_B/R$ (geodesic, in sphere radii)")
    ax.set_ylabel(r"pressure at the origin $p(0)\,/\,(\eta\alpha R^2)$")
    ax.set_xlim(0, rb[-1] / radius)
    ax.set_ylim(0, 3.0)
    ax.legend(frameon=False)
    return ax
