"""The figures' errors and outputs without simulations: Fig. 2c/2d errors from the spread
between runs (planted runs with known per-run means), an SEM of one run is "no error" and
never 0, empty bins of the s8 log profile are not drawn as spikes, the wording of missing
values, and ``figure`` refusing to replace its files without ``--overwrite``."""

from __future__ import annotations

import csv
import math
import re
from types import SimpleNamespace

import numpy as np
import pytest
from click.testing import CliRunner

from verticalization.analysis.reorientation import EventSet, ReorientationEvents
from verticalization.cli.main import cli
from verticalization.figures import panels
from verticalization.figures.base import fmt, mean_sem


class PlantedContext:
    """The part of :class:`~verticalization.figures.base.Context` the panels use, with
    planted groups and per-run analyses."""

    def __init__(self, groups, per_run):
        self.groups, self._per = groups, per_run
        self.runs = [r for g in groups for r in g[1]]
        self.seed = 0

    def per_run(self, i):
        return self._per[i]

    def group(self, l0):
        return min(self.groups, key=lambda g: abs(g[0] - l0))


def events_of_run(rng, mean_lr, mean_l, n=200, spread=0.01, share=0.8):
    """One run's events: lengths around ``mean_lr`` (tiny spread), horizontal lengths
    around ``mean_l``, a fraction ``share`` of them 1 min after the cell's birth."""
    t = np.sort(rng.uniform(3600.0, 7200.0, n))
    young = np.arange(n) < round(share * n)
    birth = np.where(young, t - 60.0, t - 1800.0)
    es = EventSet(t, rng.normal(0.0, 20.0, (n, 2)), np.zeros(2), 4.0,
                  lengths=rng.normal(mean_lr, spread, n), birth_times=birth)
    return ReorientationEvents.from_event_sets([es], rng.normal(mean_l, spread, 5 * n))


def planted_2c():
    rng = np.random.default_rng(11)
    # l0 = 1: two runs whose means differ by 1 µm (the events of each are tightly spread);
    # l0 = 2: a single run
    g1 = [events_of_run(rng, 2.0, 3.0), events_of_run(rng, 3.0, 4.0, share=0.6)]
    g2 = [events_of_run(rng, 4.0, 5.0)]
    groups = []
    for l0, per in ((1.0, g1), (2.0, g2)):
        ev = ReorientationEvents.combine(per)
        rep = {"mean_reorientation_length_um": ev.mean_reorientation_length,
               "mean_horizontal_length_um": ev.mean_horizontal_length,
               "n_events": ev.n_events, "share_events_after_division": ev.share_after_division}
        groups.append((l0, [object()] * len(per), rep, {"events": ev}))
    return PlantedContext(groups, [[{"events": e, "avalanches": None} for e in g]
                                   for g in (g1, g2)])


def read_csv(path):
    return list(csv.DictReader(path.open()))


def test_fig_2c_errors_are_the_spread_between_runs(tmp_path):
    ctx = planted_2c()
    files, st = panels.fig_2c(ctx, tmp_path)
    rows = read_csv(tmp_path / "2c.csv")
    r1, r2 = rows
    # two runs with means near 2 and 3 µm: mean 2.5, SEM over runs 0.5 -- pooling the 400
    # events would give about 0.025 (the events of one run are not independent samples)
    assert float(r1["mean_l_r_um"]) == pytest.approx(2.5, abs=0.01)
    assert float(r1["mean_l_r_error_um"]) == pytest.approx(0.5, abs=0.01)
    pooled = ReorientationEvents.combine([p["events"] for p in ctx.per_run(0)]).lengths
    assert float(r1["mean_l_r_error_um"]) > 10 * pooled.std(ddof=1) / math.sqrt(pooled.size)
    assert float(r1["mean_l_error_um"]) == pytest.approx(0.5, abs=0.01)
    # paired by run: <l> - <l_r> = 1 in each run, so its SEM is tiny and the verdict is yes
    # for l0 = 1 (but l0 = 2 has one run: no SEM, so the whole statement is unresolved)
    assert float(r1["mean_l_minus_l_r_um"]) == pytest.approx(1.0, abs=0.01)
    assert float(r1["mean_l_minus_l_r_error_um"]) < 0.01 and r1["n_runs"] == "2"
    assert r2["n_runs"] == "1" and r2["mean_l_r_error_um"] == "" and r2["mean_l_error_um"] == ""
    assert st[0].agree == "unresolved" and "the SEM over runs" in st[0].criterion
    assert "l0 2: 4.00 (no error: too few runs or events)" in st[0].ours
    # the share after division: per run 0.8 and 0.6 -> 0.7 ± 0.1 over 2 runs
    assert "0.70 ± 0.10 within 5 min of birth at l0 = 1 µm (mean over 2 runs" in st[1].ours
    assert st[1].agree == "unresolved"  # 0.7 - 12.7 x 0.1 is not above 1/2
    # with l0 = 2 dropped, every l0 has two runs and the paired verdict decides
    ctx.groups, ctx._per = ctx.groups[:1], ctx._per[:1]
    _, st = panels.fig_2c(ctx, tmp_path)
    assert st[0].agree == "yes"


def test_fig_2d_errors_are_the_spread_between_runs(tmp_path):
    def av(mean, null):
        return SimpleNamespace(mean_size=mean, null_mean_size=null, sizes=np.ones(5),
                               null_sizes=np.ones(50))

    per = [[{"events": None, "avalanches": av(1.0, 1.0)},
             {"events": None, "avalanches": av(3.0, 1.0)}],
           [{"events": None, "avalanches": av(2.0, 1.2)},
            {"events": None, "avalanches": av(2.2, 1.0)},
            {"events": None, "avalanches": av(2.4, 1.1)}],
           [{"events": None, "avalanches": av(5.0, 1.0)}]]
    groups = [(l0, [object()] * len(p), {}, {}) for l0, p in zip((1.0, 1.5, 2.0), per)]
    files, st = panels.fig_2d(PlantedContext(groups, per), tmp_path)
    rows = read_csv(tmp_path / "2d.csv")
    assert [r["n_runs"] for r in rows] == ["2", "3", "1"]
    assert float(rows[0]["mean_N"]) == 2.0 and float(rows[0]["mean_N_error"]) == 1.0
    m, e = mean_sem([2.0, 2.2, 2.4])
    assert float(rows[1]["mean_N_error"]) == pytest.approx(e)
    d, de = mean_sem([0.8, 1.2, 1.3])
    assert float(rows[1]["mean_N_minus_null"]) == pytest.approx(d)
    assert float(rows[1]["mean_N_minus_null_error"]) == pytest.approx(de)
    assert rows[2]["mean_N_error"] == "" and rows[2]["mean_N_minus_null_error"] == ""  # one run
    assert st[1].agree == "unresolved" and "3 runs" in st[1].ours
    assert "from 3 of 3 l0 values" in st[0].ours


def test_an_sem_of_one_run_is_no_error_never_zero():
    assert math.isnan(mean_sem([3.2])[1]) and mean_sem([3.2, 3.2])[1] == 0.0
    assert fmt(3.2, math.nan, ".2f", "µm/h") == "3.20 µm/h (no error: too few runs or events)"


def test_missing_values_read_correctly():
    assert fmt(math.nan, 1.0, unit="min") == "not measurable"
    assert fmt(None, None, unit="min") == "not measurable"
    assert fmt(12.0, 3.0, ".0f", "min") == "12 ± 3 min"
    assert fmt(12.0, None, ".0f", "min") == "12 min"
    assert panels._tf_text({"facilitation_time_min": None,
                            "facilitation_time_reason": "too few near pairs"}) == \
        "t_f unresolved: too few near pairs"
    assert panels._tf_text({"facilitation_time_min": 0.125}) == "t_f = 0.125 min"


def test_s8_log_profile_draws_no_spikes_at_empty_bins():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_edges = np.arange(0.0, 601.0, 60.0)
    data = np.array([5e-2, 0.0, 3e-3, 0.0, 0.0, 2e-3, 1e-3, 0.0, 4e-3, 2e-3])
    null = np.array([2e-2, 4e-3, 3e-3, 2e-3, 3e-3, 2e-3, np.nan, 2e-3, 3e-3, 2e-3])
    corr = SimpleNamespace(t_edges=t_edges, profile_times=0.5 * (t_edges[1:] + t_edges[:-1]),
                           near_profile=data, near_profile_null=null,
                           facilitation_time=90.0, near_distance_used=3.6)
    fig, ax = plt.subplots()
    panels._log_profile(ax, corr)
    drawn = [ln for ln in ax.get_lines() if ln.get_transform() == ax.transData and
             ln.get_linestyle() != "None" and len(ln.get_ydata()) > 2]
    assert len(drawn) == 2
    for ln in drawn:
        y = np.asarray(ln.get_ydata(), float)
        assert np.all(np.isnan(y) | (y > 0))  # no point at 0: no line down to the axis
    ev, nu = drawn
    assert np.array_equal(np.isnan(ev.get_ydata()), data <= 0)
    marks = [ln for ln in ax.get_lines() if ln.get_marker() == "v"]
    assert [len(m.get_xdata()) for m in marks] == [4, 1]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "events: empty bin (4)" in labels and any("unbinned fit" in x for x in labels)
    assert ax.get_yscale() == "log" and "1-min bins" in ax.get_xlabel()
    plt.close(fig)


def test_figure_refuses_to_replace_its_files_without_overwrite(tmp_path):
    def invoke(args, code):
        res = CliRunner().invoke(cli, args)
        assert res.exit_code == code, (res.output, res.exception)
        return res

    args = ["figure", "s4", "--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "f"),
            "--quiet"]
    invoke(args, 0)
    png = tmp_path / "f" / "s4.png"
    before = png.read_bytes()
    res = invoke(args, 2)
    line = res.output.strip()
    assert "\n" not in line and line.startswith("error: figure s4: ")
    assert re.search(r"s4\.(pdf|png|csv|md) exists already", line) and "--overwrite" in line
    assert png.read_bytes() == before
    (tmp_path / "f" / "s4.pdf").unlink()
    (tmp_path / "f" / "s4.png").unlink()
    res = invoke(args, 2)  # any one of its files is enough
    assert "s4.csv exists already" in res.output
    invoke(args + ["--overwrite"], 0)
    assert png.exists()


def test_fig_4b_error_is_not_a_chance_agreement_of_two_runs(tmp_path):
    """The quick Fig. 4b at l0 = 1 µm: two runs at 3.2447 and 3.2458 µm/h (fit errors 0.074
    and 0.047) gave an SEM of 0.0005 µm/h, '± 0 %'.  The error is the larger of the SEM
    and the error of the mean the fits give; one run has none (unresolved)."""
    m, sem, fit, err, n = panels.mean_over_runs([3.24473, 3.24583], [0.07448, 0.04680])
    assert n == 2 and sem == pytest.approx(0.00055, abs=1e-5)
    assert fit == pytest.approx(math.hypot(0.07448, 0.04680) / 2) and err == fit
    m, sem, fit, err, n = panels.mean_over_runs([3.0, 4.0, 5.0], [0.01, 0.01, 0.01])
    assert err == sem == pytest.approx(1 / math.sqrt(3))
    m, sem, fit, err, n = panels.mean_over_runs([3.2, math.nan], [0.07, math.nan])
    assert n == 1 and math.isnan(sem) and math.isnan(err) and m == 3.2
    groups = [(l0, [object()] * len(v), {"expansion_speeds_um_per_h": v,
                                          "expansion_speed_fit_errors_um_per_h": e}, {})
              for l0, v, e in ((1.0, [3.24473, 3.24583], [0.07448, 0.04680]),
                               (1.5, [3.9], [0.05]), (2.0, [4.0, 4.2], [0.05, 0.05]))]
    ctx = PlantedContext(groups, [])
    ctx.fit = None
    files, st = panels.fig_4b(ctx, tmp_path)
    rows = read_csv(tmp_path / "4b.csv")
    assert float(rows[0]["c_abm_error"]) == pytest.approx(math.hypot(0.07448, 0.04680) / 2)
    assert float(rows[0]["c_abm_sem_over_runs"]) < 0.001
    assert rows[1]["c_abm_error"] == "" and rows[1]["n_runs"] == "1"
    assert float(rows[2]["c_abm_error"]) == pytest.approx(0.1)


def test_a_figure_is_not_drawn_from_part_of_an_ensemble_another_sweep_is_running(tmp_path,
                                                                                   monkeypatch):
    """With the locks, a second sweep leaves the points a first one holds; the figure must
    then say so rather than draw the finished runs alone."""
    from verticalization.figures import SIZES
    from verticalization.figures.base import Context

    monkeypatch.setitem(SIZES, "one", {"l0": [2.0], "seeds": [1], "t_end": "1h"})
    ctx = Context(tmp_path, "one")
    ctx.status = {"points": [{"name": "l0=2_seed=1_t_end=1h", "status": "running",
                              "locked_by": "node7:99 (started x)", "path": None}]}
    with pytest.raises(Exception, match=r"1 of the 1 runs of --size one .* are not finished: "
                                        r"another sweep .*locked by node7:99"):
        ctx.groups


def test_a_small_error_is_not_printed_as_zero():
    assert fmt(3.377, 0.00285, ".2f", "µm") == "3.38 ± 0.003 µm"
    assert fmt(3.377, 0.0, ".2f") == "3.38 ± 0.00"  # a true zero stays zero


def test_two_runs_agreeing_by_chance_keep_the_error_their_own_statistics_give():
    # equal means, each run's mean known to 0.5: the SEM over runs (0) is not the error
    m, err, n = panels._run_stats([2.0, 2.0], [0.5, 0.5])
    assert (m, n) == (2.0, 2) and err == pytest.approx(math.hypot(0.5, 0.5) / 2)
    m, err, n = panels._run_stats([1.0, 3.0], [0.01, 0.01])  # the spread dominates
    assert err == pytest.approx(1.0)
    assert math.isnan(panels._run_stats([1.0], [0.1])[1])  # one run: no error
