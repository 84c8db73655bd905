"""The input of every analysis: the frames of one biofilm, simulated or imaged.

:class:`RunData` holds, in memory, a list of frames (per-cell dicts with the
field names of ``docs/architecture.md``), their times, the cell radius and,
when known, the event tables and the model parameters.  It is built

* from an engine trajectory: ``RunData.from_trajectory("run.h5")`` (or an
  open :class:`~verticalization.io.Trajectory`);
* from microscopy segmentations: ``RunData(times, frames, radius=0.8)`` with
  at least ``position`` (N, 3) [µm], ``director`` (N, 3) and ``length`` (N,)
  [µm] per frame; ``id`` (stable across frames, for event detection),
  ``force_inplane_sum`` etc. when available.  Positions are in the surface's
  frame: the substrate is ``z = 0`` unless a ``substrate`` is given.

Curved substrates (``substrate = "sphere" | "cylinder"`` in the run's parameters, or a
:class:`~verticalization.substrate.Substrate` given to the constructor): the frames and
the ``position`` / ``director`` columns of the event tables are given in lab coordinates
and are stored in *surface coordinates* (:func:`~verticalization.substrate.to_surface_frame`):
a position becomes ``(x_s, y_s, d)`` (the azimuthal equidistant map about the origin on a
sphere, the unrolled cylinder; ``d`` the height above the surface) and every vector field
is written in the local frame ``(e1, e2, nu)``, so ``director[:, 2] = n . nu``.  Every
analysis written for the plane then measures along the surface:

* the verticality ``|n_z|`` is ``|n . nu|``, relative to the local normal (exact);
* heights (surface cells, :func:`.cells.on_surface`) are distances from the surface (exact);
* the in-plane distance from a point ``x_0`` is ``|x_s - x_0|``: on the cylinder the
  geodesic distance (an isometry, for ``|Δx| < pi Rs``); on a sphere the geodesic distance
  when ``x_0`` is the origin, otherwise the map's Euclidean distance, which differs from
  the geodesic one by less than ``|x_0| a² / 6`` with ``a = max(|x_s|, |x_s - x_0|) / Rs``
  (the map keeps lengths along the radius from the origin and stretches the others by
  ``a / sin a``; tests/test_substrate_analysis.py checks the bound); the colony centre
  (:meth:`RunData.centres`, the mean map position) stays near the origin, where the
  founder starts, so radii from it are geodesic up to that small term;
* areas (basal area, annuli) are surface areas: the map's area element is weighted by
  :meth:`~verticalization.substrate.Substrate.area_factor` (``sin a / a``) and a disc of
  map radius ``r`` about the origin has the cap area ``2 pi Rs² (1 - cos(r / Rs))``
  (:mod:`.footprint`, :func:`.cells.annulus_area`).

:attr:`RunData.substrate` keeps the substrate (the plane for imported and hand-built data
without one).

Every analysis accepts a ``RunData``, a ``Trajectory``, a path, or a list of
these (:func:`as_runs`).
"""

from __future__ import annotations

import math
import os
from typing import Any, Iterable, Sequence

import numpy as np

from ..errors import ConfigError
from ..io import EVENT_KINDS, FRAME_FIELDS, Trajectory
from ..substrate import Substrate, surface_events, to_surface_frame

__all__ = ["RunData", "as_runs", "group_runs", "duplicate_runs", "group_labels",
           "REQUIRED_FIELDS"]

#: Event tables whose ``position`` (n, 3) and ``director`` columns are lab vectors, put in
#: surface coordinates on a curved substrate (the ``contacts`` table's ``position`` is a
#: distance along the cell's axis; ``traces`` has no positions).
SURFACE_EVENT_KINDS = ("divisions", "removals", "reorientations")

#: The per-cell fields every frame must carry.
REQUIRED_FIELDS = ("position", "director", "length")


def _frame_arrays(frame: dict[str, Any], k: int) -> dict[str, np.ndarray]:
    if not isinstance(frame, dict):
        raise ConfigError(f"frame {k} must be a dict of per-cell arrays, got "
                          f"{type(frame).__name__}")
    missing = [f for f in REQUIRED_FIELDS if f not in frame]
    if missing:
        raise ConfigError(f"frame {k} lacks the field(s) {', '.join(missing)}; every frame needs "
                          f"{', '.join(REQUIRED_FIELDS)}")
    out = {name: np.asarray(value) for name, value in frame.items()}
    pos = np.asarray(out["position"], dtype=np.float64)
    if pos.ndim == 1 and pos.size == 0:
        pos = pos.reshape(0, 3)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ConfigError(f"frame {k}: position must have shape (N, 3), got {pos.shape}")
    n = pos.shape[0]
    out["position"] = pos
    director = np.asarray(out["director"], dtype=np.float64).reshape(-1, 3) if n else \
        np.zeros((0, 3))
    if director.shape != (n, 3):
        raise ConfigError(f"frame {k}: director must have shape ({n}, 3), got {director.shape}")
    norm = np.linalg.norm(director, axis=1)
    if n and not np.all(norm > 0):
        raise ConfigError(f"frame {k}: every director must be non-zero")
    out["director"] = director / np.where(norm > 0, norm, 1.0)[:, None]
    for name, value in list(out.items()):
        if name in ("position", "director"):
            continue
        if value.shape[:1] != (n,):
            raise ConfigError(f"frame {k}: field {name!r} must have {n} rows like position, "
                              f"got shape {value.shape}")
    out["length"] = np.asarray(out["length"], dtype=np.float64)
    return out


class RunData:
    """Frames of one biofilm in memory.

    Parameters
    ----------
    times : (n_frames,) frame times [s], strictly increasing.
    frames : sequence of n_frames dicts of per-cell arrays (see the module docstring).
    radius : cell radius R [µm].
    events : optional ``{kind: {column: array}}`` with the tables of
        ``docs/architecture.md`` ('divisions', 'removals', 'reorientations').
    division_length : cylinder length at division [µm] (the avalanche distance
        ℓ_f); default from ``params``, else NaN.
    params : the run's :class:`~verticalization.params.ModelParams`, if known.
    seed, name : labels.
    substrate : the :class:`~verticalization.substrate.Substrate` the cells grow on;
        default that of ``params`` (:meth:`Substrate.of`), the plane without params.  On a
        curved one the frames and events, given in lab coordinates, are stored in surface
        coordinates (module docstring).
    """

    def __init__(self, times, frames: Sequence[dict[str, Any]], radius: float,
                 events: dict[str, dict[str, Any]] | None = None,
                 division_length: float | None = None, params: Any = None,
                 seed: int | None = None, name: str | None = None,
                 substrate: Substrate | None = None) -> None:
        t = np.asarray(times, dtype=np.float64).reshape(-1)
        if len(frames) != t.size:
            raise ConfigError(f"{t.size} times but {len(frames)} frames: give one time per frame")
        if t.size and (not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0)):
            raise ConfigError("frame times must be finite and strictly increasing [s]")
        if not (isinstance(radius, (int, float, np.floating)) and math.isfinite(radius)
                and radius > 0):
            raise ConfigError(f"radius={radius!r} must be a positive cell radius [µm]")
        if substrate is None:
            substrate = Substrate.of(params) if params is not None else Substrate()
        if not isinstance(substrate, Substrate):
            raise ConfigError(f"substrate={substrate!r} must be a verticalization.substrate."
                              "Substrate (or None: that of params, else the plane)")
        #: The substrate the cells grow on (frames and events are in its surface coordinates).
        self.substrate = substrate
        self._times = t
        self._frames = [to_surface_frame(_frame_arrays(f, k), substrate)
                        for k, f in enumerate(frames)]
        self.radius = float(radius)
        self.params = params
        self.seed = seed
        self.name = name or "run"
        if division_length is None:
            division_length = getattr(params, "division_length", math.nan)
        self.division_length = float(division_length)
        self._events: dict[str, dict[str, np.ndarray]] = {}
        for kind, table in (events or {}).items():
            if kind not in EVENT_KINDS:
                raise ConfigError(f"unknown event table {kind!r}: allowed {', '.join(EVENT_KINDS)}")
            table = {c: np.asarray(v) for c, v in table.items()}
            self._events[kind] = surface_events(table, substrate) \
                if kind in SURFACE_EVENT_KINDS else table
        self._centres: np.ndarray | None = None
        #: ``{"kind": "segmentation-csv" | "original-program", "source": path}`` for data
        #: imported from outside the engine, else None.
        self.imported: dict[str, str] | None = None

    # --- construction -----------------------------------------------------------------
    @classmethod
    def from_trajectory(cls, source: Trajectory | str | os.PathLike,
                        fields: Iterable[str] | None = None) -> "RunData":
        """Load every frame (``fields``, default all) and event table of a trajectory."""
        if not isinstance(source, Trajectory):
            with Trajectory(source) as traj:
                return cls.from_trajectory(traj, fields)
        names = list(FRAME_FIELDS) if fields is None else list(fields)
        for req in REQUIRED_FIELDS:
            if req not in names:
                names.append(req)
        frames = [source.frame(i, names) for i in range(source.n_frames)]
        # Imported data (microscopy, other programs) has no engine event tables:
        # the analyses then detect events from the frames.  Nor has it model
        # parameters or a seed that the user supplied: only the radius is kept.
        meta = source.meta
        kind = meta.get("imported")
        params = source.params
        if kind:
            out = cls(source.times, frames, params.radius, name=str(source.path))
            out.imported = {"kind": str(kind), "source": str(meta.get("source", source.path))}
            return out
        events = {kind: source.events(kind) for kind in EVENT_KINDS}
        return cls(source.times, frames, params.radius, events=events, params=params,
                   seed=source.seed, name=str(source.path))

    # --- access -----------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return int(self._times.size)

    @property
    def times(self) -> np.ndarray:
        """Frame times [s]."""
        return self._times.copy()

    def frame(self, i: int) -> dict[str, np.ndarray]:
        """The per-cell arrays of frame ``i`` (not copies: do not modify)."""
        return self._frames[i]

    def has_field(self, name: str) -> bool:
        """Whether every frame carries the per-cell field ``name``."""
        return bool(self._frames) and all(name in f for f in self._frames)

    def events(self, kind: str) -> dict[str, np.ndarray] | None:
        """The event table ``kind``, or None if the run has none (imaged data)."""
        return self._events.get(kind)

    @property
    def l0(self) -> float:
        """Birth cylinder length l0 [µm] (NaN if unknown)."""
        return float(getattr(self.params, "l0", math.nan))

    @property
    def mean_growth_rate(self) -> float:
        """Mean volume growth rate <alpha> [1/s]: from the parameters, else the mean of the
        ``growth_rate`` field over all cells and frames, else NaN."""
        if self.params is not None:
            return float(self.params.mean_growth_rate)
        if self.has_field("growth_rate"):
            values = np.concatenate([f["growth_rate"] for f in self._frames])
            return float(values.mean()) if values.size else math.nan
        return math.nan

    def centre(self, i: int) -> np.ndarray:
        """Colony centre of frame ``i``: the mean in-plane cell centre (2,) [µm] (on a
        curved substrate the mean surface coordinates, module docstring)."""
        return self.centres()[i]

    def centres(self) -> np.ndarray:
        """Colony centre of every frame, (n_frames, 2) [µm] (NaN for an empty frame)."""
        if self._centres is None:
            c = np.full((self.n_frames, 2), np.nan)
            for k, f in enumerate(self._frames):
                if f["position"].shape[0]:
                    c[k] = f["position"][:, :2].mean(axis=0)
            self._centres = c
        return self._centres

    def centre_at(self, t) -> np.ndarray:
        """Colony centre at times ``t`` [s], linearly interpolated between frames, (.., 2)."""
        c = self.centres()
        ok = np.all(np.isfinite(c), axis=1)
        t = np.asarray(t, dtype=np.float64)
        if not ok.any():
            return np.zeros(t.shape + (2,))
        tt = self._times[ok]
        return np.stack([np.interp(t, tt, c[ok, 0]), np.interp(t, tt, c[ok, 1])], axis=-1)

    def frames_in(self, window: tuple[float, float] | None) -> np.ndarray:
        """Indices of the frames with ``t0 <= t <= t1`` (all frames for None)."""
        if window is None:
            return np.arange(self.n_frames)
        t0, t1 = window
        return np.flatnonzero((self._times >= t0 - 1e-9) & (self._times <= t1 + 1e-9))

    def last_window(self, duration: float) -> tuple[float, float]:
        """The window of length ``duration`` [s] ending at the last frame."""
        if self.n_frames == 0:
            return (0.0, 0.0)
        return (float(self._times[-1] - duration), float(self._times[-1]))

    def nearest_frame(self, t: float) -> int:
        """Index of the frame nearest to time ``t`` [s]."""
        if self.n_frames == 0:
            raise ConfigError(f"run {self.name} has no frames")
        return int(np.argmin(np.abs(self._times - t)))

    @property
    def condition(self) -> str:
        """The full resolved parameter set without the seed, as a string: runs with equal
        conditions are replicates (imaged data: equal radius and source kind)."""
        if self.params is None:
            kind = self.imported["kind"] if self.imported else "frames"
            return f"{kind}:R={self.radius:g}"
        return self.params.to_json()

    @property
    def source_label(self) -> str:
        """'imported from <file> (segmentation CSV | original program)' or the run's name."""
        if self.imported:
            what = {"segmentation-csv": "segmentation CSV",
                    "original-program": "original program"}.get(self.imported["kind"],
                                                                 self.imported["kind"])
            return f"imported from {self.imported['source']} ({what})"
        return self.name

    def __repr__(self) -> str:
        return f"RunData({self.name!r}, {self.n_frames} frames, R={self.radius:g} µm)"


def as_runs(data: Any) -> list[RunData]:
    """A list of :class:`RunData` from one run, a path, a Trajectory or a sequence of these."""
    if isinstance(data, RunData):
        return [data]
    if isinstance(data, (str, os.PathLike, Trajectory)):
        return [RunData.from_trajectory(data)]
    if isinstance(data, Iterable):
        out: list[RunData] = []
        for item in data:
            out.extend(as_runs(item))
        if not out:
            raise ConfigError("no runs given: pass a RunData, a trajectory path, or a list")
        return out
    raise ConfigError(f"cannot analyse a {type(data).__name__}: pass a RunData, a Trajectory, "
                      "a trajectory path, or a list of these")


def duplicate_runs(runs: list[RunData]) -> list[tuple[RunData, RunData]]:
    """Pairs ``(kept, duplicate)`` of runs that are the same run: equal parameters and
    equal seed (a copy, or a resumed duplicate), or, for imported data, the same source."""
    seen: dict[tuple, RunData] = {}
    out = []
    for run in runs:
        if run.params is not None and run.seed is not None:
            key = ("run", run.condition, int(run.seed))
        elif run.imported:
            key = ("imported", os.path.realpath(run.imported["source"]))
        else:
            continue
        if key in seen:
            out.append((seen[key], run))
        else:
            seen[key] = run
    return out


def group_runs(runs: list[RunData]) -> list[list[RunData]]:
    """Runs grouped into replicates (equal :attr:`RunData.condition`: the full parameter
    set minus the seed), in order of increasing l0 (then of first appearance)."""
    groups: dict[str, list[RunData]] = {}
    for run in runs:
        groups.setdefault(run.condition, []).append(run)
    out = list(groups.values())
    out.sort(key=lambda g: (math.isnan(g[0].l0), g[0].l0 if not math.isnan(g[0].l0) else 0.0))
    return out


def _fmt_value(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def group_labels(groups: list[list[RunData]]) -> list[str]:
    """One label per group naming what differs between the groups, e.g.
    ``"l0 = 1 µm, eta1 = 1e+05"``; l0 always first when it is known.  Imported
    groups are labelled by their source (:attr:`RunData.source_label`)."""
    dicts = [g[0].params.to_dict() if g[0].params is not None else None for g in groups]
    known = [d for d in dicts if d is not None]
    differ: list[str] = []
    if len(known) > 1:
        keys = sorted({k for d in known for k in d})
        differ = [k for k in keys if len({json_key(d.get(k)) for d in known}) > 1]
    labels = []
    for g, d in zip(groups, dicts):
        if d is None:
            names = sorted({r.source_label for r in g})
            labels.append("; ".join(names) if len(names) <= 2 else
                          f"{names[0]} and {len(names) - 1} more")
            continue
        parts = [f"l0 = {g[0].l0:g} µm"] if math.isfinite(g[0].l0) else []
        parts += [f"{k} = {_fmt_value(d.get(k))}" for k in differ if k != "l0"]
        labels.append(", ".join(parts) if parts else "runs")
    # Different conditions that still print alike (e.g. values equal to 4 digits).
    seen: dict[str, int] = {}
    for i, lab in enumerate(labels):
        if lab in seen:
            seen[lab] += 1
            labels[i] = f"{lab} (group {seen[lab]})"
        else:
            seen[lab] = 1
    return labels


def json_key(value: Any) -> str:
    import json

    return json.dumps(value, sort_keys=True, default=str)
