"""Does the order of the cells in memory matter?  The same colony in three orders.

    python benchmarks/cell_order.py --from run.h5 [--length 20s]

Takes the cells of a trajectory's checkpoint (centres, directors, lengths, growth rates)
and starts three simulations from them (``Simulation.from_cells``, one thread, recorder
off): in the stored order (birth order: daughters are appended), sorted along a Morton
curve of 1.6-µm boxes (neighbours close in memory), and randomly permuted.  Each runs
2 s to settle its list and spectral radius, then ``--length`` more; the table gives the
process CPU time per cell and force evaluation, and the listed and the interacting pairs
per cell.
If the order mattered (cache misses on the neighbours' rows), the Morton order would be the
cheapest and the random order the dearest.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from verticalization.abm import layout as lay
from verticalization.abm.simulation import Simulation, set_threads
from verticalization.runs import read_checkpoint
from verticalization.units import parse_duration


def morton_order(pos: np.ndarray, box: float = 1.6) -> np.ndarray:
    """Indices that sort the points along a 3D Morton (Z-order) curve of ``box`` cells."""
    q = np.floor((pos - pos.min(axis=0)) / box).astype(np.int64)
    key = np.zeros(len(pos), dtype=np.int64)
    for bit in range(20):
        for d in range(3):
            key |= ((q[:, d] >> bit) & 1) << (3 * bit + d)
    return np.argsort(key, kind="stable")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from", dest="source", required=True, metavar="FILE")
    ap.add_argument("--length", default="20s")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    length = parse_duration(args.length, "--length")
    set_threads(1)
    ck = read_checkpoint(args.source)
    src = ck.simulation()
    n = src.n_cells
    pos, dirn, L = src.pos[:n].copy(), src.dirn[:n].copy(), src.length[:n].copy()
    alpha = src.cf[:n, lay.C_ALPHA].copy()
    orders = {"stored (birth)": np.arange(n), "Morton": morton_order(pos),
              "random": np.random.default_rng(args.seed).permutation(n)}
    print(f"{n} cells from {args.source} (t = {src.time / 3600:.2f} h), {args.length} each\n")
    print("| order | evaluations | CPU [s] | CPU µs per cell and evaluation | listed pairs "
          "per cell | interacting pairs per cell |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, o in orders.items():
        sim = Simulation.from_cells(ck.params, pos[o], dirn[o], L[o], seed=args.seed,
                                    growth_rate=alpha[o], record=False)
        sim.advance_to(2.0)
        e0, c0 = sim.stats["force_evaluations"], time.process_time()
        sim.advance_to(sim.time + length)
        cpu = time.process_time() - c0
        evals = sim.stats["force_evaluations"] - e0
        m = sim.n_cells
        print(f"| {name} | {evals} | {cpu:.2f} | {cpu / evals / m * 1e6:.3f} | "
              f"{sim.ist[lay.S_NPAIRS] / m:.2f} | "
              f"{sim.diag[:m, lay.D_NCONTACT].sum() / 2 / m:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
