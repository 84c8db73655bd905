"""Cost per simulated hour against the cell count N, quasi-3D and full 3D.

    python benchmarks/scaling.py --grow paper:4.5h paper-3d:4h \\
        --from runs/l0=1_seed=1_t_end=8h/run.h5 s3d/l0=1_seed=1/run.h5 --length 2min
    python benchmarks/scaling.py --from s3d/l0=1_seed=1/run.h5 --cells 1000
    python benchmarks/scaling.py --grow paper:8h --steppers rkf45 rkc

Each case is a state of a growing colony: ``--grow PRESET:T`` grows one from a founder
to time T (seed ``--seed``, untimed), ``--from FILE`` takes the checkpoint of a
trajectory; ``--cells N`` then grows each state on (untimed, in 1-min stops) until it
has at least N cells.  From that state the run continues for ``--length`` of simulated time
(growth, divisions and noise as in any run), and the table gives N at the start and the
end, accepted and rejected steps, force evaluations, for ``rkc-mr`` the refined steps and
its evaluations of the fast cells alone (cells evaluated over the mean N: the equivalent
full evaluations, counted in the per-evaluation columns), the mean step, and the process CPU
time per simulated hour, per force evaluation and per cell and evaluation (one thread
unless ``--threads``; CPU time, which is less disturbed by other work on a shared machine
than wall time), and the wall time per simulated hour (the column to compare across
thread counts: the results are bit for bit the same).
The step and its stage count depend on the state, so the cost per simulated hour is a
property of the colony at that N, not a constant per cell.  ``--steppers rkf45 rkc`` times
the segment from each state once per stepper (copies through a checkpoint), so that the
steppers are compared on the very same colony.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

from verticalization import preset
from verticalization.abm.simulation import Simulation, set_threads
from verticalization.units import parse_duration


def _state(case: str, seed: int):
    if case.endswith(".h5"):
        from verticalization.runs import read_checkpoint

        ck = read_checkpoint(case)
        return ck.simulation(), f"{ck.params.quasi_3d and 'quasi-3D' or 'full 3D'}, " \
                                f"{ck.params.integrator}, checkpoint of {case}"
    name, _, t = case.partition(":")
    sim = Simulation(preset(name), seed=seed)
    sim.advance_to(parse_duration(t, "--grow"))
    return sim, f"{name} ({sim.params.integrator}) grown to {t}, seed {seed}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grow", nargs="*", default=[], metavar="PRESET:T")
    ap.add_argument("--from", dest="files", nargs="*", default=[], metavar="FILE")
    ap.add_argument("--length", default="2min")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--cells", type=int, default=0, metavar="N",
                    help="grow each state on until it has at least N cells, untimed")
    ap.add_argument("--threads", type=int, default=1,
                    help="engine threads for the timed segments (default 1: the table is "
                         "per core; compare the wall column for more)")
    ap.add_argument("--steppers", nargs="*", default=[], metavar="NAME",
                    help="time the segment from each state once per stepper (rkf45, rkc, rkc-mr; "
                         "default: the state's own)")
    args = ap.parse_args(argv)
    length = parse_duration(args.length, "--length")
    set_threads(1)   # growth untimed on one thread; the segments on --threads
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; segments of "
          f"{args.length}\n")
    cols = ["case", "N start", "N end", "steps", "rejected", "evaluations",
            "refined steps", "subset cells / N", "mean step [s]",
            "CPU s per simulated h", "wall s per simulated h", "CPU µs per evaluation",
            "CPU µs per cell-evaluation"]
    print("| " + " | ".join(cols) + " |")
    print("|" + " --- |" * len(cols))
    for case in list(args.grow) + list(args.files):
        sim, what = _state(case, args.seed)
        if args.cells and sim.n_cells < args.cells:
            while sim.n_cells < args.cells:
                sim.advance_to(sim.time + 60.0)
            what += f", grown on to {sim.time / 3600:.2f} h"
        if args.steppers:   # the same state, once per stepper (a copy through a checkpoint)
            arrays, _ = sim.checkpoint()
            runs = [(Simulation.from_checkpoint(dataclasses.replace(sim.params, integrator=name),
                                                sim.seed, arrays), f"{what}; timed with {name}")
                    for name in args.steppers]
        else:
            runs = [(sim, what)]
        for run, label in runs:
            set_threads(args.threads)
            _segment(run, label + (f"; {args.threads} threads" if args.threads > 1 else ""),
                     length)
            set_threads(1)
    return 0


def _segment(sim: Simulation, what: str, length: float) -> None:
    """Continue ``sim`` for ``length`` [s] and print its table row."""
    n0, s0 = sim.n_cells, dict(sim.stats)
    c0, w0 = time.process_time(), time.perf_counter()
    sim.advance_to(sim.time + length)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    s1 = sim.stats
    steps = s1["steps"] - s0["steps"]
    n_mean = 0.5 * (n0 + sim.n_cells)
    full = s1["force_evaluations"] - s0["force_evaluations"]
    # rkc-mr's evaluations of fast cells alone, as the equivalent full evaluations
    subset = (s1["subset_cells"] - s0["subset_cells"]) / n_mean
    evals = full + subset
    print(f"| {what} | {n0} | {sim.n_cells} | {steps} | {s1['rejected'] - s0['rejected']} "
          f"| {full} | {s1['refined_steps'] - s0['refined_steps']} | {subset:.0f} "
          f"| {length / max(steps, 1):.3g} | {cpu * 3600.0 / length:.4g} | "
          f"{wall * 3600.0 / length:.4g} | "
          f"{1e6 * cpu / max(evals, 1):.4g} | {1e6 * cpu / max(evals, 1) / n_mean:.3g} |",
          flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
