"""``verticalization export RUN.h5 --format gsd|vtkhdf|csv|parquet --out PATH``.

* ``gsd``: for OVITO (particle type = horizontal/vertical, orientation quaternions,
  cylinder length and every per-cell field as particle properties; needs ``gsd``);
* ``vtkhdf``: for ParaView (each cell a line segment with all per-cell fields as cell
  data; apply a Tube filter of radius R);
* ``csv`` and ``parquet``: one row per cell per frame, for pandas, polars, MATLAB and R
  (Parquet needs ``pyarrow``).

The format follows from the extension of --out when --format is not given.
"""

from __future__ import annotations

import click

from ._common import OneLineCommand


@click.command("export", cls=OneLineCommand)
@click.argument("path", metavar="RUN.h5")
@click.option("--format", "fmt", default=None, help="gsd, vtkhdf, csv or parquet "
              "[default: from the extension of --out]")
@click.option("--out", required=True, help="file to write (.gsd, .vtkhdf, .csv, .parquet)")
@click.option("--frames", "frames", default=None, metavar="SEL",
              help="frames to export: an index (-1), a list (0,5,10) or a slice (::2)")
@click.option("--overwrite", is_flag=True, help="replace an existing --out file")
def command(path, fmt, out, frames, overwrite):
    """Export frames for OVITO, ParaView, pandas or MATLAB."""
    from ..io import Trajectory
    from ..io.formats import export, format_for, parse_frame_spec
    from ..io.formats._source import check_new_file

    name = format_for(out, fmt)
    selection = parse_frame_spec(frames)
    with Trajectory(path) as traj:               # the input first, then the output
        from ..io.formats import select_frames

        n = len(select_frames(traj.n_frames, selection))
        check_new_file(out, overwrite, f"{name} file")
        export(traj, out, name, frames=selection, overwrite=overwrite)
    click.echo(f"wrote {out} ({name}, {n} frames of {path})", err=True)
