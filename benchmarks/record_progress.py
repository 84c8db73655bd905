"""Record the progress of a real run: wall time, cells and steps every simulated minute.

The ETA of ``verticalization run`` is tested against such a record
(``tests/data/progress_paper_10h.csv``): at any point of the run the estimator sees the
samples so far and predicts the wall time left, which the record then gives exactly.

    python benchmarks/record_progress.py --t-end 10h --out tests/data/progress_paper_10h.csv

Prints a short table (simulated time, cells, wall time) at every hour.  The wall times
depend on the machine and its load: note both next to the file.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

from verticalization import preset
from verticalization.abm.simulation import Simulation
from verticalization.units import parse_duration


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--l0", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--t-end", default="10h")
    ap.add_argument("--every", default="1min", help="simulated time between samples")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    t_end = parse_duration(args.t_end, "--t-end")
    every = parse_duration(args.every, "--every")
    sim = Simulation(preset(args.preset, l0=args.l0), seed=args.seed)
    sim.advance_to(1e-9)  # compile (or load) the kernels outside the record
    sim = Simulation(preset(args.preset, l0=args.l0), seed=args.seed)
    with open(args.out, "w") as fh:
        fh.write(f"# progress of: preset {args.preset}, l0 = {args.l0} um, seed {args.seed}, "
                 f"one sample every {every:g} s simulated\n")
        fh.write(f"# machine: {platform.machine()} {os.cpu_count()} cores, load at start "
                 f"{os.getloadavg()[0]:.2f} (shared machine); wall time excludes compilation\n")
        fh.write("time_s,wall_s,n_cells,steps\n0,0.0000,1,0\n")
        wall0 = time.perf_counter()
        k = 1
        while k * every <= t_end + 1e-9:
            sim.advance_to(k * every)
            wall = time.perf_counter() - wall0
            fh.write(f"{sim.time:.6g},{wall:.4f},{sim.n_cells},{sim.stats['steps']}\n")
            fh.flush()  # a partial record is usable
            if abs(sim.time % 3600.0) < 1e-6:
                print(f"t = {sim.time / 3600.0:4.1f} h  {sim.n_cells:5d} cells  "
                      f"wall {wall:7.1f} s  load {os.getloadavg()[0]:.2f}", flush=True)
            k += 1


if __name__ == "__main__":
    main()
