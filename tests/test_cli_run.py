"""``verticalization run``: options, configuration precedence, progress output."""

from __future__ import annotations

import io

import numpy as np
from click.testing import CliRunner

from verticalization import preset
from verticalization.abm.simulation import Simulation
from verticalization.progress import Progress
from verticalization.cli.main import cli
from verticalization.io import Trajectory


def invoke(args):
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, (result.output, result.exception)
    return result


def test_all_classic_options_still_work(tmp_path):
    out = tmp_path / "run.h5"
    args = ["run", "--preset", "paper", "--l0", "1.2", "--t-end", "30min", "--frame-interval",
            "10min", "--seed", "3", "--contact-law", "exact", "--set", "eta1=1e5", "--out",
            str(out), "--quiet"]
    result = invoke(args)
    assert result.stderr == ""
    with Trajectory(out) as traj:
        assert traj.params == preset("paper", l0=1.2, contact_law="exact", eta1=1e5)
        assert traj.seed == 3
        np.testing.assert_array_equal(traj.times, [0.0, 600.0, 1200.0, 1800.0])
        assert traj.checkpoint()[0] == 1800.0
    assert CliRunner().invoke(cli, args).exit_code == 2
    invoke(args + ["--overwrite"])


def test_config_file_and_command_line_precedence(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('preset = "paper"\n[params]\nl0 = 1.4\neta1 = 1e5\n'
                   '[run]\nseed = 9\nt_end = "20min"\nframe_interval = "5min"\n')
    out = tmp_path / "run.h5"
    invoke(["run", "--config", str(cfg), "--l0", "1.1", "--t-end", "10min", "--out", str(out),
            "--quiet"])
    with Trajectory(out) as traj:
        assert traj.params.l0 == 1.1 and traj.params.eta1 == 1e5 and traj.seed == 9
        np.testing.assert_array_equal(traj.times, [0.0, 300.0, 600.0])


def test_status_lines_off_a_terminal(tmp_path):
    result = invoke(["run", "--t-end", "30min", "--frame-interval", "10min", "--log-interval",
                     "0s", "--out", str(tmp_path / "r.h5")])
    lines = result.stderr.strip().splitlines()
    status = [line for line in lines if line.startswith("run: t = ")]
    assert len(status) == 3 and "(100%)" in status[-1]
    assert lines[-1].startswith("{") and '"n_cells"' in lines[-1]


class FakeTerminal(io.StringIO):
    def isatty(self):
        return True


def test_live_bar_on_a_terminal():
    sim = Simulation(preset("paper"), seed=1)
    stream = FakeTerminal()
    bar = Progress(sim, 3600.0, None, stream=stream)
    assert bar.bar is not None
    sim.advance_to(1800.0)
    bar.update()
    sim.advance_to(3600.0)
    bar.update()
    bar.close()
    text = stream.getvalue()
    assert "min" in text and "cells" in text and "steps/s" in text and "ETA" in text
    assert "100%" in text


def test_max_cells_stops_at_the_first_frame_with_that_many(tmp_path):
    out = tmp_path / "capped.h5"
    result = invoke(["run", "--l0", "2", "--seed", "5", "--t-end", "10h", "--frame-interval",
                     "10min", "--max-cells", "20", "--out", str(out)])
    assert "max_cells = 20" in result.stderr
    with Trajectory(out) as traj:
        n = traj.n_cells
        assert n[-1] >= 20 and np.all(n[:-1] < 20)
        assert traj.checkpoint()[0] == traj.times[-1] < 10 * 3600.0
        assert traj.meta["run"]["max_cells"] == 20
    # Complete: resuming does nothing; an explicit --t-end goes past the cap.
    assert "nothing to do" in invoke(["run", "--resume", str(out)]).stderr
    end = float(traj.times[-1]) + 1200.0
    invoke(["run", "--resume", str(out), "--t-end", f"{end:g}s", "--quiet"])
    with Trajectory(out) as traj:
        assert traj.times[-1] == end
    bad = CliRunner().invoke(cli, ["run", "--max-cells", "0", "--out", str(tmp_path / "x.h5")])
    assert bad.exit_code == 2 and "--max-cells=0" in bad.stderr
