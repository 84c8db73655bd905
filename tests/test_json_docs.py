"""docs/json.md documents every key of every `--json` output: a new key without a line in
the table fails here."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from verticalization import preset
from verticalization.cli.main import cli
from verticalization.io import TrajectoryWriter

DOC = Path(__file__).resolve().parents[1] / "docs" / "json.md"


def _section(name: str) -> str:
    text = DOC.read_text(encoding="utf-8")
    parts = re.split(r"^## ", text, flags=re.M)
    for part in parts:
        if part.startswith(name + "\n"):
            return part
    raise AssertionError(f"docs/json.md has no section {name!r}")


def _documented(section: str) -> set[str]:
    return set(re.findall(r"`([A-Za-z_][A-Za-z0-9_]*)(?:\[\])?(?:\.[a-z_]+)?`", section)) | {
        m for m in re.findall(r"\.([a-z_]+)`", section)}


def _check(name: str, data: dict, nested: dict[str, dict] | None = None) -> None:
    doc = _documented(_section(name))
    missing = sorted(set(data) - doc)
    assert not missing, f"docs/json.md, section {name}: undocumented keys {missing}"
    for key, inner in (nested or {}).items():
        missing = sorted(set(inner) - doc)
        assert not missing, f"docs/json.md, section {name}, {key}: undocumented {missing}"


def _json(argv):
    result = CliRunner().invoke(cli, argv)
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_info_keys_are_documented(tmp_path):
    import numpy as np

    path = tmp_path / "run.h5"
    cells = {"id": np.arange(1), "parent": np.full(1, -1), "position": [[0.0, 0.0, 0.8]],
             "director": [[1.0, 0.0, 0.0]], "length": [1.0], "growth_rate": [1e-4],
             "birth_time": [0.0], "force_inplane_sum": [0.0], "contact_force": [[0, 0, 0]],
             "contact_torque": [0.0], "n_contacts": [0]}
    with TrajectoryWriter(path, preset("paper"), seed=0) as w:
        w.write_frame(0.0, {k: np.asarray(v) for k, v in cells.items()})
    data = _json(["info", str(path), "--json"])
    _check("info", data, {"frames": data["frames"][0]})
    from verticalization.io.formats import import_csv

    src = tmp_path / "seg.csv"
    src.write_text("t_min,x,y,z,nx,ny,nz,length\n0,0,0,0.8,1,0,0,2\n30,0,0,0.8,1,0,0,2\n")
    imported = _json(["info", str(import_csv(src, tmp_path / "seg.h5")), "--json"])
    _check("info", imported, {"imported": imported["imported"]})


def test_theory_thresholds_keys_are_documented():
    _check("theory thresholds", _json(["theory", "thresholds", "--l", "1", "--json"]))


def test_continuum_keys_are_documented():
    data = _json(["continuum", "--json", "--t-end", "4", "--dx", "0.2"])
    _check("continuum", data, {"front_speed_refinement": data["front_speed_refinement"],
                               "units": data["units"]})


def test_phase_diagram_keys_are_documented(tmp_path):
    data = _json(["continuum", "phase-diagram", "--out", str(tmp_path / "pd.png"), "--ratios",
                  "0.5", "--xis", "0.5", "--t-end", "3", "--json"])
    _check("continuum phase-diagram", data)


def test_params_keys_are_documented():
    data = _json(["params", "--json"])
    _check("params", data, {"derived": data["derived"], "run": data["run"]})


@pytest.mark.parametrize("section", ["info", "theory thresholds", "continuum",
                                     "continuum phase-diagram", "params", "run"])
def test_every_section_is_listed_in_the_index(section):
    index = DOC.read_text(encoding="utf-8").split("\n## ")[0]
    assert f"(#{section.replace(' ', '-')})" in index
