"""The one stateful driver of the agent-based model.

:class:`Simulation` owns the cell arrays, the integrator state, the random
generator and the event tables, and runs the compiled loop of
:mod:`.integrator`.  ``advance_to(t)`` does::

    advance(t)                   # compiled: steps, divisions, removals, events
        on NEED_CAPACITY: double the cell arrays, continue
        on NEED_PAIRS:    grow the pair buffer, continue
        on FLUSH_EVENTS:  move the event rows to the tables / file, continue
        on ERR_*:         raise IntegrationError (time, cell, quantity)

and ``advance_steps(k)`` the same with no end time and a stop after k accepted steps.

The frame loop over it (frames, checkpoints, progress, interrupts) is
:func:`verticalization.runs.run_frames`; ``run()`` is a thin wrapper over it.

Initial condition (Methods): one cell of cylinder length ``founder_l``,
horizontal along x, at the rest penetration delta0 of a free cell, with a
growth rate drawn from N(<alpha>, (0.2 <alpha>)²) (redrawn if not positive).
"""

from __future__ import annotations

import json
import math
import time as _time
from typing import Any

import numpy as np

from ..errors import ConfigError, IntegrationError
from ..params import ModelParams
from ..substrate import Substrate
from . import integrator as ig
from . import layout as lay
from .layout import ENGINE, EVENTS, Layout, State, pack_params
from .neighbours import build_pairs
from .recording import MAX_CONTACTS, RecordSettings
from .rng import seed_state
from .topology import draw_growth_rate, init_cell

__all__ = ["Simulation"]

#: ``{kind: ((name, offset, width), ...)}`` of the event rows (from the layout).
EVENT_COLUMNS = {kind: tuple((c.name, ENGINE.offset(kind, c.name), c.width) for c in cols)
                 for kind, cols in EVENTS.items()}
_INT_COLUMNS = {kind: {c.name for c in cols if c.dtype == "i8"} for kind, cols in EVENTS.items()}
_WIDTH = {kind: ENGINE.width(kind) for kind in EVENTS}
_NO_STEP_LIMIT = 2**62   # max_steps of advance(): none
_NO_END = np.inf         # t_end of advance() for advance_steps: none
# Checkpointed tables and the layout table each is read by.
_CKPT_TABLES = {"cf": "cell_float", "ci": "cell_int", "ist": "int_state", "rst": "real_state"}
_PER_CELL = ("pos", "dirn", "length", "cf", "ci", "ref_pos", "ref_dir", "ref_len", "noise")


def _rows_to_table(kind: str, rows: np.ndarray) -> dict[str, np.ndarray]:
    out = {}
    for name, col, width in EVENT_COLUMNS[kind]:
        block = rows[:, col:col + width]
        if width == 1:
            block = block[:, 0]
        if name in _INT_COLUMNS[kind]:
            block = block.astype(np.int64)
        out[name] = np.ascontiguousarray(block)
    return out


def _legacy_layout() -> dict[str, list[list]]:
    """The layout of checkpoints written before the layout was stored (schema 1)."""
    def first(table: str, width: int) -> list[list]:
        out, used = [], 0
        for c in ENGINE.columns(table):
            if used >= width:
                break
            out.append([c.name, c.width])
            used += c.width
        return out
    return {"cf": first("cell_float", 18), "ci": first("cell_int", 3),
            "ist": first("int_state", 14), "rst": first("real_state", 3)}


def set_threads(n: int | None) -> int:
    """Use ``n`` threads in the parallel kernels (None: all that numba was started with,
    ``NUMBA_NUM_THREADS``); returns the number in use.  Results do not depend on it."""
    import numba

    top = numba.config.NUMBA_NUM_THREADS
    if n is None:
        n = top
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= top:
        raise ConfigError(f"threads={n!r} is not allowed: use an integer from 1 to {top} "
                          f"(NUMBA_NUM_THREADS)")
    numba.set_num_threads(int(n))
    return int(n)


class Simulation:
    """A growing biofilm of the agent-based model.

    Parameters
    ----------
    params : ModelParams
        The model (see :func:`verticalization.preset`).
    seed : int
        Seed of the generator of growth rates and noise.
    capacity : int
        Initial size of the cell arrays (grown automatically).
    record : the event recorder's settings (:class:`.recording.RecordSettings`, or a
        string of :meth:`~.recording.RecordSettings.parse`: ``"off"``, ``"2s,10min,10min"``;
        default on with the defaults).  Run-level, not model physics: the dynamics do not
        depend on it.  The recorded tables: :meth:`event_table` ``"traces"`` and
        ``"contacts"``.
    """

    def __init__(self, params: ModelParams, seed: int = 0, capacity: int = 64, *,
                 layout: Layout | None = None, record: RecordSettings | str | bool | None = None
                 ) -> None:
        if not isinstance(params, ModelParams):
            raise ConfigError(f"params must be a ModelParams, got {type(params).__name__}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ConfigError(f"seed={seed!r} is not allowed: use an integer >= 0")
        layout = ENGINE if layout is None else layout
        if not isinstance(layout, Layout) or not layout.extends(ENGINE):
            raise ConfigError("layout must be the engine's layout or one extended from it "
                              "(Layout.extended): the compiled kernels address its columns")
        self.layout = layout
        self.params = params
        self.seed = int(seed)
        self.prm = pack_params(params)
        self.record = RecordSettings() if record is None else RecordSettings.parse(record)
        self.prm[lay.P_RECORD] = 1.0 if self.record.enabled else 0.0
        self.prm[lay.P_REC_CADENCE] = self.record.cadence
        self.prm[lay.P_REC_AFTER] = self.record.after
        self.rng = seed_state(self.seed)
        self.ist = np.zeros(layout.width("int_state"), dtype=np.int64)
        self.rst = np.zeros(layout.width("real_state"))
        self.cf_init = layout.init_row("cell_float")
        self.ci_init = layout.init_row("cell_int")
        self.rst[lay.R_DT] = params.dt_initial
        self._alloc(max(int(capacity), 8))
        self._alloc_pairs(256)
        self.events: dict[str, list[np.ndarray]] = {k: [] for k in EVENT_COLUMNS}
        self.wall_time = 0.0
        R = params.radius
        alpha = draw_growth_rate(self.rng, self.prm[lay.P_ALPHA], self.prm[lay.P_ALPHA_SD])
        self.pos[0] = (0.0, 0.0, R - params.delta0)
        self.dirn[0] = (1.0, 0.0, 0.0)
        init_cell(self.state(), 0, 0, -1, 0.0, params.founder_l, alpha)
        self.ist[lay.S_N] = 1
        self.ist[lay.S_NEXT_ID] = 1
        self.ist[lay.S_REBUILD] = 1

    @classmethod
    def from_cells(cls, params: ModelParams, position, director, length, seed: int = 0,
                   growth_rate=None, *, layout: Layout | None = None,
                   record: RecordSettings | str | bool | None = None) -> "Simulation":
        """A simulation starting from given cells instead of one founder.

        ``position`` (N, 3) [µm], ``director`` (N, 3) (normalised here),
        ``length`` (N,) [µm] below the division length, ``growth_rate`` (N,)
        [1/s] (default: drawn as at birth).  Ids are 0..N-1, parents -1.
        """
        pos = np.asarray(position, dtype=float).reshape(-1, 3)
        dirn = np.asarray(director, dtype=float).reshape(-1, 3)
        ln = np.asarray(length, dtype=float).reshape(-1)
        n = len(pos)
        if n == 0 or dirn.shape != pos.shape or ln.shape != (n,):
            raise ConfigError(f"position {pos.shape}, director {dirn.shape} and length "
                              f"{ln.shape} must be (N, 3), (N, 3) and (N,) with N >= 1")
        norms = np.linalg.norm(dirn, axis=1)
        if not np.all(np.isfinite(pos)) or not np.all(norms > 0) or not np.all(np.isfinite(ln)):
            raise ConfigError("position, director and length must be finite, directors non-zero")
        if np.any(ln <= 0) or np.any(ln >= params.division_length):
            raise ConfigError(f"length must lie in (0, {params.division_length:g}) µm, the "
                              f"division length; got {ln.min():g} .. {ln.max():g}")
        sim = cls(params, seed, capacity=2 * n + 8, layout=layout, record=record)
        st = sim.state()
        for i in range(n):
            if growth_rate is None:
                alpha = draw_growth_rate(sim.rng, sim.prm[lay.P_ALPHA], sim.prm[lay.P_ALPHA_SD])
            else:
                alpha = float(np.asarray(growth_rate, dtype=float).reshape(-1)[i])
                if not alpha > 0:
                    raise ConfigError(f"growth_rate[{i}]={alpha!r} must be > 0 [1/s]")
            init_cell(st, i, i, -1, 0.0, ln[i], alpha)
        sim.pos[:n] = pos
        sim.dirn[:n] = dirn / norms[:, None]
        # A cell that starts tilted has not reoriented: armed once it lies down.
        sim.ci[:n, lay.I_REORIENTED] = np.where(np.abs(sim.dirn[:n, 2]) > 0.25,
                                                lay.BORN_TILTED, 0)
        sim.ist[lay.S_N] = n
        sim.ist[lay.S_NEXT_ID] = n
        sim.ist[lay.S_REBUILD] = 1
        return sim

    # --- storage ------------------------------------------------------------------------
    def state(self) -> State:
        """The engine state as the compiled loop takes it (views of this object's arrays)."""
        return State(**{name: getattr(self, name) for name in State._fields})

    def _alloc(self, cap: int) -> None:
        old = getattr(self, "pos", None)
        n = int(self.ist[lay.S_N]) if old is not None else 0
        new = {
            "pos": np.zeros((cap, 3)), "dirn": np.zeros((cap, 3)), "length": np.zeros(cap),
            "cf": np.zeros((cap, self.layout.width("cell_float"))),
            "ci": np.zeros((cap, self.layout.width("cell_int")), dtype=np.int64),
            "ref_pos": np.zeros((cap, 3)), "ref_dir": np.zeros((cap, 3)),
            "ref_len": np.zeros(cap), "noise": np.zeros((cap, 6)),
            "diag": np.zeros((cap, lay.N_DIAG)), "pair_start": np.zeros(cap + 1, np.int64),
        }
        for name, arr in new.items():
            if old is not None:
                arr[:n + (name == "pair_start")] = getattr(self, name)[:n + (name == "pair_start")]
            setattr(self, name, arr)
        self.cell_buf = np.zeros((cap, 8))
        self.work = np.zeros((10, cap, 8))
        self.stage_pos, self.stage_dir = np.zeros((cap, 3)), np.zeros((cap, 3))
        self.stage_len = np.zeros(cap)
        ev = 2 * cap + 64
        self.ev_div = np.zeros((ev, lay.EV_DIV))
        self.ev_rem = np.zeros((ev, lay.EV_REM))
        self.ev_reo = np.zeros((ev, lay.EV_REO))
        # The recorder's ring buffers and contact records (one row each when it is off).
        on = self.record.enabled
        L = self.record.buffer_length
        K = MAX_CONTACTS if on else 1
        trace = np.zeros((cap if on else 1, L, lay.TRACE_SAMPLE), dtype=np.float32)
        crec = np.zeros((cap if on else 1, K, lay.CONTACT_RECORD))
        if old is not None and on:
            trace[:n] = self.trace[:n]
            crec[:n] = self.contact_rec[:n]
        self.trace, self.contact_rec = trace, crec
        self.ev_trace = np.zeros((64 * (L + 1) if on else 1, lay.EV_TRACE))
        self.ev_contact = np.zeros((64 * K if on else 1, lay.EV_CONTACT))
        if old is not None:
            # Pending rows were flushed before any reallocation.
            assert self.ist[lay.S_NDIV] == self.ist[lay.S_NREM] == self.ist[lay.S_NREO] == 0
            assert self.ist[lay.S_NTRACE] == self.ist[lay.S_NCONTACT] == 0

    def _alloc_pairs(self, cap: int) -> None:
        self.pairs = np.zeros((cap, 2), dtype=np.int32)
        self.pair_entry = np.zeros(2 * cap, dtype=np.int64)
        self.pair_out = np.zeros((cap, 5, 3))

    # --- read-only views ----------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.rst[ig.R_T])

    @property
    def n_cells(self) -> int:
        return int(self.ist[ig.S_N])

    @property
    def stats(self) -> dict[str, float]:
        """Accepted and rejected steps, force evaluations, list rebuilds, wall time."""
        return {
            "steps": int(self.ist[ig.S_STEPS]), "rejected": int(self.ist[ig.S_REJECTED]),
            "force_evaluations": int(self.ist[ig.S_EVALS]),
            "rebuilds": int(self.ist[ig.S_REBUILDS]), "dt": float(self.rst[ig.R_DT]),
            "list_stale": int(self.ist[lay.S_STALE]),
            "pair_checks": int(self.ist[lay.S_CHECKS]),
            "missed_pairs": int(self.ist[lay.S_MISSED]),
            "contacts_dropped": int(self.ist[lay.S_CDROP]),
            "refined_steps": int(self.ist[lay.S_REFINED]),
            "subset_evaluations": int(self.ist[lay.S_SUB_EVALS]),
            "subset_cells": int(self.ist[lay.S_SUB_CELLS]),
            "widened": int(self.ist[lay.S_WIDENED]),
            "stiff_estimates": int(self.ist[lay.S_STIFF_EST]),
            "split_steps": int(self.ist[lay.S_SPLIT]),
            "stiff_cells": int(self.ci[:self.n_cells, lay.I_STIFF].sum()),
            "wall_time": self.wall_time,
        }

    def cells(self) -> dict[str, np.ndarray]:
        """The per-cell fields of docs/architecture.md at the current state."""
        n = self.n_cells
        diag = np.zeros((max(n, 1), lay.N_DIAG))
        pairs, npairs = self._current_pairs()
        ig.evaluate_frame(self.pos, self.dirn, self.length, n, pairs, npairs, self.prm, diag)
        diag = diag[:n]
        nz = self.dirn[:n, 2]
        fnz = diag[:, lay.D_FN + 2]
        if self.params.substrate != "plane":  # relative to the local normal
            nu = Substrate.of(self.params).normal(self.pos[:n])
            nz = np.sum(self.dirn[:n] * nu, axis=1)
            fnz = np.sum(diag[:, lay.D_FN:lay.D_FN + 3] * nu, axis=1)
        return {
            "id": self.ci[:n, ig.I_ID].copy(),
            "parent": self.ci[:n, ig.I_PARENT].copy(),
            "position": self.pos[:n].copy(),
            "director": self.dirn[:n].copy(),
            "length": self.length[:n].copy(),
            "growth_rate": self.cf[:n, ig.C_ALPHA].copy(),
            "birth_time": self.cf[:n, ig.C_BIRTH].copy(),
            "force_inplane_sum": diag[:, lay.D_FSUM].copy(),
            "contact_force": diag[:, lay.D_FORCE:lay.D_FORCE + 3].copy(),
            "contact_torque": np.abs(fnz)
            * np.sqrt(np.clip(1.0 - nz**2, 0.0, None)),
            "n_contacts": diag[:, lay.D_NCONTACT].astype(np.int32),
        }

    def _current_pairs(self) -> tuple[np.ndarray, int]:
        if self.ist[lay.S_REBUILD] == 0 and ig.covered(self.state(), self.pos, self.dirn,
                                                       self.length):
            return self.pairs, int(self.ist[lay.S_NPAIRS])
        buf = np.zeros((max(256, 8 * self.n_cells), 2), dtype=np.int32)
        while True:
            count = build_pairs(self.pos, self.dirn, self.length, self.n_cells,
                                0.5 * ig.pair_range(self.prm), self.prm[lay.P_SKIN], buf)
            if count >= 0:
                return buf, count
            buf = np.zeros((2 * -count, 2), dtype=np.int32)

    def set_external_force(self, index: int, force=(0.0, 0.0, 0.0),
                           director_force=(0.0, 0.0, 0.0)) -> None:
        """Apply a constant external load to the cell in slot ``index``.

        ``force`` [pN] adds to F_r and ``director_force`` [pN µm] to F_n from
        the next step on, until changed; a torque τ (pN µm, about the centre)
        enters as ``director_force = τ × n``.  Daughters start unloaded.
        """
        if not 0 <= index < self.n_cells:
            raise ConfigError(f"index={index!r} is not a cell slot: allowed 0..{self.n_cells - 1}")
        load = np.concatenate([np.asarray(force, float).reshape(3),
                               np.asarray(director_force, float).reshape(3)])
        if not np.all(np.isfinite(load)):
            raise ConfigError(f"external load {load.tolist()} must be finite")
        self.cf[index, lay.C_EXT:lay.C_EXT + 3] = load[:3]
        self.cf[index, lay.C_EXT_N:lay.C_EXT_N + 3] = load[3:]
        self.ist[lay.S_K1] = 0  # the next step draws its fixed forces anew

    def check_pairs(self, enable: bool = True) -> None:
        """Debug mode: check the pair list against brute force at every force evaluation.

        Counts the checked evaluations and the pairs within interaction range missing from
        the list in :attr:`stats` (``pair_checks``, ``missed_pairs``; the latter is 0 by
        construction).  O(N²) per evaluation: for tests and small colonies only.
        """
        self.prm[lay.P_CHECK] = 1.0 if enable else 0.0

    def event_table(self, kind: str) -> dict[str, np.ndarray]:
        """All events of ``kind`` so far (divisions, removals, reorientations) or the
        recorder's rows (traces, contacts; :mod:`.events`)."""
        if kind not in EVENT_COLUMNS:
            raise ConfigError(f"event kind {kind!r} is not known: allowed "
                              f"{', '.join(EVENT_COLUMNS)}")
        rows = self.events[kind]
        block = np.concatenate(rows) if rows else np.zeros((0, _WIDTH[kind]))
        return _rows_to_table(kind, block)

    # --- running ------------------------------------------------------------------------
    def advance_to(self, t_end: float, writer: Any = None) -> None:
        """Integrate to ``t_end`` [s], handling every request of the compiled loop."""
        if not math.isfinite(t_end):
            raise ConfigError(f"t_end={t_end!r} is not finite")
        self._advance(float(t_end), _NO_STEP_LIMIT, writer)

    def advance_steps(self, steps: int = 1, writer: Any = None) -> None:
        """Take exactly ``steps`` accepted steps (the step sizes the stepper chooses, as in
        :meth:`advance_to`: stopping here changes no bit of the trajectory).  For looking at
        single steps: after it, ``stats``, ``rst[R_DT]`` and the stepper's scratch describe
        the last accepted step."""
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise ConfigError(f"steps={steps!r} must be an integer >= 1")
        self._advance(_NO_END, int(self.ist[lay.S_STEPS]) + int(steps), writer)

    def _advance(self, t_end: float, max_steps: int, writer: Any) -> None:
        start = _time.perf_counter()
        try:
            while True:
                status = ig.advance(t_end, self.state(), max_steps)
                if status == ig.DONE:
                    self._flush_events(writer)
                    return
                if status == ig.NEED_CAPACITY:
                    self._flush_events(writer)
                    self._alloc(2 * self.pos.shape[0])
                elif status == ig.NEED_PAIRS:
                    need = int(self.ist[lay.S_NPAIRS])
                    self._alloc_pairs(int(1.5 * need) + 64)
                    self.ist[lay.S_NPAIRS] = 0
                elif status == ig.FLUSH_EVENTS:
                    self._flush_events(writer)
                else:
                    self._flush_events(writer)
                    raise self._integration_error(status)
        finally:
            self.wall_time += _time.perf_counter() - start

    def _integration_error(self, status: int) -> IntegrationError:
        t = self.time
        if status == ig.ERR_NAN:
            i = int(self.ist[ig.S_ERR_CELL])
            what = "position" if self.ist[ig.S_ERR_WHAT] == ig.WHAT_POSITION else "director"
            cid = int(self.ci[i, ig.I_ID])
            return IntegrationError(
                f"non-finite {what} of cell id {cid} at t={t:.6g} s ({self.n_cells} cells); "
                f"the step fell below dt_min={self.params.dt_min:g} s")
        return IntegrationError(
            f"step size collapsed below dt_min={self.params.dt_min:g} s at t={t:.6g} s "
            f"({self.n_cells} cells, error ratio {self.rst[ig.R_ERR]:.3g}); loosen atol="
            f"{self.params.atol:g} µm or use contact_law='smooth'")

    def _flush_events(self, writer: Any) -> None:
        for kind, counter, buf in (("divisions", ig.S_NDIV, self.ev_div),
                                   ("removals", ig.S_NREM, self.ev_rem),
                                   ("reorientations", ig.S_NREO, self.ev_reo),
                                   ("traces", lay.S_NTRACE, self.ev_trace),
                                   ("contacts", lay.S_NCONTACT, self.ev_contact)):
            count = int(self.ist[counter])
            if count == 0:
                continue
            rows = buf[:count].copy()
            self.events[kind].append(rows)
            if writer is not None:
                writer.append_events(kind, _rows_to_table(kind, rows))
            self.ist[counter] = 0

    def run(self, t_end: float, frame_interval: float | None = None, writer: Any = None,
            progress: bool | None = None, checkpoint_every: float | None = None,
            checkpoint_wall: float | None = None, log_interval: float = 30.0,
            max_cells: int | None = None) -> "Simulation":
        """Run to ``t_end`` [s], writing a frame every ``frame_interval`` [s] (default: one
        frame at ``t_end``) to ``writer`` (a TrajectoryWriter, or None).

        A thin wrapper over :func:`verticalization.runs.run_frames`, which documents the
        frame loop, the checkpoint schedule (``checkpoint_every`` simulated seconds,
        ``checkpoint_wall`` wall-clock seconds; both None: after every frame), the
        progress output (``progress`` None/True shown, False silent; ``log_interval``),
        ``max_cells`` and interrupts (SIGINT/SIGTERM finish the frame, write it and a
        checkpoint, then raise :class:`~verticalization.runs.RunInterrupted`, a
        KeyboardInterrupt).
        """
        from ..runs import RunPlan, run_frames

        if frame_interval is None:
            frame_interval = t_end - self.time
        plan = RunPlan(t_end, frame_interval, checkpoint_every, checkpoint_wall, log_interval,
                       max_cells)
        return run_frames(self, plan, writer, progress)

    @staticmethod
    def resume(path, t_end: float | None = None, **options: Any):
        """Continue the run in the trajectory file ``path`` from its checkpoint
        (:func:`verticalization.runs.resume`; ``t_end`` [s] extends it); returns the path."""
        from ..runs import resume

        return resume(path, t_end=t_end, **options)

    # --- checkpoints --------------------------------------------------------------------
    def checkpoint(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Arrays and attributes that resume this run bit for bit.

        The arrays are the live rows of the per-cell state, the pair list, the
        integrator state, the generator and ``layout`` (the JSON of
        :meth:`.layout.Layout.describe` for the checkpointed tables, as uint8), by which
        :meth:`from_checkpoint` maps the columns by name; and the recorder's settings,
        ring buffers and contact records (``record``, ``trace_samples``,
        ``contact_records``).
        """
        n = self.n_cells
        arrays = {name: getattr(self, name)[:n].copy() for name in _PER_CELL}
        arrays["pairs"] = self.pairs[: int(self.ist[lay.S_NPAIRS])].copy()
        arrays["ist"] = self.ist.copy()
        arrays["rst"] = self.rst.copy()
        arrays["rng"] = self.rng.copy()
        # The recorder: its settings, and the ring buffers (oldest sample first, cell by
        # cell, trace_count samples each) and contact records (contact_count each).
        arrays["record"] = self.record.to_array()
        arrays["trace_samples"], arrays["contact_records"] = self._recorder_rows()
        described = self.layout.describe()
        text = json.dumps({key: described[table] for key, table in _CKPT_TABLES.items()})
        arrays["layout"] = np.frombuffer(text.encode("utf-8"), dtype=np.uint8).copy()
        attrs = {"seed": self.seed, "params": self.params.to_json()}
        return arrays, attrs

    @classmethod
    def from_checkpoint(cls, params: ModelParams, seed: int, arrays: dict[str, np.ndarray],
                        *, layout: Layout | None = None) -> "Simulation":
        """Rebuild a simulation from :meth:`checkpoint`'s arrays.

        Columns are matched by name with the checkpoint's stored layout (a checkpoint
        without one has the layout of the first file schema); columns the checkpoint
        lacks keep their newborn value, columns this layout lacks are dropped.
        """
        record = (RecordSettings.from_array(arrays["record"]) if "record" in arrays
                  else RecordSettings())
        sim = cls(params, seed, layout=layout, record=record)
        if "layout" in arrays:
            stored = json.loads(np.asarray(arrays["layout"], np.uint8).tobytes().decode("utf-8"))
        else:
            stored = _legacy_layout()
        ist = _by_name(np.asarray(arrays["ist"]).reshape(1, -1), stored["ist"],
                       sim.layout, "int_state", np.zeros((1, sim.ist.size), np.int64))[0]
        n = int(ist[lay.S_N])
        sim._alloc(max(2 * n, 64))
        for name in _PER_CELL:
            key = {"cf": "cf", "ci": "ci"}.get(name)
            if key is None:
                getattr(sim, name)[:n] = arrays[name]
            else:
                init = sim.cf_init if key == "cf" else sim.ci_init
                getattr(sim, name)[:n] = _by_name(np.asarray(arrays[name]), stored[key],
                                                  sim.layout, _CKPT_TABLES[key],
                                                  np.tile(init, (n, 1)))
        pairs = np.asarray(arrays["pairs"])
        sim._alloc_pairs(max(256, 2 * len(pairs)))
        sim.pairs[: len(pairs)] = pairs
        sim.ist[:] = ist
        sim.rst[:] = _by_name(np.asarray(arrays["rst"]).reshape(1, -1), stored["rst"],
                              sim.layout, "real_state", np.zeros((1, sim.rst.size)))[0]
        sim.rng[:] = arrays["rng"]
        has_columns = any(name == "trace_count" for name, _ in stored["ci"])
        sim._restore_recorder(arrays.get("trace_samples") if has_columns else None,
                              arrays.get("contact_records") if has_columns else None)
        ig.reindex(sim.state())
        return sim

    def _recorder_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """Ring buffers in logical order and contact records of the live cells, stacked."""
        n = self.n_cells
        if not self.record.enabled or n == 0:
            return (np.zeros((0, lay.TRACE_SAMPLE), np.float32),
                    np.zeros((0, lay.CONTACT_RECORD)))
        L = self.trace.shape[1]
        count = self.ci[:n, lay.I_TR_COUNT]
        head = self.ci[:n, lay.I_TR_HEAD]
        k = np.arange(L)
        # Slot of the k-th oldest sample of each cell; keep k < count.
        slots = (head[:, None] - count[:, None] + k[None, :]) % L
        keep = k[None, :] < count[:, None]
        rows = self.trace[np.arange(n)[:, None], slots][keep]
        crec = self.contact_rec[:n][np.arange(self.contact_rec.shape[1])[None, :]
                                    < self.ci[:n, lay.I_CREC][:, None]]
        return rows.astype(np.float32), crec

    def _restore_recorder(self, samples, records) -> None:
        """Refill the ring buffers from :meth:`_recorder_rows` (their samples in the slots
        they held, so the heads and the buffers are as checkpointed)."""
        n = self.n_cells
        if not self.record.enabled or samples is None or records is None:
            # Recording starts now (a checkpoint without the recorder's buffers or its
            # columns): empty buffers.
            self.ci[:n, lay.I_TR_COUNT] = 0
            self.ci[:n, lay.I_TR_HEAD] = 0
            self.ci[:n, lay.I_CREC] = 0
            return
        L = self.trace.shape[1]
        count = self.ci[:n, lay.I_TR_COUNT]
        head = self.ci[:n, lay.I_TR_HEAD]
        if int(count.sum()) != len(samples) or int(self.ci[:n, lay.I_CREC].sum()) != len(records):
            raise ConfigError("checkpoint recorder buffers do not match its cell rows")
        if np.any((count > L) | (head < 0) | (head >= L)):
            raise ConfigError(f"checkpoint ring buffers do not fit the recorder's {L} samples "
                              "per cell")
        # Each sample back into the slot it held, (head - count + k) mod L for the k-th
        # oldest, and the heads as they were: the resumed state is the uninterrupted one
        # bit for bit (refilling from slot 0 would rotate the buffers and their heads).
        k = np.arange(L)
        keep = k[None, :] < count[:, None]
        slots = (head[:, None] - count[:, None] + k[None, :]) % L
        rows_i, rows_k = np.nonzero(keep)
        self.trace[rows_i, slots[rows_i, rows_k]] = np.asarray(samples, np.float32)
        K = self.contact_rec.shape[1]
        keep = np.arange(K)[None, :] < self.ci[:n, lay.I_CREC][:, None]
        rows_i, rows_k = np.nonzero(keep)
        self.contact_rec[rows_i, rows_k] = np.asarray(records, float)


def _by_name(block: np.ndarray, stored: list, layout: Layout, table: str,
             out: np.ndarray) -> np.ndarray:
    """Copy the columns of ``block`` (laid out as ``stored``: [[name, width], ...]) into
    ``out`` (laid out as ``layout``'s ``table``) by name."""
    col = 0
    names = {c.name: c for c in layout.columns(table)}
    for name, width in stored:
        c = names.get(name)
        if c is not None:
            if c.width != width:
                raise ConfigError(f"checkpoint column {name!r} of {table} has width {width}, "
                                  f"this engine's {c.width}")
            o = layout.offset(table, name)
            out[:, o:o + width] = block[:, col:col + width]
        col += width
    return out


