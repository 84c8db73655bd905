"""Running a sweep on Dask: a local cluster, a SLURM cluster, or an existing scheduler.

One task per state point: "run this point, resuming it if its trajectory has a
checkpoint" (:func:`run_point`), so rerunning a sweep is its resume.  Each worker is
single-threaded (the engine's compiled loop uses one core), one per core.  A point that
fails records its error in its ``point.json`` and never stops the others; the driver
(:func:`execute`) reports progress (a ``tqdm.auto`` bar on a terminal or in Jupyter, and
status lines in ``DIR/sweep.log`` and on a non-terminal stderr) and the failures at the
end.

Schedulers: ``"local"`` (a ``distributed.LocalCluster``, ``workers`` processes, default
one per core), ``"slurm"`` (``dask_jobqueue.SLURMCluster``: every job runs ``cores``
single-threaded workers; options from :func:`slurm_cluster`), or the address of a running
scheduler (``tcp://host:8786``).
"""

from __future__ import annotations

import logging
import math
import os
import re
import sys
import time
from pathlib import Path
from typing import Any, Callable

from ..errors import ConfigError
from .layout import TRAJECTORY, now, read_point, write_point
from .locks import HEARTBEAT_INTERVAL, Heartbeat, owner

__all__ = ["run_point", "slurm_cluster", "make_client", "execute"]


def _same_point(path: Path, cfg) -> str | None:
    """None if the trajectory at ``path`` holds ``cfg``'s parameters and seed, else why not."""
    from ..io import Trajectory

    with Trajectory(path) as traj:
        if traj.params.to_json() != cfg.params.to_json() or traj.seed != cfg.seed:
            return (f"{path} holds another parameter set or seed than this state point "
                    f"(was the sweep file changed?): move it away or use another --out")
    return None


def run_point(point_dir: str, cfg) -> dict[str, Any]:
    """Run (or resume) one state point in ``point_dir``; the task every worker runs.

    A trajectory with a checkpoint is resumed (``runs.resume``: bit-identical, a complete
    one untouched); one without (killed before its first checkpoint, or unreadable) is
    started again.  Never raises: the outcome goes to ``point.json`` and is returned.
    """
    from .. import __version__

    d = Path(point_dir)
    path = d / TRAJECTORY
    me = owner()
    write_point(d, status="running", error=None, started=now(), finished=None,
                host=me["host"], pid=me["pid"], pid_start=me["pid_start"],
                version=__version__, slurm_job_id=os.environ.get("SLURM_JOB_ID"))
    t0 = time.perf_counter()
    action = "started"
    with Heartbeat(d):
        status, error, action = _run_point(d, path, cfg)
    wall = time.perf_counter() - t0
    rec = write_point(d, status=status, error=error, wall_time=wall, finished=now(),
                      action=action)
    return {"name": d.name, "status": status, "error": error, "wall_time": wall,
            "action": rec.get("action")}


def _run_point(d: Path, path: Path, cfg) -> tuple[str, str | None, str]:
    """``(status, error, action)`` of running or resuming the point in ``d``."""
    from ..errors import TrajectoryError
    from ..runs import resume, run_config

    action = "started"
    try:
        done = False
        if path.exists():
            try:
                why = _same_point(path, cfg)
            except (OSError, TrajectoryError):
                why = None  # unreadable: nothing to keep, start again below
            else:
                if why is not None:
                    raise ConfigError(why)
                try:
                    resume(path, progress=False)
                    action, done = "resumed", True
                except TrajectoryError:
                    pass
        if not done:
            run_config(cfg, overwrite=path.exists(), progress=False,
                       meta={"sweep_point": d.name})
        status, error = "done", None
    except Exception as exc:  # noqa: BLE001 - a failed point must not stop the sweep
        status, error = "failed", f"{type(exc).__name__}: {exc}".splitlines()[0]
    return status, error, action


def slurm_cluster(options: dict[str, Any]):
    """A ``dask_jobqueue.SLURMCluster`` from the ``[slurm]`` options.

    ``partition`` (``#SBATCH -p``), ``account`` (``-A``), ``walltime`` (``-t``,
    ``HH:MM:SS``), ``memory`` (per job, e.g. ``"8GB"``; default 2 GB per core), ``cores``
    (per job, default 1; each core is one single-threaded worker), ``job_extra`` (a list
    of extra ``#SBATCH`` lines, e.g. ``["--qos=low"]``), ``interface`` (network interface
    of the workers and the scheduler, e.g. ``"ib0"``), ``python`` (the workers'
    interpreter, default this one), ``local_directory``, ``log_directory``.  ``jobs`` is
    used by :func:`make_client` (how many jobs to keep queued).
    """
    try:
        from dask_jobqueue import SLURMCluster
    except ImportError:  # pragma: no cover - depends on the environment
        raise ConfigError("--scheduler slurm needs dask-jobqueue: pip install "
                          "'verticalization[sweep]'") from None
    cores = int(options.get("cores") or 1)
    if cores < 1:
        raise ConfigError(f"[slurm] cores={cores!r} is not allowed: use an integer >= 1")
    kwargs: dict[str, Any] = {
        "cores": cores, "processes": cores,
        "memory": options.get("memory") or f"{2 * cores}GB",
        "walltime": options.get("walltime") or "01:00:00",
        "python": options.get("python") or sys.executable,
        "job_extra_directives": list(options.get("job_extra") or []),
    }
    for key, arg in (("partition", "queue"), ("account", "account"),
                     ("interface", "interface"), ("local_directory", "local_directory"),
                     ("log_directory", "log_directory")):
        if options.get(key):
            kwargs[arg] = options[key]
    if options.get("interface"):
        kwargs["scheduler_options"] = {"interface": options["interface"]}
    return SLURMCluster(**kwargs)


def make_client(scheduler: str, workers: int | None, slurm: dict[str, Any], n_tasks: int):
    """``(client, cluster or None, n_workers)`` for a scheduler name or address."""
    from distributed import Client, LocalCluster

    if scheduler == "local":
        n = workers or os.cpu_count() or 1
        n = max(1, min(n, n_tasks))
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        return Client(cluster), cluster, n
    if scheduler == "slurm":
        cluster = slurm_cluster(slurm)
        cores = int(slurm.get("cores") or 1)
        jobs = int(slurm.get("jobs") or max(1, min(math.ceil(n_tasks / cores), 10)))
        cluster.scale(jobs=jobs)
        return Client(cluster), cluster, jobs * cores
    if "://" not in scheduler and ":" not in scheduler:
        raise ConfigError(f"--scheduler={scheduler!r} is not allowed: use local, slurm or a "
                          f"scheduler address such as tcp://host:8786")
    client = Client(scheduler, timeout="30s")
    n = len(client.scheduler_info().get("workers", {})) or (workers or 1)
    return client, None, n


def _configuration(name: str) -> str:
    """The point's name without its seed: the points that differ only in the seed cost
    about the same (a stiffer stepper or a larger l0 does not)."""
    return re.sub(r"(?:^|_)seed=-?\d+(?=_|$)", "", name)


class _Progress:
    """Counts, a tqdm.auto bar (terminal, Jupyter) and status lines (log file, stderr).

    The ETA sums, over the points left, the mean wall time of the finished points of the
    same configuration (:func:`_configuration`; of all finished points where none of it
    has finished), divided by the workers."""

    def __init__(self, total: int, counts: dict[str, int], log: Path, show: bool | None,
                 n_workers: int, log_interval: float = 30.0) -> None:
        self.total, self.counts, self.log = total, counts, log
        self.n_workers = max(n_workers, 1)
        self.t0 = time.perf_counter()
        self.walls: dict[str, list[float]] = {}
        self.left: list[str] = []
        self.interval = log_interval
        self.last = -math.inf
        tty = sys.stderr.isatty() or _in_notebook()
        self.bar = None
        self.lines = show is not False and not tty
        if show is not False and tty:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, unit="run", desc="sweep",
                            initial=counts["done"] + counts["failed"])

    def finished(self, name: str, record: dict[str, Any]) -> None:
        """Count the wall time of a point that finished (its record or task result):
        only a whole run's, not that of a session that resumed it."""
        wall = record.get("wall_time")
        if (record.get("status") == "done" and record.get("action") != "resumed"
                and isinstance(wall, (int, float)) and not isinstance(wall, bool)
                and math.isfinite(wall) and wall >= 0):
            self.walls.setdefault(_configuration(name), []).append(float(wall))

    def earlier(self, directory: Path, skip: set[str]) -> None:
        """Count the points of ``directory`` that earlier sessions finished (not ``skip``)."""
        for folder in sorted(directory.iterdir()):
            rec = read_point(folder) if folder.is_dir() and folder.name not in skip else None
            if isinstance(rec, dict):
                self.finished(folder.name, rec)

    def eta(self) -> float:
        left = self.counts["pending"] + self.counts["running"]
        if left == 0:
            return 0.0
        every = [w for walls in self.walls.values() for w in walls]
        if not every:
            return math.nan
        mean = {key: sum(w) / len(w) for key, w in self.walls.items()}
        overall = sum(every) / len(every)
        each = [mean.get(_configuration(n), overall) for n in self.left] \
            if len(self.left) == left else [overall] * left
        # the workers share the work, but no point takes less than its own mean
        return max(sum(each) / self.n_workers, max(each))

    def line(self) -> str:
        eta = self.eta()
        eta_text = "?" if math.isnan(eta) else f"{eta / 60.0:.1f} min"
        c = self.counts
        return (f"sweep: {c['done']}/{self.total} done, {c['running']} running, "
                f"{c['pending']} pending, {c['failed']} failed, elapsed "
                f"{(time.perf_counter() - self.t0) / 60.0:.1f} min, ETA {eta_text}")

    def note(self, text: str, echo: bool = True) -> None:
        with self.log.open("a", encoding="utf-8") as fh:
            fh.write(f"{now()} {text}\n")
        if echo and (self.lines or self.bar is not None):
            if self.bar is not None:
                self.bar.write(text, file=sys.stderr)
            else:
                print(text, file=sys.stderr, flush=True)

    def update(self, finished: int = 0, force: bool = False) -> None:
        if self.bar is not None:
            if finished:
                self.bar.update(finished)
            c = self.counts
            self.bar.set_postfix_str(f"{c['running']} running, {c['failed']} failed",
                                     refresh=True)
        t = time.perf_counter()
        if force or finished or t - self.last >= self.interval:
            self.last = t
            self.note(self.line(), echo=self.bar is None)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _in_notebook() -> bool:
    shell = getattr(sys.modules.get("IPython"), "get_ipython", lambda: None)()
    return shell is not None and type(shell).__name__ == "ZMQInteractiveShell"


def execute(directory: Path, jobs: list[tuple[str, Any]], counts: dict[str, int], total: int,
            scheduler: str = "local", workers: int | None = None,
            slurm: dict[str, Any] | None = None, progress: bool | None = None,
            on_result: Callable[[dict[str, Any]], None] | None = None,
            log_interval: float = 30.0, locks: dict[str, Any] | None = None
            ) -> list[dict[str, Any]]:
    """Run ``jobs`` (``(point name, RunConfig)``) on Dask; returns the task results.

    ``counts`` (done, running, pending, failed over the whole sweep) is updated as tasks
    finish.  A task lost with its worker counts as failed with the scheduler's error.
    ``locks`` (point name -> :class:`.locks.Lock`) are refreshed while their tasks wait or
    run and released as each one ends."""
    locks = dict(locks or {})
    log = directory / "sweep.log"
    client, cluster, n_workers = make_client(scheduler, workers, slurm or {}, len(jobs))
    report = _Progress(total, counts, log, progress, n_workers, log_interval)
    results: list[dict[str, Any]] = []
    try:
        report.earlier(directory, {name for name, _ in jobs})
        report.note(f"sweep: {len(jobs)} point(s) to run on {scheduler} "
                    f"({n_workers} worker(s)) in {directory}")
        futures = {client.submit(run_point, str(directory / name), cfg, pure=False,
                                 key=f"point-{name}-{time.time_ns()}"): name
                   for name, cfg in jobs}
        pending = dict(futures)
        refreshed = time.monotonic()
        while pending:
            time.sleep(0.2)
            if time.monotonic() - refreshed >= HEARTBEAT_INTERVAL:
                refreshed = time.monotonic()
                for name in pending.values():
                    if name in locks:
                        locks[name].refresh()
            finished = [f for f in pending if f.done()]
            running = 0
            for f in pending:
                if f not in finished:
                    rec = read_point(directory / pending[f]) or {}
                    running += rec.get("status") == "running"
            for f in finished:
                name = pending.pop(f)
                try:
                    res = f.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker, a killed job
                    err = f"{type(exc).__name__}: {exc}".splitlines()[0]
                    write_point(directory / name, status="failed", error=err, finished=now())
                    res = {"name": name, "status": "failed", "error": err, "wall_time": None}
                if name in locks:
                    locks.pop(name).release()
                results.append(res)
                counts[res["status"]] += 1
                report.finished(name, res)
                if res["status"] == "failed":
                    report.note(f"sweep: {name} failed: {res['error']}")
                if on_result is not None:
                    on_result(res)
            counts["running"] = running
            counts["pending"] = len(pending) - running
            report.left = list(pending.values())
            report.update(len(finished))
        report.update(force=True)
    finally:
        report.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return results
