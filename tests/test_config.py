"""Configuration files: loading, merging with presets and overrides, writing back."""

from __future__ import annotations

import math
import tomllib

import pytest

from verticalization import ConfigError, preset
from verticalization.config import (
    RUN_DEFAULTS,
    check_config,
    load_config,
    params_to_toml,
    parse_set,
    resolve,
)


def write(tmp_path, text, name="run.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_defaults_are_the_paper_run():
    cfg = resolve()
    assert cfg.params == preset("paper")
    assert cfg.preset == "paper" and cfg.seed == 1
    assert cfg.t_end == 6 * 3600.0 and cfg.frame_interval == 600.0
    assert cfg.checkpoint_every is None and cfg.checkpoint_wall is None


def test_precedence_preset_file_command_line(tmp_path):
    path = write(tmp_path, """
preset = "paper-3d"
[params]
l0 = 1.5
eta1 = 1e5
doubling_time = "30min"
[run]
seed = 7
t_end = "3h"
frame_interval = "15min"
checkpoint_every = "45min"
checkpoint_wall = "10min"
out = "x.h5"
""")
    cfg = resolve(load_config(path))
    p = cfg.params
    assert (p.l0, p.eta1, p.doubling_time, p.eta0, p.quasi_3d) == (1.5, 1e5, 1800.0, 20.0, False)
    assert (cfg.seed, cfg.t_end, cfg.frame_interval) == (7, 3 * 3600.0, 900.0)
    assert (cfg.checkpoint_every, cfg.checkpoint_wall, cfg.out) == (2700.0, 600.0, "x.h5")
    # The command line wins over the file, the file over the preset.
    cfg = resolve(load_config(path), l0=2.0, overrides=parse_set(["eta1=3e5", "noise=0"]),
                  run={"seed": 3, "t_end": 7200.0, "out": None})
    assert (cfg.params.l0, cfg.params.eta1, cfg.params.noise) == (2.0, 3e5, 0.0)
    assert (cfg.seed, cfg.t_end, cfg.out) == (3, 7200.0, "x.h5")
    assert resolve(load_config(path), preset="paper").params.eta0 == 2000.0


def test_parse_set_types():
    out = parse_set(["eta1=1e5", "quasi_3d=false", "founder_length=none",
                     "contact_law=exact", "doubling_time = 35min"])
    assert out == {"eta1": 1e5, "quasi_3d": False, "founder_length": None,
                   "contact_law": "exact", "doubling_time": "35min"}
    assert resolve(overrides=out).params.doubling_time == 2100.0
    with pytest.raises(ConfigError, match="name=value"):
        parse_set(["eta1"])


@pytest.mark.parametrize("text, match", [
    ("[params]\netaa = 1.0\n", "did you mean 'eta[01]'"),
    ("[parms]\nl0 = 1.0\n", "did you mean 'params'"),
    ("[run]\nt_ned = \"6h\"\n", "did you mean 't_end'"),
    ("[run]\nt_end = 6\n", "needs a unit"),
    ("[run]\nt_end = \"6 parsecs\"\n", "unknown unit"),
    ("[run]\nseed = -1\n", "seed"),
    ("[run]\nseed = 1.5\n", "seed"),
    ("[derived]\nE1 = 3.0\n", "did you mean 'E0'"),
    ("[derived]\nE0 = 1.0\n", "derived values are not settings; set stiffness"),
    ("preset = \"papr\"\n", "did you mean 'paper'"),
    ("preset = 3\n", "preset must be a string"),
    ("params = 3\n", "must be a table"),
    ("[params]\nl0 = [1, 2]\n", "must be a number"),
    ("[params]\nl0 = -1.0\n", "l0=-1.0 is out of range"),
    ("[params]\nl0 = nan\n", "not finite"),
    ("[params]\natol = 0.5\n", "atol"),
    ("[params]\nfounder_length = 9.0\n", "founder_length=9.0 µm is out of range"),
    ("l0 = = 1\n", "not valid TOML"),
])
def test_bad_files_name_what_is_wrong(tmp_path, text, match):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError, match=match) as info:
        resolve(load_config(path))
    assert "\n" not in str(info.value)


def test_missing_and_odd_files(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(tmp_path / "nope.toml")
    with pytest.raises(ConfigError, match="directory"):
        load_config(tmp_path)
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ConfigError, match="TOML|cannot read"):
        load_config(binary)


def test_code_compat_division_length():
    p = resolve(preset="code-compat", overrides={"division_length": 5.0}).params
    assert p.l0 == pytest.approx(1.5 * 0.8) and p.division_length == pytest.approx(5.0 * 0.8)
    with pytest.raises(ConfigError, match="division_length=1.5 is out of range"):
        resolve(preset="code-compat", overrides={"division_length": 1.5})
    with pytest.raises(ConfigError, match="unknown parameter 'division_length'"):
        resolve(preset="paper", overrides={"division_length": 5.0})


@pytest.mark.parametrize("name, kw", [
    ("paper", {}), ("paper", {"l0": 1.2, "overrides": {"eta1": 1e5, "founder_length": 1.1}}),
    ("paper-3d", {}), ("code-compat", {"overrides": {"division_length": 5.0}}),
])
def test_written_toml_reads_back_to_the_same_run(tmp_path, name, kw):
    cfg = resolve(preset=name, run={"seed": 5, "checkpoint_wall": 900.0}, **kw)
    text = cfg.to_toml()
    data = tomllib.loads(text)
    assert set(data) == {"preset", "params", "run", "derived"}
    # Units are stated next to every parameter.
    assert "radius = 0.8" in text or name == "code-compat"
    assert "# spherocylinder radius R [µm]" in text and "[Pa s]" in text
    again = resolve(check_config(data))
    assert again == cfg
    for key, value in cfg.params.derived().items():
        assert math.isclose(data["derived"][key], value, rel_tol=1e-15)


def test_params_to_toml_lists_every_field_and_unset_ones():
    text = params_to_toml(preset("paper"))
    for field in preset("paper").to_dict():
        assert f"{field} = " in text
    assert "# stiffness = (unset)" in text
    assert "[run]" not in text
    assert set(tomllib.loads(text)) == {"preset", "params", "derived"}
    assert set(RUN_DEFAULTS) == {"seed", "t_end", "frame_interval", "checkpoint_every",
                                 "checkpoint_wall", "log_interval", "max_cells", "record", "out"}


def test_one_duration_formatter():
    from verticalization.units import format_duration, parse_duration

    rng = __import__("numpy").random.default_rng(3)
    for value in [1.0, 0.1, 59.999, 90.0, 5400.0, 21600.0, *rng.uniform(0.01, 1e5, 50)]:
        text = format_duration(float(value), "exact")
        assert parse_duration(text) == value, text
    assert [format_duration(v, "exact") for v in (21600.0, 5400.0, 30.0)] == \
        ["6h", "90min", "30s"]
    assert [format_duration(v) for v in (21600.0, 9000.0, 11400.0, 600.0, 12.5)] == \
        ["6 h", "2.5 h", "190 min", "10 min", "12.5 s"]
    assert format_duration(9000.0, digits=2) == "2.50 h"
    assert format_duration(3725.4, "clock") == "1:02:05"
    assert format_duration(float("nan"), "clock") == "?"
    with pytest.raises(ValueError):
        format_duration(1.0, "roman")
