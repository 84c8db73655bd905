"""Engine benchmarks: force-evaluation cost per cell, and the standard run.

    python benchmarks/engine.py                 # both parts, 1 and 2 threads, seeds 1-3
    python benchmarks/engine.py --forces-only   # per-cell force cost only
    python benchmarks/engine.py --threads 1 2 4 --sizes 10000
    python benchmarks/engine.py --law exact --t-end 3h --seeds 1 2 3
    python benchmarks/engine.py --forces-only --sizes 4 16 64 256 1000 --paths serial parallel

Prints Markdown tables.  Part 1 times one evaluation of all generalized forces and
velocities (pairs, surface, mobility) in a dense monolayer of N horizontal cells (N = 1e3,
1e4, 1e5) with each thread count, on the path the step loop takes (the prange loops from
``parallel_min`` cells, the serial loop below; ``--paths serial parallel`` times both at
every size instead), plus the Verlet-list build; ``eval_us_per_cell`` is wall time (best of
3), ``cpu_us_per_cell`` the process CPU time (all threads together: on a loaded machine the
one-thread CPU time is the steadier measure); ``speedup`` is against the first row of the
same size.  The first line records the machine and its load average: timings on a shared
machine scatter.  Part 2 runs the standard biofilm (preset ``paper``, l0 = 1 µm, 6 h, one
founder) and reports wall time, accepted and rejected steps, force evaluations, the final
cell count, the first time a cell is vertical and the core vertical fraction at 4, 5 and
6 h.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

from verticalization import preset
import numba

from verticalization.abm import layout as lay
from verticalization.abm.forces import assemble, pack_params, pair_index
from verticalization.abm.neighbours import build_pairs
from verticalization.abm.simulation import Simulation, set_threads
from verticalization.units import parse_duration


def dense_monolayer(n: int, params, seed: int = 0):
    """N horizontal cells on a slightly compressed brick lattice, random small tilts."""
    rng = np.random.default_rng(seed)
    R = params.radius
    l = 1.6
    nx = int(np.ceil(np.sqrt(n * (2 * R) / (l + 2 * R))))
    ny = int(np.ceil(n / nx))
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    ix, iy = ix.ravel()[:n], iy.ravel()[:n]
    ax, ay = 0.97 * (l + 2 * R), 0.97 * 2 * R
    pos = np.column_stack([ix * ax + 0.5 * ax * (iy % 2), iy * ay,
                           np.full(n, R - params.delta0)])
    ang = rng.normal(0.0, 0.15, n)
    dirs = np.column_stack([np.cos(ang), np.sin(ang), rng.normal(0.0, 0.01, n)])
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    lengths = l + rng.uniform(-0.2, 0.2, n)
    return pos, dirs, lengths


_PATHS = {"default": None, "serial": 1e18, "parallel": 0.0}   # path -> parallel_min


def time_forces(n: int, law: str, threads: int, repeats: int | None = None,
                path: str = "default") -> dict:
    """One evaluation of all forces and velocities through the engine's own path (pair
    list and its per-cell index built once, as the step loop has them).  ``path``:
    ``default`` is the step loop's (prange loops from ``parallel_min`` cells, on any number
    of threads); ``serial`` and ``parallel`` force one of the two."""
    params = preset("paper", contact_law=law)
    prm = pack_params(params)
    if _PATHS[path] is not None:
        prm[lay.P_PARMIN] = _PATHS[path]
    pos, dirs, lengths = dense_monolayer(n, params)
    pairs = np.zeros((8 * n, 2), dtype=np.int32)
    skin = prm[lay.P_SKIN]
    t0 = time.perf_counter()
    npairs = build_pairs(pos, dirs, lengths, n, params.radius, skin, pairs)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    npairs = build_pairs(pos, dirs, lengths, n, params.radius, skin, pairs)
    t_build = min(t_build, time.perf_counter() - t0)
    start = np.zeros(n + 1, dtype=np.int64)
    entry = np.zeros(2 * npairs, dtype=np.int64)
    pair_index(pairs, npairs, n, start, entry)
    pout = np.zeros((npairs, 5, 3))   # pair rows of the parallel path (PAIR_ROW doubles used)
    buf = np.zeros((n, 8))
    noise = np.zeros((n, 6))
    v = np.zeros((n, 6))
    diag = np.zeros((n, lay.N_DIAG))
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        args = (pos, dirs, lengths, n, pairs, npairs, start, entry, pout, prm, noise, v, diag,
                buf)
        assemble(*args)
        repeats = repeats or max(3, int(2e6 / n))
        best = np.inf
        best_cpu = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            c0 = time.process_time()
            for _ in range(repeats):
                assemble(*args)
            best = min(best, (time.perf_counter() - t0) / repeats)
            best_cpu = min(best_cpu, (time.process_time() - c0) / repeats)
    finally:
        numba.set_num_threads(previous)
    return {"N": n, "path": path, "threads": threads, "pairs": int(npairs),
            "contacts": int(diag[:n, lay.D_NCONTACT].sum() // 2),
            "eval_us_per_cell": best / n * 1e6, "cpu_us_per_cell": best_cpu / n * 1e6,
            "build_us_per_cell": t_build / n * 1e6}


def standard_run(law: str, t_end: float, seed: int, atol: float | None, threads: int = 1
                 ) -> dict:
    from verticalization.analysis.summary import run_summary
    from verticalization.io import Trajectory, TrajectoryWriter

    changes = {"contact_law": law}
    if atol is not None:
        changes["atol"] = atol
    params = preset("paper", l0=1.0, **changes)
    sim = Simulation(params, seed=seed)
    set_threads(threads)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "run.h5")
        with TrajectoryWriter(path, params, seed) as writer:
            sim.run(t_end, frame_interval=600.0, writer=writer, progress=False)
        with Trajectory(path) as traj:
            summary = run_summary(traj)
    frames = {round(f["time_min"]): f for f in summary["frames"]}
    out = {"law": law, "seed": seed, "threads": threads, "atol_um": params.atol, **sim.stats,
           "n_cells": sim.n_cells, "first_vertical_min": summary.get("first_vertical_time_min")}
    for hours in (4, 5, 6):
        f = frames.get(60 * hours)
        out[f"core_vertical_{hours}h"] = None if f is None else f["core_vertical_fraction"]
        out[f"cells_{hours}h"] = None if f is None else f["n_cells"]
    return out


def _table(rows: list[dict], columns: list[str]) -> str:
    def fmt(x):
        if x is None:
            return "-"
        if isinstance(x, float):
            return f"{x:.4g}"
        return str(x)

    head = "| " + " | ".join(columns) + " |"
    sep = "| " + " | ".join("---" for _ in columns) + " |"
    body = ["| " + " | ".join(fmt(r.get(c)) for c in columns) + " |" for r in rows]
    return "\n".join([head, sep, *body])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--forces-only", action="store_true")
    ap.add_argument("--run-only", action="store_true")
    ap.add_argument("--law", default="smooth", choices=["smooth", "exact"])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    ap.add_argument("--t-end", default="6h")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--atol", type=float, default=None, help="absolute tolerance [µm]")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2],
                    help="thread counts to compare (<= NUMBA_NUM_THREADS)")
    ap.add_argument("--paths", nargs="+", default=["default"], choices=sorted(_PATHS),
                    help="force-evaluation paths to time (default: the step loop's)")
    args = ap.parse_args(argv)
    print(f"machine: {os.cpu_count()} cores, NUMBA_NUM_THREADS={numba.config.NUMBA_NUM_THREADS}, "
          f"threading layer {numba.config.THREADING_LAYER}; load average at start "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if not args.run_only:
        rows = []
        for n in args.sizes:
            base = None
            for path in args.paths:
                for threads in args.threads:
                    row = time_forces(n, args.law, threads, path=path)
                    base = base or row["eval_us_per_cell"]
                    row["speedup"] = base / row["eval_us_per_cell"]
                    rows.append(row)
        print(f"\nForce evaluation, dense monolayer, contact law '{args.law}':\n")
        print(_table(rows, ["N", "path", "threads", "pairs", "contacts", "eval_us_per_cell",
                            "speedup", "cpu_us_per_cell", "build_us_per_cell"]))
        sys.stdout.flush()
    if not args.forces_only:
        t_end = parse_duration(args.t_end, "--t-end")
        rows = [standard_run(args.law, t_end, s, args.atol, threads) for threads in args.threads
                for s in args.seeds]
        print(f"\nStandard run: paper preset, l0 = 1 µm, {args.t_end}, contact law "
              f"'{args.law}':\n")
        print(_table(rows, ["seed", "threads", "atol_um", "wall_time", "steps", "rejected",
                            "force_evaluations", "n_cells", "first_vertical_min",
                            "core_vertical_4h", "core_vertical_5h", "core_vertical_6h"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
