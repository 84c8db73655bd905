"""``verticalization params``: the resolved parameter set as TOML, fed back to ``run``."""

from __future__ import annotations

import json
import math
import tomllib

from click.testing import CliRunner

from verticalization import preset
from verticalization.cli.main import cli
from verticalization.io import Trajectory


def invoke(args):
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, (result.output, result.exception)
    return result


def test_params_prints_the_full_resolved_set_as_toml():
    out = invoke(["params", "--preset", "paper", "--l0", "1.2"]).stdout
    data = tomllib.loads(out)
    p = preset("paper", l0=1.2)
    assert data["preset"] == "paper"
    for key, value in p.to_dict().items():
        if value is None:
            assert key not in data["params"] and f"# {key} = (unset)" in out
        else:
            assert data["params"][key] == value
    for key, value in p.derived().items():
        assert math.isclose(data["derived"][key], value, rel_tol=1e-15)
    assert data["derived"]["division_length"] == 2 * 1.2 + 2 * 0.8
    assert data["run"]["t_end"] == "6h" and data["run"]["seed"] == 1
    # Units are stated.
    assert "[µm]" in out and "[Pa s]" in out and "[1/s]" in out and "[pN/µm]" in out


def test_params_json_and_overrides():
    data = json.loads(invoke(["params", "--preset", "paper-3d", "--set", "eta1=1e5",
                              "--json"]).stdout)
    assert data["params"]["eta1"] == 1e5 and data["params"]["quasi_3d"] is False
    assert math.isclose(data["derived"]["E0"], preset("paper").E0)


def test_params_file_drives_a_run_and_is_stored(tmp_path):
    cfg = tmp_path / "run.toml"
    invoke(["params", "--l0", "1.5", "--set", "eta1=1.5e5", "--out", str(cfg)])
    again = CliRunner().invoke(cli, ["params", "--out", str(cfg)])
    assert again.exit_code == 2 and "already exists" in again.stderr
    text = cfg.read_text().replace('t_end = "6h"', 't_end = "20min"')
    cfg.write_text(text.replace('out = "run.h5"', f'out = "{tmp_path / "a.h5"}"'))
    invoke(["run", "--config", str(cfg), "--quiet"])
    invoke(["run", "--config", str(cfg), "--set", "eta1=2e5", "--out", str(tmp_path / "b.h5"),
            "--quiet"])
    with Trajectory(tmp_path / "a.h5") as a, Trajectory(tmp_path / "b.h5") as b:
        assert a.params == preset("paper", l0=1.5, eta1=1.5e5)
        assert b.params == preset("paper", l0=1.5, eta1=2e5)
        assert a.derived == a.params.derived()
        assert a.times[-1] == 1200.0
        stored = tomllib.loads(a.meta["config"])
        assert stored["params"]["eta1"] == 1.5e5 and stored["run"]["t_end"] == "20min"
        assert a.meta["preset"] == "paper" and a.meta["run"]["t_end"] == 1200.0
