"""How far plain and multirate RKC trajectories end from a tight reference, on one state.

    python benchmarks/multirate_accuracy.py RUN.h5 --length 10s
    python benchmarks/multirate_accuracy.py RUN.h5 --configs rkc:1e-5 rkc-mr:1e-5 --reference 1e-9

From the checkpoint of RUN.h5, without noise (growth and divisions as in the run: the same
division times for every configuration), the colony is integrated for ``--length`` with
each ``STEPPER:ATOL`` of ``--configs`` and with plain RKC at ``--reference`` (the
reference).  For every cell it takes the end-point deviation from the reference
(``max(|Δr|, |Δ(l n / 2)|)`` at the end, the tolerance's measure, but accumulated over the
whole segment: a global error) and prints its largest value, its 99th percentile and its
median, with the accepted steps of each configuration.  The largest value is set by the
few cells nearest an instability (a tilt about to go), whose deviations grow whatever the
stepper; the median is the typical cell's.
"""

from __future__ import annotations

import argparse

import numpy as np

from verticalization.abm import layout as lay
from verticalization.runs import read_checkpoint
from verticalization.units import parse_duration


def end_state(source: str, integrator: str, atol: float, length: float):
    """The cells' centres and half-length directors, by id, after ``length`` [s]."""
    sim = read_checkpoint(source).simulation()
    sim.prm[lay.P_INTEGRATOR] = lay.INTEGRATOR_CODES[integrator]
    sim.prm[lay.P_ATOL] = atol
    sim.prm[lay.P_NOISE_F] = 0.0
    sim.prm[lay.P_NOISE_T] = 0.0
    steps = sim.stats["steps"]
    sim.advance_to(sim.time + length)
    n = sim.n_cells
    order = np.argsort(sim.ci[:n, lay.I_ID])
    half = 0.5 * sim.length[:n, None] * sim.dirn[:n]
    return np.concatenate([sim.pos[:n], half], axis=1)[order], sim.stats["steps"] - steps


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", metavar="RUN.h5")
    ap.add_argument("--length", default="10s")
    ap.add_argument("--configs", nargs="+",
                    default=["rkc:1e-5", "rkc-mr:1e-5", "rkc:1e-6", "rkc-mr:1e-6", "rkc:1e-7"])
    ap.add_argument("--reference", type=float, default=1e-9, help="atol of the reference")
    args = ap.parse_args(argv)
    length = parse_duration(args.length, "--length")
    ref, ref_steps = end_state(args.source, "rkc", args.reference, length)
    print(f"{args.source}: {ref.shape[0]} cells at the end, {args.length} without noise; "
          f"reference: rkc at atol {args.reference:g} ({ref_steps} steps)\n")
    print("| stepper | atol [µm] | steps | largest deviation [µm] | 99th percentile | median |")
    print("| --- | --- | --- | --- | --- | --- |")
    for config in args.configs:
        name, atol = config.split(":")
        y, steps = end_state(args.source, name, float(atol), length)
        if y.shape != ref.shape:
            print(f"| {name} | {atol} | {steps} | other cell count | | |")
            continue
        dev = np.maximum(np.linalg.norm(y[:, :3] - ref[:, :3], axis=1),
                         np.linalg.norm(y[:, 3:] - ref[:, 3:], axis=1))
        print(f"| {name} | {atol} | {steps} | {dev.max():.3g} | {np.quantile(dev, 0.99):.3g} "
              f"| {np.median(dev):.3g} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
