"""What carries the stiffest mode of a full-3D state, and what an implicit per-cell treatment
could take out of RKC's stage count.

    python benchmarks/stiff_modes.py RUN.h5 --frames 30 33 36 [--blocks 10]

For each frame of a full-3D trajectory (cells rebuilt with ``Simulation.from_cells`` under the file's
parameters, no noise, lengths frozen) it reports, from power iterations on the compiled velocities F(y):

* rho(F), the spectral radius that sets RKC's stages (s ~ sqrt(1.54 h rho));
* rho(F - F_surf), F_surf the per-cell surface part of the velocities (each cell's surface
  law through its mobility, no pair forces): what is left for the explicit part of an IMEX
  split with each cell's surface terms implicit;
* the top mode's largest one-cell share, that cell's rotation share, length and |n_z|;
* rho(F - J_S (y - y0)) with J_S the 6x6 diagonal Jacobian blocks (forward differences) of
  the cells the top mode lands on, taken out one at a time (greedy, ``--blocks`` at most):
  what is left for the explicit part when each stiff cell's own block (its surface terms and
  its own contact block) is implicit.  The loop stops early when the top mode comes back to a
  cell already taken out: then the rest is coupling between that cell and its partners.

The ratio of the square roots is the factor in stages an implicit part could buy at best.

With ``--exclude K`` it reports instead how the spectral radius falls when whole cells are
left out of the system: rho of the principal block of dF/dy over the cells not yet taken
out (the other cells held at their state), taking out up to K cells: greedily the cell
that carries the largest share of the current top mode (``--rank mode``), or in the order
of each cell's own stiffness, the spectral radius of its 6x6 diagonal block (``--rank
block``, which a stepper could compute as it goes: one evaluation per colour of the pair
graph and component).  This is the stage count a common step could use if those cells
were integrated separately; it reports after 1, 2, 4, ... cells, with how many cells they
and their listed partners are.
"""

from __future__ import annotations

import argparse
import sys

import numba
import numpy as np

import verticalization as vz
from verticalization.abm import integrator as ig
from verticalization.abm import layout as lay
from verticalization.abm.forces import cell_velocity, velocities
from verticalization.abm.simulation import Simulation


@numba.njit
def _surface_velocities(pos, dirs, length, n, prm, out):
    for i in range(n):
        nn = np.sqrt(dirs[i, 0] ** 2 + dirs[i, 1] ** 2 + dirs[i, 2] ** 2)
        _, a, b, c, d, e, f = cell_velocity(pos[i, 0], pos[i, 1], pos[i, 2], dirs[i, 0] / nn,
                                            dirs[i, 1] / nn, dirs[i, 2] / nn, length[i],
                                            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, prm)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4], out[i, 5] = a, b, c, d, e, f


class FrozenState:
    """The velocities of one frame's cells with a fixed pair list, lengths and no noise."""

    def __init__(self, frame: dict, params):
        sim = Simulation.from_cells(params, frame["position"], frame["director"],
                                    frame["length"], growth_rate=frame["growth_rate"])
        need = ig.rebuild(sim.state())
        if need > 0:
            sim._alloc_pairs(2 * need)
            if ig.rebuild(sim.state()) != 0:
                raise RuntimeError("pair list could not be built")
        self.n = sim.n_cells
        self.prm = sim.prm
        self.pairs = sim.pairs
        self.npairs = int(sim.ist[lay.S_NPAIRS])
        self.length = sim.length[:self.n].copy()
        self.y0 = np.concatenate([sim.pos[:self.n], sim.dirn[:self.n]], axis=1)
        self._zero = np.zeros((self.n, 6))
        self._diag = np.empty((self.n, lay.N_DIAG))

    def F(self, y: np.ndarray) -> np.ndarray:
        out = np.empty((self.n, 6))
        d = np.ascontiguousarray(y[:, 3:] / np.linalg.norm(y[:, 3:], axis=1)[:, None])
        velocities(np.ascontiguousarray(y[:, :3]), d, self.length, self.n, self.pairs,
                   self.npairs, self.prm, self._zero, out, self._diag, self._zero)
        return out

    def F_surface(self, y: np.ndarray) -> np.ndarray:
        out = np.empty((self.n, 6))
        _surface_velocities(np.ascontiguousarray(y[:, :3]), np.ascontiguousarray(y[:, 3:]),
                            self.length, self.n, self.prm, out)
        return out


def top_mode(fun, y0, v=None, iters=400, tol=1e-3):
    """Largest |eigenvalue| of dfun/dy at y0, its vector and whether two successive estimates
    agreed to ``tol``, by power iteration on forward differences (a perturbation of norm
    1e-7 |y0|)."""
    f0 = fun(y0)
    d = 1e-7 * np.linalg.norm(y0)
    if v is None:
        v = np.random.default_rng(0).normal(size=y0.shape)
    lam = 0.0
    for _ in range(iters):
        v = v / np.linalg.norm(v)
        w = (fun(y0 + d * v) - f0) / d
        new = float(np.linalg.norm(w))
        v = w
        if abs(new - lam) < tol * new:
            return new, v / np.linalg.norm(v), True
        lam = new
    return lam, v / np.linalg.norm(v), False


def analyse(state: FrozenState, max_blocks: int) -> dict:
    y0 = state.y0
    rho, v, ok = top_mode(state.F, y0)
    converged = [ok]
    share = np.sum(v ** 2, axis=1)
    i = int(np.argmax(share))
    rho_surf, _, ok = top_mode(lambda y: state.F(y) - state.F_surface(y), y0)
    converged.append(ok)
    out = {"cells": state.n, "rho": rho, "rho_no_surface": rho_surf, "top_share": share[i],
           "top_rotation": float(np.sum(v[i, 3:] ** 2) / share[i]),
           "top_length": float(state.length[i]), "top_nz": float(abs(y0[i, 5])), "blocks": []}
    f0 = state.F(y0)
    blocks: dict[int, np.ndarray] = {}

    def rest(y):
        r = state.F(y)
        for c, J in blocks.items():
            r[c] -= J @ (y[c] - y0[c])
        return r

    vv = v
    for _ in range(max_blocks):
        if i in blocks:
            break
        J = np.empty((6, 6))
        for k in range(6):
            y = y0.copy()
            d = 1.5e-8 * max(1.0, abs(y0[i, k]))   # sqrt(machine epsilon), per component
            y[i, k] += d
            J[:, k] = (state.F(y)[i] - f0[i]) / d
        blocks[i] = J
        r, vv, ok = top_mode(rest, y0, vv)
        converged.append(ok)
        share = np.sum(vv ** 2, axis=1)
        i = int(np.argmax(share))
        out["blocks"].append(r)
    out["converged"] = all(converged)
    return out


def block_radii(state: FrozenState) -> np.ndarray:
    """Each cell's own stiffness: the spectral radius of its 6x6 diagonal block of dF/dy
    (forward differences; the cells of one colour of a greedy colouring of the pair list
    share no pair, so one evaluation per colour and component gives every block)."""
    n, y0 = state.n, state.y0
    pairs = state.pairs[:state.npairs]
    nbr = [[] for _ in range(n)]
    for a, b in pairs:
        nbr[a].append(b)
        nbr[b].append(a)
    colour = np.full(n, -1)
    for i in range(n):
        used = {colour[j] for j in nbr[i]}
        c = 0
        while c in used:
            c += 1
        colour[i] = c
    f0 = state.F(y0)
    J = np.zeros((n, 6, 6))
    for c in range(colour.max() + 1):
        sel = colour == c
        for k in range(6):
            y = y0.copy()
            d = 1.5e-8 * np.maximum(1.0, np.abs(y0[sel, k]))
            y[sel, k] += d
            J[sel, :, k] = (state.F(y) - f0)[sel] / d[:, None]
    return np.abs(np.linalg.eigvals(J)).max(axis=1)


def excluded(state: FrozenState, most: int, rank: str = "mode") -> list[tuple[int, float, int]]:
    """``(k, rho, partners)``: the spectral radius of the principal block over the cells
    not in the first k taken out, and how many cells those k and their listed partners
    are, for k = 0, 1, 2, 4, ... <= most.  ``rank`` "mode": take out, one at a time, the
    cell with the largest share of the current top mode (greedy); "block": take out the
    cells in the order of their own stiffness (:func:`block_radii`), which a stepper could
    compute as it goes."""
    y0 = state.y0
    keep = np.ones(state.n, dtype=bool)
    f0 = state.F(y0)
    d = 1e-7 * np.linalg.norm(y0)
    v = np.random.default_rng(0).normal(size=y0.shape)
    pairs = state.pairs[:state.npairs]
    order = np.argsort(-block_radii(state)) if rank == "block" else None
    out = []
    k = 0
    report = 0
    while True:
        if k == report:
            lam, settled = 0.0, 0
            for _ in range(2000):
                v[~keep] = 0.0
                v /= np.linalg.norm(v)
                w = (state.F(y0 + d * v) - f0) / d
                w[~keep] = 0.0
                new = float(np.linalg.norm(w))
                v = w
                settled = settled + 1 if abs(new - lam) < 1e-4 * new else 0
                if settled >= 5:
                    break
                lam = new
            gone = ~keep
            touched = gone.copy()
            touched[pairs[:, 0][gone[pairs[:, 1]]]] = True
            touched[pairs[:, 1][gone[pairs[:, 0]]]] = True
            out.append((k, new, int(touched.sum())))
            report = 1 if report == 0 else 2 * report
        if k >= most:
            return out
        if order is not None:
            keep[order[k]] = False
        else:
            if k + 1 != report:  # the top mode of the current block, for the greedy choice
                for _ in range(300):
                    v[~keep] = 0.0
                    v /= np.linalg.norm(v)
                    w = (state.F(y0 + d * v) - f0) / d
                    w[~keep] = 0.0
                    v = w
            share = np.sum(v ** 2, axis=1)
            share[~keep] = -1.0
            keep[int(np.argmax(share))] = False
        k += 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("path", help="a full-3D trajectory file")
    ap.add_argument("--frames", type=int, nargs="+", default=[-1])
    ap.add_argument("--blocks", type=int, default=10, help="most diagonal blocks taken out")
    ap.add_argument("--exclude", type=int, default=0, metavar="K",
                    help="report rho with up to K whole cells left out instead")
    ap.add_argument("--rank", choices=["mode", "block"], default="mode",
                    help="with --exclude: which cells go first (top-mode share, greedy; or "
                    "their own block's spectral radius)")
    args = ap.parse_args(argv)
    traj = vz.open(args.path)
    params = traj.params.replace(noise=0.0)
    if params.quasi_3d:
        ap.error(f"{args.path} is a quasi-3D run: this benchmark is for full 3D")
    if args.exclude > 0:
        print(f"cells taken out by {args.rank} rank\n")
        print("| frame | t [min] | cells | cells left out | rho [1/s] | they and their partners |")
        print("| --- | --- | --- | --- | --- | --- |")
        for f in args.frames:
            state = FrozenState(traj[f], params)
            for k, rho, touched in excluded(state, args.exclude, args.rank):
                print(f"| {f} | {traj.time(f) / 60:.0f} | {state.n} | {k} | {rho:.1f} | "
                      f"{touched} |", flush=True)
        return 0
    print("| frame | t [min] | cells | rho(F) [1/s] | without surface part | top cell share | its rotation "
          "share | its length [µm] | its abs(n_z) | after taking out k diagonal blocks |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    unconverged = False
    for f in args.frames:
        r = analyse(FrozenState(traj[f], params), args.blocks)
        after = ", ".join(f"{x:.0f}" for x in r["blocks"])
        print(f"| {f} | {traj.time(f) / 60:.0f} | {r['cells']} | {r['rho']:.1f} | {r['rho_no_surface']:.1f} | "
              f"{r['top_share']:.2f} | {r['top_rotation']:.2f} | {r['top_length']:.2f} | "
              f"{r['top_nz']:.2f} | {after} |" + ("" if r["converged"] else " *"), flush=True)
        unconverged = unconverged or not r["converged"]
    if unconverged:
        print("\n* some power iteration of this row did not settle to 0.1 % in 400 iterations")
    return 0


if __name__ == "__main__":
    sys.exit(main())
