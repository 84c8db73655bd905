"""Closed forms next to the numerics of the same model: the summary behind the CLI.

:func:`thresholds` gathers, for one cell length, every closed form of
:mod:`.closed_forms` and the numerical thresholds of :mod:`.piston` and :mod:`.peeling`
computed from the engine's surface energy.  Units are in the key names: ``_um`` µm,
``_pN_per_um`` pN/µm (pressure = force per length of footprint perimeter), ``_pN_um`` pN µm
(torque, and b3 per rad²).  ``p_t_closed_form`` and ``tau_t_closed_form`` are the
dimensionally consistent forms, equal to the Supplement's printed formulas evaluated in
reduced units (lengths in R, pressure in E0 R, torque in E0 R³) and converted back.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

from ..errors import ConfigError
from . import closed_forms as cf
from .model_cell import ModelCell
from .peeling import peeling_threshold
from .piston import compression_threshold

__all__ = ["thresholds", "threshold_table", "UNITS"]

UNITS = {
    "length": "µm", "pressure": "pN/µm (force per length of footprint perimeter)",
    "torque": "pN µm", "b3": "pN µm per rad²", "modulus": "Pa = pN/µm²",
    "adhesion": "pN/µm",
}


def _reduced_printed(l: float, R: float, E0: float, Sigma0: float) -> tuple[float, float]:
    """The printed p_t and b3 evaluated in reduced units (R = E0 = 1), converted back."""
    lr, sr = l / R, Sigma0 / (E0 * R)
    p = cf.compression_threshold_printed(lr, 1.0, 1.0, sr) * E0 * R
    b3 = cf.rotational_stiffness_printed(lr, 1.0, 1.0, sr) * E0 * R**3
    return p, b3


def thresholds(params, l: float, eps: float | None = 0.0, step: float = 1.0e-2,
               n_pistons: int = 24) -> dict[str, Any]:
    """Closed-form and numerical thresholds of a cell of cylinder length ``l`` [µm].

    ``params``: :class:`~verticalization.params.ModelParams`; ``eps`` adhesion
    regularisation depth [µm] (0: the paper's law; ``None``: the engine's
    ``adhesion_cutoff * R``); ``step`` relative differentiation step; ``n_pistons`` pistons
    per side and per cap (Gauss-Legendre).
    """
    if not (isinstance(l, (int, float)) and math.isfinite(l) and l > 0):
        raise ConfigError(f"l={l!r} µm: expected a positive cylinder length in µm")
    cell = ModelCell.from_params(params, l=l, eps=eps)
    R, E, Es, S, Ss = cell.R, cell.E_cyl, cell.E_sph, cell.S_cyl, cell.S_sph
    args = (l, R, E, Es, S, Ss)
    delta0 = cell.delta0
    comp = compression_threshold(cell, step=step, n_side=n_pistons, n_cap=n_pistons)
    peel = peeling_threshold(cell, step=step)
    p_cf = cf.compression_threshold(*args)
    b3_cf = cf.rotational_stiffness(*args)
    tau_cf = cf.peeling_threshold(*args)
    out: dict[str, Any] = {
        "l_um": l,
        "l_over_R": l / R,
        "R_um": R,
        "E0_Pa": E,
        "Sigma0_pN_per_um": S,
        "eps_um": cell.eps,
        "delta0_um": delta0,
        "delta0_numerical_um": R - cell.rest_height(),
        "critical_length_um": cf.critical_length(R, E, Es, S, Ss),
        # compression (Fig. 2a, magenta)
        "p_t_closed_form": p_cf,
        "p_t_numerical": comp.p_t,
        "p_t_rel_diff": (comp.p_t - p_cf) / abs(p_cf),
        "p_t_linear_approx": cf.compression_threshold_linear(l, R, E),
        "p_t_long_cell": cf.compression_threshold_long_cell(R, E),
        "p_t_height_mode": cf.compression_threshold_vertical(l, R, E, S),
        "unstable_without_load": comp.unstable_at_rest,
        # peeling (Fig. 2b, orange)
        "b3_closed_form": b3_cf,
        "b3_numerical": peel.b3,
        "tau_t_closed_form": tau_cf,
        "tau_t_numerical": peel.tau_detach,
        "tau_t_rel_diff": (peel.tau_detach - tau_cf) / abs(tau_cf),
        "tau_t_fold": peel.tau_fold,
        "tau_t_small_penetration": cf.peeling_threshold_small_penetration(l, delta0, E),
        "tau_detach_long_cell_exact": cf.peeling_threshold_long_cell_exact(l, delta0, E),
        "theta_detach_rad": peel.theta_detach,
        "units": dict(UNITS, p_t="pN/µm", tau_t="pN µm"),
    }
    if E == Es and S == Ss:
        p_red, b3_red = _reduced_printed(l, R, E, S)
        out["p_t_printed_reduced_units"] = p_red
        out["b3_printed_reduced_units"] = b3_red
        out["p_t_printed_literal_SI"] = cf.compression_threshold_printed(l, R, E, S)
        out["b3_printed_literal_SI"] = cf.rotational_stiffness_printed(l, R, E, S)
    return out


def threshold_table(params, lengths_over_R: Iterable[float], **kw: Any) -> list[dict[str, Any]]:
    """:func:`thresholds` for each ``l = x R`` in ``lengths_over_R``."""
    return [thresholds(params, float(x) * params.radius, **kw) for x in lengths_over_R]
