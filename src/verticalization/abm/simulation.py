"""The one stateful driver of the agent-based model.

:class:`Simulation` owns the cell arrays, the integrator state, the random
generator and the event tables, and runs the compiled loop of
:mod:`.integrator`.  ``advance_to(t)`` does::

    advance(t)                   # compiled: steps, divisions, removals, events
        on NEED_CAPACITY: double the cell arrays, continue
        on NEED_PAIRS:    grow the pair buffer, continue
        on FLUSH_EVENTS:  move the event rows to the tables / file, continue
        on ERR_*:         raise IntegrationError (time, cell, quantity)

The frame loop over it (frames, checkpoints, progress, interrupts) is
:func:`verticalization.runs.run_frames`; ``run()`` is a thin wrapper over it.

Initial condition (Methods): one cell of cylinder length ``founder_l``,
horizontal along x, at the rest penetration delta0 of a free cell, with a
growth rate drawn from N(<alpha>, (0.2 <alpha>)²) (redrawn if not positive).
"""

from __future__ import annotations

import math
import time as _time
from typing import Any

import numpy as np

from ..errors import ConfigError, IntegrationError
from ..params import ModelParams
from . import integrator as ig
from .forces import pack_params
from .neighbours import build_pairs
from .rng import seed_state

__all__ = ["Simulation"]

EVENT_COLUMNS = {
    "divisions": (("time", 0, 1), ("parent", 1, 1), ("child_a", 2, 1), ("child_b", 3, 1),
                  ("position", 4, 3), ("director", 7, 3)),
    "removals": (("time", 0, 1), ("id", 1, 1), ("position", 2, 3), ("director", 5, 3),
                 ("length", 8, 1)),
    "reorientations": (("id", 0, 1), ("time", 1, 1), ("position", 2, 3), ("length", 5, 1),
                       ("force_inplane_sum", 6, 1), ("pressure", 7, 1), ("torque", 8, 1),
                       ("nz", 9, 1), ("time_vertical", 10, 1)),
}
_INT_COLUMNS = {"parent", "child_a", "child_b", "id"}
_WIDTH = {"divisions": ig.EV_DIV, "removals": ig.EV_REM, "reorientations": ig.EV_REO}


def _rows_to_table(kind: str, rows: np.ndarray) -> dict[str, np.ndarray]:
    out = {}
    for name, col, width in EVENT_COLUMNS[kind]:
        block = rows[:, col:col + width]
        if width == 1:
            block = block[:, 0]
        if name in _INT_COLUMNS:
            block = block.astype(np.int64)
        out[name] = np.ascontiguousarray(block)
    return out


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
    """

    def __init__(self, params: ModelParams, seed: int = 0, capacity: int = 64) -> None:
        if not isinstance(params, ModelParams):
            raise ConfigError(f"params must be a ModelParams, got {type(params).__name__}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ConfigError(f"seed={seed!r} is not allowed: use an integer >= 0")
        self.params = params
        self.seed = int(seed)
        self.prm = pack_params(params)
        self.rng = seed_state(self.seed)
        self.ist = np.zeros(ig.N_ISTATE, dtype=np.int64)
        self.rst = np.zeros(ig.N_RSTATE)
        self.rst[ig.R_DT] = params.dt_initial
        self._alloc(max(int(capacity), 8))
        self.pairs = np.zeros((256, 2), dtype=np.int32)
        self.events: dict[str, list[np.ndarray]] = {k: [] for k in EVENT_COLUMNS}
        self.wall_time = 0.0
        R = params.radius
        alpha = ig.draw_growth_rate(self.rng, self.prm[ig.P_ALPHA], self.prm[ig.P_ALPHA_SD])
        self.pos[0] = (0.0, 0.0, R - params.delta0)
        self.dirn[0] = (1.0, 0.0, 0.0)
        ig.init_cell(0, 0, -1, 0.0, params.founder_l, alpha, self.cf, self.ci, self.length, R,
                     params.division_length)
        self.ist[ig.S_N] = 1
        self.ist[ig.S_NEXT_ID] = 1
        self.ist[ig.S_REBUILD] = 1

    @classmethod
    def from_cells(cls, params: ModelParams, position, director, length, seed: int = 0,
                   growth_rate=None) -> "Simulation":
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
        sim = cls(params, seed, capacity=2 * n + 8)
        R = params.radius
        for i in range(n):
            if growth_rate is None:
                alpha = ig.draw_growth_rate(sim.rng, sim.prm[ig.P_ALPHA], sim.prm[ig.P_ALPHA_SD])
            else:
                alpha = float(np.asarray(growth_rate, dtype=float).reshape(-1)[i])
                if not alpha > 0:
                    raise ConfigError(f"growth_rate[{i}]={alpha!r} must be > 0 [1/s]")
            ig.init_cell(i, i, -1, 0.0, ln[i], alpha, sim.cf, sim.ci, sim.length, R,
                         params.division_length)
        sim.pos[:n] = pos
        sim.dirn[:n] = dirn / norms[:, None]
        # A cell that starts tilted has not reoriented: armed once it lies down.
        sim.ci[:n, ig.I_REORIENTED] = np.where(np.abs(sim.dirn[:n, 2]) > 0.25, ig.BORN_TILTED, 0)
        sim.ist[ig.S_N] = n
        sim.ist[ig.S_NEXT_ID] = n
        sim.ist[ig.S_REBUILD] = 1
        return sim

    # --- storage ------------------------------------------------------------------------
    def _alloc(self, cap: int) -> None:
        old = getattr(self, "pos", None)
        n = int(self.ist[ig.S_N]) if old is not None else 0
        new = {
            "pos": np.zeros((cap, 3)), "dirn": np.zeros((cap, 3)), "length": np.zeros(cap),
            "cf": np.zeros((cap, ig.N_CF)), "ci": np.zeros((cap, ig.N_CI), dtype=np.int64),
            "ref_pos": np.zeros((cap, 3)), "ref_dir": np.zeros((cap, 3)),
            "ref_len": np.zeros(cap), "noise": np.zeros((cap, 6)), "diag": np.zeros((cap, 8)),
        }
        for name, arr in new.items():
            if old is not None:
                arr[:n] = getattr(self, name)[:n]
            setattr(self, name, arr)
        self.work = np.zeros((10, cap, 8))
        ev = 2 * cap + 64
        self.ev_div = np.zeros((ev, ig.EV_DIV))
        self.ev_rem = np.zeros((ev, ig.EV_REM))
        self.ev_reo = np.zeros((ev, ig.EV_REO))
        if old is not None:
            # Pending rows were flushed before any reallocation.
            assert self.ist[ig.S_NDIV] == self.ist[ig.S_NREM] == self.ist[ig.S_NREO] == 0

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
            "wall_time": self.wall_time,
        }

    def cells(self) -> dict[str, np.ndarray]:
        """The per-cell fields of docs/architecture.md at the current state."""
        n = self.n_cells
        diag = np.zeros((max(n, 1), 8))
        pairs, npairs = self._current_pairs()
        ig.evaluate(self.pos, self.dirn, self.length, n, pairs, npairs, self.prm, diag)
        diag = diag[:n]
        nz = self.dirn[:n, 2]
        return {
            "id": self.ci[:n, ig.I_ID].copy(),
            "parent": self.ci[:n, ig.I_PARENT].copy(),
            "position": self.pos[:n].copy(),
            "director": self.dirn[:n].copy(),
            "length": self.length[:n].copy(),
            "growth_rate": self.cf[:n, ig.C_ALPHA].copy(),
            "birth_time": self.cf[:n, ig.C_BIRTH].copy(),
            "force_inplane_sum": diag[:, 0].copy(),
            "contact_force": diag[:, 1:4].copy(),
            "contact_torque": np.abs(diag[:, 6]) * np.sqrt(np.clip(1.0 - nz**2, 0.0, None)),
            "n_contacts": diag[:, 7].astype(np.int32),
        }

    def _current_pairs(self) -> tuple[np.ndarray, int]:
        if self.ist[ig.S_REBUILD] == 0:
            return self.pairs, int(self.ist[ig.S_NPAIRS])
        buf = np.zeros((max(256, 8 * self.n_cells), 2), dtype=np.int32)
        while True:
            count = build_pairs(self.pos, self.dirn, self.length, self.n_cells,
                                self.params.radius, self.prm[ig.P_SKIN], buf)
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
        self.cf[index, ig.C_EXT:ig.C_EXT + 6] = load
        self.ist[ig.S_K1] = 0  # the next step draws its fixed forces anew

    def event_table(self, kind: str) -> dict[str, np.ndarray]:
        """All events of ``kind`` so far (divisions, removals, reorientations)."""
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
        start = _time.perf_counter()
        try:
            while True:
                status = ig.advance(
                    float(t_end), self.pos, self.dirn, self.length, self.cf, self.ci,
                    self.ref_pos, self.ref_dir, self.ref_len, self.pairs, self.ist, self.rst,
                    self.prm, self.rng, self.noise, self.work, self.diag, self.ev_div,
                    self.ev_rem, self.ev_reo)
                if status == ig.DONE:
                    self._flush_events(writer)
                    return
                if status == ig.NEED_CAPACITY:
                    self._flush_events(writer)
                    self._alloc(2 * self.pos.shape[0])
                elif status == ig.NEED_PAIRS:
                    need = int(self.ist[ig.S_NPAIRS])
                    self.pairs = np.zeros((int(1.5 * need) + 64, 2), dtype=np.int32)
                    self.ist[ig.S_NPAIRS] = 0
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
                                   ("reorientations", ig.S_NREO, self.ev_reo)):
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
    _STATE_ARRAYS = ("pos", "dirn", "length", "cf", "ci", "ref_pos", "ref_dir", "ref_len",
                     "noise")

    def checkpoint(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Arrays and attributes that resume this run bit for bit."""
        n = self.n_cells
        arrays = {name: getattr(self, name)[:n].copy() for name in self._STATE_ARRAYS}
        arrays["pairs"] = self.pairs[: int(self.ist[ig.S_NPAIRS])].copy()
        arrays["ist"] = self.ist.copy()
        arrays["rst"] = self.rst.copy()
        arrays["rng"] = self.rng.copy()
        attrs = {"seed": self.seed, "params": self.params.to_json()}
        return arrays, attrs

    @classmethod
    def from_checkpoint(cls, params: ModelParams, seed: int, arrays: dict[str, np.ndarray]
                        ) -> "Simulation":
        """Rebuild a simulation from :meth:`checkpoint`'s arrays."""
        sim = cls(params, seed)
        n = int(arrays["ist"][ig.S_N])
        sim.ist[:] = 0
        sim._alloc(max(2 * n, 64))
        for name in cls._STATE_ARRAYS:
            getattr(sim, name)[:n] = arrays[name]
        sim.pairs = np.zeros((max(256, 2 * len(arrays["pairs"])), 2), dtype=np.int32)
        sim.pairs[: len(arrays["pairs"])] = arrays["pairs"]
        sim.ist[:] = arrays["ist"]
        sim.rst[:] = arrays["rst"]
        sim.rng[:] = arrays["rng"]
        return sim
