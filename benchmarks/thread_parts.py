"""What two threads buy, piece by piece, on one state.

    NUMBA_NUM_THREADS=2 python benchmarks/thread_parts.py RUN.h5 [--threads 1 2] [--length 5s]
        [--integrator rkc-ms]

From the checkpoint of RUN.h5 (its pair list rebuilt at the checkpoint's state) it times,
for each thread count, the pieces of the step loop: one force evaluation (the pair pass,
the per-cell gather, surface term and mobility solve; best of ``--repeat`` rounds of 20),
one pair-list build (serial: a cell list over the colony), one spectral-radius estimate
(RKC's power iteration, up to 20 evaluations plus serial norms), and then the step loop
itself for ``--length`` of simulated time (a copy of the state per thread count, so that
every count runs the same segment: the results are bit for bit the same), with the run's
stepper or ``--integrator``.  Wall times are
what to compare: on a machine with other work running, a thread of a parallel region that
is not scheduled holds the others up, so the two-thread times are only meaningful on an
idle machine (the table prints the load average).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from verticalization.abm import integrator as ig
from verticalization.abm.evaluation import evaluate
from verticalization.abm.rkc import spectral_radius
from verticalization.abm.simulation import set_threads
from verticalization.runs import read_checkpoint
from verticalization.units import parse_duration


def _best(fn, reps: int, rounds: int) -> float:
    """Best over ``rounds`` of the mean wall time of ``reps`` calls [ms]."""
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        best = min(best, (time.perf_counter() - t0) / reps * 1e3)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", metavar="RUN.h5")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--length", default="5s", help="simulated time of the step-loop segment")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--integrator", default=None,
                    help="the step loop's stepper (default: the run's)")
    args = ap.parse_args(argv)
    length = parse_duration(args.length, "--length")
    ck = read_checkpoint(args.source)
    sim = ck.simulation()
    st = sim.state()
    need = ig.rebuild(st)
    if need > 0:
        sim._alloc_pairs(2 * need)
        st = sim.state()
        if ig.rebuild(st) != 0:
            raise SystemExit("the pair list could not be built")
    n = sim.n_cells
    pairs = int(sim.ist[ig.S_NPAIRS])
    print(f"{args.source}: {n} cells, {pairs} listed pairs ({pairs / n:.2f} per cell), "
          f"{ck.params.integrator}"
          + (f" (the step loop: {args.integrator})" if args.integrator else "")
          + f"; load average "
          f"{os.getloadavg()[0]:.2f}\n")
    print("| threads | evaluation [ms] | pair-list build [ms] | spectral radius [ms] | "
          f"step loop, {args.length} [s] | steps | evaluations |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    base = None
    for threads in args.threads:
        set_threads(threads)

        def one_evaluation():
            evaluate(st, st.pos, st.dirn, st.length, st.work[0], st.diag)

        one_evaluation()
        ev = _best(one_evaluation, 20, args.repeat)
        build = _best(lambda: ig.rebuild(st), 2, args.repeat)
        one_evaluation()
        rho = _best(lambda: spectral_radius(st), 1, args.repeat)
        seg = read_checkpoint(args.source).simulation(
            **({"integrator": args.integrator} if args.integrator else {}))
        seg.advance_to(seg.time + 0.2)   # compile, settle the list and the step
        steps, evals = seg.stats["steps"], seg.stats["force_evaluations"]
        t0 = time.perf_counter()
        seg.advance_to(seg.time + length)
        wall = time.perf_counter() - t0
        row = (ev, build, rho, wall)
        base = base or row
        ratio = "" if row is base else " (" + ", ".join(
            f"{b / r:.2f}x" for b, r in zip(base, row)) + " of the first row)"
        print(f"| {threads} | {ev:.2f} | {build:.2f} | {rho:.1f} | {wall:.2f} | "
              f"{seg.stats['steps'] - steps} | {seg.stats['force_evaluations'] - evals} |"
              + ratio, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
