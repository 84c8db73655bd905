"""Who is running a state point: per-point locks, worker heartbeats and liveness.

Two records say that a point is being worked on, and both are plain JSON files in its folder:

``lock.json`` -- the *sweep* (the driver process of ``verticalization sweep``, ``figure`` or
    ``reproduce``) that submitted the point holds its lock from before it marks the point
    pending until the point's task has ended.  A second sweep of the same directory that
    finds the lock held does not run the point.  The lock holds ``host``, ``pid``,
    ``pid_start`` (the process's start time, so that a reused PID is not taken for the
    owner), ``token`` (one per sweep session), ``started`` and ``heartbeat`` (ISO 8601,
    UTC; refreshed by the owner while it waits for its tasks).  It is created atomically
    (written beside, then hard-linked into place: an existing lock is never overwritten).

``heartbeat.json`` -- the *worker* running the point (on this host or a cluster node)
    rewrites it every :data:`HEARTBEAT_INTERVAL` seconds with its ``host``, ``pid``,
    ``pid_start`` and the time, and removes it when the point ends.

Liveness.  A process on this host is alive if its PID exists, is not a zombie and, where
the record has it, has the recorded start time (Linux: the boot id and the start time in
clock ticks of ``/proc/PID/stat``).  On another host nothing can be checked directly: a
worker is taken as alive while its heartbeat is younger than :data:`STALE_AFTER` (which
assumes the hosts' clocks agree to well within that; records of older versions without a
heartbeat fall back to the modification times of ``point.json`` and ``run.h5``); a lock of
another host is always respected and reported, and taken over only when asked
(``--steal-locks``).  A lock whose owner is dead on this host is stale and is taken over.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import socket
import threading
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["LOCK", "HEARTBEAT", "HEARTBEAT_INTERVAL", "STALE_AFTER", "process_start",
           "alive_here", "owner", "Lock", "acquire", "lock_held", "worker_alive", "Heartbeat",
           "describe"]

LOCK = "lock.json"
HEARTBEAT = "heartbeat.json"
#: Seconds between a worker's heartbeats (and between refreshes of a sweep's locks).
HEARTBEAT_INTERVAL = 30.0
#: A heartbeat older than this [s] is a dead worker's (another host only).
STALE_AFTER = 600.0


def _now_iso(t: float | None = None) -> str:
    t = time.time() if t is None else t
    return _dt.datetime.fromtimestamp(t, _dt.timezone.utc).isoformat(timespec="seconds")


def _boot_id() -> str | None:
    try:
        return Path("/proc/sys/kernel/random/boot_id").read_text().strip()
    except OSError:
        return None


def process_start(pid: int) -> str | None:
    """An identifier of the process ``pid``'s start (``BOOT_ID:TICKS``), None where unknown
    (not Linux, or no such process).  Two processes that share a PID over time differ."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        ticks = stat.rsplit(")", 1)[1].split()[19]  # field 22: starttime
    except (OSError, IndexError):
        return None
    return f"{_boot_id()}:{ticks}"


def alive_here(pid: Any, pid_start: Any = None) -> bool:
    """Whether the process ``pid`` of this host runs (not a zombie), and is the one that
    started at ``pid_start`` when that is known."""
    if isinstance(pid, bool) or not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # exists, of another user
    try:  # a zombie (killed, not yet reaped) is not running
        stat = Path(f"/proc/{pid}/stat").read_text()
        if stat.rsplit(")", 1)[1].split()[0] == "Z":
            return False
    except (OSError, IndexError):
        pass
    if pid_start:
        now = process_start(pid)
        if now is not None and now != pid_start:
            return False  # the PID was reused by another process
    return True


def owner() -> dict[str, Any]:
    """This process's identity: ``host``, ``pid``, ``pid_start``."""
    pid = os.getpid()
    return {"host": socket.gethostname(), "pid": pid, "pid_start": process_start(pid)}


def _read(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _age(record: dict[str, Any], key: str) -> float | None:
    """Seconds since the record's ISO time ``key`` (None if it has none)."""
    try:
        t = _dt.datetime.fromisoformat(record[key]).timestamp()
    except (KeyError, TypeError, ValueError):
        return None
    return time.time() - t


def describe(holder: dict[str, Any]) -> str:
    """``host:pid (started ..., last heartbeat N min ago)`` of a lock or a heartbeat."""
    age = _age(holder, "heartbeat") if "heartbeat" in holder else _age(holder, "time")
    hb = "" if age is None else f", last heartbeat {max(age, 0.0) / 60.0:.1f} min ago"
    started = f"started {holder['started']}" if holder.get("started") else "start unknown"
    return f"{holder.get('host', '?')}:{holder.get('pid', '?')} ({started}{hb})"


def _mine(holder: dict[str, Any] | None, token: str) -> bool:
    return bool(holder) and holder.get("token") == token


def _holder_alive(holder: dict[str, Any]) -> bool | None:
    """True/False for a lock of this host; None (cannot tell) for another host's."""
    if holder.get("host") != socket.gethostname():
        return None
    return alive_here(holder.get("pid"), holder.get("pid_start"))


def lock_held(holder: dict[str, Any]) -> bool:
    """Whether a lock record is held: its owner alive on this host, or of another host
    (respected until taken over with ``--steal-locks``)."""
    return _holder_alive(holder) is not False


@dataclass
class Lock:
    """A held lock of one point folder (see the module docstring)."""

    path: Path
    record: dict[str, Any]

    def refresh(self) -> None:
        """Renew the heartbeat, if the lock is still ours."""
        current = _read(self.path)
        if not _mine(current, self.record["token"]):
            return
        self.record["heartbeat"] = _now_iso()
        tmp = self.path.with_name(f".{LOCK}.{os.getpid()}.{uuid.uuid4().hex}.tmp")
        tmp.write_text(json.dumps(self.record, indent=2) + "\n", encoding="utf-8")
        os.replace(tmp, self.path)

    def release(self) -> None:
        """Remove the lock, if it is still ours (a lock taken over meanwhile is left)."""
        if _mine(_read(self.path), self.record["token"]):
            try:
                self.path.unlink()
            except FileNotFoundError:
                pass


def _link_new(path: Path, record: dict[str, Any]) -> bool:
    """Create ``path`` holding ``record`` if it does not exist (atomic); False if it does."""
    tmp = path.with_name(f".{LOCK}.{os.getpid()}.{uuid.uuid4().hex}.tmp")
    tmp.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    try:
        os.link(tmp, path)
        return True
    except FileExistsError:
        return False
    finally:
        tmp.unlink()


def _remove_if(path: Path, text: str) -> None:
    """Remove the lock ``path`` if it still holds ``text`` (renamed aside first, so that a
    lock created meanwhile by another sweep is put back rather than lost)."""
    aside = path.with_name(f".{LOCK}.stale.{os.getpid()}.{uuid.uuid4().hex}")
    try:
        os.rename(path, aside)
    except FileNotFoundError:
        return
    try:
        if aside.read_text(encoding="utf-8") != text:
            try:
                os.link(aside, path)
            except FileExistsError:
                pass
    finally:
        aside.unlink()


def acquire(point_dir: Path, token: str, session_started: str, steal: bool = False
            ) -> tuple[Lock | None, dict[str, Any] | None, str | None]:
    """Take the lock of ``point_dir`` for the sweep session ``token``.

    Returns ``(lock, None, note)`` when taken (``note`` says whose stale lock was taken
    over, else None) or ``(None, holder, why)`` when another sweep holds it: alive on this
    host, or on another host (then only ``steal`` takes it)."""
    path = Path(point_dir) / LOCK
    record = {**owner(), "token": token, "started": session_started,
              "heartbeat": _now_iso()}
    note = None
    for _ in range(5):
        if _link_new(path, record):
            return Lock(path, record), None, note
        try:
            text = path.read_text(encoding="utf-8")
            holder = json.loads(text)
        except FileNotFoundError:
            continue  # released meanwhile: try again
        except (OSError, ValueError):
            # half a file cannot be: locks are linked whole; an unreadable one is damaged
            text, holder = None, {}
        if not isinstance(holder, dict):
            holder = {}
        if _mine(holder, token):
            return Lock(path, holder), None, None
        alive = _holder_alive(holder) if holder else False
        if alive:
            return None, holder, (f"is locked by the sweep {describe(holder)} on this host, "
                                  f"which is running: not started a second time")
        if alive is None and not steal:
            return None, holder, (
                f"is locked by the sweep {describe(holder)} on another host, which cannot "
                f"be checked from here: not started (if that sweep is gone, rerun with "
                f"--steal-locks)")
        note = (f"took over the lock of the sweep {describe(holder)}"
                + (" (another host; --steal-locks)" if alive is None else
                   " (its process is gone)") if holder else "replaced an unreadable lock")
        if text is None:
            try:
                path.unlink()
            except FileNotFoundError:
                pass
        else:
            _remove_if(path, text)
    return None, _read(path) or {}, "could not take its lock (other sweeps keep taking it)"


def worker_alive(record: dict[str, Any], point_dir: Path,
                 stale_after: float = STALE_AFTER) -> bool:
    """Whether the worker of a point recorded as "running" may still be running it.

    This host: its process (PID and start time) is alive.  Another host: its heartbeat
    (``heartbeat.json``, else the modification time of ``point.json`` or ``run.h5`` for
    records without one) is younger than ``stale_after`` seconds."""
    if record.get("status") != "running":
        return False
    d = Path(point_dir)
    hb = _read(d / HEARTBEAT)
    if hb is not None and (hb.get("host"), hb.get("pid")) != (record.get("host"),
                                                             record.get("pid")):
        hb = None  # a heartbeat of an earlier worker of this point
    if record.get("host") == socket.gethostname():
        start = record.get("pid_start") or (hb or {}).get("pid_start")
        return alive_here(record.get("pid"), start)
    if hb is not None and isinstance(hb.get("time_unix"), (int, float)):
        last = float(hb["time_unix"])
    else:
        times = []
        for name in ("point.json", "run.h5"):
            try:
                times.append((d / name).stat().st_mtime)
            except OSError:
                pass
        if not times:
            return False
        last = max(times)
    return time.time() - last < stale_after


class Heartbeat:
    """``with Heartbeat(point_dir):`` -- a thread rewriting ``heartbeat.json`` every
    ``interval`` seconds while the point runs; the file is removed at the end."""

    def __init__(self, point_dir: Path, interval: float = HEARTBEAT_INTERVAL) -> None:
        self.path = Path(point_dir) / HEARTBEAT
        self.interval = float(interval)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._me = owner()

    def beat(self) -> None:
        t = time.time()
        data = {**self._me, "time": _now_iso(t), "time_unix": t}
        tmp = self.path.with_name(f".{HEARTBEAT}.{os.getpid()}.tmp")
        try:
            tmp.write_text(json.dumps(data) + "\n", encoding="utf-8")
            os.replace(tmp, self.path)
        except OSError:  # a full disk must not fail the run; liveness degrades to mtimes
            pass

    def _loop(self) -> None:
        while not self._stop.wait(self.interval):
            self.beat()

    def __enter__(self) -> "Heartbeat":
        self.beat()
        self._thread = threading.Thread(target=self._loop, name="verticalization-heartbeat",
                                        daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        hb = _read(self.path)
        if hb is not None and (hb.get("host"), hb.get("pid")) == (self._me["host"],
                                                                 self._me["pid"]):
            try:
                self.path.unlink()
            except FileNotFoundError:
                pass
