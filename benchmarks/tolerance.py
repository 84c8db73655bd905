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
the mean avalanche size at t_f = 1 and 5 min (one run's t_f is
rarely resolved); in full 3D the height, volume, aspect ratio and layers of the last frame; and the stepper's counts (accepted and
rejected steps, force evaluations) from the run's last checkpoint.  Then, per
configuration (the points' parameters other than the seed), the mean ± SEM over seeds and
each configuration's difference from the reference in combined SEM,
z = (m - m_ref) / sqrt(s^2 + s_ref^2), and, for the pooled per-event distributions
(reorientation lengths and pressures), the two-sample Kolmogorov-Smirnov p-value against
the reference's pool.  With K observables and no real difference, |z| > 2 happens in about
5 % of them by chance.

The per-run measurements are kept in ``DIR/tolerance.json`` (one entry per point, the
point's folder as its key), so a rerun after more points have finished measures only those.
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
from verticalization.analysis.data import as_runs
from verticalization.analysis.report import analyze_group, json_safe
from verticalization.analysis.reorientation import ReorientationEvents
from verticalization.io import Trajectory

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


def measure(point_dir: str) -> dict:
    """One finished run: its report, the stepper counts and the per-event samples."""
    path = os.path.join(point_dir, "run.h5")
    with open(os.path.join(point_dir, "point.json")) as fh:
        point = json.load(fh)
    runs = as_runs([path])
    rep, objs = analyze_group(runs)
    with Trajectory(path) as traj:
        _, arrays, _ = traj.checkpoint()
        sim = Simulation.from_checkpoint(traj.params, traj.seed, arrays)
        counts = {"_divisions": traj.n_events("divisions"),
                  "_removals": traj.n_events("removals")}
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


def _value(fn, rep):
    try:
        v = fn(rep)
    except (KeyError, IndexError, TypeError):
        return math.nan
    return math.nan if v is None else float(v)


def _mean_sem(values):
    v = np.asarray([x for x in values if math.isfinite(x)])
    if v.size == 0:
        return math.nan, math.nan, 0
    sem = v.std(ddof=1) / math.sqrt(v.size) if v.size > 1 else math.nan
    return float(v.mean()), float(sem), int(v.size)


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
    ap.add_argument("--plot", default=None, metavar="PNG",
                    help="also draw each configuration's z per observable into this file")
    args = ap.parse_args(argv)
    cache_path = os.path.join(args.sweep_dir, "tolerance.json")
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
            if json.load(fh).get("status") != "done":
                continue
        print(f"measuring {name}", file=sys.stderr, flush=True)
        cache[name] = measure(os.path.join(args.sweep_dir, name))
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
        stats = {k: _mean_sem([_value(fn, r) for r in groups[k]]) for k in keys}
        if not any(n for _, _, n in stats.values()):
            continue  # not measured in these runs (the 3D structure of quasi-3D runs)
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
                    text += f" ({z:+.1f})"
                    zs[k].append(z)
                    labels.setdefault(k, []).append(label)
            if n != len(groups[k]):
                text += f" [{n}]"
            cells.append(text)
        print(f"| {label} | " + " | ".join(cells) + " |")
    for column, what in (("_event_lengths", "reorientation lengths"),
                         ("_event_pressures", "reorientation pressures")):
        pool = {k: np.concatenate([np.asarray(r.get(column, []), float) for r in groups[k]])
                for k in keys}
        cells = [f"{pool[ref].size} events"]
        for k in keys[1:]:
            if pool[k].size and pool[ref].size:
                cells.append(f"{pool[k].size} events, KS p = "
                             f"{ks_2samp(pool[k], pool[ref]).pvalue:.2f}")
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
    fig, ax = plt.subplots(figsize=(6.4, 0.28 * len(rows) + 1.4))
    ax.axvspan(-2, 2, color="0.92", zorder=0)
    ax.axvline(0, color="0.6", lw=0.8)
    y = np.arange(len(rows))
    for j, k in enumerate(keys):
        z = [dict(zip(labels[k], zs[k])).get(r, np.nan) for r in rows]
        ax.plot(z, y + (j - (len(keys) - 1) / 2) * 0.2, "o", ms=4, label=k)
    ax.set_yticks(y, rows, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel(f"difference from {ref} [combined SEM]")
    ax.set_xlim(-4, 4)
    ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
    ax.set_title("grey: |z| < 2", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
