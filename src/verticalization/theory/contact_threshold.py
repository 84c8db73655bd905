"""Compression threshold of one cell under a recorded set of contact forces (Suppl. Fig. 6).

Supplementary "The effect of the cell-cell contact distribution on the predicted
reorientation pressure": "for each reorientation event, we first recorded the distribution
of cell-cell contact forces, i.e. the magnitudes, directions, and points of application of
forces in the xy plane applied to the reorienting cell by neighboring cells.  For each set
of cell-cell contact forces, we determined the threshold surface pressure via linear
stability analysis by uniformly rescaling the magnitudes of the forces until the onset of
an instability."

Model.  The cell of :mod:`.piston` (horizontal along x, centre height ``z0``, the engine's
surface energy ``E_s``), but instead of a uniform ring of pistons, one rigid spherical
piston of radius R per recorded contact k:

* it pushes with the force ``s f_k`` (``s`` the common scale factor) along the in-plane
  direction ``u_k = (cos a_k, sin a_k, 0)`` (``a_k`` measured from the cell's axis; the
  force acts *on* the cell, so ``u_k`` points into it);
* it touches the cell at rest at the centre-line point ``C_k = (s_k, 0, z0)``, ``s_k`` the
  point of application along the axis (clamped to ``[-l/2, l/2]``): its centre is
  ``C_k + 2R m_k`` with ``m_k`` the outward contact normal, ``-u_k`` on a cap (``|s_k| = l/2``
  and ``u_k`` pointing towards the centre) and the in-plane normal of the side
  ``(0, -sign(u_y), 0)`` elsewhere (a side contact's normal is perpendicular to the axis);
* it moves along ``u_k`` so as to stay in contact (:meth:`.piston.Pistons.displacements`).

The work is ``W = s sum_k f_k Delta_k(z, theta)``; the threshold ``s*`` is the root of the
smallest eigenvalue of ``H_s - s H_w`` (``H_w`` the Hessian of ``sum_k f_k Delta_k``), as in
:func:`.piston.compression_threshold`.  The predicted reorientation pressure is the total
in-plane force at the threshold over the footprint perimeter,
``p* = s* sum_k f_k / (2 l + 2 pi R)`` [pN/µm].  For a uniform ring of pistons (forces
``p w_i`` on the perimeter elements ``w_i``) this is exactly the uniform-pressure ``p_t``
(tested against the closed form :func:`.closed_forms.compression_threshold`).

Only the stability of ``(z, theta)`` is analysed, as in the Supplement: a net in-plane force
or z-torque of the recorded set would translate or turn the cell in the plane and is not
part of this model (``net_force`` and ``net_torque`` are reported).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..errors import ConfigError
from .model_cell import ModelCell
from .piston import Pistons

__all__ = ["ContactThreshold", "contact_pistons", "contact_threshold", "uniform_contacts"]


@dataclass(frozen=True)
class ContactThreshold:
    """Result of :func:`contact_threshold`.

    ``scale`` s* (NaN: no instability for any positive scale), ``pressure`` p* [pN/µm],
    ``total_force`` sum f_k [pN] as recorded, ``perimeter`` [µm], ``net_force`` (2,) [pN]
    and ``net_torque`` [pN µm] of the recorded set (in-plane, about the centre), ``mode``
    the unstable eigenvector in ``(z, theta)``.
    """

    scale: float
    pressure: float
    total_force: float
    perimeter: float
    net_force: np.ndarray
    net_torque: float
    mode: np.ndarray


def contact_pistons(cell: ModelCell, forces, angles, positions) -> Pistons:
    """One piston per contact (see the module docstring).

    ``forces`` (n,) in-plane magnitudes [pN], ``angles`` (n,) direction of each force on
    the cell from the cell's axis [rad], ``positions`` (n,) points of application along the
    axis from the centre [µm].
    """
    f = np.asarray(forces, dtype=np.float64).reshape(-1)
    a = np.asarray(angles, dtype=np.float64).reshape(-1)
    s = np.asarray(positions, dtype=np.float64).reshape(-1)
    if not (f.size == a.size == s.size) or f.size == 0:
        raise ConfigError(f"forces, angles and positions must have the same length >= 1, got "
                          f"{f.size}, {a.size}, {s.size}")
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(a)) and np.all(np.isfinite(s))):
        raise ConfigError("contact forces, angles and positions must be finite")
    if np.any(f < 0):
        raise ConfigError("contact force magnitudes must be >= 0 [pN]")
    L, R, z0 = 0.5 * cell.l, cell.R, cell.z0
    s = np.clip(s, -L, L)
    u = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    on_cap = (np.abs(s) >= L * (1.0 - 1e-9)) & (u[:, 0] * np.sign(s) < 0.0)
    side_normal = np.column_stack([np.zeros_like(a), -np.where(u[:, 1] >= 0.0, 1.0, -1.0),
                                   np.zeros_like(a)])
    m = np.where(on_cap[:, None], -u, side_normal)
    C = np.column_stack([s, np.zeros_like(s), np.full_like(s, z0)])
    return Pistons(C + 2.0 * R * m, u, f, z0, cell.l, R)


def contact_threshold(cell: ModelCell, forces, angles, positions, step: float = 1.0e-2,
                      piston_step: float = 0.2, max_doublings: int = 60) -> ContactThreshold:
    """Uniform rescaling of recorded contact forces to the onset of instability.

    See the module docstring; ``step`` and ``piston_step`` as in
    :func:`.piston.compression_threshold`.
    """
    pistons = contact_pistons(cell, forces, angles, positions)
    H_s = cell.hessian(cell.z0, 0.0, step)
    H_w = pistons.work_hessian(piston_step, cell.delta0)
    lam = lambda x: float(np.linalg.eigvalsh(H_s - x * H_w)[0])  # noqa: E731
    total = float(pistons.w.sum())
    perim = 2.0 * cell.l + 2.0 * math.pi * cell.R
    a = np.asarray(angles, dtype=np.float64).reshape(-1)
    f = pistons.w
    fx, fy = f * np.cos(a), f * np.sin(a)
    s_pos = np.clip(np.asarray(positions, dtype=np.float64).reshape(-1), -0.5 * cell.l,
                    0.5 * cell.l)
    net = np.array([fx.sum(), fy.sum()])
    torque = float(np.sum(s_pos * fy))
    nan_result = ContactThreshold(math.nan, math.nan, total, perim, net, torque,
                                  np.full(2, np.nan))
    if total <= 0.0:
        return nan_result
    if not np.all(np.isfinite(H_w)) or np.linalg.norm(H_w) == 0.0:
        return nan_result
    # the smaller of the two diagonal ratios (a force set may load only one mode)
    ratios = [abs(H_s[i, i]) / abs(H_w[i, i]) for i in range(2) if abs(H_w[i, i]) > 0.0]
    scale = min(ratios) if ratios else np.linalg.norm(H_s) / np.linalg.norm(H_w)
    if lam(0.0) > 0.0:
        lo, hi = 0.0, scale
        k = 0
        while lam(hi) > 0.0:
            lo, hi = hi, 2.0 * hi
            k += 1
            if k > max_doublings:
                return nan_result  # these forces never destabilise the cell
    else:  # unstable without load (short cells): the threshold is a tension, s* < 0
        lo, hi = -scale, 0.0
        k = 0
        while lam(lo) <= 0.0:
            lo, hi = 2.0 * lo, lo
            k += 1
            if k > max_doublings:
                return nan_result
    s_star = brentq(lam, lo, hi, xtol=1e-14 * scale, rtol=1e-13)
    _, vecs = np.linalg.eigh(H_s - s_star * H_w)
    return ContactThreshold(float(s_star), float(s_star * total / perim), total, perim, net,
                            torque, vecs[:, 0])


def uniform_contacts(cell: ModelCell, pressure: float = 1.0, n_side: int = 24,
                     n_cap: int = 24) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(forces, angles, positions)`` of a uniform pressure [pN/µm] on the footprint
    perimeter (Gauss-Legendre elements as in :meth:`.piston.Pistons.around`)."""
    ring = Pistons.around(cell, n_side, n_cap)
    u = ring.u
    angles = np.arctan2(u[:, 1], u[:, 0])
    # the contact point on the centre line: the piston centre moved 2R along u
    C = ring.P0 + 2.0 * cell.R * u
    positions = np.clip(C[:, 0], -0.5 * cell.l, 0.5 * cell.l)
    return pressure * ring.w, angles, positions
