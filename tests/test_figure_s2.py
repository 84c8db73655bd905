"""Supplementary Fig. 2 (full 3D against quasi-3D): its own sweep has the Supplement's
parameters per ratio, its measures have known answers on planted frames, and a tiny
ensemble draws the figure (PNG, PDF, CSV, table) from runs that a second call reuses."""

from __future__ import annotations

import csv
import json
import math
import re

import numpy as np
import pytest

from verticalization.figures import SIZES, FIGURES, make_figure
from verticalization.figures.quasi3d import (RATIOS, _frame_summary, eta1_of, s2_settings,
                                             s2_spec, welch)
from verticalization.sweeps.spec import parse_sweep

pytest.importorskip("distributed")


@pytest.mark.parametrize("size, seeds", [("quick", [1, 2]), ("paper", [1, 2, 3, 4, 5])])
def test_s2_sweep_has_the_supplements_parameters_per_ratio(size, seeds, tmp_path):
    spec = parse_sweep(s2_spec(size))
    full, removal = {}, []
    for name, values in spec.points:
        cfg = spec.resolve(values, tmp_path / name / "run.h5")
        p = cfg.params
        assert p.l0 == 1.0 and cfg.t_end == 250 * 60.0 and cfg.frame_interval == 600.0
        if values.get("preset") == "paper":            # quasi-3D at the full-3D viscosities
            assert p.quasi_3d and p.eta0 == 20.0 and p.eta1 == 2.0e5 and p.integrator == "rkc"
            removal.append(cfg.seed)
            continue
        assert cfg.preset == "paper-3d" and not p.quasi_3d and p.integrator == "rkc"
        assert p.eta0 == 20.0
        full.setdefault(p.eta0 / p.eta1, []).append(cfg.seed)
        # the folder names carry eta1 in shortest form
        assert re.fullmatch(r"eta1=(2e\+06|200000|20000|2000)_l0=1_seed=\d+_t_end=250min",
                            name), name
    assert sorted(full) == pytest.approx(sorted(RATIOS), rel=1e-12)
    assert all(s == seeds for s in full.values()) and removal == seeds
    assert [eta1_of(r) for r in RATIOS] == [2.0e6, 2.0e5, 2.0e4, 2.0e3]
    assert s2_settings(size) == (seeds, "250min")


def test_welch_difference_and_degrees_of_freedom():
    from scipy.stats import t

    d, e, k = welch((1.0, 0.3, 4), (0.5, 0.4, 6))
    assert d == pytest.approx(0.5) and e == pytest.approx(0.5)
    dof = 0.25 ** 2 / (0.3 ** 4 / 3 + 0.4 ** 4 / 5)
    assert k == pytest.approx(t.ppf(0.975, dof))
    # equal errors and sizes: 2 (n - 1) degrees of freedom
    assert welch((0.0, 0.1, 5), (0.0, 0.1, 5))[2] == pytest.approx(t.ppf(0.975, 8))
    assert math.isnan(welch((1.0, math.nan, 1), (0.5, 0.4, 6))[1])


def _planted(nz_surface, seed, radius=0.5):
    """One frame: surface cells of verticality ``nz_surface`` standing on the surface, a
    vertical cell resting one layer up (not surface-adhered) and a horizontal one above."""
    from verticalization.analysis.data import RunData

    n = len(nz_surface)
    nz = np.array([*nz_surface, 0.9, 0.0])
    director = np.stack([np.sqrt(1 - nz ** 2), np.zeros_like(nz), nz], axis=1)
    length = np.full(nz.size, 2.0)
    z = radius + 0.5 * length * nz                  # lowest centre-line point at R
    z[n:] += 4.0 * radius                            # the two above: lifted by 2 diameters
    pos = np.stack([np.arange(nz.size) * 3.0, np.zeros(nz.size), z], axis=1)
    frame = {"position": pos, "director": director, "length": length}
    return RunData([0.0, 600.0], [frame, frame], radius, seed=seed)


def test_frame_measures_on_planted_cells():
    a = _planted([0.0, 0.1, 0.6, 0.8], 1)
    b = _planted([0.2, 0.7, 0.7, 0.9, 1.0], 2)
    s = _frame_summary([a, b], 600.0)
    assert s["n_surface"] == [4, 5] and s["n_cells"] == [6, 7]
    assert s["fv"] == pytest.approx([0.5, 0.8])
    assert s["nz"] == pytest.approx([0.7, 0.825])
    assert s["w"] == pytest.approx([np.std([0.6, 0.8], ddof=1),
                                    np.std([0.7, 0.7, 0.9, 1.0], ddof=1)])
    m, e, n = s["fv_stat"]
    assert (m, e, n) == pytest.approx((0.65, 0.15, 2))
    # the pooled density integrates to 1 and holds all 9 surface cells
    assert s["pooled"].n_cells == 9
    assert float(np.sum(s["pooled"].density * np.diff(s["edges"]))) == pytest.approx(1.0)
    assert float(np.sum(s["mean_density"] * np.diff(s["edges"]))) == pytest.approx(1.0)


@pytest.fixture
def tiny(monkeypatch):
    # two l0 of which the figure reads only l0 = 1 µm; full-3D runs to 30 min
    monkeypatch.setitem(SIZES, "tiny2", {"l0": [1.0, 2.0], "seeds": [1, 2], "t_end": "40min",
                                         "s2_t_end": "30min", "s2_seeds": [1, 2]})
    return "tiny2"


def test_tiny_s2_draws_from_its_own_sweep_and_reuses_it(tiny, tmp_path):
    runs, out = tmp_path / "runs", tmp_path / "fig"
    res = make_figure("s2", runs, out, tiny, workers=2, progress=False)
    for ext in ("pdf", "png", "csv", "md"):
        assert (out / f"s2.{ext}").stat().st_size > 0, ext
    table = (out / "s2.md").read_text()
    rows = [r for r in table.splitlines() if r.startswith("| ") and "statement" not in r]
    assert len(rows) == 5
    for row in rows:
        cells = re.split(r"(?<!\\)\|", row)
        assert len(cells) == 8 and cells[5].strip().split()[0] in ("yes", "no", "unresolved")
    assert "t = 30 min" in table and "the paper states no number" in table
    # the figure's own sweep: 4 ratios x 2 seeds in full 3D, 2 quasi-3D at eta0 = 20 Pa s
    manifest = json.loads((runs / "s2" / "manifest.json").read_text())
    assert len(manifest["points"]) == 10
    # of the size's sweep only l0 = 1 µm was run
    main = json.loads((runs / "manifest.json").read_text())
    assert sorted(p["name"] for p in main["points"]) == [
        "l0=1_seed=1_t_end=40min", "l0=1_seed=2_t_end=40min"]
    rows = list(csv.DictReader((out / "s2.csv").open()))
    series = {r["series"] for r in rows}
    assert series == {*(f"full-3D ratio={r:g}" for r in RATIOS), "quasi-3D main text",
                      "quasi-3D at full-3D viscosities"}
    for name in series:
        sel = [r for r in rows if r["series"] == name]
        assert len(sel) == 20 and {r["time_min"] for r in sel} == {"30"}
        dens = np.array([float(r["P_pooled"]) for r in sel])
        assert float(np.sum(dens * 0.05)) == pytest.approx(1.0)
    q = [r for r in rows if r["series"] == "quasi-3D main text"][0]
    assert float(q["eta0_Pa_s"]) == 2000.0 and q["n_runs"] == "2"
    assert res["statements"][0].source.startswith("Supplement")
    # a second figure reuses every run
    files = sorted(runs.glob("**/run.h5"))
    before = [(p.stat().st_mtime_ns, p.stat().st_size) for p in files]
    make_figure("s2", runs, tmp_path / "again", tiny, workers=2, progress=False)
    assert [(p.stat().st_mtime_ns, p.stat().st_size) for p in files] == before
    assert "s2" in FIGURES and FIGURES["s2"].available
