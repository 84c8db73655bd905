"""Compare the paper's exact contact law with the smooth near-parallel law.

    python benchmarks/contact_laws.py --seeds 1 2 3 --t-end 6h
    python benchmarks/contact_laws.py --laws smooth --atols 1e-5 1e-6 1e-7 --seeds 1 2

For each contact law, absolute tolerance and seed, grows the standard biofilm
(preset ``paper``, l0 = 1 µm) and prints one row: wall time, accepted and
rejected steps, the mean accepted step in the first hour (a lone cell, the
z mode limits the step) and in the last simulated hour, the final cell count,
the first time any cell is vertical (|n_z| > 0.5), the onset time (first
frame with at least 5 vertical cells), and the core vertical fraction
(vertical share of the cells within half the basal radius of the colony
centre) at the end.  A summary table gives mean ± standard deviation over
seeds.  ``--max-wall`` stops a run that exceeds its wall-time budget and
reports how far it got.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from verticalization import preset
from verticalization.abm.simulation import Simulation
from verticalization.analysis.footprint import basal_radius
from verticalization.units import parse_duration


def core_vertical_fraction(cells: dict, radius: float) -> float:
    nz = np.abs(cells["director"][:, 2])
    xy = cells["position"][:, :2]
    rb = basal_radius(cells["position"], cells["director"], cells["length"], radius)
    r = np.linalg.norm(xy - xy.mean(axis=0), axis=1)
    core = r <= 0.5 * rb
    return float(np.mean(nz[core] > 0.5)) if core.any() else float("nan")


def one_run(law: str, atol: float, seed: int, t_end: float, frame: float, max_wall: float,
            cutoff: float = 1e-3) -> dict:
    params = preset("paper", l0=1.0, contact_law=law, atol=atol, adhesion_cutoff=cutoff)
    sim = Simulation(params, seed=seed)
    first_vertical = onset = None
    steps_at = {}
    t = 0.0
    while t < t_end - 1e-9:
        t = min(t + frame, t_end)
        sim.advance_to(t)
        steps_at[t] = sim.stats["steps"]
        cells = sim.cells()
        nv = int(np.sum(np.abs(cells["director"][:, 2]) > 0.5))
        if nv >= 1 and first_vertical is None:
            first_vertical = t / 60.0
        if nv >= 5 and onset is None:
            onset = t / 60.0
        if sim.wall_time > max_wall:
            break
    s = sim.stats
    hour = 3600.0
    first_hour = steps_at.get(min(hour, t), s["steps"])
    last_start = max((k for k in steps_at if k <= t - hour), default=None)
    last_dt = hour / (s["steps"] - steps_at[last_start]) if last_start is not None else None
    return {
        "law": law, "atol_um": atol, "cutoff_R": cutoff, "seed": seed, "t_reached_min": t / 60.0,
        "wall_s": s["wall_time"], "steps": s["steps"], "rejected": s["rejected"],
        "dt_first_hour_s": min(hour, t) / max(first_hour, 1), "dt_last_hour_s": last_dt,
        "n_cells": sim.n_cells, "first_vertical_min": first_vertical, "onset_min": onset,
        "core_vertical_end": core_vertical_fraction(sim.cells(), params.radius),
    }


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def _print_table(rows, columns) -> None:
    print("| " + " | ".join(columns) + " |")
    print("| " + " | ".join("---" for _ in columns) + " |")
    for r in rows:
        print("| " + " | ".join(_fmt(r.get(c)) for c in columns) + " |", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--laws", nargs="+", default=["smooth", "exact"])
    ap.add_argument("--atols", type=float, nargs="+", default=[1e-6])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--cutoffs", type=float, nargs="+", default=[1e-3],
                    help="adhesion regularisation depths eps/R (0: the paper's exact law)")
    ap.add_argument("--t-end", default="6h")
    ap.add_argument("--frame", default="10min")
    ap.add_argument("--max-wall", type=float, default=1800.0, help="wall budget per run [s]")
    args = ap.parse_args(argv)
    t_end = parse_duration(args.t_end, "--t-end")
    frame = parse_duration(args.frame, "--frame")
    columns = ["law", "atol_um", "cutoff_R", "seed", "t_reached_min", "wall_s", "steps", "rejected",
               "dt_first_hour_s", "dt_last_hour_s", "n_cells", "first_vertical_min",
               "onset_min", "core_vertical_end"]
    rows = []
    print()
    print("| " + " | ".join(columns) + " |")
    print("| " + " | ".join("---" for _ in columns) + " |", flush=True)
    for law in args.laws:
        for atol in args.atols:
            for cutoff in args.cutoffs:
                for seed in args.seeds:
                    r = one_run(law, atol, seed, t_end, frame, args.max_wall, cutoff)
                    rows.append(r)
                    print("| " + " | ".join(_fmt(r.get(c)) for c in columns) + " |",
                          flush=True)
    print("\nMean ± standard deviation over seeds:\n")
    stats = ["wall_s", "steps", "dt_last_hour_s", "n_cells", "first_vertical_min", "onset_min",
             "core_vertical_end"]
    summary = []
    groups = sorted({(r["law"], r["atol_um"], r["cutoff_R"]) for r in rows},
                    key=lambda g: (args.laws.index(g[0]), g[1], g[2]))
    for law, atol, cutoff in groups:
        group = [r for r in rows if (r["law"], r["atol_um"], r["cutoff_R"]) == (law, atol,
                                                                                  cutoff)]
        out = {"law": law, "atol_um": atol, "cutoff_R": cutoff, "runs": len(group)}
        for key in stats:
            vals = np.array([r[key] for r in group if r[key] is not None], dtype=float)
            vals = vals[np.isfinite(vals)]
            out[key] = (f"{vals.mean():.4g} ± {vals.std(ddof=1) if len(vals) > 1 else 0:.2g}"
                        if len(vals) else None)
        summary.append(out)
    _print_table(summary, ["law", "atol_um", "cutoff_R", "runs", *stats])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
