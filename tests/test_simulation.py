"""Behaviour of the engine: rest state, growth and division, removal,
reproducibility, checkpoints, invariances, the integrator's order."""

import math

import numpy as np
import pytest

from verticalization import ConfigError, preset
from verticalization.abm import integrator as ig
from verticalization.abm.neighbours import build_pairs
from verticalization.abm.simulation import Simulation
from verticalization.abm.geometry import segment_distance


def test_free_horizontal_cell_rests_at_delta0():
    p = preset("paper", noise=0.0)
    sim = Simulation(p, seed=3)
    sim.advance_to(20 * 60.0)  # before the first division
    assert sim.n_cells == 1
    z, nz = sim.pos[0, 2], sim.dirn[0, 2]
    assert z == pytest.approx(p.radius - p.delta0, abs=1e-6)
    assert abs(nz) < 1e-9


def test_founder_divides_on_time_into_paper_daughters():
    p = preset("paper", noise=0.0)
    sim = Simulation(p, seed=5)
    alpha = sim.cf[0, ig.C_ALPHA]
    r_before = None
    # t_double = (1/alpha) log((10R + 6 l0)/(4R + 3 l0)) for a founder of length l0.
    t_div = math.log((10 * p.radius + 6 * p.l0) / (4 * p.radius + 3 * p.l0)) / alpha
    sim.advance_to(0.999 * t_div)
    assert sim.n_cells == 1
    r_before, n_before = sim.pos[0].copy(), sim.dirn[0].copy()
    sim.advance_to(t_div * 1.0000001)
    div = sim.event_table("divisions")
    assert len(div["time"]) == 1
    assert div["time"][0] == pytest.approx(t_div, rel=1e-12)
    assert sim.n_cells == 2
    c = sim.cells()
    assert np.allclose(c["length"], p.l0, rtol=1e-6)
    shift = p.radius + p.l0 / 2
    mid = 0.5 * (c["position"][0] + c["position"][1])
    assert np.linalg.norm(c["position"][0] - c["position"][1]) == pytest.approx(2 * shift,
                                                                                rel=1e-5)
    assert np.allclose(mid, r_before, atol=1e-5)
    assert np.allclose(c["director"], n_before, atol=1e-6)
    assert set(c["id"]) == {1, 2} and set(c["parent"]) == {0}


def test_growth_is_exponential_in_volume():
    p = preset("paper", noise=0.0)
    sim = Simulation(p, seed=2)
    a = sim.cf[0, ig.C_ALPHA]
    sim.advance_to(600.0)
    R = p.radius
    expected = math.exp(a * 600.0) * (p.l0 + 4 * R / 3) - 4 * R / 3
    assert sim.length[0] == pytest.approx(expected, rel=1e-12)


def test_quasi3d_removes_detached_cells_and_3d_keeps_them():
    pos = [[0, 0, 0.8 - 0.032], [10, 0, 5.0]]
    dirs = [[1, 0, 0], [0, 1, 0]]
    sim = Simulation.from_cells(preset("paper"), pos, dirs, [1.0, 1.0], seed=1)
    sim.advance_to(1.0)
    assert sim.n_cells == 1
    rem = sim.event_table("removals")
    assert list(rem["id"]) == [1] and rem["time"][0] == 0.0
    sim3 = Simulation.from_cells(preset("paper-3d"), pos, dirs, [1.0, 1.0], seed=1)
    sim3.advance_to(1.0)
    assert sim3.n_cells == 2


def _cluster(seed, n=12, params=None):
    rng = np.random.default_rng(seed)
    p = params or preset("paper")
    pos = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n),
                           np.full(n, p.radius - p.delta0) + rng.uniform(-0.05, 0.05, n)])
    ang = rng.uniform(0, 2 * np.pi, n)
    dirs = np.column_stack([np.cos(ang), np.sin(ang), rng.uniform(-0.2, 0.2, n)])
    lengths = rng.uniform(0.8, 2.5, n)
    return p, pos, dirs, lengths


def test_seeded_run_is_reproducible_and_seeds_differ():
    def run(seed):
        sim = Simulation(preset("paper"), seed=seed)
        sim.advance_to(2.2 * 3600)
        return sim.cells()

    a, b, c = run(4), run(4), run(5)
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    assert len(a["id"]) != len(c["id"]) or not np.array_equal(a["position"], c["position"])


def test_checkpoint_resume_is_bit_identical():
    p = preset("paper")
    ref = Simulation(p, seed=9)
    ref.advance_to(1800.0)
    ref.advance_to(2.5 * 3600)
    half = Simulation(p, seed=9)
    half.advance_to(1800.0)
    arrays, _ = half.checkpoint()
    resumed = Simulation.from_checkpoint(p, 9, arrays)
    resumed.advance_to(2.5 * 3600)
    a, b = ref.cells(), resumed.cells()
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    assert ref.stats["steps"] == resumed.stats["steps"]


@pytest.mark.parametrize("integrator", ["rkf45", "rkc", "rkc-mr", "rkc-ms"])
def test_single_steps_change_no_bit(integrator):
    """advance_steps(k) stops after k accepted steps of the sizes the stepper chooses:
    taking them one call at a time, through divisions, gives the same trajectory as one
    call (each call restarts the loop: topology, list check, a full first evaluation)."""
    p = preset("paper-3d", integrator=integrator)
    one, single = Simulation(p, seed=3), Simulation(p, seed=3)
    one.advance_to(2350.0)      # the founder divides at 2357 s (seed 3)
    single.advance_to(2350.0)
    k = 300
    one.advance_steps(k)
    times = []
    for _ in range(k):
        single.advance_steps(1)
        times.append(single.time)
    assert single.stats["steps"] == one.stats["steps"] and single.time == one.time
    assert np.all(np.diff(times) > 0)
    assert np.any(one.event_table("divisions")["time"] > 2350.0)   # a division on the way
    a, b = one.cells(), single.cells()
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    assert one.stats["force_evaluations"] <= single.stats["force_evaluations"]
    with pytest.raises(ConfigError, match="steps=0"):
        single.advance_steps(0)


def test_pair_list_matches_brute_force():
    p, pos, dirs, lengths = _cluster(0, n=60)
    pos[:, :2] *= 2.0
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    R, skin = p.radius, 0.3 * p.radius
    pairs = np.zeros((2000, 2), dtype=np.int32)
    count = build_pairs(pos, dirs, lengths, len(pos), R, skin, pairs)
    got = {tuple(x) for x in pairs[:count]}
    want = set()
    for i in range(len(pos)):
        for j in range(i + 1, len(pos)):
            d = segment_distance(pos[i], dirs[i], lengths[i] / 2, pos[j], dirs[j], lengths[j] / 2)
            if d < 2 * R + skin:
                want.add((i, j))
    assert got == want and len(want) > 10
    small = np.zeros((3, 2), dtype=np.int32)
    assert build_pairs(pos, dirs, lengths, len(pos), R, skin, small) == -count


def _velocities(sim):
    n = sim.n_cells
    pairs, npairs = sim._current_pairs()
    v = np.zeros((n, 6))
    diag = np.zeros((n, 8))
    from verticalization.abm.forces import velocities
    velocities(sim.pos, sim.dirn, sim.length, n, pairs, npairs, sim.prm, np.zeros((n, 6)),
               v, diag, np.zeros((4, 3)))
    return v, diag


def test_velocities_are_invariant_under_inplane_rotation_and_translation():
    p, pos, dirs, lengths = _cluster(1)
    a = Simulation.from_cells(p, pos, dirs, lengths)
    th = 0.7
    Q = np.array([[math.cos(th), -math.sin(th), 0], [math.sin(th), math.cos(th), 0], [0, 0, 1]])
    shift = np.array([3.0, -7.0, 0.0])
    b = Simulation.from_cells(p, pos @ Q.T + shift, dirs @ Q.T, lengths)
    va, da = _velocities(a)
    vb, db = _velocities(b)
    assert np.abs(va).max() > 0
    assert np.allclose(vb[:, :3], va[:, :3] @ Q.T, rtol=1e-7, atol=1e-12)
    assert np.allclose(vb[:, 3:], va[:, 3:] @ Q.T, rtol=1e-7, atol=1e-12)
    assert np.allclose(db[:, 0], da[:, 0]) and np.array_equal(db[:, 7], da[:, 7])


def test_contact_forces_sum_to_zero():
    p, pos, dirs, lengths = _cluster(2)
    sim = Simulation.from_cells(p, pos, dirs, lengths)
    _, diag = _velocities(sim)
    assert diag[:, 7].sum() > 0
    assert np.allclose(diag[:, 1:4].sum(axis=0), 0.0, atol=1e-9 * np.abs(diag[:, 1:4]).max())


def _relax(dt):
    # A pressed, slightly tilted cell relaxing in full contact (no kink crossed):
    # smooth deterministic dynamics.
    p = preset("paper", noise=0.0, dt_max=dt, dt_initial=dt, atol=0.08, dt_min=1e-12,
               integrator="rkf45")
    z = p.radius - p.delta0 - 0.02
    sim = Simulation.from_cells(p, [[0, 0, z]], [[1, 0, 0.03]], [1.5], growth_rate=[1e-4])
    sim.advance_to(20.0)
    return np.concatenate([sim.pos[0], sim.dirn[0]])


def test_integrator_converges_at_fifth_order():
    # Fixed steps (the loose atol never rejects): global error ~ h^5 for the
    # 5th-order Fehlberg solution that is propagated.
    ref = _relax(0.02)
    errs = [np.abs(_relax(dt) - ref).max() for dt in (1.0, 0.5, 0.25)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 4.6) & (orders < 6.0)), (errs, orders)


def test_error_shrinks_with_tolerance():
    def run(atol):
        p = preset("paper", noise=0.0, atol=atol)
        sim = Simulation.from_cells(p, [[0, 0, 0.7]], [[1, 0, 0.3]], [1.5], growth_rate=[1e-4])
        sim.advance_to(200.0)
        return np.concatenate([sim.pos[0], sim.dirn[0]]), sim.stats["steps"]

    ref, _ = run(1e-11)
    prev = np.inf
    steps = []
    for atol in (1e-4, 1e-6, 1e-8):
        y, s = run(atol)
        err = np.abs(y - ref).max()
        assert err < prev and err < 50 * atol
        prev = err
        steps.append(s)
    assert steps[0] < steps[1] < steps[2]


def test_bad_inputs():
    with pytest.raises(ConfigError, match="seed"):
        Simulation(preset("paper"), seed=-1)
    with pytest.raises(ConfigError, match="length"):
        Simulation.from_cells(preset("paper"), [[0, 0, 1]], [[1, 0, 0]], [10.0])


def test_nan_state_raises_integration_error_naming_cell_and_quantity():
    from verticalization import IntegrationError

    sim = Simulation(preset("paper"), seed=1)
    sim.pos[0, 0] = np.nan
    with pytest.raises(IntegrationError, match=r"non-finite position of cell id 0 at t=0"):
        sim.advance_to(10.0)


def test_step_collapse_raises_integration_error():
    from verticalization import IntegrationError

    # Two deeply overlapping cells with a tolerance no step can meet above dt_min.
    p = preset("paper", atol=1e-12, dt_min=1e-3, dt_initial=1.0)
    sim = Simulation.from_cells(p, [[0, 0, 0.77], [0.5, 0.2, 0.77]], [[1, 0, 0], [0, 1, 0]],
                                [1.0, 1.0])
    with pytest.raises(IntegrationError, match="step size collapsed below dt_min=0.001 s"):
        sim.advance_to(100.0)


def test_daughters_of_a_vertical_mother_are_not_reorientation_events():
    p = preset("paper", noise=0.0)
    l = p.division_length - 0.01
    z = p.radius - p.delta0 + 0.5 * l  # standing on its lower cap
    sim = Simulation.from_cells(p, [[0, 0, z]], [[0, 0.05, 1]], [l], growth_rate=[4e-4])
    sim.advance_to(120.0)
    assert len(sim.event_table("divisions")["time"]) == 1
    assert sim.n_cells == 1 and len(sim.event_table("removals")["id"]) == 1
    assert abs(sim.dirn[0, 2]) > 0.9
    assert len(sim.event_table("reorientations")["id"]) == 0
