"""The trajectory file: round trips, refusals, crash safety, VTKHDF layout."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest

from verticalization import ConfigError, TrajectoryError, preset
from verticalization.io import (
    EVENT_COLUMNS,
    FRAME_FIELDS,
    SCHEMA_VERSION,
    Trajectory,
    TrajectoryWriter,
)
from verticalization.io import open as open_trajectory


def make_cells(n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """N cells with every field of docs/architecture.md, random but valid."""
    director = rng.normal(size=(n, 3))
    director /= np.maximum(np.linalg.norm(director, axis=1, keepdims=True), 1e-12)
    return {
        "id": rng.integers(0, 10_000, n),
        "parent": rng.integers(-1, 10_000, n),
        "position": rng.normal(size=(n, 3)) * 10.0,
        "director": director,
        "length": rng.uniform(1.0, 3.6, n),
        "growth_rate": rng.uniform(1e-4, 1e-3, n),
        "birth_time": rng.uniform(0.0, 1e4, n),
        "force_inplane_sum": rng.uniform(0.0, 10.0, n),
        "contact_force": rng.normal(size=(n, 3)),
        "contact_torque": rng.uniform(0.0, 5.0, n),
        "n_contacts": rng.integers(0, 8, n).astype(np.int32),
    }


def make_events(kind: str, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    out = {}
    for name, (shape, dtype) in EVENT_COLUMNS[kind].items():
        out[name] = (rng.integers(0, 1000, (n, *shape)) if dtype.kind == "i"
                     else rng.normal(size=(n, *shape))).astype(dtype)
    return out


@pytest.fixture
def params():
    return preset("paper", l0=1.5)


def test_frames_round_trip_with_varying_n(tmp_path, params):
    rng = np.random.default_rng(0)
    counts = [1, 2, 0, 5, 0, 0, 13, 4]
    frames = [make_cells(n, rng) for n in counts]
    times = np.cumsum(rng.uniform(1.0, 100.0, len(counts)))
    path = tmp_path / "run.h5"
    with TrajectoryWriter(path, params, seed=42, meta={"cmd": "test", "x": np.float64(2.5)}) as w:
        for t, cells in zip(times, frames):
            w.write_frame(t, cells)
        assert w.n_frames == len(counts)
    with open_trajectory(path) as traj:
        assert traj.n_frames == len(traj) == len(counts)
        np.testing.assert_array_equal(traj.times, times)
        np.testing.assert_array_equal(traj.n_cells, counts)
        for i, cells in enumerate(frames):
            got = traj.frame(i)
            assert set(got) == set(FRAME_FIELDS)
            for name, (shape, dtype) in FRAME_FIELDS.items():
                assert got[name].dtype == dtype and got[name].shape == (counts[i], *shape)
                np.testing.assert_array_equal(got[name], cells[name])
        np.testing.assert_array_equal(traj.frame(-1)["length"], frames[-1]["length"])
        assert set(traj.frame(3, fields=["position"])) == {"position"}
        with pytest.raises(IndexError):
            traj.frame(len(counts))
        with pytest.raises(KeyError, match="did you mean 'length'"):
            traj.frame(0, fields=["lenght"])
        assert [t for t, _ in traj.iter_frames(["id"])] == list(times)
        assert traj.params == params
        assert traj.derived == params.derived()
        assert traj.seed == 42
        assert traj.meta == {"cmd": "test", "x": 2.5}
        assert traj.schema_version == SCHEMA_VERSION
        assert traj.created and traj.package_version


def test_empty_trajectory_and_large_seed(tmp_path, params):
    path = tmp_path / "empty.h5"
    TrajectoryWriter(path, params, seed=2**100 + 7).close()
    with Trajectory(path) as traj:
        assert traj.n_frames == 0 and traj.times.shape == (0,)
        assert traj.seed == 2**100 + 7
        assert traj.checkpoint() is None
        assert traj.meta == {}
        for kind, columns in EVENT_COLUMNS.items():
            table = traj.events(kind)
            for name, (shape, dtype) in columns.items():
                assert table[name].shape == (0, *shape) and table[name].dtype == dtype


def test_event_tables_round_trip(tmp_path, params):
    rng = np.random.default_rng(1)
    path = tmp_path / "run.h5"
    written = {kind: [] for kind in EVENT_COLUMNS}
    with TrajectoryWriter(path, params, seed=0) as w:
        for k, n in enumerate((3, 0, 1, 4)):
            for kind in EVENT_COLUMNS:
                rows = make_events(kind, n, rng)
                w.append_events(kind, rows)
                written[kind].append(rows)
            w.write_frame(float(k), make_cells(n, rng))
    with Trajectory(path) as traj:
        for kind, columns in EVENT_COLUMNS.items():
            table = traj.events(kind)
            assert traj.n_events(kind) == 8
            for name in columns:
                expected = np.concatenate([rows[name] for rows in written[kind]])
                np.testing.assert_array_equal(table[name], expected)
        with pytest.raises(KeyError, match="did you mean 'removals'"):
            traj.events("removal")


def test_checkpoint_replace_is_bit_identical(tmp_path, params):
    rng = np.random.default_rng(2)
    path = tmp_path / "run.h5"
    state = np.random.default_rng(99).bit_generator.state
    with TrajectoryWriter(path, params, seed=0) as w:
        for k in range(3):
            arrays = {
                "position": rng.normal(size=(k + 2, 3)),
                "ids": np.arange(k + 2, dtype=np.int64),
                "rng_state": rng.integers(0, 2**64, 4, dtype=np.uint64),
                "blob": np.frombuffer(rng.bytes(17), np.uint8),
                "flags": rng.integers(0, 2, 5).astype(bool),
                "empty": np.zeros((0, 3)),
                "scalar": np.array(np.nan),
            }
            attrs = {
                "step": k, "dt": 0.1 * (k + 1) / 3.0, "tag": f"ckpt-{k}", "raw": b"a\x00b",
                "nothing": b"", "pcg_state": state["state"]["state"], "flag": True,
            }
            w.write_checkpoint(100.0 * k, arrays, attrs)
    with Trajectory(path) as traj:
        time, got_arrays, got_attrs = traj.checkpoint()
    with h5py.File(path, "r") as f:
        assert list(f["verticalization/checkpoint"]) == ["slot_2"]
    assert time == 200.0
    assert set(got_arrays) == set(arrays)
    for name, arr in arrays.items():
        assert got_arrays[name].dtype == arr.dtype and got_arrays[name].shape == arr.shape
        assert got_arrays[name].tobytes() == arr.tobytes()
    assert got_attrs == attrs
    assert all(type(got_attrs[k]) is type(v) for k, v in attrs.items())


def test_checkpoint_rejects_bad_values(tmp_path, params):
    with TrajectoryWriter(tmp_path / "run.h5", params, seed=0) as w:
        with pytest.raises(ConfigError, match="'obj'"):
            w.write_checkpoint(0.0, {"obj": np.array([object()])}, {})
        with pytest.raises(ConfigError, match="'bad'"):
            w.write_checkpoint(0.0, {}, {"bad": [1, 2]})


def test_writer_validates_frames_and_events(tmp_path, params):
    rng = np.random.default_rng(3)
    with TrajectoryWriter(tmp_path / "run.h5", params, seed=0) as w:
        cells = make_cells(3, rng)
        with pytest.raises(ConfigError, match="did you mean 'position'"):
            w.write_frame(0.0, {**{k: v for k, v in cells.items() if k != "position"},
                                "positon": cells["position"]})
        with pytest.raises(ConfigError, match="missing field"):
            w.write_frame(0.0, {k: v for k, v in cells.items() if k != "length"})
        with pytest.raises(ConfigError, match=r"shape \(n, 3\), got \(3, 2\)"):
            w.write_frame(0.0, {**cells, "director": cells["director"][:, :2]})
        with pytest.raises(ConfigError, match="same number of rows"):
            w.write_frame(0.0, {**cells, "length": cells["length"][:2]})
        with pytest.raises(ConfigError, match="must be int64"):
            w.write_frame(0.0, {**cells, "id": cells["id"] + 0.5})
        w.write_frame(1.0, cells)
        with pytest.raises(ConfigError, match="not after"):
            w.write_frame(1.0, cells)
        with pytest.raises(ConfigError, match="unknown event table"):
            w.append_events("division", make_events("divisions", 1, rng))
        assert w.n_frames == 1
    with pytest.raises(TrajectoryError, match="closed"):
        w.write_frame(2.0, cells)


def test_refuses_to_overwrite(tmp_path, params):
    path = tmp_path / "run.h5"
    TrajectoryWriter(path, params, seed=1).close()
    with pytest.raises(TrajectoryError, match="already exists") as info:
        TrajectoryWriter(path, params, seed=2)
    assert "\n" not in str(info.value)
    with Trajectory(path) as traj:
        assert traj.seed == 1
    TrajectoryWriter(path, params, seed=3, overwrite=True).close()
    with Trajectory(path) as traj:
        assert traj.seed == 3
    with pytest.raises(TrajectoryError, match="does not exist"):
        TrajectoryWriter(tmp_path / "no" / "run.h5", params, seed=0)


def test_reader_errors_are_one_line(tmp_path, params):
    cases = {}
    cases["missing"] = (tmp_path / "missing.h5", "does not exist")
    junk = tmp_path / "junk.h5"
    junk.write_bytes(np.random.default_rng(4).bytes(4096))
    cases["junk"] = (junk, "not an HDF5 file")
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = np.arange(3)
    cases["foreign"] = (foreign, "not a verticalization trajectory")
    future = tmp_path / "future.h5"
    TrajectoryWriter(future, params, seed=0).close()
    with h5py.File(future, "r+") as f:
        f.attrs["schema_version"] = SCHEMA_VERSION + 1
    cases["future"] = (future, f"schema version {SCHEMA_VERSION + 1}")
    broken = tmp_path / "broken.h5"
    TrajectoryWriter(broken, params, seed=0).close()
    with h5py.File(broken, "r+") as f:
        del f["VTKHDF/Steps"]
    cases["broken"] = (broken, "corrupt")
    truncated = tmp_path / "truncated.h5"
    TrajectoryWriter(truncated, params, seed=0).close()
    truncated.write_bytes(truncated.read_bytes()[:1000])
    cases["truncated"] = (truncated, str(truncated))
    cases["directory"] = (tmp_path, "directory")
    for name, (path, pattern) in cases.items():
        with pytest.raises(TrajectoryError, match=pattern) as info:
            Trajectory(path)
        message = str(info.value)
        assert "\n" not in message and str(path) in message, (name, message)


def test_reader_ignores_data_beyond_the_index(tmp_path, params):
    """A frame whose data was written but whose index entry was not is invisible."""
    rng = np.random.default_rng(5)
    path = tmp_path / "run.h5"
    with TrajectoryWriter(path, params, seed=0) as w:
        frames = [make_cells(n, rng) for n in (2, 3)]
        for k, cells in enumerate(frames):
            w.write_frame(float(k), cells)
    with h5py.File(path, "r+") as f:  # fake a crash between the data and the index
        steps = f["VTKHDF/Steps"]
        steps.attrs["NSteps"] = 1
        for name in ("Values", "PartOffsets", "PointOffsets"):
            steps[name].resize((1, *steps[name].shape[1:]))
    with Trajectory(path) as traj:
        assert traj.n_frames == 1
        np.testing.assert_array_equal(traj.frame(0)["position"], frames[0]["position"])


# --- crash safety ------------------------------------------------------------------------
CHILD = textwrap.dedent(
    """
    import sys
    import numpy as np
    from verticalization import preset
    from verticalization.io import TrajectoryWriter

    def frame(k):
        n = k % 5
        return dict(id=np.arange(n) + 100 * k, parent=np.full(n, k),
                    position=np.full((n, 3), k + 0.5),
                    director=np.tile([0.0, 0.0, 1.0], (n, 1)), length=np.full(n, 1.0 + k),
                    growth_rate=np.full(n, 1e-3), birth_time=np.full(n, float(k)),
                    force_inplane_sum=np.full(n, 2.0 * k), contact_force=np.full((n, 3), -k),
                    contact_torque=np.full(n, 3.0 * k), n_contacts=np.full(n, k, np.int32))

    w = TrajectoryWriter(sys.argv[1], preset("paper"), seed=7)
    k = 0
    while True:
        w.write_frame(10.0 * k, frame(k))
        w.append_events("divisions", dict(time=[10.0 * k], parent=[k], child_a=[2 * k],
                                          child_b=[2 * k + 1], position=[[k, k, k]],
                                          director=[[1.0, 0.0, 0.0]]))
        if k % 3 == 0:
            w.write_checkpoint(10.0 * k, {"state": np.full(5000, float(k)),
                                          "rng": np.full(4, k, np.uint64)}, {"step": k})
        print(k, flush=True)
        k += 1
    """
)


def _check_crashed_file(path, done: int) -> None:
    with Trajectory(path) as traj:
        n = traj.n_frames
        assert done <= n <= done + 1
        for k in range(n):
            cells = traj.frame(k)
            assert traj.times[k] == 10.0 * k
            np.testing.assert_array_equal(cells["id"], np.arange(k % 5) + 100 * k)
            np.testing.assert_array_equal(cells["position"], np.full((k % 5, 3), k + 0.5))
            np.testing.assert_array_equal(cells["n_contacts"], np.full(k % 5, k))
        table = traj.events("divisions")
        assert done <= len(table["time"]) <= done + 1
        np.testing.assert_array_equal(table["parent"], np.arange(len(table["time"])))
        time, arrays, attrs = traj.checkpoint()
        step = attrs["step"]
        last = 3 * ((done - 1) // 3)
        assert step in (last, last + 3) and time == 10.0 * step
        np.testing.assert_array_equal(arrays["state"], np.full(5000, float(step)))
        np.testing.assert_array_equal(arrays["rng"], np.full(4, step, np.uint64))


@pytest.mark.parametrize("attempt", range(3))
def test_sigkill_leaves_every_complete_frame_readable(tmp_path, attempt):
    path = tmp_path / "killed.h5"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(path)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=env)
    try:
        target = 10 + 7 * attempt
        done = 0
        while done < target:
            line = child.stdout.readline()
            if not line:
                raise AssertionError(f"writer died early: {child.stderr.read()}")
            done = int(line) + 1
        time.sleep(0.003 * attempt)  # kill at varying points inside the next frame
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
        # Frames the child reported after our last read are complete too.
        done += len(child.stdout.read().split())
    finally:
        if child.poll() is None:
            child.kill()
        child.stdout.close()
        child.stderr.close()
    _check_crashed_file(path, done)

    # The crashed file can be resumed from its checkpoint and continued.
    with Trajectory(path) as traj:
        ckpt_time = traj.checkpoint()[0]
    with TrajectoryWriter.resume(path) as w:
        n0 = w.n_frames
        assert n0 == round(ckpt_time / 10.0) + 1  # the checkpoint follows its frame
        w.write_frame(10.0 * n0, make_cells(2, np.random.default_rng(0)))
    with Trajectory(path) as traj:
        assert traj.n_frames == n0 + 1
        np.testing.assert_array_equal(traj.times, 10.0 * np.arange(n0 + 1))
        assert traj.n_events("divisions") == n0


def test_resume_rewinds_to_the_checkpoint(tmp_path, params):
    rng = np.random.default_rng(6)
    path = tmp_path / "run.h5"
    frames = [make_cells(n, rng) for n in (2, 0, 3, 4, 1)]
    with TrajectoryWriter(path, params, seed=11, meta={"a": 1}) as w:
        for k, cells in enumerate(frames):
            w.write_frame(float(k), cells)
            w.append_events("removals", make_events("removals", 1, rng))
            if k == 2:
                w.write_checkpoint(float(k), {"x": np.arange(3)}, {"k": k})
    with TrajectoryWriter.resume(path, rewind=False) as w:
        assert w.n_frames == 5
    with TrajectoryWriter.resume(path) as w:
        assert w.n_frames == 3
        w.write_frame(3.0, frames[3])
    with Trajectory(path) as traj:
        assert traj.n_frames == 4 and traj.n_events("removals") == 3
        assert traj.seed == 11 and traj.meta == {"a": 1}
        for k in range(4):
            np.testing.assert_array_equal(traj.frame(k)["id"], frames[k]["id"])
        assert traj.checkpoint()[2] == {"k": 2}
    other = tmp_path / "nockpt.h5"
    TrajectoryWriter(other, params, seed=0).close()
    with pytest.raises(TrajectoryError, match="no checkpoint"):
        TrajectoryWriter.resume(other)


# --- VTKHDF ------------------------------------------------------------------------------
def test_vtkhdf_layout(tmp_path, params):
    """The /VTKHDF group follows VTK's temporal PolyData layout (checked with h5py)."""
    rng = np.random.default_rng(7)
    counts = [2, 0, 3]
    path = tmp_path / "run.vtkhdf"
    with TrajectoryWriter(path, params, seed=0) as w:
        for k, n in enumerate(counts):
            w.write_frame(60.0 * k, make_cells(n, rng))
    with h5py.File(path, "r") as f:
        vtk = f["VTKHDF"]
        assert tuple(vtk.attrs["Version"]) == (2, 2)
        assert vtk.attrs["Type"] == b"PolyData"
        steps = vtk["Steps"]
        assert steps.attrs["NSteps"] == 3
        np.testing.assert_array_equal(steps["Values"], [0.0, 60.0, 120.0])
        np.testing.assert_array_equal(steps["PointOffsets"], [0, 2, 2])
        np.testing.assert_array_equal(steps["PartOffsets"], [0, 1, 2])
        np.testing.assert_array_equal(steps["NumberOfParts"], [1, 1, 1])
        np.testing.assert_array_equal(steps["CellOffsets"][:, 0], [0, 2, 2])
        np.testing.assert_array_equal(steps["CellOffsets"][:, 1:], 0)
        np.testing.assert_array_equal(vtk["NumberOfPoints"], counts)
        np.testing.assert_array_equal(vtk["Vertices/NumberOfCells"], counts)
        np.testing.assert_array_equal(vtk["Vertices/Offsets"], [0, 1, 2, 0, 0, 1, 2, 3])
        np.testing.assert_array_equal(vtk["Vertices/Connectivity"], [0, 1, 0, 1, 2])
        np.testing.assert_array_equal(vtk["Lines/Offsets"], [0, 0, 0])
        assert vtk["Points"].shape == (5, 3)
        assert set(vtk["PointData"]) == set(FRAME_FIELDS) - {"position"}
        assert set(steps["PointDataOffsets"]) == set(vtk["PointData"])


def test_vtk_reader_opens_the_file(tmp_path, params):
    """If VTK is installed, its vtkHDFReader (ParaView's reader) reads every frame."""
    pytest.importorskip("vtkmodules.vtkIOHDF")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOHDF import vtkHDFReader

    rng = np.random.default_rng(8)
    counts = [1, 4, 0, 6, 2]
    frames = [make_cells(n, rng) for n in counts]
    path = tmp_path / "run.h5"
    with TrajectoryWriter(path, params, seed=0) as w:
        for k, cells in enumerate(frames):
            w.write_frame(30.0 * k, cells)
    reader = vtkHDFReader()
    reader.SetFileName(str(path))
    reader.UpdateInformation()
    assert reader.GetNumberOfSteps() == len(counts)
    for k, cells in enumerate(frames):
        reader.UpdateTimeStep(30.0 * k)
        out = reader.GetOutputDataObject(0)
        assert out.GetNumberOfPoints() == counts[k]
        assert out.GetVerts().GetNumberOfCells() == counts[k]
        if counts[k] == 0:
            continue
        np.testing.assert_array_equal(vtk_to_numpy(out.GetPoints().GetData()), cells["position"])
        for name in FRAME_FIELDS:
            if name != "position":
                got = vtk_to_numpy(out.GetPointData().GetArray(name))
                np.testing.assert_array_equal(got.reshape(cells[name].shape), cells[name])
        assert out.GetPointData().GetVectors().GetName() == "director"
