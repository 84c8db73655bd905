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

Two more tables (RKC runs):

* where the evaluations go: those of the accepted trials' stages (s per step, s from the
  step and the spectral-radius estimate it used), of rejected trials and of the spectral-
  radius estimates (the rest).  Taking steps one at a time costs each step one first
  evaluation that a run reuses from the last end point; it is not counted;
* the bound on what local time stepping could buy: if every cell took the step its own
  error allows, ``h_i = h (e_max / e_i)^(1/3)`` (at most ``C h``, for the caps ``--caps``),
  the evaluations per simulated second of a cell would fall by ``h / h_i``; the table gives
  the single-rate cost over that cost, summed over cells, (a) with each cell on its own,
  (b) with each cell at least as fast as its fastest listed pair partner (a cell's
  substeps need its partners' states), each (1) at the stages the run used and (2) at the
  stages a cell's longer step would need under the same spectral radius (RKC's stages grow
  as the square root of the step, so (2) is the pessimistic end: it assumes the slow cells
  as stiff as the stiffest).  Interpolation and bookkeeping are not costed: an upper bound.
"""

from __future__ import annotations

import argparse

import numpy as np

from verticalization import preset
from verticalization.abm import layout as lay
from verticalization.abm.rkc import stage_count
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
    ist, rst = sim.ist, sim.rst
    for _ in range(steps):
        t0 = sim.time
        before = (int(ist[lay.S_EVALS]), int(ist[lay.S_REJECTED]), sim.n_cells,
                  int(ist[lay.S_REBUILDS]))
        sim.advance_steps(1)
        n = sim.n_cells
        h = sim.time - t0
        rkc = sim.params.integrator == "rkc"
        stages = stage_count(h, float(rst[lay.R_RHO])) if rkc else 6
        # the first evaluation a run would have reused (no division, removal or rebuild)
        spurious = int(rkc and n == before[2] and int(ist[lay.S_REBUILDS]) == before[3])
        err = sim.cell_buf[:n, 7].copy()   # the accepted trial's per-cell ratios
        # detached: no point of the cell within R of the surface (centre line above 2R)
        touching = on_surface({"position": sim.pos[:n], "length": sim.length[:n],
                               "director": sim.dirn[:n]}, R, tolerance=1.0)
        npairs = int(sim.ist[lay.S_NPAIRS])
        rows.append({"h": h, "err": err, "stages": stages, "rho": float(rst[lay.R_RHO]),
                     "evals": int(ist[lay.S_EVALS]) - before[0] - spurious,
                     "rejected": int(ist[lay.S_REJECTED]) - before[1],
                     "age": t0 - sim.cf[:n, lay.C_BIRTH],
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


def evaluation_budget(rows: list[dict]) -> list[str]:
    """Where the evaluations of the measured steps went (accepted stages, the rest)."""
    total = sum(r["evals"] for r in rows)
    stages = sum(r["stages"] for r in rows)
    rejected = [r for r in rows if r["rejected"] > 0]
    in_rejected = sum(r["evals"] - r["stages"] for r in rejected)
    return ["| evaluations per step | accepted trials' stages | steps with a rejection | "
            "rejections per step | evaluations beyond the accepted stages, in steps with a "
            "rejection | in the others (spectral radius, lists) |",
            "| --- | --- | --- | --- | --- | --- |",
            f"| {total / len(rows):.2f} | {100 * stages / total:.1f} % | "
            f"{100 * len(rejected) / len(rows):.1f} % | "
            f"{sum(r['rejected'] for r in rows) / len(rows):.3f} | "
            f"{100 * in_rejected / total:.1f} % | "
            f"{100 * (total - stages - in_rejected) / total:.1f} % |"]


def lts_bound(rows: list[dict], caps: list[float], order: int) -> list[str]:
    """The cost of single-rate steps over that of ideal per-cell steps (upper bounds)."""
    table = ["| cap C | own step, same stages | own step, its stages | with partners, same "
             "stages | with partners, its stages |", "| --- | --- | --- | --- | --- |"]
    for cap in caps:
        sums = np.zeros(4)
        single = 0.0
        for r in rows:
            e = r["err"]
            emax = e.max()
            if not emax > 0:
                continue
            # relative rate h / h_i of each cell, at least 1 / C
            rate = np.maximum(e / emax, cap ** -(order + 1.0)) ** (1.0 / (order + 1.0))
            near = rate.copy()
            p = r["pairs"]
            np.maximum.at(near, p[:, 0], rate[p[:, 1]])
            np.maximum.at(near, p[:, 1], rate[p[:, 0]])
            s0 = r["stages"]
            single += s0 * e.size
            for k, q in enumerate((rate, near)):
                sums[2 * k] += s0 * q.sum()
                own = np.array([stage_count(r["h"] / x, r["rho"]) for x in np.unique(q)])
                lookup = dict(zip(np.unique(q), own))
                sums[2 * k + 1] += sum(lookup[x] * x for x in q)
        table.append(f"| {cap:g} | " + " | ".join(f"{single / x:.2f}" for x in sums) + " |")
    return table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper-3d")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--t", default="6h", help="grow to this time first (untimed)")
    ap.add_argument("--from", dest="source", default=None, metavar="FILE",
                    help="start from this trajectory's checkpoint instead")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--ages", type=float, nargs="+", default=[5.0, 10.0, 30.0, 60.0])
    ap.add_argument("--caps", type=float, nargs="+", default=[4.0, 16.0, 64.0],
                    help="largest ratio of a cell's own step to the common step")
    args = ap.parse_args(argv)
    sim, what = _state(args)
    n0 = sim.n_cells
    rows = measure(sim, args.steps)
    order = 2 if sim.params.integrator == "rkc" else 4   # the estimate's order (RKF45: 4)
    head, table = summarise(rows, args.ages, order)
    print(f"{what}: {n0} -> {sim.n_cells} cells, t = {sim.time / 3600:.3f} h\n")
    print("\n".join(head + table))
    if sim.params.integrator == "rkc":
        print("\nWhere the evaluations go:\n")
        print("\n".join(evaluation_budget(rows)))
        print("\nIdeal local time stepping: single-rate cost over per-cell cost (bounds):\n")
        print("\n".join(lts_bound(rows, args.caps, order)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
