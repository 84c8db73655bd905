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


def test_lengths_in_um_or_in_R_everywhere():
    """`--l` takes µm or a multiple of R in thresholds and table; plot's range too."""
    a = json.loads(CliRunner().invoke(cli, ["theory", "thresholds", "--l", "1.0", "--json"])
                   .output)
    b = json.loads(CliRunner().invoke(cli, ["theory", "thresholds", "--l", "1.25R", "--json"])
                   .output)
    c = json.loads(CliRunner().invoke(cli, ["theory", "thresholds", "--l", "1um", "--json"])
                   .output)
    assert a["l_um"] == b["l_um"] == c["l_um"] == 1.0
    assert a["p_t_numerical"] == b["p_t_numerical"]
    um = CliRunner().invoke(cli, ["theory", "table", "--l", "0.8,1.6"]).output.splitlines()
    ratio = CliRunner().invoke(cli, ["theory", "table", "--l-over-R", "1,2"]).output.splitlines()
    mixed = CliRunner().invoke(cli, ["theory", "table", "--l", "1R,1.6"]).output.splitlines()
    assert um == ratio == mixed and len(um) == 4
    assert um[2].startswith("| 1 | 0.8 |") and um[3].startswith("| 2 | 1.6 |")
    r = CliRunner().invoke(cli, ["theory", "table", "--l", "1", "--l-over-R", "1"])
    assert r.exit_code == 2 and "not both" in r.output


def test_every_table_column_and_text_line_has_its_unit():
    head = CliRunner().invoke(cli, ["theory", "table", "--l", "1"]).output.splitlines()[0]
    cells = [c.strip() for c in head.strip("|").split("|")]
    assert all(c.endswith("]") for c in cells), cells
    text = CliRunner().invoke(cli, ["theory", "thresholds", "--l", "1"]).output.splitlines()
    values = [line for line in text if not line.startswith("note:")]
    assert all(line.endswith(("µm", "pN/µm", "pN µm", "R")) for line in values), values


def test_thresholds_say_which_tau_t_is_exact():
    out = CliRunner().invoke(cli, ["theory", "thresholds", "--l", "1"]).output
    note = [line for line in out.splitlines() if "lift-off" in line]
    assert len(note) == 1
    assert "exact lift-off torque" in note[0] and "paper's approximation" in note[0]
    assert "2.08x" in note[0]          # 5.568 / 2.674 at l = 1 µm (docs/theory.md table)


@pytest.mark.parametrize("args, match", [
    (["thresholds", "--l", "1x"], "is not a length"),
    (["thresholds", "--l", "-1R"], "positive cylinder length"),
    (["table", "--l", "1,,abc"], "is not a length"),
    (["plot", "--l-min", "2", "--l-max", "1"], "l-min < l-max"),
])
def test_length_errors_are_one_line(args, match):
    r = CliRunner().invoke(cli, ["theory", *args])
    assert r.exit_code == 2 and match in r.output and r.output.count("\n") == 1


def test_plot_range_in_um_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "t.png"
    r = CliRunner().invoke(cli, ["theory", "plot", "--out", str(out), "--l-min", "0.8",
                                 "--l-max", "2.4"])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(cli, ["theory", "plot", "--out", str(out)])
    assert r.exit_code == 2 and "already exists" in r.output and "--overwrite" in r.output
