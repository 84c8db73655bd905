"""Fig. 4c predicted by the full-3D model: its sweep, the interpolation at fixed volumes on
planted series, and a tiny ensemble that draws the figure and its statements."""

from __future__ import annotations

import csv
import math
import re

import numpy as np
import pytest

from verticalization.figures import SIZES, make_figure
from verticalization.figures.shape import VOLUMES, _at_volumes, c4_settings, c4_spec
from verticalization.sweeps.spec import parse_sweep

pytest.importorskip("distributed")


@pytest.mark.parametrize("size", ["quick", "paper"])
def test_4c_sweep_is_full_3d_by_l0_and_seed(size, tmp_path):
    c = c4_settings(size)
    spec = parse_sweep(c4_spec(size))
    seen = set()
    for name, values in spec.points:
        cfg = spec.resolve(values, tmp_path / name / "run.h5")
        assert cfg.preset == "paper-3d" and not cfg.params.quasi_3d
        assert cfg.frame_interval == 600.0
        seen.add((cfg.params.l0, cfg.seed))
    assert seen == {(l0, s) for l0 in c["l0"] for s in c["seeds"]}


def test_aspect_ratios_are_read_at_fixed_volumes_in_log_v():
    v = np.array([50.0, 150.0, 600.0, 3000.0])
    y = np.log(v)  # linear in log V: interpolation is exact
    got = _at_volumes(v, y)
    for k, vs in enumerate(VOLUMES):
        if 50.0 <= vs <= 3000.0:
            assert got[k] == pytest.approx(math.log(vs))
        else:
            assert math.isnan(got[k])
    # order of the samples does not matter; NaN samples are skipped
    perm = np.array([2, 0, 3, 1])
    np.testing.assert_allclose(_at_volumes(v[perm], y[perm]), got)
    assert np.isnan(_at_volumes(np.array([10.0]), np.array([1.0]))).all()


@pytest.fixture
def tiny(monkeypatch):
    monkeypatch.setitem(SIZES, "tiny4c", {"l0": [1.0], "seeds": [1], "t_end": "1h",
                                          "c4_l0": [1.0, 2.0], "c4_seeds": [1, 2],
                                          "c4_t_end": "4h"})
    return "tiny4c"


def test_tiny_4c_draws_its_statements_from_its_own_sweep(tiny, tmp_path):
    runs, out = tmp_path / "runs", tmp_path / "fig"
    res = make_figure("4c", runs, out, tiny, workers=2, progress=False)
    for ext in ("pdf", "png", "csv", "md"):
        assert (out / f"4c.{ext}").stat().st_size > 0, ext
    # only its own sweep was run
    assert (runs / "4c").is_dir() and not any(p.name.startswith("l0=") for p in runs.iterdir())
    rows = [r for r in res["table"].splitlines() if r.startswith("| ") and "statement" not in r]
    assert len(rows) == 4
    for row in rows:
        cells = re.split(r"(?<!\\)\|", row)
        assert cells[5].strip().split()[0] in ("yes", "no", "unresolved")
    with (out / "4c.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 2 * 2 * len(VOLUMES)
    # 4 h colonies span the smallest volume: its aspect ratios are positive numbers
    first = [r for r in table if float(r["volume_um3"]) == VOLUMES[0]]
    assert all(float(r["aspect_fit_3V_over_2RB3"]) > 0 and float(r["aspect_top"]) > 0
               for r in first)
