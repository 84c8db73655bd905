"""``verticalization info RUN.h5``: what a trajectory file holds, at a glance."""

from __future__ import annotations

import json
from pathlib import Path

import click
import numpy as np

from ..analysis.summary import run_summary
from ..io import Trajectory
from ..params import doubling_time_of

#: Frames listed in the human-readable table unless --all is given.
DEFAULT_ROWS = 12


def _fmt(value, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def _text(summary: dict, shown: int | None) -> str:
    p = summary["params"]
    lines = [
        f"{summary['path']}: verticalization trajectory (schema {summary['schema_version']}), "
        f"written by verticalization {summary['package_version']} at {summary['created']}",
        f"model: {'quasi-3D' if p.get('quasi_3d') else 'full 3D'}, {p.get('contact_law')} "
        f"contact law; R = {p.get('radius'):g} µm, l0 = {p.get('l0'):g} µm, "
        f"doubling time {doubling_time_of(p) / 60.0:g} min; seed {summary['seed']}",
    ]
    n = summary["n_frames"]
    if n:
        lines.append(f"frames: {n}, t = {summary['t_start_min']:.1f} to "
                     f"{summary['t_end_min']:.1f} min; last frame: {summary['n_cells']} cells, "
                     f"{summary['n_vertical']} vertical")
    else:
        lines.append("frames: none")
    first = summary["first_vertical_time_min"]
    lines.append(
        f"events: {summary['n_divisions']} divisions, {summary['n_removals']} removals, "
        f"{summary['n_reorientation_events']} reorientations; first vertical cell: "
        + ("never" if first is None else f"{first:.1f} min"))
    ckpt = summary["checkpoint_time_min"]
    lines.append("checkpoint: " + ("none" if ckpt is None else f"at {ckpt:.1f} min"))
    if summary["frames"]:
        lines.append("")
        lines.append(f"{'frame':>6} {'time [min]':>10} {'cells':>7} {'vertical':>8} "
                     f"{'basal radius [µm]':>17} {'core vertical':>13}")
        for row in summary["frames"]:
            lines.append(f"{row['index']:>6} {row['time_min']:>10.1f} {row['n_cells']:>7} "
                         f"{row['n_vertical']:>8} {row['basal_radius_um']:>17.2f} "
                         f"{_fmt(row['core_vertical_fraction'], '.2f'):>13}")
        if shown is not None and shown < n:
            lines.append(f"({shown} of {n} frames shown; --all lists every frame)")
    return "\n".join(lines)


@click.command("info")
@click.argument("path", type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True,
              help="Print the full run summary (every frame) as JSON.")
@click.option("--all", "all_frames", is_flag=True,
              help=f"List every frame (default: at most {DEFAULT_ROWS}, evenly spaced).")
@click.option("--resolution", type=float, default=None, metavar="UM",
              help="Pixel size [µm] of the basal-area measurement (default: R/20).")
def command(path: Path, as_json: bool, all_frames: bool, resolution: float | None) -> None:
    """Summarise the trajectory file PATH: run, events and the growth of the vertical core."""
    with Trajectory(path) as traj:
        n = traj.n_frames
        if as_json or all_frames or n <= DEFAULT_ROWS:
            indices, shown = None, None
        else:
            indices = np.unique(np.linspace(0, n - 1, DEFAULT_ROWS).round().astype(int))
            shown = len(indices)
        summary = run_summary(traj, resolution=resolution, frame_indices=indices)
    if as_json:
        click.echo(json.dumps(summary, indent=2, allow_nan=False))
    else:
        click.echo(_text(summary, shown))
