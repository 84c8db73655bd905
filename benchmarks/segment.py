"""Time one segment of the standard run (paper preset, l0 = 1 µm), per force evaluation.

    python benchmarks/segment.py --seed 3 --start 5h --length 30min [--repeat 2]

Advances to ``--start`` (untimed), then times ``advance_to(start + length)`` and prints
the wall time, the force evaluations, accepted / rejected / abandoned steps, list
rebuilds, the cell count and the process CPU time per evaluation and per cell-evaluation (CPU time: less
sensitive than wall time to other work on a shared machine; one thread).
``--repeat k`` restores the state at ``--start`` and times the segment k times (the
segment is deterministic), reporting each.  Works with any engine version that has
``Simulation.advance_to`` and ``Simulation.stats``.
"""

from __future__ import annotations

import argparse
import copy
import os
import time

from verticalization import preset
from verticalization.abm.simulation import Simulation
from verticalization.units import parse_duration


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--start", default="5h")
    ap.add_argument("--length", default="30min")
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)
    t0 = parse_duration(args.start, "--start")
    t1 = t0 + parse_duration(args.length, "--length")
    sim = Simulation(preset("paper", l0=1.0), seed=args.seed)
    sim.advance_to(t0)
    base = copy.deepcopy(sim)
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; seed {args.seed}, "
          f"{args.start} + {args.length}, {sim.n_cells} cells at the start")
    for _ in range(args.repeat):
        run = copy.deepcopy(base)
        before = run.stats
        w0 = time.perf_counter()
        c0 = time.process_time()
        run.advance_to(t1)
        wall = time.perf_counter() - w0
        cpu = time.process_time() - c0
        after = run.stats
        d = {k: after[k] - before[k] for k in after if k in ("steps", "rejected",
                                                             "force_evaluations", "rebuilds",
                                                             "list_stale")}
        ev = d["force_evaluations"]
        cells = 0.5 * (base.n_cells + run.n_cells)
        print(f"wall {wall:.3f} s, cpu {cpu:.3f} s, {d}, cells {run.n_cells}, "
              f"cpu {cpu / ev * 1e6:.1f} us/eval, {cpu / ev / cells * 1e6:.3f} us/cell/eval")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
