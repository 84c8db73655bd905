"""The ``verticalization continuum`` command and the continuum figures."""

import json

import pytest
from click.testing import CliRunner

from verticalization.cli.main import cli
from verticalization.continuum import continuum_preset, solve
from verticalization.continuum.plots import animate

FAST = ["--t-end", "8", "--dx", "0.1"]


def _run(*args):
    return CliRunner().invoke(cli, ["continuum", *args])


def test_json_holds_the_measurements_and_predictions():
    res = _run("--alpha", "1", "--beta", "2.5", "--xi", "0.5", "--gamma", "1", "--rho0", "1",
               "--rho-t", "1.5", "--json", *FAST)
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    for key in ("front_speed", "front_speed_uncertainty", "front_speed_slow_limit",
                "front_speed_travelling_wave", "interior_total_density", "regime"):
        assert key in out
    assert out["regime"] == "isobaric" == out["regime_simulated"]
    assert out["front_speed"] == pytest.approx(out["front_speed_travelling_wave"], rel=0.02)
    assert out["interior_total_density"] == pytest.approx(1.5, rel=1e-9)
    assert abs(out["mass_balance_error"]) < 1e-10


def test_no_steady_front_reports_null_wave_speed():
    res = _run("--beta", "0.5", "--json", *FAST)
    out = json.loads(res.output)
    assert out["regime"] == "no-steady-front"
    assert out["front_speed_travelling_wave"] is None


def test_text_output_plot_and_radial(tmp_path):
    png = tmp_path / "profiles.png"
    res = _run("--beta", "1.25", "--geometry", "radial", "--vertical-transport", "--plot",
               str(png), *FAST)
    assert res.exit_code == 0, res.output
    assert "front speed c*" in res.output and "non-isobaric" in res.output
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize("args, text", [
    (["--xi", "1.5"], "error: --xi 1.5 is out of range"),
    (["--rho-t", "0.5"], "must exceed rho0"),
    (["--dx", "-1"], "error: --dx -1.0 is out of range"),
    (["--t-end", "-2"], "error: --t-end -2.0 is out of range"),
])
def test_bad_values_give_one_line_and_exit_2(args, text):
    res = _run(*args)
    assert res.exit_code == 2
    assert text in res.output
    assert "Traceback" not in res.output


def test_phase_diagram_and_curvature_write_figures(tmp_path):
    out = tmp_path / "phases.png"
    res = CliRunner().invoke(cli, ["continuum", "phase-diagram", "--out", str(out),
                                   "--ratios", "0.3,0.8,1.4", "--xis", "0.3,0.6",
                                   "--t-end", "16", "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert data["simulated"] == data["predicted"]
    assert out.stat().st_size > 10_000
    fig14 = tmp_path / "fig14.png"
    res = CliRunner().invoke(cli, ["continuum", "curvature", "--out", str(fig14)])
    assert res.exit_code == 0 and fig14.stat().st_size > 10_000


def test_animation(tmp_path):
    pytest.importorskip("imageio")
    sol = solve(continuum_preset("fig11b-isobaric"), dx=0.2, t_end=4.0, n_snapshots=4)
    gif = animate(sol, tmp_path / "video.gif")
    assert gif.stat().st_size > 10_000
    from verticalization.errors import ConfigError

    with pytest.raises(ConfigError, match="must end in .gif or .mp4"):
        animate(sol, tmp_path / "video.avi")


def test_front_speed_carries_its_unit_and_a_discretisation_error_from_refinement():
    """The ± of the fit is far below the grid error; refinement (dx, 2 dx, 4 dx) measures
    the latter, and its extrapolation lands near the exact travelling wave."""
    res = _run("--json", "--t-end", "16", "--dx", "0.05")
    out = json.loads(res.output)
    c, wave = out["front_speed"], out["front_speed_travelling_wave"]
    err = out["front_speed_discretisation_error"]
    ref = out["front_speed_refinement"]
    assert ref["dx"] == pytest.approx([0.05, 0.1, 0.2])
    assert ref["speed"][0] == c
    assert 0.7 < ref["observed_order"] < 1.5          # backward Euler, dt scaled with dx
    assert err > 20 * out["front_speed_uncertainty"]
    assert abs(c - wave) < 2.0 * err
    assert abs(out["front_speed_extrapolated"] - wave) < 0.3 * abs(c - wave)
    assert out["units"]["speed"] == "L/T"
    text = _run("--preset", "paper", "--t-end", "6", "--dx", "0.2").output
    assert "µm/h" in text and "discretisation error ±" in text
    assert "the fit of the front position" in text
    quick = json.loads(_run("--json", "--no-refine", *FAST).output)
    assert "front_speed_discretisation_error" not in quick
