"""Parameter sweeps: sweep files, the directory layout, local Dask execution, resuming a
killed sweep bit-identically, failures isolated, ``sweep status`` and ``analyze DIR``."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner

import verticalization
from verticalization import ConfigError
from verticalization.cli.main import cli
from verticalization.io import Trajectory
from verticalization.sweeps import load_sweep, parse_sweep, sweep_status
from verticalization.sweeps.layout import read_point, write_point

from test_resume import assert_same_run  # frames, events and checkpoints, bit for bit

pytest.importorskip("distributed")

SWEEP = """\
preset = "paper"
[run]
t_end = "3h"
frame_interval = "10min"
[grid]
l0 = [1.0, 2.0]
seed = [1, 2]
[[points]]
l0 = -1.0
seed = 1
"""


def invoke(args, code=0):
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == code, (result.output, result.exception)
    return result


# --- sweep files --------------------------------------------------------------------------
def test_grid_points_ranges_and_names():
    spec = parse_sweep({"preset": "paper", "run": {"t_end": "3h"},
                        "grid": {"l0": [0.8, 1], "seed": "1..3", "t_end": ["2h"]},
                        "points": [{"l0": 2.5, "seed": 7}]})
    names = [n for n, _ in spec.points]
    assert len(names) == 7 and names[0] == "l0=0.8_seed=1_t_end=2h" and names[-1] == \
        "l0=2.5_seed=7"
    assert spec.points[5][1] == {"l0": 1, "seed": 3, "t_end": "2h"}
    cfg = spec.resolve(spec.points[0][1], "x.h5")
    assert (cfg.params.l0, cfg.seed, cfg.t_end, cfg.out) == (0.8, 1, 7200.0, "x.h5")
    # a value a parameter does not allow fails only when that point is resolved
    bad = parse_sweep({"grid": {"l0": [-1.0, 1.0]}})
    with pytest.raises(ConfigError, match="l0=-1.0 is out of range"):
        bad.resolve(bad.points[0][1], "x.h5")


@pytest.mark.parametrize("data, match", [
    ({"grid": {"l00": [1.0]}}, "unknown parameter 'l00'.*did you mean 'l0'"),
    ({"grid": {"seed": "3..1"}}, "empty range"),
    ({"grid": {"l0": []}}, "empty list"),
    ({"grid": {"out": ["a.h5"]}}, "out cannot vary"),
    ({"run": {"out": "a.h5"}}, r"\[run\] out is not used in a sweep"),
    ({"slurm": {"partiton": "x"}}, "did you mean 'partition'"),
    ({"gird": {}}, "did you mean 'grid'"),
    ({"grid": {"l0": [1, 1.0000000001]}, "points": [{"l0": 1.0}]}, None),
])
def test_bad_sweep_files_are_one_clear_line(data, match):
    if match is None:  # 1 and 1.0 name the same directory and are the same point: kept once
        assert [n for n, _ in parse_sweep(data).points] == ["l0=1", "l0=1.0000000001"]
        return
    with pytest.raises(ConfigError, match=match):
        parse_sweep(data)


def test_sweep_file_errors_from_the_command_line(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[grid]\nl0 = [1.0]\neta9 = [1]\n")
    result = invoke(["sweep", str(path), "--out", str(tmp_path / "out")], code=2)
    assert result.output.startswith("error: ") and "unknown parameter 'eta9'" in result.output
    assert not (tmp_path / "out").exists()
    result = invoke(["sweep", "status", str(tmp_path)], code=2)
    assert "not a sweep directory" in result.output


# --- a local sweep --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    (root / "s.toml").write_text(SWEEP)
    out = root / "out"
    result = invoke(["sweep", str(root / "s.toml"), "--out", str(out), "--workers", "2",
                     "--log-interval", "0s"], code=1)
    return root, out, result


def test_local_sweep_completes_and_isolates_the_invalid_point(local_sweep):
    root, out, result = local_sweep
    assert "failed: l0=-1_seed=1: l0=-1.0 is out of range: allowed 0 < l0" in result.output
    assert "4 done, 1 failed" in result.output
    manifest = json.loads((out / "manifest.json").read_text())
    assert [p["name"] for p in manifest["points"]] == [
        "l0=1_seed=1", "l0=1_seed=2", "l0=2_seed=1", "l0=2_seed=2", "l0=-1_seed=1"]
    assert manifest["sweep_files"] == [SWEEP]
    for name in ("l0=1_seed=2", "l0=2_seed=1"):
        rec = read_point(out / name)
        assert rec["status"] == "done" and rec["error"] is None and rec["wall_time"] > 0
        assert rec["version"] == verticalization.__version__
        assert rec["resolved"]["params"]["l0"] == float(name[3]) and \
            rec["resolved"]["run"]["seed"] == int(name[-1])
        with Trajectory(out / name / "run.h5") as traj:
            assert traj.params.l0 == float(name[3]) and traj.seed == int(name[-1])
            assert traj.times[-1] == 3 * 3600.0 and traj.n_frames == 19
    log = (out / "sweep.log").read_text()
    assert "l0=-1_seed=1 failed" in log and "4/5 done" in log
    # status, as JSON with the keys of the issue
    status = json.loads(invoke(["sweep", "status", str(out), "--json"]).output)
    assert status["counts"] == {"done": 4, "running": 0, "pending": 0, "failed": 1}
    bad = [p for p in status["points"] if p["status"] == "failed"]
    assert len(bad) == 1 and bad[0]["params"] == {"l0": -1.0, "seed": 1}
    assert "l0=-1.0 is out of range" in bad[0]["error"] and bad[0]["path"] is None
    for p in status["points"]:
        assert set(p) >= {"params", "status", "path", "error", "wall_time"}
    text = invoke(["sweep", "status", str(out)]).output
    assert "4 done, 0 running, 0 pending, 1 failed" in text


def test_analyze_groups_a_sweep_directory_by_l0(local_sweep):
    _, out, _ = local_sweep
    report = json.loads(invoke(["analyze", str(out), "--json"]).stdout)  # warnings go to stderr
    assert [g["l0_um"] for g in report["groups"]] == [1.0, 2.0]
    assert [g["n_runs"] for g in report["groups"]] == [2, 2]
    assert sorted(report["groups"][1]["seeds"]) == [1, 2]


def test_rerun_skips_finished_points_and_python_api_returns_a_table(local_sweep):
    root, out, _ = local_sweep
    before = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in out.glob("*/run.h5")}
    table = verticalization.sweep(root / "s.toml", out, progress=False)
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in out.glob("*/run.h5")} == before
    assert list(table["point"])[:2] == ["l0=1_seed=1", "l0=1_seed=2"]
    assert list(table["status"]) == ["done"] * 4 + ["failed"]
    assert (table["t_end"].iloc[:4] == 3 * 3600.0).all()
    assert (table["n_cells"].iloc[:4] > 1).all() and table["error"].iloc[4].startswith("l0=")


# --- killed and resumed -------------------------------------------------------------------
KILL_SWEEP = """\
preset = "paper"
[params]
atol = 1e-6  # slower steps: the slow point must outlast the fast one by seconds
[run]
frame_interval = "10min"
[[points]]
l0 = 2.0
seed = 1
t_end = "3h"
[[points]]
l0 = 1.0
seed = 3
t_end = "4.5h"
"""
FAST, SLOW = "l0=2_seed=1_t_end=3h", "l0=1_seed=3_t_end=4.5h"


def test_sigkill_mid_sweep_then_rerun_is_bit_identical(tmp_path):
    spec = tmp_path / "kill.toml"
    spec.write_text(KILL_SWEEP)
    killed, reference = tmp_path / "killed", tmp_path / "reference"
    cmd = [sys.executable, "-c", "from verticalization.cli.main import main; main()", "sweep",
           str(spec), "--workers", "2", "--quiet"]
    child = subprocess.Popen(cmd + ["--out", str(killed)], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        seen = None
        while time.monotonic() < deadline:
            fast, slow = read_point(killed / FAST) or {}, read_point(killed / SLOW) or {}
            if fast.get("status") == "done" and (killed / SLOW / "run.h5").exists():
                seen = seen or time.monotonic()
                if time.monotonic() - seen > 1.5:  # frames and checkpoints of SLOW written
                    break
            if slow.get("status") == "done":
                pytest.fail("the slow point ended before the sweep could be killed")
            time.sleep(0.05)
        else:
            pytest.fail("the sweep did not get going within 2 minutes")
        os.killpg(child.pid, signal.SIGKILL)  # the driver, its scheduler and its workers
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
            child.wait()
    assert read_point(killed / SLOW)["status"] == "running"
    # SIGKILL is delivered at once, but on a loaded machine a killed worker takes a moment
    # to die (and then to be reaped): wait for it, as a person rerunning the sweep would
    from verticalization.sweeps.locks import worker_alive

    rec, deadline = read_point(killed / SLOW), time.monotonic() + 60
    while worker_alive(rec, killed / SLOW) and time.monotonic() < deadline:
        time.sleep(0.1)
    status = sweep_status(killed)
    assert status["counts"]["done"] == 1 and status["counts"]["pending"] == 1
    assert [p["interrupted"] for p in status["points"]] == [False, True]
    fast_file = killed / FAST / "run.h5"
    fast_bytes, fast_mtime = fast_file.read_bytes(), fast_file.stat().st_mtime_ns
    # rerun the same command: the finished point is untouched, the killed one resumes
    subprocess.run(cmd + ["--out", str(killed)], check=True, timeout=300)
    assert fast_file.read_bytes() == fast_bytes and fast_file.stat().st_mtime_ns == fast_mtime
    assert read_point(killed / SLOW)["action"] == "resumed"
    # ... and both equal the runs of a sweep that was never interrupted
    subprocess.run(cmd + ["--out", str(reference)], check=True, timeout=300)
    for name in (FAST, SLOW):
        assert read_point(reference / name)["status"] == "done"
        assert_same_run(reference / name / "run.h5", killed / name / "run.h5")


def test_failed_points_are_retried_only_when_asked(tmp_path):
    spec = {"run": {"t_end": "1h"}, "grid": {"l0": [2.0], "eta1": ["fast", 2e5]}}
    table = verticalization.sweep(spec, tmp_path, progress=False)
    assert list(table["status"]) == ["failed", "done"]
    assert "eta1" in table["error"][0] and "fast" in table["error"][0]
    # a point that failed while running (here: its record says so) is skipped on a rerun...
    done = tmp_path / "eta1=200000_l0=2"
    rec = read_point(done)
    (done / "point.json").write_text(json.dumps({**rec, "status": "failed",
                                                 "error": "RuntimeError: planted"}))
    mtime = (done / "run.h5").stat().st_mtime_ns
    table = verticalization.sweep(spec, tmp_path, progress=False)
    assert list(table["status"]) == ["failed", "failed"] and table["error"][1] == \
        "RuntimeError: planted"
    # ... and run again (resumed: already complete, so left as it was) with retry_failed
    table = verticalization.sweep(spec, tmp_path, progress=False, retry_failed=True)
    assert list(table["status"]) == ["failed", "done"]
    assert (done / "run.h5").stat().st_mtime_ns == mtime
    assert read_point(done)["action"] == "resumed"


def test_an_existing_scheduler_address(tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        table = verticalization.sweep({"run": {"t_end": "1h"}, "grid": {"l0": [2.0]}},
                                      tmp_path, scheduler=cluster.scheduler_address,
                                      progress=False)
    assert list(table["status"]) == ["done"] and table["t_end"][0] == 3600.0


def test_a_point_running_in_another_live_process_is_not_started_twice(tmp_path):
    import socket

    spec = {"run": {"t_end": "1h"}, "grid": {"l0": [2.0]}}
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        point = tmp_path / "l0=2"
        point.mkdir()
        (point / "point.json").write_text(json.dumps({
            "name": "l0=2", "status": "running", "host": socket.gethostname(),
            "pid": other.pid}))
        table = verticalization.sweep(spec, tmp_path, progress=False)
        assert list(table["status"]) == ["running"] and not (point / "run.h5").exists()
        assert "is being run by the worker" in (tmp_path / "sweep.log").read_text()
        path = tmp_path / "s.toml"
        path.write_text('[run]\nt_end = "1h"\n[grid]\nl0 = [2.0]\n')
        result = invoke(["sweep", str(path), "--out", str(tmp_path), "--quiet"])
        assert "0 done, 0 failed, 0 pending, 1 running in another process" in result.output
    finally:
        other.kill()
        other.wait()
    # its process gone, the point was interrupted: the next sweep runs it
    assert sweep_status(tmp_path)["points"][0]["interrupted"]
    table = verticalization.sweep(spec, tmp_path, progress=False)
    assert list(table["status"]) == ["done"]


def test_a_finished_point_of_other_parameters_is_reported_failed(tmp_path):
    spec = {"run": {"t_end": "1h"}, "grid": {"l0": [2.0]}}
    assert list(verticalization.sweep(spec, tmp_path, progress=False)["status"]) == ["done"]
    run = tmp_path / "l0=2" / "run.h5"
    before = (run.stat().st_mtime_ns, run.read_bytes())
    # the sweep file changed under the same point names: the old run is kept, untouched,
    # and the point is reported failed (status, table, exit code), not done
    changed = {**spec, "params": {"doubling_time": 2400.0}}
    table = verticalization.sweep(changed, tmp_path, progress=False)
    assert list(table["status"]) == ["failed"]
    assert "finished run of other parameters" in table["error"][0]
    assert sweep_status(tmp_path)["counts"]["failed"] == 1
    assert (run.stat().st_mtime_ns, run.read_bytes()) == before
    path = tmp_path / "changed.toml"
    path.write_text('[params]\ndoubling_time = 2400.0\n[run]\nt_end = "1h"\n'
                    '[grid]\nl0 = [2.0]\n')
    result = invoke(["sweep", str(path), "--out", str(tmp_path), "--quiet"], code=1)
    assert "failed: l0=2: " in result.output and "other parameters" in result.output
    # with --retry-failed the run is checked again, and still refused
    result = invoke(["sweep", str(path), "--out", str(tmp_path), "--quiet", "--retry-failed"],
                    code=1)
    assert "another parameter set" in result.output
    assert (run.stat().st_mtime_ns, run.read_bytes()) == before


def test_a_finished_point_stays_done_when_the_package_grows_a_parameter(tmp_path):
    """A record written by a version without a parameter that has since been added (with a
    default that keeps the old model) still matches its point; a real change does not."""
    spec = {"run": {"t_end": "20min"}, "grid": {"l0": [2.0]}}
    verticalization.sweep(spec, tmp_path, progress=False)
    d = tmp_path / "l0=2"
    rec = read_point(d)
    for key in ("substrate", "substrate_radius", "substrate_side"):
        rec["resolved"]["params"].pop(key)
    (d / "point.json").write_text(json.dumps(rec))
    mtime = (d / "run.h5").stat().st_mtime_ns
    table = verticalization.sweep(spec, tmp_path, progress=False)
    assert list(table["status"]) == ["done"]
    assert (d / "run.h5").stat().st_mtime_ns == mtime
    rec["resolved"]["params"]["eta1"] = 1e5
    (d / "point.json").write_text(json.dumps(rec))
    table = verticalization.sweep(spec, tmp_path, progress=False)
    assert list(table["status"]) == ["failed"] and "other parameters" in table["error"][0]


def test_the_eta_weighs_each_point_left_by_its_own_configuration(tmp_path):
    """Planted wall times: the points differing only in the seed cost alike, a stiffer
    stepper does not.  Three cheap points done (100, 110 s; 105 s from an earlier
    session) and one expensive (700 s); left 2 cheap and 3 expensive on 2 workers:
    (2 x 105 + 3 x 700) / 2 s.  A configuration with nothing finished takes the mean of
    all (the earlier estimator's one mean of everything said (5 x 253.75) / 2 s)."""
    from verticalization.sweeps.execute import _configuration, _Progress

    assert _configuration("integrator=rkc_seed=12") == "integrator=rkc"
    assert _configuration("seed=3_x=2") == "_x=2" == _configuration("seed=4_x=2")
    assert _configuration("l0=2_seed=1_x=1") == _configuration("l0=2_seed=2_x=1") != \
        _configuration("l0=3_seed=1_x=1")
    counts = {"done": 4, "running": 2, "pending": 3, "failed": 0}
    report = _Progress(9, counts, tmp_path / "sweep.log", False, 2)
    assert math.isnan(report.eta())
    for name, wall in (("integrator=rkc_seed=1", 100.0), ("integrator=rkc_seed=2", 110.0),
                       ("integrator=rkf45_seed=1", 700.0)):
        report.finished(name, {"status": "done", "wall_time": wall, "action": "started"})
    report.finished("integrator=rkc_seed=7", {"status": "done", "wall_time": 3.0,
                                              "action": "resumed"})  # only a tail
    for name, status, wall in (("integrator=rkc_seed=3", "done", 105.0),
                               ("integrator=rkc_seed=6", "failed", 1e4),
                               ("integrator=rkc_seed=4", "done", 1e4),
                               ("integrator=rkc_seed=8", "done", None),
                               ("integrator=rkc_seed=9", "done", "fast")):
        (tmp_path / name).mkdir()
        write_point(tmp_path / name, status=status, wall_time=wall)
    (tmp_path / "slurm-logs").mkdir()
    (tmp_path / "integrator=rkc_seed=10").mkdir()
    (tmp_path / "integrator=rkc_seed=10" / "point.json").write_text("{not json")
    (tmp_path / "sweep.log").write_text("")
    report.earlier(tmp_path, {"integrator=rkc_seed=4"})  # seed 4: left to run again
    report.left = [f"integrator=rkc_seed={k}" for k in (4, 5)] + \
        [f"integrator=rkf45_seed={k}" for k in (2, 3, 4)]
    assert report.eta() == pytest.approx((2 * 105.0 + 3 * 700.0) / 2)
    report.left[0] = "integrator=rkc-mr_seed=1"
    assert report.eta() == pytest.approx((105.0 + 253.75 + 3 * 700.0) / 2)
    # The tail: one expensive point left on 2 workers takes its own time, not half of it.
    counts.update(running=1, pending=0)
    report.left = ["integrator=rkf45_seed=9"]
    assert report.eta() == pytest.approx(700.0)
    counts.update(running=0, pending=0)
    assert report.eta() == 0.0
