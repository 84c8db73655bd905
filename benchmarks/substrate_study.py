"""Colonies on curved substrates against the plane and the continuum model's prediction.

Reads a sweep directory whose state points differ in ``substrate``, ``substrate_radius``,
``substrate_side`` and ``seed`` (docs/substrates.md, section 6, gives the sweep file), and
prints, per substrate, mean ± SEM over the seeds of:

* the onset of verticalization (the first frame from which at least ``m`` surface cells
  have |n . nu| > 0.5 in every later frame; m = 3, as ``analyze``, and m = 5 to show how
  the number depends on that threshold);
* the basal (geodesic) radius R_B at that frame (footprints' true surface area);
* the expansion speed c* (``analyze``'s linear fit of R_B(t) from 30 min after the onset);
* the cells and the vertical fraction of the surface cells at the end.

For the spheres it adds the continuum model's prediction (Supplementary Fig. 14): the
incompressible film reaches the plane's onset pressure at the geodesic extent
``R_B*(sphere) = 2 Rs arccos(exp(-R_B*(plane)^2 / 8 Rs^2))``, from the plane runs' mean
R_B at onset.  The continuum surface has the same intrinsic geometry from either side, so
it predicts the same for the inside of a sphere as for the outside.

    python benchmarks/substrate_study.py DIR [--csv out.csv]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

import numpy as np

from verticalization.analysis.data import RunData
from verticalization.analysis.expansion import ExpansionSpeed, basal_radius_series
from verticalization.analysis.orientation import Verticalization
from verticalization.figures.curvature import onset_extent_sphere


def mean_sem(values):
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan, 0
    sem = v.std(ddof=1) / math.sqrt(v.size) if v.size > 1 else math.nan
    return float(v.mean()), float(sem), int(v.size)


def fmt(m, s, digits=1):
    if not np.isfinite(m):
        return "none"
    return f"{m:.{digits}f} ± {s:.{digits}f}" if np.isfinite(s) else f"{m:.{digits}f}"


def measure(path: Path) -> dict:
    run = RunData.from_trajectory(path)
    p = run.params
    out = {"substrate": p.substrate, "radius": p.substrate_radius, "side": p.substrate_side,
           "seed": run.seed, "cells_final": int(run.frame(run.n_frames - 1)["position"].shape[0])}
    rb = basal_radius_series(run)
    for m in (3, 5):
        t_on = float(Verticalization(min_vertical=m).compute(run).onset_times[0])
        out[f"onset_min_m{m}"] = t_on / 60.0
        out[f"rb_onset_um_m{m}"] = float(rb[run.nearest_frame(t_on)]) if np.isfinite(t_on) \
            else math.nan
    exp = ExpansionSpeed().compute(run)
    out["c_um_per_h"] = float(exp.speeds[0]) * 3600.0
    last = Verticalization().compute(run)
    n, nv = last.n_cells[0][-1], last.n_vertical[0][-1]
    out["vertical_fraction_final"] = float(nv / n) if n else math.nan
    out["rb_final_um"] = float(rb[-1])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("--csv", type=Path, default=None)
    args = ap.parse_args()
    rows = []
    for folder in sorted(args.sweep.iterdir()):
        rec = folder / "point.json"
        if not rec.exists() or json.loads(rec.read_text()).get("status") != "done":
            continue
        rows.append(measure(folder / "run.h5"))
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["substrate"], r["radius"] or math.inf, r["side"]), []).append(r)
    order = sorted(groups, key=lambda k: (k[0] != "plane", k[2], -k[1]))
    plane = groups.get(("plane", math.inf, "outside"), [])
    rb_flat = mean_sem([r["rb_onset_um_m3"] for r in plane])
    print("| substrate | seeds | onset [min] (m=3) | onset [min] (m=5) | R_B at onset [µm] (m=3) "
          "| continuum R_B* [µm] | c* [µm/h] | vertical fraction at the end | cells at the end |")
    print("|---|---|---|---|---|---|---|---|---|")
    for key in order:
        g = groups[key]
        kind, Rs, side = key
        name = "plane" if kind == "plane" else f"{kind} {side}, Rs = {Rs:g} µm"
        pred = "-"
        if kind == "sphere" and np.isfinite(rb_flat[0]):
            lo, mid, hi = (float(onset_extent_sphere(rb_flat[0] + d, Rs))
                           for d in (-rb_flat[1], 0.0, rb_flat[1]))
            pred = f"{mid:.1f} ± {0.5 * (hi - lo):.1f}"
        on3 = mean_sem([r["onset_min_m3"] for r in g])
        on5 = mean_sem([r["onset_min_m5"] for r in g])
        rb = mean_sem([r["rb_onset_um_m3"] for r in g])
        c = mean_sem([r["c_um_per_h"] for r in g])
        vf = mean_sem([r["vertical_fraction_final"] for r in g])
        cells = ", ".join(str(r["cells_final"]) for r in sorted(g, key=lambda r: r["seed"]))
        print(f"| {name} | {len(g)} | {fmt(*on3[:2], 0)} ({on3[2]} of {len(g)}) | "
              f"{fmt(*on5[:2], 0)} ({on5[2]}) | {fmt(*rb[:2])} | {pred} | {fmt(*c[:2], 2)} | "
              f"{fmt(*vf[:2], 2)} | {cells} |")


if __name__ == "__main__":
    main()
