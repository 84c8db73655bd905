"""The contact laws compared on the paper's observables, seed by seed (issue: smooth vs exact).

    python benchmarks/law_comparison.py RUN_DIR [RUN_DIR ...] [--until 230min]

Reads every ``run.h5`` under the given sweep directories, groups the runs by contact
law and smooth angle (``exact``, ``smooth 0.1``, ...) and l0, and prints per group the
mean ± SEM over seeds of: the onset of verticalization, the number of reorientation
events, ⟨p_r⟩ and ⟨log10 τ_r⟩ (all events, and per cell-length bin: p_r(ℓ), τ_r(ℓ)),
the vertical fraction and the width of the vertical peak of P(|n_z|) at the last frame,
the mean avalanche size at t_f = 1 min and the expansion speed c*.  Each group is then
compared with the reference group of the same l0 (``--reference``, default ``smooth
0.1``, the engine's default before this comparison moved it to 0.05): the difference in
units of the combined SEM
``z = (m - m_ref) / sqrt(sem² + sem_ref²)``.

``--until T`` truncates every run to its frames and events at or before T (so that runs
that stopped early, like the exact law's, are compared at equal times); only seeds that
every group of an l0 reaches are kept then.  Without it, runs that stopped before the
longest run of their l0 are left out (and named on stderr).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from verticalization.analysis.avalanches import Avalanches
from verticalization.analysis.data import RunData
from verticalization.analysis.expansion import ExpansionSpeed
from verticalization.analysis.orientation import OrientationDistribution, Verticalization
from verticalization.analysis.reorientation import ReorientationEvents
from verticalization.errors import ConfigError
from verticalization.units import parse_duration

EDGES = np.arange(1.0, 4.51, 0.5)
SCALARS = ["t_end_min", "onset_min", "n_events", "mean_p_r", "mean_log_tau", "vertical_fraction",
           "peak_width", "avalanche_1min", "c_star"]


def label(params) -> str:
    return "exact" if params.contact_law == "exact" else f"smooth {params.smooth_angle:g}"


def truncate(run: RunData, t_max: float) -> RunData:
    k = int(np.searchsorted(run.times, t_max + 1e-6, side="right"))
    events = {}
    for kind in ("divisions", "removals", "reorientations"):
        table = run.events(kind)
        if table is None:
            continue
        keep = np.asarray(table["time"]) <= t_max + 1e-6
        events[kind] = {c: np.asarray(v)[keep] for c, v in table.items()}
    return RunData(run.times[:k], [run.frame(i) for i in range(k)], run.radius, events=events,
                   params=run.params, seed=run.seed, name=run.name, substrate=run.substrate)


def measure(run: RunData) -> dict:
    out = {"t_end_min": run.times[-1] / 60.0}
    vert = Verticalization().compute(run)
    out["onset_min"] = vert.onset_time / 60.0
    ev = ReorientationEvents(length_bins=EDGES).compute(run)
    out["n_events"] = float(ev.n_events)
    out["mean_p_r"] = float(np.mean(ev.pressures)) if ev.n_events else math.nan
    tau = np.asarray(ev.torques)
    tau = tau[tau > 0]
    out["mean_log_tau"] = float(np.mean(np.log10(tau))) if tau.size else math.nan
    out["p_r_by_l"] = np.asarray(ev.mean_pressure_by_length, float)
    out["log_tau_by_l"] = np.asarray(ev.mean_log_torque_by_length, float)
    orient = OrientationDistribution(time=None).compute(run)
    out["vertical_fraction"] = float(orient.vertical_fraction)
    out["peak_width"] = float(orient.vertical_peak_widths[0])
    try:
        out["avalanche_1min"] = float(Avalanches(facilitation_time=60.0, seed=1).compute(ev)
                                      .mean_size)
    except ConfigError:
        out["avalanche_1min"] = math.nan
    try:
        out["c_star"] = float(ExpansionSpeed().compute(run).mean_speed * 3600.0)
    except ConfigError:
        out["c_star"] = math.nan
    return out


def mean_sem(values):
    v = np.asarray([x for x in values if np.isfinite(x)], float)
    if v.size == 0:
        return math.nan, math.nan, 0
    if v.size == 1:
        return float(v[0]), math.nan, 1
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)), int(v.size)


def fmt(m, e, digits=3):
    if not np.isfinite(m):
        return "-"
    return f"{m:.{digits}g}" if not np.isfinite(e) else f"{m:.{digits}g} ± {e:.2g}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--until", default=None, help="truncate every run at this time")
    ap.add_argument("--reference", default="smooth 0.1")
    args = ap.parse_args(argv)
    t_max = None if args.until is None else parse_duration(args.until, "--until")
    runs = defaultdict(dict)     # (l0, label) -> seed -> RunData
    for d in args.dirs:
        for path in sorted(Path(d).glob("*/run.h5")):
            try:
                run = RunData.from_trajectory(path)
            except Exception as exc:     # a run still being written
                print(f"skipped {path}: {exc}", file=sys.stderr)
                continue
            if run.n_frames < 2:
                continue
            runs[(run.l0, label(run.params))][run.seed] = run
    if t_max is None:  # whole runs: only those that reached the longest run of their l0
        for l0 in {k[0] for k in runs}:
            keys = [k for k in runs if k[0] == l0]
            end = max(r.times[-1] for k in keys for r in runs[k].values())
            for k in keys:
                short = [s for s, r in runs[k].items() if r.times[-1] < end - 1e-6]
                for s in short:
                    print(f"left out (stopped at {runs[k][s].times[-1] / 60:.0f} of "
                          f"{end / 60:.0f} min): l0 = {l0:g}, {k[1]}, seed {s}",
                          file=sys.stderr)
                    del runs[k][s]
    else:
        for l0 in {k[0] for k in runs}:
            keys = [k for k in runs if k[0] == l0]
            common = set.intersection(*[{s for s, r in runs[k].items()
                                         if r.times[-1] >= t_max - 1e-6} for k in keys])
            for k in keys:
                runs[k] = {s: truncate(runs[k][s], t_max) for s in sorted(common)}
    res = {k: {s: measure(r) for s, r in sorted(v.items())} for k, v in runs.items() if v}
    print(f"runs truncated at {args.until}" if t_max is not None else "whole runs")
    print("\n| l0 [µm] | law | seeds | " + " | ".join(SCALARS) + " |")
    print("|" + " --- |" * (len(SCALARS) + 3))
    stats = {}
    for (l0, lab), per in sorted(res.items()):
        row = {c: mean_sem([m[c] for m in per.values()]) for c in SCALARS}
        for c in ("p_r_by_l", "log_tau_by_l"):
            arr = np.array([m[c] for m in per.values()])
            row[c] = [mean_sem(arr[:, j]) for j in range(arr.shape[1])]
        stats[(l0, lab)] = row
        print(f"| {l0:g} | {lab} | {','.join(str(s) for s in per)} | "
              + " | ".join(fmt(*row[c][:2]) for c in SCALARS) + " |")
    print(f"\nDifference from '{args.reference}' in combined SEM (z):\n")
    print("| l0 [µm] | law | " + " | ".join(SCALARS[1:]) + " | p_r(ℓ) per bin | log τ_r(ℓ) per bin |")
    print("|" + " --- |" * (len(SCALARS) + 3))
    centres = 0.5 * (EDGES[1:] + EDGES[:-1])
    for (l0, lab), row in sorted(stats.items()):
        ref = stats.get((l0, args.reference))
        if ref is None or lab == args.reference:
            continue

        def z(a, b):
            (m, e, _), (mr, er, _) = a, b
            s = math.hypot(e, er) if np.isfinite(e) and np.isfinite(er) else math.nan
            return (m - mr) / s if s and np.isfinite(s) else math.nan

        cells = [f"{z(row[c], ref[c]):+.1f}" for c in SCALARS[1:]]
        bins = []
        for c in ("p_r_by_l", "log_tau_by_l"):
            bins.append(", ".join(f"{centres[j]:g}: {z(row[c][j], ref[c][j]):+.1f}"
                                  for j in range(len(centres))
                                  if np.isfinite(z(row[c][j], ref[c][j]))))
        print(f"| {l0:g} | {lab} | " + " | ".join(cells) + f" | {bins[0]} | {bins[1]} |")
    print("\np_r(ℓ) [pN/µm] per bin (mean ± SEM over seeds; bins of ℓ centred at "
          + ", ".join(f"{c:g}" for c in centres) + " µm):\n")
    for (l0, lab), row in sorted(stats.items()):
        print(f"- l0 = {l0:g}, {lab}: "
              + "; ".join(fmt(*row["p_r_by_l"][j][:2]) for j in range(len(centres))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
