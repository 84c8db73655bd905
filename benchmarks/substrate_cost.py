"""Cost of a curved substrate: CPU time of one force evaluation of the same colony on the
plane (closed-form surface law) and on spheres (quadrature, drag matrix, 6x6 solve).

Grows the standard colony (preset ``paper``, l0 = 1 µm, seed 1) on the plane to ``--t-end``
and evaluates its velocities ``--repeat`` times with the plane's parameters and with those
of spheres (Rs = 1e4 µm: the same contacts as the plane; Rs = 50 µm), back to back in one
process, compiled first.  CPU time, not wall time: it does not depend on what else the
machine runs.

    python benchmarks/substrate_cost.py [--t-end 4h] [--repeat 200]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from verticalization import preset
from verticalization.abm.forces import velocities
from verticalization.abm.layout import N_DIAG, pack_params
from verticalization.abm.simulation import Simulation
from verticalization.units import parse_duration


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--t-end", default="4h")
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args()
    base = preset("paper", l0=1.0)
    sim = Simulation(base, seed=1)
    sim.advance_to(parse_duration(args.t_end))
    n = sim.n_cells
    pairs, npairs = sim._current_pairs()
    pos, dirn, length = sim.pos[:n].copy(), sim.dirn[:n].copy(), sim.length[:n].copy()
    noise = np.zeros((n, 6))
    v = np.zeros((n, 6))
    diag = np.zeros((n, N_DIAG))
    scratch = np.zeros(1)
    cases = [("plane (closed forms)", base)]
    cases += [(f"sphere outside, Rs = {r:g} µm (quadrature)",
               preset("paper", l0=1.0, substrate="sphere", substrate_radius=r))
              for r in (1e4, 50.0)]
    print(f"{n} cells, {npairs} pairs (the plane's colony at {args.t_end}, seed 1); "
          f"{args.repeat} evaluations each\n")
    print("| substrate | CPU per evaluation [ms] | per cell [µs] | relative to the plane |")
    print("|---|---|---|---|")
    ref = None
    for name, p in cases:
        prm = pack_params(p)
        velocities(pos, dirn, length, n, pairs, npairs, prm, noise, v, diag, scratch)  # compile
        cpu = time.process_time()
        for _ in range(args.repeat):
            velocities(pos, dirn, length, n, pairs, npairs, prm, noise, v, diag, scratch)
        per = (time.process_time() - cpu) / args.repeat
        ref = ref or per
        print(f"| {name} | {1e3 * per:.3f} | {1e6 * per / n:.2f} | {per / ref:.2f} |")


if __name__ == "__main__":
    main()
