"""The Runge-Kutta-Chebyshev stepper (``integrator = "rkc"``): its coefficients (consistency,
second order, the stability interval its stage count assumes), its convergence order in the
engine, a stiff single cell, agreement with SciPy's Radau on small colonies (quasi-3D and
3D), the spectral-radius estimate against the Jacobian, the reuse of the end point, and
bit-identical resume."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from verticalization import preset
from verticalization.abm import layout as lay
from verticalization.abm.forces import velocities
from verticalization.abm.rkc import rkc_coefficients, stage_count
from verticalization.abm.simulation import Simulation


def _stability_polynomial(s, z):
    """P_s(z): the RKC recurrence applied to y' = lambda y, y0 = 1, z = h lambda."""
    coef = np.empty((s + 1, 5))
    rkc_coefficients(s, coef)
    y0 = np.ones_like(z)
    ym2, ym1 = y0, y0 + coef[1, 2] * z
    for j in range(2, s + 1):
        mu, nu, mut, gam = coef[j, :4]
        ym2, ym1 = ym1, (1 - mu - nu) * y0 + mu * ym1 + nu * ym2 + mut * z * ym1 + gam * z * y0
    return ym1, coef[:, 4]


@pytest.mark.parametrize("s", [2, 3, 5, 10, 40, 250])
def test_coefficients_are_second_order_and_stable_where_the_stage_count_assumes(s):
    z = np.array([1e-2, 2e-2, 4e-2]) * -1.0
    p, c = _stability_polynomial(s, z)
    assert c[0] == 0.0 and c[s] == pytest.approx(1.0, abs=1e-12)   # consistent: c_s = 1
    assert np.all(np.diff(c[1:]) > 0)                                # stage times increase
    err = np.abs(p - np.exp(z))
    order = np.log2(err[1:] / err[:-1])                              # local error ~ z^3
    assert np.all((order > 2.8) & (order < 3.2)), (err, order)
    # stability on the whole interval that the stage count formula maps to s
    zmax = (s * s - 1) / 1.54
    zz = -np.linspace(0.0, zmax, 20001)
    pz, _ = _stability_polynomial(s, zz)
    assert np.max(np.abs(pz)) <= 1.0 + 1e-9
    assert stage_count(0.999 * zmax, 1.0) == s
    # and it is not stable far beyond it (the count is not wastefully large)
    assert np.abs(_stability_polynomial(s, np.array([-1.2 * 0.66 * s * s]))[0][0]) > 1.0


def _relax(dt, integrator):
    p = preset("paper", noise=0.0, dt_max=dt, dt_initial=dt, atol=0.08, dt_min=1e-12,
               integrator=integrator)
    z = p.radius - p.delta0 - 0.02
    sim = Simulation.from_cells(p, [[0, 0, z]], [[1, 0, 0.03]], [1.5], growth_rate=[1e-4])
    sim.advance_to(20.0)
    return np.concatenate([sim.pos[0], sim.dirn[0]])


def test_rkc_converges_at_second_order_in_the_engine():
    ref = _relax(0.02, "rkf45")
    errs = [np.abs(_relax(dt, "rkc") - ref).max() for dt in (1.0, 0.5, 0.25)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 1.7) & (orders < 2.4)), (errs, orders)


def test_stiff_cell_released_from_deep_in_the_surface():
    """A full-3D cell pushed 0.3 R into the surface springs back against the ambient drag
    alone: RKF45 is held to its stability limit for the whole relaxation, RKC is not."""
    out = {}
    for integ in ("rkf45", "rkc"):
        p = preset("paper-3d", noise=0.0, integrator=integ)
        z = p.radius - 0.3 * p.radius
        sim = Simulation.from_cells(p, [[0, 0, z]], [[1, 0, 0.0]], [1.5], growth_rate=[1e-5])
        sim.advance_to(600.0)
        out[integ] = (sim.stats["steps"], sim.stats["force_evaluations"],
                      np.concatenate([sim.pos[0], sim.dirn[0]]))
    (s45, e45, y45), (sc, ec, yc) = out["rkf45"], out["rkc"]
    # measured: RKF45 7261 steps, 43591 evaluations; RKC 158 and 1358
    assert s45 > 5000 and sc < s45 / 20 and ec < e45 / 10, (s45, e45, sc, ec)
    assert np.abs(y45 - yc).max() < 1e-4


def _velocities_of(prm, pairs, npairs, n):
    """``v(pos, dirs, lengths)``: the compiled velocities of n cells without noise, the
    directors normalised as at every stage (the right-hand side of the reference checks)."""
    noise = np.zeros((n, 6))
    diag = np.empty((n, lay.N_DIAG))

    def v(pos, dirs, lengths):
        out = np.empty((n, 6))
        d = dirs / np.linalg.norm(dirs, axis=1)[:, None]
        velocities(np.ascontiguousarray(pos), np.ascontiguousarray(d), lengths, n, pairs,
                   npairs, prm, noise, out, diag, noise)
        return out

    return v


def _colony(three_d: bool, n: int = 10, seed: int = 3):
    rng = np.random.default_rng(seed)
    p = preset("paper-3d" if three_d else "paper", noise=0.0, integrator="rkc", atol=1e-6)
    side = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    pos = np.column_stack([(k % side) * 2.3 + rng.uniform(-0.2, 0.2, n),
                           (k // side) * 1.5 + rng.uniform(-0.1, 0.1, n),
                           np.full(n, p.radius - p.delta0) + rng.uniform(-0.03, 0.03, n)])
    if three_d:
        pos[-1] = [pos[0, 0] + 0.6, pos[0, 1] + 0.4, pos[0, 2] + 1.5]   # one cell on top
    ang = rng.normal(0.0, 0.4, n)
    dirs = np.column_stack([np.cos(ang), np.sin(ang), rng.normal(0.0, 0.05, n)])
    lengths = rng.uniform(2.0, 2.6, n)
    return p, pos, dirs, lengths


@pytest.mark.parametrize("three_d", [False, True], ids=["quasi3d", "3d"])
def test_rkc_converges_to_scipy_radau(three_d):
    """30 s of a compressed 10-cell colony (quasi-3D, and 3D with one cell on top), no noise,
    growing: the end points of RKC's trajectory approach a Radau solution (rtol 1e-10) as
    the tolerance is tightened, and at the default tolerance lie as close to it as RKF45's.
    (The colony has unstable tilt modes, so a local error of atol grows to a few hundred
    atol over 30 s for either stepper: measured, quasi-3D, atol 1e-6: RKF45 1.1e-3 µm, RKC
    3.3e-4 µm; atol 1e-8: 6.5e-7 and 1.7e-5 µm.)"""
    import dataclasses

    from scipy.integrate import solve_ivp

    p, pos, dirs, lengths = _colony(three_d)
    n = len(lengths)
    rate = np.full(n, 2e-4)
    sim = Simulation.from_cells(p, pos, dirs, lengths, growth_rate=rate)
    prm = sim.prm.copy()
    alpha = sim.cf[:n, lay.C_ALPHA].copy()
    third = 4.0 * p.radius / 3.0
    l0 = sim.length[:n].copy()
    ii, jj = np.triu_indices(n, 1)
    pairs = np.ascontiguousarray(np.column_stack([ii, jj]).astype(np.int32))
    vel = _velocities_of(prm, pairs, len(pairs), n)

    def rhs(t, y):
        q = y.reshape(2, n, 3)
        v = vel(q[0], q[1], (l0 + third) * np.exp(alpha * t) - third)
        return np.concatenate([v[:, :3].ravel(), v[:, 3:].ravel()])

    y0 = np.concatenate([sim.pos[:n].ravel(), sim.dirn[:n].ravel()])
    t_end = 30.0
    ref = solve_ivp(rhs, (0.0, t_end), y0, method="Radau", rtol=1e-10, atol=1e-12)
    assert ref.success
    yr = ref.y[:, -1].reshape(2, n, 3)
    dr = yr[1] / np.linalg.norm(yr[1], axis=1)[:, None]
    ell = (l0 + third) * np.exp(alpha * t_end) - third
    assert np.abs(yr[0] - pos).max() > 0.5          # the colony moved: not a trivial test

    def deviation(integrator, atol):
        s = Simulation.from_cells(dataclasses.replace(p, integrator=integrator, atol=atol),
                                  pos, dirs, lengths, growth_rate=rate)
        s.advance_to(t_end)
        assert s.n_cells == n and s.event_table("divisions")["time"].size == 0
        # end-point deviation [µm], the tolerance's measure
        return max(np.abs(s.pos[:n] + sgn * 0.5 * ell[:, None] * s.dirn[:n]
                          - (yr[0] + sgn * 0.5 * ell[:, None] * dr)).max() for sgn in (-1, 1))

    coarse, fine = deviation("rkc", 1e-6), deviation("rkc", 1e-8)
    assert fine < coarse / 10 and fine < 5e-5, (coarse, fine)
    assert coarse < 10 * max(deviation("rkf45", 1e-6), 1e-5), coarse


def test_rkc_resume_is_bit_identical(tmp_path):
    p = preset("paper", integrator="rkc")
    a = Simulation(p, seed=7)
    a.advance_to(2.5 * 3600)
    arrays, meta = a.checkpoint()
    b = Simulation.from_checkpoint(p, 7, arrays)
    assert b.rst[lay.R_RHO] == a.rst[lay.R_RHO] and b.ist[lay.S_RHO_AGE] == a.ist[lay.S_RHO_AGE]
    # the step controller's memory of the last accepted step travels too
    assert a.rst[lay.R_HACC] > 0.0 and a.rst[lay.R_EACC] > 0.0
    assert b.rst[lay.R_HACC] == a.rst[lay.R_HACC] and b.rst[lay.R_EACC] == a.rst[lay.R_EACC]
    a.advance_to(3.2 * 3600)
    b.advance_to(3.2 * 3600)
    ca, cb = a.cells(), b.cells()
    assert a.n_cells > 10
    for key in ca:
        assert np.array_equal(ca[key], cb[key]), key
    assert a.stats["steps"] == b.stats["steps"]


@pytest.mark.parametrize("parallel_min", [0, 10**9], ids=["prange", "serial"])
def test_reusing_the_end_point_pair_sums_changes_no_bit(parallel_min, reuse_pair):
    """k1 of the step after an accepted RKC step comes from the pair sums of that step's
    end-point evaluation (slot reuse_end): with noise, growth and divisions, the trajectory
    is bit for bit the one of full evaluations, with about one evaluation fewer per step."""
    _, pos, dirs, lengths = _colony(True, n=12, seed=5)
    p = preset("paper-3d", integrator="rkc")   # with the paper's noise
    a, b = reuse_pair(p, pos, dirs, lengths, 9, parallel_min, 900.0)
    assert a.event_table("divisions")["time"].size >= 3
    assert a.stats["steps"] == b.stats["steps"] and a.stats["rejected"] == b.stats["rejected"]
    saved = b.stats["force_evaluations"] - a.stats["force_evaluations"]
    # one per accepted step, less those after a division or a list rebuild
    assert 0.5 * a.stats["steps"] < saved <= a.stats["steps"], (saved, a.stats)


def _dense_jacobian(sim, eps=1e-7):
    """The forward-difference Jacobian (6n x 6n) of the compiled velocities at the state of
    ``sim`` with its current pair list and lengths (no noise)."""
    n = sim.n_cells
    vel = _velocities_of(sim.prm, sim.pairs, int(sim.ist[lay.S_NPAIRS]), n)

    def f(y):
        y = y.reshape(n, 6)
        return vel(y[:, :3], y[:, 3:], sim.length[:n]).ravel()

    y0 = np.hstack([sim.pos[:n], sim.dirn[:n]]).ravel()
    f0 = f(y0)
    jac = np.empty((6 * n, 6 * n))
    for j in range(6 * n):
        y = y0.copy()
        y[j] += eps
        jac[:, j] = (f(y) - f0) / eps
    return jac


@pytest.mark.parametrize("three_d", [False, True], ids=["quasi3d", "3d"])
def test_spectral_radius_estimate_matches_the_jacobian(three_d):
    """The power-iteration rho that sets RKC's stage count is the spectral radius of the
    velocities' Jacobian (forward differences, directors normalised as at every stage)."""
    from verticalization.abm.evaluation import evaluate
    from verticalization.abm.integrator import rebuild
    from verticalization.abm.rkc import RHO_SAFETY, spectral_radius

    p, pos, dirs, lengths = _colony(three_d, n=12, seed=4)
    sim = Simulation.from_cells(p, pos, dirs, lengths, seed=2)
    sim.advance_to(5.0)
    st = sim.state()
    rebuild(st)
    n = sim.n_cells
    assert evaluate(st, st.pos, st.dirn, st.length, st.work[0], st.diag)
    rho = spectral_radius(st) / RHO_SAFETY
    jac = _dense_jacobian(sim)
    exact = np.abs(np.linalg.eigvals(jac)).max()
    # here 0.659 against 0.689 /s (quasi-3D) and 190.8 against 190.9 /s (3D); on grown
    # paper-3d colonies 387.5 against 397.6 /s (5 h, 203 cells), 1153.1 against 1153.7 /s
    # (5.5 h, 374 cells).  The held value (x RHO_SAFETY) covers the spectrum, with little
    # to spare: stable, and no stages wasted.
    assert exact <= RHO_SAFETY * rho <= 1.3 * exact, (rho, exact)


def test_masked_spectral_radius_is_that_of_the_principal_block():
    """rkc-ms: the masked power iteration estimates the spectral radius of the Jacobian's
    principal block over the cells outside the stiff set (forward differences, the stiff
    cells held at their state), and choose_stiff picks a set that lowers it at least
    1.5-fold and returns that block's radius (a 64-cell layer, two cells pressed 0.1 µm
    deeper into the surface, 0.05 s after the start)."""
    from verticalization.abm.evaluation import evaluate
    from verticalization.abm.integrator import rebuild
    from verticalization.abm.rkc import STIFF_GAIN, _power_iteration, choose_stiff

    p, pos, dirs, lengths = _colony(True, n=64, seed=4)
    pos[[10, 30], 2] -= 0.1
    sim = Simulation.from_cells(dataclasses.replace(p, integrator="rkc-ms"), pos, dirs,
                                lengths, seed=2)
    sim.advance_to(0.05)
    st = sim.state()
    rebuild(st)
    n = sim.n_cells
    assert evaluate(st, st.pos, st.dirn, st.length, st.work[0], st.diag)
    jac = _dense_jacobian(sim)

    def block_radius(held):
        keep = np.setdiff1d(np.arange(n), held)
        rows = (6 * keep[:, None] + np.arange(6)).ravel()
        return np.abs(np.linalg.eigvals(jac[np.ix_(rows, rows)])).max()

    for held in ([0, 1, 2, 3, 4, 5], [13, 40]):     # any set held fixed
        sim.ci[:n, lay.I_STIFF] = 0
        sim.ci[held, lay.I_STIFF] = 1
        exact = block_radius(held)
        masked = _power_iteration(st, True, False)
        assert exact <= masked <= 1.3 * exact, (held, masked, exact)
    sim.ci[:n, lay.I_STIFF] = 0
    rho = _power_iteration(st, False, False)
    slow = choose_stiff(st, rho)
    chosen = np.flatnonzero(sim.ci[:n, lay.I_STIFF])
    assert 1 <= chosen.size <= max(1, n // 100), chosen
    exact = block_radius(chosen)
    assert exact <= slow <= 1.3 * exact and slow * STIFF_GAIN < rho, (slow, exact, rho)
    assert block_radius(chosen) * 1.2 < np.abs(np.linalg.eigvals(jac)).max()


def test_the_controller_remembers_the_last_accepted_step():
    """The predictive step control: its slots hold the size and error ratio of the last
    accepted step, and the next trial step is the smaller of the standard and Gustafsson's
    proposals (for steps that end at neither a division nor dt_max)."""
    sim = Simulation(preset("paper", integrator="rkc"), seed=4)
    sim.advance_to(3600.0)
    checked = 0
    for _ in range(40):
        t0, h_old, e_old = sim.time, sim.rst[lay.R_HACC], sim.rst[lay.R_EACC]
        sim.advance_steps(1)
        h, err = sim.time - t0, sim.rst[lay.R_ERR]
        assert sim.rst[lay.R_HACC] == pytest.approx(h, rel=1e-9, abs=1e-12)
        assert sim.rst[lay.R_EACC] == max(err, 1e-10)
        n = sim.n_cells
        if np.any(sim.cf[:n, lay.C_TDIV] == sim.time) or not 0.0 < err <= 1.0:
            continue   # clipped to a division: the loop keeps the longer of the two steps
        fac = min(0.8 * err ** (-1 / 3), 0.8 * (h / h_old) * e_old ** (1 / 3) / err ** (2 / 3))
        expect = h * min(10.0, max(0.1, fac))
        if expect < sim.prm[lay.P_DTMAX]:
            assert sim.rst[lay.R_DT] == pytest.approx(expect, rel=1e-12)
            checked += 1
    assert checked >= 20
