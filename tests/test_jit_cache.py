"""The numba cache is keyed by the package's sources: a stale or foreign cache cannot load.

Each case runs a fresh interpreter on a copy of the package (so that the copy can be
edited) and compiles one small kernel (:func:`verticalization.shapes.footprint_perimeter`).
"""

from __future__ import annotations

import json
import os
import select
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from verticalization import _jit

SRC = Path(_jit.__file__).resolve().parent

PROBE = """
import json, sys
from verticalization import _jit, shapes
value = shapes.footprint_perimeter(1.5, 0.6, 0.8)
st = shapes.footprint_perimeter.stats
print(json.dumps({"hash": _jit.SOURCE_HASH, "file": _jit.__file__, "value": value,
                  "hits": sum(st.cache_hits.values()), "misses": sum(st.cache_misses.values()),
                  "path": shapes.footprint_perimeter._cache._cache_path}))
"""


def _probe(pkg_parent: Path, env_changes: dict[str, str | None]) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(pkg_parent)
    for key, value in env_changes.items():
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                         text=True, timeout=300, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture()
def package_copy(tmp_path):
    dest = tmp_path / "pkg" / "verticalization"
    shutil.copytree(SRC, dest, ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def test_package_hash_sees_every_source_file(tmp_path):
    root = tmp_path / "p"
    (root / "sub").mkdir(parents=True)
    (root / "a.py").write_text("x = 1\n")
    (root / "sub" / "b.py").write_text("y = 2\n")
    (root / "notes.txt").write_text("not a source\n")
    h0 = _jit.package_hash(root)
    assert _jit.package_hash(root) == h0                      # deterministic
    (root / "notes.txt").write_text("changed\n")
    assert _jit.package_hash(root) == h0                      # only .py files count
    (root / "sub" / "b.py").write_text("y = 3\n")
    h1 = _jit.package_hash(root)
    assert h1 != h0                                           # an edit in a sub-package
    (root / "sub" / "c.py").write_text("")
    assert _jit.package_hash(root) != h1                      # a new (even empty) file
    (root / "sub" / "c.py").unlink()
    (root / "sub" / "b.py").rename(root / "b2.py")
    assert _jit.package_hash(root) not in (h0, h1)            # a move


def test_cache_folder_keyed_by_sources(package_copy, tmp_path):
    cache = tmp_path / "cache"
    env = {"NUMBA_CACHE_DIR": str(cache), "NUMBA_DISABLE_JIT": None}
    first = _probe(package_copy.parent, env)
    assert Path(first["file"]).resolve().parent == package_copy.resolve()
    assert first["misses"] == 1 and first["hits"] == 0
    folder = f"verticalization-{first['hash'][:16]}"
    # NUMBA_CACHE_DIR is honoured, and nothing but the keyed folder is written there
    assert sorted(p.name for p in cache.iterdir()) == [folder]
    assert Path(first["path"]) == cache / folder
    assert list((cache / folder).glob("shapes.footprint_perimeter-*.nbi"))
    data = list((cache / folder).glob("shapes.footprint_perimeter-*.nbc"))
    assert data and all(len(p.name.split(".")[-2]) == 24 for p in data)   # named by key
    # nor beside the sources
    assert not list(package_copy.rglob("*.nbi"))

    again = _probe(package_copy.parent, env)
    assert again["hash"] == first["hash"] and again["hits"] == 1 and again["misses"] == 0

    # An edit of an unrelated module (not the kernel's own file) moves the cache: the old
    # machine code cannot be loaded.
    with open(package_copy / "units.py", "a") as f:
        f.write("\n# edited\n")
    edited = _probe(package_copy.parent, env)
    assert edited["hash"] != first["hash"]
    assert edited["misses"] == 1 and edited["hits"] == 0
    assert edited["value"] == first["value"]
    assert sorted(p.name for p in cache.iterdir()) == sorted(
        [folder, f"verticalization-{edited['hash'][:16]}"])


def test_default_cache_root_is_user_cache(package_copy, tmp_path):
    xdg = tmp_path / "xdg"
    got = _probe(package_copy.parent, {"NUMBA_CACHE_DIR": None, "XDG_CACHE_HOME": str(xdg)})
    expected = xdg / "verticalization" / "numba" / f"verticalization-{got['hash'][:16]}"
    assert Path(got["path"]) == expected
    assert list(expected.glob("shapes.footprint_perimeter-*.nbi"))
    assert not list(package_copy.rglob("*.nbi"))


def test_racing_writers_cannot_swap_machine_code(tmp_path):
    """Two processes save different signatures of one kernel, each from the index it read
    before the other wrote (numba's own numbering gave both the data file ``.1.nbc``): with
    data files named by key, a lookup gets its own entry's data or a miss, never the other's."""
    stamp = "stamp"
    a = _jit._KeyedDataFile(str(tmp_path), "mod.kern-10.py311", stamp)
    b = _jit._KeyedDataFile(str(tmp_path), "mod.kern-10.py311", stamp)
    key_x, key_y = ("sig_x", "magic", "h"), ("sig_y", "magic", "h")
    stale = b._load_index()                 # B read the empty index ...
    a.save(key_x, "code for x")             # ... then A saved X ...
    b._load_index = lambda: dict(stale)     # ... and B saves Y on top of its stale read
    b.save(key_y, "code for y")
    reader = _jit._KeyedDataFile(str(tmp_path), "mod.kern-10.py311", stamp)
    assert reader.load(key_y) == "code for y"
    assert reader.load(key_x) in (None, "code for x")   # lost index entry: a miss
    a.save(key_x, "code for x")
    assert reader.load(key_x) == "code for x" and reader.load(key_y) == "code for y"
    names = sorted(p.name for p in tmp_path.glob("*.nbc"))
    assert len(names) == 2 and not any(n.endswith(".1.nbc") for n in names)


def test_compile_lock_is_reentrant_and_released(tmp_path, monkeypatch):
    fcntl = pytest.importorskip("fcntl")
    monkeypatch.setattr(_jit, "cache_folder", lambda: tmp_path / "folder")

    def free() -> bool:
        with open(tmp_path / "folder" / ".compile.lock", "a") as fh:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return False
            fcntl.flock(fh, fcntl.LOCK_UN)
            return True

    with _jit.compile_lock():
        with _jit.compile_lock():           # a kernel typing its callees: no deadlock
            assert not free()
        assert not free()                   # still held by the outer compilation
    assert free()


def test_a_second_process_waits_for_the_compile_lock(package_copy, tmp_path):
    """While another process holds the cache folder's compile lock, a kernel neither
    compiles nor loads; it does as soon as the lock is released."""
    fcntl = pytest.importorskip("fcntl")
    cache = tmp_path / "cache"
    folder = cache / f"verticalization-{_jit.package_hash(package_copy)[:16]}"
    folder.mkdir(parents=True)
    env = dict(os.environ, PYTHONPATH=str(package_copy.parent), NUMBA_CACHE_DIR=str(cache))
    head = "from verticalization import _jit, shapes\n"
    probe = PROBE.replace(head, head + "print('imported', flush=True)\n")
    with open(folder / ".compile.lock", "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        p = subprocess.Popen([sys.executable, "-c", probe], env=env, stdout=subprocess.PIPE,
                             text=True)
        try:
            ready, _, _ = select.select([p.stdout], [], [], 120)
            assert ready and p.stdout.readline().strip() == "imported"
            with pytest.raises(subprocess.TimeoutExpired):
                p.wait(timeout=15)          # a small kernel compiles in 1-2 s
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)
    out, _ = p.communicate(timeout=300)
    got = json.loads(out.strip().splitlines()[-1])
    assert p.returncode == 0 and got["misses"] == 1 and got["value"] > 0
