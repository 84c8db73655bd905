"""One place that decides how kernels are compiled.

Every numba kernel in the package is decorated with :func:`kernel`, a
``numba.njit`` with ``cache=True`` and ``fastmath=False`` (float64 results must
be reproducible bit for bit across runs on one machine); ``kernel(parallel=True)``
compiles a kernel with ``prange`` loops for numba's thread pool (thread count from
``NUMBA_NUM_THREADS``, or :func:`verticalization.abm.simulation.set_threads`).
Set the environment variable ``NUMBA_DISABLE_JIT=1`` to run the same code as plain
Python.

Cache invalidation.  numba keys a cached kernel by its own bytecode and source file
only: neither the constants it imports (the engine layout) nor the kernels it calls
(whose machine code is linked into the caller's cache entry) are part of the key, so
an edit of a callee or of :mod:`verticalization.abm.layout` would silently leave
callers running the old code.  :func:`kernel` therefore adds to the key a hash of
every module of the kernel's own sub-package (and of this file): any edit there
recompiles the sub-package's kernels once.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numba
from numba.core.caching import FunctionCache

__all__ = ["kernel"]

_HASHES: dict[Path, str] = {}


def _package_hash(source: str) -> str:
    folder = Path(source).resolve().parent
    if folder not in _HASHES:
        h = hashlib.sha256(Path(__file__).read_bytes())
        for path in sorted(folder.glob("*.py")):
            h.update(path.name.encode())
            h.update(path.read_bytes())
        _HASHES[folder] = h.hexdigest()
    return _HASHES[folder]


class _PackageCache(FunctionCache):
    """numba's function cache with the sub-package's source hash in the index key."""

    def _index_key(self, sig, codegen):
        return super()._index_key(sig, codegen) + (_package_hash(self._py_func.__code__
                                                                 .co_filename),)


def _compile(func, opts):
    # Hash now, at import, so that the key describes the sources this bytecode came from.
    _package_hash(func.__code__.co_filename)
    dispatcher = numba.njit(**opts)(func)
    if opts.get("cache") and hasattr(dispatcher, "_cache"):
        dispatcher._cache = _PackageCache(dispatcher.py_func)
    return dispatcher


def kernel(func=None, **options):
    """Decorate ``func`` as a cached, non-fastmath numba kernel (serial unless
    ``parallel=True``)."""
    opts = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}
    opts.update(options)
    if func is None:
        return lambda f: _compile(f, opts)
    return _compile(func, opts)
