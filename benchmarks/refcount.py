"""What the reference counting of inlined helpers costs the serial subset assembly.

    python benchmarks/refcount.py --from run.h5 [--repeats 200]

numba increments and decrements (atomically) a reference count for every array alias it
creates; each ``inline="always"`` helper's array arguments become such aliases, in every
iteration of the loop that calls it.  The serial subset assembly
(:func:`verticalization.abm.forces.assemble_subset`, the multirate refinement's force
evaluation) is compiled ``kernel(lean=True)``: through numba's parallel pipeline, whose
copy propagation removes the aliases (it has no ``prange`` and runs serially).  This
script compiles the same source the plain way and times both on the cells of a
trajectory's checkpoint, for subsets of several sizes (every k-th cell, and the first
cells in memory), checks that both give the same bits, and prints the time per call and
per listed pair.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from verticalization.abm import forces
from verticalization.abm.simulation import Simulation, set_threads
from verticalization.runs import read_checkpoint

PLAIN = numba.njit(nogil=True, fastmath=False, error_model="numpy")(
    forces.assemble_subset.py_func)


def _time(fn, args, repeats):
    fn(*args)
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeats):
            fn(*args)
        best = min(best, (time.perf_counter() - t0) / repeats)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from", dest="source", required=True, metavar="FILE")
    ap.add_argument("--repeats", type=int, default=200)
    args = ap.parse_args(argv)
    set_threads(1)
    ck = read_checkpoint(args.source)
    src = ck.simulation()
    arrays, _ = src.checkpoint()
    sim = Simulation.from_checkpoint(ck.params, src.seed, arrays)
    sim.advance_steps(1)             # a pair list and noise for this state
    st = sim.state()
    n = sim.n_cells
    print(f"{n} cells from {args.source} (t = {sim.time / 3600:.2f} h), one thread; best "
          f"of 5 x {args.repeats} calls\n")
    print("| subset | cells | listed pairs | plain [ms] | lean [ms] | plain / lean | "
          "lean ns per pair | same bits |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    subsets = [(f"every {k}th", np.arange(0, n, k)) for k in (1000, 100, 20, 4)]
    subsets += [(f"first {m}", np.arange(min(m, n))) for m in (8, 64, 512)]
    for name, idx in subsets:
        idx = idx.astype(np.int64)
        plist = forces.subset_pairs(idx, idx.size, st.pair_start, st.pair_entry)
        out = []
        times = []
        for fn in (PLAIN, forces.assemble_subset):
            v = np.zeros_like(st.work[7])
            diag = np.zeros_like(st.work[9])
            buf = np.zeros_like(st.cell_buf)
            call = (st.pos, st.dirn, st.length, idx, idx.size, plist, st.pairs,
                    st.pair_start, st.pair_entry, st.pair_out, st.prm, st.noise, v, diag, buf)
            times.append(_time(fn, call, args.repeats))
            out.append(np.concatenate([v[idx, :6], diag[idx], buf[idx]], axis=1))
        same = np.array_equal(out[0], out[1])
        print(f"| {name} | {idx.size} | {plist.size} | {times[0] * 1e3:.4f} | "
              f"{times[1] * 1e3:.4f} | {times[0] / times[1]:.2f} | "
              f"{times[1] * 1e9 / max(plist.size, 1):.0f} | {same} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
