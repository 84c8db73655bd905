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
