"""GSD (HOOMD-blue's format) for OVITO: one GSD frame per trajectory frame.

Per frame (HOOMD schema; OVITO's GSD reader loads all of it):

* ``particles/position`` (N, 3) float32: cell centres [µm];
* ``particles/orientation`` (N, 4) float32: unit quaternion ``(w, x, y, z)`` rotating the
  particle's local z axis onto the director (the shortest rotation, with the director
  flipped to ``n_z >= 0``: ``n`` and ``-n`` are the same cell).  OVITO's spherocylinder
  and cylinder shapes lie along the local z axis;
* ``particles/typeid`` with ``particles/types = ["horizontal", "vertical"]``: the
  classification ``|n_z| > 0.5`` as the particle type (OVITO colours types);
* ``particles/diameter`` = 2R;
* ``log/particles/<name>`` (user-defined particle properties in OVITO): ``length``
  (cylinder length [µm]), ``aspherical_shape`` = (R, R, l) (copy it into OVITO's
  "Aspherical Shape" to draw exact spherocylinders), ``director``, ``id``, ``parent``,
  ``growth_rate``, ``birth_time``, ``force_inplane_sum``, ``contact_force``,
  ``contact_torque``, ``n_contacts``, ``vertical``, and ``position`` in float64;
* ``log/time`` [s] and ``configuration/step`` = frame index; a box that holds every
  frame of the colony (not periodic in any physical sense).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..trajectory import Trajectory
from ._optional import require
from ._source import FrameSelection, atomic_output, open_source, select_frames
from ._source import vertical as _vertical

__all__ = ["TYPES", "director_quaternion", "write_gsd"]

#: Particle types, indexed by the classification (0 horizontal, 1 vertical).
TYPES = ("horizontal", "vertical")


def director_quaternion(director: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(w, x, y, z)`` rotating ``e_z`` onto each director (N, 3) -> (N, 4).

    The director is first flipped to ``n_z >= 0``, so that the shortest rotation
    ``q ∝ (1 + n_z, -n_y, n_x, 0)`` is never degenerate.
    """
    n = np.asarray(director, dtype=np.float64).reshape(-1, 3)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(n[:, 2:3] < 0.0, -n, n)
    q = np.stack([1.0 + n[:, 2], -n[:, 1], n[:, 0], np.zeros(len(n))], axis=1)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def write_gsd(source: Trajectory | str | os.PathLike, out: str | os.PathLike,
              frames: FrameSelection = None, overwrite: bool = False) -> Path:
    """Write the selected frames as a GSD file (needs ``gsd``: extra ``export``)."""
    hoomd = require("gsd.hoomd", "export", "the GSD export")
    with open_source(source) as traj:
        index = select_frames(traj.n_frames, frames)
        radius = float(traj.params_dict["radius"])
        extent, height = 4.0 * radius, 4.0 * radius
        for k in index:
            pos = traj.frame(k, ["position"])["position"]
            if len(pos):
                extent = max(extent, 2.0 * float(np.abs(pos[:, :2]).max()) + 4.0 * radius)
                height = max(height, 2.0 * float(np.abs(pos[:, 2]).max()) + 4.0 * radius)
        with atomic_output(out, overwrite, "GSD file") as tmp:
            with hoomd.open(name=str(tmp), mode="w") as gsd_file:
                for k in index:
                    gsd_file.append(_frame(hoomd, k, traj.time(k), traj.frame(k), radius,
                                           extent, height))
    return Path(out)


def _frame(hoomd, k: int, time: float, cells: dict[str, np.ndarray], radius: float,
           extent: float, height: float):
    n = len(cells["id"])
    frame = hoomd.Frame()
    frame.configuration.step = int(k)
    frame.configuration.dimensions = 3
    frame.configuration.box = [extent, extent, height, 0.0, 0.0, 0.0]
    frame.particles.N = n
    frame.particles.types = list(TYPES)
    vertical = _vertical(cells["director"])
    frame.particles.typeid = vertical.astype(np.uint32)
    frame.particles.position = cells["position"].astype(np.float32).reshape(n, 3)
    frame.particles.orientation = director_quaternion(cells["director"]).astype(
        np.float32).reshape(n, 4)
    frame.particles.diameter = np.full(n, 2.0 * radius, dtype=np.float32)
    shape = np.column_stack([np.full(n, radius), np.full(n, radius), cells["length"]])
    log = {
        "particles/length": cells["length"],
        "particles/aspherical_shape": shape.reshape(n, 3),
        "particles/position": cells["position"].reshape(n, 3),
        "particles/director": cells["director"].reshape(n, 3),
        "particles/id": cells["id"],
        "particles/parent": cells["parent"],
        "particles/growth_rate": cells["growth_rate"],
        "particles/birth_time": cells["birth_time"],
        "particles/force_inplane_sum": cells["force_inplane_sum"],
        "particles/contact_force": cells["contact_force"].reshape(n, 3),
        "particles/contact_torque": cells["contact_torque"],
        "particles/n_contacts": cells["n_contacts"],
        "particles/vertical": vertical.astype(np.int32),
        "time": np.array([time], dtype=np.float64),
    }
    frame.log = {key: np.ascontiguousarray(value) for key, value in log.items()}
    return frame
