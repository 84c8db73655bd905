"""``verticalization import csv|original``: other data as a trajectory file.

* ``import csv cells.csv --out run.h5``: single-cell segmentations of an imaged biofilm,
  one row per cell per time point (time, centre x/y/z in µm, orientation nx/ny/nz,
  length; optional id); ``--columns time=t,x=x_um,...`` maps other column names;
* ``import original pack-line.txt --radius-um 0.8 --doubling-time 35min --out run.h5``:
  the output of the paper's published C++ program, converted from its reduced units.

The result is an ordinary trajectory: ``verticalization info``, ``render``, ``export``
and every analysis run on it.
"""

from __future__ import annotations

import warnings

import click

from ._common import OneLineGroup, check_input, check_output, duration_option


def _run_with_warnings(func, *args, **kwargs):
    """Call ``func``; print each data warning it raises as one 'warning:' line."""
    from ..io.formats import DataWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        result = func(*args, **kwargs)
    for w in caught:
        if issubclass(w.category, DataWarning):
            click.echo(f"warning: {w.message}", err=True)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return result


def _report(out) -> None:
    from ..io import Trajectory
    from ..io.formats.segmentation import describe_times

    with Trajectory(out) as traj:
        times, cells = traj.times, int(traj.n_cells.sum())
        meta = traj.meta
    unit = ""
    if "time_unit" in meta:
        unit = f"; times read in {meta['time_unit']} ({meta.get('time_unit_from', 'given')})"
    click.echo(f"wrote {out}: {describe_times(times)}, {cells} cell records{unit}", err=True)


@click.group("import", cls=OneLineGroup)
def command() -> None:
    """Import segmentations or the original program's output."""


@command.command("csv")
@click.argument("path", metavar="CELLS.csv")
@click.option("--out", required=True, help="trajectory file to write (.h5)")
@click.option("--columns", default=None, metavar="NAME=COL,...",
              help="map names to the file's columns: time, x, y, z, nx, ny, nz, length "
                   "(cylinder) or total_length (tip to tip), id")
@click.option("--time-unit", default=None, help="unit of the time column: s, min or h "
              "[default: the unit in its name (t_min, time [h]), else s]")
@click.option("--radius-um", type=float, default=0.8, show_default=True,
              help="cell radius R [µm]")
@click.option("--doubling-time", default=None, help="mean doubling time, e.g. 35min "
              "(stored with the parameters)")
@click.option("--l0", type=float, default=None, help="birth cylinder length l0 [µm] "
              "(stored with the parameters)")
@click.option("--delimiter", default=None, help="field separator [default: detected]")
@click.option("--overwrite", is_flag=True, help="replace an existing --out file")
def import_csv_command(path, out, columns, time_unit, radius_um, doubling_time, l0, delimiter,
                       overwrite):
    """Import a segmentation table (a row per cell per time).

    CELLS.csv has one row per cell per time point (time, centre, orientation, length).
    """
    import math

    from ..errors import ConfigError
    from ..io.formats import import_csv, parse_columns

    parse_columns(columns)
    for option, value in (("--radius-um", radius_um), ("--l0", l0)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ConfigError(f"{option} {value!r} is out of range: allowed a positive length "
                              f"in µm")
    check_input(path, "segmentation file")
    check_output(out, overwrite, "trajectory file")
    _run_with_warnings(import_csv, path, out, columns=columns, time_unit=time_unit,
                       radius=radius_um,
                       doubling_time=duration_option(doubling_time, "--doubling-time"),
                       l0=l0, delimiter=delimiter, overwrite=overwrite)
    _report(out)


@command.command("original")
@click.argument("path", metavar="FILE.txt")
@click.option("--out", required=True, help="trajectory file to write (.h5)")
@click.option("--radius-um", type=float, required=True, help="cell radius R [µm]")
@click.option("--doubling-time", required=True, help="mean doubling time, e.g. 35min")
@click.option("--division-length", type=float, default=4.5, show_default=True,
              help="the program's cylinder length at division, in R")
@click.option("--stiffness-pa", type=float, default=None,
              help="cell stiffness E0 [Pa] for the force unit E0 R² [default: the paper's, "
                   "296 Pa]")
@click.option("--overwrite", is_flag=True, help="replace an existing --out file")
def import_original_command(path, out, radius_um, doubling_time, division_length,
                            stiffness_pa, overwrite):
    """Import the output of the paper's C++ program.

    FILE.txt is in the program's reduced units; --radius-um and --doubling-time convert it.
    """
    from ..io.formats import import_original, original_params

    t_double = duration_option(doubling_time, "--doubling-time")
    original_params(radius_um, t_double, division_length, stiffness_pa)  # validate first
    check_input(path, "input file")
    check_output(out, overwrite, "trajectory file")
    _run_with_warnings(import_original, path, out, radius=radius_um, doubling_time=t_double,
                       division_length=division_length, stiffness=stiffness_pa,
                       overwrite=overwrite)
    _report(out)
