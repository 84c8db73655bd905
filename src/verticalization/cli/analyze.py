"""``verticalization analyze RUN.h5 [MORE.h5 ...]``: every observable of the paper.

Runs with equal parameters (any seed) are replicates and are averaged; runs
of different parameters (e.g. several l0) are reported per group, with the
continuum-model fit across the groups.  See
:mod:`verticalization.analysis.report` and ``docs/analysis.md``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import click

from ..units import parse_duration
from ._common import OneLineCommand

#: Rows of the human-readable table: (key, label, format).
_ROWS = (
    ("n_runs", "runs", "d"),
    ("onset_time_min", "onset of verticalization [min]", ".0f"),
    ("expansion_speed_um_per_h", "expansion speed c* [µm/h]", ".2f"),
    ("expansion_speed_sem", "  ± (SEM over runs) [µm/h]", ".2f"),
    ("mean_horizontal_length_um", "mean horizontal length <l> [µm]", ".2f"),
    ("mean_reorientation_length_um", "mean reorientation length <l_r> [µm]", ".2f"),
    ("n_events", "reorientation events", "d"),
    ("share_events_after_division", "share within 5 min of birth", ".2f"),
    ("facilitation_time_min", "facilitation time t_f [min]", ".2f"),
    ("facilitation_time_sem_min", "  ± (standard error) [min]", ".2f"),
    ("facilitation_time_status", "  status", "s"),
    ("n_near_pairs_tied", "  near pairs tied at Δt = 0", "d"),
    ("tied_sister_share", "  share of ties that are sisters", ".2f"),
    ("mean_avalanche_size", "mean avalanche size <N>", ".2f"),
    ("mean_avalanche_size_null", "  null model", ".2f"),
    ("avalanche_scale", "exponential scale of P(N) [cells]", ".2f"),
    ("avalanche_scale_null", "  null model", ".2f"),
    ("xi", "footprint ratio xi", ".3f"),
    ("rho_t", "threshold density rho_t [1/µm²]", ".3f"),
    ("rho_0", "close packing rho_0 [1/µm²]", ".3f"),
    ("beta_per_h", "verticalization rate beta [1/h]", ".2f"),
    ("c_continuum_slow_um_per_h", "continuum c*, eq. 2 [µm/h]", ".2f"),
    ("continuum_c_slow_se_um_per_h", "  ± (bootstrap SE) [µm/h]", ".2f"),
    ("c_continuum_wave_um_per_h", "continuum c*, travelling wave [µm/h]", ".2f"),
    ("continuum_c_slow_pressure_um_per_h", "continuum c*, eq. 2, rho_t from p_t [µm/h]",
     ".2f"),
    ("continuum_c_slow_pressure_se_um_per_h", "  ± (bootstrap SE) [µm/h]", ".2f"),
)


def _fmt(value, spec: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if spec == "s":
        return str(value)
    return format(value, spec)


def _table(report: dict) -> str:
    groups = report["groups"] if "groups" in report else [report]
    heads = [f"group {k + 1}" for k in range(len(groups))]
    width = max(len(label) for _, label, _ in _ROWS) + 2
    lines = [f"group {k + 1}: {g.get('label') or 'runs'}" for k, g in enumerate(groups)]
    for g in groups:
        for src in g.get("imported_from") or []:
            lines.append(f"  {src}")
    lines.append(" " * width + "".join(f"{h:>16}" for h in heads))
    for key, label, spec in _ROWS:
        lines.append(f"{label:<{width}}" + "".join(f"{_fmt(g.get(key), spec):>16}"
                                                   for g in groups))
    tables = [g.get("avalanche_table") or [] for g in groups]
    if any(tables):
        lines.append("avalanches against t_f: <N> (null) / scale (null)")
        for k, row0 in enumerate(tables[0] if tables[0] else []):
            cells = []
            for tab in tables:
                r = tab[k] if k < len(tab) else {}
                cells.append(f"{_fmt(r.get('mean_size'), '.2f')} ({_fmt(r.get('mean_size_null'), '.2f')})"
                             f" / {_fmt(r.get('scale'), '.2f')} ({_fmt(r.get('scale_null'), '.2f')})")
            lines.append(f"  t_f = {row0['t_f_min']:g} min".ljust(width)
                         + "".join(f"{c:>28}" for c in cells))
    for note in report.get("notes", []) if "groups" in report else []:
        lines.append(f"note: {note}")
    for k, g in enumerate(groups):
        for note in g.get("notes", []):
            lines.append(f"note (group {k + 1}): {note}")
    fit = report.get("continuum_fit", {})
    if "lambda_phi_pN_per_um" in fit:
        lines.append(f"continuum fit ({fit['fit_points']}): p_int = lambda_phi (phi_int - phi_0), "
                     f"lambda_phi = {_fmt(fit['lambda_phi_pN_per_um'], '.1f')} pN/µm, "
                     f"phi_0 = {_fmt(fit['phi_0'], '.3f')}")
    for note in fit.get("notes", []):
        lines.append(f"note (continuum fit): {note}")
    return "\n".join(lines)


@click.command("analyze", cls=OneLineCommand)
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print the full report as JSON.")
@click.option("--plots", "plots_dir", type=click.Path(file_okay=False, path_type=Path),
              default=None, help="Write every panel as a PNG into this directory.")
@click.option("--window", default="30min", show_default=True,
              help="Averaging window at the end of each run (profiles, pressures, fit).")
@click.option("--facilitation-time", "facilitation_time", default=None,
              help="Use this t_f for the avalanches (e.g. 1min) instead of the measured one.")
@click.option("--event-bin", "event_bin", default="1min", show_default=True,
              help="Δt bin of the pictures of P(Δr, Δt) (t_f itself is fitted without bins).")
@click.option("--orientation-time", "orientation_time", default=None,
              help="Time of the P(|n_z|) panel (e.g. 300min); default the last frame.")
@click.option("--overwrite", is_flag=True, help="Replace existing plot files in --plots DIR.")
@click.option("--seed", type=int, default=0, show_default=True,
              help="Seed of the null models' random rotations.")
def command(paths, as_json, plots_dir, window, facilitation_time, event_bin,
            orientation_time, overwrite, seed) -> None:
    """Measure the paper's observables on the trajectory files PATHS (or sweep directories)."""
    import matplotlib

    matplotlib.use("Agg")
    from ..analysis.data import RunData
    from ..analysis.report import analyze

    window_s = parse_duration(window, "--window")
    tf = None if facilitation_time is None else parse_duration(facilitation_time,
                                                               "--facilitation-time")
    bin_s = parse_duration(event_bin, "--event-bin")
    t_or = None if orientation_time is None else parse_duration(orientation_time,
                                                                "--orientation-time")
    from ..sweeps import is_sweep_dir, trajectories  # a sweep directory: its finished runs

    paths = [t for p in paths for t in (trajectories(p) if is_sweep_dir(p) else [p])]
    runs = [RunData.from_trajectory(p) for p in paths]
    if plots_dir is not None:
        from ._common import check_output_dir

        check_output_dir(plots_dir, "plot directory")
    report = analyze(runs, window=window_s, facilitation_time=tf, seed=seed,
                     plots_dir=plots_dir, event_bin=bin_s, overwrite=overwrite,
                     orientation_time=t_or,
                     warn=lambda line: click.echo(f"warning: {line}", err=True))
    if as_json:
        click.echo(json.dumps(report, indent=2, allow_nan=False))
    else:
        click.echo(_table(report))
        if plots_dir is not None:
            click.echo(f"plots written to {plots_dir}")
