import os
import pathlib

# Compiled kernels are cached next to the sources; give numba a stable cache
# directory so that repeated test runs (and CI's xdist workers) reuse it.
os.environ.setdefault(
    "NUMBA_CACHE_DIR", str(pathlib.Path(__file__).resolve().parent.parent / ".numba_cache")
)

import pytest  # noqa: E402


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False,
                     help="run the long validations marked slow")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow"):
        return
    skip = pytest.mark.skip(reason="long validation: run with --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def reuse_pair():
    """``run(params, pos, dirs, lengths, seed, parallel_min, t_end) -> (a, b)``: the same
    cells grown to ``t_end`` with the end-point pair sums reused (slot ``reuse_end`` 1, a)
    and without (0, b); checks that every per-cell field is bit for bit the same."""
    import numpy as np

    from verticalization.abm import layout as lay
    from verticalization.abm.simulation import Simulation

    def run(params, pos, dirs, lengths, seed, parallel_min, t_end):
        runs = []
        for reuse in (1.0, 0.0):
            sim = Simulation.from_cells(params, pos, dirs, lengths, seed=seed)
            sim.prm[lay.P_REUSE] = reuse
            sim.prm[lay.P_PARMIN] = parallel_min
            sim.advance_to(t_end)
            runs.append(sim)
        a, b = runs
        ca, cb = a.cells(), b.cells()
        for key in ca:
            assert np.array_equal(ca[key], cb[key]), key
        return a, b

    return run
