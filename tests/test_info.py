"""The run summary and ``verticalization info`` on a synthetic trajectory with known numbers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from verticalization import preset
from verticalization.analysis.summary import frame_summary, run_summary
from verticalization.cli.info import command as info_command
from verticalization.io import EVENT_COLUMNS, Trajectory, TrajectoryWriter

R = 0.8
HORIZONTAL = [1.0, 0.0, 0.0]
VERTICAL = [0.0, 0.0, 1.0]


def cells(rows):
    """Cells from (x, y, director, length) tuples; other fields are filler."""
    n = len(rows)
    return {
        "id": np.arange(n),
        "parent": np.full(n, -1),
        "position": np.array([[x, y, R] for x, y, _, _ in rows]).reshape(n, 3),
        "director": np.array([d for _, _, d, _ in rows], dtype=float).reshape(n, 3),
        "length": np.array([l for _, _, _, l in rows], dtype=float),
        "growth_rate": np.full(n, 1e-3),
        "birth_time": np.zeros(n),
        "force_inplane_sum": np.zeros(n),
        "contact_force": np.zeros((n, 3)),
        "contact_torque": np.zeros(n),
        "n_contacts": np.zeros(n, np.int32),
    }


def events(kind, n):
    return {name: np.zeros((n, *shape), dtype) for name, (shape, dtype)
            in EVENT_COLUMNS[kind].items()}


def stadium(length, nz=0.0):
    return 2 * R * length * math.sqrt(1 - nz * nz) + math.pi * R * R


@pytest.fixture
def run_file(tmp_path):
    """Four frames with known answers (R = 0.8 µm):

    0 (t = 0): one horizontal cell of length 2 at the origin;
    1 (10 min): a vertical cell at the centre and four horizontal cells 10 µm away;
    2 (20 min): no cells;
    3 (30 min): two vertical cells at x = ±10 µm, none near the colony centre.
    """
    path = tmp_path / "run.h5"
    far = [(10.0, 0.0, HORIZONTAL, 2.0), (-10.0, 0.0, HORIZONTAL, 2.0),
           (0.0, 10.0, HORIZONTAL, 2.0), (0.0, -10.0, HORIZONTAL, 2.0)]
    with TrajectoryWriter(path, preset("paper", radius=R), seed=123, meta={"why": "test"}) as w:
        w.write_frame(0.0, cells([(0.0, 0.0, HORIZONTAL, 2.0)]))
        w.append_events("divisions", events("divisions", 3))
        w.write_frame(600.0, cells([(0.0, 0.0, VERTICAL, 1.0), *far]))
        w.append_events("removals", events("removals", 1))
        w.append_events("reorientations", events("reorientations", 2))
        w.write_frame(1200.0, cells([]))
        w.write_frame(1800.0, cells([(10.0, 0.0, VERTICAL, 1.5), (-10.0, 0.0, [0, 0, -1], 1.5)]))
        w.write_checkpoint(1800.0, {"x": np.zeros(2)}, {"step": 9})
    return path


def test_run_summary_known_numbers(run_file):
    s = run_summary(run_file)
    assert s["n_frames"] == 4
    assert s["t_start_min"] == 0.0 and s["t_end_min"] == 30.0
    assert s["n_cells"] == 2 and s["n_vertical"] == 2
    assert (s["n_divisions"], s["n_removals"], s["n_reorientation_events"]) == (3, 1, 2)
    assert s["first_vertical_time_min"] == 10.0
    assert s["checkpoint_time_min"] == 30.0
    assert s["seed"] == 123 and s["params"]["radius"] == R
    frames = s["frames"]
    assert [f["time_min"] for f in frames] == [0.0, 10.0, 20.0, 30.0]
    assert [f["n_cells"] for f in frames] == [1, 5, 0, 2]
    assert [f["n_vertical"] for f in frames] == [0, 1, 0, 2]
    expected_radius = [math.sqrt(stadium(2.0) / math.pi),
                       math.sqrt((math.pi * R * R + 4 * stadium(2.0)) / math.pi),
                       0.0,
                       math.sqrt(2.0) * R]
    for f, r in zip(frames, expected_radius):
        assert f["basal_radius_um"] == pytest.approx(r, rel=5e-3)
    assert [f["core_vertical_fraction"] for f in frames] == [0.0, 1.0, None, None]
    json.dumps(s, allow_nan=False)  # JSON-safe


def test_summary_without_vertical_cells_and_frame_selection(tmp_path):
    path = tmp_path / "flat.h5"
    with TrajectoryWriter(path, preset("paper"), seed=0) as w:
        for k in range(5):
            w.write_frame(60.0 * k, cells([(0.0, 0.0, HORIZONTAL, 1.0 + 0.1 * k)]))
    with Trajectory(path) as traj:
        s = run_summary(traj, frame_indices=[0, -1])
    assert s["first_vertical_time_min"] is None
    assert s["checkpoint_time_min"] is None
    assert [f["index"] for f in s["frames"]] == [0, 4]
    empty = tmp_path / "empty.h5"
    TrajectoryWriter(empty, preset("paper"), seed=0).close()
    s = run_summary(empty)
    assert s["n_frames"] == 0 and s["t_end_min"] is None and s["n_cells"] == 0
    assert s["frames"] == []


def test_frame_summary_core_uses_the_colony_centre():
    # Colony centre at (5, 0): the vertical cell there is the core, horizontal ones are far.
    frame = cells([(5.0, 0.0, VERTICAL, 1.0), (-5.0, 0.0, HORIZONTAL, 1.0),
                   (15.0, 0.0, HORIZONTAL, 1.0)])
    s = frame_summary(frame, R)
    assert s["n_vertical"] == 1 and s["core_vertical_fraction"] == 1.0


def test_info_json_matches_run_summary(run_file):
    result = CliRunner().invoke(info_command, [str(run_file), "--json"])
    assert result.exit_code == 0, result.output
    expected = json.loads(json.dumps(run_summary(run_file)))
    assert json.loads(result.stdout) == {**expected, "imported": None}


def test_info_table(run_file):
    result = CliRunner().invoke(info_command, [str(run_file)])
    assert result.exit_code == 0, result.output
    out = result.stdout
    assert "3 divisions, 1 removals, 2 reorientations" in out
    assert "first vertical cell: 10.0 min" in out
    assert "basal radius" in out and len(out.splitlines()) == 5 + 2 + 4 + 1
    assert "core: the cells whose centre lies within half the basal radius" in out


def test_info_subsamples_long_runs(tmp_path):
    path = tmp_path / "long.h5"
    with TrajectoryWriter(path, preset("paper"), seed=0) as w:
        for k in range(40):
            w.write_frame(60.0 * k, cells([(0.0, 0.0, HORIZONTAL, 1.0)]))
    out = CliRunner().invoke(info_command, [str(path)]).stdout
    assert "(12 of 40 frames shown; --all lists every frame)" in out
    out = CliRunner().invoke(info_command, [str(path), "--all"]).stdout
    assert "frames shown" not in out and f"{39:>6}" in out


def test_info_errors_are_one_line_exit_2(tmp_path):
    from verticalization.cli.main import cli

    junk = tmp_path / "junk.h5"
    junk.write_text("not a trajectory\n")
    for path in (tmp_path / "missing.h5", junk):
        result = CliRunner().invoke(cli, ["info", str(path)])
        assert result.exit_code == 2
        assert result.stderr.startswith("error: ") and result.stderr.count("\n") == 1
        assert "Traceback" not in result.output


def test_core_vertical_column_is_consistent(tmp_path):
    """'-' whenever the core holds fewer than MIN_CORE_CELLS cells (one cell gave 0.00, an
    empty core '-'); a fraction with its cell count otherwise."""
    from verticalization.cli.info import MIN_CORE_CELLS

    path = tmp_path / "core.h5"
    grid = [(1.0 * i, 1.0 * j, VERTICAL if (i + j) % 2 else HORIZONTAL, 1.0)
            for i in range(-4, 5) for j in range(-4, 5)]
    with TrajectoryWriter(path, preset("paper"), seed=0) as w:
        w.write_frame(0.0, cells([(0.0, 0.0, HORIZONTAL, 1.0)]))
        w.write_frame(60.0, cells(grid))
    out = CliRunner().invoke(info_command, [str(path)]).stdout.splitlines()
    rows = [line.split() for line in out if line.strip()[:1].isdigit()]
    assert rows[0][-2:] == ["1", "-"]                 # one cell: not a core fraction
    s = run_summary(path)["frames"][1]
    assert s["n_core"] >= MIN_CORE_CELLS
    assert rows[1][-2:] == [str(s["n_core"]), f"{s['core_vertical_fraction']:.2f}"]


def test_imported_data_is_labelled_as_imported(tmp_path):
    from verticalization.io.formats import import_csv

    src = tmp_path / "seg.csv"
    src.write_text("t_min,x,y,z,nx,ny,nz,length\n0,0,0,0.8,1,0,0,2\n30,0,0,0.8,1,0,0,2.5\n")
    plain = import_csv(src, tmp_path / "plain.h5")
    out = CliRunner().invoke(info_command, [str(plain)]).stdout
    assert f"imported from {src} (segmentation CSV)" in out.splitlines()[0]
    assert "R = 0.8 µm (given at import)" in out
    for absent in ("l0", "doubling time", "seed", "contact law", "checkpoint"):
        assert absent not in out, absent
    given = import_csv(src, tmp_path / "given.h5", doubling_time=1800.0, l0=1.5)
    out = CliRunner().invoke(info_command, [str(given)]).stdout
    assert "R = 0.8 µm, doubling time 30 min, l0 = 1.5 µm (given at import)" in out
    data = json.loads(CliRunner().invoke(info_command, [str(given), "--json"]).stdout)
    assert data["seed"] is None
    assert data["imported"]["kind"] == "segmentation CSV"
    assert data["imported"]["given"] == {"radius": 0.8, "doubling_time": 1800.0, "l0": 1.5}


def test_original_program_import_is_labelled(tmp_path):
    from verticalization.io.formats import import_original

    src = tmp_path / "pack-line.txt"
    src.write_text("0.0 2\n0 0 1 1 0 0 2 1 1 0 0 0\n3 0 1 1 0 0 2 1 1 0 0 0\n"
                   "0.5 2\n0 0 1 1 0 0 2.5 1 1 0 0 0 1\n3.2 0 1 1 0 0 2.5 1 1 0 0 0 2\n")
    out = import_original(src, tmp_path / "orig.h5", radius=0.8, doubling_time=2100.0)
    text = CliRunner().invoke(info_command, [str(out)]).stdout
    assert f"imported from {src} (original program)" in text.splitlines()[0]
    assert "R = 0.8 µm, doubling time 35 min, division length 4.5 R" in text
    assert "seed" not in text and "contact law" not in text and "checkpoint" not in text
