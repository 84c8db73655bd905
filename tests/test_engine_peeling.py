"""Dynamic check in the engine (issue 5): a single cell under a slowly growing
external torque about an in-plane axis peels off the surface near the largest
torque its own surface energy can hold (Supplementary "Instability of model
cell to peeling"; free centre, the engine's regularised adhesion)."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from verticalization import preset
from verticalization.abm.simulation import Simulation
from verticalization.theory.model_cell import ModelCell

L = 2.0  # µm


def _holding_torque_max(params):
    # tau(theta) = dE/dtheta at the height minimising E: the static branch of a
    # torque-loaded cell whose centre is free; its maximum is the peeling threshold.
    cell = ModelCell.from_params(params, l=L, eps=None)

    def tau(theta):
        lo = params.radius - 4 * cell.delta0 - 0.5 * L * math.sin(theta)
        hi = params.radius + 0.5 * L * math.sin(theta)
        z = minimize_scalar(lambda z: cell.energy(z, theta), bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-12}).x
        return cell.torque(z, theta)

    coarse = np.linspace(0.0, 0.3, 121)
    k = int(np.argmax([tau(t) for t in coarse]))
    fine = np.linspace(coarse[max(k - 1, 0)], coarse[k + 1], 81)
    return max(tau(t) for t in fine), cell.z0


def _engine_crossing(params, z0, rate, dt=2.0):
    sim = Simulation.from_cells(params, [[0.0, 0.0, z0]], [[1.0, 0.0, 0.0]], [L],
                                growth_rate=[1e-12], seed=1)
    t = 0.0
    while t < 1e5:
        n = sim.dirn[0]
        axis = np.cross([n[0], n[1], 0.0], [0.0, 0.0, 1.0])
        axis /= np.linalg.norm(axis)
        tau = rate * t
        sim.set_external_force(0, director_force=tau * np.cross(axis, n))
        t += dt
        sim.advance_to(t)
        if abs(sim.dirn[0, 2]) > 0.25:
            return tau
    raise AssertionError("the cell never peeled")


def test_engine_peels_at_the_holding_torque_maximum():
    params = preset("paper")
    tau_max, z0 = _holding_torque_max(params)
    fast = _engine_crossing(params, z0, 1.3 * tau_max / 2000.0)
    slow = _engine_crossing(params, z0, 1.3 * tau_max / 8000.0)
    # The ramp overshoots by the time the runaway takes; it shrinks as the ramp slows.
    assert 1.0 < slow / tau_max < fast / tau_max < 1.08
    assert slow / tau_max == pytest.approx(1.0, abs=0.04)
