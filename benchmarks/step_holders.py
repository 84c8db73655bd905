"""Which cells hold the step of a run: the per-cell error of every accepted step.

    python benchmarks/step_holders.py                          # paper-3d, seed 1, at 6 h
    python benchmarks/step_holders.py --preset paper --t 6h --steps 2000
    python benchmarks/step_holders.py --from run.h5 --ages 5 10 30 60

Grows a colony (``--preset``, ``--seed``, to ``--t``; or the checkpoint of ``--from``),
then takes ``--steps`` accepted steps one at a time (``Simulation.advance_steps``, which
changes no bit of the trajectory) and reads after each the stepper's per-cell error
ratios of that step (the embedded estimate over the tolerance, whose largest value the
step controller keeps below 1).  It prints, for the cell with the largest ratio (the cell
that holds the step): how often it is newborn (younger than each of ``--ages`` seconds),
detached from the surface (lowest point more than R above it), the mean step when it is
newborn and when not, the number of distinct holders and the median ratio of the largest
to the second-largest error.  Then what a multirate scheme could buy: for each age A, the
step the controller would take if the newborn cells (and, second line, the newborns with
every cell listed as their pair partner) were integrated apart, from the largest ratio
among the other cells (the local error of these second-order and fifth-order steps scales
as h^(p+1), so the step scales as that ratio to the power -1/(p+1), at most 10x); the
"step gain" is the number of steps taken over the number that the longer steps would
need for the same simulated time.  Distributions, not single states: every number is over
all the steps taken.
"""

from __future__ import annotations

import argparse

import numpy as np

from verticalization import preset
from verticalization.abm import layout as lay
from verticalization.abm.simulation import Simulation
from verticalization.analysis.cells import on_surface
from verticalization.units import parse_duration


def _state(args):
    if args.source:
        from verticalization.runs import read_checkpoint

        ck = read_checkpoint(args.source)
        return ck.simulation(), f"checkpoint of {args.source}"
    sim = Simulation(preset(args.preset), seed=args.seed)
    sim.advance_to(parse_duration(args.t, "--t"))
    return sim, f"{args.preset} ({sim.params.integrator}), seed {args.seed}, grown to {args.t}"


def measure(sim: Simulation, steps: int) -> list[dict]:
    """One record per accepted step: its size and the per-cell error ratios."""
    rows = []
    R = sim.params.radius
    for _ in range(steps):
        t0 = sim.time
        sim.advance_steps(1)
        n = sim.n_cells
        err = sim.cell_buf[:n, 7].copy()   # the accepted trial's per-cell ratios
        # detached: no point of the cell within R of the surface (centre line above 2R)
        touching = on_surface({"position": sim.pos[:n], "length": sim.length[:n],
                               "director": sim.dirn[:n]}, R, tolerance=1.0)
        npairs = int(sim.ist[lay.S_NPAIRS])
        rows.append({"h": sim.time - t0, "err": err, "age": t0 - sim.cf[:n, lay.C_BIRTH],
                     "detached": ~touching, "pairs": sim.pairs[:npairs].copy(),
                     "id": sim.ci[:n, lay.I_ID].copy()})
    return rows


def summarise(rows: list[dict], ages: list[float], order: int) -> tuple[list[str], list[str]]:
    h = np.array([r["h"] for r in rows])
    worst = [int(np.argmax(r["err"])) for r in rows]
    top2 = [np.sort(r["err"])[-2:] for r in rows if r["err"].size >= 2]
    ratio = np.median([b / a for a, b in top2 if a > 0]) if top2 else np.nan
    detached = np.mean([r["detached"][w] for r, w in zip(rows, worst)])
    holders = len({int(r["id"][w]) for r, w in zip(rows, worst)})
    head = [f"{len(rows)} accepted steps over {h.sum():.1f} s (mean step {h.mean():.4g} s); "
            f"the holder is detached in {100 * detached:.0f} % of them; {holders} "
            f"distinct holders; median largest/second-largest ratio {ratio:.2f}", ""]
    table = ["| newborn: age < A [s] | steps held by a newborn | mean step then [s] | "
             "mean step otherwise [s] | cells set apart (mean) | step gain, newborns apart "
             "| cells set apart with partners (mean) | step gain, with partners |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for A in ages:
        held = np.array([r["age"][w] < A for r, w in zip(rows, worst)])
        gains, sizes = [], []
        for group in ("newborns", "partners"):
            need, count = 0.0, 0
            for r, hi in zip(rows, h):
                young = r["age"] < A
                if group == "partners" and young.any():
                    p = r["pairs"]
                    young = young.copy()
                    hit = young[p[:, 0]] | young[p[:, 1]]
                    young[p[hit, 0]] = True
                    young[p[hit, 1]] = True
                count += int(young.sum())
                rest = r["err"][~young]
                e_all = r["err"].max()
                e_rest = rest.max() if rest.size else 0.0
                factor = 10.0 if e_rest <= 0 else min(10.0, (e_all / e_rest) ** (1 / (order + 1)))
                need += 1.0 / max(factor, 1.0)
            gains.append(len(rows) / need)
            sizes.append(count / len(rows))
        table.append(f"| {A:g} | {100 * held.mean():.0f} % | "
                     f"{h[held].mean() if held.any() else float('nan'):.4g} | "
                     f"{h[~held].mean() if (~held).any() else float('nan'):.4g} | "
                     f"{sizes[0]:.1f} | {gains[0]:.2f} | {sizes[1]:.1f} | {gains[1]:.2f} |")
    return head, table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper-3d")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--t", default="6h", help="grow to this time first (untimed)")
    ap.add_argument("--from", dest="source", default=None, metavar="FILE",
                    help="start from this trajectory's checkpoint instead")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--ages", type=float, nargs="+", default=[5.0, 10.0, 30.0, 60.0])
    args = ap.parse_args(argv)
    sim, what = _state(args)
    n0 = sim.n_cells
    rows = measure(sim, args.steps)
    order = 2 if sim.params.integrator == "rkc" else 4   # the estimate's order (RKF45: 4)
    head, table = summarise(rows, args.ages, order)
    print(f"{what}: {n0} -> {sim.n_cells} cells, t = {sim.time / 3600:.3f} h\n")
    print("\n".join(head + table))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
