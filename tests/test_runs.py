"""The library API of runs (verticalization.runs): new runs, checkpoints, resuming,
the top-level names, and the code-compat preset in physical units."""

from __future__ import annotations

import hashlib
import inspect
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

import verticalization
from verticalization import ConfigError, TrajectoryError, preset, runs
from verticalization.cli.main import cli
from verticalization.config import resolve
from verticalization.io import Trajectory
from verticalization.params import growth_rate_from_doubling_time


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_contract_signatures():
    """The two functions other code is written against keep these signatures."""
    sig = inspect.signature(runs.run_config)
    assert list(sig.parameters) == ["cfg", "overwrite", "progress", "meta"]
    assert all(sig.parameters[k].kind is inspect.Parameter.KEYWORD_ONLY
               for k in ("overwrite", "progress", "meta"))
    sig = inspect.signature(runs.resume)
    assert list(sig.parameters) == ["path", "t_end", "frame_interval", "checkpoint_every",
                                    "checkpoint_wall", "log_interval", "progress"]
    assert all(p.default is None for name, p in sig.parameters.items() if name != "path")


def test_top_level_names():
    assert verticalization.Simulation.__name__ == "Simulation"
    assert verticalization.run is runs.run and verticalization.resume is runs.resume
    assert set(verticalization.PRESETS) == {"paper", "paper-3d", "code-compat"}
    assert verticalization.VERTICAL_NZ == 0.5
    assert {"Simulation", "run", "resume", "preset"} <= set(dir(verticalization))


def test_run_config_then_resume_is_the_uninterrupted_run(tmp_path):
    cfg = resolve(preset="paper", l0=2.0, run={"seed": 5, "t_end": 7200.0,
                                               "frame_interval": 1200.0,
                                               "out": str(tmp_path / "a.h5")})
    path = runs.run_config(cfg, progress=False, meta={"sweep": "point 3"})
    assert path == tmp_path / "a.h5"
    short = cfg.__class__(**{**cfg.__dict__, "t_end": 3600.0, "out": str(tmp_path / "b.h5")})
    runs.run_config(short, progress=False)
    assert runs.resume(tmp_path / "b.h5", t_end=7200.0, progress=False) == tmp_path / "b.h5"
    with Trajectory(tmp_path / "a.h5") as a, Trajectory(tmp_path / "b.h5") as b:
        assert a.meta["sweep"] == "point 3" and "[params]" in a.meta["config"]
        np.testing.assert_array_equal(a.times, b.times)
        for fa, fb in zip(a, b):
            for name in fa:
                assert np.array_equal(fa[name], fb[name]), name
    with pytest.raises(ConfigError, match="already exists"):
        runs.run_config(cfg, progress=False)


def test_resume_of_a_complete_run_leaves_it_untouched(tmp_path, capsys):
    traj = verticalization.run("paper", t_end="20min", frame_interval="10min",
                               out=str(tmp_path / "c.h5"), progress=False)
    with traj:
        assert len(traj) == 3 and traj.checkpoint()[0] == 1200.0
    before = digest(tmp_path / "c.h5")
    runs.resume(tmp_path / "c.h5")
    assert digest(tmp_path / "c.h5") == before
    assert "nothing to do" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="not after the checkpoint"):
        runs.resume(tmp_path / "c.h5", t_end=600.0, progress=False)
    assert digest(tmp_path / "c.h5") == before


def test_resume_without_a_checkpoint(tmp_path):
    from verticalization.io import TrajectoryWriter

    path = tmp_path / "nock.h5"
    sim = verticalization.Simulation(preset("paper"), seed=1)
    with TrajectoryWriter(path, sim.params, 1) as writer:
        writer.write_frame(0.0, sim.cells())
    with pytest.raises(TrajectoryError, match="holds no checkpoint"):
        runs.resume(path)
    with pytest.raises(TrajectoryError, match="holds no checkpoint"):
        runs.read_checkpoint(path)


def test_read_checkpoint_knows_the_plan(tmp_path):
    cfg = resolve(run={"t_end": 1800.0, "frame_interval": 900.0, "max_cells": 50,
                       "checkpoint_every": 1800.0, "out": str(tmp_path / "p.h5")})
    runs.run_config(cfg, progress=False)
    ckpt = runs.read_checkpoint(tmp_path / "p.h5")
    assert (ckpt.time, ckpt.t_end, ckpt.frame_interval, ckpt.max_cells) == \
        (1800.0, 1800.0, 900.0, 50)
    assert ckpt.params == cfg.params and ckpt.seed == cfg.seed and ckpt.n_frames == 3
    assert ckpt.simulation().time == 1800.0
    other = ckpt.simulation(integrator="rkc-ms")   # the same state, another stepper
    assert other.params.integrator == "rkc-ms" and other.time == 1800.0
    assert np.array_equal(other.pos[:other.n_cells], ckpt.simulation().pos[:other.n_cells])


def test_checkpoint_every_is_a_simulated_duration_everywhere(tmp_path):
    """The same 25 min means the same schedule in the config, the CLI and the library."""
    out = tmp_path / "e.h5"
    CliRunner().invoke(cli, ["run", "--t-end", "1h", "--frame-interval", "10min",
                             "--checkpoint-every", "25min", "--out", str(out), "--quiet"])
    with Trajectory(out) as traj:
        assert traj.meta["run"]["checkpoint_every"] == 1500.0
    plan = runs.RunPlan(3600.0, 600.0, checkpoint_every=1500.0)
    assert plan.frame_times(0.0) == [600.0 * k for k in range(1, 7)]
    with pytest.raises(ConfigError, match="checkpoint_every=-1"):
        runs.RunPlan(3600.0, 600.0, checkpoint_every=-1.0)
    with pytest.raises(ConfigError, match="max_cells=0"):
        runs.RunPlan(3600.0, 600.0, max_cells=0)


def test_run_accepts_a_modelparams_and_checks_its_arguments(tmp_path):
    params = preset("paper", l0=1.5)
    with verticalization.run(params, t_end=600.0, frame_interval=600.0, seed=2,
                             out=tmp_path / "m.h5", progress=False) as traj:
        assert traj.params == params and traj.seed == 2 and len(traj) == 2
    with pytest.raises(ConfigError, match="need a preset name"):
        verticalization.run(params, eta1=1e5, out=tmp_path / "x.h5")
    with pytest.raises(ConfigError, match="t_end"):
        verticalization.run("paper", t_end="6", out=tmp_path / "x.h5")
    assert not (tmp_path / "x.h5").exists()


def test_trajectory_len_indexing_and_iteration(tmp_path):
    with verticalization.run("paper", t_end="30min", frame_interval="10min",
                             out=tmp_path / "t.h5", progress=False) as traj:
        assert len(traj) == 4
        for i in (0, 2, -1, -4):
            assert np.array_equal(traj[i]["position"], traj.frame(i)["position"])
        assert [len(c["id"]) for c in traj] == list(traj.n_cells)
        assert len(traj[1:3]) == 2 and len(traj[::-1]) == 4
        with pytest.raises(IndexError):
            traj[4]
        with pytest.raises(TypeError):
            traj["position"]


# --- code-compat in physical units ---------------------------------------------------------
def test_code_compat_is_the_programs_ratios_in_physical_units():
    R, td = 0.8, 35 * 60.0
    p = preset("code-compat")
    l0 = 1.25 * R
    alpha = growth_rate_from_doubling_time(td, R, l0)
    e0 = 450.0 / (2 - 2 * 0.49**2)
    assert p.radius == R and p.l0 == pytest.approx(l0) and p.founder_l == pytest.approx(2 * R)
    assert p.division_length == pytest.approx(4.5 * R)
    assert p.mean_growth_rate == pytest.approx(alpha) and p.doubling_time == td
    assert (p.E0, p.E_cyl, p.E_sph) == pytest.approx((e0, e0, 100 * e0))
    assert (p.sigma_cyl, p.sigma_sph) == pytest.approx((0.1 * e0 * R, 0.1 * e0 * R))
    assert (p.eta1, p.eta0) == pytest.approx((0.1 * e0 / alpha, 0.001 * e0 / alpha))
    assert p.growth_noise == 0.2
    # R and the doubling time are settable; everything scales with them.
    q = preset("code-compat", radius=1.0, doubling_time=600.0, division_length=5.0)
    a2 = growth_rate_from_doubling_time(600.0, 1.0, 1.5)
    assert q.l0 == 1.5 and q.founder_l == 2.0 and q.mean_growth_rate == pytest.approx(a2)
    assert q.eta1 == pytest.approx(0.1 * e0 / a2) and q.sigma_cyl == pytest.approx(0.1 * e0)
    with pytest.raises(ConfigError, match="division_length=1.5"):
        preset("code-compat", division_length=1.5)


def test_a_30_min_code_compat_run_is_quick_and_info_tells_its_doubling_time(tmp_path):
    """In the program's reduced units (growth rate 1/s) the same command asked for 1,800
    of its time units, about 2,000 doubling times, and effectively hung; now 30 min are
    30 min: with RKF45 about 2,500 steps (under a second each, limited by the stiff cap
    modulus 100 E0), with the preset's RKC 42, and a fraction of a second of
    integration.  The step count is the machine-independent measure; the wall time
    excludes compilation (a short run of the same preset compiles the kernels first)."""
    from verticalization.abm.simulation import Simulation

    Simulation(preset("code-compat"), seed=1).advance_to(60.0)
    out = tmp_path / "cc.h5"
    result = CliRunner().invoke(cli, ["run", "--preset", "code-compat", "--t-end", "30min",
                                      "--out", str(out), "--log-interval", "1h"])
    assert result.exit_code == 0, result.output
    stats = json.loads(result.stderr.strip().splitlines()[-1])
    # RKC: 42 steps (RKF45 about 2,500)
    assert stats["steps"] < 1_000 and stats["wall_time"] < 20.0, stats
    with Trajectory(out) as traj:
        assert traj.times[-1] == 1800.0 and 1 <= traj.n_cells[-1] <= 4
    info = CliRunner().invoke(cli, ["info", str(out)])
    assert "R = 0.8 µm, l0 = 1 µm, doubling time 35 min" in info.output
    # A set growth rate overrides the doubling time, and info says so.
    from verticalization.params import doubling_time_of

    p = preset("code-compat", growth_rate=2 * preset("code-compat").mean_growth_rate)
    assert doubling_time_of(p) == pytest.approx(17.5 * 60.0)
    assert math.isclose(doubling_time_of(p.to_dict()), doubling_time_of(p))


def test_params_says_what_the_preset_is():
    out = CliRunner().invoke(cli, ["params", "--preset", "code-compat", "--set",
                                   "doubling_time=20min"]).output
    assert "published C++ program" in out and "physical units for R = 0.8 µm" in " ".join(
        line.lstrip("# ") for line in out.splitlines())
    assert "doubling time 20 min" in out
    assert "quasi-3D" in CliRunner().invoke(cli, ["params"]).output
