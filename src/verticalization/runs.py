"""Runs of the agent-based model: the frame loop, new runs, checkpoints and resuming.

This is the library form of ``verticalization run``; the command only parses its options
and calls it.

* :class:`RunPlan` and :func:`run_frames` -- the frame loop of one simulation::

      frame 0                             (a fresh run into an empty file only)
      for t_k in (k * frame_interval > now, ..., t_end):
          advance_to(t_k)                 # in a worker thread; this one reports progress
          write the frame                 # flushed: complete frames survive a kill
          write a checkpoint if due       # and always after the last frame
          stop if max_cells is reached

  Frame times are the multiples of ``frame_interval`` counted from t = 0, not from the
  current time, so a run resumed from a checkpoint stops the integrator at the same
  times as one that was never interrupted and continues it bit for bit.

* :func:`run_config` starts a new run from a resolved :class:`~verticalization.config.RunConfig`;
  :func:`run` does the same from keyword arguments and returns the open trajectory.
* :func:`read_checkpoint` checks a file's checkpoint against the parameters and seed it
  records; :func:`resume` continues a run from it.

Checkpoints.  ``checkpoint_every`` is a simulated duration [s] and ``checkpoint_wall`` a
wall-clock one, both measured from the previous checkpoint; a checkpoint follows the
first frame at which either has passed, and always the last frame.  With both None a
checkpoint follows every frame.  The checkpoint records the plan (``t_end``,
``frame_interval`` and ``max_cells``), so that :func:`resume` knows it.

Interrupts (only when the loop runs in the main thread, where Python delivers signals,
and the signal's handler is Python's default).  The first SIGINT (Ctrl-C) or SIGTERM (a
scheduler's time limit: SLURM sends SIGTERM before SIGKILL) finishes the frame being
integrated, writes it and a checkpoint, and raises :class:`RunInterrupted` (exit status
130 after SIGINT, 143 after SIGTERM).  Another signal within :data:`REPEAT_WINDOW`
seconds of the first is the same interrupt delivered twice -- ``timeout -s INT`` signals
the process and then its process group -- and is ignored; one that comes later is a
person's second Ctrl-C and leaves at once (``RunInterrupted`` with ``immediate=True``;
the file keeps its complete frames and the previous checkpoint, and the Simulation must
not be used any more).
"""

from __future__ import annotations

import json
import math
import signal
import sys
import threading
import time as _time
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from .errors import ConfigError, TrajectoryError
from .progress import Progress
from .units import format_duration

if TYPE_CHECKING:  # pragma: no cover
    from .abm.simulation import Simulation
    from .config import RunConfig
    from .io import Trajectory
    from .params import ModelParams

__all__ = [
    "RunPlan",
    "RunInterrupted",
    "Checkpoint",
    "REPEAT_WINDOW",
    "run_frames",
    "run_config",
    "run",
    "read_checkpoint",
    "resume",
]

#: Seconds after a first interrupt within which another one is taken as the same.
REPEAT_WINDOW = 1.0


class RunInterrupted(KeyboardInterrupt):
    """A run stopped by SIGINT or SIGTERM.

    ``signum``: the first signal; ``time``: the simulated time [s] of the last frame
    written; ``immediate``: True when a second interrupt left mid-frame (the checkpoint
    is then the previous one).  ``exit_status`` is ``128 + signum`` (130, 143).
    """

    def __init__(self, signum: int, time: float, immediate: bool = False) -> None:
        self.signum = int(signum)
        self.time = float(time)
        self.immediate = bool(immediate)
        name = signal.Signals(self.signum).name
        how = "left mid-frame" if immediate else "stopped after saving the frame and a checkpoint"
        super().__init__(f"{name}: {how} (t = {format_duration(self.time)})")

    @property
    def exit_status(self) -> int:
        return 128 + self.signum


# --- the plan ------------------------------------------------------------------------------
def _positive(name: str, value: Any, optional: bool = True) -> float | None:
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or not value > 0:
        raise ConfigError(f"{name}={value!r} is not allowed: use a duration > 0 [s]"
                          + (" or None" if optional else ""))
    return float(value)


@dataclass(frozen=True)
class RunPlan:
    """How to run: durations in seconds (simulated, except ``checkpoint_wall`` and
    ``log_interval``, which are wall-clock).

    ``t_end``: simulated time to stop at; ``frame_interval``: between frames;
    ``checkpoint_every`` / ``checkpoint_wall``: between checkpoints (None: unused; both
    None: after every frame); ``log_interval``: between status lines off a terminal
    (0: one per frame); ``max_cells``: stop at the first frame with at least this many
    cells (None: no limit).
    """

    t_end: float
    frame_interval: float
    checkpoint_every: float | None = None
    checkpoint_wall: float | None = None
    log_interval: float = 30.0
    max_cells: int | None = None

    def __post_init__(self) -> None:
        _positive("t_end", self.t_end, optional=False)
        _positive("frame_interval", self.frame_interval, optional=False)
        _positive("checkpoint_every", self.checkpoint_every)
        _positive("checkpoint_wall", self.checkpoint_wall)
        if isinstance(self.log_interval, bool) or not isinstance(self.log_interval, (int, float)) \
                or not self.log_interval >= 0 or not math.isfinite(self.log_interval):
            raise ConfigError(f"log_interval={self.log_interval!r} is not allowed: use a "
                              f"duration >= 0 [s]")
        if self.max_cells is not None and (isinstance(self.max_cells, bool) or not isinstance(
                self.max_cells, int) or self.max_cells < 1):
            raise ConfigError(f"max_cells={self.max_cells!r} is not allowed: use an integer "
                              f">= 1 or None")

    def frame_times(self, now: float) -> list[float]:
        """The frame times after ``now``: the multiples of ``frame_interval`` in
        ``(now, t_end)``, then ``t_end``."""
        dt = self.frame_interval
        k = max(int(math.floor(now / dt)), 0)
        while k * dt <= now:
            k += 1
        times = []
        while k * dt < self.t_end - 1e-9 * dt:
            times.append(k * dt)
            k += 1
        times.append(float(self.t_end))
        return times

    def checkpoint_attrs(self) -> dict[str, Any]:
        attrs: dict[str, Any] = {"t_end": float(self.t_end),
                                 "frame_interval": float(self.frame_interval)}
        if self.max_cells is not None:
            attrs["max_cells"] = int(self.max_cells)
        return attrs


# --- signals -------------------------------------------------------------------------------
class _Interrupts:
    """SIGINT/SIGTERM handlers for the duration of a run (module docstring)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, note: Callable[[str], None], clock: Callable[[], float]) -> None:
        self.note = note
        self.clock = clock  # simulated time of the last frame written
        self.signum: int | None = None
        self.first_wall = math.nan
        self.previous: dict[int, Any] = {}

    def __enter__(self) -> "_Interrupts":
        if threading.current_thread() is not threading.main_thread():
            return self
        defaults = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL}
        for sig in self.SIGNALS:
            if signal.getsignal(sig) is defaults[sig]:
                self.previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        self.previous.clear()

    def _handle(self, signum: int, frame: Any) -> None:
        now = _time.monotonic()
        if self.signum is None:
            self.signum, self.first_wall = signum, now
            name = signal.Signals(signum).name
            again = "Ctrl-C again" if signum == signal.SIGINT else "signal again"
            self.note(f"interrupted ({name}): finishing the current frame, then saving it and "
                      f"a checkpoint ({again} to leave at once)")
            return
        if now - self.first_wall < REPEAT_WINDOW:
            return  # the same interrupt, delivered to the process and to its group
        raise RunInterrupted(self.signum, self.clock(), immediate=True)

    @property
    def pending(self) -> bool:
        return self.signum is not None


class _Gate:
    """The writer as the integrating thread sees it: closed to it once the run has left,
    so that a thread still integrating after an immediate exit writes nothing more."""

    def __init__(self, writer: Any) -> None:
        self.writer = writer
        self.open = True

    def append_events(self, kind: str, rows: Any) -> None:
        if self.open:
            self.writer.append_events(kind, rows)


def _in_worker(work: Callable[[], None], report: Progress) -> None:
    """Run ``work`` in a worker thread (the compiled loop releases the GIL) while this
    thread reports progress and stays responsive to signals.  numba's thread count is
    thread-local: the worker takes this thread's (``set_threads``, ``--threads``)."""
    import numba

    threads = numba.get_num_threads()
    failure: list[BaseException] = []
    # Completion is signalled by an Event, not Thread.join: in CPython < 3.13 a join
    # interrupted by a signal handler may return early afterwards.
    done = threading.Event()

    def target() -> None:
        try:
            numba.set_num_threads(threads)
            work()
        except BaseException as exc:  # re-raised in this thread
            failure.append(exc)
        finally:
            done.set()

    worker = threading.Thread(target=target, name="verticalization-advance", daemon=True)
    worker.start()
    while not done.wait(report.poll):
        report.update(frame=False)
    if failure:
        raise failure[0]


def _cells(sim: "Simulation", report: Progress) -> dict:
    """``sim.cells()`` (the frame's fields, with the contact diagnostics), computed in the
    worker thread: on the first run it compiles kernels."""
    out: list[dict] = []
    _in_worker(lambda: out.append(sim.cells()), report)
    return out[0]


# --- the frame loop ------------------------------------------------------------------------
def run_frames(sim: "Simulation", plan: RunPlan, writer: Any = None,
               progress: bool | None = None, stream: Any = None) -> "Simulation":
    """Run ``sim`` by ``plan``, writing frames and checkpoints to ``writer`` (or nothing).

    ``progress``: None or True: a bar on a terminal, status lines otherwise (on
    ``stream``, default stderr); False: silent.  Raises :class:`RunInterrupted` after an
    interrupt (module docstring), ConfigError when ``plan.t_end`` is not after the
    current time.  Returns ``sim``.
    """
    if not plan.t_end > sim.time:
        raise ConfigError(f"t_end={plan.t_end!r} s must exceed the current time {sim.time:g} s")
    times = plan.frame_times(sim.time)
    report = Progress(sim, plan.t_end, progress, plan.log_interval, stream=stream,
                      max_cells=plan.max_cells, frames=times)
    gate = _Gate(writer) if writer is not None else None
    written = [sim.time]
    signals = _Interrupts(report.note, lambda: written[0])
    last_ckpt_time, last_ckpt_wall = sim.time, _time.perf_counter()

    def save_checkpoint() -> None:
        arrays, attrs = sim.checkpoint()
        attrs.update(plan.checkpoint_attrs())
        writer.write_checkpoint(sim.time, arrays, attrs)

    try:
        with signals:
            if (writer is not None and sim.time == 0.0 and sim.stats["steps"] == 0
                    and getattr(writer, "n_frames", 0) == 0):
                writer.write_frame(sim.time, _cells(sim, report))
            for k, t in enumerate(times):
                _in_worker(lambda t=float(t): sim.advance_to(t, gate), report)
                last = k == len(times) - 1
                full = plan.max_cells is not None and sim.n_cells >= plan.max_cells
                if writer is not None:
                    writer.write_frame(sim.time, _cells(sim, report))
                    written[0] = sim.time
                    now = _time.perf_counter()
                    due = (last or full or signals.pending
                           or (plan.checkpoint_every is None and plan.checkpoint_wall is None)
                           or (plan.checkpoint_every is not None and sim.time - last_ckpt_time
                               >= plan.checkpoint_every * (1.0 - 1e-9))
                           or (plan.checkpoint_wall is not None
                               and now - last_ckpt_wall >= plan.checkpoint_wall))
                    if due:
                        save_checkpoint()
                        last_ckpt_time, last_ckpt_wall = sim.time, _time.perf_counter()
                written[0] = sim.time
                report.update(frame=True)
                if signals.pending:
                    raise RunInterrupted(signals.signum, sim.time)
                if full:
                    if report.enabled:
                        report.note(f"run: stopped at t = {format_duration(sim.time)} "
                                    f"with {sim.n_cells} cells (max_cells = {plan.max_cells})")
                    break
    finally:
        if gate is not None:
            gate.open = False
        report.close()
    return sim


# --- new runs ------------------------------------------------------------------------------
def _plan_of(cfg: "RunConfig") -> RunPlan:
    return RunPlan(cfg.t_end, cfg.frame_interval, cfg.checkpoint_every, cfg.checkpoint_wall,
                   cfg.log_interval, getattr(cfg, "max_cells", None))


def _check_new_output(out: Path, overwrite: bool) -> None:
    from .io.formats._source import check_new_file

    try:
        check_new_file(out, overwrite, "trajectory file", how="--overwrite")
    except ConfigError as exc:
        if out.is_file():
            raise ConfigError(f"{exc}, or --resume {out} to continue it") from None
        raise


def start(cfg: "RunConfig", *, overwrite: bool = False, progress: bool | None = None,
          meta: dict | None = None, stream: Any = None) -> "Simulation":
    """:func:`run_config`, returning the :class:`Simulation` at its end (for its stats)."""
    from .abm.simulation import Simulation
    from .config import config_dict
    from .io import TrajectoryWriter

    out = Path(cfg.out)
    _check_new_output(out, overwrite)
    plan = _plan_of(cfg)
    sim = Simulation(cfg.params, seed=cfg.seed, record=getattr(cfg, "record", None))
    stored = {"preset": cfg.preset, **config_dict(cfg), "config": cfg.to_toml()}
    stored.update(meta or {})
    with TrajectoryWriter(out, cfg.params, cfg.seed, meta=stored, overwrite=overwrite) as writer:
        run_frames(sim, plan, writer, progress, stream)
    return sim


def run_config(cfg: "RunConfig", *, overwrite: bool = False, progress: bool | None = None,
               meta: dict | None = None) -> Path:
    """Start a new run from a resolved RunConfig (config.resolve); writes cfg.out; returns its path.
    progress None: bar on a terminal, status lines otherwise; False: silent. Never installs signal
    handlers unless called from the main thread.

    ``meta`` adds to what the file's ``meta`` records (the preset, the resolved
    parameters and ``[run]`` table, and the full TOML text under ``"config"``).  An
    existing ``cfg.out`` is refused (ConfigError) unless ``overwrite``.  Raises
    :class:`RunInterrupted` after SIGINT/SIGTERM (module docstring).
    """
    start(cfg, overwrite=overwrite, progress=progress, meta=meta)
    return Path(cfg.out)


def run(params: "ModelParams | str | None" = None, *, t_end: float | str = "6h",
        frame_interval: float | str = "10min", seed: int = 1, out: str = "run.h5",
        overwrite: bool = False, checkpoint_every: float | str | None = None,
        checkpoint_wall: float | str | None = None, log_interval: float | str = "30s",
        max_cells: int | None = None, progress: bool | None = None,
        record: str | None = None, **overrides: Any) -> "Trajectory":
    """Grow a biofilm from one founder cell into ``out`` and return the trajectory (open).

    ``params``: a :class:`~verticalization.params.ModelParams`, or the name of a preset
    (default ``"paper"``); ``overrides`` change its parameters (``l0=1.2``,
    ``eta1=1e5``, ...; not with a ModelParams).  Durations are seconds or strings with a
    unit (``"6h"``, ``"10min"``).  ``record``: the event recorder (``"off"`` or
    ``"CADENCE,WINDOW,AFTER"``, default ``"2s,10min,10min"``).  The rest as for
    ``verticalization run``.  Close the
    returned :class:`~verticalization.io.Trajectory` (or use it in ``with``)::

        with verticalization.run("paper", l0=2.0, t_end="4h", out="run.h5") as traj:
            cells = traj[-1]
    """
    from .config import RunConfig, resolve
    from .io import Trajectory
    from .params import ModelParams

    run_opts = {"t_end": t_end, "frame_interval": frame_interval, "seed": seed, "out": str(out),
                "checkpoint_every": checkpoint_every, "checkpoint_wall": checkpoint_wall,
                "log_interval": log_interval, "max_cells": max_cells,
                "record": record}
    if isinstance(params, ModelParams):
        if overrides:
            raise ConfigError(f"parameter overrides ({', '.join(overrides)}) need a preset "
                              f"name, not a ModelParams: use params.replace(...)")
        base = resolve(run=run_opts)
        cfg = RunConfig(**{**base.__dict__, "params": params})
    elif params is None or isinstance(params, str):
        cfg = resolve(preset=params, overrides=overrides, run=run_opts)
    else:
        raise ConfigError(f"params must be a ModelParams or a preset name, got "
                          f"{type(params).__name__}")
    path = run_config(cfg, overwrite=overwrite, progress=progress)
    return Trajectory(path)


# --- checkpoints and resuming --------------------------------------------------------------
@dataclass(frozen=True)
class Checkpoint:
    """The checkpoint of a trajectory file, checked against the parameters and seed the
    file records (:func:`read_checkpoint`).  ``t_end``, ``frame_interval`` [s] and
    ``max_cells``: the plan of the run that wrote it (None when not recorded);
    ``stored_run``: the file's ``[run]`` table (``meta["run"]``)."""

    path: Path
    time: float
    arrays: dict
    attrs: dict
    params: "ModelParams"
    seed: int
    n_frames: int
    t_end: float | None
    frame_interval: float | None
    max_cells: int | None
    stored_run: dict

    def simulation(self, **overrides: Any) -> "Simulation":
        """A :class:`Simulation` at the checkpoint's state; ``overrides`` (model parameter
        values, e.g. ``integrator="rkc-ms"``) continue the same state under changed
        parameters, a trajectory of its own."""
        from .abm.simulation import Simulation

        params = dataclasses.replace(self.params, **overrides) if overrides else self.params
        return Simulation.from_checkpoint(params, self.seed, self.arrays)


def read_checkpoint(path) -> Checkpoint:
    """Read and check the checkpoint of the trajectory ``path``.

    Raises TrajectoryError when the file holds no checkpoint (the run stopped before its
    first one, or the file was imported) or when the checkpoint was written with other
    parameters or another seed than the file records.
    """
    from .io import Trajectory

    with Trajectory(path) as traj:
        ckpt = traj.checkpoint()
        if ckpt is None:
            raise TrajectoryError(
                f"cannot resume {path}: it holds no checkpoint (the run stopped before its "
                f"first one, or the file was imported); start it again with --overwrite")
        params, seed, meta, n_frames = traj.params, traj.seed, traj.meta, traj.n_frames
    time, arrays, attrs = ckpt
    from .params import ModelParams

    # Compared as parameter sets, not as text: a file written before a parameter was added
    # stores JSON without it, and reads back with that parameter's default.
    stored_params = attrs.get("params")
    if ((stored_params is not None and stored_params != params.to_json()
         and ModelParams.from_dict(json.loads(stored_params)) != params)
            or attrs.get("seed", seed) != seed):
        raise TrajectoryError(f"cannot resume {path}: its checkpoint was written with other "
                              f"parameters or another seed than the file records")
    stored = dict(meta.get("run", {})) if isinstance(meta.get("run"), dict) else {}
    t_end = attrs.get("t_end", stored.get("t_end"))
    interval = attrs.get("frame_interval", stored.get("frame_interval"))
    max_cells = attrs.get("max_cells", stored.get("max_cells"))
    return Checkpoint(Path(path), float(time), arrays, attrs, params, int(seed), int(n_frames),
                      None if t_end is None else float(t_end),
                      None if interval is None else float(interval),
                      None if max_cells is None else int(max_cells), stored)


def _say(progress: bool | None, stream: Any, text: str) -> None:
    if progress is not False:
        print(text, file=sys.stderr if stream is None else stream, flush=True)


def continue_run(path, *, t_end: float | None = None, frame_interval: float | None = None,
                 checkpoint_every: float | None = None, checkpoint_wall: float | None = None,
                 log_interval: float | None = None, max_cells: int | None = None,
                 progress: bool | None = None, stream: Any = None) -> "Simulation | None":
    """:func:`resume`, returning the Simulation at its end (None when there was nothing
    to do)."""
    from .config import RUN_DEFAULTS
    from .io import TrajectoryWriter

    ckpt = read_checkpoint(path)
    end = t_end if t_end is not None else ckpt.t_end
    interval = frame_interval if frame_interval is not None else ckpt.frame_interval
    if end is None or interval is None:
        raise ConfigError(f"{path} does not record its run's t_end and frame interval: give "
                          f"--t-end and --frame-interval to resume it")
    limit = max_cells if max_cells is not None else ckpt.max_cells
    n_cells = int(ckpt.simulation().n_cells) if limit is not None else 0
    if end <= ckpt.time or (limit is not None and n_cells >= limit and t_end is None):
        if t_end is not None:
            raise ConfigError(f"--t-end {format_duration(end)} is not after the checkpoint of "
                              f"{path} at {format_duration(ckpt.time)}: give a later time to "
                              f"extend the run")
        why = (f"{n_cells} cells, its max_cells" if end > ckpt.time
               else f"t = {format_duration(ckpt.time)}, its t_end")
        _say(progress, stream, f"{path} is complete ({why}): nothing to do; pass --t-end to "
                               f"extend it")
        return None
    if t_end is not None and max_cells is None:
        limit = None  # an explicit extension goes past a stored cell limit
    stored = ckpt.stored_run
    every = checkpoint_every if checkpoint_every is not None else stored.get("checkpoint_every")
    wall = checkpoint_wall if checkpoint_wall is not None else stored.get("checkpoint_wall")
    log = next((v for v in (log_interval, stored.get("log_interval")) if v is not None),
               RUN_DEFAULTS["log_interval"])
    plan = RunPlan(float(end), float(interval), every, wall, float(log), limit)
    sim = ckpt.simulation()
    with TrajectoryWriter.resume(path, rewind=True) as writer:
        _say(progress, stream, f"resuming {path} at t = {ckpt.time / 60.0:.1f} min "
                               f"({writer.n_frames} frames kept) to t = {end / 60.0:.1f} min")
        run_frames(sim, plan, writer, progress, stream)
    return sim


def resume(path, *, t_end: float | None = None, frame_interval: float | None = None,
           checkpoint_every: float | None = None, checkpoint_wall: float | None = None,
           log_interval: float | None = None, progress: bool | None = None) -> Path:
    """Continue a run from its last checkpoint, bit-identical to an uninterrupted run; a run that is
    already complete is left untouched (returns at once); TrajectoryError if there is no checkpoint.

    Durations in seconds; None takes the file's own (its checkpoint's ``t_end`` and
    ``frame_interval``, its ``[run]`` table's checkpoint and log intervals).  A later
    ``t_end`` extends a finished run (bit-identical to a run made that long at once when
    the old end was a multiple of the frame interval); a ``t_end`` not after the
    checkpoint is a ConfigError.  Frames written after the checkpoint are dropped and
    computed again.  Raises :class:`RunInterrupted` after SIGINT/SIGTERM.
    """
    continue_run(path, t_end=t_end, frame_interval=frame_interval,
                 checkpoint_every=checkpoint_every, checkpoint_wall=checkpoint_wall,
                 log_interval=log_interval, progress=progress)
    return Path(path)


def summary(sim: "Simulation", out) -> str:
    """One JSON line describing the end of a run (what ``verticalization run`` prints)."""
    return json.dumps({"out": str(out), "t_end_min": sim.time / 60.0, "n_cells": sim.n_cells,
                       **sim.stats})
