"""What every figure shares: the sizes, the runs they need, the analysis cache and the outputs.

A figure is a function of (a sweep directory, a size).  :func:`sweep_spec` is the one
sweep every agent-based figure of a size asks for (a grid of ``l0`` x ``seed`` x
``t_end``, so that several figures and both sizes share one directory without a clash);
:class:`Context` runs what is missing through :mod:`verticalization.sweeps`, reads the
finished runs and computes the analyses once per group of replicates (equal l0).  A
figure whose runs differ from that ensemble (another preset or other parameters: the
full-3D runs of Supplementary Fig. 2) asks for an extra sweep of its own
(:meth:`Context.extra`), run through the same sweep layer into a sub-directory
``RUNS/NAME`` of the sweep directory, so that ``figure`` and ``reproduce`` share it too;
:func:`save` writes a figure as PDF and PNG, :func:`write_csv` the numbers behind it and
:class:`Statement` one row of the comparison with the paper.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import ConfigError

__all__ = ["SIZES", "sweep_spec", "Context", "Statement", "Figure", "save", "write_csv",
           "mean_sem"]

#: The ensembles of ``--size``: l0 values [µm], seeds, simulated time.  ``paper`` is the
#: Supplement's ensemble (ten biofilms per l0, l0 from 0.8 to 2.5 µm, 8 h).
SIZES: dict[str, dict[str, Any]] = {
    "quick": {"l0": [1.0, 1.5, 2.0], "seeds": [1, 2], "t_end": "5h"},
    "paper": {"l0": [0.8, 1.0, 1.2, 1.5, 2.0, 2.5], "seeds": list(range(1, 11)),
              "t_end": "8h"},
}


def check_size(size: str) -> dict[str, Any]:
    if size not in SIZES:
        raise ConfigError(f"--size={size!r} is not allowed: use {' or '.join(SIZES)}")
    return SIZES[size]


def sweep_spec(size: str, checkpoint_wall: str | None = None) -> dict[str, Any]:
    """The sweep (a mapping for :func:`verticalization.sweeps.run_sweep`) of a size."""
    s = check_size(size)
    run: dict[str, Any] = {"frame_interval": "10min"}
    if checkpoint_wall:
        run["checkpoint_wall"] = checkpoint_wall
    return {"preset": "paper", "run": run,
            "grid": {"l0": list(s["l0"]), "seed": list(s["seeds"]), "t_end": [s["t_end"]]}}


def mean_sem(values) -> tuple[float, float]:
    """Mean and standard error of the mean (NaN SEM for fewer than two values: one value
    has no spread to estimate an error from, and is reported as "no error", never 0)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], float)
    if v.size == 0:
        return math.nan, math.nan
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan


@dataclass
class Statement:
    """One quantitative statement of the paper next to our measurement.

    ``agree``: "yes", "no" or "unresolved" (the data cannot decide), decided by the
    figure from our numbers and the criterion written in ``criterion``."""

    statement: str
    source: str
    paper: str
    ours: str
    agree: str
    criterion: str
    note: str = ""


@dataclass
class Figure:
    """A figure of the paper: ``draw(ctx, out_dir) -> (files, statements)``, or a reason
    why it is not available yet."""

    name: str
    title: str
    draw: Callable[["Context", Path], tuple[list[str], list[Statement]]] | None = None
    needs_runs: bool = True
    unavailable: str | None = None
    #: the l0 values of the size's sweep that the figure reads (None: all of them): a figure
    #: that needs only some (Supplementary Fig. 2: l0 = 1 µm) runs only those
    #: (:meth:`Context.runs_at`) when it is made alone
    main_l0: tuple[float, ...] | None = None

    @property
    def available(self) -> bool:
        return self.draw is not None and self.unavailable is None


class Context:
    """The runs of a sweep directory for one size and their analyses, computed once.

    ``ensure()`` runs the missing state points (``scheduler``, ``workers`` as for
    ``verticalization sweep``); ``groups`` are ``(l0, runs, report, objects)`` in order of
    l0, from :func:`verticalization.analysis.report.analyze_group`; ``fit`` is the
    continuum fit across the groups (None if it cannot be made)."""

    def __init__(self, runs_dir: str | os.PathLike, size: str, scheduler: str = "local",
                 workers: int | None = None, progress: bool | None = None,
                 checkpoint_wall: str | None = None, seed: int = 0) -> None:
        self.runs_dir = Path(runs_dir)
        self.size = size
        self.checkpoint_wall = checkpoint_wall
        self.spec = sweep_spec(size, checkpoint_wall)
        self.scheduler, self.workers, self.progress = scheduler, workers, progress
        self.seed = seed
        self._groups = None
        self._subsets: dict[tuple[float, ...], dict[str, Any]] = {}
        #: the extra sweeps asked for: name -> {"spec", "directory", "status"}
        self.extras: dict[str, dict[str, Any]] = {}
        self._per_run: dict[int, list[dict[str, Any]]] = {}
        self._fit: Any = False
        self.status: dict[str, Any] | None = None

    def ensure(self) -> dict[str, Any]:
        if self.status is None:
            from ..sweeps import run_sweep

            self.status = run_sweep(self.spec, self.runs_dir, scheduler=self.scheduler,
                                    workers=self.workers, progress=self.progress)
        return self.status

    def _finished(self, status: dict[str, Any], directory: Path, what: str) -> list[str]:
        """The trajectories of a sweep status whose points are all done (ConfigError if
        another sweep still runs some, or none is finished)."""
        busy = [p for p in status["points"] if p["status"] in ("running", "pending")]
        if busy:
            # another sweep of the directory has them in hand (their locks or live
            # workers): a figure of the finished ones alone would be of a smaller
            # ensemble than the size says
            who = next((p["locked_by"] for p in busy if p.get("locked_by")), None)
            raise ConfigError(
                f"{len(busy)} of the {len(status['points'])} runs of {what} "
                f"in {directory} are not finished: another sweep of that directory is "
                f"running them ({busy[0]['name']}"
                f"{', locked by ' + who if who else ''}); make the figure when it is "
                f"done (see `verticalization sweep status {directory}`)")
        paths = [p["path"] for p in status["points"] if p["status"] == "done"]
        if not paths:
            raise ConfigError(f"no finished runs in {directory} for {what}")
        return paths

    def runs_at(self, l0: float) -> list[Any]:
        """The finished runs (:class:`~verticalization.analysis.data.RunData`) of the
        size's sweep at ``l0``, running only the missing ones of that l0 (unless the whole
        sweep was run already: then its runs).  ``l0`` must be one of the size's."""
        from ..analysis.data import RunData
        from ..sweeps import run_sweep

        values = self.spec["grid"]["l0"]
        match = [v for v in values if math.isclose(v, l0, rel_tol=1e-9)]
        if not match:
            raise ConfigError(f"l0={l0!r} is not in --size {self.size}'s sweep: it has l0 = "
                              f"{', '.join(f'{v:g}' for v in values)} µm")
        key = (match[0],)
        if self.status is not None:
            status = {"points": [p for p in self.status["points"]
                                 if math.isclose(float(p["params"]["l0"]), match[0])]}
        else:
            if key not in self._subsets:
                spec = {**self.spec, "grid": {**self.spec["grid"], "l0": [match[0]]}}
                self._subsets[key] = run_sweep(spec, self.runs_dir, scheduler=self.scheduler,
                                               workers=self.workers, progress=self.progress)
            status = self._subsets[key]
        paths = self._finished(status, self.runs_dir, f"--size {self.size} at l0 = {l0:g} µm")
        return [RunData.from_trajectory(p) for p in paths]

    def extra(self, name: str, spec: dict[str, Any]) -> list[tuple[dict[str, Any], Any]]:
        """Run the missing points of a figure's own sweep ``spec`` (a mapping for
        :func:`~verticalization.sweeps.run_sweep`; this Context's ``checkpoint_wall`` is
        added to its ``[run]``) in ``RUNS/name`` and return its finished runs as
        ``[(point values, RunData)]`` in the sweep's order (once per Context: the status
        is kept in :attr:`extras`).  Finished runs are kept, partial ones resumed, as for
        the size's sweep."""
        from ..analysis.data import RunData
        from ..sweeps import run_sweep

        if name not in self.extras:
            spec = {**spec, "run": {**spec.get("run", {}), **(
                {"checkpoint_wall": self.checkpoint_wall} if self.checkpoint_wall else {})}}
            directory = self.runs_dir / name
            self.runs_dir.mkdir(exist_ok=True)
            status = run_sweep(spec, directory, scheduler=self.scheduler,
                               workers=self.workers, progress=self.progress)
            self.extras[name] = {"spec": spec, "directory": str(directory), "status": status}
        info = self.extras[name]
        self._finished(info["status"], Path(info["directory"]), f"figure {name}'s sweep")
        return [(p["params"], RunData.from_trajectory(p["path"]))
                for p in info["status"]["points"] if p["status"] == "done"]

    @property
    def groups(self):
        if self._groups is None:
            from ..analysis.data import RunData, group_runs
            from ..analysis.report import analyze_group

            status = self.ensure()
            paths = self._finished(status, self.runs_dir, f"--size {self.size}")
            runs = [RunData.from_trajectory(p) for p in paths]
            self.runs = runs
            self._groups = []
            for g in group_runs(runs):
                rep, objs = analyze_group(g, seed=self.seed)
                self._groups.append((float(g[0].l0), g, rep, objs))
        return self._groups

    @property
    def fit(self):
        if self._fit is False:
            from ..analysis.continuum_fit import ContinuumFit

            groups = self.groups
            try:
                self._fit = ContinuumFit().compute([r for _, g, _, _ in groups for r in g])
            except ConfigError:
                self._fit = None
        return self._fit

    def per_run(self, index: int) -> list[dict[str, Any]]:
        """Per-run analyses of group ``index``, one dict per run: ``events``
        (:class:`~verticalization.analysis.reorientation.ReorientationEvents` of that run
        alone, None without events) and ``avalanches`` (its
        :class:`~verticalization.analysis.avalanches.Avalanches` at the group's t_f, None
        where the group has none).  The runs of a group are its independent samples: the
        figures' errors of per-run quantities are SEMs over them (computed once)."""
        if index not in self._per_run:
            from ..analysis.avalanches import Avalanches
            from ..analysis.reorientation import ReorientationEvents

            _, runs, _, objs = self.groups[index]
            group_av = objs.get("avalanches")
            out = []
            for k, run in enumerate(runs):
                try:
                    ev = ReorientationEvents().compute([run])
                except ConfigError:
                    ev = None
                av = None
                if ev is not None and group_av is not None:
                    av = Avalanches(facilitation_time=group_av.facilitation_time_used,
                                    seed=self.seed + k).compute(ev)
                out.append({"events": ev, "avalanches": av})
            self._per_run[index] = out
        return self._per_run[index]

    def group(self, l0: float):
        """The group whose l0 is nearest ``l0``."""
        return min(self.groups, key=lambda g: abs(g[0] - l0))

    def wall_times(self) -> dict[str, float | None]:
        return {p["name"]: p["wall_time"] for p in self.ensure()["points"]}


def save(fig, out_dir: Path, name: str) -> list[str]:
    """``fig`` as ``NAME.pdf`` and ``NAME.png`` (150 dpi) in ``out_dir``; closes it."""
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    for ext in ("pdf", "png"):
        path = out_dir / f"{name}.{ext}"
        fig.savefig(path, dpi=150)
        files.append(str(path))
    plt.close(fig)
    return files


def write_csv(path: Path, header: list[str], rows) -> str:
    """Rows of numbers (None and NaN written empty) as a CSV file with ``header``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for row in rows:
            w.writerow(["" if v is None or (isinstance(v, float) and not math.isfinite(v))
                        else (f"{v:.10g}" if isinstance(v, float) else v) for v in row])
    return str(path)


def fmt(value: float, err: float | None = None, spec: str = ".3g", unit: str = "") -> str:
    """``value ± err unit``; ``err`` None: the value alone; NaN: marked as without error.

    A value that is None or not finite reads "not measurable", without the unit (the
    caller writes the unit here, not after the call, so that no "not measurable min"
    appears)."""
    if value is None or not math.isfinite(value):
        return "not measurable"
    u = f" {unit}" if unit else ""
    if err is None:
        return f"{format(value, spec)}{u}"
    if not math.isfinite(err):
        return f"{format(value, spec)}{u} (no error: too few runs or events)"
    err_text = format(err, spec)
    if err > 0 and float(err_text) == 0.0:  # "± 0.00" would read as no spread at all
        err_text = format(err, ".1g")
    return f"{format(value, spec)} ± {err_text}{u}"


def markdown_table(statements: list[Statement]) -> str:
    head = ("| statement | source | paper | ours | agree | criterion |\n"
            "|---|---|---|---|---|---|\n")
    def cell(text: str) -> str:
        return str(text).replace("|", "\\|")

    rows = [f"| {cell(s.statement)} | {cell(s.source)} | {cell(s.paper)} | {cell(s.ours)} | "
            f"{s.agree}{' (' + cell(s.note) + ')' if s.note else ''} | {cell(s.criterion)} |"
            for s in statements]
    return head + "\n".join(rows) + "\n"
