"""Two-fluid continuum model of verticalizing biofilms (Beroz et al. 2018).

Horizontal and vertical cell densities ``rho_h``, ``rho_v`` with the total
footprint density ``rho_tot = rho_h + xi rho_v`` (main text eq. 1;
Supplementary Note "Compressible, two-fluid model" to "The effect of surface
curvature").

Modules, one concept each:

* :mod:`.params`: :class:`ContinuumParams` (alpha, beta, xi, gamma, rho0,
  rho_t), :class:`SolverConfig`, presets;
* :mod:`.grid`, :mod:`.reaction`, :mod:`.solver`: the conservative
  finite-volume solver (:class:`ContinuumSolver`, :func:`solve`);
* :mod:`.measure`: :class:`FrontSpeed`, :class:`FrontProfile`,
  :func:`classify_regime`;
* :mod:`.theory`: phases, the slow-expansion formula (main text eq. 2), the
  exact travelling wave (:class:`TravellingWave`), mu and kappa;
* :mod:`.incompressible`: pressure fields on flat and spherical surfaces
  (Supplementary Fig. 14);
* :mod:`.plots`: profile figures, the phase diagram and the animation.

Example
-------
>>> from verticalization.continuum import continuum_preset, solve, FrontSpeed, TravellingWave
>>> p = continuum_preset("fig11b-isobaric")
>>> sol = solve(p, dx=0.1, t_end=12.0)
>>> c = FrontSpeed().compute(sol).speed
>>> abs(c / TravellingWave.solve(p).speed - 1) < 0.02
True
"""

from __future__ import annotations

from .incompressible import (
    flat_pressure,
    incompressible_front_speed,
    origin_pressure,
    spherical_pressure,
)
from .measure import FrontProfile, FrontSpeed, classify_regime, speed_history
from .params import CONTINUUM_PRESETS, ContinuumParams, SolverConfig, continuum_preset
from .solver import ContinuumSolution, ContinuumSolver, solve
from .theory import (
    PHASES,
    TravellingWave,
    interior_root,
    isobaric_decay_rate,
    maximum_wave_speed,
    phase,
    slow_expansion_speed,
    travelling_wave_speed,
    verticalizable_fraction,
)

__all__ = [
    "CONTINUUM_PRESETS",
    "ContinuumParams",
    "ContinuumSolution",
    "ContinuumSolver",
    "FrontProfile",
    "FrontSpeed",
    "PHASES",
    "SolverConfig",
    "TravellingWave",
    "classify_regime",
    "continuum_preset",
    "flat_pressure",
    "incompressible_front_speed",
    "interior_root",
    "isobaric_decay_rate",
    "maximum_wave_speed",
    "origin_pressure",
    "phase",
    "slow_expansion_speed",
    "solve",
    "speed_history",
    "spherical_pressure",
    "travelling_wave_speed",
    "verticalizable_fraction",
]
