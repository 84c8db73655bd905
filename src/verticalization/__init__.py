"""verticalization: mechanics of growing bacterial biofilms.

Implements the models of Beroz et al., "Verticalization of bacterial biofilms",
Nature Physics (2018): the agent-based model of growing, dividing, adhering
spherocylinders (:mod:`verticalization.abm`), the two-fluid continuum model
(:mod:`verticalization.continuum`), the single-cell instability theory
(:mod:`verticalization.theory`), the trajectory file (:mod:`verticalization.io`)
and the analyses that connect them (:mod:`verticalization.analysis`).

The top level holds what a session needs first::

    import verticalization as vz

    params = vz.preset("paper", l0=1.2)            # or vz.PRESETS: paper, paper-3d, code-compat
    with vz.run(params, t_end="4h", out="run.h5") as traj:   # grow a biofilm, read it back
        cells = traj[-1]                           # the last frame (dict of arrays)
    vz.resume("run.h5", t_end=5 * 3600.0)           # continue or extend it
    sim = vz.Simulation(params, seed=1)             # or drive the engine yourself
    traj = vz.open("run.h5")

``Simulation``, ``run``, ``run_config``, ``resume`` and ``open`` load the engine (numba)
or h5py on first use.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from .errors import ConfigError, IntegrationError, TrajectoryError, VerticalizationError
from .params import PRESETS, VERTICAL_NZ, ModelParams, preset

try:
    __version__ = version("verticalization")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"
from .sweeps import sweep  # noqa: F401 - verticalization.sweep(...) (docs/sweep.md)



_LAZY = {"open": ("io", "open"), "Simulation": ("abm.simulation", "Simulation"),
         "run": ("runs", "run"), "run_config": ("runs", "run_config"),
         "resume": ("runs", "resume"), "RunInterrupted": ("runs", "RunInterrupted"),
         "Trajectory": ("io", "Trajectory")}


def __getattr__(name: str):
    # The engine (numba) and the file reader (h5py) load on first use.
    if name in _LAZY:
        from importlib import import_module

        module, attr = _LAZY[name]
        return getattr(import_module(f"{__name__}.{module}"), attr)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "ConfigError",
    "IntegrationError",
    "ModelParams",
    "PRESETS",
    "RunInterrupted",
    "Simulation",
    "Trajectory",
    "TrajectoryError",
    "VERTICAL_NZ",
    "VerticalizationError",
    "__version__",
    "open",
    "preset",
    "resume",
    "run",
    "run_config",
]
