"""Concurrent sweeps of one directory: per-point locks, worker liveness (PID and process
start time on this host, heartbeats on others), and folder names that do not depend on the
order in which a sweep file writes its keys (older folders still found)."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import uuid

import pytest

import verticalization
from verticalization.config import config_dict
from verticalization.sweeps import _prepare, parse_sweep, sweep_status
from verticalization.sweeps.layout import now, read_point
from verticalization.sweeps.locks import (HEARTBEAT, LOCK, STALE_AFTER, Heartbeat, acquire,
                                          alive_here, process_start, worker_alive)

pytest.importorskip("distributed")

SPEC = {"run": {"t_end": "1h"}, "grid": {"l0": [2.0]}}
HOST = socket.gethostname()


@pytest.fixture
def sleeper():
    """A live process of this host (and its start identifier)."""
    p = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    try:
        deadline = time.monotonic() + 10
        while process_start(p.pid) is None and time.monotonic() < deadline:
            time.sleep(0.01)
        yield p.pid, process_start(p.pid)
    finally:
        p.kill()
        p.wait()


def dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def prepare(tmp_path, steal=False, spec=SPEC):
    """A sweep session that has locked and marked its points but not run them yet."""
    return _prepare(parse_sweep(spec), tmp_path, False, uuid.uuid4().hex, now(), steal)


def plant(tmp_path, name="l0=2", **record):
    d = tmp_path / name
    d.mkdir(parents=True, exist_ok=True)
    (d / "point.json").write_text(json.dumps({"name": name, **record}))
    return d


def plant_lock(d, **holder):
    (d / LOCK).write_text(json.dumps({"token": "other", "started": now(),
                                      "heartbeat": now(), **holder}))


# --- process identity -----------------------------------------------------------------------
@pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="needs /proc (Linux)")
def test_a_reused_pid_is_not_the_recorded_process(sleeper):
    pid, start = sleeper
    assert start is not None and start == process_start(pid)
    assert alive_here(pid, start) and alive_here(pid)  # no start recorded: PID only
    assert not alive_here(pid, "another-boot:12345")  # same PID, another process
    assert not alive_here(dead_pid(), None)
    assert process_start(os.getpid()) != start


# --- locks: two sessions of one directory ----------------------------------------------------
def test_a_second_sweep_does_not_run_the_points_a_first_one_holds(tmp_path):
    """Session A has marked its point pending (its workers not started yet); session B of
    the same directory must leave it to A -- before the locks, both ran it."""
    jobs, counts, notes, locks, _ = prepare(tmp_path)
    try:
        assert [n for n, _ in jobs] == ["l0=2"] and set(locks) == {"l0=2"}
        holder = json.loads((tmp_path / "l0=2" / LOCK).read_text())
        assert (holder["host"], holder["pid"]) == (HOST, os.getpid())
        assert holder["pid_start"] == process_start(os.getpid())
        table = verticalization.sweep(SPEC, tmp_path, progress=False)  # session B
        assert list(table["status"]) == ["running"]
        assert not (tmp_path / "l0=2" / "run.h5").exists()
        log = (tmp_path / "sweep.log").read_text()
        assert f"is locked by the sweep {HOST}:{os.getpid()}" in log
        st = sweep_status(tmp_path)["points"][0]
        assert st["locked_by"].startswith(f"{HOST}:{os.getpid()} (started ")
    finally:
        for lock in locks.values():
            lock.release()
    assert not (tmp_path / "l0=2" / LOCK).exists()
    assert sweep_status(tmp_path)["points"][0]["status"] == "pending"


def test_a_dead_owners_lock_is_taken_over(tmp_path, sleeper):
    pid, start = sleeper
    for holder, why in (({"host": HOST, "pid": dead_pid(), "pid_start": None}, "gone"),
                        ({"host": HOST, "pid": pid, "pid_start": "x:1"}, "gone"),  # PID reused
                        (None, "unreadable")):
        d = tmp_path / "l0=2"
        d.mkdir(exist_ok=True)
        if holder is None:
            (d / LOCK).write_text("{not json")
        else:
            plant_lock(d, **holder)
        jobs, counts, notes, locks, _ = prepare(tmp_path)
        try:
            assert [n for n, _ in jobs] == ["l0=2"], notes
            assert any(why in line for _, line in notes), notes
            assert json.loads((d / LOCK).read_text())["pid"] == os.getpid()
        finally:
            for lock in locks.values():
                lock.release()
    # a live owner on this host (its PID with its start time) keeps its lock
    plant_lock(tmp_path / "l0=2", host=HOST, pid=pid, pid_start=start)
    jobs, counts, notes, locks, _ = prepare(tmp_path)
    assert jobs == [] and counts["running"] == 1 and "which is running" in notes[0][1]
    # ... even with --steal-locks: two writers of one file would corrupt it
    jobs, counts, notes, locks, _ = prepare(tmp_path, steal=True)
    assert jobs == [] and json.loads((tmp_path / "l0=2" / LOCK).read_text())["pid"] == pid


def test_another_hosts_lock_is_respected_unless_stolen(tmp_path):
    d = tmp_path / "l0=2"
    d.mkdir()
    plant_lock(d, host="node-elsewhere.example", pid=4242, pid_start="b:1")
    jobs, counts, notes, locks, _ = prepare(tmp_path)
    assert jobs == [] and counts["running"] == 1
    assert "node-elsewhere.example:4242" in notes[0][1] and "--steal-locks" in notes[0][1]
    st = sweep_status(tmp_path)["points"][0]
    assert st["status"] == "running" and st["locked_by"].startswith("node-elsewhere.example")
    assert st["queued"]  # a lock but no worker: shown as queued by `sweep status`
    jobs, counts, notes, locks, _ = prepare(tmp_path, steal=True)
    try:
        assert [n for n, _ in jobs] == ["l0=2"]
        assert "took over the lock" in notes[0][1] and "--steal-locks" in notes[0][1]
    finally:
        for lock in locks.values():
            lock.release()


def test_a_lock_is_created_whole_and_released_only_by_its_owner(tmp_path):
    a, _, _ = acquire(tmp_path, "A", now())
    b, holder, why = acquire(tmp_path, "B", now())
    assert a is not None and b is None and holder["token"] == "A" and "running" in why
    plant_lock(tmp_path, host=HOST, pid=dead_pid(), token="C")  # taken over by C meanwhile
    a.release()  # not A's any more: left alone
    assert json.loads((tmp_path / LOCK).read_text())["token"] == "C"
    assert not list(tmp_path.glob(".*tmp")) and not list(tmp_path.glob(".*stale*"))


# --- workers: a point marked running ---------------------------------------------------------
def test_a_running_mark_is_judged_by_pid_start_time_and_heartbeat(tmp_path, sleeper):
    pid, start = sleeper
    # this host, the worker's PID alive but now another process: dead, resubmitted
    d = plant(tmp_path, status="running", host=HOST, pid=pid, pid_start="x:1")
    assert not worker_alive(read_point(d), d)
    jobs, _, _, locks, _ = prepare(tmp_path)
    for lock in locks.values():
        lock.release()
    assert [n for n, _ in jobs] == ["l0=2"]
    # this host, the same process: alive, left to it
    plant(tmp_path, status="running", host=HOST, pid=pid, pid_start=start)
    jobs, counts, notes, _, _ = prepare(tmp_path)
    assert jobs == [] and counts["running"] == 1 and "alive on this host" in notes[0][1]
    # another host with a fresh heartbeat: left to it (it was resubmitted before)
    plant(tmp_path, status="running", host="node7", pid=99, pid_start="b:2")
    (d / HEARTBEAT).write_text(json.dumps({"host": "node7", "pid": 99, "time": now(),
                                           "time_unix": time.time()}))
    jobs, counts, notes, _, _ = prepare(tmp_path)
    assert jobs == [] and "node7:99" in notes[0][1] and "--steal-locks" in notes[0][1]
    assert sweep_status(tmp_path)["points"][0]["status"] == "running"
    assert not sweep_status(tmp_path)["points"][0]["queued"]  # a live worker has it
    jobs, _, notes, locks, _ = prepare(tmp_path, steal=True)
    for lock in locks.values():
        lock.release()
    assert [n for n, _ in jobs] == ["l0=2"] and "cannot be checked" in notes[0][1]
    # ... with a stale heartbeat: interrupted, resubmitted
    plant(tmp_path, status="running", host="node7", pid=99, pid_start="b:2")
    (d / HEARTBEAT).write_text(json.dumps({"host": "node7", "pid": 99, "time": now(),
                                           "time_unix": time.time() - 2 * STALE_AFTER}))
    st = sweep_status(tmp_path)["points"][0]
    assert st["status"] == "pending" and st["interrupted"]
    jobs, _, _, locks, _ = prepare(tmp_path)
    for lock in locks.values():
        lock.release()
    assert [n for n, _ in jobs] == ["l0=2"]
    # a record of an older version (no heartbeat file): the files' modification times
    (d / HEARTBEAT).unlink()
    plant(tmp_path, status="running", host="node7", pid=99)
    assert worker_alive(read_point(d), d)
    old = time.time() - 2 * STALE_AFTER
    os.utime(d / "point.json", (old, old))
    assert not worker_alive(read_point(d), d)


def test_the_heartbeat_is_renewed_and_removed(tmp_path):
    with Heartbeat(tmp_path, interval=0.05):
        first = json.loads((tmp_path / HEARTBEAT).read_text())
        assert (first["host"], first["pid"]) == (HOST, os.getpid())
        deadline = time.monotonic() + 10
        while json.loads((tmp_path / HEARTBEAT).read_text())["time_unix"] == \
                first["time_unix"] and time.monotonic() < deadline:
            time.sleep(0.02)
        assert json.loads((tmp_path / HEARTBEAT).read_text())["time_unix"] > first["time_unix"]
    assert not (tmp_path / HEARTBEAT).exists()


# --- folder names ----------------------------------------------------------------------------
def test_folder_names_do_not_depend_on_key_order():
    a = parse_sweep({"grid": {"seed": [1, 2], "l0": [2.0]}})
    b = parse_sweep({"grid": {"l0": [2.0], "seed": [1, 2]}})
    assert [n for n, _ in a.points] == [n for n, _ in b.points] == ["l0=2_seed=1",
                                                                    "l0=2_seed=2"]
    c = parse_sweep({"points": [{"seed": 1, "l0": 2.0}, {"l0": 2.0, "seed": 1}]})
    assert [n for n, _ in c.points] == ["l0=2_seed=1"]  # one point, written twice


def test_folders_of_the_older_naming_are_found(tmp_path):
    """A directory written by the earlier version (folders named in the file's key order:
    ``seed=1_l0=2``) is read and resumed in place, not run again under the new name."""
    spec = parse_sweep({"run": {"t_end": "1h"}, "grid": {"seed": [1], "l0": [2.0]}})
    old = "seed=1_l0=2"
    cfg = spec.resolve({"seed": 1, "l0": 2.0}, tmp_path / old / "run.h5")
    (tmp_path / "manifest.json").write_text(json.dumps({
        "format": "verticalization-sweep", "format_version": 1, "created": now(),
        "points": [{"name": old, "params": {"seed": 1, "l0": 2.0},
                    "path": f"{old}/run.h5"}], "sweep_files": []}))
    plant(tmp_path, old, params={"seed": 1, "l0": 2.0}, status="failed",
          error="RuntimeError: planted", resolved=config_dict(cfg))
    # the same grid written the other way round
    table = verticalization.sweep({"run": {"t_end": "1h"},
                                   "grid": {"l0": [2.0], "seed": [1]}}, tmp_path,
                                  progress=False)
    assert list(table["point"]) == [old] and list(table["error"]) == ["RuntimeError: planted"]
    assert not (tmp_path / "l0=2_seed=1").exists()
    assert [p["name"] for p in json.loads((tmp_path / "manifest.json").read_text())
            ["points"]] == [old]
    # another spelling of the same run (480 min = 8 h) finds it through its resolved record
    spec8 = {"run": {"t_end": "8h"}, "grid": {"l0": [2.0], "seed": [1]}}
    old8 = "l0=2_seed=1_t_end=8h"
    cfg8 = parse_sweep(spec8).resolve({"l0": 2.0, "seed": 1}, "x.h5")
    m = json.loads((tmp_path / "manifest.json").read_text())
    m["points"].append({"name": old8, "params": {"l0": 2.0, "seed": 1, "t_end": "8h"},
                        "path": f"{old8}/run.h5"})
    (tmp_path / "manifest.json").write_text(json.dumps(m))
    plant(tmp_path, old8, params={"l0": 2.0, "seed": 1, "t_end": "8h"}, status="failed",
          error="RuntimeError: eight hours", resolved=config_dict(cfg8))
    table = verticalization.sweep({"grid": {"l0": [2.0], "seed": [1], "t_end": ["480min"]}},
                                  tmp_path, progress=False)
    assert list(table["point"]) == [old8] and table["error"][0] == "RuntimeError: eight hours"
    assert not (tmp_path / "l0=2_seed=1_t_end=480min").exists()


# --- two sweep commands at once --------------------------------------------------------------
def test_two_sweep_commands_at_once_run_each_point_once(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[run]\nt_end = "1h"\n[grid]\nl0 = [2.0]\nseed = [1, 2]\n')
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", "from verticalization.cli.main import main; main()", "sweep",
           str(path), "--out", str(out), "--workers", "1", "--quiet"]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for _ in range(2)]
    outs = [p.communicate(timeout=600)[0] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    log = (out / "sweep.log").read_text()
    # every point was submitted by exactly one of the two sessions
    import re

    submitted = sum(int(m) for m in re.findall(r"sweep: (\d+) point\(s\) to run", log))
    assert submitted == 2, log
    for seed in (1, 2):
        d = out / f"l0=2_seed={seed}"
        rec = read_point(d)
        assert rec["status"] == "done" and rec["action"] == "started"
        assert rec["pid_start"] is None or ":" in rec["pid_start"]
        assert not (d / LOCK).exists() and not (d / HEARTBEAT).exists()
    assert sweep_status(out)["counts"]["done"] == 2
