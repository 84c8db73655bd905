"""verticalization: mechanics of growing bacterial biofilms.

Implements the models of Beroz et al., "Verticalization of bacterial biofilms",
Nature Physics (2018): the agent-based model of growing, dividing, adhering
spherocylinders (:mod:`verticalization.abm`), the two-fluid continuum model
(:mod:`verticalization.continuum`), the single-cell instability theory
(:mod:`verticalization.theory`), the trajectory file (:mod:`verticalization.io`)
and the analyses that connect them (:mod:`verticalization.analysis`).
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from .errors import ConfigError, IntegrationError, TrajectoryError, VerticalizationError
from .params import ModelParams, preset

try:
    __version__ = version("verticalization")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"
from .sweeps import sweep  # noqa: F401 - verticalization.sweep(...) (docs/sweep.md)



def __getattr__(name: str):
    # verticalization.open(path) reads a trajectory; h5py loads on first use.
    if name == "open":
        from .io import open

        return open
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ConfigError",
    "IntegrationError",
    "ModelParams",
    "TrajectoryError",
    "VerticalizationError",
    "__version__",
    "preset",
]
