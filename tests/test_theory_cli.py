"""The ``verticalization theory`` command."""

import json

import pytest
from click.testing import CliRunner

pytest.importorskip("verticalization.abm.surface")

from verticalization.cli.main import cli  # noqa: E402


def test_thresholds_json_keys_and_units():
    res = CliRunner().invoke(cli, ["theory", "thresholds", "--l", "1.0", "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    for key in ("delta0_um", "p_t_closed_form", "p_t_numerical", "tau_t_closed_form",
                "tau_t_numerical", "units"):
        assert key in d
    assert d["units"]["p_t"] == "pN/µm" and d["units"]["tau_t"] == "pN µm"
    assert d["p_t_numerical"] == pytest.approx(d["p_t_closed_form"], rel=1e-7)
    assert d["delta0_um"] == pytest.approx(0.032)


def test_thresholds_table_and_bad_input():
    r = CliRunner().invoke(cli, ["theory", "thresholds", "--l", "0.4"])
    assert r.exit_code == 0 and "unstable without load" in r.output
    r = CliRunner().invoke(cli, ["theory", "thresholds", "--l", "-1"])
    assert r.exit_code == 2 and r.output.count("\n") == 1
    r = CliRunner().invoke(cli, ["theory", "thresholds", "--l", "1", "--preset", "papr"])
    assert r.exit_code == 2 and "did you mean 'paper'" in r.output


def test_plot_writes_png(tmp_path):
    out = tmp_path / "thresholds.png"
    r = CliRunner().invoke(cli, ["theory", "plot", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
