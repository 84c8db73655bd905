"""Parameters of the agent-based model, in physical units (µm, s, pN).

Units: lengths in µm, times in s, forces in pN, so that energies are pN µm,
moduli and pressures pN/µm² (= Pa), adhesion energies pN/µm and viscosities
pN s/µm² (= Pa s).  Every preset is in these units.

Presets (:data:`PRESETS`, :func:`preset`):

* ``paper`` -- the parameters of the paper's simulations (Methods, Supplementary
  "Choice of parameters"), quasi-3D: cells that lose surface contact are removed; stepped
  with RKC (``integrator = "rkc"``) at ``atol = 1e-5`` µm (:data:`PRESET_ATOL`);
* ``paper-3d`` -- the same in full 3D (no removal, ambient viscosity 20 Pa s), stepped
  with RKC (``integrator = "rkc"``: the full-3D surface modes are stiff) at the same
  tolerance;
* ``code-compat`` -- the ratios of the paper's published C++ program (surface moduli
  1 and 100 E0, adhesion 0.1 E0 R on both terms, drags eta1 = 0.1 and
  eta0 = 0.001 E0/<alpha>, growth noise 0.2, founder 2R, division at 4.5 R; its
  step controls in its units), expressed in physical units for a cell radius R
  (``radius``, default 0.8 µm), a doubling time (``doubling_time``, default 35 min)
  and a stiffness E0 (``stiffness``; default the paper's, 296 Pa); stepped with RKC
  (the cap term is stiff) at the program's tolerance, 1e-6 R; see :func:`code_compat`.

The vertical threshold of a cell, ``|n_z| > 0.5`` (main text Fig. 1), is
:data:`VERTICAL_NZ`, used everywhere a cell is classified.

:class:`ModelParams` holds the *primary* values a user sets.  Everything the
paper derives is computed, never typed in (Supplementary "Choice of
parameters"):

* cell stiffness ``E0 = Y / (2 - 2 nu^2)``;
* adhesion energy ``Sigma0`` from the rest penetration ``delta0`` by inverting
  ``delta0 = (1/R) (R^2 Sigma0 / (4 E0))^(2/3)``, i.e.
  ``Sigma0 = 4 E0 (R delta0)^(3/2) / R^2``;
* the mean growth rate from the doubling time,
  ``t_double = (1/alpha) log((10 R + 6 l0) / (4 R + 3 l0))``;
* the division length ``2 l0 + 2 R``;
* the noise amplitudes ``1e-8 E0 R^2`` (force) and ``1e-8 E0 R^3``
  (generalized force on the director), Methods "Simulation of agent-based
  model".

Parameters are validated on creation: a bad value raises
:class:`~verticalization.errors.ConfigError` naming the parameter, the value,
what is allowed and the unit.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field, fields
from typing import Any

from .errors import ConfigError, did_you_mean

__all__ = [
    "ModelParams",
    "PRESETS",
    "PRESET_ATOL",
    "VERTICAL_NZ",
    "preset",
    "code_compat",
    "describe_preset",
    "doubling_time_of",
    "stiffness_from_young",
    "adhesion_from_penetration",
    "penetration_from_adhesion",
    "growth_rate_from_doubling_time",
]

CONTACT_LAWS = ("smooth", "exact")
SURFACE_LAWS = ("paper",)
INTEGRATORS = ("rkf45", "rkc", "rkc-mr", "rkc-ms")
SUBSTRATES = ("plane", "sphere", "cylinder")
SUBSTRATE_SIDES = ("outside", "inside")

#: A cell is vertical when ``|n_z| > VERTICAL_NZ`` (main text Fig. 1: 0.5, i.e. tilted
#: more than 30 degrees from the surface), horizontal otherwise.
VERTICAL_NZ = 0.5


def stiffness_from_young(youngs_modulus: float, poisson_ratio: float) -> float:
    """Hertz contact stiffness ``E0 = Y / (2 - 2 nu^2)`` [Pa]."""
    return youngs_modulus / (2.0 - 2.0 * poisson_ratio**2)


def adhesion_from_penetration(delta0: float, radius: float, stiffness: float) -> float:
    """``Sigma0`` [pN/µm] giving the rest penetration ``delta0`` [µm].

    Inverts ``delta0 = (1/R) (R^2 Sigma0 / (4 E0))^(2/3)`` (Supplementary
    "Cell-to-surface interactions").
    """
    return 4.0 * stiffness * (radius * delta0) ** 1.5 / radius**2


def penetration_from_adhesion(sigma0: float, radius: float, stiffness: float) -> float:
    """Rest penetration ``delta0 = (1/R) (R^2 Sigma0 / (4 E0))^(2/3)`` [µm]."""
    return (radius**2 * sigma0 / (4.0 * stiffness)) ** (2.0 / 3.0) / radius


def growth_rate_from_doubling_time(doubling_time: float, radius: float, l0: float) -> float:
    """Mean growth rate ``alpha = log((10R + 6 l0)/(4R + 3 l0)) / t_double`` [1/s]."""
    return math.log((10.0 * radius + 6.0 * l0) / (4.0 * radius + 3.0 * l0)) / doubling_time


def doubling_time_of(params: "ModelParams | dict[str, Any]") -> float:
    """The mean doubling time [s] of a parameter set (a ModelParams or its dict): the
    inverse of :func:`growth_rate_from_doubling_time` at the mean growth rate, so that a
    set ``growth_rate`` (which overrides ``doubling_time``) is what it reports."""
    d = params.to_dict() if isinstance(params, ModelParams) else dict(params)
    rate = d.get("growth_rate")
    if rate is None:
        return float(d.get("doubling_time", math.nan))
    R, l0 = float(d["radius"]), float(d["l0"])
    return math.log((10.0 * R + 6.0 * l0) / (4.0 * R + 3.0 * l0)) / float(rate)


def _doc(text: str, default: Any = dataclasses.MISSING) -> Any:
    return field(default=default, metadata={"doc": text})


@dataclass(frozen=True)
class ModelParams:
    """Primary parameters of the agent-based model.

    Optional fields left as ``None`` take the paper's derived value (see the
    module docstring).  Instances are immutable; use :meth:`replace` to
    change values and :meth:`from_dict` to build one from a mapping.
    """

    # --- cell geometry and growth -------------------------------------------------
    radius: float = _doc("spherocylinder radius R [µm]", 0.8)
    l0: float = _doc("birth cylinder length l0 [µm]", 1.0)
    founder_length: float | None = _doc("founder cylinder length [µm]; None: l0", None)
    doubling_time: float = _doc("mean doubling time [s]", 35.0 * 60.0)
    growth_rate: float | None = _doc(
        "mean volume growth rate <alpha> [1/s]; None: from doubling_time", None
    )
    growth_noise: float = _doc("standard deviation of alpha relative to <alpha> [-]", 0.2)
    # --- elasticity and adhesion --------------------------------------------------
    youngs_modulus: float = _doc("Young's modulus Y [Pa]", 450.0)
    poisson_ratio: float = _doc("Poisson ratio nu [-]", 0.49)
    stiffness: float | None = _doc("cell stiffness E0 [Pa]; None: Y/(2-2nu^2)", None)
    surface_stiffness_cyl: float | None = _doc(
        "modulus of the cylindrical surface-contact term [Pa]; None: E0", None
    )
    surface_stiffness_sph: float | None = _doc(
        "modulus of the spherical surface-contact term [Pa]; None: E0", None
    )
    rest_penetration: float = _doc("rest penetration delta0 / R setting Sigma0 [-]", 0.04)
    adhesion_cyl: float | None = _doc(
        "adhesion energy of the cylindrical term Sigma0 [pN/µm]; None: from rest_penetration",
        None,
    )
    adhesion_sph: float | None = _doc(
        "adhesion energy of the spherical term [pN/µm]; None: equal to adhesion_cyl", None
    )
    adhesion_cc: float = _doc(
        "cell-cell adhesion energy per Hertz contact area Gamma, beyond the paper "
        "(0: none; docs/adhesion.md) [pN/µm]", 0.0
    )
    # --- drag ---------------------------------------------------------------------
    eta0: float = _doc("ambient viscosity eta0 [Pa s]", 2000.0)
    eta1: float = _doc("surface drag coefficient eta1 [Pa s]", 2.0e5)
    # --- model variant --------------------------------------------------------------
    quasi_3d: bool = _doc("remove cells that lose surface contact (quasi-3D model)", True)
    contact_law: str = _doc("cell-cell contact: 'smooth' (default) or 'exact' (paper)", "smooth")
    surface_law: str = _doc("cell-surface law: 'paper' (elasticity and adhesion)", "paper")
    smooth_angle: float = _doc(
        "smooth contact: relative angle [rad] below which near-parallel pairs are blended "
        "(0.05: the largest at which the paper's observables do not move beyond the seed "
        "spread when it is halved, docs/contact.md)", 0.05
    )
    adhesion_cutoff: float = _doc(
        "adhesion regularisation depth eps / R below which the delta^(1/2) law is "
        "replaced by a C1 polynomial (0: the paper's exact law); also the depth over "
        "which the cell-cell adhesion's pull sets in (adhesion_cc)",
        1.0e-3,
    )
    noise: float = _doc("noise amplitude relative to E0 R^2 (force) and E0 R^3 (torque)", 1.0e-8)
    # --- substrate (beyond the paper; docs/substrates.md) ------------------------------
    substrate: str = _doc("substrate shape: 'plane' (the paper's z = 0), 'sphere' or "
                          "'cylinder' (axis along y), touching z = 0 at the origin", "plane")
    substrate_radius: float | None = _doc(
        "radius of a curved substrate [µm] (required for sphere and cylinder)", None)
    substrate_side: str = _doc("cells 'outside' a curved substrate (a bead, a fibre) or "
                               "'inside' it (a droplet, a tube)", "outside")
    # --- integrator -----------------------------------------------------------------
    integrator: str = _doc("stepper: 'rkf45' (adaptive Runge-Kutta-Fehlberg 4(5)), 'rkc' "
                           "(second-order Runge-Kutta-Chebyshev, stable for stiff "
                           "overdamped modes; every preset uses it) or "
                           "'rkc-mr' (RKC whose failing cells and their partners are "
                           "integrated again with substeps: multirate, for large colonies) or "
                           "'rkc-ms' (rkc-mr whose stiffest cells are always refined, so that "
                           "the common step's stages follow the other cells' stiffness)",
                           "rkf45")
    atol: float = _doc("absolute error tolerance per step [µm]", 1.0e-6)
    rtol: float = _doc("relative error tolerance per step [-]", 0.0)
    dt_initial: float = _doc("first trial step [s]", 1.0)
    dt_max: float = _doc("largest step [s]", 60.0)
    dt_min: float = _doc("smallest step before the run is declared stuck [s]", 1.0e-9)
    skin: float = _doc("neighbour-list skin / R [-]", 0.3)

    # ------------------------------------------------------------------------------
    def __post_init__(self) -> None:
        positive = (
            "radius", "l0", "doubling_time", "youngs_modulus", "eta0", "eta1", "atol",
            "dt_initial", "dt_max", "dt_min", "skin",
        )
        for name in positive:
            _check_number(name, getattr(self, name), lo=0.0, lo_open=True)
        for name in ("founder_length", "growth_rate", "stiffness", "surface_stiffness_cyl",
                     "surface_stiffness_sph", "adhesion_cyl"):
            value = getattr(self, name)
            if value is not None:
                _check_number(name, value, lo=0.0, lo_open=True)
        if self.adhesion_sph is not None:
            _check_number("adhesion_sph", self.adhesion_sph, lo=0.0)
        _check_number("growth_noise", self.growth_noise, lo=0.0, hi=1.0)
        _check_number("poisson_ratio", self.poisson_ratio, lo=-1.0, hi=0.5, lo_open=True)
        _check_number("rest_penetration", self.rest_penetration, lo=0.0, hi=1.0, lo_open=True,
                      hi_open=True)
        _check_number("rtol", self.rtol, lo=0.0, hi=0.1)
        _check_number("noise", self.noise, lo=0.0, hi=1.0)
        _check_number("smooth_angle", self.smooth_angle, lo=0.0, hi=1.0, lo_open=True)
        _check_number("adhesion_cutoff", self.adhesion_cutoff, lo=0.0, hi=0.1)
        _check_number("adhesion_cc", self.adhesion_cc, lo=0.0)
        if self.atol > 0.1 * self.radius:
            raise ConfigError(
                f"atol={self.atol!r} µm is too loose: allowed 0 < atol <= 0.1 R = "
                f"{0.1 * self.radius:g} µm"
            )
        if self.dt_min >= self.dt_max:
            raise ConfigError(
                f"dt_min={self.dt_min!r} s must be smaller than dt_max={self.dt_max!r} s"
            )
        if self.contact_law not in CONTACT_LAWS:
            raise ConfigError(
                f"contact_law={self.contact_law!r} is not known: allowed {', '.join(CONTACT_LAWS)}"
            )
        for name, allowed in (("surface_law", SURFACE_LAWS), ("integrator", INTEGRATORS)):
            if getattr(self, name) not in allowed:
                raise ConfigError(f"{name}={getattr(self, name)!r} is not known: allowed "
                                  f"{', '.join(allowed)}")
        for name, allowed in (("substrate", SUBSTRATES), ("substrate_side", SUBSTRATE_SIDES)):
            if getattr(self, name) not in allowed:
                raise ConfigError(f"{name}={getattr(self, name)!r} is not known: allowed "
                                  f"{', '.join(allowed)}")
        if self.substrate == "plane":
            if self.substrate_radius is not None:
                raise ConfigError(f"substrate_radius={self.substrate_radius!r} µm is set but "
                                  "substrate='plane': give substrate='sphere' or 'cylinder', "
                                  "or leave substrate_radius unset")
        else:
            if self.substrate_radius is None:
                raise ConfigError(f"substrate={self.substrate!r} needs substrate_radius [µm]: "
                                  f"allowed > {4 * self.radius:g} µm (4 R)")
            _check_number("substrate_radius", self.substrate_radius, lo=4.0 * self.radius,
                          lo_open=True)
        if not isinstance(self.quasi_3d, bool):
            raise ConfigError(f"quasi_3d={self.quasi_3d!r} must be true or false")

    # --- derived quantities ---------------------------------------------------------
    @property
    def E0(self) -> float:
        """Cell stiffness E0 [Pa]."""
        if self.stiffness is not None:
            return self.stiffness
        return stiffness_from_young(self.youngs_modulus, self.poisson_ratio)

    @property
    def E_cyl(self) -> float:
        """Modulus of the cylindrical surface term [Pa]."""
        return self.E0 if self.surface_stiffness_cyl is None else self.surface_stiffness_cyl

    @property
    def E_sph(self) -> float:
        """Modulus of the spherical surface term [Pa]."""
        return self.E0 if self.surface_stiffness_sph is None else self.surface_stiffness_sph

    @property
    def sigma_cyl(self) -> float:
        """Adhesion energy per area of the cylindrical term Sigma0 [pN/µm]."""
        if self.adhesion_cyl is not None:
            return self.adhesion_cyl
        return adhesion_from_penetration(self.rest_penetration * self.radius, self.radius,
                                         self.E_cyl)

    @property
    def sigma_sph(self) -> float:
        """Adhesion energy per area of the spherical term [pN/µm]."""
        return self.sigma_cyl if self.adhesion_sph is None else self.adhesion_sph

    @property
    def delta0(self) -> float:
        """Rest penetration of a free horizontal cell [µm]."""
        return penetration_from_adhesion(self.sigma_cyl, self.radius, self.E_cyl)

    @property
    def division_length(self) -> float:
        """Cylinder length at division, 2 l0 + 2 R [µm]."""
        return 2.0 * self.l0 + 2.0 * self.radius

    @property
    def founder_l(self) -> float:
        """Founder cylinder length [µm]."""
        return self.l0 if self.founder_length is None else self.founder_length

    @property
    def mean_growth_rate(self) -> float:
        """Mean growth rate <alpha> [1/s]."""
        if self.growth_rate is not None:
            return self.growth_rate
        return growth_rate_from_doubling_time(self.doubling_time, self.radius, self.l0)

    @property
    def noise_force(self) -> float:
        """Standard deviation of the noise on the centre force [pN]."""
        return self.noise * self.E0 * self.radius**2

    @property
    def noise_torque(self) -> float:
        """Standard deviation of the noise on the director force [pN µm]."""
        return self.noise * self.E0 * self.radius**3

    def derived(self) -> dict[str, float]:
        """The derived quantities, by name, in the units of their docstrings."""
        names = ("E0", "E_cyl", "E_sph", "sigma_cyl", "sigma_sph", "delta0",
                 "division_length", "founder_l", "mean_growth_rate", "noise_force",
                 "noise_torque")
        return {name: float(getattr(self, name)) for name in names}

    # --- construction ---------------------------------------------------------------
    def replace(self, **changes: Any) -> "ModelParams":
        """A copy with ``changes`` applied (validated, unknown names rejected)."""
        return type(self).from_dict({**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "ModelParams":
        """Build from a mapping; unknown keys raise with the nearest valid name."""
        valid = [f.name for f in fields(cls)]
        for key in data:
            if key not in valid:
                raise ConfigError(f"unknown parameter {key!r}{did_you_mean(key, valid)}")
        return cls(**data)

    @classmethod
    def field_docs(cls) -> dict[str, str]:
        return {f.name: f.metadata.get("doc", "") for f in fields(cls)}


def _check_number(name: str, value: Any, lo: float | None = None, hi: float | None = None,
                  lo_open: bool = False, hi_open: bool = False) -> None:
    unit = ModelParams.field_docs().get(name, "") if name in ModelParams.__dataclass_fields__ \
        else ""
    unit = unit[unit.rfind("[") :] if "[" in unit else ""
    lo_s = "" if lo is None else f"{lo:g} {'<' if lo_open else '<='} "
    hi_s = "" if hi is None else f" {'<' if hi_open else '<='} {hi:g}"
    allowed = f"allowed {lo_s}{name}{hi_s} {unit}".rstrip()
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name}={value!r} is not a number: {allowed}")
    if not math.isfinite(value):
        raise ConfigError(f"{name}={value!r} is not finite: {allowed}")
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise ConfigError(f"{name}={value!r} is out of range: {allowed}")
    if hi is not None and (value > hi or (hi_open and value == hi)):
        raise ConfigError(f"{name}={value!r} is out of range: {allowed}")


#: The presets' tolerance [µm]: twenty seeds of the quasi-3D standard run give every
#: observable of `analyze` the same at 1e-5 as at 1e-6 within the seed spread, with either
#: stepper, and ten seeds of paper-3d to 6 h 19 of 20 (docs/performance.md, "Which
#: tolerance the observables need").
PRESET_ATOL = 1.0e-5


def _paper(**kw: Any) -> ModelParams:
    # RKC: at the smooth law's default blend the quasi-3D run is stiff enough (tilt modes of
    # squeezed vertical cells) that RKC at 1e-5 needs 3.2x fewer evaluations than RKF45 at
    # 1e-6 (3.8x than RKF45 at 1e-5) with the same observables (docs/performance.md)
    return ModelParams(**{"integrator": "rkc", "atol": PRESET_ATOL, **kw})


def _paper_3d(**kw: Any) -> ModelParams:
    # RKC: in full 3D the surface springs under the ambient drag alone (~ -350/s) hold RKF45
    # at its stability limit; RKC needs ~10x fewer evaluations at equal statistics
    # (docs/performance.md)
    return ModelParams(**{"eta0": 20.0, "quasi_3d": False, "integrator": "rkc",
                          "atol": PRESET_ATOL, **kw})


#: The published program's parameters in its reduced units (R = E0 = <alpha> = 1; its
#: lengths in R, times in 1/<alpha>, moduli in E0, adhesion in E0 R, drags in
#: E0/<alpha>); the birth length follows from the division length, l0 = (div - 2)/2.
_PROGRAM = dict(
    surface_stiffness_cyl=1.0,
    surface_stiffness_sph=100.0,
    adhesion_cyl=0.1,
    adhesion_sph=0.1,
    eta1=0.1,
    eta0=0.001,
    growth_noise=0.2,
    founder_length=2.0,
    atol=1.0e-6,
    dt_initial=1.0e-3,
    dt_max=0.05,
)


def code_compat(radius: float = 0.8, doubling_time: float = 35.0 * 60.0,
                division_length: float = 4.5, stiffness: float | None = None,
                **overrides: Any) -> ModelParams:
    """The published program's parameters in physical units (the ``code-compat`` preset).

    The program works in reduced units, R = E0 = <alpha> = 1.  Here each of its values
    is multiplied by its unit for the given cell radius ``radius`` [µm], doubling time
    ``doubling_time`` [s], cylinder length at division ``division_length`` [R] and
    stiffness E0 ``stiffness`` [Pa] (None: the paper's, ``Y/(2 - 2 nu^2)`` = 296 Pa):
    lengths by R (birth length ``l0 = (division_length - 2)/2 R``, founder ``2R``,
    ``atol``), times by ``1/<alpha>`` (``dt_initial``, ``dt_max``), moduli by E0
    (surface moduli E0 and 100 E0), adhesion energies by E0 R (0.1 E0 R) and drag
    coefficients by E0/<alpha> (eta1 = 0.1, eta0 = 0.001 E0/<alpha>); the stepper is RKC
    (``integrator = "rkc"``; ``integrator="rkf45"`` is the earlier default).  The mean growth
    rate <alpha> follows from the doubling time by the paper's formula with this birth
    length.  ``overrides`` (any ModelParams field, in physical units) are applied last.
    """
    for name, value, low in (("radius", radius, 0.0), ("doubling_time", doubling_time, 0.0),
                             ("division_length", division_length, 2.0)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(value) or value <= low:
            unit = {"radius": "µm", "doubling_time": "s", "division_length": "R"}[name]
            raise ConfigError(f"{name}={value!r} is out of range: allowed {low:g} < {name} "
                              f"[{unit}]")
    # E0 and <alpha> as the final parameter set will have them.
    probe = ModelParams(**{**overrides, "radius": float(radius),
                           "doubling_time": float(doubling_time),
                           "l0": (division_length - 2.0) / 2.0 * radius,
                           "stiffness": stiffness})
    R, E0, alpha = probe.radius, probe.E0, probe.mean_growth_rate
    scale = {"µm": R, "s": 1.0 / alpha, "Pa": E0, "pN/µm": E0 * R, "Pa s": E0 / alpha}
    docs = ModelParams.field_docs()
    # RKC: the cap term (100 E0) holds RKF45 at steps of a few ms from a few hundred cells
    # on; ten seeds to 330 min give every observable the same under both, with 6x fewer
    # evaluations (docs/performance.md, "code-compat over ten seeds")
    values: dict[str, Any] = {"radius": float(radius), "doubling_time": float(doubling_time),
                              "l0": probe.l0, "stiffness": stiffness, "integrator": "rkc"}
    for name, value in _PROGRAM.items():
        doc = docs[name]
        unit = doc[doc.rfind("[") + 1: doc.rfind("]")] if "[" in doc else "-"
        values[name] = value * scale.get(unit, 1.0)
    values.update(overrides)
    return ModelParams(**values)


def _code_compat(**kw: Any) -> ModelParams:
    return code_compat(**kw)


PRESETS = {"paper": _paper, "paper-3d": _paper_3d, "code-compat": _code_compat}


def describe_preset(name: str, params: ModelParams | None = None) -> str:
    """One line saying what the preset ``name`` is (for ``params`` with its values)."""
    if name == "paper":
        return ("paper: the parameters of the paper's simulations, quasi-3D (cells that lose "
                "surface contact are removed), in µm, s, pN")
    if name == "paper-3d":
        return ("paper-3d: the paper's parameters in full 3D (no removal, ambient viscosity "
                "eta0 = 20 Pa s, the RKC stepper), in µm, s, pN")
    if name == "code-compat":
        p = code_compat() if params is None else params
        return (f"code-compat: the published C++ program's parameter ratios (surface moduli E0 "
                f"and 100 E0, adhesion 0.1 E0 R, drags 0.1 and 0.001 E0/<alpha>, founder 2R, "
                f"division at {p.division_length / p.radius:g} R; stepper {p.integrator}) in "
                f"physical units for R = "
                f"{p.radius:g} µm, doubling time {doubling_time_of(p) / 60.0:g} min, E0 = "
                f"{p.E0:.4g} Pa")
    raise ConfigError(f"preset={name!r} is not known{did_you_mean(name, PRESETS)}: allowed "
                      f"{', '.join(PRESETS)}")


def preset(name: str, **overrides: Any) -> ModelParams:
    """The named preset (``paper``, ``paper-3d``, ``code-compat``) with overrides.

    ``code-compat`` (:func:`code_compat`) scales the published program's reduced values
    with its ``radius``, ``doubling_time`` and ``stiffness`` (overrides like any other)
    and also takes ``division_length`` (cylinder length at division in units of R,
    default 4.5); the birth length is then (division_length - 2)/2 R.
    """
    if name not in PRESETS:
        raise ConfigError(f"preset={name!r} is not known{did_you_mean(name, PRESETS)}: allowed "
                          f"{', '.join(PRESETS)}")
    valid = set(ModelParams.__dataclass_fields__) | ({"division_length"} if name == "code-compat"
                                                      else set())
    for key in overrides:
        if key not in valid:
            raise ConfigError(f"unknown parameter {key!r}{did_you_mean(key, sorted(valid))}")
    return PRESETS[name](**overrides)
