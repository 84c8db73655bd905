"""Exchanging runs with other tools: exporters, importers and the pandas view.

Exporters (one trajectory in, one file out; the frames to write may be selected):

=========== ================================ ==========================================
format      for                              needs
=========== ================================ ==========================================
``gsd``     OVITO (HOOMD's GSD)              ``gsd`` (extra ``export``)
``vtkhdf``  ParaView (cells as segments)     nothing (h5py)
``csv``     pandas, polars, MATLAB, R, ...   nothing
``parquet`` pandas, polars, arrow, MATLAB    ``pyarrow`` (extra ``export``)
=========== ================================ ==========================================

Importers write a trajectory file that every analysis reads like a simulated run:
:func:`import_csv` (single-cell segmentations of imaged biofilms) and
:func:`import_original` (the output of the paper's published C++ program).

:func:`to_dataframe` gives one row per cell per frame as a pandas DataFrame (extra
``data``).

Example::

    from verticalization.io.formats import export, to_dataframe
    export("run.h5", "run.gsd")                   # format from the extension
    export("run.h5", "cells.csv", frames=slice(-5, None))
    df = to_dataframe("run.h5")
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

from ...errors import ConfigError, did_you_mean
from ..trajectory import Trajectory
from ._source import FrameSelection, parse_frame_spec, select_frames
from .gsdfile import director_quaternion, write_gsd
from .original import import_original, original_params, read_original
from .segmentation import DataWarning, import_csv, parse_columns, read_segmentation_csv
from .tables import COLUMN_UNITS, COLUMNS, cell_table, to_dataframe, write_csv, write_parquet
from .vtkhdf import write_vtkhdf

__all__ = [
    "COLUMNS",
    "COLUMN_UNITS",
    "DataWarning",
    "EXPORT_FORMATS",
    "cell_table",
    "director_quaternion",
    "export",
    "format_for",
    "import_csv",
    "import_original",
    "original_params",
    "parse_columns",
    "parse_frame_spec",
    "read_original",
    "read_segmentation_csv",
    "select_frames",
    "to_dataframe",
    "write_csv",
    "write_gsd",
    "write_parquet",
    "write_vtkhdf",
]

#: Export format -> (writer, file extensions that select it).
EXPORT_FORMATS: dict[str, tuple[Callable[..., Path], tuple[str, ...]]] = {
    "gsd": (write_gsd, (".gsd",)),
    "vtkhdf": (write_vtkhdf, (".vtkhdf", ".hdf")),
    "csv": (write_csv, (".csv",)),
    "parquet": (write_parquet, (".parquet", ".pq")),
}


def format_for(out: str | os.PathLike, fmt: str | None = None) -> str:
    """The export format: ``fmt`` if given (checked), else from the extension of ``out``."""
    if fmt is not None:
        if fmt not in EXPORT_FORMATS:
            raise ConfigError(f"export format {fmt!r} is not known"
                              f"{did_you_mean(fmt, EXPORT_FORMATS)}: allowed "
                              f"{', '.join(EXPORT_FORMATS)}")
        return fmt
    suffix = Path(out).suffix.lower()
    for name, (_, suffixes) in EXPORT_FORMATS.items():
        if suffix in suffixes:
            return name
    known = ", ".join(f"{s} ({n})" for n, (_, ss) in EXPORT_FORMATS.items() for s in ss)
    raise ConfigError(f"cannot tell the export format from {str(out)!r}: give --format "
                      f"({', '.join(EXPORT_FORMATS)}) or an extension: {known}")


def export(source: Trajectory | str | os.PathLike, out: str | os.PathLike,
           fmt: str | None = None, frames: FrameSelection = None,
           overwrite: bool = False) -> Path:
    """Export ``source`` (a trajectory or its path) to ``out`` in format ``fmt``.

    ``fmt`` defaults to the one of the extension of ``out``; ``frames`` selects frames
    (an index, a slice, a list; default all).  An existing ``out`` is replaced only
    with ``overwrite``; a failed export leaves no partial file.
    """
    name = format_for(out, fmt)
    writer = EXPORT_FORMATS[name][0]
    return writer(source, out, frames=frames, overwrite=overwrite)
