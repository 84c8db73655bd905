"""The multirate refinement of RKC (``integrator = "rkc-mr"``, :mod:`.abm.multirate`):
its subset evaluation, its interpolant, its accuracy against a library stiff solver, and
the engine's guarantees (resume, threads, single steps) with refined steps in them."""

from __future__ import annotations

import dataclasses

import numba
import numpy as np
import pytest

from verticalization import preset
from verticalization.abm import layout as lay
from verticalization.abm.forces import (PAIR_ROW, assemble, assemble_subset, pair_index,
                                        subset_pairs)
from verticalization.abm.chebyshev import mismatch_ratio
from verticalization.abm.multirate import _components, fast_set, hermite
from verticalization.abm.simulation import Simulation, set_threads


def _colony(n: int, seed: int, on_top: int = 2):
    """A compressed founder layer of n cells, ``on_top`` of them lying on the others
    (detached: only the ambient drag resists them, so they hold the common step)."""
    rng = np.random.default_rng(seed)
    p = preset("paper-3d", noise=0.0, atol=1e-6, integrator="rkc-mr")
    side = int(np.ceil(np.sqrt(n - on_top)))
    k = np.arange(n)
    pos = np.column_stack([(k % side) * 2.3 + rng.uniform(-0.2, 0.2, n),
                           (k // side) * 1.5 + rng.uniform(-0.1, 0.1, n),
                           np.full(n, p.radius - p.delta0) + rng.uniform(-0.03, 0.03, n)])
    for m in range(on_top):
        base = pos[2 * m + 1]
        pos[n - 1 - m] = [base[0] + 0.6, base[1] + 0.4, base[2] + 1.5]
    ang = rng.normal(0.0, 0.4, n)
    dirs = np.column_stack([np.cos(ang), np.sin(ang), rng.normal(0.0, 0.05, n)])
    lengths = rng.uniform(2.0, 2.6, n)
    return p, pos, dirs, lengths


@pytest.mark.parametrize("parallel_min", [0, 10**9], ids=["prange", "serial"])
def test_subset_assembly_equals_the_full_assembly_bit_for_bit(parallel_min):
    p, pos, dirs, lengths = _colony(30, seed=2)
    sim = Simulation.from_cells(p, pos, dirs, lengths)
    n = sim.n_cells
    ii, jj = np.triu_indices(n, 1)
    pairs = np.ascontiguousarray(np.column_stack([ii, jj]).astype(np.int32))
    npairs = len(pairs)
    start = np.empty(n + 1, np.int64)
    entry = np.empty(2 * npairs, np.int64)
    pair_index(pairs, npairs, n, start, entry)
    prm = sim.prm.copy()
    prm[lay.P_PARMIN] = parallel_min
    noise = np.random.default_rng(4).normal(0.0, 1e-3, (n, 6))
    d = np.ascontiguousarray(sim.dirn[:n])
    x = np.ascontiguousarray(sim.pos[:n])
    ell = np.ascontiguousarray(sim.length[:n])
    v, diag, buf = np.empty((n, 6)), np.empty((n, lay.N_DIAG)), np.zeros((n, 8))
    assemble(x, d, ell, n, pairs, npairs, start, entry, np.zeros(PAIR_ROW * npairs), prm,
             noise, v, diag, buf)
    assert np.abs(v).max() > 0 and diag[:, lay.D_NCONTACT].sum() > 10
    idx = np.array([1, 4, 5, 17, n - 1], np.int64)
    vs = np.full((n, 6), np.nan)
    ds = np.full((n, lay.N_DIAG), np.nan)
    bs = np.full((n, 8), np.nan)
    plist = subset_pairs(idx, idx.size, start, entry)
    touching = np.isin(pairs[:, 0], idx) | np.isin(pairs[:, 1], idx)
    assert np.array_equal(plist, np.flatnonzero(touching))
    assemble_subset(x, d, ell, idx, idx.size, plist, pairs, start, entry,
                    np.zeros(PAIR_ROW * npairs), prm, noise, vs, ds, bs)
    assert np.array_equal(vs[idx], v[idx]) and np.array_equal(ds[idx], diag[idx])
    assert np.array_equal(bs[idx, :7], buf[idx, :7])
    others = np.setdiff1d(np.arange(n), idx)
    assert np.isnan(vs[others]).all()        # rows of the other cells are not touched


def test_hermite_interpolant_is_exact_for_cubics():
    c = np.array([0.3, -1.2, 0.7, 2.0])       # y(t) = c0 + c1 t + c2 t^2 + c3 t^3
    h = 0.37

    def y(t):
        return c[0] + c[1] * t + c[2] * t ** 2 + c[3] * t ** 3

    def dy(t):
        return c[1] + 2 * c[2] * t + 3 * c[3] * t ** 2

    for theta in np.linspace(0.0, 1.0, 7):
        got = hermite(y(0.0), dy(0.0), y(h), dy(h), h, theta)
        assert got == pytest.approx(y(theta * h), abs=1e-14)


def _listed(pairs, n):
    """A pair list of ``pairs`` over n cells and its per-cell index (start, entry)."""
    pairs = np.array(pairs, np.int32)
    start = np.empty(n + 1, np.int64)
    entry = np.empty(2 * len(pairs), np.int64)
    pair_index(pairs, len(pairs), n, start, entry)
    return pairs, start, entry


def test_fast_set_is_the_failing_cells_and_their_partners():
    # a chain 0-1-2-3-4-5 of listed pairs; cell 2 fails
    n = 6
    pairs, start, entry = _listed([[0, 1], [1, 2], [2, 3], [3, 4], [4, 5]], n)
    err = np.array([0.1, 0.5, 3.0, 0.2, 0.9, 0.0])
    mark, fast = fast_set(err, n, pairs, start, entry)
    assert list(fast) == [1, 2, 3]
    assert list(mark) == [3, 1, 2, 1, 3, 0]   # 0 and 4: the halo, interpolated


def test_components_of_the_fast_set_follow_the_listed_pairs():
    # chains 0-1-2 and 4-5, cell 7 alone (a listed pair 3-4 to a halo cell)
    n = 8
    pairs, start, entry = _listed([[0, 1], [1, 2], [3, 4], [4, 5], [2, 6]], n)
    fast = np.array([0, 1, 2, 4, 5, 7], np.int64)
    mark = np.array([2, 1, 1, 3, 2, 1, 3, 2], np.int64)
    order, bounds = _components(fast, mark, n, pairs, start, entry)
    groups = [list(order[bounds[c]:bounds[c + 1]]) for c in range(bounds.size - 1)]
    assert groups == [[0, 1, 2], [4, 5], [7]]


def _deviation_from_radau(p, pos, dirs, lengths, rate, t_end, configs):
    """{(stepper, atol): (end-point deviation from a Radau solution [µm], stats)}."""
    from scipy.integrate import solve_ivp
    from test_rkc import _velocities_of   # the compiled velocities, no noise

    sim = Simulation.from_cells(p, pos, dirs, lengths, growth_rate=rate)
    n = sim.n_cells
    alpha = sim.cf[:n, lay.C_ALPHA].copy()
    third = 4.0 * p.radius / 3.0
    l0 = sim.length[:n].copy()
    ii, jj = np.triu_indices(n, 1)
    pairs = np.ascontiguousarray(np.column_stack([ii, jj]).astype(np.int32))
    vel = _velocities_of(sim.prm.copy(), pairs, len(pairs), n)

    def rhs(t, y):
        q = y.reshape(2, n, 3)
        v = vel(q[0], q[1], (l0 + third) * np.exp(alpha * t) - third)
        return np.concatenate([v[:, :3].ravel(), v[:, 3:].ravel()])

    y0 = np.concatenate([sim.pos[:n].ravel(), sim.dirn[:n].ravel()])
    ref = solve_ivp(rhs, (0.0, t_end), y0, method="Radau", rtol=1e-10, atol=1e-12)
    assert ref.success
    yr = ref.y[:, -1].reshape(2, n, 3)
    dr = yr[1] / np.linalg.norm(yr[1], axis=1)[:, None]
    ell = (l0 + third) * np.exp(alpha * t_end) - third
    out = {}
    for integrator, atol in configs:
        s = Simulation.from_cells(dataclasses.replace(p, integrator=integrator, atol=atol),
                                  pos, dirs, lengths, growth_rate=rate)
        s.advance_to(t_end)
        assert s.n_cells == n
        out[integrator, atol] = (max(np.abs(s.pos[:n] + sgn * 0.5 * ell[:, None] * s.dirn[:n]
                                            - (yr[0] + sgn * 0.5 * ell[:, None] * dr)).max()
                                     for sgn in (-1, 1)), s.stats)
    return out


@pytest.mark.parametrize("integrator", ["rkc-mr", "rkc-ms"])
def test_multirate_converges_to_scipy_radau_with_refined_steps(integrator):
    """20 s of a compressed 16-cell (rkc-ms: 80) layer with two cells lying on it (full 3D, no noise,
    growing): the refined steps' end points approach a Radau solution (rtol 1e-10) as the
    tolerance is tightened and lie as close to it as plain RKC's (rkc-ms: with a stiff
    cell held on its Euler path in a third of the common steps)."""
    n = 16 if integrator == "rkc-mr" else 80   # rkc-ms: a stiff cell with its partners
    p, pos, dirs, lengths = _colony(n, seed=3)   # within an eighth of the colony
    rate = np.full(n, 2e-4)
    res = _deviation_from_radau(p, pos, dirs, lengths, rate, 20.0,
                                [(integrator, 1e-5), (integrator, 1e-7), ("rkc", 1e-5)])
    (coarse, st), (fine, st_fine), (plain, _) = (res[integrator, 1e-5], res[integrator, 1e-7],
                                                   res["rkc", 1e-5])
    assert st["refined_steps"] > 10 and st_fine["refined_steps"] > 10, (st, st_fine)
    if integrator == "rkc-ms":   # here 321 of 832 steps at 1e-5
        assert st["split_steps"] > st["steps"] / 4, st
        assert st_fine["split_steps"] > st_fine["steps"] / 4, st_fine
    assert fine < coarse / 10, (coarse, fine)
    assert coarse < 10 * max(plain, 1e-5), (coarse, plain)


@pytest.mark.parametrize("integrator", ["rkc-mr", "rkc-ms"])
def test_multirate_resume_is_bit_identical(integrator):
    p = preset("paper-3d", integrator=integrator)
    a = Simulation(p, seed=7)
    a.advance_to(3.5 * 3600)
    arrays, _ = a.checkpoint()
    b = Simulation.from_checkpoint(p, 7, arrays)
    refined, widened = a.stats["refined_steps"], a.stats["widened"]
    a.advance_to(3.9 * 3600)
    b.advance_to(3.9 * 3600)
    assert a.stats["refined_steps"] > refined + 20 and a.n_cells > 20
    assert a.stats["widened"] > widened, a.stats   # the halo check widened fast sets
    if integrator == "rkc-ms":
        assert a.stats["split_steps"] > 20, a.stats
    ca, cb = a.cells(), b.cells()
    for key in ca:
        assert np.array_equal(ca[key], cb[key]), key
    for key in ("steps", "rejected", "refined_steps", "subset_evaluations", "subset_cells",
                "widened", "stiff_estimates", "split_steps", "stiff_cells"):
        assert a.stats[key] == b.stats[key], key


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs NUMBA_NUM_THREADS >= 2")
@pytest.mark.parametrize("integrator", ["rkc-mr", "rkc-ms"])
def test_multirate_does_not_depend_on_the_thread_count(integrator):
    _, pos, dirs, lengths = _colony(150, seed=6, on_top=6)
    p = preset("paper-3d", integrator=integrator)   # with the paper's noise
    runs = []
    previous = numba.get_num_threads()
    try:
        for threads, parallel_min in ((1, 0), (2, 0), (2, 10**9)):
            sim = Simulation.from_cells(p, pos, dirs, lengths, seed=4)
            sim.prm[lay.P_PARMIN] = parallel_min
            set_threads(threads)
            sim.advance_to(120.0)
            runs.append(sim)
    finally:
        numba.set_num_threads(previous)
    assert runs[0].stats["refined_steps"] > 5, runs[0].stats
    ref = runs[0].cells()
    for other in runs[1:]:
        c = other.cells()
        for key in ref:
            assert np.array_equal(ref[key], c[key]), key
        assert other.stats["steps"] == runs[0].stats["steps"]



@pytest.mark.parametrize("parallel_min", [0, 10**9], ids=["prange", "serial"])
def test_refined_steps_hand_their_end_pair_sums_to_the_next_step(parallel_min, reuse_pair):
    """After a refined step the pair sums of the refined cells and of their partners are
    assembled again at the end state (the halo check of multirate.refine), so that the next
    k1 reuses the end evaluation as after a plain RKC step: the trajectory is bit for bit
    the one of full k1 evaluations, with fewer full evaluations."""
    _, pos, dirs, lengths = _colony(60, seed=8, on_top=4)
    p = preset("paper-3d", integrator="rkc-mr")   # with the paper's noise
    a, b = reuse_pair(p, pos, dirs, lengths, 3, parallel_min, 60.0)
    assert a.stats["refined_steps"] > 10, a.stats
    for key in ("steps", "rejected", "refined_steps", "widened"):
        assert a.stats[key] == b.stats[key], key
    saved = b.stats["force_evaluations"] - a.stats["force_evaluations"]
    # one per accepted step (refined or not), less those after a list rebuild or a
    # division: more than the plain steps alone could save
    plain = a.stats["steps"] - a.stats["refined_steps"]
    assert plain < saved <= a.stats["steps"], (saved, a.stats)


def test_mismatch_ratio_is_half_the_step_times_the_velocity_change_in_the_error_norm():
    rng = np.random.default_rng(12)
    h, half, atol, rtol = 0.3, 1.1, 1e-5, 1e-3
    for _ in range(20):
        v0, dv, y0, dy = (rng.normal(size=6) for _ in range(4))
        dv *= 10.0 ** rng.uniform(-6, -2)
        est = 0.5 * h * dv
        disp = np.sqrt(np.sum(dy[:3] ** 2) + np.sum((dy[3:] * half) ** 2))
        expect = (max(np.linalg.norm(est[:3]), np.linalg.norm(est[3:]) * half)
                  / (atol + rtol * disp))
        got = mismatch_ratio(v0 + dv, v0, y0 + dy, y0, h, half, atol, rtol)
        assert got == pytest.approx(expect, rel=1e-9)
