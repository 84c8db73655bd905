"""``verticalization figure`` and ``reproduce``: every available figure is drawn from runs the
sweep layer makes, with its CSV and its comparison table; unavailable figures say why; the
report is Markdown plus a self-contained HTML page."""

from __future__ import annotations

import csv
import json
import re
import time

import numpy as np
import pytest
from click.testing import CliRunner

from verticalization.cli.main import cli
from verticalization.figures import FIGURES, SIZES, figure_names
from verticalization.figures.base import Statement, markdown_table

pytest.importorskip("distributed")

# A tiny ensemble for the default test run: two l0, two seeds, 4 h (Supplementary Fig. 2's
# full-3D runs to 30 min).
TINY = {"l0": [1.0, 2.0], "seeds": [1, 2], "t_end": "4h", "s2_t_end": "30min",
        "c4_t_end": "4h"}


def invoke(args, code=0):
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == code, (result.output, result.exception)
    return result


def test_unavailable_figures_say_why_and_never_draw(tmp_path, monkeypatch):
    from verticalization.figures.base import Figure

    # every figure of the paper is available now: plant one that is not
    monkeypatch.setitem(FIGURES, "s99", Figure("s99", "A planted figure", unavailable=(
        "waits for a capability (issue 11)")))
    out = invoke(["figure", "--list"]).output
    assert re.search(r"^\s*s2  .*\(available\)", out, re.M), out
    for name in ("s99",):
        assert not FIGURES[name].available
        assert re.search(rf"^\s*{name}  .*not available: .*issue 1[01]", out, re.M), out
        result = invoke(["figure", name, "--runs", str(tmp_path / "r"), "--out",
                         str(tmp_path / "o")], code=2)
        assert "not available yet" in result.output
    assert not (tmp_path / "r").exists() and not (tmp_path / "o").exists()
    result = invoke(["figure", "2x", "--runs", "r", "--out", "o"], code=2)
    assert "figure '2x' is not known" in result.output
    result = invoke(["reproduce", "--size", "huge", "--out", str(tmp_path / "x")], code=2)
    assert "--size='huge' is not allowed" in result.output


def test_markdown_table_rows():
    s = Statement("a", "Fig. 1", "1", "2 ± 1", "yes", "crit", "note")
    md = markdown_table([s])
    assert md.splitlines()[2] == "| a | Fig. 1 | 1 | 2 ± 1 | yes (note) | crit |"
    md = markdown_table([Statement("|x|", "s", "p", "o", "no", "|a - b| < 1")])
    assert md.splitlines()[2] == r"| \|x\| | s | p | o | no | \|a - b\| < 1 |"


def test_theory_figures_need_no_runs(tmp_path):
    res = invoke(["figure", "s4", "--runs", str(tmp_path / "runs"), "--out",
                  str(tmp_path / "fig"), "--quiet"])
    assert "tau_t ~ l^2" in res.output and "| yes |" in res.output
    res = invoke(["figure", "s3", "--runs", str(tmp_path / "runs"), "--out",
                  str(tmp_path / "fig"), "--quiet"])
    assert "large mode number" in res.output
    assert not (tmp_path / "runs").exists()
    for name in ("s3", "s4"):
        for ext in ("pdf", "png", "csv", "md"):
            assert (tmp_path / "fig" / f"{name}.{ext}").stat().st_size > 0
    rows = list(csv.DictReader((tmp_path / "fig" / "s3.csv").open()))
    # the discrete line of model cells: F_c rises from q -> 0 to q = pi (its lowest mode
    # is the longest), the continuum form falls: both from theory.cell_line
    for l in ("1", "2"):
        sel = [r for r in rows if float(r["length_um"]) == float(l)]
        assert float(sel[0]["F_c_discrete_pN"]) < float(sel[-1]["F_c_discrete_pN"])
        assert float(sel[0]["F_c_continuum_pN"]) > float(sel[-1]["F_c_continuum_pN"])


def test_curvature_figure_from_the_continuum_closed_forms(tmp_path):
    """Supplementary Fig. 14 needs no runs; its onset extent on a sphere is the root of
    p_sphere(0; R_B) = p_flat(0; R_B_flat), found here by bisection of the closed form."""
    from scipy.optimize import brentq

    from verticalization.continuum.incompressible import origin_pressure
    from verticalization.figures.curvature import onset_extent_sphere

    for radius, flat in ((1.0, 0.3), (1.0, 2.0), (10.0, 25.0), (5.0, 29.0)):
        target = float(origin_pressure(flat, 1.0, 1.0))
        root = brentq(lambda rb: float(origin_pressure(rb, 1.0, 1.0, radius)) - target,
                      1e-9, np.pi * radius * (1 - 1e-12), xtol=1e-13)
        assert onset_extent_sphere(flat, radius) == pytest.approx(root, rel=1e-9)
        assert root < flat                      # a convex surface reaches p_t earlier
    res = invoke(["figure", "s14", "--runs", str(tmp_path / "runs"), "--out",
                  str(tmp_path / "fig"), "--quiet"])
    assert "increases the surface pressure" in res.output
    assert not (tmp_path / "runs").exists()
    rows = list(csv.DictReader((tmp_path / "fig" / "s14.csv").open()))
    ratio = np.array([float(r["ratio"]) for r in rows])
    assert np.all(np.diff(ratio) > 0) and ratio[0] == pytest.approx(1.0, abs=1e-6)


@pytest.fixture(scope="module")
def tiny_reproduction(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setitem(SIZES, "tiny", TINY)
    out = tmp_path_factory.mktemp("repro")
    t0 = time.perf_counter()
    result = CliRunner().invoke(cli, ["reproduce", "--size", "tiny", "--out", str(out),
                                      "--workers", "2", "--quiet"])
    wall = time.perf_counter() - t0
    yield out, result, wall
    mp.undo()


def test_reproduce_makes_every_available_figure_with_its_table(tiny_reproduction):
    out, result, _ = tiny_reproduction
    assert result.exit_code == 0, (result.output, result.exception)
    names = figure_names(available_only=True)
    assert {"1c", "2a", "2b", "2c", "2d", "4b", "4c", "s2", "s3", "s4", "s5", "s6", "s8", "s9",
            "s10", "s11", "s12", "s13", "s14", "3"} <= set(names)
    for name in names:
        for ext in ("pdf", "png", "csv", "md"):
            assert (out / "figures" / f"{name}.{ext}").stat().st_size > 0, (name, ext)
        table = (out / "figures" / f"{name}.md").read_text()
        rows = [r for r in table.splitlines() if r.startswith("| ") and "statement" not in r]
        assert rows, name
        for row in rows:
            cells = re.split(r"(?<!\\)\|", row)
            assert len(cells) == 8, row
            assert cells[5].strip().split()[0] in ("yes", "no", "unresolved"), row
    # the runs: one sweep shared by the figures, four state points, all done
    status = json.loads(invoke(["sweep", "status", str(out / "runs"), "--json"]).output)
    assert status["counts"]["done"] == 4 and len(status["points"]) == 4
    assert {p["name"] for p in status["points"]} == {
        f"l0={a}_seed={s}_t_end=4h" for a in (1, 2) for s in (1, 2)}
    # the numbers behind Fig. 2c are the analysis' own
    rows = list(csv.DictReader((out / "figures" / "2c.csv").open()))
    assert [float(r["l0_um"]) for r in rows] == [1.0, 2.0]
    assert all(float(r["mean_l_r_um"]) < float(r["mean_l_um"]) for r in rows)
    report = (out / "report.md").read_text()
    for name in names:
        assert f"### Figure {name}:" in report and f"figures/{name}.png" in report
    assert "## Figures not available yet" not in report
    # Supplementary Fig. 2's own sweep, in runs/s2, is in the provenance
    assert "figure s2's own sweep (s2/): preset `paper-3d`" in report
    assert "## Provenance" in report and "seeds [1, 2]" in report and "commit" in report
    assert re.search(r"\d+ statements agree, \d+ disagree, \d+ are unresolved", report)
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == len(names)
    assert 'src="figures/' not in page and "<table>" in page
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["size"] == "tiny" and prov["counts"]["done"] == 4
    assert set(prov["run_wall_time_s"]["per_point"]) == {p["name"] for p in status["points"]}
    assert prov["extra_sweeps"]["s2"]["n_runs"] == 10
    assert prov["extra_sweeps"]["s2"]["counts"]["done"] == 10
    assert prov["extra_sweeps"]["4c"]["n_runs"] == 4


def test_rerun_reuses_the_runs(tiny_reproduction, tmp_path):
    out, _, _ = tiny_reproduction
    runs = sorted((out / "runs").glob("*/run.h5"))
    before = [(p.stat().st_mtime_ns, p.stat().st_size) for p in runs]
    invoke(["figure", "2d", "--runs", str(out / "runs"), "--out", str(tmp_path), "--size",
            "tiny", "--quiet"])
    assert [(p.stat().st_mtime_ns, p.stat().st_size) for p in runs] == before
    assert (tmp_path / "2d.png").exists() and "null model" in (tmp_path / "2d.md").read_text()


@pytest.mark.slow
def test_reproduce_quick_runs_in_under_ten_minutes(tmp_path):
    t0 = time.perf_counter()
    invoke(["reproduce", "--size", "quick", "--out", str(tmp_path), "--quiet"])
    wall = time.perf_counter() - t0
    assert wall < 600.0, f"reproduce --size quick took {wall:.0f} s"
    for name in figure_names(available_only=True):
        assert (tmp_path / "figures" / f"{name}.png").exists()


def test_slope_verdicts_use_students_t_for_the_number_of_points():
    """A slope fitted to n points has n - 2 degrees of freedom: 2 SE is a 95 % bound only
    for many points (planted data with a known answer)."""
    from scipy.stats import linregress

    from verticalization.figures.panels import _sign, _slope, _t95

    rng = np.random.default_rng(7)
    x = np.linspace(0.0, 1.0, 40)
    y = 3.0 * x + 1.0 + rng.normal(0.0, 0.5, x.size)
    s, se, dof = _slope(x, y)
    ref = linregress(x, y)
    assert dof == 38 and s == pytest.approx(ref.slope) and se == pytest.approx(ref.stderr)
    assert _t95(1) == pytest.approx(12.706, abs=1e-3)
    assert _t95(4) == pytest.approx(2.776, abs=1e-3)
    # three l0 values with a slope 2.03 SE above zero (Fig. 4b of the quick size):
    # 2 SE would say "yes", Student's t for 1 degree of freedom cannot decide
    s, se, dof = _slope([1.0, 1.5, 2.0], [3.255, 3.948, 4.004])
    assert dof == 1 and s / se == pytest.approx(2.03, abs=0.01)
    assert _sign(s, se) == "yes" and _sign(s, se, _t95(dof)) == "unresolved"
    assert _sign(-s, se / 10.0, _t95(dof)) == "no"
    assert all(np.isnan(_slope([1.0, 2.0], [1.0, 2.0])[:2]))  # two points: no error


def test_verdicts_without_an_error_are_unresolved(tiny_reproduction):
    out, _, _ = tiny_reproduction
    for name in ("s8", "s11", "s12"):
        rows = [r for r in (out / "figures" / f"{name}.md").read_text().splitlines()
                if r.startswith("| ") and "statement" not in r]
        for row in rows:
            cells = re.split(r"(?<!\\)\|", row)
            assert cells[5].strip().startswith("unresolved"), row
    # Fig. 1c prints the error its verdict uses: at least half a frame interval (5 min)
    text = (out / "figures" / "1c.md").read_text()
    err = float(re.search(r"onset \d+ ± ([\d.]+) min", text).group(1))
    assert err >= 5.0, text


def test_outputs_follow_the_one_directory_rule(tmp_path):
    """As for every other command, only the last directory of an output path is created:
    a mistyped parent is an error, and nothing is made."""
    missing = tmp_path / "no" / "such"
    res = invoke(["figure", "s4", "--runs", str(tmp_path / "r"), "--out", str(missing / "f")],
                 code=2)
    assert res.output.startswith("error: cannot create figure directory") and \
        "only the last directory" in res.output
    res = invoke(["figure", "2d", "--runs", str(missing / "r"), "--out", str(tmp_path / "f")],
                 code=2)
    assert "cannot create runs directory" in res.output and not (tmp_path / "f").exists()
    res = invoke(["reproduce", "--out", str(missing / "x"), "--quiet"], code=2)
    assert "cannot create reproduction directory" in res.output
    path = tmp_path / "s.toml"
    path.write_text('[run]\nt_end = "1h"\n[grid]\nl0 = [2.0]\n')
    res = invoke(["sweep", str(path), "--out", str(missing / "runs")], code=2)
    assert "cannot create sweep directory" in res.output
    assert not (tmp_path / "no").exists()


def test_within_tolerance_needs_every_value_and_its_error():
    from verticalization.figures.panels import _within

    assert _within([0.01, -0.02], [0.01, 0.01], 0.05) == "yes"
    assert _within([0.01, 0.30], [0.01, 0.10], 0.05) == "no"       # 30 % > 5 % + 10 %
    assert _within([0.01, 0.30], [0.01, 0.30], 0.05) == "yes"      # within 5 % + 30 %
    assert _within([0.01, np.nan], [0.01, 0.01], 0.05) == "unresolved"  # a missing speed
    # a value without an error (one run: no SEM) decides nothing, either way
    assert _within([0.01, 0.30], [0.01, np.nan], 0.05) == "unresolved"
    assert _within([0.01, 0.01], [0.01, np.nan], 0.05) == "unresolved"
    assert _within([0.30, 0.01], [0.01, np.nan], 0.05) == "no"
