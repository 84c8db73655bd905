"""A corpus of bad inputs: each gives exit status 2, one line on stderr naming what is
wrong, no traceback, and leaves every existing file as it was."""

from __future__ import annotations

import hashlib
import shutil

import h5py
import pytest
from click.testing import CliRunner

from verticalization.cli.main import cli


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    run = d / "run.h5"
    result = CliRunner().invoke(cli, ["run", "--t-end", "20min", "--frame-interval", "10min",
                                      "--out", str(run), "--quiet"])
    assert result.exit_code == 0, result.output
    newer = d / "newer.h5"
    shutil.copy(run, newer)
    with h5py.File(newer, "r+") as f:
        f.attrs["schema_version"] = 99
    truncated = d / "truncated.h5"
    truncated.write_bytes(run.read_bytes()[:3000])
    (d / "garbage.h5").write_bytes(b"this is not an HDF5 file\n" * 20)
    (d / "existing.png").write_bytes(b"precious")
    (d / "existing.csv").write_text("precious\n")
    (d / "bad.toml").write_text("[params]\nl0 = = 2\n")
    (d / "unknown.toml").write_text("[params]\netta1 = 1e5\n")
    (d / "derived.toml").write_text("[derived]\nE0 = 1.0\n")
    (d / "nounit.toml").write_text("[run]\nt_end = 6\n")
    header = "time,x,y,z,nx,ny,nz,length,id\n"
    (d / "cells_missing.csv").write_text("time,x,y,nx,ny,nz,length\n0,0,0,1,0,0,1\n")
    (d / "cells_nonunit.csv").write_text(header + "0,0,0,0.8,0.5,0.5,0,1,0\n")
    (d / "cells_text.csv").write_text(header + "0,0,0,0.8,abc,0,0,1,0\n")
    (d / "cells_dup.csv").write_text(header + "0,0,0,0.8,1,0,0,1,3\n0,2,0,0.8,1,0,0,1,3\n")
    (d / "orig_header.txt").write_text("0.0\n")
    (d / "orig_cols.txt").write_text("0.0 1\n0 0 1 1 0 0 2 1 0 0 0\n1.0 0\n")
    (d / "orig_text.txt").write_text("0.0 1\n0 0 1 1 0 0 2 1 0 zero 0 0\n")
    # An imported file has no checkpoint: it cannot be resumed.
    (d / "ok.csv").write_text(header + "0,0,0,0.8,1,0,0,1,0\n60,0,0,0.8,1,0,0,1.1,0\n")
    imported = d / "imported.h5"
    result = CliRunner().invoke(cli, ["import", "csv", str(d / "ok.csv"), "--out",
                                      str(imported)])
    assert result.exit_code == 0, result.output
    return d


CASES = [
    # run: invalid parameters
    ("negative radius", ["run", "--set", "radius=-1", "--out", "{d}/x.h5"], "radius"),
    ("zero l0", ["run", "--l0", "0", "--out", "{d}/x.h5"], "l0"),
    ("NaN drag", ["run", "--set", "eta1=nan", "--out", "{d}/x.h5"], "eta1"),
    ("infinite modulus", ["run", "--set", "youngs_modulus=inf", "--out", "{d}/x.h5"],
     "youngs_modulus"),
    ("founder above division length", ["run", "--set", "founder_length=5", "--out", "{d}/x.h5"],
     "division length"),
    ("division length below 2R", ["run", "--preset", "code-compat", "--set",
                                  "division_length=1.5", "--out", "{d}/x.h5"], "division_length"),
    ("atol too loose", ["run", "--set", "atol=1", "--out", "{d}/x.h5"], "atol"),
    ("rtol out of range", ["run", "--set", "rtol=0.5", "--out", "{d}/x.h5"], "rtol"),
    ("dt_min above dt_max", ["run", "--set", "dt_min=100", "--out", "{d}/x.h5"], "dt_min"),
    ("noise above 1", ["run", "--set", "noise=2", "--out", "{d}/x.h5"], "noise"),
    ("poisson ratio", ["run", "--set", "poisson_ratio=0.7", "--out", "{d}/x.h5"],
     "poisson_ratio"),
    ("unknown preset", ["run", "--preset", "papr", "--out", "{d}/x.h5"], "did you mean 'paper'"),
    ("unknown parameter", ["run", "--set", "eta=1e5", "--out", "{d}/x.h5"], "did you mean"),
    ("set without =", ["run", "--set", "eta1", "--out", "{d}/x.h5"], "name=value"),
    ("unknown contact law", ["run", "--contact-law", "soft", "--out", "{d}/x.h5"],
     "contact_law"),
    ("quasi_3d not a bool", ["run", "--set", "quasi_3d=maybe", "--out", "{d}/x.h5"],
     "quasi_3d"),
    ("t-end without unit", ["run", "--t-end", "6", "--out", "{d}/x.h5"], "unit"),
    ("negative t-end", ["run", "--t-end", "-1h", "--out", "{d}/x.h5"], "t-end"),
    ("unknown time unit", ["run", "--t-end", "5parsecs", "--out", "{d}/x.h5"], "unknown unit"),
    ("zero frame interval", ["run", "--frame-interval", "0min", "--out", "{d}/x.h5"],
     "frame-interval"),
    ("negative seed", ["run", "--seed", "-3", "--out", "{d}/x.h5"], "seed"),
    ("seed not an integer", ["run", "--seed", "one", "--out", "{d}/x.h5"], "--seed"),
    ("misspelt option", ["run", "--t-ned", "6h"], "--t-end"),
    ("output exists", ["run", "--out", "{d}/run.h5"], "already exists"),
    ("output folder missing", ["run", "--out", "{d}/no/such/dir/x.h5"], "does not exist"),
    # run: configuration files
    ("config missing", ["run", "--config", "{d}/nope.toml"], "does not exist"),
    ("config not TOML", ["run", "--config", "{d}/bad.toml"], "not valid TOML"),
    ("config unknown key", ["run", "--config", "{d}/unknown.toml"], "did you mean 'eta1'"),
    ("config derived value", ["run", "--config", "{d}/derived.toml"], "not settings"),
    ("config duration without unit", ["run", "--config", "{d}/nounit.toml"], "needs a unit"),
    # run --resume
    ("resume missing file", ["run", "--resume", "{d}/nope.h5"], "does not exist"),
    ("resume not HDF5", ["run", "--resume", "{d}/garbage.h5"], "not an HDF5 file"),
    ("resume truncated file", ["run", "--resume", "{d}/truncated.h5"], "truncated.h5"),
    ("resume newer schema", ["run", "--resume", "{d}/newer.h5"], "schema version 99"),
    ("resume without checkpoint", ["run", "--resume", "{d}/imported.h5"], "no checkpoint"),
    ("resume with --set", ["run", "--resume", "{d}/run.h5", "--set", "eta1=1"],
     "cannot be combined"),
    ("resume to an earlier time", ["run", "--resume", "{d}/run.h5", "--t-end", "5min"],
     "not after the checkpoint"),
    # params
    ("params unknown preset", ["params", "--preset", "nope"], "preset"),
    ("params bad value", ["params", "--set", "skin=-1"], "skin"),
    # render and movie
    ("render missing file", ["render", "{d}/nope.h5", "--out", "{d}/a.png"], "does not exist"),
    ("render frame out of range", ["render", "{d}/run.h5", "--frame", "99", "--out",
                                   "{d}/a.png"], "out of range"),
    ("render frame not a number", ["render", "{d}/run.h5", "--frame", "last"], "--frame"),
    ("render unknown view", ["render", "{d}/run.h5", "--view", "side"], "top, perspective"),
    ("render unknown backend", ["render", "{d}/run.h5", "--backend", "povray"], "matplotlib"),
    ("render existing image", ["render", "{d}/run.h5", "--out", "{d}/existing.png"],
     "already exists"),
    ("render bad size", ["render", "{d}/run.h5", "--size", "big", "--out", "{d}/a.png"],
     "WIDTHxHEIGHT"),
    ("render not a trajectory", ["render", "{d}/garbage.h5", "--out", "{d}/a.png"],
     "not an HDF5"),
    ("movie unknown format", ["movie", "{d}/run.h5", "--out", "{d}/m.avi"], ".mp4 or .gif"),
    ("movie zero fps", ["movie", "{d}/run.h5", "--out", "{d}/m.gif", "--fps", "0"], "fps"),
    # export
    ("export unknown format", ["export", "{d}/run.h5", "--format", "xyz", "--out", "{d}/a.xyz"],
     "allowed gsd, vtkhdf, csv, parquet"),
    ("export format from extension", ["export", "{d}/run.h5", "--out", "{d}/a.dat"],
     "cannot tell the export format"),
    ("export existing file", ["export", "{d}/run.h5", "--out", "{d}/existing.csv"],
     "already exists"),
    ("export corrupt input", ["export", "{d}/truncated.h5", "--out", "{d}/a.csv"],
     "truncated.h5"),
    ("export bad frames", ["export", "{d}/run.h5", "--out", "{d}/a.csv", "--frames", "1:2:3:4"],
     "frame selection"),
    ("export frame out of range", ["export", "{d}/run.h5", "--out", "{d}/a.csv", "--frames",
                                   "7"], "out of range"),
    # import
    ("import unknown kind", ["import", "cvs", "{d}/ok.csv"], "did you mean 'csv'"),
    ("import missing column", ["import", "csv", "{d}/cells_missing.csv", "--out", "{d}/i.h5"],
     "missing column 'z'"),
    ("import non-unit orientation", ["import", "csv", "{d}/cells_nonunit.csv", "--out",
                                     "{d}/i.h5"], "unit vector"),
    ("import text value", ["import", "csv", "{d}/cells_text.csv", "--out", "{d}/i.h5"],
     "'abc' is not a number"),
    ("import duplicate id", ["import", "csv", "{d}/cells_dup.csv", "--out", "{d}/i.h5"],
     "appears twice"),
    ("import bad column map", ["import", "csv", "{d}/ok.csv", "--out", "{d}/i.h5", "--columns",
                               "tim=t"], "did you mean 'time'"),
    ("import bad time unit", ["import", "csv", "{d}/ok.csv", "--out", "{d}/i.h5",
                              "--time-unit", "days"], "time unit"),
    ("import missing csv", ["import", "csv", "{d}/none.csv", "--out", "{d}/i.h5"],
     "does not exist"),
    ("import onto existing file", ["import", "csv", "{d}/ok.csv", "--out", "{d}/run.h5"],
     "already exists"),
    ("original bad header", ["import", "original", "{d}/orig_header.txt", "--radius-um", "0.8",
                             "--doubling-time", "35min", "--out", "{d}/o.h5"], "line 1"),
    ("original wrong columns", ["import", "original", "{d}/orig_cols.txt", "--radius-um", "0.8",
                                "--doubling-time", "35min", "--out", "{d}/o.h5"],
     "expected 12 or 13 numbers"),
    ("original text value", ["import", "original", "{d}/orig_text.txt", "--radius-um", "0.8",
                             "--doubling-time", "35min", "--out", "{d}/o.h5"],
     "'zero' is not a number"),
    ("original negative radius", ["import", "original", "{d}/orig_cols.txt", "--radius-um",
                                  "-1", "--doubling-time", "35min", "--out", "{d}/o.h5"],
     "--radius-um -1.0 is out of range"),
    ("original doubling time without unit", ["import", "original", "{d}/orig_cols.txt",
                                             "--radius-um", "0.8", "--doubling-time", "35",
                                             "--out", "{d}/o.h5"], "unit"),
    ("original missing option", ["import", "original", "{d}/orig_cols.txt", "--out",
                                 "{d}/o.h5"], "--radius-um"),
    # inputs are checked before outputs: the error names the bad input, not the old output
    ("render a CSV onto an existing image", ["render", "{d}/existing.csv", "--out",
                                             "{d}/existing.png"], "existing.csv"),
    ("render a missing run onto an existing image", ["render", "{d}/nothere.h5", "--out",
                                                     "{d}/existing.png"], "nothere.h5"),
    ("render a bad frame onto an existing image", ["render", "{d}/run.h5", "--frame", "99",
                                                   "--out", "{d}/existing.png"], "frame 99"),
    ("export a missing run onto an existing file", ["export", "{d}/nothere.h5", "--out",
                                                    "{d}/existing.csv"], "nothere.h5"),
    ("import a missing table onto an existing file", ["import", "csv", "{d}/nothere.csv",
                                                      "--out", "{d}/run.h5"], "nothere.csv"),
    ("movie of a missing run", ["movie", "{d}/nothere.h5", "--out", "{d}/m.gif"], "nothere.h5"),
    # one rule for output folders: the folder must exist, only the output is created
    ("analyze plots into missing folders", ["analyze", "{d}/run.h5", "--plots", "{d}/a/b/c"],
     "does not exist"),
    ("analyze plots onto an existing file", ["analyze", "{d}/run.h5", "--plots",
                                             "{d}/existing.png"], "--plots"),
    ("info of a missing run", ["info", "{d}/nothere.h5"], "nothere.h5"),
    ("continuum xi out of range, named by its option", ["continuum", "--xi", "1.5"], "--xi 1.5"),
    ("continuum rho_t out of range, named by its option", ["continuum", "--rho-t", "-1"],
     "--rho-t -1"),
    ("render into a missing folder", ["render", "{d}/run.h5", "--out", "{d}/a/f.png"],
     "does not exist"),
    ("theory plot into a missing folder", ["theory", "plot", "--out", "{d}/a/t.png"],
     "does not exist"),
    ("params into a missing folder", ["params", "--out", "{d}/a/p.toml"], "does not exist"),
    ("continuum plot into a missing folder", ["continuum", "--t-end", "1", "--plot",
                                              "{d}/a/p.png"], "does not exist"),
    ("continuum curvature onto an existing file", ["continuum", "curvature", "--out",
                                                   "{d}/existing.png"], "already exists"),
    ("continuum phase diagram onto an existing file", ["continuum", "phase-diagram", "--out",
                                                       "{d}/existing.png"], "--overwrite"),
    ("continuum animation into a missing folder", ["continuum", "--t-end", "1", "--animate",
                                                   "{d}/a/v.gif"], "does not exist"),
]


def _digest(d):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(d.iterdir()) if p.is_file()}


def test_the_corpus_is_large():
    assert len(CASES) >= 30


@pytest.mark.parametrize("name, args, needle", CASES, ids=[c[0] for c in CASES])
def test_bad_input_gives_one_line_and_exit_2(files, name, args, needle):
    before = _digest(files)
    argv = [a.replace("{d}", str(files)) for a in args]
    result = CliRunner().invoke(cli, argv)
    err = result.stderr
    assert result.exit_code == 2, (name, result.output, result.exception)
    assert "Traceback" not in result.output
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ") and needle.lower() in lines[0].lower(), lines[0]
    assert result.stdout == ""
    after = _digest(files)
    assert {k: v for k, v in after.items() if k in before} == before
    assert set(after) == set(before), "a refused command left a file behind"


@pytest.mark.parametrize("argv", [
    ["render", "{d}/run.h5", "--out", "{d}/existing.png"],
    ["export", "{d}/run.h5", "--out", "{d}/existing.csv"],
    ["import", "csv", "{d}/ok.csv", "--out", "{d}/run.h5"],
    ["params", "--out", "{d}/existing.csv"],
])
def test_refusals_name_the_option_not_the_python_form(files, argv):
    result = CliRunner().invoke(cli, [a.replace("{d}", str(files)) for a in argv])
    assert result.exit_code == 2
    assert "pass --overwrite to replace it" in result.stderr
    assert "=True" not in result.stderr and "overwrite=" not in result.stderr


def test_analyze_plots_creates_only_the_last_folder(files, tmp_path):
    """`--plots new` is made (its parent exists), as `render --out new.png` is."""
    out = tmp_path / "plots"
    result = CliRunner().invoke(cli, ["analyze", str(files / "run.h5"), "--plots", str(out)])
    assert result.exit_code == 0, result.output
    assert out.is_dir() and any(out.iterdir())


def test_group_help_lists_whole_summaries():
    """No summary is cut mid-sentence (click's default cuts at '. ' and ~45 characters)."""
    from verticalization.cli._common import summary_line
    from verticalization.cli.main import cli as root

    for argv in ([], ["theory"], ["continuum"], ["import"]):
        out = CliRunner().invoke(cli, [*argv, "--help"]).output
        assert "..." not in out.split("Commands:")[1], out
    group = root.get_command(None, "theory")
    plot = group.get_command(None, "plot")
    assert summary_line(plot).startswith("Draw p_t(l) and tau_t(l), Fig. 2a,b")
    for name in ("info", "render", "export", "movie", "params", "import", "theory",
                 "continuum"):
        line = summary_line(root.get_command(None, name))
        assert len(line) <= 64 and line.endswith("."), (name, line)


@pytest.mark.parametrize("argv, expected", [
    (["import", "original", "{d}/orig_cols.txt", "--radius-um", "-1", "--doubling-time",
      "35min", "--out", "{d}/o.h5"], "--radius-um -1.0 is out of range"),
    (["import", "original", "{d}/orig_cols.txt", "--radius-um", "0.8", "--doubling-time",
      "35min", "--division-length", "1", "--out", "{d}/o.h5"], "--division-length 1.0"),
    (["import", "original", "{d}/orig_cols.txt", "--radius-um", "0.8", "--doubling-time",
      "35min", "--stiffness-pa", "0", "--out", "{d}/o.h5"], "--stiffness-pa 0.0"),
    (["import", "csv", "{d}/ok.csv", "--radius-um", "-1", "--out", "{d}/o.h5"],
     "--radius-um -1.0"),
    (["import", "csv", "{d}/ok.csv", "--l0", "0", "--out", "{d}/o.h5"], "--l0 0.0"),
    (["movie", "{d}/run.h5", "--fps", "0", "--out", "{d}/m.gif"], "--fps 0.0"),
])
def test_messages_use_option_names(files, argv, expected):
    """`--radius-um -1`, not `radius_um=-1.0`: the user typed options, not Python."""
    result = CliRunner().invoke(cli, [a.replace("{d}", str(files)) for a in argv])
    assert result.exit_code == 2 and expected in result.stderr, result.stderr
    assert not any(f"{name}=" in result.stderr
                   for name in ("radius_um", "radius", "stiffness", "fps", "l0",
                                "division_length", "overwrite"))
