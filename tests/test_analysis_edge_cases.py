"""`analyze` on runs without events: a short engine run and imported microscopy data."""

import json

import numpy as np
from click.testing import CliRunner

from verticalization import preset
from verticalization.abm.simulation import Simulation
from verticalization.cli.main import cli
from verticalization.io import TrajectoryWriter
from verticalization.io.formats import import_csv


def _analyze(path):
    result = CliRunner().invoke(cli, ["analyze", str(path), "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)  # warnings go to stderr


def test_analyze_a_run_without_reorientation_events(tmp_path):
    path = tmp_path / "short.h5"
    params = preset("paper")
    with TrajectoryWriter(path, params, 1) as writer:
        Simulation(params, seed=1).run(3000.0, frame_interval=600.0, writer=writer,
                                       progress=False)
    out = _analyze(path)
    assert out["n_events"] == 0 and out["onset_time_min"] is None


def test_analyze_imported_segmentation_detects_events_from_frames(tmp_path):
    # 4 time points, 6 cells; cell 5 stands up between the 2nd and 3rd.
    rng = np.random.default_rng(0)
    rows = ["time,id,x,y,z,nx,ny,nz,length"]
    xy = rng.uniform(-3, 3, (6, 2))
    for k, t in enumerate((0.0, 600.0, 1200.0, 1800.0)):
        for i in range(6):
            nz = 0.95 if (i == 5 and k >= 2) else 0.0
            nx = np.sqrt(1 - nz**2)
            rows.append(f"{t},{i},{xy[i, 0] * (1 + 0.05 * k)},{xy[i, 1]},0.77,{nx},0,{nz},1.5")
    csv = tmp_path / "cells.csv"
    csv.write_text("\n".join(rows) + "\n")
    path = tmp_path / "imported.h5"
    import_csv(csv, path)
    out = _analyze(path)
    assert out["n_events"] == 1


def test_trajectory_has_a_dataframe_view(tmp_path):
    import pytest

    pytest.importorskip("pandas")
    import verticalization

    path = tmp_path / "run.h5"
    params = preset("paper")
    with TrajectoryWriter(path, params, 1) as writer:
        Simulation(params, seed=1).run(3000.0, frame_interval=1500.0, writer=writer,
                                       progress=False)
    with verticalization.open(path) as traj:
        df = traj.to_dataframe()
        assert len(df) == sum(len(traj.frame(i)["id"]) for i in range(traj.n_frames))
