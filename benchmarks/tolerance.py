"""Do the paper's observables depend on the stepper or on its tolerance?

    verticalization sweep run benchmarks/sweeps/tolerance.toml --out DIR   # 80 runs
    python benchmarks/tolerance.py DIR                      # the table below
    python benchmarks/tolerance.py DIR --reference integrator=rkf45,atol=1e-06

Reads a sweep directory whose points differ in ``integrator``, ``atol`` (or any other
parameter) and ``seed``.  Each finished run is measured on its own with the package's
analyses (:func:`verticalization.analysis.report.analyze_group`, the engine of
``verticalization analyze``): onset, vertical fraction and the width of the vertical peak
of P(|n_z|), expansion speed, final basal radius and cell count, the radial decay length
xi, interior surface pressure, the reorientation events (number, mean length, mean
horizontal length, share after division, pressure against the compression threshold),
the mean avalanche size at t_f = 1 and 5 min (one run's t_f is rarely resolved), in full
3D the height, volume, aspect ratio and layers of the last frame; and the stepper's counts
(accepted and rejected steps, force evaluations) from the run's last checkpoint.  Then, per
configuration (the points' parameters other than the seed), the mean ± SEM over seeds and
each configuration's difference from the reference in combined SEM,
z = (m - m_ref) / sqrt(s^2 + s_ref^2), and, for the pooled per-event distributions
(reorientation lengths and pressures), the two-sample Kolmogorov-Smirnov p-value against
the reference's pool, both as if the events were independent and by permuting whole runs
between the two sets (the valid one: a run's events are correlated).  With K observables
and no real difference, |z| > 2 happens in about 5 % of them by chance.

``--until T`` measures every run as it was at time T (its frames and events up to then),
for runs that end at different times (``code-compat`` stops at 700 cells) or have not
finished: a point still running is measured once its run has a frame at T; the stepper
rows are then left out (the checkpoint's counts are those of the whole run).

The per-run measurements are kept in ``DIR/tolerance.json`` (with ``--until``,
``tolerance_until_<T>s.json``; one entry per point, the point's folder as its key), so a
rerun after more points have finished measures only those.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections import defaultdict

import numpy as np
from scipy.stats import ks_2samp

from verticalization.abm.simulation import Simulation
from verticalization.analysis.base import mean_sem
from verticalization.analysis.data import RunData, as_runs
from verticalization.analysis.report import analyze_group, json_safe
from verticalization.analysis.reorientation import ReorientationEvents
from verticalization.io import Trajectory
from verticalization.io.layout import EVENT_KINDS
from verticalization.units import parse_duration


def _avalanche(rep: dict, t_f_min: float):
    """Mean avalanche size at a given facilitation time (one run rarely fixes t_f itself)."""
    for row in rep.get("avalanche_table") or ():
        if row["t_f_min"] == t_f_min:
            return row["mean_size"]
    return None


#: (label, how to read it from one run's report).
OBSERVABLES = (
    ("force evaluations", lambda r: r["_evaluations"]),
    ("accepted steps", lambda r: r["_steps"]),
    ("rejected steps", lambda r: r["_rejected"]),
    ("wall time [s]", lambda r: r["_wall_s"]),
    ("final cells", lambda r: r["n_cells_final"][0]),
    ("divisions", lambda r: r["_divisions"]),
    ("cells removed (lost surface contact)", lambda r: r["_removals"]),
    ("final basal radius [µm]", lambda r: r["final_basal_radius_um"][0]),
    ("onset [min]", lambda r: r["onset_time_min"]),
    ("vertical fraction, surface cells", lambda r: r["vertical_fraction_final"][0]),
    ("vertical peak width", lambda r: r["vertical_peak_width"]),
    ("expansion speed [µm/h]", lambda r: r["expansion_speed_um_per_h"]),
    ("xi [µm]", lambda r: r["xi"]),
    ("interior pressure [pN/µm]", lambda r: r.get("mean_interior_pressure_pN_per_um")),
    ("reorientation events", lambda r: r.get("n_events")),
    ("mean reorientation length [µm]", lambda r: r.get("mean_reorientation_length_um")),
    ("mean horizontal length [µm]", lambda r: r.get("mean_horizontal_length_um")),
    ("share of events after division", lambda r: r.get("share_events_after_division")),
    ("p_r / p_t, all events", lambda r: (r.get("p_r_over_p_t") or {}).get("all", {})
     .get("mean")),
    ("mean avalanche size, t_f = 1 min", lambda r: _avalanche(r, 1.0)),
    ("mean avalanche size, t_f = 5 min", lambda r: _avalanche(r, 5.0)),
    # full 3D only (the structure of the last frame, Fig. 4c)
    ("top height H [µm]", lambda r: r["structure"]["top_height_um"][0]),
    ("union volume V [µm³]", lambda r: r["structure"]["union_volume_um3"][0]),
    ("aspect ratio H / R_B", lambda r: r["structure"]["aspect_ratio"][0]),
    ("mean layers", lambda r: r["structure"]["layers_mean"][0]),
)

STEPPER_ROWS = 4  # the first rows are the stepper's own counts, not observables


def truncated(run: RunData, until: float) -> RunData:
    """The run as it was at time ``until`` [s]: its frames and events up to then."""
    keep = run.times <= until + 1e-9
    if not keep.any():
        raise SystemExit(f"error: --until={until / 60:g} min is before {run.name}'s first "
                         "frame")
    events = {}
    for kind in EVENT_KINDS:
        table = run.events(kind)
        if table is None:
            continue
        rows = np.ones(len(next(iter(table.values()), [])), bool)
        for col in ("time", "time_vertical"):
            if col in table:
                rows &= np.asarray(table[col]) <= until + 1e-9
        events[kind] = {c: np.asarray(v)[rows] for c, v in table.items()}
    return RunData(run.times[keep], [run.frame(i) for i in np.flatnonzero(keep)],
                   run.radius, events=events, params=run.params, seed=run.seed,
                   name=run.name, substrate=run.substrate)


def measure(point_dir: str, until: float | None = None) -> dict:
    """One finished run: its report, the stepper counts and the per-event samples (with
    ``until``, of the run up to that time; the stepper counts are those of its end)."""
    path = os.path.join(point_dir, "run.h5")
    with open(os.path.join(point_dir, "point.json")) as fh:
        point = json.load(fh)
    runs = as_runs([path])
    if until is not None:
        runs = [truncated(runs[0], until)]
    rep, objs = analyze_group(runs)
    with Trajectory(path) as traj:
        _, arrays, _ = traj.checkpoint()
        sim = Simulation.from_checkpoint(traj.params, traj.seed, arrays)
    ev_div, ev_rem = runs[0].events("divisions"), runs[0].events("removals")
    counts = {"_divisions": len(ev_div["time"]) if ev_div else 0,
              "_removals": len(ev_rem["time"]) if ev_rem else 0}
    st = sim.stats
    rep = json_safe(rep)
    rep.update({"_evaluations": st["force_evaluations"], "_steps": st["steps"],
                "_rejected": st["rejected"], "_wall_s": point.get("wall_time"),
                "_params": point["params"], **counts})
    ev = objs.get("events")
    if isinstance(ev, ReorientationEvents):
        rep["_event_lengths"] = np.asarray(ev.lengths).tolist()
        rep["_event_pressures"] = np.asarray(ev.pressures).tolist()
    return rep


def ks_pvalues(runs_a: list, runs_b: list, n_perm: int = 2000, seed: int = 0
               ) -> tuple[float, float]:
    """Two-sample KS p-values of the pooled events of two sets of runs: as if every event
    were independent, and by permuting whole runs between the sets (the events of one run
    are correlated, through its size and its avalanches, so the first overstates the
    evidence where the runs differ among themselves)."""
    pooled = lambda runs: np.concatenate(runs) if runs else np.zeros(0)
    test = ks_2samp(pooled(runs_a), pooled(runs_b))
    observed = test.statistic
    everything, n_a = list(runs_a) + list(runs_b), len(runs_a)
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(n_perm):
        order = rng.permutation(len(everything))
        a = pooled([everything[i] for i in order[:n_a]])
        b = pooled([everything[i] for i in order[n_a:]])
        if a.size and b.size and ks_2samp(a, b).statistic >= observed - 1e-12:
            hits += 1
    return float(test.pvalue), (hits + 1) / (n_perm + 1)


def reached(sweep_dir: str, name: str, until: float) -> bool:
    """Whether an unfinished point's run has a frame at or after ``until`` [s]."""
    path = os.path.join(sweep_dir, name, "run.h5")
    try:
        with Trajectory(path) as traj:
            return traj.n_frames > 0 and float(traj.times[-1]) >= until - 1e-9
    except Exception:  # not yet written, or being written
        return False


def _value(fn, rep):
    try:
        v = fn(rep)
    except (KeyError, IndexError, TypeError):
        return math.nan
    return math.nan if v is None else float(v)


def _fmt(m, s):
    if not math.isfinite(m):
        return "-"
    mag = max(abs(m), abs(s) if math.isfinite(s) else 0.0)
    digits = 0 if mag >= 100 else 1 if mag >= 10 else 2 if mag >= 1 else 3
    return f"{m:,.{digits}f} ± {s:,.{digits}f}" if math.isfinite(s) else f"{m:,.{digits}f}"


def config_key(params: dict) -> str:
    return ",".join(f"{k}={params[k]!r}".replace("'", "") for k in sorted(params)
                    if k != "seed")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep_dir")
    ap.add_argument("--reference", default=None,
                    help="the configuration the others are compared with, as printed in "
                         "the table's header (default: the first)")
    ap.add_argument("--until", default=None, metavar="DURATION",
                    help="measure every run as it was at this time (e.g. 330min), so that "
                         "runs of different lengths are compared at one time (without the "
                         "stepper rows)")
    ap.add_argument("--plot", default=None, metavar="PNG",
                    help="also draw each configuration's z per observable into this file")
    args = ap.parse_args(argv)
    until = None if args.until is None else parse_duration(args.until, "until")
    cache_path = os.path.join(args.sweep_dir, "tolerance.json" if until is None else
                              f"tolerance_until_{until:g}s.json")
    cache = {}
    if os.path.exists(cache_path):
        with open(cache_path) as fh:
            cache = json.load(fh)
    names = sorted(d for d in os.listdir(args.sweep_dir)
                   if os.path.exists(os.path.join(args.sweep_dir, d, "point.json")))
    for name in names:
        if "_removals" in cache.get(name, {}):  # measured (by this version)
            continue
        with open(os.path.join(args.sweep_dir, name, "point.json")) as fh:
            done = json.load(fh).get("status") == "done"
        if not done and (until is None or not reached(args.sweep_dir, name, until)):
            continue
        print(f"measuring {name}", file=sys.stderr, flush=True)
        cache[name] = measure(os.path.join(args.sweep_dir, name), until)
        tmp = cache_path + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(cache, fh)
        os.replace(tmp, cache_path)

    groups: dict[str, list[dict]] = defaultdict(list)
    for name in names:
        if name in cache:
            groups[config_key(cache[name]["_params"])].append(cache[name])
    if not groups:
        print("no finished points", file=sys.stderr)
        return 1
    keys = sorted(groups)
    ref = args.reference or keys[0]
    if ref not in groups:
        print(f"error: --reference={ref!r} is not a configuration here; allowed: "
              f"{', '.join(keys)}", file=sys.stderr)
        return 2
    keys = [ref] + [k for k in keys if k != ref]
    print(f"# {args.sweep_dir}: mean ± SEM over seeds; (z) = difference from {ref} in "
          "combined SEM")
    print("| observable | " + " | ".join(f"{k} (n = {len(groups[k])})" for k in keys) + " |")
    print("|---" * (len(keys) + 1) + "|")
    zs = defaultdict(list)
    labels: dict[str, list[str]] = {}
    for i, (label, fn) in enumerate(OBSERVABLES):
        stats = {k: mean_sem([_value(fn, r) for r in groups[k]]) for k in keys}
        if not any(n for _, _, n in stats.values()):
            continue  # not measured in these runs (the 3D structure of quasi-3D runs)
        if i < STEPPER_ROWS and until is not None:
            continue  # the counts are those of whole runs, not of the runs until then
        m0, s0, _ = stats[ref]
        cells = []
        for k in keys:
            m, s, n = stats[k]
            text = _fmt(m, s)
            if k != ref and math.isfinite(m) and math.isfinite(m0):
                if i < STEPPER_ROWS:
                    text += f" ({m0 / m:.2f}x)" if m else ""
                else:
                    z = (m - m0) / math.hypot(s, s0) if math.hypot(s, s0) > 0 else math.nan
                    if math.isfinite(z):
                        text += f" ({z:+.1f})"
                        zs[k].append(z)
                        labels.setdefault(k, []).append(label)
            if n != len(groups[k]):
                text += f" [{n}]"
            cells.append(text)
        print(f"| {label} | " + " | ".join(cells) + " |")
    for column, what in (("_event_lengths", "reorientation lengths"),
                         ("_event_pressures", "reorientation pressures")):
        per_run = {k: [np.asarray(r.get(column, []), float) for r in groups[k]] for k in keys}
        n_ref = sum(v.size for v in per_run[ref])
        cells = [f"{n_ref} events"]
        for k in keys[1:]:
            n_k = sum(v.size for v in per_run[k])
            if n_k and n_ref:
                p_iid, p_perm = ks_pvalues(per_run[k], per_run[ref])
                cells.append(f"{n_k} events, KS p = {p_iid:.2f} (runs permuted: {p_perm:.2f})")
            else:
                cells.append("-")
        print(f"| pooled {what} | " + " | ".join(cells) + " |")
    print()
    print("(stepper rows: the reference's mean over this one's; observables: z; "
          "[n]: seeds where the observable was measurable)")
    for k in keys[1:]:
        z = np.asarray([v for v in zs[k] if math.isfinite(v)])
        print(f"{k}: {z.size} observables, max |z| = {np.abs(z).max():.1f}, "
              f"{int((np.abs(z) > 2).sum())} with |z| > 2, rms z = {math.sqrt((z**2).mean()):.2f}")
    if args.plot:
        plot_z(zs, labels, keys[1:], ref, args.plot)
    return 0


def plot_z(zs, labels, keys, ref, path) -> None:
    """Dot plot: each configuration's z per observable against the band |z| < 2."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = labels[keys[0]]
    fig, ax = plt.subplots(figsize=(6.4, 0.28 * len(rows) + 1.4 + 0.2 * len(keys)),
                           layout="constrained")
    ax.axvspan(-2, 2, color="0.92", zorder=0)
    ax.axvline(0, color="0.6", lw=0.8)
    y = np.arange(len(rows))
    every = [v for k in keys for v in zs[k] if np.isfinite(v)]
    edge = max(4.0, np.ceil(max(np.abs(every), default=0.0)) + 0.5)   # no point clipped
    for j, k in enumerate(keys):
        z = [dict(zip(labels[k], zs[k])).get(r, np.nan) for r in rows]
        ax.plot(z, y + (j - (len(keys) - 1) / 2) * 0.2, "o", ms=4, label=k)
    ax.set_yticks(y, rows, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel(f"difference from {ref} [combined SEM]")
    ax.set_xlim(-edge, edge)
    fig.legend(fontsize=7, loc="outside lower center", frameon=False)  # below: no point hidden
    ax.set_title("grey: |z| < 2", fontsize=8)
    fig.savefig(path, dpi=150)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
