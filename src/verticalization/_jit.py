"""One place that decides how kernels are compiled, and where their machine code is cached.

Every numba kernel in the package is decorated with :func:`kernel`, a
``numba.njit`` with ``cache=True`` and ``fastmath=False`` (float64 results must
be reproducible bit for bit across runs on one machine); ``kernel(parallel=True)``
compiles a kernel with ``prange`` loops for numba's thread pool (thread count from
``NUMBA_NUM_THREADS``, or :func:`verticalization.abm.simulation.set_threads`).
``kernel(lean=True)`` compiles a serial kernel through the same parallel pipeline with
every conversion to parallel loops switched off (it runs serially, array expressions and
reductions included, with the serial bits): that pipeline's copy propagation removes the array
aliases that each ``inline="always"`` helper's arguments become, and with them the
atomic reference-count increments and decrements that numba otherwise executes for every
alias in every iteration of a loop that calls such a helper (measured: 58 % of the serial
subset assembly's time went to them; ``lean`` halves its time, with the same bits).
Set the environment variable ``NUMBA_DISABLE_JIT=1`` to run the same code as plain
Python.

Cache location and invalidation.  numba keys a cached kernel by its own source file
only: neither the constants it imports (the engine layout) nor the kernels it calls
(whose machine code is linked into the caller's cache entry, possibly from another
module such as :mod:`verticalization.shapes`) are part of its key, so an edit of a
callee would silently leave callers running old code; and numba's default location,
``__pycache__`` beside the sources, is shared by every process that imports them
(several Dask workers of different versions writing into one folder crashed).
:func:`kernel` therefore stores every kernel of the package in a folder keyed by
:data:`SOURCE_HASH`, a hash of *all* the package's ``.py`` files (names and bytes), the
numba version and the Python version::

    <root>/verticalization-<SOURCE_HASH[:16]>/<sub-package>/...

with ``<root>`` = ``NUMBA_CACHE_DIR`` when it is set (numba's own setting, honoured),
else the user cache folder (``$XDG_CACHE_HOME/verticalization/numba`` or
``~/.cache/verticalization/numba``).  Any edit of any source file moves the whole
package to a fresh folder, so a kernel can only ever load machine code compiled from
exactly the sources it is running with.  The hash is also part of each cache entry's
index key, which keeps the guarantee when neither root is writable and numba falls back
to its own locations.  Old folders are not deleted (``verticalization-*`` under the root
may be removed at any time; they are only caches).  Data files are named by a hash of
their entry's key (:class:`_KeyedDataFile`), so processes compiling one kernel for
different signatures at the same time cannot swap each other's machine code.

Processes that compile at once.  Several processes started together on fresh sources (the
workers of a sweep right after an install, or a run beside a test session) compile the
same kernels into one folder.  With the files alone that was not safe: a sweep started
while another process was compiling crashed in every worker (a jump to address 0), and
every later process that loaded the folder crashed too, until it was deleted (numba's own
cache has the same race, numba issues 4807 and 10128).  Every compilation and cache load
of a kernel (:meth:`numba.core.dispatcher.Dispatcher.compile`, which first looks in the
cache) therefore holds an exclusive advisory lock of ``.compile.lock`` in the hash-keyed
folder (:func:`compile_lock`; ``fcntl.flock``, POSIX only; no lock where the folder cannot
be created).  A second process waits while the first compiles a kernel, then loads it
from the cache; the lock is taken once per kernel and signature in a process, nested
compilations (a kernel typing its callees) reuse it, and numba's own compiler lock is
always taken first, so threads cannot deadlock on the two.  The lock has not removed the
crash: once since, two test workers compiling into a cold folder left it broken (cause not
found; deleting the folder mends it, docs/engine.md).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import sys
import threading
import warnings
from pathlib import Path

import numba
from numba.core import config
from numba.core.compiler_lock import global_compiler_lock
from numba.core.errors import NumbaPerformanceWarning
from numba.core.caching import (CompileResultCacheImpl, FunctionCache, IndexDataCacheFile,
                                _CacheLocator, _SourceFileBackedLocatorMixin)

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no compile lock
    fcntl = None

__all__ = ["kernel", "SOURCE_HASH", "cache_root", "package_hash", "compile_lock",
           "filter_lean_warning"]

PACKAGE_ROOT = Path(__file__).resolve().parent


def package_hash(root: Path = PACKAGE_ROOT) -> str:
    """SHA-256 (hex) of every ``.py`` file under ``root`` (relative names and bytes, in
    sorted order), the numba version and the Python version."""
    h = hashlib.sha256(f"numba {numba.__version__} python {sys.version}".encode())
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


#: Hash of the sources this process imported (computed once, at import).
SOURCE_HASH = package_hash()


def cache_root() -> Path:
    """The folder under which the package's hash-keyed cache folder lives."""
    if config.CACHE_DIR:
        return Path(config.CACHE_DIR)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "verticalization" / "numba"


class _HashedLocator(_SourceFileBackedLocatorMixin, _CacheLocator):
    """Cache folder ``<root>/verticalization-<hash>/<sub-package>`` for the package's files."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        rel = Path(py_file).resolve().parent.relative_to(PACKAGE_ROOT)
        self._cache_path = str(cache_folder() / rel)

    def get_cache_path(self):
        return self._cache_path

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            Path(py_file).resolve().relative_to(PACKAGE_ROOT)
        except (ValueError, OSError):
            return None  # not one of the package's files: numba's own locators
        return super().from_function(py_func, py_file)


class _HashedImpl(CompileResultCacheImpl):
    _locator_classes = [_HashedLocator, *CompileResultCacheImpl._locator_classes]


class _KeyedDataFile(IndexDataCacheFile):
    """numba's index + data files, with each data file named by a hash of its entry's key.

    numba numbers the data files of a function 1, 2, ... in the order of the index it has
    just read: two processes compiling *different* signatures of one kernel at the same
    time both pick number 1, and the index one of them writes then points to the machine
    code of the other signature (loading it crashed the next run).  Named by the key, a
    data file can only hold its own entry's code; a lost index update is a cache miss.  The
    data is written before the index that points to it."""

    def save(self, key, data):
        data_name = "%s.%s.nbc" % (self._index_name[:-4],
                                   hashlib.sha256(repr(key).encode()).hexdigest()[:24])
        self._save_data(data_name, data)
        overloads = self._load_index()
        if overloads.get(key) != data_name:
            overloads[key] = data_name
            self._save_index(overloads)


class _PackageCache(FunctionCache):
    """numba's function cache in the hash-keyed folder, with the hash in the index key and
    data files named by their key."""

    _impl_class = _HashedImpl

    def __init__(self, py_func):
        super().__init__(py_func)
        self._cache_file = _KeyedDataFile(cache_path=self._cache_path,
                                          filename_base=self._impl.filename_base,
                                          source_stamp=self._impl.locator.get_source_stamp())

    def _index_key(self, sig, codegen):
        return super()._index_key(sig, codegen) + (SOURCE_HASH,)


def cache_folder() -> Path:
    """The hash-keyed folder of this process's sources (module docstring)."""
    return cache_root() / f"verticalization-{SOURCE_HASH[:16]}"


_held = threading.RLock()   # guards the depth and the open lock file of this process
_depth = 0
_lock_fh = None


def _open_locked():
    """The lock file of :func:`cache_folder`, held exclusively; None where there is none."""
    if fcntl is None:  # pragma: no cover - not POSIX
        return None
    try:
        folder = cache_folder()
        folder.mkdir(parents=True, exist_ok=True)
        fh = open(folder / ".compile.lock", "a")
    except OSError:
        return None
    try:
        fcntl.flock(fh, fcntl.LOCK_EX)
    except OSError:
        fh.close()
        return None
    return fh


@contextlib.contextmanager
def compile_lock():
    """Hold the cache folder's compile lock (re-entrant within a process; module
    docstring).  numba's compiler lock is taken first."""
    global _depth, _lock_fh
    with global_compiler_lock, _held:
        if _depth == 0:
            _lock_fh = _open_locked()
        _depth += 1
        try:
            yield
        finally:
            _depth -= 1
            if _depth == 0 and _lock_fh is not None:
                # unlock before closing: a child forked meanwhile shares the open file
                fcntl.flock(_lock_fh, fcntl.LOCK_UN)
                _lock_fh.close()
                _lock_fh = None


def _locked(compile_method):
    @functools.wraps(compile_method)
    def compile(sig):
        filter_lean_warning()
        with compile_lock():
            return compile_method(sig)
    return compile


# A lean kernel has no prange by design: numba's warning that nothing could be parallelised
# is expected for the package's kernels (the message names the kernel's source file; every
# other parallel kernel of the package has its prange).  numba re-emits the warnings of
# nested compilations at the end of the outermost one, and a context such as pytest's may
# drop filters set at import, so every compilation puts the filter first again (the
# warnings module moves an identical filter instead of adding a second).
_LEAN_WARNING = (r"(?s)\s*The keyword argument 'parallel=True' was specified but no "
                 r"transformation.*verticalization[/\\]")


def filter_lean_warning():
    """Ignore numba's 'no transformation for parallel execution' warning for the
    package's kernels (only), ahead of every other filter (``-W error`` included: a lean
    kernel's warning says nothing a user could act on)."""
    warnings.filterwarnings("ignore", message=_LEAN_WARNING, category=NumbaPerformanceWarning)


# Lean: the parallel pipeline with every conversion to parallel loops switched off (array
# expressions, reductions and prange stay serial, with the serial code's bits).
_LEAN = ("comprehension", "reduction", "inplace_binop", "setitem", "numpy", "stencil",
         "fusion", "prange")


def _compile(func, opts):
    # Compile without numba's own cache (whose locator would create folders beside the
    # sources or under NUMBA_CACHE_DIR), then attach the hash-keyed one; every compilation
    # (and cache load) holds the folder's compile lock.
    dispatcher = numba.njit(**dict(opts, cache=False))(func)
    if opts.get("cache") and hasattr(dispatcher, "_cache"):
        dispatcher._cache = _PackageCache(dispatcher.py_func)
        dispatcher.compile = _locked(dispatcher.compile)
    return dispatcher


def kernel(func=None, *, lean=False, **options):
    """Decorate ``func`` as a cached, non-fastmath numba kernel (serial unless
    ``parallel=True``; ``lean=True``: serial, through the parallel pipeline, for loops
    over inlined helpers, module docstring)."""
    opts = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}
    if lean:
        opts["parallel"] = {k: False for k in _LEAN}
    opts.update(options)
    if func is None:
        return lambda f: _compile(f, opts)
    return _compile(func, opts)
