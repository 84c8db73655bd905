"""All of the paper's observables for a set of runs: the engine of ``verticalization analyze``.

:func:`analyze` groups the runs into replicates (equal parameters, any seed;
imaged biofilms with equal radius form one group), runs every analysis on each
group and returns a JSON-safe dict; :func:`write_plots` draws the panels.
One group gives a flat report (the keys of :data:`GROUP_KEYS` and more);
several give ``{"groups": [...], "continuum_fit": {...}}``, the continuum fit
then using one point per group for rho_0 and lambda, as in Supplementary
Fig. 13a.  Analyses that a group's data cannot support (no forces or no cell
ids in imaged data) give None and a line in ``notes``.

Units in the report: minutes, µm, hours for rates and speeds (µm/h), pN/µm
for pressures, cells/µm² for densities.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from .avalanches import Avalanches, EventCorrelation
from .continuum_fit import ContinuumFit
from .data import RunData, as_runs, group_runs
from .expansion import ExpansionSpeed
from .kymograph import VerticalityKymograph
from .orientation import OrientationDistribution, Verticalization
from .pressure import PressureField, PressureVsLength
from .profiles import RadialProfiles
from .reorientation import ReorientationEvents

__all__ = ["analyze", "analyze_group", "write_plots", "GROUP_KEYS", "json_safe"]

#: Keys every group report has (None where not measurable).
GROUP_KEYS = (
    "l0_um", "n_runs", "onset_time_min", "onset_time_sem_min", "expansion_speed_um_per_h",
    "expansion_speed_sem", "mean_horizontal_length_um", "mean_reorientation_length_um",
    "n_events", "share_events_after_division", "mean_avalanche_size",
    "mean_avalanche_size_null", "avalanche_scale", "avalanche_scale_null",
    "facilitation_time_min", "rho_t", "xi", "beta_per_h",
)

_H = 3600.0

#: Figure titles (and the paper's panel each one corresponds to).
_TITLES = {
    "kymograph": "vertical fraction by radius and time (Fig. 1c,d)",
    "orientation": "orientation distribution (Fig. 1 insets)",
    "vertical_fraction": "vertical fraction of surface cells",
    "expansion": "basal radius and expansion speed (Fig. 4b)",
    "profiles": "radial densities (Fig. 3b)",
    "pressure_radius": "surface pressure by radius (Suppl. Fig. 10a)",
    "reorientation_pressure": "reorientation pressure (Fig. 2a)",
    "reorientation_torque": "reorientation torque (Fig. 2b)",
    "reorientation_lengths": "reorientation and horizontal lengths (Fig. 2c inset)",
    "reorientation_division": "reorientation after birth",
    "avalanche_sizes": "avalanche sizes (Suppl. Fig. 9)",
    "avalanche_events": "events coloured by avalanche (Fig. 2d inset)",
}


def json_safe(obj: Any) -> Any:
    """``obj`` with numpy scalars and arrays made plain and non-finite floats None."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def _scaled(value: float, factor: float) -> float:
    return value * factor if value is not None and math.isfinite(value) else math.nan


def analyze_group(runs: list[RunData], window: float = 30.0 * 60.0,
                  facilitation_time: float | None = None, seed: int = 0
                  ) -> tuple[dict[str, Any], dict[str, Any]]:
    """Report and analysis objects of one group of replicate runs."""
    notes: list[str] = []
    objs: dict[str, Any] = {}
    run0 = runs[0]
    rep: dict[str, Any] = {
        "l0_um": run0.l0, "n_runs": len(runs),
        "paths": [r.name for r in runs], "seeds": [r.seed for r in runs],
        "t_end_min": [float(r.times[-1]) / 60.0 if r.n_frames else None for r in runs],
        "n_cells_final": [int(r.frame(-1)["position"].shape[0]) if r.n_frames else 0
                          for r in runs],
        "division_length_um": run0.division_length,
    }
    vert = Verticalization().compute(runs)
    objs["verticalization"] = vert
    rep.update({
        "onset_time_min": _scaled(vert.onset_time, 1 / 60), "onset_time_sem_min":
        _scaled(vert.onset_sem, 1 / 60), "onset_times_min": vert.onset_times / 60.0,
        "onset_definition": f"first frame from which >= {vert.min_vertical} surface cells "
                            "have |n_z| > 0.5 in every later frame",
        "vertical_fraction_final": [float(nv[-1] / n[-1]) if n.size and n[-1] else None
                                    for n, nv in zip(vert.n_cells, vert.n_vertical)],
    })
    objs["kymograph"] = VerticalityKymograph().compute(runs)
    objs["orientation"] = OrientationDistribution().compute(runs)
    exp = ExpansionSpeed().compute(runs)
    objs["expansion"] = exp
    rep.update({
        "expansion_speed_um_per_h": _scaled(exp.mean_speed, _H),
        "expansion_speed_sem": _scaled(exp.speed_error, _H),
        "expansion_speeds_um_per_h": exp.speeds * _H,
        "expansion_speed_fit_errors_um_per_h": exp.speed_errors * _H,
        "expansion_fit_windows_min": [[w[0] / 60.0, w[1] / 60.0] for w in exp.windows],
        "expansion_fit_window_kinds": exp.window_kinds,
        "final_basal_radius_um": [float(rb[-1]) for rb in exp.basal_radii],
    })
    prof = RadialProfiles(duration=window).compute(runs)
    objs["profiles"] = prof
    rep["xi"] = prof.xi
    try:
        objs["pressure_field"] = PressureField(duration=window).compute(runs)
        pvl = PressureVsLength(duration=window).compute(runs)
        objs["pressure_length"] = pvl
        rep.update({"mean_interior_pressure_pN_per_um": pvl.mean_p,
                    "mean_interior_force_per_area_pN_per_um2": pvl.mean_f,
                    "pressure_length_slope_per_um": pvl.slope_p,
                    "force_per_area_length_slope_per_um": pvl.slope_f})
    except ConfigError as exc:
        notes.append(f"pressure: {exc}")
    try:
        ev = ReorientationEvents().compute(runs)
        objs["events"] = ev
        rep.update({
            "n_events": ev.n_events, "n_events_per_run": [len(s) for s in ev.event_sets],
            "mean_reorientation_length_um": ev.mean_reorientation_length,
            "mean_horizontal_length_um": ev.mean_horizontal_length,
            "share_events_after_division": ev.share_after_division,
            "division_window_min": ev.division_window / 60.0,
        })
        corr = EventCorrelation(seed=seed).compute(ev)
        objs["correlation"] = corr
        tf = facilitation_time if facilitation_time is not None else corr.facilitation_time
        av = Avalanches(facilitation_time=tf if math.isfinite(tf) else None, seed=seed)
        av.compute(ev)
        objs["avalanches"] = av
        rep.update({
            "facilitation_time_min": _scaled(tf, 1 / 60),
            "facilitation_time_measured_min": _scaled(corr.facilitation_time, 1 / 60),
            "avalanche_distance_um": float(np.mean(av.distances)) if av.distances else None,
            "mean_avalanche_size": av.mean_size, "mean_avalanche_size_null": av.null_mean_size,
            "avalanche_scale": av.exponential_scale,
            "avalanche_scale_null": av.null_exponential_scale,
            "n_avalanches": int(av.sizes.size), "max_avalanche_size":
            int(av.sizes.max()) if av.sizes.size else None,
        })
    except ConfigError as exc:
        notes.append(f"reorientation events: {exc}")
    rep["notes"] = notes
    return rep, objs


def analyze(data, window: float = 30.0 * 60.0, facilitation_time: float | None = None,
            seed: int = 0, plots_dir: str | os.PathLike | None = None) -> dict[str, Any]:
    """The report of :mod:`this module <verticalization.analysis.report>` (JSON-safe).

    Parameters
    ----------
    data : runs (paths, Trajectories, :class:`RunData`, or a list).
    window : averaging window [s] of the profiles, pressures and continuum fit
        (the last ``window`` of each run).
    facilitation_time : t_f [s] for the avalanches; default measured per group.
    seed : seed of the null models.
    plots_dir : if given, :func:`write_plots` draws every panel there.
    """
    runs = [r for r in as_runs(data) if r.n_frames]
    if not runs:
        raise ConfigError("no frames to analyse: every run given is empty")
    groups = group_runs(runs)
    reports, objects = [], []
    for g in groups:
        rep, objs = analyze_group(g, window, facilitation_time, seed)
        reports.append(rep)
        objects.append(objs)
    fit = None
    try:
        fit = ContinuumFit(duration=window).compute(runs)
        for rep, g in zip(reports, fit.groups):
            rep.update({
                "rho_t": g["rho_t"], "rho_t_count": g["rho_t_count"], "rho_0": g["rho_0"],
                "lambda_pN_um": g["lambda_pN_um"], "phi_int": g["phi_int"],
                "p_int_pN_per_um": g["p_int"], "p_t_pN_per_um": g["p_t"],
                "mu_per_um": g["mu_per_um"], "mu_isobaric_per_um": g["mu_isobaric_per_um"],
                "alpha_per_h": _scaled(g["alpha_per_s"], _H),
                "beta_per_h": _scaled(g["beta_per_s"], _H),
                "gamma_um2_per_h": _scaled(g["gamma_um2_per_s"], _H),
                "drag_per_cell_pN_s_per_um": g["drag_per_cell"],
                "continuum_regime": g["regime"],
                "c_continuum_slow_um_per_h": _scaled(g["c_slow_um_per_s"], _H),
                "c_continuum_wave_um_per_h": _scaled(g["c_wave_um_per_s"], _H),
            })
        fit_info = {"lambda_phi_pN_per_um": fit.lambda_phi, "lambda_phi_se": fit.lambda_phi_se,
                    "phi_0": fit.phi_0, "phi_0_se": fit.phi_0_se, "fit_points": fit.fit_points}
    except ConfigError as exc:
        fit_info = {"error": str(exc)}
    for rep in reports:
        for key in GROUP_KEYS:
            rep.setdefault(key, None)
    if plots_dir is not None:
        write_plots(objects, reports, fit, plots_dir)
    if len(reports) == 1:
        out = {**reports[0], "continuum_fit": fit_info}
    else:
        out = {"groups": reports, "continuum_fit": fit_info, "n_runs": len(runs)}
    return json_safe(out)


def _save(fig, path: Path) -> str:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=150)
    plt.close(fig)
    return str(path)


def write_plots(objects: list[dict[str, Any]], reports: list[dict[str, Any]],
                fit: ContinuumFit | None, directory: str | os.PathLike) -> list[str]:
    """Draw every panel as a PNG in ``directory``; returns the file names."""
    import matplotlib.pyplot as plt

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    files: list[str] = []
    many = len(objects) > 1

    def fig(w=4.2, h=3.4, n=1):
        f, axes = plt.subplots(1, n, figsize=(w * n, h), constrained_layout=True)
        return f, axes

    for objs, rep in zip(objects, reports):
        l0 = rep.get("l0_um")
        prefix = f"l0_{l0:g}um_" if many and l0 is not None and math.isfinite(l0) else ""
        tag = f"\nl0 = {l0:g} µm, {rep['n_runs']} run(s)" if l0 is not None and \
            math.isfinite(l0) else f"\n{rep['n_runs']} run(s)"
        simple = {
            "kymograph": lambda ax: objs["kymograph"].plot(ax),
            "orientation": lambda ax: objs["orientation"].plot(ax),
            "vertical_fraction": lambda ax: objs["verticalization"].plot(ax),
            "expansion": lambda ax: objs["expansion"].plot(ax),
            "profiles": lambda ax: objs["profiles"].plot(ax),
        }
        if "pressure_field" in objs:
            simple["pressure_radius"] = lambda ax: objs["pressure_field"].plot(ax)
        if "events" in objs:
            ev = objs["events"]
            simple["reorientation_pressure"] = lambda ax: ev.plot(ax, "pressure")
            simple["reorientation_torque"] = lambda ax: ev.plot(ax, "torque")
            simple["reorientation_lengths"] = lambda ax: ev.plot(ax, "lengths")
            simple["reorientation_division"] = lambda ax: ev.plot(ax, "division")
            simple["avalanche_sizes"] = lambda ax: objs["avalanches"].plot(ax)
            simple["avalanche_events"] = lambda ax: objs["avalanches"].plot_events(ev, ax)
        for name, draw in simple.items():
            f, ax = fig(4.6 if name in ("kymograph", "pressure_radius") else 4.2)
            draw(ax)
            f.suptitle(_TITLES.get(name, name.replace("_", " ")) + tag, fontsize=9)
            files.append(_save(f, out / f"{prefix}{name}.png"))
        if "pressure_length" in objs:
            f, axes = fig(n=2)
            objs["pressure_length"].plot(axes[0], "force")
            objs["pressure_length"].plot(axes[1], "pressure")
            f.suptitle("force per area and surface pressure, mixed interior (Suppl. Fig. 12)"
                       + tag, fontsize=9)
            files.append(_save(f, out / f"{prefix}pressure_length.png"))
        if "correlation" in objs:
            corr = objs["correlation"]
            f, axes = fig(4.0, 3.4, 3)
            corr.plot(axes[0], "data", colorbar=False)
            corr.plot(axes[1], "null")
            corr.plot_profile(axes[2])
            axes[2].set_xlim(0, 30)
            axes[0].set_xlim(0, 10)
            axes[1].set_xlim(0, 10)
            axes[0].set_ylim(0, 30)
            axes[1].set_ylim(0, 30)
            f.suptitle("pair correlations of reorientation events (Suppl. Fig. 8)" + tag,
                       fontsize=9)
            files.append(_save(f, out / f"{prefix}event_correlation.png"))
    if fit is not None:
        f, ax = fig()
        fit.plot(ax)
        f.suptitle("interior pressure versus footprint fraction (Suppl. Fig. 13a)", fontsize=9)
        files.append(_save(f, out / "continuum_fit.png"))
    if many:
        files.extend(_across_groups(reports, out))
        sets = [objs["events"] for objs in objects if "events" in objs]
        if sets:
            pooled = ReorientationEvents.combine(sets)
            for kind in ("pressure", "torque"):
                f, ax = fig(4.6)
                pooled.plot(ax, kind)
                panel = "a" if kind == "pressure" else "b"
                f.suptitle(f"reorientation {kind}, all runs (Fig. 2{panel})", fontsize=9)
                files.append(_save(f, out / f"reorientation_{kind}_all.png"))
    return files



def _across_groups(reports: list[dict[str, Any]], out: Path) -> list[str]:
    import matplotlib.pyplot as plt

    files = []
    l0 = np.array([r.get("l0_um") or math.nan for r in reports], dtype=float)
    get = (lambda key: np.array([math.nan if r.get(key) is None else r[key] for r in reports],
                                dtype=float))
    f, ax = plt.subplots(figsize=(4.2, 3.4), constrained_layout=True)
    ax.errorbar(l0, get("expansion_speed_um_per_h"), yerr=get("expansion_speed_sem"), fmt="o",
                color="k", capsize=3, label="agent-based model")
    ax.plot(l0, get("c_continuum_wave_um_per_h"), "--", color="k", lw=1.0,
            label="continuum, travelling wave")
    ax.plot(l0, get("c_continuum_slow_um_per_h"), ":", color="0.4", lw=1.0,
            label="continuum, eq. 2")
    ax.set_xlabel(r"initial cell cylinder length $\ell_0$ [µm]")
    ax.set_ylabel(r"expansion speed $c^*$ [µm/h]")
    ax.legend(fontsize=7, frameon=False)
    files.append(_save(f, out / "speed_vs_l0.png"))
    f, ax = plt.subplots(figsize=(4.2, 3.4), constrained_layout=True)
    ax.plot(l0, get("mean_reorientation_length_um"), "o-", color="#c8373d",
            label=r"$\langle\ell_r\rangle$")
    ax.plot(l0, get("mean_horizontal_length_um"), "o-", color="0.5", label=r"$\langle\ell\rangle$")
    ax.set_xlabel(r"initial cell cylinder length $\ell_0$ [µm]")
    ax.set_ylabel("cell cylinder length [µm]")
    ax.legend(fontsize=7, frameon=False)
    files.append(_save(f, out / "lengths_vs_l0.png"))
    f, ax = plt.subplots(figsize=(4.2, 3.4), constrained_layout=True)
    ax.plot(l0, get("mean_avalanche_size"), "o", color="#c8373d", label="model")
    ax.plot(l0, get("mean_avalanche_size_null"), "o", color="0.5", mfc="none",
            label="null model")
    ax.set_xlabel(r"initial cell cylinder length $\ell_0$ [µm]")
    ax.set_ylabel(r"mean avalanche size $\langle N\rangle$")
    ax.legend(fontsize=7, frameon=False)
    files.append(_save(f, out / "avalanche_vs_l0.png"))
    return files
