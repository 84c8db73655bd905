"""Where a multirate run's time goes, chunk by chunk: full against subset evaluations.

    python benchmarks/refinement_trace.py --from run.h5 --start 508min --end 509.6min \
        --chunk 6s [--integrator rkc-ms]

Resumes the run's checkpoint (with the run's stepper, bit for bit the run's own
trajectory; with ``--integrator``, another trajectory from the same state), advances to
``--start`` untimed, then to ``--end`` in chunks of ``--chunk`` of simulated time, and
prints one row per chunk: the cells, the CPU time, accepted and rejected steps, the full
force evaluations and the cells they cover (evaluations x cells), the subset evaluations
of the refinement and the cells they cover, the mean subset size, the widenings of the
fast set by the halo check, the list rebuilds, the stiff cells and the last step.  When
the subset work (its cells) exceeds the full evaluations' cells, the refinement costs more
than the common step (and it runs serially).  One thread; CPU time, so that other work
on a shared machine matters less.
"""

from __future__ import annotations

import argparse
import time

from verticalization.abm.simulation import set_threads
from verticalization.runs import read_checkpoint
from verticalization.units import parse_duration

COLUMNS = ("t [min]", "cells", "CPU [s]", "steps", "rejected", "full evals", "full cells",
           "subset evals", "subset cells", "mean subset", "widened", "rebuilds", "stiff",
           "dt [s]")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from", dest="path", required=True, help="a run's trajectory file")
    ap.add_argument("--start", required=True, help="simulated time to begin the trace at")
    ap.add_argument("--end", required=True, help="simulated time to end it at")
    ap.add_argument("--chunk", default="6s", help="simulated time per row")
    ap.add_argument("--integrator", default=None, help="another stepper (default: the run's)")
    args = ap.parse_args(argv)
    t0 = parse_duration(args.start, "--start")
    t1 = parse_duration(args.end, "--end")
    chunk = parse_duration(args.chunk, "--chunk")
    set_threads(1)
    sim = read_checkpoint(args.path).simulation(
        **({"integrator": args.integrator} if args.integrator else {}))
    if not t0 >= sim.time:
        raise SystemExit(f"error: --start {args.start} is before the checkpoint "
                         f"({sim.time / 60:.1f} min)")
    if not t1 > t0:
        raise SystemExit(f"error: --end {args.end} must be after --start {args.start}")
    w0 = time.perf_counter()
    sim.advance_to(t0)
    print(f"{args.path}: {sim.params.integrator}, {sim.n_cells} cells at {t0 / 60:.2f} min "
          f"(reached in {time.perf_counter() - w0:.0f} s)")
    print("| " + " | ".join(COLUMNS) + " |")
    print("|" + " --- |" * len(COLUMNS))
    while sim.time < t1 - 1e-9 * t1:
        before, c0, n0 = sim.stats, time.process_time(), sim.n_cells
        sim.advance_to(min(sim.time + chunk, t1))
        cpu = time.process_time() - c0
        after = sim.stats
        d = {k: after[k] - before[k] for k in before if isinstance(before[k], int)}
        cells = 0.5 * (n0 + sim.n_cells)
        sub = d["subset_evaluations"]
        row = (f"{sim.time / 60:.3f}", sim.n_cells, f"{cpu:.1f}", d["steps"], d["rejected"],
               d["force_evaluations"], f"{round(d['force_evaluations'] * cells):,}", sub,
               f"{d['subset_cells']:,}",
               f"{d['subset_cells'] / sub:.0f}" if sub else "-", d["widened"], d["rebuilds"],
               after["stiff_cells"], f"{after['dt']:.3f}")
        print("| " + " | ".join(str(x) for x in row) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
