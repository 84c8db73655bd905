"""Theory curves of Fig. 2a,b: the compression threshold p_t(l) and peeling torque tau_t(l).

Magenta: ``p_t`` (Supplementary "Instability of model cell to compression"); orange:
``tau_t`` (Supplementary "Instability of model cell to peeling").  Each panel shows the full
closed form as a dashed curve, the numerics of the engine's energy as markers and the
Supplement's approximations as thin lines.  Uses the Agg backend; returns the figure.
"""

from __future__ import annotations

import numpy as np

from . import closed_forms as cf
from .model_cell import ModelCell
from .peeling import peeling_threshold
from .piston import compression_threshold

__all__ = ["threshold_curves", "plot_thresholds"]


def threshold_curves(params, lengths_um, eps: float | None = 0.0) -> dict[str, np.ndarray]:
    """Closed forms and numerics on a grid of cylinder lengths ``lengths_um`` [µm]."""
    ls = np.asarray(lengths_um, dtype=float)
    base = ModelCell.from_params(params, eps=eps)
    R, E, Es, S, Ss = base.R, base.E_cyl, base.E_sph, base.S_cyl, base.S_sph
    d0 = base.delta0
    out = {k: np.empty_like(ls) for k in (
        "p_cf", "p_num", "p_lin", "tau_cf", "tau_num", "tau_fold", "tau_small", "tau_long")}
    for i, l in enumerate(ls):
        args = (l, R, E, Es, S, Ss)
        cell = base.with_length(float(l))
        out["p_cf"][i] = cf.compression_threshold(*args)
        out["p_num"][i] = compression_threshold(cell).p_t
        out["p_lin"][i] = cf.compression_threshold_linear(l, R, E)
        out["tau_cf"][i] = cf.peeling_threshold(*args)
        pk = peeling_threshold(cell)
        out["tau_num"][i] = pk.tau_detach
        out["tau_fold"][i] = pk.tau_fold
        out["tau_small"][i] = cf.peeling_threshold_small_penetration(l, d0, E)
        out["tau_long"][i] = cf.peeling_threshold_long_cell_exact(l, d0, E)
    out["l"] = ls
    out["p_sat"] = np.full_like(ls, cf.compression_threshold_long_cell(R, E))
    out["l_c"] = np.array(cf.critical_length(R, E, Es, S, Ss))
    return out


def plot_thresholds(params, l_min_R: float = 0.2, l_max_R: float = 6.0, n_curve: int = 200,
                    n_points: int = 15, eps: float | None = 0.0):
    """Two panels, ``p_t(l)`` [pN/µm] and ``tau_t(l)`` [pN µm] (log), versus ``l`` [µm]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    R = params.radius
    fine = np.linspace(l_min_R, l_max_R, n_curve) * R
    pts = np.linspace(l_min_R, l_max_R, n_points) * R
    cf_curves = threshold_curves_closed(params, fine, eps)
    num = threshold_curves(params, pts, eps)
    l_c = float(num["l_c"])

    fig, (ax_p, ax_t) = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    ax_p.plot(fine, cf_curves["p_cf"], "--", color="m", lw=2,
              label=r"closed form $p_t$ (Supp. Eq.)")
    ax_p.plot(pts, num["p_num"], "o", mfc="none", color="m",
              label=r"numerical: $\lambda_{\min}(\mathrm{Hess}\,E_{cp})=0$")
    ax_p.plot(fine, cf_curves["p_lin"], "-", color="0.5", lw=1,
              label=r"$E_0(b_1\ell-b_2R)$ (small penetration)")
    p_sat = cf.compression_threshold_long_cell(R, params.E_cyl)
    top = float(np.nanmax(num["p_num"]))
    ax_p.axhline(p_sat, ls=":", color="k", lw=1,
                 label=rf"long-cell limit $3E_0R$ = {p_sat:.0f} pN/µm"
                 + (" (off scale)" if p_sat > 1.3 * top else ""))
    ax_p.axhline(0.0, color="k", lw=0.5)
    ax_p.axvspan(fine[0], l_c, color="0.9", label=r"$b_3<0$: unstable unloaded")
    ax_p.set_xlabel(r"cell cylinder length $\ell$ [µm]")
    ax_p.set_ylabel(r"threshold surface pressure $p_t$ [pN/µm]")
    ax_p.set_title("a  compression (pistons)")
    ax_p.set_ylim(-0.15 * top, 1.3 * top)
    ax_p.legend(fontsize=8, loc="upper left")

    keep = fine > l_c * 1.02
    ax_t.semilogy(fine[keep], cf_curves["tau_cf"][keep], "--", color="tab:orange", lw=2,
                  label=r"closed form $\tau_t=2b_3\delta_0/\ell$")
    good = pts > l_c
    ax_t.semilogy(pts[good], num["tau_num"][good], "o", mfc="none", color="tab:orange",
                  label=r"numerical: end leaves surface")
    ax_t.semilogy(pts[good], num["tau_fold"][good], "x", color="tab:red",
                  label=r"numerical: fold (max. torque)")
    ax_t.semilogy(fine, cf_curves["tau_small"], "-", color="0.5", lw=1,
                  label=r"$\delta_0E_0\ell^2/2$ (small penetration)")
    ax_t.semilogy(fine, cf_curves["tau_long"], ":", color="k", lw=1,
                  label=r"$\frac{1+\sqrt{2}}{3}\delta_0E_0\ell^2$ (long cells, exact)")
    ax_t.axvspan(fine[0], l_c, color="0.9")
    ax_t.set_xlabel(r"cell cylinder length $\ell$ [µm]")
    ax_t.set_ylabel(r"threshold torque $\tau_t$ [pN µm]")
    ax_t.set_title("b  peeling (fixed centre)")
    ax_t.legend(fontsize=8, loc="lower right")
    eps_um = params.adhesion_cutoff * R if eps is None else float(eps)
    eps_txt = "exact adhesion law" if eps_um == 0 else f"adhesion cutoff {eps_um:g} µm"
    fig.suptitle(f"Single-cell thresholds, R = {R:g} µm, E0 = {params.E_cyl:.1f} Pa, "
                 f"δ0 = {ModelCell.from_params(params).delta0:.3g} µm ({eps_txt})", fontsize=10)
    return fig


def threshold_curves_closed(params, lengths_um, eps: float | None = 0.0) -> dict[str, np.ndarray]:
    """The closed forms only (cheap), on ``lengths_um`` [µm]."""
    ls = np.asarray(lengths_um, dtype=float)
    c = ModelCell.from_params(params, eps=eps)
    R, E, Es, S, Ss = c.R, c.E_cyl, c.E_sph, c.S_cyl, c.S_sph
    f = np.vectorize
    return {
        "p_cf": f(lambda l: cf.compression_threshold(l, R, E, Es, S, Ss))(ls),
        "p_lin": f(lambda l: cf.compression_threshold_linear(l, R, E))(ls),
        "tau_cf": f(lambda l: cf.peeling_threshold(l, R, E, Es, S, Ss))(ls),
        "tau_small": f(lambda l: cf.peeling_threshold_small_penetration(l, c.delta0, E))(ls),
        "tau_long": f(lambda l: cf.peeling_threshold_long_cell_exact(l, c.delta0, E))(ls),
    }
