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
    ("mean_avalanche_size", "mean avalanche size <N>", ".2f"),
    ("mean_avalanche_size_null", "  null model", ".2f"),
    ("avalanche_scale", "exponential scale of P(N) [cells]", ".2f"),
    ("avalanche_scale_null", "  null model", ".2f"),
    ("xi", "footprint ratio xi", ".3f"),
    ("rho_t", "threshold density rho_t [1/µm²]", ".3f"),
    ("rho_0", "close packing rho_0 [1/µm²]", ".3f"),
    ("beta_per_h", "verticalization rate beta [1/h]", ".2f"),
    ("c_continuum_slow_um_per_h", "continuum c*, eq. 2 [µm/h]", ".2f"),
    ("c_continuum_wave_um_per_h", "continuum c*, travelling wave [µm/h]", ".2f"),
)


def _fmt(value, spec: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec)


def _table(report: dict) -> str:
    groups = report["groups"] if "groups" in report else [report]
    heads = [f"l0 = {g['l0_um']:g} µm" if g.get("l0_um") is not None else "runs" for g in groups]
    width = max(len(label) for _, label, _ in _ROWS) + 2
    lines = [" " * width + "".join(f"{h:>16}" for h in heads)]
    for key, label, spec in _ROWS:
        lines.append(f"{label:<{width}}" + "".join(f"{_fmt(g.get(key), spec):>16}"
                                                   for g in groups))
    for g in groups:
        for note in g.get("notes", []):
            lines.append(f"note ({g.get('l0_um')}): {note}")
    fit = report.get("continuum_fit", {})
    if "lambda_phi_pN_per_um" in fit:
        lines.append(f"continuum fit ({fit['fit_points']}): p_int = lambda_phi (phi_int - phi_0), "
                     f"lambda_phi = {_fmt(fit['lambda_phi_pN_per_um'], '.1f')} pN/µm, "
                     f"phi_0 = {_fmt(fit['phi_0'], '.3f')}")
    return "\n".join(lines)


@click.command("analyze")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print the full report as JSON.")
@click.option("--plots", "plots_dir", type=click.Path(file_okay=False, path_type=Path),
              default=None, help="Write every panel as a PNG into this directory.")
@click.option("--window", default="30min", show_default=True,
              help="Averaging window at the end of each run (profiles, pressures, fit).")
@click.option("--facilitation-time", "facilitation_time", default=None,
              help="Use this t_f for the avalanches (e.g. 1min) instead of the measured one.")
@click.option("--seed", type=int, default=0, show_default=True,
              help="Seed of the null models' random rotations.")
def command(paths, as_json, plots_dir, window, facilitation_time, seed) -> None:
    """Measure the paper's observables on the trajectory files PATHS."""
    import matplotlib

    matplotlib.use("Agg")
    from ..analysis.data import RunData
    from ..analysis.report import analyze

    window_s = parse_duration(window, "--window")
    tf = None if facilitation_time is None else parse_duration(facilitation_time,
                                                               "--facilitation-time")
    runs = [RunData.from_trajectory(p) for p in paths]
    if plots_dir is not None:
        from ._common import check_output_dir

        check_output_dir(plots_dir, "plot directory")
    report = analyze(runs, window=window_s, facilitation_time=tf, seed=seed,
                     plots_dir=plots_dir)
    if as_json:
        click.echo(json.dumps(report, indent=2, allow_nan=False))
    else:
        click.echo(_table(report))
        if plots_dir is not None:
            click.echo(f"plots written to {plots_dir}")
