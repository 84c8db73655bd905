"""One place that decides how kernels are compiled.

Every numba kernel in the package is decorated with :func:`kernel`, a serial
``numba.njit`` with ``cache=True`` and ``fastmath=False`` (float64 results must
be reproducible bit for bit across runs on one machine).  Set the environment
variable ``NUMBA_DISABLE_JIT=1`` to run the same code as plain Python.
"""

from __future__ import annotations

import numba

__all__ = ["kernel"]


def kernel(func=None, **options):
    """Decorate ``func`` as a cached, serial, non-fastmath numba kernel."""
    opts = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}
    opts.update(options)
    if func is None:
        return lambda f: numba.njit(**opts)(f)
    return numba.njit(**opts)(func)
