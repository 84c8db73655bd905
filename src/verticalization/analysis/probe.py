"""A Python-level probe of reorientation events at fine time resolution (Supplementary Figs. 5, 6).

The engine records these tables itself in every run (the recorder of
:mod:`verticalization.abm.events`; :meth:`ProbeResult.from_trajectory` reads them
back from a trajectory file).  This probe produces the same tables at the Python
level, as an independent check of the recorder and for runs made without it,
by stepping :meth:`Simulation.advance_to` at a fixed cadence over a window:

* the simulation is grown from the founder cell to ``t_start`` as the engine
  would (one call of ``advance_to``: the trajectory then differs from a stored
  run of the same seed, whose frame stops change the adaptive steps, but it is
  a run of the same model and statistics);
* every ``cadence`` seconds from ``t_start`` to ``t_end`` each cell's in-plane
  force sum, pressure (force over footprint perimeter), contact z-torque and
  ``|n_z|`` go into a per-cell ring buffer of ``buffer`` samples (memory
  bounded: cells x buffer);
* a cell is armed once seen with ``|n_z| <= 0.25``; its force peak since
  arming (or birth) is tracked, and at that peak its contact forces are
  recorded: for each touching neighbour, the in-plane part of the contact
  force on the cell, its direction from the cell's in-plane axis and its
  point of application along the axis (``s = F_n . F_r / |F_r|²``, exact for
  the paper's point contact, the torque-equivalent point for the smooth law);
* when an armed cell first exceeds ``|n_z| > 0.25`` its buffer is committed
  as the trace of the event and extended for ``after`` seconds.

Tables (plain dicts of 1-D arrays, one row per sample or contact, the event
index in ``event``; the format of ``docs/analysis.md`` "Event traces and
contact records"):

* ``events``: ``event``, ``id``, ``time`` (t_r, the sampled peak) [s],
  ``time_vertical`` [s], ``birth_time`` [s], ``length`` [µm] and ``pressure``
  [pN/µm], ``force_inplane_sum`` [pN], ``torque`` [pN µm] at t_r, ``complete``
  (1 when the trace reaches back to the cell's birth or arming);
* ``traces``: ``event``, ``time`` [s], ``force_inplane_sum`` [pN], ``pressure``
  [pN/µm], ``torque`` [pN µm], ``nz``;
* ``contacts``: ``event``, ``neighbour`` (id), ``force`` [pN] (in-plane
  magnitude), ``angle`` [rad] (direction of the force on the cell from its
  in-plane axis), ``position`` [µm] (along the axis from the centre).

The probe samples at its cadence, so t_r and p_r are sampled peaks (a
cadence of 1-2 s resolves the 10-50 s events).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from ..errors import ConfigError
from .base import check_positive
from .cells import footprint_perimeter

__all__ = ["ProbeResult", "probe_events", "contact_records", "TRACE_COLUMNS", "EVENT_COLUMNS",
           "CONTACT_COLUMNS"]

TRACE_COLUMNS = ("event", "time", "force_inplane_sum", "pressure", "torque", "nz")
EVENT_COLUMNS = ("event", "id", "time", "time_vertical", "birth_time", "length", "pressure",
                 "force_inplane_sum", "torque", "complete")
CONTACT_COLUMNS = ("event", "neighbour", "force", "angle", "position")
NZ_EVENT = 0.25


@dataclass
class ProbeResult:
    """The three tables of a probe (module docstring) and its settings."""

    events: dict[str, np.ndarray]
    traces: dict[str, np.ndarray]
    contacts: dict[str, np.ndarray]
    params: object = None
    settings: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(len(self.events["event"]))

    def save(self, path) -> None:
        """All tables in one ``.npz`` file (``events/...``, ``traces/...``, ``contacts/...``)."""
        arrays = {f"{t}/{k}": v for t, tab in (("events", self.events),
                                                ("traces", self.traces),
                                                ("contacts", self.contacts))
                  for k, v in tab.items()}
        arrays["params"] = np.array(self.params.to_json() if self.params is not None else "")
        arrays["settings"] = np.array(repr(self.settings))
        np.savez_compressed(path, **arrays)

    @classmethod
    def from_trajectory(cls, traj) -> "ProbeResult":
        """The tables the engine recorded in a run (a :class:`~verticalization.io.Trajectory`
        or a path): the reorientation events with their traces and contact records.

        ``events`` gains ``nz`` (|n_z| at t_r) and ``time`` is the peak over every accepted
        state, not a sampled one; ``birth_time`` comes from the division table (the
        initial cells: their first frame); ``complete`` is 1 when the trace's first sample
        is at the cell's birth.  Rows of ``traces`` and ``contacts`` are matched to events
        by cell id (each cell reorients at most once).  Raises ConfigError when the run
        recorded no traces (``--record off``, or a file written before the recorder).
        """
        from ..io import Trajectory

        own = not isinstance(traj, Trajectory)
        t = Trajectory(traj) if own else traj
        try:
            reo = t.events("reorientations")
            tr = t.events("traces")
            co = t.events("contacts")
            div = t.events("divisions")
            params = t.params
            meta = t.meta
            first = t.frame(0, ["id", "birth_time"]) if t.n_frames else None
            path = str(t.path)
            seed = t.seed
        finally:
            if own:
                t.close()
        run = meta.get("run", {}) if isinstance(meta.get("run"), dict) else {}
        spec = run.get("record")
        if len(tr["id"]) == 0 and (spec == "off" or len(reo["id"]) > 0):
            raise ConfigError(f"{path} holds no recorded event traces (record = "
                              f"{spec or 'not recorded: written before the recorder'}): "
                              f"run it with --record on, or use probe_events")
        ids = np.asarray(reo["id"], np.int64)
        n = ids.size
        index = {int(c): k for k, c in enumerate(ids)}
        birth = {}
        if first is not None:
            birth.update({int(c): float(b) for c, b in zip(first["id"], first["birth_time"])})
        for col in ("child_a", "child_b"):
            birth.update({int(c): float(x) for c, x in zip(div[col], div["time"])})
        births = np.array([birth.get(int(c), math.nan) for c in ids])

        def rows(tab, names):
            ev = np.array([index.get(int(c), -1) for c in tab["id"]], np.int64)
            keep = ev >= 0
            out = {"event": ev[keep]}
            out.update({k: np.asarray(tab[k])[keep] for k in names})
            order = np.lexsort((out["time"], out["event"])) if "time" in out \
                else np.argsort(out["event"], kind="stable")
            return {k: v[order] for k, v in out.items()}

        traces = rows(tr, TRACE_COLUMNS[1:])
        contacts = rows(co, CONTACT_COLUMNS[1:])
        start = np.full(n, np.inf)
        np.minimum.at(start, traces["event"], traces["time"])
        complete = (start <= births + 1e-3).astype(np.int64)
        events = {"event": np.arange(n, dtype=np.int64), "id": ids,
                  "time": np.asarray(reo["time"], float),
                  "time_vertical": np.asarray(reo["time_vertical"], float),
                  "birth_time": births, "length": np.asarray(reo["length"], float),
                  "pressure": np.asarray(reo["pressure"], float),
                  "force_inplane_sum": np.asarray(reo["force_inplane_sum"], float),
                  "torque": np.asarray(reo["torque"], float), "complete": complete,
                  "nz": np.asarray(reo["nz"], float)}
        settings = {"source": path, "seed": seed, "record": spec}
        return cls(events, traces, contacts, params, settings)

    @classmethod
    def load(cls, path) -> "ProbeResult":
        from ..params import ModelParams

        with np.load(path, allow_pickle=False) as z:
            tabs: dict[str, dict[str, np.ndarray]] = {"events": {}, "traces": {}, "contacts": {}}
            for key in z.files:
                if "/" in key:
                    t, k = key.split("/", 1)
                    tabs[t][k] = z[key]
            pj = str(z["params"])
        import json

        params = ModelParams.from_dict(json.loads(pj)) if pj else None
        return cls(tabs["events"], tabs["traces"], tabs["contacts"], params)


def contact_records(sim, index: int, tree=None, cells=None):
    """In-plane contact forces on the cell in slot ``index`` of a :class:`Simulation`:
    ``(neighbour ids, force [pN], angle [rad], position [µm])`` (module docstring)."""
    from ..abm.forces import pair_law
    from ..abm.layout import P_LAW, pack_params

    p = sim.params
    n = sim.n_cells
    pos, dirn, length = sim.pos[:n], sim.dirn[:n], sim.length[:n]
    if tree is None:
        tree = cKDTree(pos[:, :2])
    if cells is None:
        cells = sim.cells()
    # the engine's own pair law and parameter vector: Hertz contact plus the cell-cell adhesion
    # (adhesion_cc) and its range; a pair interacts where its energy is non-zero, as in the
    # engine's assembly (an adhering pair has negative energy)
    prm = pack_params(p)
    law = int(prm[P_LAW])
    reach = 0.5 * length[index] + 0.5 * float(length.max()) + 2.0 * p.radius \
        + p.adhesion_cutoff * p.radius
    out = np.zeros((2, 3))
    ids, forces, angles, where = [], [], [], []
    axis = dirn[index, :2]
    norm = float(np.hypot(*axis))
    axis = axis / norm if norm > 1e-12 else np.array([1.0, 0.0])
    perp = np.array([-axis[1], axis[0]])
    ri, ni, hi = pos[index], dirn[index], 0.5 * float(length[index])
    for j in tree.query_ball_point(pos[index, :2], reach):
        if j == index:
            continue
        w = ri - pos[j]
        e, f, gri, gni, _ = pair_law(law, w[0], w[1], w[2], ni[0], ni[1], ni[2], hi,
                                     dirn[j, 0], dirn[j, 1], dirn[j, 2], 0.5 * float(length[j]),
                                     prm)
        if e == 0.0:
            continue
        out[0] = np.multiply(f, gri)
        out[1] = np.multiply(f, gni)
        fr = out[0]
        fxy = fr[:2]
        mag = float(np.hypot(*fxy))
        if mag <= 0.0:
            continue
        s = float(out[1] @ fr / (fr @ fr)) if fr @ fr > 0 else 0.0
        ids.append(int(cells["id"][j]))
        forces.append(mag)
        angles.append(math.atan2(float(fxy @ perp), float(fxy @ axis)))
        where.append(min(max(s, -0.5 * length[index]), 0.5 * length[index]))
    return np.array(ids, np.int64), np.array(forces), np.array(angles), np.array(where)


def probe_events(params, seed: int, t_start: float, t_end: float, cadence: float = 2.0,
                 after: float = 120.0, buffer: float = 45.0 * 60.0, sim=None,
                 progress=None) -> ProbeResult:
    """Traces and contact records of the reorientation events of one run between
    ``t_start`` and ``t_end`` [s] (module docstring).

    ``cadence`` [s] between samples; ``after`` [s] of trace kept after ``|n_z|`` first
    exceeds 0.25; ``buffer`` [s] of history kept per cell before it (the ring buffer's
    length is ``buffer / cadence`` samples); ``sim`` an existing
    :class:`~verticalization.abm.simulation.Simulation` at or before ``t_start``
    (default: grown from the founder with ``seed``).
    """
    from ..abm.simulation import Simulation

    cadence = check_positive("cadence", cadence, "s")
    after = float(after)
    if not (math.isfinite(t_start) and math.isfinite(t_end) and t_end > t_start >= 0):
        raise ConfigError(f"window ({t_start!r}, {t_end!r}) must satisfy 0 <= t_start < t_end [s]")
    n_buf = max(int(round(check_positive("buffer", buffer, "s") / cadence)), 2)
    if sim is None:
        sim = Simulation(params, seed=seed)
    if sim.time > t_start + 1e-9:
        raise ConfigError(f"the simulation is at t = {sim.time:g} s, after t_start = {t_start:g} s")
    sim.advance_to(float(t_start))
    R = params.radius
    bufs: dict[int, deque] = {}
    armed: dict[int, bool] = {}
    peak: dict[int, tuple] = {}
    seen_first: dict[int, float] = {}
    open_ev: dict[int, tuple[int, float]] = {}  # id -> (event index, stop time)
    done: set[int] = set()
    events = {k: [] for k in EVENT_COLUMNS}
    traces = {k: [] for k in TRACE_COLUMNS}
    contacts = {k: [] for k in CONTACT_COLUMNS}
    t = float(t_start)
    while True:
        cells = sim.cells()
        n = len(cells["id"])
        ids = cells["id"]
        nz = np.abs(cells["director"][:, 2])
        f = cells["force_inplane_sum"]
        per = footprint_perimeter(cells["length"], cells["director"], R)
        p = f / per
        tau = cells["contact_torque"]
        tree = None
        for i in range(n):
            cid = int(ids[i])
            row = (t, float(f[i]), float(p[i]), float(tau[i]), float(nz[i]))
            if cid in open_ev:
                k, stop = open_ev[cid]
                for col, v in zip(TRACE_COLUMNS, (k,) + row):
                    traces[col].append(v)
                if t >= stop:
                    del open_ev[cid]
                continue
            if cid in done:
                continue
            if cid not in bufs:
                bufs[cid] = deque(maxlen=n_buf)
                seen_first[cid] = t
                armed[cid] = False
            bufs[cid].append(row)
            if nz[i] <= NZ_EVENT:
                if not armed[cid]:
                    armed[cid] = True
                    peak[cid] = (-math.inf,)
            if not armed[cid]:
                continue
            if f[i] > peak[cid][0]:
                if tree is None:
                    tree = cKDTree(sim.pos[:n, :2])
                rec = contact_records(sim, i, tree, cells)
                peak[cid] = (float(f[i]), t, float(p[i]), float(tau[i]),
                             float(cells["length"][i]), rec)
            if nz[i] > NZ_EVENT:
                k = len(events["event"])
                fk, tk, pk, tauk, lk, rec = peak[cid]
                birth = float(cells["birth_time"][i])
                hist = list(bufs[cid])
                # the trace reaches back to birth: born inside the window, no overflow
                complete = 1 if (seen_first[cid] <= birth + cadence + 1e-9
                                 and len(hist) < n_buf) else 0
                for col, v in zip(EVENT_COLUMNS, (k, cid, tk, t, birth, lk, pk, fk, tauk,
                                                  complete)):
                    events[col].append(v)
                for h in hist:
                    for col, v in zip(TRACE_COLUMNS, (k,) + h):
                        traces[col].append(v)
                for j in range(len(rec[0])):
                    for col, v in zip(CONTACT_COLUMNS, (k, rec[0][j], rec[1][j], rec[2][j],
                                                        rec[3][j])):
                        contacts[col].append(v)
                open_ev[cid] = (k, t + after)
                done.add(cid)
                del bufs[cid]
        if progress is not None:
            progress(t)
        if t >= t_end - 1e-9:
            break
        t = min(t + cadence, float(t_end))
        sim.advance_to(t)
        alive = set(int(x) for x in sim.cells()["id"]) if len(bufs) > 4 * sim.n_cells else None
        if alive is not None:  # drop the buffers of removed cells
            for cid in [c for c in bufs if c not in alive]:
                del bufs[cid]
    dtypes = {"event": np.int64, "id": np.int64, "neighbour": np.int64, "complete": np.int64}
    conv = (lambda tab: {k: np.asarray(v, dtype=dtypes.get(k, np.float64))
                         for k, v in tab.items()})
    return ProbeResult(conv(events), conv(traces), conv(contacts), params,
                       {"seed": seed, "t_start": t_start, "t_end": t_end, "cadence": cadence,
                        "after": after, "buffer": buffer})
