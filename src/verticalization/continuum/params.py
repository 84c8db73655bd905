"""Parameters of the two-fluid continuum model and of its solver.

:class:`ContinuumParams` holds the six constants of the model (main text eq. 1;
Supplementary Note "Compressible, two-fluid model for verticalizing biofilms"):

=========  ===============================================  =====================
name       meaning                                          unit
=========  ===============================================  =====================
alpha      in-plane growth rate of horizontal cells         1/T
beta       verticalization rate where rho_tot > rho_t       1/T
xi         footprint of a vertical / a horizontal cell       -
gamma      lambda / eta, biofilm modulus over surface drag  L^2/T
rho0       close-packing (uncompressed) density             any density unit
rho_t      threshold density for verticalization            same unit as rho0
=========  ===============================================  =====================

Any consistent units work: the model is invariant under rescaling time by
``1/alpha``, length by ``sqrt(gamma/alpha)`` and density by ``rho0``.  The
surface pressure is ``p = lambda (rho_tot - rho0)`` for ``rho_tot > rho0``, so
``gamma = lambda/eta`` is all that enters the dynamics.

:class:`SolverConfig` holds the numerical choices (geometry, grid, time step,
initial patch).  Both are frozen and validated on creation: a bad value raises
:class:`~verticalization.errors.ConfigError` naming the parameter, the value
and the allowed range.

Presets (:func:`continuum_preset`):

* ``fig11b-isobaric`` and ``fig11b-nonisobaric``: the dimensionless examples of
  Supplementary Fig. 11b and Video 4 (rho0 = 1, rho_t = 1.5, xi = 0.5,
  beta = 2.5 alpha resp. 1.25 alpha; alpha = gamma = 1).
* ``paper``: the values of the Supplementary "Choice of parameters for the
  continuum model", in µm and hours: alpha = 1.4 /h, beta = 2.5 /h,
  lambda = Y R = 360 pN/µm, eta = 1e5 Pa s, so gamma = lambda/eta =
  3.6e-3 µm²/s = 12.96 µm²/h.  The Supplement does not print rho0, rho_t or xi
  (they are read off Supplementary Fig. 13, which is not in the text).  This
  preset therefore measures density in units of rho0 (rho0 = 1), takes
  rho_t = 1.5 rho0 as in Fig. 11b, and estimates xi from the cell geometry of
  the agent-based preset: a vertical footprint pi R² over a horizontal one
  pi R² + 2 R l̄ with R = 0.8 µm and the population-mean cylinder length
  l̄ = 1.915 µm of exponentially growing cells born at l0 = 1 µm (mean volume
  V_birth / ln 2), which gives xi = 0.396.  With these values the preset is in
  the isobaric phase (alpha = 1.4 < beta (1 - xi) = 1.51); with xi = 0.5 it
  would not be.  Override any of them.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field, fields
from typing import Any

from ..errors import ConfigError, did_you_mean

__all__ = [
    "ContinuumParams",
    "SolverConfig",
    "CONTINUUM_PRESETS",
    "continuum_preset",
    "GEOMETRIES",
    "EDGE_TREATMENTS",
]

GEOMETRIES = ("planar", "radial")
EDGE_TREATMENTS = ("vof", "enthalpy")


def _doc(text: str, default: Any = dataclasses.MISSING) -> Any:
    return field(default=default, metadata={"doc": text})


def _unit(cls: type, name: str) -> str:
    doc = cls.__dataclass_fields__[name].metadata.get("doc", "")
    return doc[doc.rfind("["):] if "[" in doc else ""


def _check(cls: type, name: str, value: Any, lo: float | None = None, hi: float | None = None,
           lo_open: bool = False, hi_open: bool = False, integer: bool = False) -> None:
    """Raise a one-line ConfigError unless ``lo (<|<=) value (<|<=) hi``."""
    unit = _unit(cls, name)
    lo_s = "" if lo is None else f"{lo:g} {'<' if lo_open else '<='} "
    hi_s = "" if hi is None else f" {'<' if hi_open else '<='} {hi:g}"
    allowed = f"allowed {lo_s}{name}{hi_s} {unit}".rstrip()
    kinds = (int,) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, kinds):
        what = "an integer" if integer else "a number"
        raise ConfigError(f"{name}={value!r} is not {what}: {allowed}")
    if not math.isfinite(value):
        raise ConfigError(f"{name}={value!r} is not finite: {allowed}")
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise ConfigError(f"{name}={value!r} is out of range: {allowed}")
    if hi is not None and (value > hi or (hi_open and value == hi)):
        raise ConfigError(f"{name}={value!r} is out of range: {allowed}")


def _from_dict(cls: type, data: dict[str, Any]) -> Any:
    valid = [f.name for f in fields(cls)]
    for key in data:
        if key not in valid:
            raise ConfigError(f"unknown parameter {key!r}{did_you_mean(key, valid)}: allowed "
                              f"{', '.join(valid)}")
    return cls(**data)


@dataclass(frozen=True)
class ContinuumParams:
    """The six constants of the two-fluid model (main text eq. 1).

    Example
    -------
    >>> p = ContinuumParams(alpha=1.0, beta=2.5, xi=0.5, gamma=1.0, rho0=1.0, rho_t=1.5)
    >>> p.regime
    'isobaric'
    >>> round(p.c0, 6)
    1.414214
    """

    alpha: float = _doc("growth rate of horizontal cells alpha [1/T]", 1.0)
    beta: float = _doc("verticalization rate beta [1/T]", 2.5)
    xi: float = _doc("ratio of vertical to horizontal cell footprints xi [-]", 0.5)
    gamma: float = _doc("modulus over surface drag gamma = lambda/eta [L^2/T]", 1.0)
    rho0: float = _doc("close-packing density rho_0 [1/L^2]", 1.0)
    rho_t: float = _doc("threshold density for verticalization rho_t [1/L^2]", 1.5)

    def __post_init__(self) -> None:
        cls = type(self)
        _check(cls, "alpha", self.alpha, lo=0.0, lo_open=True)
        _check(cls, "beta", self.beta, lo=0.0)
        _check(cls, "xi", self.xi, lo=0.0, hi=1.0, lo_open=True, hi_open=True)
        _check(cls, "gamma", self.gamma, lo=0.0, lo_open=True)
        _check(cls, "rho0", self.rho0, lo=0.0, lo_open=True)
        _check(cls, "rho_t", self.rho_t, lo=0.0, lo_open=True)
        if not self.rho_t > self.rho0:
            raise ConfigError(
                f"rho_t={self.rho_t!r} must exceed rho0={self.rho0!r}: allowed rho_t > rho0 "
                "(verticalization starts above close packing)"
            )

    # --- derived quantities -------------------------------------------------------
    @property
    def c0(self) -> float:
        """Speed scale of main text eq. 2, ``c0* = sqrt(2 alpha gamma)`` [L/T]."""
        return math.sqrt(2.0 * self.alpha * self.gamma)

    @property
    def length_scale(self) -> float:
        """Natural length ``sqrt(gamma/alpha)`` [L]."""
        return math.sqrt(self.gamma / self.alpha)

    @property
    def p_t(self) -> float:
        """Threshold pressure over the modulus, ``p_t/lambda = rho_t - rho0`` [1/L^2]."""
        return self.rho_t - self.rho0

    @property
    def regime(self) -> str:
        """Phase of Supplementary Fig. 11a: ``isobaric`` if alpha < beta (1 - xi),
        ``non-isobaric`` if beta (1 - xi) <= alpha < beta, else ``no-steady-front``."""
        from .theory import phase

        return phase(self.alpha, self.beta, self.xi)

    # --- construction -------------------------------------------------------------
    def replace(self, **changes: Any) -> "ContinuumParams":
        """A validated copy with ``changes`` applied (unknown names rejected)."""
        return _from_dict(type(self), {**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "ContinuumParams":
        """Build from a mapping; unknown keys raise, naming the nearest valid one."""
        return _from_dict(cls, data)

    @classmethod
    def field_docs(cls) -> dict[str, str]:
        return {f.name: f.metadata.get("doc", "") for f in fields(cls)}


@dataclass(frozen=True)
class SolverConfig:
    """Numerical choices of :class:`~verticalization.continuum.solver.ContinuumSolver`.

    ``dx`` and ``patch_width`` are lengths in the units of ``gamma``; ``dt`` and
    ``t_end`` times in the units of ``1/alpha``.  Left as ``None`` they scale
    with the model (:meth:`resolved`): ``dx = 0.025 L``, ``patch_width = L``
    with ``L = sqrt(gamma/alpha)``, ``t_end = 20/alpha``, and
    ``dt = 0.5 dx / (2 sqrt(alpha gamma))`` (the edge crosses at most a quarter
    of a cell per step at the largest steady speed), capped at
    ``0.1/max(alpha, beta)``.
    """

    geometry: str = _doc("'planar' (symmetric about x = 0) or 'radial' (axisymmetric)",
                         "planar")
    dx: float | None = _doc("grid spacing [L]; None: 0.025 sqrt(gamma/alpha)", None)
    dt: float | None = _doc("time step [T]; None: chosen from dx", None)
    t_end: float | None = _doc("final time [T]; None: 20/alpha", None)
    vertical_transport: bool = _doc("vertical cells move with the local velocity", False)
    edge: str = _doc("edge treatment: 'vof' (sub-cell front, default) or 'enthalpy'", "vof")
    patch_width: float | None = _doc(
        "half-width (planar) or radius (radial) of the founder patch [L]; None: "
        "sqrt(gamma/alpha)", None)
    patch_density: float | None = _doc(
        "density of horizontal cells in the founder patch [1/L^2]; None: rho0", None)
    n_snapshots: int = _doc("number of stored profiles, evenly spaced in time [-]", 41)

    def __post_init__(self) -> None:
        cls = type(self)
        if self.geometry not in GEOMETRIES:
            raise ConfigError(
                f"geometry={self.geometry!r} is not known: allowed {', '.join(GEOMETRIES)}")
        if self.edge not in EDGE_TREATMENTS:
            raise ConfigError(
                f"edge={self.edge!r} is not known: allowed {', '.join(EDGE_TREATMENTS)}")
        for name in ("dx", "dt", "t_end", "patch_width", "patch_density"):
            if getattr(self, name) is not None:
                _check(cls, name, getattr(self, name), lo=0.0, lo_open=True)
        _check(cls, "n_snapshots", self.n_snapshots, lo=2, integer=True)
        if not isinstance(self.vertical_transport, bool):
            raise ConfigError(
                f"vertical_transport={self.vertical_transport!r} must be true or false")
        if self.patch_width is not None and self.dx is not None and self.patch_width < self.dx:
            raise ConfigError(
                f"patch_width={self.patch_width!r} is smaller than dx={self.dx!r}: allowed "
                "patch_width >= dx (the founder patch must cover at least one cell)")

    def resolved(self, params: "ContinuumParams") -> "SolverConfig":
        """A copy with every ``None`` length and time replaced by its scaled default."""
        L = params.length_scale
        dx = 0.025 * L if self.dx is None else self.dx
        width = L if self.patch_width is None else self.patch_width
        t_end = 20.0 / params.alpha if self.t_end is None else self.t_end
        dt = self.dt
        if dt is None:
            c_max = 2.0 * math.sqrt(params.alpha * params.gamma)
            dt = min(0.5 * dx / c_max, 0.1 / max(params.alpha, params.beta))
        return self.replace(dx=dx, patch_width=width, t_end=t_end, dt=dt)

    def replace(self, **changes: Any) -> "SolverConfig":
        """A validated copy with ``changes`` applied (unknown names rejected)."""
        return _from_dict(type(self), {**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "SolverConfig":
        return _from_dict(cls, data)


# Population-mean cylinder length of exponentially growing cells born at l0 = 1 µm
# with R = 0.8 µm: mean volume V_birth/ln 2, V = 4/3 pi R^3 + pi R^2 l.
def _geometric_xi(radius: float = 0.8, l0: float = 1.0) -> float:
    cap = 4.0 / 3.0 * math.pi * radius**3
    v_birth = cap + math.pi * radius**2 * l0
    l_mean = (v_birth / math.log(2.0) - cap) / (math.pi * radius**2)
    vertical = math.pi * radius**2
    return vertical / (vertical + 2.0 * radius * l_mean)


CONTINUUM_PRESETS: dict[str, dict[str, float]] = {
    "fig11b-isobaric": dict(alpha=1.0, beta=2.5, xi=0.5, gamma=1.0, rho0=1.0, rho_t=1.5),
    "fig11b-nonisobaric": dict(alpha=1.0, beta=1.25, xi=0.5, gamma=1.0, rho0=1.0, rho_t=1.5),
    # µm and hours; gamma = lambda/eta = 360 pN/µm / 1e5 Pa s = 3.6e-3 µm²/s.
    "paper": dict(alpha=1.4, beta=2.5, xi=round(_geometric_xi(), 3), gamma=12.96,
                  rho0=1.0, rho_t=1.5),
}


def continuum_preset(name: str, **overrides: Any) -> ContinuumParams:
    """The named preset (see the module docstring) with ``overrides`` applied."""
    if name not in CONTINUUM_PRESETS:
        raise ConfigError(f"preset={name!r} is not known{did_you_mean(name, CONTINUUM_PRESETS)}: "
                          f"allowed {', '.join(CONTINUUM_PRESETS)}")
    return ContinuumParams.from_dict({**CONTINUUM_PRESETS[name], **overrides})
