"""The pair list cannot miss a pair: cells dragged fast across a packed colony, with the
list checked against brute force at every force evaluation (debug mode)."""

import numpy as np

from verticalization import preset
from verticalization.abm import layout as lay
from verticalization.abm.simulation import Simulation


def _dragged_through_packed_colony(guard: bool):
    p = preset("paper")
    R, l = p.radius, 1.6
    rng = np.random.default_rng(0)
    ix, iy = (a.ravel() for a in np.meshgrid(np.arange(6), np.arange(6)))
    ax, ay = 0.98 * (l + 2 * R), 0.98 * 2 * R    # slightly compressed brick lattice
    pos = np.column_stack([ix * ax + 0.5 * ax * (iy % 2), iy * ay,
                           np.full(ix.size, R - p.delta0)])
    ang = rng.normal(0.0, 0.1, ix.size)
    dirs = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(ix.size)])
    lengths = l + rng.uniform(-0.2, 0.2, ix.size)
    m = len(lengths)
    # three cells across the rows, left of the colony, pulled in along +x at ~8 µm/s
    ys = pos[:, 1].max() * np.array([0.2, 0.5, 0.8])
    pos = np.vstack([pos, np.column_stack([np.full(3, -5.0), ys, np.full(3, R - p.delta0)])])
    dirs = np.vstack([dirs, np.tile([0.0, 1.0, 0.0], (3, 1))])
    lengths = np.append(lengths, [1.5, 1.5, 1.5])
    sim = Simulation.from_cells(p, pos, dirs, lengths, seed=3)
    sim.check_pairs()
    sim.prm[lay.P_GUARD] = 1.0 if guard else 0.0
    for k in range(3):
        sim.set_external_force(m + k, force=(5e5, 0.0, 0.0))
    sim.advance_to(1.0)
    return sim


def test_every_evaluation_sees_every_pair_when_cells_are_dragged_fast():
    sim = _dragged_through_packed_colony(guard=True)
    s = sim.stats
    assert s["pair_checks"] == s["force_evaluations"] > 100   # every evaluation was checked
    assert s["missed_pairs"] == 0
    assert s["list_stale"] > 0      # the guard had to act: stages left the covered region


def test_without_the_guard_the_same_drag_misses_pairs():
    # What the guarantee prevents: the list rebuilt only between steps (the former
    # scheme) lets one large step carry the dragged cells into the colony unseen.
    sim = _dragged_through_packed_colony(guard=False)
    assert sim.stats["missed_pairs"] > 0
