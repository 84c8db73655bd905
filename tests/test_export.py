"""Exporters: GSD (OVITO), VTKHDF (ParaView), CSV and Parquet (pandas, MATLAB), the
pandas view; each read back with the format's own reader."""

from __future__ import annotations

import csv
import json
import sys

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from verticalization import ConfigError, preset
from verticalization.abm.simulation import Simulation
from verticalization.cli.main import cli
from verticalization.io import Trajectory, TrajectoryWriter
from verticalization.io.formats import (
    COLUMN_UNITS,
    COLUMNS,
    cell_table,
    director_quaternion,
    export,
    to_dataframe,
)
from verticalization.io.formats._source import atomic_output


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("export") / "run.h5"
    sim = Simulation(preset("paper", l0=2.0), seed=3)
    with TrajectoryWriter(path, sim.params, 3) as w:
        sim.run(3 * 3600.0, frame_interval=1800.0, writer=w, progress=False)
    return path


def frames_of(path):
    with Trajectory(path) as traj:
        return traj.times, [traj.frame(k) for k in range(traj.n_frames)], traj.params


def rotate(q, v):
    """Rotate v (3,) by the unit quaternion q = (w, x, y, z)."""
    w, u = q[0], np.asarray(q[1:])
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def test_director_quaternion_rotates_z_onto_the_axis():
    rng = np.random.default_rng(1)
    n = rng.normal(size=(50, 3))
    n = np.concatenate([n, [[0, 0, 1.0], [0, 0, -1.0], [1.0, 0, 0], [0, -1.0, 1e-17]]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    q = director_quaternion(n)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)
    for qi, ni in zip(q, n):
        got = rotate(qi, np.array([0.0, 0.0, 1.0]))
        assert np.allclose(got, ni, atol=1e-12) or np.allclose(got, -ni, atol=1e-12)


def test_cell_table_matches_the_frames(run):
    times, frames, _ = frames_of(run)
    table = cell_table(run)
    assert tuple(table) == COLUMNS == tuple(COLUMN_UNITS)
    counts = [len(f["id"]) for f in frames]
    assert len(table["id"]) == sum(counts)
    k = len(frames) - 1
    sel = table["frame"] == k
    np.testing.assert_array_equal(table["x"][sel], frames[k]["position"][:, 0])
    np.testing.assert_array_equal(table["contact_force_z"][sel], frames[k]["contact_force"][:, 2])
    np.testing.assert_array_equal(table["time"][sel], times[k])
    np.testing.assert_array_equal(table["vertical"][sel],
                                  np.abs(frames[k]["director"][:, 2]) > 0.5)
    last = cell_table(run, frames=-1)
    np.testing.assert_array_equal(last["id"], frames[-1]["id"])


def test_csv_round_trip_is_exact(run, tmp_path):
    out = export(run, tmp_path / "cells.csv")
    times, frames, _ = frames_of(run)
    with open(out, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == list(COLUMNS)
    assert len(rows) == sum(len(f["id"]) for f in frames)
    table = cell_table(run)
    for name in COLUMNS:
        values = np.array([float(r[name]) for r in rows])
        np.testing.assert_array_equal(values, table[name].astype(float))


def test_csv_reads_into_pandas(run, tmp_path):
    pd = pytest.importorskip("pandas")
    out = export(run, tmp_path / "cells.csv")
    df = pd.read_csv(out)
    view = to_dataframe(run)
    assert list(df.columns) == list(view.columns)
    pd.testing.assert_frame_equal(df.drop(columns="vertical"), view.drop(columns="vertical"),
                                  check_dtype=False)
    assert (df["vertical"].astype(bool) == view["vertical"]).all()
    assert view.attrs["units"]["x"] == "um" and view.attrs["radius"] == 0.8
    counts = [len(f["id"]) for f in frames_of(run)[1]]
    assert view.groupby("frame").size().tolist() == [c for c in counts if c]


def test_parquet_round_trip(run, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    out = export(run, tmp_path / "cells.parquet")
    table = pq.read_table(out)
    ref = cell_table(run)
    assert table.column_names == list(COLUMNS)
    for name in COLUMNS:
        got = table.column(name).to_numpy()
        np.testing.assert_array_equal(got, ref[name].astype(bool) if name == "vertical"
                                      else ref[name])
    assert table.schema.field("length").metadata[b"unit"] == b"um"
    meta = table.schema.metadata
    with Trajectory(run) as traj:
        assert json.loads(meta[b"verticalization.params"]) == traj.params_dict
    assert table.schema.field("id").type == "int64"


def test_gsd_round_trip(run, tmp_path):
    hoomd = pytest.importorskip("gsd.hoomd")
    out = export(run, tmp_path / "run.gsd", frames=slice(1, None))
    times, frames, params = frames_of(run)
    with hoomd.open(str(out), "r") as f:
        assert len(f) == len(frames) - 1
        for k, snap in enumerate(f, start=1):
            cells = frames[k]
            n = len(cells["id"])
            assert snap.particles.N == n and snap.configuration.step == k
            assert list(snap.particles.types) == ["horizontal", "vertical"]
            np.testing.assert_array_equal(snap.particles.typeid,
                                          np.abs(cells["director"][:, 2]) > 0.5)
            np.testing.assert_array_equal(snap.particles.position,
                                          cells["position"].astype(np.float32))
            np.testing.assert_allclose(snap.particles.diameter, 2 * params.radius)
            for q, d in zip(snap.particles.orientation.astype(float), cells["director"]):
                got = rotate(q / np.linalg.norm(q), np.array([0.0, 0.0, 1.0]))
                assert min(np.abs(got - d).max(), np.abs(got + d).max()) < 1e-6
            log = snap.log
            np.testing.assert_array_equal(log["particles/length"], cells["length"])
            np.testing.assert_array_equal(log["particles/id"], cells["id"])
            np.testing.assert_array_equal(log["particles/director"], cells["director"])
            np.testing.assert_array_equal(log["particles/aspherical_shape"][:, 2],
                                          cells["length"])
            assert log["time"][0] == times[k]
            box = snap.configuration.box
            assert np.all(np.abs(cells["position"][:, :2]) < box[0] / 2)


def test_vtkhdf_layout_and_values(run, tmp_path):
    out = export(run, tmp_path / "cells.vtkhdf")
    times, frames, _ = frames_of(run)
    counts = np.array([len(f["id"]) for f in frames])
    with h5py.File(out, "r") as f:
        vtk = f["VTKHDF"]
        assert vtk.attrs["Type"] == b"PolyData"
        np.testing.assert_array_equal(vtk["NumberOfPoints"], 2 * counts)
        np.testing.assert_array_equal(vtk["Lines/NumberOfCells"], counts)
        np.testing.assert_array_equal(vtk["Vertices/NumberOfCells"], 0)
        np.testing.assert_array_equal(vtk["Steps/Values"], times)
        k = len(frames) - 1
        c0 = int(vtk["Steps/CellDataOffsets/length"][k])
        p0 = int(vtk["Steps/PointOffsets"][k])
        cells = frames[k]
        n = counts[k]
        np.testing.assert_array_equal(vtk["CellData/length"][c0:c0 + n], cells["length"])
        np.testing.assert_array_equal(vtk["CellData/centre"][c0:c0 + n], cells["position"])
        ends = vtk["Points"][p0:p0 + 2 * n].reshape(n, 2, 3)
        np.testing.assert_allclose(0.5 * (ends[:, 0] + ends[:, 1]), cells["position"])
        np.testing.assert_allclose(np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1),
                                   cells["length"])
        np.testing.assert_array_equal(vtk["CellData/vertical"][c0:c0 + n],
                                      np.abs(cells["director"][:, 2]) > 0.5)


def test_vtk_reader_reads_the_export(run, tmp_path):
    pytest.importorskip("vtkmodules.vtkIOHDF")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOHDF import vtkHDFReader

    out = export(run, tmp_path / "cells.vtkhdf")
    times, frames, _ = frames_of(run)
    reader = vtkHDFReader()
    reader.SetFileName(str(out))
    reader.UpdateInformation()
    assert reader.GetNumberOfSteps() == len(frames)
    for k in (0, len(frames) // 2, len(frames) - 1):
        reader.SetStep(k)
        reader.Update()
        data = reader.GetOutput()
        n = len(frames[k]["id"])
        assert data.GetNumberOfLines() == n and data.GetNumberOfPoints() == 2 * n
        got = vtk_to_numpy(data.GetCellData().GetArray("length"))
        np.testing.assert_array_equal(got, frames[k]["length"])
        got = vtk_to_numpy(data.GetCellData().GetArray("director"))
        np.testing.assert_array_equal(got, frames[k]["director"])


def test_export_command(run, tmp_path):
    out = tmp_path / "last.csv"
    result = CliRunner().invoke(cli, ["export", str(run), "--out", str(out), "--frames", "-2:"])
    assert result.exit_code == 0, result.output
    assert "2 frames" in result.stderr
    with open(out) as fh:
        frames = {row["frame"] for row in csv.DictReader(fh)}
    with Trajectory(run) as traj:
        assert frames == {str(traj.n_frames - 2), str(traj.n_frames - 1)}
    result = CliRunner().invoke(cli, ["export", str(run), "--out", str(out)])
    assert result.exit_code == 2 and "already exists" in result.stderr
    result = CliRunner().invoke(cli, ["export", str(run), "--format", "vtkhdf", "--out",
                                      str(tmp_path / "x.h5"), "--frames", "0,2"])
    assert result.exit_code == 0, result.output
    with h5py.File(tmp_path / "x.h5") as f:
        assert f["VTKHDF/Steps"].attrs["NSteps"] == 2


def test_a_failed_export_leaves_no_file(tmp_path):
    out = tmp_path / "x.csv"
    out.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_output(out, True, "CSV file") as tmp:
            tmp.write_text("half")
            raise RuntimeError("disk full")
    assert out.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.csv"]


def test_missing_optional_packages_are_named(run, tmp_path, monkeypatch):
    for module, call, extra in (
            ("pandas", lambda: to_dataframe(run), "data"),
            ("pyarrow", lambda: export(run, tmp_path / "a.parquet"), "export"),
            ("gsd", lambda: export(run, tmp_path / "a.gsd"), "export")):
        for name in [m for m in sys.modules if m == module or m.startswith(module + ".")]:
            monkeypatch.delitem(sys.modules, name)
        monkeypatch.setitem(sys.modules, module, None)
        with pytest.raises(ConfigError, match=rf"verticalization\[{extra}\]"):
            call()
    assert not list(tmp_path.iterdir())
