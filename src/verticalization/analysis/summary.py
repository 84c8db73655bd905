"""A run at a glance: counts, timing and the growth of the vertical core.

:func:`run_summary` reduces a trajectory to a JSON-safe dict (the output of
``verticalization info --json``).  Per frame it records the number of cells,
the number of vertical cells (``|n_z| > 0.5``, the paper's criterion, Fig. 1c-d),
the basal radius (the radius of the disc whose area is the union of the cells'
footprints, :mod:`~verticalization.analysis.footprint`) and the vertical
fraction of the core: the cells whose in-plane centre lies within half the
basal radius of the colony centre (the mean in-plane centre of the frame's
cells).  The paper's biofilms develop "a roughly circular region of vertical
cells" at their centre after about three hours (main text, Fig. 1); the core
fraction is a one-number view of that.

On a curved substrate (the run's ``substrate`` parameter) the frames are first put in
surface coordinates (:func:`~verticalization.substrate.to_surface_frame`): vertical means
``|n . nu| > 0.5`` with nu the local normal, distances and the basal radius are measured
along the surface (:mod:`.data`, :mod:`.footprint`).
"""

from __future__ import annotations

import math
import os
from typing import Any, Iterable

import numpy as np

from ..io import EVENT_KINDS, Trajectory
from ..params import VERTICAL_NZ  # re-exported: a cell is vertical when |n_z| > 0.5
from ..substrate import Substrate, to_surface_frame
from .footprint import basal_radius

__all__ = ["VERTICAL_NZ", "frame_summary", "run_summary"]


def _json_float(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def frame_summary(cells: dict[str, np.ndarray], radius: float,
                  resolution: float | None = None,
                  substrate: Substrate | None = None) -> dict[str, Any]:
    """Counts, basal radius [µm] and core vertical fraction of one frame.

    ``cells`` needs ``position``, ``director`` and ``length``.  The core
    fraction is None when no cell lies in the core (or there are no cells).
    ``substrate``: a curved substrate, with ``cells`` in its surface coordinates.
    """
    position = np.asarray(cells["position"], dtype=np.float64).reshape(-1, 3)
    director = np.asarray(cells["director"], dtype=np.float64).reshape(-1, 3)
    n = position.shape[0]
    vertical = np.abs(director[:, 2]) > VERTICAL_NZ
    radius_b = basal_radius(position, director, cells["length"], radius, resolution,
                            substrate)
    core_fraction = None
    n_core = 0
    if n:
        centre = position[:, :2].mean(axis=0)
        core = np.hypot(*(position[:, :2] - centre).T) < 0.5 * radius_b
        n_core = int(core.sum())
        if core.any():
            core_fraction = float(vertical[core].mean())
    return {
        "n_cells": int(n),
        "n_vertical": int(vertical.sum()),
        "basal_radius_um": float(radius_b),
        "core_vertical_fraction": core_fraction,
        "n_core": n_core,
    }


def run_summary(traj: Trajectory | str | os.PathLike, resolution: float | None = None,
                frame_indices: Iterable[int] | None = None) -> dict[str, Any]:
    """Summary of a run as a JSON-safe dict.

    Parameters
    ----------
    traj : an open :class:`~verticalization.io.Trajectory` or the path of one.
    resolution : pixel size [µm] of the basal-area measurement; default R/20.
    frame_indices : frames to list under ``"frames"`` (default: all).  The
        totals and ``first_vertical_time_min`` always use every frame.

    Keys: ``n_frames``, ``t_start_min``, ``t_end_min``, ``n_cells`` and ``n_vertical`` (last
    frame), ``n_divisions``, ``n_removals``, ``n_reorientation_events``,
    ``first_vertical_time_min`` (None if no cell was ever vertical),
    ``checkpoint_time_min`` (None without a checkpoint), ``seed``,
    ``package_version``, ``created``, ``schema_version``, ``params`` (the
    stored parameter set) and ``frames``: a list of dicts with ``index``,
    ``time_min``, ``n_cells``, ``n_vertical``, ``basal_radius_um`` and
    ``core_vertical_fraction`` (None when no cell lies in the core).
    """
    if not isinstance(traj, Trajectory):
        with Trajectory(traj) as opened:
            return run_summary(opened, resolution, frame_indices)
    radius = traj.params.radius
    substrate = Substrate.of(traj.params)
    n_frames = traj.n_frames
    times_min = traj.times / 60.0
    n_vertical = np.zeros(n_frames, dtype=np.int64)
    for i in range(n_frames):
        director = (traj.frame(i, ["director"])["director"] if not substrate.curved else
                    to_surface_frame(traj.frame(i, ["position", "director"]),
                                     substrate)["director"])
        n_vertical[i] = int(np.count_nonzero(np.abs(director[:, 2]) > VERTICAL_NZ))
    any_vertical = np.flatnonzero(n_vertical > 0)
    indices = range(n_frames) if frame_indices is None else frame_indices
    frames = []
    for i in indices:
        i = int(i) + n_frames if int(i) < 0 else int(i)
        cells = traj.frame(i, ["position", "director", "length"])  # IndexError if out of range
        cells = to_surface_frame(cells, substrate)
        frames.append({"index": i, "time_min": float(times_min[i]),
                       **frame_summary(cells, radius, resolution, substrate)})
    counts = {kind: traj.n_events(kind) for kind in EVENT_KINDS}
    checkpoint = traj.checkpoint()
    last_cells = traj.n_cells
    return {
        "path": str(traj.path),
        "schema_version": traj.schema_version,
        "package_version": traj.package_version,
        "created": traj.created,
        "seed": traj.seed,
        "params": traj.params_dict,
        "n_frames": n_frames,
        "t_start_min": float(times_min[0]) if n_frames else None,
        "t_end_min": float(times_min[-1]) if n_frames else None,
        "n_cells": int(last_cells[-1]) if n_frames else 0,
        "n_vertical": int(n_vertical[-1]) if n_frames else 0,
        "n_divisions": counts["divisions"],
        "n_removals": counts["removals"],
        "n_reorientation_events": counts["reorientations"],
        "first_vertical_time_min": (float(times_min[any_vertical[0]]) if any_vertical.size
                                    else None),
        "checkpoint_time_min": None if checkpoint is None else _json_float(checkpoint[0] / 60.0),
        "frames": frames,
    }
