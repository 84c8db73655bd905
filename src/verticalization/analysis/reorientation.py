"""Reorientation events (Fig. 2a-c, Supplementary Fig. 5).

A reorientation event of a cell is "the time of the peak force on the cell
prior to the cell exceeding a critical orientation, n_z > 0.25" (Supplementary
"Tracking verticalization events"), the force being the sum of the magnitudes
of its in-plane cell-cell contact forces.  At the event the analyses use the
cell's position, cylinder length ℓ_r, surface pressure p_r (force over
footprint perimeter), and torque τ_r (the z-torque of the contact forces).

Sources of events:

* engine runs: the event table ``reorientations`` written by the engine (the
  peak is tracked at every integration step since the cell's birth).  A
  daughter born with ``|n_z| > 0.25`` (of a vertical mother) never stood up:
  the engine arms its tracker only once it has lain down, but files written
  before that fix log it at its birth, and such rows are dropped
  (``drop_born_vertical``), using the mother's director in the ``divisions``
  table and the event's ``time_vertical`` equal to the birth time;
* imaged data (or any run without the table): events detected from the
  frames, which needs stable cell ``id``\\ s: a cell seen with
  ``|n_z| <= 0.25`` that later shows ``|n_z| > 0.25``.  The event is at the
  frame of the cell's largest ``force_inplane_sum`` since it was first seen,
  up to and including the crossing frame; without forces, at its last frame
  with ``|n_z| <= 0.25``.  Cells first seen vertical are not events.  The
  time resolution is the frame interval.

Derived quantities: the mean reorientation length ⟨ℓ_r⟩ and the mean length
of horizontal cells ⟨ℓ⟩ ("the average length of all horizontal cells over all
times of biofilm growth", Fig. 2c: every horizontal surface cell of every
frame counts once); the share of events within ``division_window`` (5 min) of
the cell's birth ("most reorientation events occur immediately after cell
division"); p_r and log10 τ_r binned in ℓ with their means (Fig. 2a,b).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from .base import Analysis, check_positive, new_axes, result
from .cells import VERTICAL_NZ, footprint_perimeter, on_surface, verticality
from .data import RunData, as_runs
from .orientation import BLUE, RED

__all__ = ["EventSet", "events_from_table", "events_from_frames", "ReorientationEvents",
           "ReorientationTrace", "REORIENTATION_NZ"]

#: |n_z| that a cell must exceed for its reorientation to count (Supplementary Fig. 5).
REORIENTATION_NZ = 0.25


@dataclass
class EventSet:
    """Reorientation events of one biofilm, one row per event.

    ``times`` [s], ``positions`` (n, 2) in-plane [µm], ``centres`` (n, 2)
    colony centre at each event [µm]; ``lengths`` [µm], ``pressures``
    [pN/µm], ``torques`` [pN µm], ``birth_times`` [s], ``ids`` (NaN/-1 where
    unknown); ``division_length`` [µm] (the avalanche distance ℓ_f).
    """

    times: np.ndarray
    positions: np.ndarray
    centres: np.ndarray
    division_length: float = math.nan
    lengths: np.ndarray | None = None
    pressures: np.ndarray | None = None
    torques: np.ndarray | None = None
    birth_times: np.ndarray | None = None
    ids: np.ndarray | None = None
    name: str = "run"
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.times = np.asarray(self.times, dtype=np.float64).reshape(-1)
        n = self.times.size
        p = np.asarray(self.positions, dtype=np.float64)
        self.positions = (p.reshape(n, -1) if n else np.zeros((0, 2)))[:, :2]
        c = np.asarray(self.centres, dtype=np.float64)
        self.centres = np.broadcast_to(c.reshape(-1, 2) if c.size != 2 else c.reshape(1, 2),
                                       (n, 2)).copy()
        for name in ("lengths", "pressures", "torques", "birth_times"):
            value = getattr(self, name)
            value = np.full(n, np.nan) if value is None else \
                np.asarray(value, dtype=np.float64).reshape(-1)
            if value.size != n:
                raise ConfigError(f"EventSet.{name} has {value.size} rows for {n} events")
            setattr(self, name, value)
        self.ids = np.full(n, -1, dtype=np.int64) if self.ids is None else \
            np.asarray(self.ids, dtype=np.int64).reshape(-1)

    def __len__(self) -> int:
        return int(self.times.size)

    def subset(self, mask) -> "EventSet":
        mask = np.asarray(mask)
        return EventSet(self.times[mask], self.positions[mask], self.centres[mask],
                        self.division_length, self.lengths[mask], self.pressures[mask],
                        self.torques[mask], self.birth_times[mask], self.ids[mask], self.name,
                        {k: np.asarray(v)[mask] for k, v in self.extra.items()})


def events_from_table(run: RunData, nz_threshold: float = REORIENTATION_NZ,
                      drop_born_vertical: bool = True) -> EventSet:
    """The engine's reorientation table of ``run`` (see the module docstring)."""
    tab = run.events("reorientations")
    if tab is None:
        raise ConfigError(f"run {run.name} has no 'reorientations' table; detect the events "
                          "from its frames (source='frames')")
    ids = np.asarray(tab["id"], dtype=np.int64)
    birth = np.zeros(ids.size)
    parent = np.full(ids.size, -1, dtype=np.int64)
    born_vertical = np.zeros(ids.size, dtype=bool)
    div = run.events("divisions")
    if div is not None and len(div["time"]):
        child = np.concatenate([div["child_a"], div["child_b"]]).astype(np.int64)
        t_div = np.concatenate([div["time"], div["time"]])
        nz_mother = np.abs(np.asarray(div["director"], dtype=np.float64)[:, 2])
        nz_mother = np.concatenate([nz_mother, nz_mother])
        mother = np.concatenate([div["parent"], div["parent"]]).astype(np.int64)
        order = np.argsort(child)
        child, t_div, nz_mother, mother = (child[order], t_div[order], nz_mother[order],
                                           mother[order])
        j = np.searchsorted(child, ids)
        j = np.clip(j, 0, max(child.size - 1, 0))
        known = child[j] == ids
        birth = np.where(known, t_div[j], 0.0)
        parent = np.where(known, mother[j], -1)
        # Files of engine versions before 0.1.0's fix log such a daughter at its
        # birth; the current engine arms it only once it has lain down.
        t_vert = np.asarray(tab["time_vertical"], dtype=np.float64)
        born_vertical = known & (nz_mother[j] > nz_threshold) & (t_vert <= birth + 1e-9)
    keep = ~born_vertical if drop_born_vertical else np.ones(ids.size, dtype=bool)
    times = np.asarray(tab["time"], dtype=np.float64)
    pos = np.asarray(tab["position"], dtype=np.float64).reshape(-1, 3)
    out = EventSet(times, pos, run.centre_at(times) if run.n_frames else np.zeros((ids.size, 2)),
                   run.division_length, tab["length"], tab["pressure"], tab["torque"], birth,
                   ids, run.name)
    out.extra["time_vertical"] = np.asarray(tab["time_vertical"], dtype=np.float64)
    out.extra["parent"] = parent
    return out.subset(keep) if not keep.all() else out


def events_from_frames(run: RunData, nz_threshold: float = REORIENTATION_NZ) -> EventSet:
    """Events detected from the frames of ``run`` by cell id (see the module docstring)."""
    if not run.has_field("id"):
        raise ConfigError(f"run {run.name}: detecting reorientations from frames needs a "
                          "stable per-cell 'id' field in every frame (tracked cells)")
    all_ids = np.unique(np.concatenate([run.frame(k)["id"] for k in range(run.n_frames)])
                        .astype(np.int64)) if run.n_frames else np.zeros(0, np.int64)
    m = all_ids.size
    forces = run.has_field("force_inplane_sum")
    torques = run.has_field("contact_torque")
    births = run.has_field("birth_time")
    parents = run.has_field("parent")
    parent_of = np.full(m, -1, dtype=np.int64)
    seen_h = np.zeros(m, dtype=bool)
    done = np.zeros(m, dtype=bool)
    first_t = np.full(m, np.nan)
    birth_t = np.full(m, np.nan)
    pk = {"f": np.full(m, -np.inf), "t": np.full(m, np.nan), "x": np.zeros((m, 3)),
          "l": np.full(m, np.nan), "p": np.full(m, np.nan), "tau": np.full(m, np.nan)}
    rows = []
    for k in range(run.n_frames):
        cells = run.frame(k)
        t = float(run.times[k])
        idx = np.searchsorted(all_ids, cells["id"].astype(np.int64))
        nz = verticality(cells["director"])
        new = np.isnan(first_t[idx])
        first_t[idx[new]] = t
        if births:
            birth_t[idx[new]] = cells["birth_time"][new]
        if parents:
            parent_of[idx[new]] = np.asarray(cells["parent"], dtype=np.int64)[new]
        active = ~done[idx]
        # Without a (finite) force the 'peak' is the last horizontal state seen.
        f = (np.asarray(cells["force_inplane_sum"], dtype=np.float64) if forces
             else np.full(idx.size, np.nan))
        known = np.isfinite(f)
        upd = active & np.where(known, f > pk["f"][idx], nz <= nz_threshold)
        u = idx[upd]
        pk["f"][u] = np.where(known[upd], f[upd], -np.inf)
        pk["t"][u] = t
        pk["x"][u] = cells["position"][upd]
        pk["l"][u] = cells["length"][upd]
        if forces:
            per = footprint_perimeter(cells["length"][upd], cells["director"][upd], run.radius)
            pk["p"][u] = f[upd] / per
        if torques:
            pk["tau"][u] = cells["contact_torque"][upd]
        cross = active & (nz > nz_threshold)
        event = cross & seen_h[idx]
        for i in idx[event]:
            rows.append((pk["t"][i], *pk["x"][i], pk["l"][i], pk["p"][i], pk["tau"][i],
                         birth_t[i] if births else first_t[i], all_ids[i], parent_of[i]))
        done[idx[cross]] = True
        seen_h[idx[nz <= nz_threshold]] = True
    arr = np.array(rows, dtype=np.float64).reshape(-1, 10)
    times = arr[:, 0]
    out = EventSet(times, arr[:, 1:4], run.centre_at(times) if times.size else
                   np.zeros((0, 2)), run.division_length, arr[:, 4], arr[:, 5], arr[:, 6],
                   arr[:, 7], arr[:, 8].astype(np.int64), run.name)
    out.extra["parent"] = arr[:, 9].astype(np.int64)
    return out


def _binned_mean(x, y, edges, min_count=3):
    count = np.histogram(x, bins=edges)[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.histogram(x, bins=edges, weights=y)[0] / count
    mean[count < min_count] = np.nan
    return mean, count


class ReorientationEvents(Analysis):
    """Reorientation events of one or several runs and their statistics (Fig. 2a-c).

    Parameters
    ----------
    source : 'auto' (the engine's table when the run has one, else the
        frames), 'table' or 'frames'.
    nz_threshold : the critical |n_z| (0.25).
    drop_born_vertical : drop the engine's rows for daughters born vertical.
    division_window : an event "follows a division" when it happens less than
        this long after the cell's birth [s].
    length_bins : edges of the ℓ bins of Fig. 2a,b [µm]; default 0.2 µm wide.
    surface_tolerance : surface cells for the horizontal-length statistics.

    Results: ``event_sets`` (one :class:`EventSet` per run), ``n_events``,
    ``lengths`` [µm], ``pressures`` [pN/µm], ``torques`` [pN µm],
    ``time_since_birth`` [s] (pooled), ``mean_reorientation_length``,
    ``horizontal_lengths`` and ``mean_horizontal_length`` [µm],
    ``share_after_division``, ``length_edges``, ``mean_pressure_by_length``,
    ``mean_log_torque_by_length`` (log10 of pN µm), per bin.
    """

    def __init__(self, source: str = "auto", nz_threshold: float = REORIENTATION_NZ,
                 drop_born_vertical: bool = True, division_window: float = 5.0 * 60.0,
                 length_bins=None, surface_tolerance: float | None = 0.25) -> None:
        if source not in ("auto", "table", "frames"):
            raise ConfigError(f"source={source!r}: allowed 'auto', 'table', 'frames'")
        self.source = source
        self.nz_threshold = float(nz_threshold)
        self.drop_born_vertical = bool(drop_born_vertical)
        self.division_window = check_positive("division_window", division_window, "s")
        self.length_bins = None if length_bins is None else np.asarray(length_bins, float)
        self.surface_tolerance = surface_tolerance

    def compute(self, data) -> "ReorientationEvents":
        runs = as_runs(data)
        sets, hl = [], []
        self._params = next((r.params for r in runs if r.params is not None), None)
        self._radius = runs[0].radius
        for run in runs:
            use_table = self.source == "table" or (self.source == "auto" and
                                                   run.events("reorientations") is not None)
            sets.append(events_from_table(run, self.nz_threshold, self.drop_born_vertical)
                        if use_table else events_from_frames(run, self.nz_threshold))
            for k in range(run.n_frames):
                cells = run.frame(k)
                keep = np.ones(cells["position"].shape[0], dtype=bool) \
                    if self.surface_tolerance is None \
                    else on_surface(cells, run.radius, self.surface_tolerance)
                hor = keep & (verticality(cells["director"]) < VERTICAL_NZ)
                hl.append(cells["length"][hor])
        self._sets = sets
        self._hl = np.concatenate(hl) if hl else np.zeros(0)
        return self._summarise()

    @classmethod
    def from_event_sets(cls, sets: list[EventSet], horizontal_lengths=None, params=None,
                        **options) -> "ReorientationEvents":
        """A computed analysis of given event sets (e.g. events of imaged biofilms
        detected elsewhere); ``horizontal_lengths`` [µm] for ⟨ℓ⟩, ``options`` as in
        the constructor."""
        out = cls(**options)
        out._params = params
        out._radius = math.nan
        out._sets = list(sets)
        out._hl = np.zeros(0) if horizontal_lengths is None else \
            np.asarray(horizontal_lengths, dtype=np.float64).reshape(-1)
        return out._summarise()

    @classmethod
    def combine(cls, analyses: list["ReorientationEvents"]) -> "ReorientationEvents":
        """One computed analysis holding the events and horizontal lengths of several
        (Fig. 2a,b pool the events of runs of every l0)."""
        if not analyses:
            raise ConfigError("combine() needs at least one computed ReorientationEvents")
        for a in analyses:
            a._require()
        first = analyses[0]
        return cls.from_event_sets(
            [s for a in analyses for s in a._sets], np.concatenate([a._hl for a in analyses]),
            first._params, source=first.source, nz_threshold=first.nz_threshold,
            drop_born_vertical=first.drop_born_vertical,
            division_window=first.division_window, length_bins=first.length_bins,
            surface_tolerance=first.surface_tolerance)

    def _summarise(self) -> "ReorientationEvents":
        sets = self._sets
        cat = (lambda name: np.concatenate([getattr(s, name) for s in sets]) if sets
               else np.zeros(0))
        self._l, self._p, self._tau = cat("lengths"), cat("pressures"), cat("torques")
        self._age = cat("times") - cat("birth_times")
        edges = self.length_bins
        if edges is None:
            top = float(np.nanmax(self._l)) if self._l.size else 1.0
            edges = np.arange(0.0, top + 0.2, 0.2)
            edges = edges if edges.size >= 2 else np.array([0.0, 0.2])
        self._edges = edges
        self._mp, self._count = _binned_mean(self._l, self._p, edges)
        pos = self._tau > 0
        self._mlt = _binned_mean(self._l[pos], np.log10(self._tau[pos]), edges)[0]
        return self._done()

    @result
    def event_sets(self) -> list[EventSet]:
        return self._sets

    @result
    def n_events(self) -> int:
        return int(self._l.size)

    @result
    def lengths(self) -> np.ndarray:
        """Reorientation lengths ℓ_r [µm], pooled."""
        return self._l

    @result
    def pressures(self) -> np.ndarray:
        return self._p

    @result
    def torques(self) -> np.ndarray:
        return self._tau

    @result
    def time_since_birth(self) -> np.ndarray:
        """``t_r - t_birth`` of each event [s]."""
        return self._age

    @result
    def mean_reorientation_length(self) -> float:
        return float(np.nanmean(self._l)) if self._l.size else math.nan

    @result
    def horizontal_lengths(self) -> np.ndarray:
        """Lengths of every horizontal surface cell in every frame [µm]."""
        return self._hl

    @result
    def mean_horizontal_length(self) -> float:
        return float(self._hl.mean()) if self._hl.size else math.nan

    @result
    def share_after_division(self) -> float:
        """Fraction of the events within ``division_window`` of the cell's birth."""
        age = self._age[np.isfinite(self._age)]
        return float(np.mean(age < self.division_window)) if age.size else math.nan

    @result
    def length_edges(self) -> np.ndarray:
        return self._edges

    @result
    def mean_pressure_by_length(self) -> np.ndarray:
        """⟨p_r⟩ per ℓ bin [pN/µm] (NaN: fewer than 3 events)."""
        return self._mp

    @result
    def mean_log_torque_by_length(self) -> np.ndarray:
        """⟨log10 τ_r⟩ per ℓ bin (τ in pN µm)."""
        return self._mlt

    def _theory(self, lengths):
        try:
            from ..theory.plots import threshold_curves_closed

            return threshold_curves_closed(self._params, lengths)
        except Exception:  # noqa: BLE001 - the overlay is optional
            return None

    def plot(self, ax=None, kind: str = "pressure", theory: bool = True, colorbar: bool = True):
        """``kind``: 'pressure' (Fig. 2a), 'torque' (Fig. 2b), 'lengths' (Fig. 2c inset) or
        'division' (distribution of the time since birth)."""
        self._require()
        kinds = ("pressure", "torque", "lengths", "division")
        if kind not in kinds:
            raise ConfigError(f"kind={kind!r}: allowed {', '.join(kinds)}")
        ax = new_axes(ax)
        edges = self._edges
        centres = 0.5 * (edges[1:] + edges[:-1])
        if kind in ("pressure", "torque"):
            if kind == "pressure":
                y, mean, label = self._p, self._mp, r"reorientation pressure $p_r$ [pN/µm]"
            else:
                ok = self._tau > 0
                y = np.where(ok, np.log10(np.where(ok, self._tau, 1.0)), np.nan)
                mean, label = self._mlt, r"$\log_{10}(\tau_r$ / pN µm$)$"
            ok = np.isfinite(y) & np.isfinite(self._l)
            if ok.sum():
                lo, hi = np.percentile(y[ok], [1.0, 99.5])
                hi = hi if hi > lo else lo + 1.0
                y_edges = np.linspace(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo), 30)
                h = np.histogram2d(self._l[ok], y[ok], bins=(edges, y_edges))[0]
                h = h / h.sum()
                mesh = ax.pcolormesh(edges, y_edges, np.ma.masked_equal(h.T, 0), cmap="magma",
                                     shading="flat", rasterized=True)
                ax.set_facecolor("black")
                ax.set_ylim(y_edges[0], y_edges[-1])
                if colorbar:
                    ax.figure.colorbar(mesh, ax=ax, label="fraction of events")
            ax.plot(centres, mean, "--", color="white", lw=1.8, label="mean")
            if theory and self._params is not None:
                fine = np.linspace(max(edges[0], 0.05), edges[-1], 60)
                curves = self._theory(fine)
                if curves is not None and kind == "pressure":
                    pt = np.where(curves["p_cf"] > 0, curves["p_cf"], np.nan)
                    ax.plot(fine, pt, "--", color="magenta", lw=1.5, label=r"theory $p_t$")
            if kind == "torque":
                good = np.flatnonzero(np.isfinite(mean))
                if good.size:
                    j = good[-1]
                    ax.plot(centres[good], mean[j] + 2 * np.log10(centres[good] / centres[j]),
                            "--", color="orange", lw=1.5, label=r"$\tau \sim \ell^2$")
            ax.set_xlabel(r"cell cylinder length $\ell$ [µm]")
            ax.set_ylabel(label)
            ax.set_xlim(edges[0], edges[-1])
            ax.legend(fontsize=7, frameon=False, labelcolor="white", loc="upper left")
        elif kind == "lengths":
            top = max(np.nanmax(self._hl) if self._hl.size else 1.0,
                      np.nanmax(self._l) if self._l.size else 1.0)
            bins = np.linspace(0.0, top, 30)
            ax.hist(self._hl, bins=bins, density=True, color="0.6", alpha=0.8,
                    label=rf"horizontal cells, $\langle\ell\rangle$ = "
                          f"{self.mean_horizontal_length:.2f} µm")
            ax.hist(self._l, bins=bins, density=True, histtype="step", color=RED, lw=1.8,
                    label=rf"reorientations, $\langle\ell_r\rangle$ = "
                          f"{self.mean_reorientation_length:.2f} µm")
            ax.axvline(self.mean_horizontal_length, color="0.4", ls="--", lw=1.0)
            ax.axvline(self.mean_reorientation_length, color=RED, ls="--", lw=1.0)
            ax.set_xlabel(r"cell cylinder length $\ell$ [µm]")
            ax.set_ylabel("probability density [1/µm]")
            ax.legend(fontsize=7, frameon=False)
        else:
            age = self._age[np.isfinite(self._age)] / 60.0
            ax.hist(age, bins=np.linspace(0.0, max(age.max() if age.size else 1.0, 1.0), 30),
                    color=BLUE)
            ax.axvline(self.division_window / 60.0, color=RED, ls="--",
                       label=f"{self.share_after_division:.0%} within "
                             f"{self.division_window / 60.0:g} min")
            ax.set_xlabel(r"time since birth $t_r - t_b$ [min]")
            ax.set_ylabel("events")
            ax.legend(fontsize=7, frameon=False)
        return ax


class ReorientationTrace(Analysis):
    """In-plane force and |n_z| of one cell against the time since it became vertical
    (Supplementary Fig. 5), sampled at the frames.

    Parameters
    ----------
    cell_id : the cell; default the reorienting cell whose event has the
        median length in the first run.
    """

    def __init__(self, cell_id: int | None = None) -> None:
        self.cell_id = cell_id

    def compute(self, data) -> "ReorientationTrace":
        run = as_runs(data)[0]
        if not run.has_field("id"):
            raise ConfigError("ReorientationTrace needs per-cell ids in the frames")
        events = ReorientationEvents().compute(run).event_sets[0]
        cid = self.cell_id
        if cid is None:
            if not len(events):
                raise ConfigError(f"run {run.name} has no reorientation events")
            cid = int(events.ids[np.argsort(events.lengths)[len(events) // 2]])
        t, f, nz = [], [], []
        for k in range(run.n_frames):
            cells = run.frame(k)
            hit = np.flatnonzero(cells["id"] == cid)
            if hit.size:
                i = hit[0]
                t.append(run.times[k])
                f.append(cells["force_inplane_sum"][i] if "force_inplane_sum" in cells
                         else np.nan)
                nz.append(verticality(cells["director"][i:i + 1])[0])
        if not t:
            raise ConfigError(f"cell id {cid} is not in any frame of {run.name}")
        row = np.flatnonzero(events.ids == cid)
        tv = events.extra.get("time_vertical")
        t0 = float(tv[row[0]]) if (tv is not None and row.size) else math.nan
        if not math.isfinite(t0):
            nz_a = np.asarray(nz)
            cross = np.flatnonzero(nz_a > REORIENTATION_NZ)
            t0 = float(t[cross[0]]) if cross.size else float(t[0])
        self._id, self._t0 = cid, t0
        self._t, self._f, self._nz = np.asarray(t), np.asarray(f), np.asarray(nz)
        return self._done()

    @result
    def cell_id_used(self) -> int:
        return self._id

    @result
    def times(self) -> np.ndarray:
        """Frame times [s] of the cell."""
        return self._t

    @result
    def time_vertical(self) -> float:
        """When |n_z| first exceeded 0.25 [s]."""
        return self._t0

    @result
    def forces(self) -> np.ndarray:
        return self._f

    @result
    def verticality(self) -> np.ndarray:
        return self._nz

    def plot(self, ax=None):
        """Force (green, left) and |n_z| (purple, right) versus t - t_vertical [min]."""
        self._require()
        ax = new_axes(ax)
        dt = (self._t - self._t0) / 60.0
        ax.plot(dt, self._f, "-o", color="#2e9d49", ms=3, label="in-plane force")
        ax.set_xlabel("time since becoming vertical [min]")
        ax.set_ylabel("total in-plane force [pN]", color="#2e9d49")
        ax.axvline(0.0, color=RED, ls="--", lw=1.0)
        twin = ax.twinx()
        twin.plot(dt, self._nz, "-o", color="#7b3fa0", ms=3)
        twin.set_ylabel(r"verticality $|n_z|$", color="#7b3fa0")
        twin.set_ylim(0.0, 1.05)
        ax.set_title(f"cell {self._id}", fontsize=9)
        return ax
