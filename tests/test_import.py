"""Importers: segmentation tables (CSV) and the original C++ program's output become
trajectory files that every analysis and exporter reads."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from click.testing import CliRunner

from verticalization import ConfigError, preset
from verticalization.abm.simulation import Simulation
from verticalization.analysis.summary import run_summary
from verticalization.cli.main import cli
from verticalization.io import Trajectory, TrajectoryWriter
from verticalization.io.formats import (
    DataWarning,
    cell_table,
    export,
    import_csv,
    import_original,
    original_params,
    read_original,
)
from verticalization.params import growth_rate_from_doubling_time


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("import") / "run.h5"
    sim = Simulation(preset("paper", l0=2.0), seed=4)
    with TrajectoryWriter(path, sim.params, 4) as w:
        sim.run(3.5 * 3600.0, frame_interval=1800.0, writer=w, progress=False)
    return path


def write_cells(path, rows, header="frame_time,cx,cy,cz,ux,uy,uz,L,cell", sep=","):
    lines = [header] + [sep.join(str(v) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


COLUMNS = "time=frame_time,x=cx,y=cy,z=cz,nx=ux,ny=uy,nz=uz,total_length=L,id=cell"


def test_csv_import_with_mapped_columns(tmp_path):
    rows = [(2, 1.0, 2.0, 0.78, 0.0, 1.0, 0.0, 3.6, 7),   # time in min, tip-to-tip length
            (0, 0.0, 0.0, 0.77, 1.0, 0.0, 0.0, 2.6, 1),
            (2, -1.0, 0.5, 1.5, 0.0, 0.0, 1.0, 3.0, 2),
            (2, 3.0, 0.5, 0.8, 0.6, 0.8, 0.0, 2.6, 1)]
    src = write_cells(tmp_path / "seg.csv", rows)
    with pytest.warns(DataWarning, match="2 frames over 2 min, 2 min apart"):
        out = import_csv(src, tmp_path / "seg.h5", columns=COLUMNS, time_unit="min",
                         radius=0.8, doubling_time=1800.0)
    with Trajectory(out) as traj:
        np.testing.assert_array_equal(traj.times, [0.0, 120.0])
        assert traj.params.radius == 0.8 and traj.params.doubling_time == 1800.0
        assert traj.meta["imported"] == "segmentation-csv"
        assert traj.checkpoint() is None
        first, second = traj.frame(0), traj.frame(1)
    np.testing.assert_array_equal(first["id"], [1])
    np.testing.assert_allclose(first["length"], [2.6 - 1.6])
    np.testing.assert_array_equal(second["id"], [1, 2, 7])         # sorted by id
    np.testing.assert_allclose(second["length"], [1.0, 1.4, 2.0])
    np.testing.assert_allclose(second["position"][2], [1.0, 2.0, 0.78])
    np.testing.assert_allclose(second["director"][0], [0.6, 0.8, 0.0])
    assert np.all(second["parent"] == -1) and np.all(second["n_contacts"] == -1)
    assert np.all(np.isnan(second["force_inplane_sum"]))
    summary = run_summary(out)
    assert summary["n_frames"] == 2 and summary["n_vertical"] == 1


def test_csv_import_defaults_delimiters_and_comments(tmp_path):
    text = ("# exported by a microscopy pipeline\n"
            "time\tx\ty\tz\tnx\tny\tnz\tlength\textra\n"
            "0\t0\t0\t0.77\t1\t0\t0\t1.0\tfoo\n"
            "30\t1\t0\t0.77\t0\t1\t0\t1.2\tbar\n")
    src = tmp_path / "seg.tsv"
    src.write_text(text)
    with pytest.warns(DataWarning, match="a span under 5 min is implausible"):   # 30 s in all
        out = import_csv(src, tmp_path / "seg.h5")
    with Trajectory(out) as traj:
        np.testing.assert_array_equal(traj.times, [0.0, 30.0])
        assert [traj.frame(k)["id"].tolist() for k in range(2)] == [[0], [1]]  # one per row
        assert traj.meta["ids"] == "one per row (no tracking)"
        np.testing.assert_array_equal(traj.frame(1)["length"], [1.2])
    src = tmp_path / "seg_semicolon.csv"
    src.write_text(text.replace("\t", ";"))
    with pytest.warns(DataWarning), Trajectory(import_csv(src, tmp_path / "semi.h5")) as traj:
        assert traj.n_frames == 2


def test_nearly_unit_orientations_are_normalised_with_a_warning(tmp_path):
    rows = [(0, 0, 0, 0.77, 1.01, 0.0, 0.0, 2.6, 0), (0, 2, 0, 0.77, 0.0, 0.995, 0.0, 2.6, 1)]
    src = write_cells(tmp_path / "seg.csv", rows)
    with pytest.warns(DataWarning, match="2 of 2 orientations"):
        out = import_csv(src, tmp_path / "seg.h5", columns=COLUMNS)
    with Trajectory(out) as traj:
        np.testing.assert_allclose(np.linalg.norm(traj.frame(0)["director"], axis=1), 1.0,
                                   rtol=1e-15)
    result = CliRunner().invoke(cli, ["import", "csv", str(src), "--out",
                                      str(tmp_path / "cli.h5"), "--columns", COLUMNS])
    assert result.exit_code == 0, result.output
    assert result.stderr.startswith("warning: ") and "normalised" in result.stderr
    assert "wrote" in result.stderr


@pytest.mark.parametrize("rows, kwargs, match", [
    ([(0, 0, 0, 0.77, 0.5, 0.5, 0.0, 2.6, 0)], {}, "must be a unit vector"),
    ([(0, 0, 0, 0.77, 0.0, 0.0, 0.0, 2.6, 0)], {}, "must be a unit vector"),
    ([(0, 0, 0, 0.77, 1, 0, 0, 1.0, 0)], {}, "shorter than the cell's diameter"),
    ([(0, 0, 0, 0.77, 1, 0, 0, 2.6, 0.5)], {}, "not an integer"),
    ([(0, 0, 0, "inf", 1, 0, 0, 2.6, 0)], {}, "not finite"),
    ([(0, 0, 0, 0.77, 1, 0, 0, 2.6)], {}, "values but the header has"),
    ([], {}, "no rows"),
    ([(0, 0, 0, 0.77, 1, 0, 0, 2.6, 0)], {"time_unit": "fortnight"}, "time unit"),
    ([(0, 0, 0, 0.77, 1, 0, 0, 2.6, 0)], {"radius": -1.0}, "radius"),
])
def test_csv_import_refusals(tmp_path, rows, kwargs, match):
    src = write_cells(tmp_path / "seg.csv", rows)
    with pytest.raises(ConfigError, match=match) as info:
        import_csv(src, tmp_path / "seg.h5", columns=COLUMNS, **kwargs)
    assert "\n" not in str(info.value)
    assert not (tmp_path / "seg.h5").exists()


def test_missing_length_column_says_which_names_work(tmp_path):
    src = write_cells(tmp_path / "seg.csv", [(0, 0, 0, 0.77, 1, 0, 0, 2.6, 0)])
    with pytest.raises(ConfigError, match="length=COLUMN.*total_length=COLUMN"):
        import_csv(src, tmp_path / "seg.h5", columns="time=frame_time,x=cx,y=cy,z=cz,nx=ux,"
                                                    "ny=uy,nz=uz")


def test_engine_export_then_import_round_trip(run, tmp_path):
    """Export a simulated run to CSV, import it: the cells come back bit for bit."""
    csv_path = export(run, tmp_path / "cells.csv")
    back = import_csv(csv_path, tmp_path / "back.h5")
    with Trajectory(run) as a, Trajectory(back) as b:
        nonempty = [k for k in range(a.n_frames) if a.n_cells[k]]
        np.testing.assert_array_equal(b.times, a.times[nonempty])
        for j, k in enumerate(nonempty):
            fa, fb = a.frame(k), b.frame(j)
            order = np.argsort(fa["id"])
            for name in ("id", "position", "director", "length"):
                np.testing.assert_array_equal(fb[name], fa[name][order])
    # ...and exports again to the same table of positions.
    again = cell_table(back)
    first = cell_table(run)
    np.testing.assert_array_equal(np.sort(again["x"]), np.sort(first["x"]))


def write_original(path, frames, lineage_first=False):
    """frames: list of (t, (N, 12) reduced values); lineage added after the first frame."""
    lines = []
    for k, (t, values) in enumerate(frames):
        lines.append(f"{t!r} {len(values)}")
        for j, row in enumerate(values):
            cols = [repr(float(v)) for v in row]
            if k > 0 or lineage_first:
                cols.append(str(j % 3))
            lines.append(" ".join(cols))
    path.write_text("\n".join(lines) + "\n")
    return path


def engine_to_original(run, R, alpha, e0):
    """The engine's frames in the program's reduced units."""
    force = e0 * R * R
    out = []
    with Trajectory(run) as traj:
        for k in range(traj.n_frames):
            c = traj.frame(k)
            values = np.column_stack([
                c["position"] / R, c["director"], c["length"] / R, c["growth_rate"] / alpha,
                c["n_contacts"], c["force_inplane_sum"] / force, c["contact_force"][:, :2] / force])
            out.append((traj.time(k) * alpha, values))
    return out


def test_original_params_are_code_compat_in_physical_units():
    R, td = 0.8, 35 * 60.0
    p = original_params(R, td)
    l0 = 1.25 * R
    alpha = growth_rate_from_doubling_time(td, R, l0)
    e0 = 450.0 / (2 - 2 * 0.49**2)
    assert p.radius == R and math.isclose(p.l0, l0) and math.isclose(p.founder_l, 2 * R)
    assert math.isclose(p.mean_growth_rate, alpha) and math.isclose(p.E0, e0)
    assert math.isclose(p.E_sph, 100 * e0) and math.isclose(p.sigma_cyl, 0.1 * e0 * R)
    assert math.isclose(p.eta1, 0.1 * e0 / alpha)
    assert math.isclose(p.eta0, 0.001 * e0 / alpha)
    assert math.isclose(p.dt_max, 0.05 / alpha)
    assert math.isclose(p.division_length, 4.5 * R)
    assert math.isclose(original_params(R, td, 5.0).l0, 1.5 * R)


def test_original_import_converts_units(run, tmp_path):
    R, td = 0.8, 35 * 60.0
    p = original_params(R, td)
    alpha, e0 = p.mean_growth_rate, p.E0
    src = write_original(tmp_path / "pack-line.txt", engine_to_original(run, R, alpha, e0))
    out = import_original(src, tmp_path / "orig.h5", radius=R, doubling_time=td)
    with Trajectory(run) as a, Trajectory(out) as b:
        assert b.n_frames == a.n_frames
        np.testing.assert_allclose(b.times, a.times, rtol=1e-12)
        assert b.meta["imported"] == "original-program"
        for k in range(a.n_frames):
            fa, fb = a.frame(k), b.frame(k)
            np.testing.assert_allclose(fb["position"], fa["position"], rtol=1e-12, atol=1e-14)
            np.testing.assert_allclose(fb["director"], fa["director"], rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(fb["length"], fa["length"], rtol=1e-12)
            np.testing.assert_allclose(fb["growth_rate"], fa["growth_rate"], rtol=1e-12)
            np.testing.assert_allclose(fb["force_inplane_sum"], fa["force_inplane_sum"],
                                       rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(fb["contact_force"][:, :2], fa["contact_force"][:, :2],
                                       rtol=1e-12, atol=1e-12)
            np.testing.assert_array_equal(fb["n_contacts"], fa["n_contacts"])
            assert np.all(np.isnan(fb["contact_force"][:, 2]))
        ids = np.concatenate([b.frame(k)["id"] for k in range(b.n_frames)])
        assert len(np.unique(ids)) == len(ids)
    # Import, then export: every format reads the imported file.
    for name in ("cells.csv", "cells.vtkhdf"):
        export(out, tmp_path / name)
    assert run_summary(out)["n_frames"] == b.n_frames


def test_original_truncated_last_frame_is_dropped(tmp_path):
    frames = [(0.0, np.array([[0, 0, 1, 1, 0, 0, 2, 1, 0, 0, 0, 0]], float)),
              (0.5, np.array([[0, 0, 1, 1, 0, 0, 2.5, 1, 0, 0, 0, 0]] * 2, float))]
    src = write_original(tmp_path / "cut.txt", frames)
    text = src.read_text().splitlines()
    src.write_text("\n".join(text[:-1] + [text[-1][:9]]) + "\n")  # the last line cut short
    with pytest.warns(DataWarning, match="incomplete"):
        got = read_original(src)
    assert len(got) == 1 and got[0][1].shape == (1, 13) and np.isnan(got[0][1][0, 12])
    src.write_text("\n".join(text[:-1]) + "\n")  # the last line missing
    with pytest.warns(DataWarning, match="1 of 2 cells"):
        assert len(read_original(src)) == 1
    result = CliRunner().invoke(cli, ["import", "original", str(src), "--radius-um", "0.8",
                                      "--doubling-time", "35min", "--out",
                                      str(tmp_path / "cut.h5")])
    assert result.exit_code == 0, result.output
    assert result.stderr.startswith("warning: ") and ": 1 frame," in result.stderr


@pytest.mark.parametrize("text, match", [
    ("", "holds no frame"),
    ("0.0 2 3\n", "two numbers"),
    ("a b\n", "is not 't N'"),
    ("0.0 1.5\n", "whole number"),
    ("0.0 1\n" + "1 " * 12 + "\n0.0 0\n", "not after the previous frame"),
    ("0.0 2\n" + "1 " * 12 + "\n1.0 0\n" + "1 " * 12 + "\n", "N too large"),
    ("0.0 1\n" + "1 " * 11 + "nan\n1.0 0\n", "non-finite"),
])
def test_original_refusals(tmp_path, text, match):
    src = tmp_path / "bad.txt"
    src.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        with pytest.raises(ConfigError, match=match):
            read_original(src)


def test_original_director_checks(tmp_path):
    frames = [(0.0, np.array([[0, 0, 1, 0.5, 0.5, 0, 2, 1, 0, 0, 0, 0]], float))]
    src = write_original(tmp_path / "bad.txt", frames)
    with pytest.raises(ConfigError, match="director has length"):
        import_original(src, tmp_path / "o.h5", radius=0.8, doubling_time=2100.0)
    frames = [(0.0, np.array([[0, 0, 1, 1.001, 0, 0, 2, 1, 0, 0, 0, 0]], float))]
    src = write_original(tmp_path / "near.txt", frames)
    with pytest.warns(DataWarning, match="normalised"):
        import_original(src, tmp_path / "o.h5", radius=0.8, doubling_time=2100.0)


# --- issue 13: precision-matched normalisation, time units, substrate, file lines -------

def _seg_text(header, rows, comments=()):
    return "\n".join(list(comments) + [header] + [",".join(map(str, r)) for r in rows]) + "\n"


def test_orientations_rounded_at_printed_precision_are_normalised_silently(tmp_path):
    """4-decimal directors are off unit length by up to ~1e-4: rounding, not an error."""
    rng = np.random.default_rng(3)
    d = rng.normal(size=(60, 3))
    d[:, 2] *= 0.2
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    rows = [(600.0 * (k // 20), 3.0 * k, 0.0, 0.8 + abs(c), f"{a:.4f}", f"{b:.4f}", f"{c:.4f}",
             2.0)
            for k, (a, b, c) in enumerate(d)]
    src = tmp_path / "seg.csv"
    src.write_text(_seg_text("time,x,y,z,nx,ny,nz,length", rows))
    off = np.abs(np.linalg.norm(np.round(d, 4), axis=1) - 1.0)
    assert off.max() > 1e-5                            # the old 1e-6 threshold warned here
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        out = import_csv(src, tmp_path / "seg.h5")
    with Trajectory(out) as traj:
        np.testing.assert_allclose(np.linalg.norm(traj.frame(0)["director"], axis=1), 1.0,
                                   rtol=1e-14)
    # The same deviation printed with 6 decimals is not rounding: a warning.
    rows[0] = (0.0, 0.0, 0.0, 0.8, "1.000300", "0.000000", "0.000000", 2.0)
    src.write_text(_seg_text("time,x,y,z,nx,ny,nz,length", rows))
    with pytest.warns(DataWarning, match=r"1 of 60 orientations.*line 2"):
        import_csv(src, tmp_path / "seg6.h5")


@pytest.mark.parametrize("name, unit", [("t_min", "min"), ("time_h", "h"),
                                        ("time [min]", "min"), ("t (s)", "s"),
                                        ("time_minutes", "min"), ("Time [h]", "h")])
def test_time_unit_from_the_column_name(tmp_path, name, unit):
    from verticalization.io.formats.segmentation import time_unit_of

    assert time_unit_of(name) == unit
    scale = {"s": 1.0, "min": 60.0, "h": 3600.0}[unit]
    step = {"s": 600, "min": 10, "h": 0.5}[unit]
    rows = [(k * step, k, 0, 0.8, 1, 0, 0, 2.0) for k in range(3)]
    src = tmp_path / "seg.csv"
    src.write_text(_seg_text(f"{name},x,y,z,nx,ny,nz,length", rows))
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        out = import_csv(src, tmp_path / "seg.h5")
    with Trajectory(out) as traj:
        np.testing.assert_allclose(traj.times, np.arange(3) * step * scale)
        assert traj.meta["time_unit"] == unit and traj.meta["time_column"] == name


def test_time_unit_names_that_are_not_units():
    from verticalization.io.formats.segmentation import time_unit_of

    for name in ("time", "t", "timestamp", "t_frame", "tmin", "x_min"):
        assert time_unit_of(name) is None, name


def test_time_unit_conflict_with_the_column_name_is_refused(tmp_path):
    src = tmp_path / "seg.csv"
    src.write_text(_seg_text("t_min,x,y,z,nx,ny,nz,length", [(0, 0, 0, 0.8, 1, 0, 0, 2)]))
    with pytest.raises(ConfigError, match="says min but --time-unit is h"):
        import_csv(src, tmp_path / "seg.h5", time_unit="h")


def test_minutes_read_as_seconds_warn_and_the_cli_prints_span_and_spacing(tmp_path):
    rows = [(t, 0, 0, 0.8, 1, 0, 0, 2.0) for t in (100, 110, 120)]   # minutes, unlabelled
    src = tmp_path / "seg.csv"
    src.write_text(_seg_text("time,x,y,z,nx,ny,nz,length", rows))
    with pytest.warns(DataWarning, match=r"times in s \(default.*over 20 s, 10 s apart.*"
                                         r"--time-unit min, h"):
        import_csv(src, tmp_path / "a.h5")
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        import_csv(src, tmp_path / "b.h5", time_unit="min")
    result = CliRunner().invoke(cli, ["import", "csv", str(src), "--out", str(tmp_path / "c.h5"),
                                      "--time-unit", "min"])
    assert result.exit_code == 0, result.output
    assert "3 frames over 20 min, 10 min apart" in result.stderr
    assert "times read in min (given)" in result.stderr and "warning" not in result.stderr
    # Frames under a second apart: implausible too.
    rows = [(t, 0, 0, 0.8, 1, 0, 0, 2.0) for t in (0, 0.5, 3600)]
    src.write_text(_seg_text("time,x,y,z,nx,ny,nz,length", rows))
    with pytest.warns(DataWarning, match="less than 1 s apart"):
        import_csv(src, tmp_path / "d.h5")


def test_cells_below_the_substrate(tmp_path):
    header = "time,x,y,z,nx,ny,nz,length"
    src = tmp_path / "seg.csv"
    lying = [(0, 0, 0, 0.77, 1, 0, 0, 2.0), (600, 0, 0, 0.78, 1, 0, 0, 2.0)]
    src.write_text(_seg_text(header, lying + [(600, 5, 0, -0.1, 1, 0, 0, 2.0)], ["# a", "#b"]))
    with pytest.raises(ConfigError, match=r"line 6: cell centre z = -0.1 µm is below the "
                                          r"substrate"):
        import_csv(src, tmp_path / "a.h5")
    # A lying cell at z = 0.3 (0.62 R into the surface) is warned about, by line.
    src.write_text(_seg_text(header, lying + [(600, 5, 0, 0.3, 1, 0, 0, 2.0)], ["# a"]))
    with pytest.warns(DataWarning, match=r"1 of 3 cells reach.*line 5, centre z = 0.3"):
        import_csv(src, tmp_path / "b.h5")
    # A standing cell (n_z = 1, l = 2) needs z >= R + l/2 = 1.8: z = 1.0 is 0.8 µm deep.
    src.write_text(_seg_text(header, lying + [(600, 5, 0, 1.0, 0, 0, 1, 2.0)]))
    with pytest.warns(DataWarning, match="line 4"):
        import_csv(src, tmp_path / "c.h5")
    # The model's own cells (tilted ones up to 0.41 R into the surface) pass silently.
    src.write_text(_seg_text(header, lying + [(600, 5, 0, 1.77, 0, 0, 1, 2.0),
                                              (600, 9, 0, 1.2, 0.8, 0, 0.6, 2.0)]))
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        import_csv(src, tmp_path / "d.h5")


@pytest.mark.parametrize("bad_row, match", [
    ((600, 1, 0, "x", 1, 0, 0, 2.0), r"line 7, column 'z' \(z\): 'x' is not a number"),
    ((600, 1, 0, 0.8, 1, 0, 0), r"line 7: 7 values but the header has 8"),
    ((600, 1, 0, 0.8, 1, 0, 0, -2.0), r"line 7: length -2 µm is negative"),
    ((600, 1, 0, 0.8, 3, 0, 0, 2.0), r"line 7: orientation"),
])
def test_errors_name_the_files_own_line(tmp_path, bad_row, match):
    """Comment and blank lines count: the error points at the line an editor shows."""
    text = ("# pipeline v2\n# units: µm\n\ntime,x,y,z,nx,ny,nz,length\n"
            "0,0,0,0.8,1,0,0,2.0\n\n" + ",".join(map(str, bad_row)) + "\n")
    src = tmp_path / "seg.csv"
    src.write_text(text)
    assert text.splitlines()[6].startswith("600,1,0")      # line 7 of the file
    with pytest.raises(ConfigError, match=match):
        import_csv(src, tmp_path / "seg.h5")


def test_duplicate_ids_name_both_lines(tmp_path):
    src = tmp_path / "seg.csv"
    src.write_text("#c\ntime,x,y,z,nx,ny,nz,length,id\n0,0,0,0.8,1,0,0,2,1\n"
                   "0,3,0,0.8,1,0,0,2,2\n0,6,0,0.8,1,0,0,2,1\n")
    with pytest.raises(ConfigError, match="lines 3 and 5: id 1 appears twice"):
        import_csv(src, tmp_path / "seg.h5")


def test_original_directors_rounded_at_print_precision_import_silently(tmp_path):
    rng = np.random.default_rng(5)
    d = rng.normal(size=(30, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    lines = ["0.0 30"] + [f"{3.0 * k} 0 1 {a:.5f} {b:.5f} {c:.5f} 2 1 0 0 0 0"
                          for k, (a, b, c) in enumerate(d)]
    src = tmp_path / "rounded.txt"
    src.write_text("\n".join(lines) + "\n")
    assert np.abs(np.linalg.norm(np.round(d, 5), axis=1) - 1).max() > 1e-6  # warned before
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        out = import_original(src, tmp_path / "o.h5", radius=0.8, doubling_time=2100.0)
    with Trajectory(out) as traj:
        np.testing.assert_allclose(np.linalg.norm(traj.frame(0)["director"], axis=1), 1.0,
                                   rtol=1e-14)
