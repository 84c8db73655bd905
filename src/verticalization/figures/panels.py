"""The figures of the paper, drawn from engine runs (through :class:`~.base.Context`) and the
theory: thin adapters over the analysis objects' ``plot`` methods.

Every ``fig_*`` returns ``(files, statements)``: the PDF, PNG and CSV it wrote and its
rows of the comparison with the paper.  The paper's side of a statement is quoted from its
text (the source names the figure and the passage); our side is measured here, with its
uncertainty, and the verdict follows the criterion written next to it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .base import Context, Statement, fmt, mean_sem, save, write_csv

H = 3600.0


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _slope(x, y) -> tuple[float, float, int]:
    """Least-squares slope, its standard error and the residual degrees of freedom n - 2
    (NaN slope and error with fewer than 3 points)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 3 or np.ptp(x) == 0:
        return math.nan, math.nan, max(x.size - 2, 0)
    A = np.vstack([x, np.ones_like(x)]).T
    coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = x.size - 2
    s2 = float(np.sum((y - A @ coef) ** 2)) / dof
    cov = s2 * np.linalg.inv(A.T @ A)
    return float(coef[0]), float(math.sqrt(cov[0, 0])), dof


def _t95(dof: int) -> float:
    """Student's t at 97.5 % for ``dof`` degrees of freedom: a slope whose error comes
    from the residuals of n points is significant (two-sided 5 %) beyond t SE, not 2 SE
    (t = 12.7 for 3 points, 2.78 for 6; about 2 for many)."""
    from scipy.stats import t

    return float(t.ppf(0.975, dof)) if dof >= 1 else math.nan


def _title(ax, text: str) -> None:
    """Put ``text`` before the title an analysis plot gave the axes (if any)."""
    old = ax.get_title()
    ax.set_title(f"{text}: {old}" if old else text, fontsize=8)


def _verdict(value: float, err: float, test) -> str:
    if not (math.isfinite(value) and math.isfinite(err)):
        return "unresolved"
    return test(value, err)


def _sign(v: float, e: float, k: float = 2.0) -> str:
    """"yes" if ``v > k e``, "no" if ``v < -k e``, else "unresolved"."""
    if not math.isfinite(k):
        return "unresolved"
    return "yes" if v > k * e else ("no" if v < -k * e else "unresolved")


def _slope_criterion(what: str, dof: int) -> str:
    if dof < 1:
        return (f"slope of {what} (least squares) against t SE: needs at least 3 points, "
                f"so unresolved here")
    return (f"slope of {what} (least squares) > t SE: yes; < -t SE: no; else unresolved "
            f"(t = {_t95(dof):.3g}: Student's 97.5 % point for n - 2 = {dof} degrees of "
            f"freedom)")


def _point_only(holds: bool, yes: str, no: str) -> str:
    """The note of a verdict left unresolved for want of an error: what the point
    estimates alone say."""
    return f"point estimates only: {yes if holds else no}"


def _all(pairs) -> str:
    """"yes" if every (difference, SE) is > 2 SE, "no" if one is < -2 SE, else unresolved."""
    if not pairs or any(not (math.isfinite(d) and math.isfinite(e)) for d, e in pairs):
        return "unresolved"
    if any(d < -2 * e for d, e in pairs):
        return "no"
    return "yes" if all(d > 2 * e for d, e in pairs) else "unresolved"


def _within(rel, bound, tol: float) -> str:
    """"no" if one ``|rel| > tol + bound`` (``bound``: the half-width of its interval),
    "yes" if every ``rel`` and ``bound`` is known and none is beyond, else "unresolved"
    (a missing value, or a value without an error, decides nothing)."""
    rel, bound = np.asarray(rel, float), np.asarray(bound, float)
    ok = np.isfinite(rel)
    known = ok & np.isfinite(bound)
    if np.any(np.abs(rel[known]) > tol + bound[known]):
        return "no"
    return "yes" if ok.size and known.all() else "unresolved"


def _pooled_events(ctx: Context):
    from ..analysis.reorientation import ReorientationEvents

    sets = [objs["events"] for _, _, _, objs in ctx.groups if "events" in objs]
    return ReorientationEvents.combine(sets) if sets else None


def _by_l0(ctx: Context, key: str):
    return np.array([math.nan if rep.get(key) is None else float(rep[key])
                     for _, _, rep, _ in ctx.groups])


def _fit_groups(ctx: Context) -> dict[float, dict]:
    fit = ctx.fit
    return {} if fit is None else {float(g["l0_um"]): g for g in fit.groups}


# --- Fig. 1c ----------------------------------------------------------------------------
def fig_1c(ctx: Context, out: Path):
    from ..params import preset

    l0, runs, rep, objs = ctx.group(preset("paper").l0)
    plt = _plt()
    f, axes = plt.subplots(1, 2, figsize=(9.0, 3.6), constrained_layout=True,
                           gridspec_kw={"width_ratios": [1.5, 1]})
    objs["kymograph"].plot(axes[0])
    _title(axes[0], f"a  vertical fraction, l0 = {l0:g} µm, {len(runs)} run(s)")
    objs["orientation"].plot(axes[1])
    _title(axes[1], "b  P(n_z) of surface cells")
    files = save(f, out, "1c")
    k = objs["kymograph"]
    r = 0.5 * (k.r_edges[1:] + k.r_edges[:-1])
    t = 0.5 * (k.t_edges[1:] + k.t_edges[:-1]) / 60.0
    rows = [(float(ti), float(ri), float(k.fraction[i, j]), float(k.edge_radius[i]))
            for i, ti in enumerate(t) for j, ri in enumerate(r)]
    files.append(write_csv(out / "1c.csv", ["time_min", "radius_um", "vertical_fraction",
                                            "edge_radius_um"], rows))
    onset, sem = rep["onset_time_min"], rep["onset_time_sem_min"]
    frame_min = float(np.median(np.diff(runs[0].times))) / 60.0 if runs[0].n_frames > 1 \
        else math.nan
    # onsets are frame times: the SEM over runs can be 0; the error used is
    # max(SEM, frame interval / 2)
    err = max(sem if sem is not None and math.isfinite(sem) else 0.0, frame_min / 2.0)
    st = [Statement(
        "Cells near the centre begin to reorient after about three hours",
        "main text, 'Biofilm radius and vertical ordering spread linearly over time' "
        "(Fig. 1c, experiment; Fig. 1d, model)", "about 180 min",
        f"onset {fmt(onset, err, '.0f', 'min')} (error: the larger of the SEM over "
        f"{len(runs)} runs, {fmt(sem if sem is not None else math.nan, None, '.2g', 'min')}, "
        f"and half the frame interval of {frame_min:g} min; l0 = {l0:g} µm)",
        _verdict(onset if onset is not None else math.nan, err,
                 lambda v, e: "yes" if 120 <= v + 2 * e and v - 2 * e <= 240 else "no"),
        "onset ± 2 max(SEM, half a frame interval) overlaps 2-4 h ('about three hours')")]
    return files, st


# --- Fig. 2a, 2b ------------------------------------------------------------------------
def _fig_2ab(ctx: Context, out: Path, kind: str):
    ev = _pooled_events(ctx)
    name = "2a" if kind == "pressure" else "2b"
    if ev is None or ev.n_events == 0:
        return [], [Statement(f"Fig. {name}", f"Fig. {name}", "-", "no reorientation events",
                              "unresolved", "needs events")]
    plt = _plt()
    f, ax = plt.subplots(figsize=(5.0, 3.8), constrained_layout=True)
    ev.plot(ax, kind)
    ax.set_title(f"{name}  all events, {ev.n_events} from {len(ctx.runs)} runs "
                 f"(l0 = {', '.join(f'{g[0]:g}' for g in ctx.groups)} µm)", fontsize=8,
                 loc="left")
    files = save(f, out, name)
    edges = ev.length_edges
    centres = 0.5 * (edges[1:] + edges[:-1])
    from ..theory.plots import threshold_curves_closed

    params = ctx.runs[0].params
    theory = threshold_curves_closed(params, np.maximum(centres, 0.05))
    if kind == "pressure":
        rows = zip(centres, ev.mean_pressure_by_length, theory["p_cf"])
        files.append(write_csv(out / "2a.csv", ["length_um", "mean_p_r_pN_per_um",
                                                "theory_p_t_pN_per_um"], rows))
        s, se, dof = _slope(ev.lengths, ev.pressures)
        short = np.flatnonzero(np.isfinite(ev.mean_pressure_by_length))
        ratio = (ev.mean_pressure_by_length[short[0]] / theory["p_cf"][short[0]]
                 if short.size else math.nan)
        st = [Statement("<p_r> increases with cell length l", "main text, 'Mechanical "
                        "instabilities cause cell verticalization' (Fig. 2a)", "increases",
                        f"slope d p_r/d l = {fmt(s, se, unit='pN/µm²')} ({ev.n_events} events)",
                        _verdict(s, se, lambda v, e: _sign(v, e, _t95(dof))),
                        _slope_criterion("p_r on l over events", dof)),
              Statement("p_t agrees with <p_r> for short cells", "main text (Fig. 2a)",
                        "good agreement", f"<p_r>/p_t = {ratio:.2f} in the shortest "
                        f"populated bin (l = {centres[short[0]]:.1f} µm)" if short.size
                        else "no bin with 3 events", "unresolved" if not short.size else
                        ("yes" if 0.5 <= ratio <= 2.0 else "no"),
                        "ratio within a factor 2")]
    else:
        rows = zip(centres, ev.mean_log_torque_by_length)
        files.append(write_csv(out / "2b.csv", ["length_um", "mean_log10_tau_r_pN_um"], rows))
        ok = (ev.torques > 0) & np.isfinite(ev.lengths) & (ev.lengths > 0)
        long = ok & (ev.lengths >= np.median(ev.lengths[ok])) if ok.any() else ok
        s, se, dof = _slope(np.log10(ev.lengths[long]), np.log10(ev.torques[long]))
        k = _t95(dof)
        st = [Statement("<tau_r> ~ l^2 for long cells", "main text, 'Mechanical "
                        "instabilities cause cell verticalization' (Fig. 2b)", "exponent 2",
                        f"exponent {fmt(s, se, '.2f')} (events with l above the median, "
                        f"{int(long.sum())})",
                        _verdict(s, se * k, lambda v, e: "yes" if abs(v - 2) <= e else "no"),
                        f"|exponent - 2| <= t SE (log-log least squares; t = {k:.3g}, "
                        f"Student's 97.5 % point for {dof} degrees of freedom)")]
    return files, st


def fig_2a(ctx, out):
    return _fig_2ab(ctx, out, "pressure")


def fig_2b(ctx, out):
    return _fig_2ab(ctx, out, "torque")


# --- Fig. 2c, 2d ------------------------------------------------------------------------
def _run_stats(values, errors=None) -> tuple[float, float, int]:
    """Mean over runs of per-run values, its error and the number of runs with a value.

    Each run is one independent sample (its events are correlated): the error is the SEM
    over runs, but not less than the error of the mean that the runs' own statistics give
    (``errors``, e.g. each run's SE over its events; see :func:`mean_over_runs`: two runs
    can agree by chance); NaN for fewer than two runs."""
    m, _, _, err, n = mean_over_runs(values, errors)
    return m, err, n


def _se(x) -> float:
    """Standard error of the mean of the finite values of ``x`` (NaN for fewer than 2)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else math.nan


def _all_runs(rows) -> str:
    """Verdict of "d > 0 at every l0" from (d, its error over runs, n runs) rows: "yes" if
    every d > t SE, "no" if one d < -t SE, else "unresolved" (t: Student's 97.5 % point for
    n - 1 degrees of freedom; fewer than 2 runs give no error and decide nothing)."""
    return _all([(d, e * _t95(n - 1) if n > 1 else math.nan) for d, e, n in rows])


def _runs_criterion(what: str) -> str:
    return (f"{what} > t SE at every l0: yes; < -t SE at one: no; else unresolved (per-run "
            f"values; SE: the SEM over runs, or the error the runs' own statistics give if "
            f"larger; t: Student's 97.5 % point for n - 1 degrees of freedom with n runs)")


def fig_2c(ctx: Context, out: Path):
    """Mean reorientation length and mean length against l0.  Every run is one sample:
    the points are means over runs of each run's mean, the errors SEMs over runs (the
    events of one biofilm are correlated, so pooling them would understate the error),
    but not less than the runs' own SEs give (:func:`_run_stats`)."""
    plt = _plt()
    l0 = np.array([g[0] for g in ctx.groups])
    rows = []  # per l0: <l_r>, SEM, n, <l>, SEM, n, <l> - <l_r>, SEM, n, pooled <l_r>
    for i, (_, runs, rep, _) in enumerate(ctx.groups):
        evs = [p["events"] for p in ctx.per_run(i)]
        lr = [e.mean_reorientation_length if e is not None and e.n_events else math.nan
              for e in evs]
        lh = [e.mean_horizontal_length if e is not None else math.nan for e in evs]
        lr_e = [_se(e.lengths) if e is not None else math.nan for e in evs]
        lh_e = [_se(e.horizontal_lengths) if e is not None else math.nan for e in evs]
        pooled = rep.get("mean_reorientation_length_um")
        rows.append((*_run_stats(lr, lr_e), *_run_stats(lh, lh_e),
                     *_run_stats([b - a for a, b in zip(lr, lh)],
                                 [math.hypot(a, b) for a, b in zip(lr_e, lh_e)]),
                     math.nan if pooled is None else float(pooled)))
    r = np.array(rows, dtype=float).reshape(-1, 10)
    lr, lr_se, lh, lh_se = r[:, 0], r[:, 1], r[:, 3], r[:, 4]
    f, axes = plt.subplots(1, 2, figsize=(9.0, 3.6), constrained_layout=True)
    axes[0].errorbar(l0, lr, yerr=lr_se, fmt="o-", color="#c8373d", capsize=3,
                     label=r"$\langle\ell_r\rangle$")
    axes[0].errorbar(l0, lh, yerr=lh_se, fmt="o-", color="0.5", capsize=3,
                     label=r"$\langle\ell\rangle$")
    axes[0].set_xlabel(r"initial cell cylinder length $\ell_0$ [µm]")
    axes[0].set_ylabel("cell cylinder length [µm]")
    axes[0].legend(fontsize=8, frameon=False)
    n_runs = sorted({int(n) for n in r[:, 2]})
    _title(axes[0], f"c  mean over runs of each run's mean (error over "
                    f"{'/'.join(map(str, n_runs))} runs)")
    g1 = ctx.group(1.0)
    if "events" in g1[3]:
        g1[3]["events"].plot(axes[1], "lengths")
    _title(axes[1], f"inset  lengths at l0 = {g1[0]:g} µm, all runs")
    files = save(f, out, "2c")
    share = _by_l0(ctx, "share_events_after_division")
    n_ev = _by_l0(ctx, "n_events")
    files.append(write_csv(out / "2c.csv", [
        "l0_um", "mean_l_r_um", "mean_l_r_error_um", "mean_l_um", "mean_l_error_um",
        "mean_l_minus_l_r_um", "mean_l_minus_l_r_error_um", "n_runs", "pooled_mean_l_r_um",
        "n_events", "share_after_division"],
        [(a, x[0], x[1], x[3], x[4], x[6], x[7], int(x[8]), x[9], n, sh)
         for a, x, n, sh in zip(l0, r, n_ev, share)]))
    st = [Statement("<l_r> is substantially smaller than <l> for all l0",
                    "main text, 'Cell division can trigger verticalization' (Fig. 2c)",
                    "<l_r> < <l> at every l0",
                    "; ".join(f"l0 {a:g}: {fmt(x[0], x[1], '.2f')} vs {fmt(x[3], x[4], '.2f')} "
                              f"µm (difference {fmt(x[6], x[7], '.2f')}, {int(x[8])} runs)"
                              for a, x in zip(l0, r)),
                    _all_runs([(x[6], x[7], int(x[8])) for x in r if math.isfinite(x[6])]),
                    _runs_criterion("<l> - <l_r>"))]
    shares = []
    for i, (a, _, _, _) in enumerate(ctx.groups):
        evs = [p["events"] for p in ctx.per_run(i)
               if p["events"] is not None and p["events"].n_events]
        per = [e.share_after_division for e in evs]
        n_age = [int(np.isfinite(e.time_since_birth).sum()) for e in evs]
        shares.append((a, *_run_stats(per, [math.sqrt(x * (1 - x) / k) if k > 1 else math.nan
                                            for x, k in zip(per, n_age)])))
    sh = [x for x in shares if math.isfinite(x[1])]
    if sh:
        a, m, e, n = min(sh, key=lambda x: abs(x[0] - 1.0))
        k = _t95(n - 1) if n > 1 else math.nan
        st.append(Statement("Most reorientation events occur immediately after cell division "
                            "(cell lengths like the experiments')", "main text (Fig. 2c)",
                            "most (> 1/2)", f"{fmt(m, e, '.2f')} within 5 min of birth at "
                            f"l0 = {a:g} µm (mean over {n} runs of each run's share)",
                            _verdict(m, e * k, lambda v, e_: "yes" if v - e_ > 0.5 else
                                     ("no" if v + e_ < 0.5 else "unresolved")),
                            "share - t SE above 1/2: yes; share + t SE below: no; else "
                            "unresolved (SE: the SEM over runs, or the binomial error of the "
                            "runs' shares if larger; t for n - 1 degrees of freedom)"))
    return files, st


def fig_2d(ctx: Context, out: Path):
    """Mean avalanche size against l0 with the null model: means over runs of each run's
    mean size (at the group's t_f), errors SEMs over runs (avalanches of one biofilm are
    not independent samples), but not less than the runs' own SEs give."""
    plt = _plt()
    l0 = np.array([g[0] for g in ctx.groups])
    rows = []  # per l0: <N>, SEM, n, <N>_null, SEM, n, <N> - <N>_null, SEM, n
    for i in range(len(ctx.groups)):
        per = [p["avalanches"] for p in ctx.per_run(i)]
        ok = [a is not None and a.sizes.size > 0 for a in per]
        nn = [a.mean_size if k else math.nan for a, k in zip(per, ok)]
        n0 = [a.null_mean_size if k else math.nan for a, k in zip(per, ok)]
        e1 = [_se(a.sizes) if k else math.nan for a, k in zip(per, ok)]
        e0 = [_se(a.null_sizes) if k else math.nan for a, k in zip(per, ok)]
        rows.append((*_run_stats(nn, e1), *_run_stats(n0, e0),
                     *_run_stats([x - y for x, y in zip(nn, n0)],
                                 [math.hypot(a, b) for a, b in zip(e1, e0)])))
    r = np.array(rows, dtype=float).reshape(-1, 9)
    n, se, n0, se0 = r[:, 0], r[:, 1], r[:, 3], r[:, 4]
    f, axes = plt.subplots(1, 2, figsize=(9.0, 3.6), constrained_layout=True)
    axes[0].errorbar(l0, n, yerr=se, fmt="o", color="#c8373d", capsize=3, label="model")
    axes[0].errorbar(l0, n0, yerr=se0, fmt="o", color="0.5", mfc="none", capsize=3,
                     label="null model")
    axes[0].set_xlabel(r"initial cell cylinder length $\ell_0$ [µm]")
    axes[0].set_ylabel(r"mean avalanche size $\langle N\rangle$")
    missing = [a for a, x in zip(l0, r) if not math.isfinite(x[0])]
    if missing:  # said on the panel, not left as a silent gap
        axes[0].plot([], [], " ", label="no avalanches (t_f unresolved) at l0 = " +
                     ", ".join(f"{a:g}" for a in missing) + " µm")
    if l0.size > 1:
        pad = 0.05 * float(np.ptp(l0))
        axes[0].set_xlim(float(l0.min()) - pad, float(l0.max()) + pad)
    axes[0].legend(fontsize=8, frameon=False)
    _title(axes[0], "d  mean over runs of each run's mean (error over runs)")
    top = ctx.groups[-1]
    if "avalanches" in top[3]:
        top[3]["avalanches"].plot_events(top[3]["events"], axes[1])
    _title(axes[1], f"inset  events by avalanche, l0 = {top[0]:g} µm, run 1")
    files = save(f, out, "2d")
    files.append(write_csv(out / "2d.csv", ["l0_um", "mean_N", "mean_N_error", "mean_N_null",
                                            "mean_N_null_error", "mean_N_minus_null",
                                            "mean_N_minus_null_error", "n_runs"],
                           [(a, *x[[0, 1, 3, 4, 6, 7]], int(x[2])) for a, x in zip(l0, r)]))
    s, sse, dof = _slope(l0, n)
    usable = int(np.isfinite(n).sum())
    st = [Statement("The mean avalanche size increases with cell length", "main text, "
                    "'Cooperative verticalization' (Fig. 2d)", "increases",
                    f"d<N>/d l0 = {fmt(s, sse, unit='per µm')} from {usable} of {l0.size} l0 "
                    f"values with avalanches",
                    _verdict(s, sse, lambda v, e: _sign(v, e, _t95(dof))),
                    _slope_criterion("<N> on l0", dof))]
    d = [(a, x) for a, x in zip(l0, r) if math.isfinite(x[0])]
    st.append(Statement("Avalanches are larger than in the null model", "Fig. 2d, Supplementary "
                        "Fig. 8 text ('significantly increased compared to the null model')",
                        "<N> > <N>_null", "; ".join(
                            f"l0 {a:g}: {fmt(x[0], x[1], '.2f')} vs {fmt(x[3], x[4], '.2f')} "
                            f"(difference {fmt(x[6], x[7], '.2f')}, {int(x[8])} runs)"
                            for a, x in d) or "no avalanches",
                        _all_runs([(x[6], x[7], int(x[8])) for _, x in d]),
                        _runs_criterion("<N> - <N>_null (paired by run)")))
    return files, st


# --- Fig. 4b ----------------------------------------------------------------------------
def mean_over_runs(values, fit_errors) -> tuple[float, float, float, float, int]:
    """``(mean, SEM over runs, error from the fits, error used, n)`` of per-run estimates
    with their own (fit) standard errors.

    The SEM over n runs has n - 1 degrees of freedom: with two runs it is half their
    difference, and two runs can agree by chance far better than either is measured (the
    quick Fig. 4b had 3.2447 and 3.2458 µm/h at l0 = 1 µm, fit errors 0.074 and 0.047:
    an SEM of 0.0005).  The error used is therefore the larger of the SEM and the error
    of the mean that the fits alone give, ``sqrt(sum se_i²) / n``; with fewer than two
    runs there is no SEM and the error is NaN (unresolved), never the lone fit's error
    passed off as a spread between runs."""
    v = np.asarray(values, dtype=float)
    e = np.asarray(fit_errors, dtype=float) if fit_errors is not None else np.full(v.size,
                                                                                    np.nan)
    ok = np.isfinite(v)
    n = int(ok.sum())
    mean, sem = mean_sem(v[ok])
    fit = float(np.sqrt(np.sum(e[ok] ** 2)) / n) if n and np.isfinite(e[ok]).all() \
        else math.nan
    err = max(sem, fit) if n >= 2 and math.isfinite(sem) and math.isfinite(fit) else \
        (sem if n >= 2 else math.nan)
    return mean, sem, fit, err, n


def fig_4b(ctx: Context, out: Path):
    plt = _plt()
    l0 = np.array([g[0] for g in ctx.groups])
    stats = np.array([mean_over_runs(rep.get("expansion_speeds_um_per_h", []),
                                     rep.get("expansion_speed_fit_errors_um_per_h"))
                      for _, _, rep, _ in ctx.groups], dtype=float).reshape(-1, 5)
    c, c_sem, c_fit, cse, n_runs = stats.T
    fg = _fit_groups(ctx)
    wave = np.array([fg.get(a, {}).get("c_wave_um_per_s", math.nan) * H for a in l0])
    slow = np.array([fg.get(a, {}).get("c_slow_um_per_s", math.nan) * H for a in l0])
    f, ax = plt.subplots(figsize=(5.0, 3.8), constrained_layout=True)
    ax.errorbar(l0, c, yerr=cse, fmt="o", color="k", capsize=3, label="agent-based model")
    ax.plot(l0, wave, "--", color="k", lw=1.0, label="continuum, travelling wave")
    ax.plot(l0, slow, ":", color="0.4", lw=1.0, label="continuum, eq. 2")
    ax.set_xlabel(r"initial cell cylinder length $\ell_0$ [µm]")
    ax.set_ylabel(r"expansion speed $c^*$ [µm/h]")
    ax.legend(fontsize=8, frameon=False)
    _title(ax, "b  expansion speed (error: max of SEM over runs and fit errors)")
    files = save(f, out, "4b")
    files.append(write_csv(out / "4b.csv", ["l0_um", "c_abm_um_per_h", "c_abm_error",
                                            "c_abm_sem_over_runs", "c_abm_fit_error",
                                            "n_runs", "c_continuum_wave_um_per_h",
                                            "c_continuum_slow_um_per_h"],
                           [(a, b, e, sm, fe, int(n), w, sl) for a, b, e, sm, fe, n, w, sl
                            in zip(l0, c, cse, c_sem, c_fit, n_runs, wave, slow)]))
    s, se, dof = _slope(l0, c)
    rel = (wave - c) / c
    rel_e = np.abs(wave / c ** 2) * cse
    # a mean of n runs: its 95 % half-width is t(n - 1) SEM (12.7 SEM for two runs)
    k_runs = np.array([_t95(int(n) - 1) if n >= 2 else math.nan for n in n_runs])
    st = [Statement("The expansion speed increases with cell length", "main text, 'Cell "
                    "length controls biofilm expansion' (Fig. 4b)", "increases (saturating)",
                    f"dc*/d l0 = {fmt(s, se, unit='µm/h per µm')}",
                    _verdict(s, se, lambda v, e: _sign(v, e, _t95(dof))),
                    _slope_criterion("c* on l0", dof)),
          Statement("Agent-based and continuum expansion speeds agree to within a few percent",
                    "main text (Fig. 4b)", "within a few percent",
                    "; ".join((f"l0 {a:g}: {100 * r:+.0f} ± {100 * e:.2g} % ({int(n)} runs)"
                               if math.isfinite(e) else
                               f"l0 {a:g}: {100 * r:+.0f} % (no error: {int(n)} run(s))")
                              if math.isfinite(r) else f"l0 {a:g}: no continuum wave speed"
                              for a, r, e, n in zip(l0, rel, rel_e, n_runs)),
                    _within(rel, k_runs * rel_e, 0.05),
                    "|c_wave - c_ABM|/c_ABM <= 5 % + t SE at every l0: yes; beyond at one: "
                    "no; a missing continuum speed or error: unresolved (SE of c_ABM: the "
                    "larger of its SEM over n runs and the error its runs' fits give, none "
                    "for one run; t: Student's 97.5 % point for n - 1 degrees of freedom; "
                    "the continuum fit's errors are not propagated)")]
    return files, st


# --- Supplementary Figs. 8, 9 ------------------------------------------------------------
def _tf_text(rep) -> str:
    """``t_f = 0.12 min`` or, where the group's facilitation time is not measured, why."""
    tf = rep.get("facilitation_time_min")
    if tf is not None and math.isfinite(tf):
        return f"t_f = {fmt(tf, None, unit='min')}"
    why = rep.get("facilitation_time_reason")
    return f"t_f unresolved{': ' + why if why else ''}"


def _masked_log(y) -> np.ndarray:
    """``y`` with its empty (<= 0) and missing bins as NaN: on a log axis a zero is not a
    value to draw (a line to it would be a spike to the bottom of the axes)."""
    y = np.asarray(y, dtype=float).copy()
    y[~(np.isfinite(y) & (y > 0))] = np.nan
    return y


def _log_profile(ax, corr) -> None:
    """The near-pair Δt profiles of data and null model on a log axis, with empty bins
    drawn as open triangles on the bottom edge (not as spikes) and lines only between
    adjacent populated bins; t_f from the unbinned fit."""
    t = corr.profile_times / 60.0
    width = float(np.median(np.diff(corr.t_edges))) / 60.0 if corr.t_edges.size > 1 \
        else math.nan
    for y, color, label in ((corr.near_profile, "#c8373d", "events"),
                            (corr.near_profile_null, "k", "null model")):
        ym = _masked_log(y)
        ax.plot(t, ym, "o-", color=color, ms=3, lw=1.0, label=label)
        empty = ~np.isfinite(ym)
        if empty.any():
            ax.plot(t[empty], np.full(empty.sum(), 0.0), "v", mfc="none", mec=color, ms=4,
                    clip_on=False, transform=ax.get_xaxis_transform(),
                    label=f"{label}: empty bin ({int(empty.sum())})")
    tf = corr.facilitation_time
    if math.isfinite(tf):
        ax.axvline(tf / 60.0, color="0.4", ls="--",
                   label=rf"$t_f$ = {tf / 60.0:.2f} min (unbinned fit)")
    else:
        ax.plot([], [], " ", label=r"$t_f$ unresolved")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\Delta t_{r,ij}$ [min]" + (f" ({width:g}-min bins)"
                                                if math.isfinite(width) else ""))
    ax.set_ylabel(rf"$P(\Delta t,\ \Delta r < {corr.near_distance_used:.1f}$ µm$)$ "
                  r"[min$^{-1}$]")
    ax.legend(fontsize=7, frameon=False)


def fig_s8(ctx: Context, out: Path):
    plt = _plt()
    picks = [ctx.group(1.0), ctx.group(2.0)]
    f, axes = plt.subplots(2, 3, figsize=(11.0, 6.6), constrained_layout=True)
    rows, st = [], []
    for row, (l0, runs, rep, objs) in zip(axes, picks):
        if "correlation" not in objs:
            continue
        corr = objs["correlation"]
        corr.plot(row[0], "data", colorbar=False)
        corr.plot(row[1], "null")
        _log_profile(row[2], corr)
        for ax in row[:2]:
            ax.set_xlim(0, 10)
            ax.set_ylim(0, 30)
        _title(row[0], f"l0 = {l0:g} µm")
        _title(row[1], f"l0 = {l0:g} µm")
        for t, a, b in zip(corr.profile_times, corr.near_profile, corr.near_profile_null):
            rows.append((l0, float(t) / 60.0, float(a), float(b)))
        peak, peak0 = float(np.nanmax(corr.near_profile)), float(np.nanmax(
            corr.near_profile_null))
        st.append(Statement("The pair probability at the peak is higher than in the null "
                            "model", "Supplementary Fig. 8 text ('significantly increased "
                            "compared to the null model')", "increased",
                            f"l0 {l0:g}: peak {peak:.3g} vs null {peak0:.3g}; "
                            f"{_tf_text(rep)}",
                            "unresolved", "peak of the near-pair profile above the null's; "
                            "no error estimate, so the data cannot decide 'significantly'",
                            _point_only(peak > peak0, "peak above the null's",
                                        "peak not above the null's")))
    files = save(f, out, "s8")
    files.append(write_csv(out / "s8.csv", ["l0_um", "dt_min", "near_profile",
                                            "near_profile_null"], rows))
    return files, st


def fig_s9(ctx: Context, out: Path):
    plt = _plt()
    picks = [ctx.group(1.0), ctx.group(2.0)]
    f, axes = plt.subplots(1, 2, figsize=(9.0, 3.6), constrained_layout=True)
    rows, parts = [], []
    for ax, (l0, runs, rep, objs) in zip(axes, picks):
        if "avalanches" not in objs:
            continue
        av = objs["avalanches"]
        av.plot(ax)
        _title(ax, f"l0 = {l0:g} µm, {len(runs)} runs")
        rows += [(l0, int(s), float(p)) for s, p in zip(av.size_values, av.size_distribution)]
        parts.append(f"l0 {l0:g}: scale {av.exponential_scale:.2f} cells "
                     f"({av.sizes.size} avalanches)")
    files = save(f, out, "s9")
    files.append(write_csv(out / "s9.csv", ["l0_um", "N", "P_N"], rows))
    st = [Statement("Avalanche sizes decay roughly exponentially for all l0",
                    "main text and Supplementary Fig. 9", "roughly exponential",
                    "; ".join(parts) or "no avalanches", "unresolved",
                    "no goodness-of-fit test is made: compare the points with the "
                    "exponential lines by eye")]
    return files, st


# --- Supplementary Figs. 11, 13 -----------------------------------------------------------
def fig_s13(ctx: Context, out: Path):
    fit = ctx.fit
    if fit is None:
        return [], [Statement("continuum fit", "Supplementary Fig. 13a", "-",
                              "the fit could not be made", "unresolved", "-")]
    plt = _plt()
    f, ax = plt.subplots(figsize=(5.0, 3.8), constrained_layout=True)
    fit.plot(ax)
    _title(ax, "a  interior pressure against footprint fraction")
    files = save(f, out, "s13")
    files.append(write_csv(out / "s13.csv", ["l0_um", "phi_int", "p_int_pN_per_um", "rho_t",
                                             "alpha_per_h", "beta_per_h", "xi"],
                           [(g["l0_um"], g["phi_int"], g["p_int"], g["rho_t"],
                             g.get("alpha_per_s", math.nan) * H,
                             g.get("beta_per_s", math.nan) * H, g["xi"]) for g in fit.groups]))
    st = [Statement("Linear 'Hooke's law' p_int = lambda (phi_int - phi_0) fitted across l0",
                    "Supplementary Fig. 13a (values plotted, not stated in the text)",
                    "no number in the text",
                    f"lambda_phi = {fmt(fit.lambda_phi, fit.lambda_phi_se, unit='pN/µm')}, phi_0 = "
                    f"{fmt(fit.phi_0, fit.phi_0_se)} ({fit.fit_points})", "unresolved",
                    "nothing to compare with")]
    return files, st


def fig_s11(ctx: Context, out: Path):
    from ..continuum.theory import phase

    plt = _plt()
    fg = _fit_groups(ctx)
    xi = np.linspace(0.0, 1.0, 101)
    f, ax = plt.subplots(figsize=(5.0, 3.8), constrained_layout=True)
    ax.fill_between(xi, 0, 1 - xi, color="tab:blue", alpha=0.15, lw=0)
    ax.fill_between(xi, 1 - xi, 1, color="tab:orange", alpha=0.15, lw=0)
    ax.fill_between(xi, 1, 1.6, color="tab:red", alpha=0.12, lw=0)
    ax.plot(xi, 1 - xi, "k-", lw=1)
    ax.axhline(1.0, color="k", lw=1)
    ax.text(0.05, 0.15, "isobaric", fontsize=8)
    ax.text(0.6, 0.75, "non-isobaric", fontsize=8)
    ax.text(0.3, 1.3, "no steady front", fontsize=8)
    rows, parts, verdicts = [], [], []
    for l0, g in sorted(fg.items()):
        a, b, x = g.get("alpha_per_s", math.nan), g.get("beta_per_s", math.nan), g["xi"]
        if not all(map(math.isfinite, (a, b, x))):
            continue
        ax.plot(x, a / b, "o", color="k", ms=4)
        ax.annotate(f"{l0:g}", (x, a / b), fontsize=7, textcoords="offset points",
                    xytext=(4, 4 if len(rows) % 2 == 0 else -10))
        ph = phase(a, b, x)
        rows.append((l0, a * H, b * H, x, a / b, ph))
        parts.append(f"l0 {l0:g}: alpha/beta = {a / b:.2f}, 1 - xi = {1 - x:.2f} ({ph})")
        verdicts.append(ph == "isobaric")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.6)
    ax.set_xlabel(r"footprint ratio $\xi$")
    ax.set_ylabel(r"$\alpha / \beta$")
    _title(ax, "a  phase diagram; points: agent-based fits by l0 [µm]")
    files = save(f, out, "s11")
    files.append(write_csv(out / "s11.csv", ["l0_um", "alpha_per_h", "beta_per_h", "xi",
                                             "alpha_over_beta", "phase"], rows))
    st = [Statement("The agent-based biofilms are in the isobaric regime alpha < beta (1 - xi)",
                    "main text, 'Continuum model' (Fig. 3, Supplementary Fig. 11a)",
                    "isobaric", "; ".join(parts) or "no fitted point",
                    "unresolved", "phase of the fitted (alpha, beta, xi) of every l0; the "
                    "fit's errors are not propagated, so the data cannot decide",
                    "" if not verdicts else _point_only(all(verdicts), "all isobaric",
                                                        "not all isobaric"))]
    return files, st


# --- Supplementary Fig. 4 (theory only): single-cell thresholds ---------------------------
def fig_s4(ctx: Context | None, out: Path):
    from ..params import preset
    from ..theory.plots import plot_thresholds, threshold_curves_closed

    params = preset("paper")
    fig = plot_thresholds(params)
    files = save(fig, out, "s4")
    ls = np.linspace(0.2, 6.0, 59) * params.radius
    c = threshold_curves_closed(params, ls)
    files.append(write_csv(out / "s4.csv", ["length_um", "p_t_pN_per_um", "tau_t_pN_um"],
                           zip(ls, c["p_cf"], c["tau_cf"])))
    long = ls >= 2.0 * params.radius
    ok = long & (c["tau_cf"] > 0)
    s, _, _ = _slope(np.log10(ls[ok]), np.log10(c["tau_cf"][ok]))
    st = [Statement("Peeling threshold tau_t ~ l^2 for delta_0 << l", "main text, 'Mechanical "
                    "instabilities' and Supplementary Fig. 4", "exponent 2",
                    f"log-log slope of the closed form over l >= 2R: {s:.2f}",
                    "yes" if abs(s - 2) < 0.2 else "no",
                    "|slope - 2| < 0.2 (a closed form: no statistical error)")]
    return files, st


# --- Supplementary Figs. 10a, 12 ------------------------------------------------------------
def fig_s10(ctx: Context, out: Path):
    l0, runs, rep, objs = ctx.group(1.2)
    if "pressure_field" not in objs:
        return [], [Statement("pressure field", "Supplementary Fig. 10a", "-", "runs without "
                              "forces", "unresolved", "-")]
    pf = objs["pressure_field"]
    plt = _plt()
    f, ax = plt.subplots(figsize=(5.2, 3.8), constrained_layout=True)
    pf.plot(ax)
    _title(ax, f"a  l0 = {l0:g} µm, {len(runs)} runs, last 30 min")
    files = save(f, out, "s10")
    r = 0.5 * (pf.r_edges[1:] + pf.r_edges[:-1])
    files.append(write_csv(out / "s10.csv", ["radius_um", "mean_pressure_pN_per_um"],
                           zip(r, pf.mean_pressure)))
    st = [Statement("Surface pressure is heterogeneous from cell to cell; its average varies "
                    "with r", "Supplementary Fig. 10a (plotted only)", "no number in the text",
                    f"<p> from {np.nanmin(pf.mean_pressure):.3g} to "
                    f"{np.nanmax(pf.mean_pressure):.3g} pN/µm over r (l0 = {l0:g} µm)",
                    "unresolved", "nothing to compare with")]
    return files, st


def fig_s12(ctx: Context, out: Path):
    l0, runs, rep, objs = ctx.group(1.2)
    if "pressure_length" not in objs:
        return [], [Statement("pressure against length", "Supplementary Fig. 12", "-",
                              "runs without forces", "unresolved", "-")]
    pvl = objs["pressure_length"]
    plt = _plt()
    f, axes = plt.subplots(1, 2, figsize=(9.0, 3.6), constrained_layout=True)
    pvl.plot(axes[0], "force")
    pvl.plot(axes[1], "pressure")
    _title(axes[0], f"a  force per footprint area, l0 = {l0:g} µm")
    _title(axes[1], f"b  force per footprint perimeter, l0 = {l0:g} µm")
    files = save(f, out, "s12")
    files.append(write_csv(out / "s12.csv", ["projected_length_um", "mean_f_h_pN_per_um2",
                                             "mean_p_h_pN_per_um", "count_h"],
                           zip(pvl.length_centres, pvl.mean_f_h, pvl.mean_p_h, pvl.count_h)))
    sp, sf = pvl.slope_p, pvl.slope_f
    st = [Statement("In the mixed interior the in-plane force on a cell scales with its "
                    "footprint's perimeter, not its area", "Supplementary Note, 'Defining "
                    "pressure' (Supplementary Fig. 12)", "p independent of l; f is not",
                    f"relative slopes: p {sp:+.3f} /µm, f {sf:+.3f} /µm (l0 = {l0:g} µm)",
                    "unresolved", "|slope of p| < |slope of f|; the analysis gives no error "
                    "of the slopes, so the data cannot decide",
                    "" if not (math.isfinite(sp) and math.isfinite(sf)) else
                    _point_only(abs(sp) < abs(sf), "|slope of p| smaller",
                                "|slope of p| not smaller"))]
    return files, st


# --- Fig. 3 -------------------------------------------------------------------------------
def fig_3(ctx: Context, out: Path):
    """(b) radial densities of the agent-based runs; (c) the continuum model solved with the
    parameters fitted to those runs (radial geometry), and whether its interior is isobaric."""
    from ..continuum import ContinuumParams
    from ..continuum.measure import FrontProfile
    from ..continuum.params import SolverConfig
    from ..continuum.solver import ContinuumSolver
    from ..errors import ConfigError

    l0, runs, rep, objs = ctx.group(1.2)
    g = _fit_groups(ctx).get(l0, {})
    plt = _plt()
    f, axes = plt.subplots(1, 2, figsize=(9.0, 3.6), constrained_layout=True)
    objs["profiles"].plot(axes[0])
    _title(axes[0], f"b  agent-based, l0 = {l0:g} µm, {len(runs)} runs")
    st, rows, prof = [], [], None
    vals = [g.get(k, math.nan) for k in ("alpha_per_s", "beta_per_s", "xi",
                                         "gamma_um2_per_s", "rho_0", "rho_t")]
    try:
        if not all(isinstance(v, float) and math.isfinite(v) for v in vals):
            raise ConfigError("the continuum fit of this l0 is incomplete")
        a, b, xi, gam, r0, rt = vals
        params = ContinuumParams(alpha=a, beta=b, xi=xi, gamma=gam, rho0=r0, rho_t=rt)
        sol = ContinuumSolver(params, SolverConfig(geometry="radial", n_snapshots=5)).run()
        prof = FrontProfile().compute(sol)
        prof.plot(axes[1])
        # the fitted parameters are in µm and s: densities in 1/µm², lengths in µm
        axes[1].set_ylabel(r"density $\rho$ [µm$^{-2}$]")
        axes[1].set_xlabel(r"shifted radius $\tilde r = r - r_i$ [µm]")
        _title(axes[1], "c  continuum, fitted parameters (radial)")
        rows = list(zip(sol.x, sol.rho_h[-1], sol.rho_v[-1], sol.rho_h[-1] + xi * sol.rho_v[-1]))
    except ConfigError as exc:
        axes[1].text(0.5, 0.5, f"no continuum solution:\n{exc}", ha="center", va="center",
                     transform=axes[1].transAxes, fontsize=8)
        axes[1].set_axis_off()
    files = save(f, out, "3")
    files.append(write_csv(out / "3.csv", ["x", "rho_h", "rho_v", "rho_tot"], rows))
    if prof is not None:
        st.append(Statement(
            "Total density and surface pressure are constant in the mixed interior "
            "(isobaric), provided alpha < beta (1 - xi)", "main text, 'Continuum model' (Fig. 3)",
            "isobaric", f"continuum with the fit of l0 = {l0:g} µm: max |rho_tot/rho_t - 1| in "
            f"the interior = {prof.interior_excess:.2g}; alpha/beta = {vals[0] / vals[1]:.2f}, "
            f"1 - xi = {1 - vals[2]:.2f}", "yes" if prof.is_isobaric else "no",
            "FrontProfile: |rho_tot/rho_t - 1| <= 1e-3 in every interior cell"))
    else:
        st.append(Statement("Interior isobaricity", "main text (Fig. 3)", "isobaric",
                            "no continuum solution", "unresolved", "needs the continuum fit"))
    return files, st


# --- Supplementary Fig. 3 (theory only): compressed line of cells --------------------------
def fig_s3(ctx: Context | None, out: Path):
    """Critical load against mode (phase per cell q) for a line of model cells: the
    Supplement's continuum form, the discrete line of model cells, one tilted cell, and the
    shape ``(q/pi)²`` of Euler buckling (which needs no parameter when normalised)."""
    from ..params import preset
    from ..theory import cell_line as cl
    from ..theory import closed_forms as cf
    from ..theory.model_cell import ModelCell

    params = preset("paper")
    base = ModelCell.from_params(params, eps=0.0)
    R = base.R
    q = np.linspace(0.02, math.pi, 200)
    plt = _plt()
    f, axes = plt.subplots(1, 2, figsize=(9.0, 3.6), constrained_layout=True)
    rows, st = [], []
    for ax, l in zip(axes, (1.0, 2.0)):
        k_z = cf.vertical_stiffness(l, R, base.E_cyl, base.S_cyl)
        b3 = cf.rotational_stiffness(l, R, base.E_cyl, base.E_sph, base.S_cyl, base.S_sph)
        if not b3 > 0:
            ax.text(0.5, 0.5, f"l = {l:g} µm: b3 <= 0, a single cell is unstable unloaded",
                    ha="center", transform=ax.transAxes, fontsize=8)
            continue
        co = cl.continuum_coefficients(l, R, k_z, b3)
        cont = cl.continuum_critical_load(q / co["spacing"], co["lambda1"], co["lambda2"],
                                          co["c1"], co["c2"], co["c3"])
        disc = cl.discrete_critical_loads(q, l, R, k_z, b3)
        one = cl.single_cell_critical_load(l, R, b3)
        # each curve normalised by its own value at q = pi (Euler's kappa q² then needs no
        # kappa); the tilted cell by the discrete line's
        ax.plot(q, cont / cont[-1], "-", color="tab:purple",
                label=f"line of cells, continuum form ({cont[-1]:.3g} pN at pi)")
        ax.plot(q, disc / disc[-1], "-", color="k",
                label=f"line of model cells, discrete ({disc[-1]:.3g} pN at pi)")
        ax.axhline(one / disc[-1], color="0.5", ls=":", label="one tilted cell")
        ax.plot(q, (q / math.pi) ** 2, "--", color="tab:green", label=r"Euler rod, $q^2$")
        ax.set_ylim(0, 1.5)
        ax.set_xlabel("phase per cell $q$ [rad]")
        ax.set_ylabel(r"critical load $F_c(q) / F_c(\pi)$")
        _title(ax, f"cell cylinder length l = {l:g} µm")
        ax.legend(fontsize=7, frameon=False)
        rows += [(l, float(a), float(b), float(c), one) for a, b, c in zip(q, cont, disc)]
        q_c, _ = cl.first_unstable_mode(cont, q)
        q_d, _ = cl.first_unstable_mode(disc, q)
        st.append(Statement(
            "A compressed line of cells first becomes unstable at a large mode number (unlike "
            "Euler buckling, lowest mode)", "Supplementary Fig. 3b caption and Supplementary "
            "'Cell line instability'", "large mode number (cell scale)",
            f"l = {l:g} µm: first unstable q = {q_c:.2f} (continuum form), {q_d:.2f} "
            f"(discrete line of model cells); one tilted cell at {one / disc.min():.2f} x the "
            f"lowest band load", "yes" if q_c > 0.5 * math.pi else "no",
            "continuum form's first unstable phase per cell above pi/2",
            "the discrete line is lowest at q -> 0" if q_d < 0.5 * math.pi else ""))
    files = save(f, out, "s3")
    files.append(write_csv(out / "s3.csv", ["length_um", "q_rad", "F_c_continuum_pN",
                                            "F_c_discrete_pN", "F_single_cell_pN"], rows))
    return files, st
