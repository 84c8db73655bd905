"""Crash safety and resuming: a run killed with SIGKILL keeps its complete frames, and a
run interrupted and resumed is bit-identical to one that was not (same seed)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from click.testing import CliRunner

from verticalization import preset, runs
from verticalization.abm.simulation import Simulation
from verticalization.cli.main import cli
from verticalization.io import EVENT_KINDS, Trajectory

# A run that verticalizes early (l0 = 2 µm) and is still short: ~25 frames, ~100 cells.
RUN = ["run", "--preset", "paper", "--l0", "2", "--seed", "5", "--frame-interval", "10min",
       "--checkpoint-every", "30min"]


def invoke(args):
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, (result.output, result.exception)
    return result


def assert_same_run(a_path, b_path, frames=None):
    """Frames (all fields, bit for bit), times and event tables of two files agree."""
    with Trajectory(a_path) as a, Trajectory(b_path) as b:
        n = a.n_frames if frames is None else frames
        assert b.n_frames >= n
        np.testing.assert_array_equal(a.times[:n], b.times[:n])
        for k in range(n):
            fa, fb = a.frame(k), b.frame(k)
            for name in fa:
                assert np.array_equal(fa[name], fb[name]), (k, name)
        if frames is None:
            assert a.n_frames == b.n_frames
            for kind in EVENT_KINDS:
                ea, eb = a.events(kind), b.events(kind)
                for col in ea:
                    assert np.array_equal(ea[col], eb[col]), (kind, col)
            ca, cb = a.checkpoint(), b.checkpoint()
            assert ca[0] == cb[0]
            for name in ca[1]:
                assert np.array_equal(ca[1][name], cb[1][name]), name


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "ref.h5"
    invoke(RUN + ["--t-end", "4h", "--out", str(path), "--quiet"])
    return path


@pytest.fixture(scope="module")
def reference_5h(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref5") / "ref.h5"
    invoke(RUN + ["--t-end", "5h", "--out", str(path), "--quiet"])
    return path


def test_sigkill_mid_run_then_resume_is_bit_identical(tmp_path, reference_5h):
    # 5 h: seconds of integration remain after the 170-min line, even on a loaded machine.
    path = tmp_path / "killed.h5"
    child = subprocess.Popen(
        [sys.executable, "-c", "from verticalization.cli.main import main; main()", *RUN,
         "--t-end", "5h", "--out", str(path), "--log-interval", "0s"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    reported = 0.0
    try:
        for line in child.stderr:
            if line.startswith("run: t = "):
                reported = float(line.split("=")[1].split("/")[0])
                if reported >= 170.0:  # minutes: well into the run, before its end
                    break
        else:
            pytest.fail("the run ended before it could be killed")
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
        child.stderr.close()
    assert child.returncode == -signal.SIGKILL
    # Every complete frame reads back, and equals the uninterrupted run's.
    with Trajectory(path) as traj:
        n = traj.n_frames
        assert n >= int(reported // 10) + 1
        assert n < 31
        ckpt_time = traj.checkpoint()[0]
        assert ckpt_time < traj.times[-1] or ckpt_time == traj.times[-1]
    assert_same_run(reference_5h, path, frames=n)
    # Resume: the frames after the checkpoint are dropped and computed again.
    result = invoke(["run", "--resume", str(path)])
    assert "resuming" in result.stderr
    assert_same_run(reference_5h, path)


def _interrupt_child(path, send, extra=("--t-end", "5h", "--log-interval", "0s"), at=150.0):
    """Start a run in its own process group, call ``send(pid)`` once it reports
    t >= ``at`` min, and return (exit status, the rest of its stderr).

    A process started in the background by a non-interactive shell (as CI may be)
    inherits SIGINT ignored; the child gets Python's own Ctrl-C handler back."""
    code = ("import signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "from verticalization.cli.main import main; main()")
    child = subprocess.Popen(
        [sys.executable, "-c", code, *RUN, *extra, "--out", str(path)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        for line in child.stderr:
            if line.startswith("run: t = ") and float(line.split("=")[1].split("/")[0]) >= at:
                break
        else:
            pytest.fail("the run ended before it could be interrupted")
        send(child.pid)
        rest = child.stderr.read()
        child.wait(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
        child.stderr.close()
    return child.returncode, rest


def _check_saved_and_resume(path, reference):
    with Trajectory(path) as traj:
        last = traj.times[-1]
        assert last % 600.0 == 0.0 and last < 5 * 3600.0
        assert traj.checkpoint()[0] == last
    invoke(["run", "--resume", str(path), "--quiet"])
    assert_same_run(reference, path)


def test_sigint_to_the_process_group_saves_the_frame_then_resumes(tmp_path, reference_5h):
    """``timeout -s INT`` signals the process and then its process group: the run gets
    two SIGINTs at once, which are one interrupt.  The frame is finished, written and
    checkpointed, the exit status is 130, and the resumed run is bit-identical.

    The run goes to 5 h so that a few seconds of integration remain after the
    150-min line that triggers the signal, even on a loaded machine."""
    path = tmp_path / "interrupted.h5"

    def send(pid):
        os.kill(pid, signal.SIGINT)
        os.killpg(pid, signal.SIGINT)

    status, rest = _interrupt_child(path, send)
    assert status == 130, rest
    assert "interrupted (SIGINT): finishing" in rest and "stopped:" in rest
    assert "Aborted" not in rest and "Traceback" not in rest and "left at once" not in rest
    _check_saved_and_resume(path, reference_5h)


def test_sigterm_saves_the_frame_then_resumes(tmp_path, reference_5h):
    """A scheduler's SIGTERM (SLURM's, before SIGKILL at the time limit) is handled as
    Ctrl-C: the frame is finished and checkpointed; exit status 143."""
    path = tmp_path / "terminated.h5"
    status, rest = _interrupt_child(path, lambda pid: os.kill(pid, signal.SIGTERM))
    assert status == 143, rest
    assert "interrupted (SIGTERM): finishing" in rest and "Traceback" not in rest
    _check_saved_and_resume(path, reference_5h)


def test_a_later_second_ctrl_c_leaves_at_once(tmp_path):
    """One frame from 0 to 7 h (tens of seconds of integration): Ctrl-C once it is past
    250 min, again 1.5 s later -- the run leaves mid-frame with status 130, and the file
    keeps its complete frame (frame 0) and reads back."""
    path = tmp_path / "left.h5"

    def send(pid):
        os.kill(pid, signal.SIGINT)
        time.sleep(1.5)
        os.kill(pid, signal.SIGINT)

    status, rest = _interrupt_child(path, send, ("--frame-interval", "7h", "--t-end", "7h",
                                                 "--log-interval", "1s"), at=250.0)
    assert status == 130, rest
    assert "left at once" in rest and "Traceback" not in rest
    with Trajectory(path) as traj:
        assert traj.n_frames == 1 and traj.checkpoint() is None


def test_a_second_interrupt_leaves_at_once_only_after_the_repeat_window(monkeypatch):
    """The handler itself, on a simulated clock: a repeat within REPEAT_WINDOW is the
    same interrupt; a later one (a person pressing Ctrl-C again) leaves at once."""
    notes = []
    handler = runs._Interrupts(notes.append, lambda: 1200.0)
    clock = [100.0]
    monkeypatch.setattr(runs._time, "monotonic", lambda: clock[0])
    handler._handle(signal.SIGINT, None)
    assert handler.pending and handler.signum == signal.SIGINT
    assert len(notes) == 1 and "finishing the current frame" in notes[0]
    clock[0] += 0.5 * runs.REPEAT_WINDOW
    handler._handle(signal.SIGINT, None)          # the process group's copy: ignored
    clock[0] += runs.REPEAT_WINDOW
    with pytest.raises(runs.RunInterrupted) as info:
        handler._handle(signal.SIGINT, None)
    assert info.value.immediate and info.value.exit_status == 130 and info.value.time == 1200.0
    assert isinstance(info.value, KeyboardInterrupt)
    assert runs.RunInterrupted(signal.SIGTERM, 0.0).exit_status == 143


class HandlerProbe:
    """A writer stand-in that records the SIGINT and SIGTERM handlers in force."""

    def __init__(self):
        self.n_frames = 0
        self.seen = []

    def write_frame(self, time, cells):
        self.seen.append((signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)))
        self.n_frames += 1

    def append_events(self, kind, rows):
        pass

    def write_checkpoint(self, time, arrays, attrs):
        pass


def test_signal_handlers_only_in_the_main_thread_and_restored():
    import threading

    before = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    main = HandlerProbe()
    Simulation(preset("paper"), seed=1).run(1200.0, frame_interval=600.0, writer=main,
                                           progress=False)
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    if before == (signal.default_int_handler, signal.SIG_DFL) and \
            threading.current_thread() is threading.main_thread():
        assert all(h[0] is not before[0] and h[1] is not before[1] for h in main.seen)
    other = HandlerProbe()
    thread = threading.Thread(target=lambda: Simulation(preset("paper"), seed=1).run(
        1200.0, frame_interval=600.0, writer=other, progress=False))
    thread.start()
    thread.join()
    assert len(other.seen) == 3 and all(h == before for h in other.seen)


def test_resume_extends_a_finished_run_bit_identically(tmp_path, reference):
    path = tmp_path / "short.h5"
    invoke(RUN + ["--t-end", "3h", "--out", str(path), "--quiet"])
    result = invoke(["run", "--resume", str(path)])
    assert "nothing to do" in result.stderr
    invoke(["run", "--resume", str(path), "--t-end", "4h", "--quiet"])
    assert_same_run(reference, path)


def test_resumed_file_keeps_the_stored_configuration(tmp_path):
    path = tmp_path / "cfg.h5"
    invoke(["run", "--t-end", "30min", "--frame-interval", "10min", "--set", "eta1=1.5e5",
            "--seed", "4", "--out", str(path), "--quiet"])
    invoke(["run", "--resume", str(path), "--t-end", "40min", "--quiet"])
    with Trajectory(path) as traj:
        assert traj.params.eta1 == 1.5e5 and traj.seed == 4
        np.testing.assert_array_equal(traj.times, [0.0, 600.0, 1200.0, 1800.0, 2400.0])
        assert "[params]" in traj.meta["config"]


class RecordingWriter:
    """Stands in for TrajectoryWriter: records what run() writes."""

    def __init__(self):
        self.n_frames = 0
        self.frames, self.checkpoints = [], []

    def write_frame(self, time, cells):
        self.frames.append(time)
        self.n_frames += 1

    def append_events(self, kind, rows):
        pass

    def write_checkpoint(self, time, arrays, attrs):
        self.checkpoints.append((time, attrs))


@pytest.mark.parametrize("options, expected", [
    ({}, [600.0 * k for k in range(1, 7)]),
    ({"checkpoint_every": 1500.0}, [1800.0, 3600.0]),
    ({"checkpoint_every": 1200.0}, [1200.0, 2400.0, 3600.0]),
    ({"checkpoint_every": 1200.0, "checkpoint_wall": 1e9}, [1200.0, 2400.0, 3600.0]),
    ({"checkpoint_wall": 1e-9}, [600.0 * k for k in range(1, 7)]),
    ({"checkpoint_wall": 1e9}, [3600.0]),
])
def test_checkpoint_schedule(options, expected):
    sim = Simulation(preset("paper"), seed=1)
    writer = RecordingWriter()
    sim.run(3600.0, frame_interval=600.0, writer=writer, progress=False, **options)
    assert writer.frames == [600.0 * k for k in range(7)]
    assert [t for t, _ in writer.checkpoints] == expected
    assert all(a["t_end"] == 3600.0 and a["frame_interval"] == 600.0
               for _, a in writer.checkpoints)


def test_frame_times_are_multiples_of_the_interval_from_zero():
    sim = Simulation(preset("paper"), seed=1)
    writer = RecordingWriter()
    sim.run(1000.0, frame_interval=300.0, writer=writer, progress=False)
    sim.run(1700.0, frame_interval=300.0, writer=writer, progress=False)
    assert writer.frames == [0.0, 300.0, 600.0, 900.0, 1000.0, 1200.0, 1500.0, 1700.0]


def test_progress_lines_when_not_a_terminal(capsys):
    sim = Simulation(preset("paper"), seed=1)
    sim.run(1800.0, frame_interval=600.0, progress=True, log_interval=0.0)
    lines = [line for line in capsys.readouterr().err.strip().splitlines()
             if line.startswith("run: t = ")]
    assert len(lines) == 3
    for line in lines:
        assert line.startswith("run: t = ") and "cells" in line and "steps/s" in line \
            and "ETA" in line
    assert "30.0/30.0 min (100%)" in lines[-1]
    sim = Simulation(preset("paper"), seed=1)
    sim.run(1800.0, frame_interval=600.0, progress=False)
    assert capsys.readouterr().err == ""
