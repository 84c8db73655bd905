"""``verticalization info RUN.h5``: what a trajectory file holds, at a glance."""

from __future__ import annotations

import json
from pathlib import Path

import click
import numpy as np

from ..analysis.summary import run_summary
from ..io import Trajectory
from ..io.formats.provenance import imported_from, source_label
from ..params import VERTICAL_NZ, doubling_time_of
from ._common import OneLineCommand

#: Frames listed in the human-readable table unless --all is given.
DEFAULT_ROWS = 12
#: The core's vertical fraction is shown only when the core holds at least this many
#: cells (with one to four cells a fraction of 0, 0.5 or 1 says nothing about a core).
MIN_CORE_CELLS = 5

_GIVEN = {
    "radius": lambda v: f"R = {v:g} µm",
    "l0": lambda v: f"l0 = {v:g} µm",
    "doubling_time": lambda v: f"doubling time {v / 60.0:g} min",
    "division_length_R": lambda v: f"division length {v:g} R",
    "E0": lambda v: f"E0 = {v:.4g} Pa",
}


def _core(row: dict) -> str:
    n = row.get("n_core")
    frac = row["core_vertical_fraction"]
    if n is None:                      # a summary without core counts
        return "-" if frac is None else f"{frac:.2f}"
    if n < MIN_CORE_CELLS or frac is None:
        return "-"
    return f"{frac:.2f}"


def _header(summary: dict) -> list[str]:
    p = summary["params"]
    src = summary.get("imported")
    if src:
        given = [_GIVEN[k](v) for k, v in src["given"].items() if k in _GIVEN]
        what = ("given at import" if src["kind"] == "segmentation CSV"
                else "the conversion from the program's reduced units")
        return [
            f"{summary['path']}: {source_label(src)}, by verticalization "
            f"{summary['package_version']} at {summary['created']}",
            f"data: {', '.join(given)} ({what}); cell ids {src.get('ids') or 'unknown'}; "
            f"not in the source: {', '.join(src['unknown']) or 'nothing'}",
        ]
    return [
        f"{summary['path']}: verticalization trajectory (schema {summary['schema_version']}), "
        f"written by verticalization {summary['package_version']} at {summary['created']}",
        f"model: {'quasi-3D' if p.get('quasi_3d') else 'full 3D'}, {p.get('contact_law')} "
        f"contact law; R = {p.get('radius'):g} µm, l0 = {p.get('l0'):g} µm, "
        f"doubling time {doubling_time_of(p) / 60.0:g} min; seed {summary['seed']}",
    ]


def _text(summary: dict, shown: int | None) -> str:
    imported = bool(summary.get("imported"))
    lines = _header(summary)
    n = summary["n_frames"]
    if n:
        lines.append(f"frames: {n}, t = {summary['t_start_min']:.1f} to "
                     f"{summary['t_end_min']:.1f} min; last frame: {summary['n_cells']} cells, "
                     f"{summary['n_vertical']} vertical")
    else:
        lines.append("frames: none")
    first = summary["first_vertical_time_min"]
    first_text = "never" if first is None else f"{first:.1f} min"
    if imported:
        lines.append(f"events: not recorded in the source; first frame with a vertical cell: "
                     f"{first_text}")
    else:
        lines.append(
            f"events: {summary['n_divisions']} divisions, {summary['n_removals']} removals, "
            f"{summary['n_reorientation_events']} reorientations; first vertical cell: "
            + first_text)
        ckpt = summary["checkpoint_time_min"]
        lines.append("checkpoint: " + ("none" if ckpt is None else f"at {ckpt:.1f} min"))
    if summary["frames"]:
        lines.append("")
        lines.append(f"{'frame':>6} {'time [min]':>10} {'cells':>7} {'vertical':>8} "
                     f"{'basal radius [µm]':>17} {'core cells':>10} {'core vertical':>13}")
        for row in summary["frames"]:
            n_core = row.get("n_core")
            lines.append(f"{row['index']:>6} {row['time_min']:>10.1f} {row['n_cells']:>7} "
                         f"{row['n_vertical']:>8} {row['basal_radius_um']:>17.2f} "
                         f"{'-' if n_core is None else n_core:>10} {_core(row):>13}")
        if shown is not None and shown < n:
            lines.append(f"({shown} of {n} frames shown; --all lists every frame)")
        lines.append(f"vertical: |n_z| > {VERTICAL_NZ:g}.  core: the cells whose centre lies within half "
                     f"the basal radius of the colony centre; core vertical: their vertical "
                     f"fraction ('-' with fewer than {MIN_CORE_CELLS} core cells)")
    return "\n".join(lines)


@click.command("info", cls=OneLineCommand)
@click.argument("path", type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True,
              help="Print the full run summary (every frame) as JSON.")
@click.option("--all", "all_frames", is_flag=True,
              help=f"List every frame (default: at most {DEFAULT_ROWS}, evenly spaced).")
@click.option("--resolution", type=float, default=None, metavar="UM",
              help="Pixel size [µm] of the basal-area measurement (default: R/20).")
def command(path: Path, as_json: bool, all_frames: bool, resolution: float | None) -> None:
    """Summarise a trajectory file: run, events, frames.

    The run (or the imported source), its events and, per frame, the cells, the
    vertical cells, the basal radius and the vertical fraction of the core.
    """
    with Trajectory(path) as traj:
        n = traj.n_frames
        if as_json or all_frames or n <= DEFAULT_ROWS:
            indices, shown = None, None
        else:
            indices = np.unique(np.linspace(0, n - 1, DEFAULT_ROWS).round().astype(int))
            shown = len(indices)
        summary = run_summary(traj, resolution=resolution, frame_indices=indices)
        summary["imported"] = imported_from(traj.meta, summary["params"])
        if summary["imported"]:
            summary["seed"] = None             # an import has no seed (the stored 0 is a stand-in)
    if as_json:
        click.echo(json.dumps(summary, indent=2, allow_nan=False))
    else:
        click.echo(_text(summary, shown))
