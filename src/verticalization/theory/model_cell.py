"""The model cell of the theory: one spherocylinder on the surface, energy from the engine.

One energy, one truth: the cell-surface energy is the engine's kernel
:func:`verticalization.abm.surface.surface_energy_grad` (Supplementary "Cell-to-surface
interactions"), evaluated here as a function of the centre height ``z`` [µm] and the
elevation angle ``theta`` [rad] with ``n_z = sin theta``.  Nothing of the energy is
re-implemented: the theory only differentiates it.

Derivatives: the kernel returns ``dE/dz`` and ``dE/dn_z`` exactly; ``dE/dtheta = cos(theta)
dE/dn_z``.  Second derivatives are central differences of this exact gradient, extrapolated
(Richardson, error O(h⁴)); the steps are fractions of the natural scales, ``delta0`` for
``z`` and the detachment angle ``2 delta0 / l`` for ``theta``, so that the stencil stays in
full contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..errors import ConfigError
from . import closed_forms as cf

__all__ = ["ModelCell"]


def _kernel():
    try:
        from ..abm.surface import surface_energy_grad
    except ImportError as exc:  # pragma: no cover - only while the engine is incomplete
        raise ConfigError(
            "the theory's numerics need verticalization.abm.surface.surface_energy_grad "
            f"(the engine's surface energy), which could not be imported: {exc}"
        ) from exc
    return surface_energy_grad


@dataclass(frozen=True)
class ModelCell:
    """One model cell and its surface constants (µm, pN; Pa = pN/µm²).

    ``l`` cylinder length, ``R`` radius [µm]; ``E_cyl``, ``E_sph`` moduli [pN/µm²];
    ``S_cyl``, ``S_sph`` adhesion energies [pN/µm]; ``eps`` adhesion regularisation depth [µm]
    (0: the paper's exact ``delta^(1/2)`` law).
    """

    l: float
    R: float
    E_cyl: float
    E_sph: float
    S_cyl: float
    S_sph: float
    eps: float = 0.0

    def __post_init__(self) -> None:
        for name in ("l", "R", "E_cyl", "E_sph", "S_cyl"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"{name}={v!r} must be a positive number")
        if not (self.S_sph >= 0 and self.eps >= 0):
            raise ConfigError(f"S_sph={self.S_sph!r} and eps={self.eps!r} must be >= 0")

    @classmethod
    def from_params(cls, params, l: float | None = None, eps: float | None = 0.0) -> "ModelCell":
        """From :class:`~verticalization.params.ModelParams`.

        ``l`` [µm] defaults to ``params.l0``; ``eps`` [µm] defaults to 0 (the paper's law);
        pass ``None`` to use the engine's ``params.adhesion_cutoff * R``.
        """
        eps_um = params.adhesion_cutoff * params.radius if eps is None else float(eps)
        return cls(l=float(params.l0 if l is None else l), R=params.radius, E_cyl=params.E_cyl,
                   E_sph=params.E_sph, S_cyl=params.sigma_cyl, S_sph=params.sigma_sph,
                   eps=eps_um)

    def with_length(self, l: float) -> "ModelCell":
        return ModelCell(l, self.R, self.E_cyl, self.E_sph, self.S_cyl, self.S_sph, self.eps)

    # --- closed-form anchors --------------------------------------------------------------
    @property
    def delta0(self) -> float:
        """Rest penetration from the formula [µm]."""
        return cf.rest_penetration(self.R, self.E_cyl, self.S_cyl)

    @property
    def z0(self) -> float:
        """Rest height of the centre, ``R - delta0`` [µm]."""
        return self.R - self.delta0

    @property
    def theta_detach(self) -> float:
        """Angle at fixed ``z0`` where the lifted end leaves the surface, ``asin(2 delta0/l)``."""
        return math.asin(min(1.0, 2.0 * self.delta0 / self.l))

    # --- energy and exact gradient ----------------------------------------------------------
    def _args(self):
        return (self.l, self.R, self.E_cyl, self.E_sph, self.S_cyl, self.S_sph, self.eps)

    def energy(self, z: float, theta: float) -> float:
        """``E_s(z, theta)`` [pN µm]."""
        return float(_kernel()(float(z), math.sin(theta), *self._args())[0])

    def gradient(self, z: float, theta: float) -> np.ndarray:
        """``(dE_s/dz [pN], dE_s/dtheta [pN µm])`` from the kernel's exact gradient."""
        _, dz, dnz = _kernel()(float(z), math.sin(theta), *self._args())
        return np.array([dz, dnz * math.cos(theta)])

    def torque(self, z: float, theta: float) -> float:
        """``dE_s/dtheta`` at fixed centre [pN µm]: the torque that holds the cell at ``theta``."""
        return float(self.gradient(z, theta)[1])

    def hessian(self, z: float, theta: float, step: float = 1.0e-2) -> np.ndarray:
        """Hessian of ``E_s`` in ``(z, theta)`` [pN/µm, pN, pN µm].

        Central differences of the exact gradient with steps ``step * delta0`` (z) and
        ``step * 2 delta0 / l`` (theta), Richardson-extrapolated from ``h`` and ``h/2``;
        the mixed entry is the mean of the two one-sided estimates.
        """
        hz = step * self.delta0
        ht = step * 2.0 * self.delta0 / self.l

        def fd(scale: float) -> np.ndarray:
            gz_p = self.gradient(z + hz * scale, theta)
            gz_m = self.gradient(z - hz * scale, theta)
            gt_p = self.gradient(z, theta + ht * scale)
            gt_m = self.gradient(z, theta - ht * scale)
            dz = (gz_p - gz_m) / (2.0 * hz * scale)
            dt = (gt_p - gt_m) / (2.0 * ht * scale)
            off = 0.5 * (dz[1] + dt[0])
            return np.array([[dz[0], off], [off, dt[1]]])

        return (4.0 * fd(0.5) - fd(1.0)) / 3.0

    def rest_height(self) -> float:
        """Numerical minimum over ``z`` of the horizontal cell's energy [µm].

        The root of the kernel's ``dE/dz`` between ``R - 4 delta0`` and ``R - delta0/20``
        (the energy rises on both sides: elastic below, adhesion lost above).
        """
        f = lambda z: self.gradient(z, 0.0)[0]  # noqa: E731
        return float(brentq(f, self.R - 4.0 * self.delta0, self.R - 0.05 * self.delta0,
                            xtol=1e-15 * self.R, rtol=1e-15))
