"""Closed-form thresholds of one model cell (Supplementary "Models for cell instabilities").

Everything here is a formula, in physical units (µm, pN: pressure = force per length of
footprint perimeter in pN/µm, torque in pN µm, moduli in pN/µm² = Pa, adhesion energies in
pN/µm).  The derivations are written out in ``docs/theory.md``; in short, for the horizontal
cell at rest (centre height ``z0 = R - delta0``, ``theta = 0``) the cell-surface energy of
Supplementary Eq. (E_s) expands, with ``delta(s) = delta0 - s theta`` in full contact, as

    E_s = E_s(0) + (1/2) k_z (z - z0)^2 + (1/2) b3 theta^2 + ...

    k_z = 3 E_cyl l
    b3  = E_cyl l^3 / 4 + 6 E_cyl delta0^2 l + (8/3) E_sph R^(1/2) delta0^(3/2) l
          - 2 pi R S_sph l

which for the paper's single modulus and adhesion (E_cyl = E_sph = E0, S_cyl = S_sph = Sigma0,
so that (8/3) E0 R^(1/2) delta0^(3/2) = (2/3) R Sigma0) is

    b3 = E0 l^3 / 4 + 6 E0 delta0^2 l - (2/3)(3 pi - 1) R Sigma0 l.

The Supplement prints b3 and p_t with powers of R that are right only at R = 1 (its formulas
are in reduced units: lengths in R, pressure in E0 R, torque in E0 R^3).  The functions named
``*_printed`` evaluate the formulas exactly as printed, for comparison; all others are the
dimensionally consistent forms, which equal the printed ones at R = 1.

Two slips of the printed text are corrected here (see ``docs/theory.md``):

* ``b2 = 69 R / (25 + 3 pi)^2`` carries an extra ``R``: with ``p_t ~ E0 (b1 l - b2 R)`` both
  ``b1`` and ``b2`` are pure numbers;
* the long-cell saturation is printed ``3 E_1 R``; ``E_1`` is ``E0`` (``E_cyl``).
"""

from __future__ import annotations

import math

__all__ = [
    "rest_penetration",
    "vertical_stiffness",
    "rotational_stiffness",
    "rotational_stiffness_printed",
    "piston_work_hessian",
    "compression_threshold",
    "compression_threshold_printed",
    "compression_threshold_vertical",
    "B1",
    "B2",
    "compression_threshold_linear",
    "compression_threshold_long_cell",
    "peeling_angle",
    "peeling_threshold",
    "peeling_threshold_small_penetration",
    "peeling_threshold_long_cell_exact",
    "critical_length",
]

#: slope of the small-penetration linear approximation p_t ~ E0 (B1 l - B2 R) around l = R
#: (Supplementary "Instability of model cell to compression"), a pure number.
B1 = (144.0 + 9.0 * math.pi) / (25.0 + 3.0 * math.pi) ** 2
#: intercept of that approximation, a pure number (the Supplement's ``69 R / (25 + 3 pi)^2``
#: without the stray factor R).
B2 = 69.0 / (25.0 + 3.0 * math.pi) ** 2


def rest_penetration(R: float, E_cyl: float, S_cyl: float) -> float:
    """Rest penetration ``delta0 = (1/R) (R^2 Sigma0 / (4 E0))^(2/3)`` [µm].

    Supplementary "Cell-to-surface interactions": the minimum over ``z`` of the energy of a
    horizontal cell, ``l [E0 d^2 - Sigma0 R^(1/2) d^(1/2)]`` with ``d = R - z``; only the
    cylindrical terms act at ``theta = 0``.  Equivalent form ``R^(1/3) (Sigma0/(4 E0))^(2/3)``.

    R [µm], E_cyl [pN/µm²], S_cyl [pN/µm].
    """
    return (R * R * S_cyl / (4.0 * E_cyl)) ** (2.0 / 3.0) / R


def vertical_stiffness(l: float, R: float, E_cyl: float, S_cyl: float) -> float:
    """``d²E_s/dz²`` of the horizontal cell at rest: ``k_z = 3 E_cyl l`` [pN/µm].

    ``2 E l`` from the elastic ``delta²`` law plus ``E l`` from the adhesion
    ``(1/4) Sigma0 R^(1/2) delta0^(-3/2) l`` (the two are equal at ``delta0``).
    """
    delta0 = rest_penetration(R, E_cyl, S_cyl)
    return 2.0 * E_cyl * l + 0.25 * S_cyl * math.sqrt(R) * delta0 ** (-1.5) * l


def rotational_stiffness(l: float, R: float, E_cyl: float, E_sph: float, S_cyl: float,
                         S_sph: float) -> float:
    """``b3 = d²E_s/dtheta²`` at fixed centre, horizontal cell at rest [pN µm / rad²].

    Supplementary "Instability of model cell to peeling" (``theta0 = tau / b3``), in
    dimensionally consistent form and with separate cylindrical/spherical constants::

        b3 = E_cyl l³/4 + 6 E_cyl delta0² l + (8/3) E_sph R^(1/2) delta0^(3/2) l - 2 pi R S_sph l

    Equal constants give ``E0 l³/4 + 6 E0 delta0² l - (2/3)(3 pi - 1) R Sigma0 l``, which is
    the printed ``(3 E0 l³ - 8 (3 pi - 1) Sigma0 R^-1 l + 9 2^(1/3) R^-2 l Sigma0^(4/3)
    E0^(-1/3)) / 12`` at R = 1 only (see :func:`rotational_stiffness_printed`).
    Negative for short cells: the horizontal state is then unstable without load.
    """
    delta0 = rest_penetration(R, E_cyl, S_cyl)
    return (E_cyl * l**3 / 4.0 + 6.0 * E_cyl * delta0**2 * l
            + (8.0 / 3.0) * E_sph * math.sqrt(R) * delta0**1.5 * l
            - 2.0 * math.pi * R * S_sph * l)


def rotational_stiffness_printed(l: float, R: float, E0: float, Sigma0: float) -> float:
    """``b3`` exactly as printed in the Supplement (reduced units: right only at R = 1)."""
    return (3.0 * E0 * l**3 - 8.0 * (3.0 * math.pi - 1.0) * Sigma0 / R * l
            + 9.0 * 2.0 ** (1.0 / 3.0) * l * Sigma0 ** (4.0 / 3.0) * E0 ** (-1.0 / 3.0) / R**2
            ) / 12.0


def piston_work_hessian(l: float, R: float) -> tuple[float, float]:
    """Second derivatives per unit pressure of the piston work, ``(W_zz, W_thth) / p``.

    Rigid spherical pistons of radius R at the initial mid-line height, spread uniformly
    (per unit length of the footprint perimeter: ``ds`` on the sides, ``R dphi`` on the caps)
    and kept in contact (Supplementary "Instability of model cell to compression").  To
    second order in the height change ``h`` and the angle ``theta`` a side piston at ``s``
    moves in by ``(h + s theta)² / (4R)`` and a cap piston at ``phi`` by
    ``sin(phi) l theta²/4 + (h ± l theta/2)² / (4R)``, so::

        W_zz / p      = l/R + pi                       [1]
        W_thth / p    = l³/(12 R) + 2 R l + pi l²/4     [µm²]

    and ``W_z theta = 0``: height and angle decouple.
    """
    return l / R + math.pi, l**3 / (12.0 * R) + 2.0 * R * l + math.pi * l**2 / 4.0


def compression_threshold(l: float, R: float, E_cyl: float, E_sph: float, S_cyl: float,
                          S_sph: float) -> float:
    """Full closed form of the compression (reorientation) threshold ``p_t`` [pN/µm].

    ``p_t = b3 / (W_thth/p) = 12 R b3 / (l (l² + 3 pi R l + 24 R²))``, i.e. for the paper's
    single constants::

        p_t = R [3 E0 l² - 8 (3 pi - 1) R Sigma0 + 72 E0 delta0²] / (l² + 3 pi R l + 24 R²)
            = [3 E0 l² R - 8 (3 pi - 1) R² Sigma0 + 9 2^(1/3) R^(5/3) Sigma0^(4/3) E0^(-1/3)]
              / (l² + 3 pi l R + 24 R²)

    The Supplement prints ``Sigma0`` for ``R² Sigma0`` and ``R^-1`` for ``R^(5/3)``
    (right at R = 1).  Negative when ``b3 < 0`` (short cells): the horizontal cell is
    then unstable even without load.
    """
    b3 = rotational_stiffness(l, R, E_cyl, E_sph, S_cyl, S_sph)
    return b3 / piston_work_hessian(l, R)[1]


def compression_threshold_printed(l: float, R: float, E0: float, Sigma0: float) -> float:
    """``p_t`` exactly as printed in the Supplement (reduced units: right only at R = 1)."""
    num = (3.0 * E0 * l**2 * R - 8.0 * (3.0 * math.pi - 1.0) * Sigma0
           + 9.0 * 2.0 ** (1.0 / 3.0) / R * Sigma0 ** (4.0 / 3.0) * E0 ** (-1.0 / 3.0))
    return num / (l**2 + 3.0 * math.pi * l * R + 24.0 * R**2)


def compression_threshold_vertical(l: float, R: float, E_cyl: float, S_cyl: float) -> float:
    """Pressure at which the *height* mode goes unstable, ``3 E l R / (l + pi R)`` [pN/µm].

    Always above :func:`compression_threshold` for the paper's parameters: the cell first
    becomes unstable to reorientation, as the Supplement states.
    """
    return vertical_stiffness(l, R, E_cyl, S_cyl) / piston_work_hessian(l, R)[0]


def compression_threshold_linear(l: float, R: float, E0: float) -> float:
    """Small-penetration linear approximation ``p_t ~ E0 (B1 l - B2 R)`` around l = R [pN/µm].

    The tangent at ``l = R`` of ``3 E0 R l² / (l² + 3 pi R l + 24 R²)`` (the full form with
    ``Sigma0 -> 0``).  With the paper's adhesion (delta0 = 0.04 R) the neglected adhesion
    term is not small: it is ``-2.04 E0 R²`` in the numerator against ``3 E0 R²`` at l = R.
    """
    return E0 * (B1 * l - B2 * R)


def compression_threshold_long_cell(R: float, E_cyl: float) -> float:
    """Long-cell saturation ``p_t -> 3 E0 R`` [pN/µm] (printed ``3 E_1 R``)."""
    return 3.0 * E_cyl * R


def peeling_angle(l: float, delta0: float) -> float:
    """Angle at which one end of a cell with fixed centre leaves the surface [rad].

    Linearised ``theta_t = 2 delta0 / l`` (Supplementary ``delta0 ~ (l/2) theta_t``).
    """
    return 2.0 * delta0 / l


def peeling_threshold(l: float, R: float, E_cyl: float, E_sph: float, S_cyl: float,
                      S_sph: float) -> float:
    """Peeling threshold torque ``tau_t = 2 b3 delta0 / l`` [pN µm].

    Supplementary "Instability of model cell to peeling": the linear response
    ``theta0 = tau / b3`` extrapolated to the angle ``theta_t = 2 delta0 / l`` at which one
    end leaves the surface.  The cell's true response stiffens near detachment (the adhesion
    law ``delta^(1/2)`` weighs the end that is about to leave), so the torque at which the
    end actually leaves is larger; see :func:`peeling_threshold_long_cell_exact`.
    """
    delta0 = rest_penetration(R, E_cyl, S_cyl)
    return 2.0 * rotational_stiffness(l, R, E_cyl, E_sph, S_cyl, S_sph) * delta0 / l


def peeling_threshold_small_penetration(l: float, delta0: float, E0: float) -> float:
    """Small-penetration limit ``tau_t = delta0 E0 l² / 2`` [pN µm]."""
    return 0.5 * delta0 * E0 * l**2


def peeling_threshold_long_cell_exact(l: float, delta0: float, E0: float) -> float:
    """Torque at which one end leaves, long-cell limit of the exact energy [pN µm].

    Not in the paper: for ``l >> R`` at fixed centre the cylindrical terms dominate and the
    torque ``dE_s/dtheta`` at ``theta_t`` can be integrated exactly (``delta = delta0 (1 - t)``
    with ``t = 2s/l``): the elastic part gives ``E0 delta0 l² / 3`` and the adhesion part
    ``(Sigma0 R^(1/2)/2) (l/2)² delta0^(-1/2) ∫_{-1}^{1} t (1-t)^(-1/2) dt =
    (sqrt(2)/3) E0 delta0 l²``, so::

        tau_detach -> (1 + sqrt 2)/3 E0 delta0 l²  = 1.609 x (E0 delta0 l² / 2).

    The linear extrapolation of the Supplement keeps ``1/3 + 1/6`` of the same two parts.
    """
    return (1.0 + math.sqrt(2.0)) / 3.0 * E0 * delta0 * l**2


def critical_length(R: float, E_cyl: float, E_sph: float, S_cyl: float, S_sph: float) -> float:
    """Cylinder length below which ``b3 < 0`` (a lone horizontal cell is unstable) [µm].

    Root of ``b3(l) = 0``: ``l_c² = 4 [2 pi R S_sph - 6 E delta0² - (8/3) E_sph R^(1/2)
    delta0^(3/2)] / E_cyl``; 0.825 R for the paper's parameters.
    """
    delta0 = rest_penetration(R, E_cyl, S_cyl)
    c = (2.0 * math.pi * R * S_sph - 6.0 * E_cyl * delta0**2
         - (8.0 / 3.0) * E_sph * math.sqrt(R) * delta0**1.5)
    return math.sqrt(4.0 * c / E_cyl) if c > 0.0 else 0.0
