"""Supplementary Fig. 14: the incompressible continuum model on a sphere.

The paper treats curved surfaces only in its continuum model (Supplementary Note, "The effect
of surface curvature"): an incompressible biofilm whose area grows as ``e^{alpha t}`` from one
point of a sphere of radius ``R``, pushed by the pressure gradient against the surface drag
(``dp/dr = -eta v``).  With ``r`` and ``R_B`` geodesic distances from the origin
(:mod:`verticalization.continuum.incompressible`)::

    p_sphere(r) = 2 eta alpha R^2 [log cos(r/2R) - log cos(R_B/2R)]
    p_flat(r)   = (eta alpha / 4) (R_B^2 - r^2)

Both scale with ``eta alpha``, so the figure is parameter-free once lengths are in units of
``R``:

* (a) the pressure at the origin against the extent, sphere and plane (the paper's panel);
* (b) their ratio, which says where "comparable to the radius of curvature" starts to matter;
* (c) the extent at which the origin first reaches a threshold pressure ``p_t`` (the
  model's onset of verticalization), ``R_B*(sphere) = 2 R arccos(exp(-p_t / 2 eta alpha
  R^2))`` against the flat ``R_B*(flat) = sqrt(4 p_t / eta alpha)``, as a function of
  ``R_B*(flat) / R``: how much earlier a bead of radius ``R`` triggers verticalization.

The statements of the Supplement are checked against these closed forms (and the closed forms
against a direct quadrature of ``dp/dr = -eta v``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .base import Context, Statement, save, write_csv

__all__ = ["fig_s14", "onset_extent_sphere"]


def onset_extent_sphere(flat_extent, radius: float = 1.0):
    """Extent ``R_B*`` at which a sphere's origin reaches the pressure that a flat surface
    reaches at ``flat_extent``: ``2 R arccos(exp(-R_flat^2 / 8 R^2))`` (from
    ``-2 R^2 log cos(R_B/2R) = R_flat^2 / 4``, both in units of ``eta alpha``)."""
    x = np.asarray(flat_extent, dtype=float) / radius
    return 2.0 * radius * np.arccos(np.exp(-x**2 / 8.0))


def _quadrature_origin_pressure(extent: float, radius: float, n: int = 4001) -> float:
    """``p(0) = eta alpha ∫_0^R_B v(r)/alpha dr`` with ``v = alpha A(r) / (2 pi R sin(r/R))``
    integrated by the trapezoid rule from the cap area (eta = alpha = 1)."""
    r = np.linspace(1e-9, extent, n)
    area = 2.0 * math.pi * radius**2 * (1.0 - np.cos(r / radius))
    v = area / (2.0 * math.pi * radius * np.sin(r / radius))
    return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(r)))


def fig_s14(ctx: Context | None, out: Path):
    """Pressure at the origin against the extent on a sphere and a plane, their ratio, and
    the onset extent on a sphere against the flat one (continuum model; no runs)."""
    import matplotlib.pyplot as plt

    from ..continuum.incompressible import origin_pressure, spherical_pressure, flat_pressure

    R = 1.0
    rb = np.linspace(1e-3, 0.97 * math.pi, 600)
    p_s = origin_pressure(rb, 1.0, 1.0, R)
    p_f = origin_pressure(rb, 1.0, 1.0)
    ratio = p_s / p_f
    x_flat = np.linspace(0.02, 6.0, 600)          # R_B*(flat) / R
    x_sph = onset_extent_sphere(x_flat, R)

    f, axes = plt.subplots(1, 3, figsize=(12.0, 3.6), constrained_layout=True)
    ax = axes[0]
    ax.plot(rb, p_s, "k-", lw=2, label="sphere of radius R")
    ax.plot(rb, p_f, "k--", lw=2, label="flat surface")
    ax.set_xlabel(r"extent $R_B/R$ (geodesic)")
    ax.set_ylabel(r"pressure at the origin $p(0)/(\eta\alpha R^2)$")
    ax.set_xlim(0, rb[-1])
    ax.set_ylim(0, 4.0)
    ax.legend(frameon=False, fontsize=8)
    ax.set_title("a  pressure at the origin", loc="left", fontsize=9)
    ax = axes[1]
    ax.plot(rb, ratio, "k-", lw=2)
    ax.axhline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel(r"extent $R_B/R$ (geodesic)")
    ax.set_ylabel(r"$p_\mathrm{sphere}(0) / p_\mathrm{flat}(0)$")
    ax.set_ylim(0.9, float(ratio[-1]) * 1.05)
    ax.set_xlim(0, rb[-1])
    ax.set_title("b  increase from curvature", loc="left", fontsize=9)
    ax = axes[2]
    ax.plot(x_flat, x_sph / x_flat, "k-", lw=2)
    ax.axhline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel(r"flat onset extent $R_B^*(\mathrm{flat})/R$")
    ax.set_ylabel(r"$R_B^*(\mathrm{sphere}) / R_B^*(\mathrm{flat})$")
    ax.set_xlim(0, x_flat[-1])
    ax.set_ylim(0, 1.05)
    ax.set_title(r"c  onset extent at equal threshold $p_t$", loc="left", fontsize=9)
    files = save(f, out, "s14")
    rows = [(float(a), float(b), float(c), float(d)) for a, b, c, d in zip(rb, p_s, p_f, ratio)]
    files.append(write_csv(out / "s14.csv", ["extent_over_R", "p0_sphere", "p0_flat",
                                             "ratio"], rows))
    files.append(write_csv(out / "s14_onset.csv", ["flat_onset_extent_over_R",
                                                   "sphere_onset_extent_over_R"],
                           [(float(a), float(b)) for a, b in zip(x_flat, x_sph)]))

    # the statements of the Supplement, checked on the closed forms
    st = []
    quad = max(abs(_quadrature_origin_pressure(e, R) / origin_pressure(e, 1.0, 1.0, R) - 1.0)
               for e in (0.5, 1.5, 2.5))
    inside = []
    for e in (0.5, 1.0, 2.0):
        r_in = np.linspace(0.0, 0.99 * e, 100)
        inside.append(float(np.min(spherical_pressure(r_in, e, 1.0, 1.0, R)
                                   / flat_pressure(r_in, e, 1.0, 1.0))))
    st.append(Statement(
        "For a given extent R_B, surface curvature increases the surface pressure throughout "
        "the biofilm", "Supplementary Note, 'The effect of surface curvature'",
        "p_sphere(r) > p_flat(r) for all r < R_B",
        f"smallest p_sphere/p_flat over 0 <= r <= 0.99 R_B, for R_B = 0.5, 1, 2 R: "
        + ", ".join(f"{v:.4f}" for v in inside) + "; closed form against quadrature of "
        f"dp/dr = -eta v: {quad:.1e} relative",
        "yes" if min(inside) > 1.0 and quad < 1e-5 else "no",
        "p_sphere/p_flat > 1 everywhere inside, closed form within 1e-5 of quadrature"))
    small = float(origin_pressure(0.1, 1.0, 1.0, R) / origin_pressure(0.1, 1.0, 1.0))
    st.append(Statement(
        "For r << R the pressure on the sphere reduces to that on a flat surface",
        "Supplementary Note", "ratio -> 1",
        f"p_sphere/p_flat at the origin = {small:.5f} at R_B = 0.1 R (series: 1 + R_B^2/24R^2 "
        f"= {1 + 0.01 / 24:.5f})", "yes" if abs(small - 1.0) < 1e-3 else "no",
        "ratio within 0.1 % of 1 at R_B = 0.1 R"))
    r10 = float(np.interp(0.10, ratio - 1.0, rb))
    r50 = float(np.interp(0.50, ratio - 1.0, rb))
    at1 = float(np.interp(1.0, rb, ratio))
    st.append(Statement(
        "The increase in pressure becomes substantial when the extent becomes comparable to "
        "the radius of curvature", "Supplementary Note and Supplementary Fig. 14",
        "substantial at R_B ~ R",
        f"+{100 * (at1 - 1):.1f} % at R_B = R; +10 % at R_B = {r10:.2f} R, +50 % at "
        f"{r50:.2f} R, x2 at {float(np.interp(1.0, ratio - 1.0, rb)):.2f} R",
        "no" if at1 < 1.1 else "yes",
        "at least +10 % at R_B = R",
        "the increase is only a few per cent at R_B = R; it becomes large at R_B ~ 2-3 R"))
    half = float(np.interp(0.9, (x_sph / x_flat)[::-1], x_flat[::-1]))
    at_1 = float(onset_extent_sphere(1.0, R))
    at_3 = float(onset_extent_sphere(3.0, R) / 3.0)
    st.append(Statement(
        "This increase in surface pressure can trigger verticalization at much smaller values "
        "of R_B on a sphere than on a flat surface", "Supplementary Note",
        "onset at much smaller R_B",
        f"at equal threshold p_t the sphere's onset extent is {at_1:.3f} x the flat one when "
        f"the flat onset extent equals R, {at_3:.3f} x when it is 3 R; 10 % smaller from a "
        f"flat onset extent of {half:.2f} R", "yes" if at_3 < 0.9 else "no",
        "onset extent at least 10 % smaller when the flat onset extent is 3 R",
        "only on spheres several times smaller than the flat onset radius"))
    return files, st
