"""Steppers compared on the runs the stiffness limits: RKF45 against RKC.

    python benchmarks/stiff.py                               # every case, seeds 1-3
    python benchmarks/stiff.py --cases 3d-4h --seeds 1 2 3 --steppers rkc rkf45
    python benchmarks/stiff.py --cases quasi3d --atol rkc=1e-5

Cases: ``quasi3d`` (preset ``paper``, l0 = 1 µm, 6 h), ``3d-4h`` and ``3d-6h`` (preset
``paper-3d``), ``code-compat`` (preset ``code-compat`` until 700 cells).  For each stepper
and seed: accepted and rejected steps, force evaluations, wall time, the final cell count,
the first time a cell is vertical (|n_z| > 0.5), the vertical fraction of the final frame's
surface-adhered cells and the width of their vertical peak of P(n_z) (the standard
deviation of |n_z| over the vertical ones), then the mean ± SEM over seeds per stepper, so
that a difference can be read against the seed spread.  Surface-adhered: the lowest point
of the cell within R of the surface.  The first line records the machine and its load.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from verticalization import preset
from verticalization.abm.simulation import Simulation
from verticalization.analysis.cells import on_surface
from verticalization.params import VERTICAL_NZ

CASES = {
    "quasi3d": ("paper", 6 * 3600.0, None),
    "3d-4h": ("paper-3d", 4 * 3600.0, None),
    "3d-6h": ("paper-3d", 6 * 3600.0, None),
    "code-compat": ("code-compat", None, 700),
}


def surface_cells(sim: Simulation) -> np.ndarray:
    """Surface-adhered: the lowest point of the cell within R of the surface."""
    n = sim.n_cells
    return on_surface({"position": sim.pos[:n], "length": sim.length[:n],
                       "director": sim.dirn[:n]}, sim.params.radius, tolerance=1.0)


def one_run(case: str, stepper: str, seed: int, atol: float | None, frame: float,
            verbose: bool = False) -> dict:
    name, t_end, max_cells = CASES[case]
    changes = {"integrator": stepper}
    if atol is not None:
        changes["atol"] = atol
    params = preset(name, **changes)
    sim = Simulation(params, seed=seed)
    t0 = time.perf_counter()
    c0 = time.process_time()
    first_vertical = None
    t = 0.0
    while True:
        t += frame
        if t_end is not None:
            t = min(t, t_end)
        sim.advance_to(t)
        nz = np.abs(sim.dirn[:sim.n_cells, 2])
        if first_vertical is None and np.any(nz > VERTICAL_NZ):
            first_vertical = t
        if verbose:
            print(f"  {case} {stepper} seed {seed}: t = {t / 60:.0f} min, {sim.n_cells} cells, "
                  f"{time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
        if (t_end is not None and t >= t_end) or (max_cells and sim.n_cells >= max_cells):
            break
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    adhered = surface_cells(sim)
    nz = np.abs(sim.dirn[:sim.n_cells, 2])[adhered]
    vertical = nz[nz > VERTICAL_NZ]
    st = sim.stats
    return {"case": case, "stepper": stepper, "seed": seed, "atol": params.atol,
            "steps": st["steps"], "rejected": st["rejected"],
            "evaluations": st["force_evaluations"],
            "wall_s": wall, "cpu_s": cpu, "t_end_min": sim.time / 60.0, "cells": sim.n_cells,
            "first_vertical_min": None if first_vertical is None else first_vertical / 60.0,
            "vertical_fraction": float(vertical.size / max(nz.size, 1)),
            "peak_width": float(vertical.std()) if vertical.size > 1 else None}


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def _mean_sem(values) -> str:
    v = np.array([x for x in values if x is not None], float)
    if v.size == 0:
        return "-"
    if v.size == 1:
        return f"{v[0]:.4g}"
    return f"{v.mean():.4g} ± {v.std(ddof=1) / np.sqrt(v.size):.2g}"


COLUMNS = ["case", "stepper", "seed", "atol", "steps", "rejected", "evaluations", "wall_s",
           "cpu_s", "t_end_min", "cells", "first_vertical_min", "vertical_fraction", "peak_width"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    ap.add_argument("--steppers", nargs="+", default=["rkf45", "rkc"])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--atol", nargs="*", default=[], metavar="STEPPER=ATOL",
                    help="tolerance [µm] of a stepper (default: the preset's)")
    ap.add_argument("--frame", type=float, default=600.0, help="stop interval [s]")
    ap.add_argument("--progress", action="store_true", help="a line per stop on stderr")
    args = ap.parse_args(argv)
    atol = {}
    for item in args.atol:
        key, _, value = item.partition("=")
        atol[key] = float(value)
    print(f"machine: {os.cpu_count()} cores; load average at start "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}\n")
    print("| " + " | ".join(COLUMNS) + " |")
    print("| " + " | ".join("---" for _ in COLUMNS) + " |")
    rows = []
    for case in args.cases:
        for stepper in args.steppers:
            for seed in args.seeds:
                row = one_run(case, stepper, seed, atol.get(stepper), args.frame, args.progress)
                rows.append(row)
                print("| " + " | ".join(_fmt(row[c]) for c in COLUMNS) + " |", flush=True)
    print("\nMean ± SEM over seeds:\n")
    stats = ["evaluations", "wall_s", "cpu_s", "cells", "first_vertical_min", "vertical_fraction",
             "peak_width"]
    print("| case | stepper | " + " | ".join(stats) + " |")
    print("| --- | --- | " + " | ".join("---" for _ in stats) + " |")
    for case in args.cases:
        for stepper in args.steppers:
            sel = [r for r in rows if r["case"] == case and r["stepper"] == stepper]
            print(f"| {case} | {stepper} | "
                  + " | ".join(_mean_sem([r[c] for r in sel]) for c in stats) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
