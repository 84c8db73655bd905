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

from ..errors import ConfigError, TrajectoryError
from .avalanches import Avalanches, EventCorrelation
from .continuum_fit import ContinuumFit
from .base import check_positive, mean_sem
from .data import RunData, as_runs, duplicate_runs, group_labels, group_runs
from .expansion import ExpansionSpeed
from .kymograph import VerticalityKymograph
from .orientation import OrientationDistribution, Verticalization
from .pressure import PressureField, PressureVsLength
from .profiles import RadialProfiles
from .reorientation import ReorientationEvents
from .structure import ColonyStructure, OrientationProfile

__all__ = ["analyze", "analyze_group", "write_plots", "GROUP_KEYS", "json_safe"]

#: Keys every group report has (None where not measurable).
GROUP_KEYS = (
    "l0_um", "n_runs", "onset_time_min", "onset_time_sem_min", "expansion_speed_um_per_h",
    "expansion_speed_sem", "mean_horizontal_length_um", "mean_reorientation_length_um",
    "n_events", "share_events_after_division", "mean_avalanche_size",
    "mean_avalanche_size_null", "avalanche_scale", "avalanche_scale_null",
    "facilitation_time_min", "facilitation_time_status", "rho_t", "xi", "beta_per_h",
    "label",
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
    "avalanche_vs_tf": "avalanche sizes against the facilitation time t_f (Fig. 2d, Suppl. Fig. 9)",
    "aspect_ratio": "aspect ratio against volume (Fig. 4c; full 3D)",
    "orientation_height": "P(|n_z|) against height, last frame (full 3D)",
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


#: t_f [s] of the table of avalanche statistics against the facilitation time.
TF_TABLE = (30.0, 60.0, 120.0, 180.0, 300.0)


def analyze_group(runs: list[RunData], window: float = 30.0 * 60.0,
                  facilitation_time: float | None = None, seed: int = 0,
                  event_bin: float = 60.0, tf_table=TF_TABLE, label: str | None = None,
                  orientation_time: float | None = None
                  ) -> tuple[dict[str, Any], dict[str, Any]]:
    """Report and analysis objects of one group of replicate runs.

    ``facilitation_time`` [s] fixes t_f (status "given"); ``event_bin`` [s] is the Δt
    bin of the pictures of P(Δr, Δt) (t_f does not use bins); ``tf_table`` the t_f [s]
    of the avalanche table; ``orientation_time`` [s] the time of P(|n_z|) (default
    the last frame of each run).
    """
    notes: list[str] = []
    objs: dict[str, Any] = {}
    run0 = runs[0]
    imported = [r.source_label for r in runs if r.imported]
    rep: dict[str, Any] = {
        "label": label or (f"l0 = {run0.l0:g} µm" if math.isfinite(run0.l0) else "runs"),
        "source": "imported" if imported else "engine",
        "imported_from": imported or None,
        "l0_um": run0.l0, "n_runs": len(runs),
        "paths": [r.name for r in runs], "seeds": [r.seed for r in runs],
        "t_end_min": [float(r.times[-1]) / 60.0 if r.n_frames else None for r in runs],
        "n_cells_final": [int(r.frame(-1)["position"].shape[0]) if r.n_frames else 0
                          for r in runs],
        "division_length_um": run0.division_length,
    }
    if imported:
        notes.append("imported data: only what the source had is reported (no l0, seed, "
                     "doubling time or contact law; no engine event tables)")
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
    objs["orientation"] = OrientationDistribution(time=orientation_time).compute(runs)
    rep["orientation_time_min"] = float(np.mean(objs["orientation"].frame_times)) / 60.0
    w_mean, w_sem, _ = mean_sem(objs["orientation"].vertical_peak_widths)
    rep.update({"vertical_peak_width": w_mean, "vertical_peak_width_sem": w_sem,
                "vertical_fraction_at_orientation_time":
                objs["orientation"].vertical_fraction})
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
    if _three_dimensional(runs):
        rep["structure"] = _structure_report(runs, objs, exp.basal_radii)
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
            "reorientation_length_edges_um": ev.length_edges,
            "reorientation_counts_by_length": np.histogram(ev.lengths, ev.length_edges)[0],
            "mean_pressure_by_length_pN_per_um": ev.mean_pressure_by_length,
            "mean_log10_torque_by_length": ev.mean_log_torque_by_length,
        })
        if run0.params is not None and ev.n_events:
            from .event_traces import threshold_ratio

            tr = threshold_ratio(ev.lengths, ev.pressures, ev.time_since_birth, run0.params,
                                 min_age=ev.division_window)
            rep["p_r_over_p_t"] = {k: {"mean": tr[k]["mean"], "sem": tr[k]["mean_sem"],
                                       "n": tr[k]["n"]} for k in ("all", "old", "young")}
            rep["p_r_over_p_t_by_length"] = {
                "edges_um": tr["edges"], **{f"{k}_ratio": tr[k]["ratio"] for k in
                                            ("all", "old", "young")},
                **{f"{k}_sem": tr[k]["sem"] for k in ("all", "old", "young")},
                **{f"{k}_count": tr[k]["count"] for k in ("all", "old", "young")},
                "old_means": f"t_r - t_birth >= {ev.division_window / 60.0:g} min"}
        corr = EventCorrelation(seed=seed, dt_bin=event_bin).compute(ev)
        objs["correlation"] = corr
        fit = corr.facilitation
        if facilitation_time is not None:
            tf, status = float(facilitation_time), "given"
        else:
            tf, status = corr.facilitation_time, fit.status
        rep.update({
            "facilitation_time_min": _scaled(tf, 1 / 60),
            "facilitation_time_status": status,
            "facilitation_time_sem_min": _scaled(corr.facilitation_time_se, 1 / 60)
            if status == "measured" else None,
            "facilitation_time_measured_min": _scaled(corr.facilitation_time, 1 / 60),
            "facilitation_time_measured_sem_min": _scaled(corr.facilitation_time_se, 1 / 60),
            "facilitation_time_reason": fit.reason,
            "facilitation_fit": {**fit.as_dict(), "tau_fit_min": _scaled(fit.tau_fit, 1 / 60),
                                 "t_max_min": fit.t_max / 60.0},
            "event_bin_min": event_bin / 60.0,
            "n_near_pairs_tied": fit.n_ties, "tied_sister_share": fit.sister_share,
        })
        from .facilitation import measure_facilitation

        nosis = measure_facilitation(ev.event_sets, t_max=corr.t_max, n_null=corr.n_null,
                                     seed=seed + 7, exclude_sisters=True)
        rep["facilitation_fit_without_sisters"] = {**nosis.as_dict(),
                                                   "tau_min": _scaled(nosis.tau, 1 / 60),
                                                   "tau_se_min": _scaled(nosis.tau_se, 1 / 60)}
        if status == "unresolved":
            notes.append(f"facilitation time unresolved: {fit.reason}; the avalanche "
                         "numbers are given against t_f in 'avalanche_table' only (fix t_f "
                         "with --facilitation-time)")
        table = []
        for t_tab in tf_table:
            a = Avalanches(facilitation_time=t_tab, seed=seed).compute(ev)
            table.append({"t_f_min": t_tab / 60.0, "mean_size": a.mean_size,
                          "mean_size_null": a.null_mean_size,
                          "scale": a.exponential_scale, "scale_null": a.null_exponential_scale,
                          "n_avalanches": int(a.sizes.size)})
        rep["avalanche_table"] = table
        if math.isfinite(tf):
            av = Avalanches(facilitation_time=tf, seed=seed).compute(ev)
            objs["avalanches"] = av
            rep.update({
                "avalanche_distance_um": float(np.mean(av.distances)) if av.distances
                else None,
                "mean_avalanche_size": av.mean_size,
                "mean_avalanche_size_null": av.null_mean_size,
                "avalanche_scale": av.exponential_scale,
                "avalanche_scale_null": av.null_exponential_scale,
                "n_avalanches": int(av.sizes.size), "max_avalanche_size":
                int(av.sizes.max()) if av.sizes.size else None,
            })
    except ConfigError as exc:
        notes.append(f"reorientation events: {exc}")
    if not imported:  # the engine's recorded traces and contact records (Suppl. Figs. 5, 6)
        from .event_traces import recorded_report

        try:
            part, more = recorded_report([r.name for r in runs], rep["label"], seed)
            rep["recorded_events"] = part
            objs.update(more)
        except (ConfigError, TrajectoryError) as exc:
            notes.append(f"event traces: {exc}")
    rep["notes"] = notes
    return rep, objs


def analyze(data, window: float = 30.0 * 60.0, facilitation_time: float | None = None,
            seed: int = 0, plots_dir: str | os.PathLike | None = None,
            event_bin: float = 60.0, overwrite: bool = False,
            warn=None, orientation_time: float | None = None) -> dict[str, Any]:
    """The report of :mod:`this module <verticalization.analysis.report>` (JSON-safe).

    Parameters
    ----------
    data : runs (paths, Trajectories, :class:`RunData`, or a list).
    window : averaging window [s] of the profiles, pressures and continuum fit
        (the last ``window`` of each run).
    facilitation_time : t_f [s] for the avalanches; default measured per group.
    seed : seed of the null models.
    plots_dir : if given, :func:`write_plots` draws every panel there.
    event_bin : Δt bin [s] of the pictures of P(Δr, Δt).
    overwrite : let :func:`write_plots` replace existing files.
    warn : callable taking one line (default: print to stderr) for duplicates and
        unphysical fits; the lines are also in the report's ``notes``.
    orientation_time : time [s] of P(|n_z|); default the last frame of each run.
    """
    import sys

    warn = warn or (lambda line: print(f"warning: {line}", file=sys.stderr))
    check_positive("event_bin", event_bin, "s")
    runs = [r for r in as_runs(data) if r.n_frames]
    if not runs:
        raise ConfigError("no frames to analyse: every run given is empty")
    global_notes: list[str] = []
    dups = duplicate_runs(runs)
    for kept, dup in dups:
        line = (f"{dup.name} is the same run as {kept.name} (same parameters and seed "
                f"{kept.seed}, or the same imported source): dropped, not pooled as a replicate")
        warn(line)
        global_notes.append(line)
    dropped = {id(d) for _, d in dups}
    runs = [r for r in runs if id(r) not in dropped]
    groups = group_runs(runs)
    labels = group_labels(groups)
    if plots_dir is not None and not overwrite:
        clash = [str(p) for p in plot_paths(labels, plots_dir) if p.exists()]
        if clash:
            raise ConfigError(f"--plots {plots_dir}: {len(clash)} file(s) exist already "
                              f"(e.g. {clash[0]}); choose another directory or pass --overwrite")
    reports, objects = [], []
    for g, label in zip(groups, labels):
        rep, objs = analyze_group(g, window, facilitation_time, seed, event_bin, label=label,
                                  orientation_time=orientation_time)
        reports.append(rep)
        objects.append(objs)
    fit = None
    try:
        fit = ContinuumFit(duration=window).compute(runs)
        for rep, g in zip(reports, fit.groups):
            rep.update(continuum_keys(g))
        fit_info = fit.summary()
        for line in fit.notes:
            warn(f"continuum fit: {line}")
    except ConfigError as exc:
        fit_info = {"error": str(exc)}
    for rep in reports:
        for key in GROUP_KEYS:
            rep.setdefault(key, None)
    if plots_dir is not None:
        write_plots(objects, reports, fit, plots_dir, labels=labels, overwrite=overwrite)
    global_notes += [f"continuum fit: {line}" for line in fit_info.get("notes", [])]
    if len(reports) == 1:
        out = {**reports[0], "continuum_fit": fit_info}
        out["notes"] = global_notes + out["notes"]
    else:
        out = {"groups": reports, "continuum_fit": fit_info, "n_runs": len(runs),
               "notes": global_notes}
    return json_safe(out)


def continuum_keys(g: dict[str, Any]) -> dict[str, Any]:
    """The continuum-fit entries of a group report (rates per hour, speeds µm/h)."""
    out = {
        "rho_t": g["rho_t"], "rho_t_count": g["rho_t_count"],
        "rho_t_pressure": g.get("rho_t_pressure"), "rho_0": g["rho_0"],
        "lambda_pN_um": g["lambda_pN_um"], "phi_int": g["phi_int"],
        "p_int_pN_per_um": g["p_int"], "p_t_pN_per_um": g["p_t"],
        "mu_per_um": g["mu_per_um"], "mu_isobaric_per_um": g["mu_isobaric_per_um"],
        "alpha_per_h": _scaled(g["alpha_per_s"], _H),
        "alpha_volume_per_h": _scaled(g.get("alpha_volume_per_s", math.nan), _H),
        "beta_per_h": _scaled(g["beta_per_s"], _H),
        "gamma_um2_per_h": _scaled(g["gamma_um2_per_s"], _H),
        "drag_per_cell_pN_s_per_um": g["drag_per_cell"],
        "friction_per_area_pN_s_per_um3": g.get("friction_per_area_pN_s_per_um3"),
        "horizontal_footprint_um2": g.get("horizontal_footprint_um2"),
        "phi_t": g.get("phi_t"), "phi_t_pressure": g.get("phi_t_pressure"),
        "continuum_regime": g["regime"],
        "c_continuum_slow_um_per_h": _scaled(g["c_slow_um_per_s"], _H),
        "c_continuum_wave_um_per_h": _scaled(g["c_wave_um_per_s"], _H),
        "c_measured_um_per_h": _scaled(g["c_measured_um_per_s"], _H),
        "c_measured_sem_um_per_h": _scaled(g["c_measured_sem_um_per_s"], _H),
    }
    for key in ("c_slow", "c_slow_pressure", "c_wave", "c_wave_pressure"):
        for suffix in ("", "_se", "_lo", "_hi"):
            k = f"{key}{suffix}_um_per_s"
            if k in g:
                out[f"continuum_{key}{suffix}_um_per_h"] = _scaled(g[k], _H)
        if f"{key}_void_share" in g:
            out[f"continuum_{key}_void_share"] = g[f"{key}_void_share"]
    return out


def _slug(label: str) -> str:
    """A file-name prefix from a group label: ``"l0 = 1 µm, eta1 = 1e+05"`` ->
    ``"l0_1um_eta1_1e+05"``."""
    import re

    s = label.replace(" µm", "um").replace("µ", "u")
    s = re.sub(r"\s*=\s*", "_", s)
    s = re.sub(r"[^A-Za-z0-9_.+-]+", "_", s).strip("_")
    return s or "runs"


#: Panels drawn per group and across groups (file stems).
GROUP_PANELS = ("kymograph", "orientation", "vertical_fraction", "expansion", "profiles",
                "pressure_radius", "reorientation_pressure", "reorientation_torque",
                "reorientation_lengths", "reorientation_division", "avalanche_sizes",
                "avalanche_events", "avalanche_vs_tf", "pressure_length", "event_correlation",
                "aspect_ratio", "orientation_height")
ACROSS_PANELS = ("continuum_fit", "speed_vs_l0", "lengths_vs_l0", "avalanche_vs_l0",
                 "reorientation_pressure_all", "reorientation_torque_all")


def group_prefixes(labels: list[str]) -> list[str]:
    """File-name prefixes of the groups: '' for one group, else unique slugs + '_'."""
    if len(labels) <= 1:
        return [""]
    out, seen = [], set()
    for k, lab in enumerate(labels):
        p = _slug(lab)
        while p in seen:
            p = f"{p}_{k}"
        seen.add(p)
        out.append(p + "_")
    return out


def _three_dimensional(runs: list[RunData]) -> bool:
    """Runs of the full-3D model (or imaged ones) on a plane: the structure analyses apply."""
    return all(r.substrate.kind == "plane" and not (r.params is not None and r.params.quasi_3d)
               for r in runs)


def _structure_report(runs: list[RunData], objs: dict[str, Any], basal_radii
                      ) -> dict[str, Any]:
    """Height, volume, layers and aspect ratio at each run's last frame (Fig. 4c);
    ``basal_radii``: those of the group's expansion analysis (the same surface cells)."""
    st = ColonyStructure().compute(runs, basal_radii=basal_radii)
    objs["structure"] = st
    objs["orientation_height"] = OrientationProfile(axis="height").compute(runs)

    def last(values):
        return [float(v[-1]) if v.size else None for v in values]

    out = {"definition": "top height = highest point of any cell; V = volume of the union "
                         "of the cells (columns of spacing R/4); fit height = 3V/(2 R_B^2) "
                         "(Fig. 4c as printed); layers = cells a vertical line passes "
                         "through (max and mean over covered columns)",
           "t_min": [float(t[-1]) / 60.0 if t.size else None for t in st.times],
           "top_height_um": last(st.top_height), "union_volume_um3": last(st.union_volume),
           "cell_volume_sum_um3": last(st.cell_volume_sum),
           "basal_radius_um": last(st.basal_radius), "fit_height_um": last(st.fit_height),
           "aspect_ratio": last(st.aspect_ratio), "fit_aspect_ratio": last(st.fit_aspect_ratio),
           "layers_max": last(st.layers_max), "layers_mean": last(st.layers_mean)}
    for key in ("aspect_ratio", "fit_aspect_ratio", "layers_mean", "top_height_um"):
        m, e, _ = mean_sem([v for v in out[key] if v is not None])
        out[f"{key}_mean"], out[f"{key}_sem"] = m, e
    return out


def plot_paths(labels: list[str], directory) -> list[Path]:
    """Every file :func:`write_plots` may write for groups with these labels."""
    d = Path(directory)
    paths = [d / f"{pre}{name}.png" for pre in group_prefixes(labels) for name in GROUP_PANELS]
    return paths + [d / f"{name}.png" for name in ACROSS_PANELS]


def _save(fig, path: Path) -> str:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=150)
    plt.close(fig)
    return str(path)


def write_plots(objects: list[dict[str, Any]], reports: list[dict[str, Any]],
                fit: ContinuumFit | None, directory: str | os.PathLike,
                labels: list[str] | None = None, overwrite: bool = False) -> list[str]:
    """Draw every panel as a PNG in ``directory``; returns the file names.

    File names: ``<panel>.png`` for one group, ``<group slug>_<panel>.png`` for
    several (the slug of the group's label, unique per group), and the panels across
    groups without prefix.  An existing file is never replaced unless ``overwrite``:
    ConfigError before anything is drawn.
    """
    import matplotlib.pyplot as plt

    out = Path(directory)
    labels = labels or [r.get("label") or f"group {k + 1}" for k, r in enumerate(reports)]
    if not overwrite:
        clash = [str(p) for p in plot_paths(labels, out) if p.exists()]
        if clash:
            raise ConfigError(f"{len(clash)} plot file(s) exist already in {out} (e.g. "
                              f"{clash[0]}); choose another directory or pass overwrite=True "
                              "(--overwrite)")
    out.mkdir(parents=True, exist_ok=True)
    files: list[str] = []
    many = len(objects) > 1

    def fig(w=4.2, h=3.4, n=1):
        f, axes = plt.subplots(1, n, figsize=(w * n, h), constrained_layout=True)
        return f, axes

    for objs, rep, label, prefix in zip(objects, reports, labels, group_prefixes(labels)):
        tag = f"\n{label}, {rep['n_runs']} run(s)"
        orient = objs["orientation"]
        t_or = float(np.mean(orient.frame_times)) / 60.0 if len(orient.frame_times) else math.nan
        titles = dict(_TITLES)
        titles["orientation"] = (f"orientation distribution at t = {t_or:.0f} min "
                                 f"({'last frame' if orient.time is None else 'chosen time'}; "
                                 "Fig. 1 insets)")
        simple = {
            "kymograph": lambda ax: objs["kymograph"].plot(ax),
            "orientation": lambda ax: orient.plot(ax),
            "vertical_fraction": lambda ax: objs["verticalization"].plot(ax),
            "expansion": lambda ax: objs["expansion"].plot(ax),
            "profiles": lambda ax: objs["profiles"].plot(ax),
        }
        if "pressure_field" in objs:
            simple["pressure_radius"] = lambda ax: objs["pressure_field"].plot(ax)
        if "structure" in objs:
            simple["aspect_ratio"] = lambda ax: objs["structure"].plot(
                ax, labels=[f"seed {s}" if s is not None else os.path.basename(str(p))
                            for s, p in zip(rep["seeds"], rep["paths"])])
            simple["orientation_height"] = lambda ax: objs["orientation_height"].plot(ax)
        if "events" in objs:
            ev = objs["events"]
            simple["reorientation_pressure"] = lambda ax: ev.plot(ax, "pressure")
            simple["reorientation_torque"] = lambda ax: ev.plot(ax, "torque")
            simple["reorientation_lengths"] = lambda ax: ev.plot(ax, "lengths")
            simple["reorientation_division"] = lambda ax: ev.plot(ax, "division")
            if "avalanches" in objs:
                simple["avalanche_sizes"] = lambda ax: objs["avalanches"].plot(ax)
                simple["avalanche_events"] = lambda ax: objs["avalanches"].plot_events(ev, ax)
            if rep.get("avalanche_table"):
                simple["avalanche_vs_tf"] = lambda ax: _plot_avalanche_table(ax, rep)
        for name, draw in simple.items():
            f, ax = fig(4.6 if name in ("kymograph", "pressure_radius") else 4.2)
            draw(ax)
            f.suptitle(titles.get(name, name.replace("_", " ")) + tag, fontsize=9)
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
            f, axes = plt.subplots(1, 3, figsize=(13.0, 3.6), constrained_layout=True,
                                   gridspec_kw={"width_ratios": [1.0, 1.25, 1.1]})
            f.get_layout_engine().set(wspace=0.08)
            corr.plot(axes[0], "data", colorbar=False)
            corr.plot(axes[1], "null")
            corr.plot_profile(axes[2])
            axes[2].set_xlim(0, 30)
            for ax in axes[:2]:
                ax.set_xlim(0, 10)
                ax.set_ylim(0, 30)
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


def _plot_avalanche_table(ax, rep: dict[str, Any]):
    """Mean avalanche size and exponential scale against t_f (data red, null black)."""
    tab = rep["avalanche_table"]
    t = [row["t_f_min"] for row in tab]
    num = (lambda key: [math.nan if row[key] is None else row[key] for row in tab])
    ax.plot(t, num("mean_size"), "o-", color="#c8373d", label=r"$\langle N\rangle$, events")
    ax.plot(t, num("mean_size_null"), "o-", color="k", mfc="none",
            label=r"$\langle N\rangle$, null model")
    ax.plot(t, num("scale"), "s--", color="#c8373d", ms=4, label="scale of P(N), events")
    ax.plot(t, num("scale_null"), "s--", color="k", ms=4, mfc="none",
            label="scale of P(N), null model")
    tf = rep.get("facilitation_time_min")
    if tf is not None and math.isfinite(tf):
        ax.axvline(tf, color="0.5", ls=":", lw=1.0,
                   label=f"t_f used = {tf:.2f} min ({rep.get('facilitation_time_status')})")
    ax.set_xlabel(r"facilitation time $t_f$ [min]")
    ax.set_ylabel("cells")
    ax.legend(fontsize=6.5, frameon=False)
    return ax


def _across_groups(reports: list[dict[str, Any]], out: Path) -> list[str]:
    import matplotlib.pyplot as plt

    files = []
    l0 = np.array([math.nan if r.get("l0_um") is None else r["l0_um"] for r in reports],
                  dtype=float)
    get = (lambda key: np.array([math.nan if r.get(key) is None else r[key] for r in reports],
                                dtype=float))
    order = np.argsort(l0)

    def draw(ax, key, style, label, **kw):
        y = get(key)
        if np.isfinite(y).any():
            ax.plot(l0[order], y[order], style, label=label, **kw)

    f, ax = plt.subplots(figsize=(4.2, 3.4), constrained_layout=True)
    ax.errorbar(l0, get("expansion_speed_um_per_h"), yerr=get("expansion_speed_sem"), fmt="o",
                color="k", capsize=3, label="agent-based model (± SEM)")
    slow, slow_se = get("continuum_c_slow_um_per_h"), get("continuum_c_slow_se_um_per_h")
    if np.isfinite(slow).any():
        ax.errorbar(l0 + 0.03, slow, yerr=slow_se, fmt="s", color="0.45", ms=4, capsize=2,
                    label="continuum, eq. 2 (± bootstrap SE)")
    wave, wave_se = get("c_continuum_wave_um_per_h"), get("continuum_c_wave_se_um_per_h")
    if np.isfinite(wave).any():
        ax.plot(l0[order] - 0.03, wave[order], "--", color="k", lw=1.0)
        ax.errorbar(l0 - 0.03, wave, yerr=wave_se, fmt="D", color="k", mfc="none", ms=4,
                    capsize=2, label="continuum, travelling wave (± bootstrap SE)")
    ax.set_xlabel(r"initial cell cylinder length $\ell_0$ [µm]")
    ax.set_ylabel(r"expansion speed $c^*$ [µm/h]")
    ax.set_title("expansion speed against l0 (Fig. 4b)", fontsize=9)
    ax.legend(fontsize=7, frameon=False)
    files.append(_save(f, out / "speed_vs_l0.png"))
    f, ax = plt.subplots(figsize=(4.2, 3.4), constrained_layout=True)
    draw(ax, "mean_reorientation_length_um", "o-", r"$\langle\ell_r\rangle$",
         color="#c8373d")
    draw(ax, "mean_horizontal_length_um", "o-", r"$\langle\ell\rangle$", color="0.5")
    ax.set_xlabel(r"initial cell cylinder length $\ell_0$ [µm]")
    ax.set_ylabel("cell cylinder length [µm]")
    ax.set_title("reorientation and horizontal lengths (Fig. 2c)", fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, frameon=False)
    files.append(_save(f, out / "lengths_vs_l0.png"))
    f, ax = plt.subplots(figsize=(4.2, 3.4), constrained_layout=True)
    draw(ax, "mean_avalanche_size", "o", "model", color="#c8373d")
    draw(ax, "mean_avalanche_size_null", "o", "null model", color="0.5", mfc="none")
    tfs = sorted({(r.get("facilitation_time_status"), r.get("facilitation_time_min"))
                  for r in reports}, key=str)
    what = ", ".join(f"{st}" + (f" {t:.2f} min" if t is not None else "") for st, t in tfs)
    ax.set_xlabel(r"initial cell cylinder length $\ell_0$ [µm]")
    ax.set_ylabel(r"mean avalanche size $\langle N\rangle$")
    ax.set_title(f"mean avalanche size (Fig. 2d)\nt_f: {what}", fontsize=8)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, frameon=False)
    else:
        ax.text(0.5, 0.5, "t_f unresolved in every group:\nsee avalanche_vs_tf.png",
                transform=ax.transAxes, ha="center", va="center", fontsize=8)
    files.append(_save(f, out / "avalanche_vs_l0.png"))
    return files
