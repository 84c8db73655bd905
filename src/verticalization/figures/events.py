"""Supplementary Figs. 5 and 6, drawn from the per-event traces and contact records that the
engine's recorder wrote into the runs (no probe: :meth:`~verticalization.io.Trajectory.event_records`).

* ``s5``: examples of the in-plane force sum (green) and |n_z| (purple) against the time
  since the cell starts to become vertical, one column per l0 (the three groups nearest the
  Supplement's 0.4, 1.2 and 2 µm), and the distribution of the pressure relaxation time
  after the force peak; compared with the Supplement's "reaches a local maximum before
  decaying rapidly" and "the time it takes for the surface pressure to relax is roughly a
  few minutes".
* ``s6``: p_r against l with <p_r>, the uniform-pressure p_t and the mean threshold of the
  recorded contact forces rescaled to the single-cell instability, pooled over all runs;
  compared with the Supplement's "did not yield a substantially different prediction for
  <p_r> compared to the prediction assuming a uniform surface pressure".
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from .base import Context, Statement, fmt, save, write_csv

__all__ = ["fig_s5", "fig_s6", "recorded_probes"]

#: The Supplement's columns of Supplementary Fig. 5 [µm].
S5_L0 = (0.4, 1.2, 2.0)
#: |<p_contacts>/p_t - 1| below which the two predictions count as "not substantially
#: different", and above which they differ (a judgement the Supplement leaves open).
SAME_WITHIN = 0.2


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def recorded_probes(ctx: Context) -> list[tuple[float, object]]:
    """``[(l0, ProbeResult of the group's runs pooled)]`` in order of l0."""
    from ..analysis.event_traces import merge_probes
    from ..analysis.probe import ProbeResult

    out = []
    for l0, runs, _, _ in ctx.groups:
        probes = []
        for r in runs:
            try:
                probes.append(ProbeResult.from_trajectory(r.name))
            except ConfigError as exc:
                raise ConfigError(f"figures s5 and s6 need the runs' recorded event traces: "
                                  f"{exc}") from None
        out.append((l0, merge_probes(probes)))
    if not out:
        raise ConfigError("figures s5 and s6 need runs with recorded event traces")
    return out


def _columns(groups):
    """The groups nearest the Supplement's l0 values (each once, in order of l0)."""
    pick = []
    for target in S5_L0:
        g = min(groups, key=lambda x: abs(x[0] - target))
        if g not in pick:
            pick.append(g)
    return sorted(pick, key=lambda x: x[0])


def fig_s5(ctx: Context, out: Path):
    from ..analysis.event_traces import EventTraces

    plt = _plt()
    groups = recorded_probes(ctx)
    cols = _columns(groups)
    labels = [f"l0 = {l0:g} µm" for l0, _ in cols]
    et = EventTraces().compute([p for _, p in cols], labels)
    n_ex, n_col = 3, len(cols)
    fig = plt.figure(figsize=(max(3.4 * n_col, 6.0), 2.1 * n_ex + 3.2), constrained_layout=True)
    grid = fig.add_gridspec(n_ex + 1, n_col, height_ratios=[1.0] * n_ex + [1.35])
    axes = np.array([[fig.add_subplot(grid[r, c]) for c in range(n_col)] for r in range(n_ex)])
    et.plot(axes=axes, n_examples=n_ex)
    fig.suptitle("Suppl. Fig. 5: in-plane force sum (green) and |n_z| (purple)\n"
                 "red: |n_z| first above 0.25 (t = 0); grey: the force peak t_r", fontsize=8)
    all_et = EventTraces().compute([p for _, p in groups], [f"l0 = {l0:g} µm"
                                                            for l0, _ in groups])
    ax = fig.add_subplot(grid[n_ex, :])
    all_et.plot_relaxation(ax)
    ax.set_title("pressure relaxation after the force peak (all l0)", fontsize=8)
    files = save(fig, out, "s5")
    rows = [(s["label"], s["column"], s["level"], s["median_s"], s["se_s"],
             s["median_uncensored_s"], s["n_events"], s["n_censored"]) for s in all_et.summary]
    files.append(write_csv(out / "s5.csv", ["group", "column", "level", "km_median_s", "se_s",
                                            "median_uncensored_s", "n_events", "n_censored"],
                           rows))
    return files, _s5_statements(all_et, groups)


def _pooled_relaxation(et, column: str, level: float) -> tuple[float, float, int, int]:
    """Kaplan-Meier median relaxation time [s] pooled over the groups (events whose trace
    ends first are right-censored), its bootstrap SE, the number of events that relaxed
    within their trace and the number censored."""
    from ..analysis.event_traces import _km_median_se

    parts = [et.relaxation_censored[(lab, column, level)] for lab in et.labels]
    v = np.concatenate([p[0] for p in parts])
    seen = np.concatenate([p[1] for p in parts])
    med, se = _km_median_se(v, seen, np.random.default_rng(0))
    return med, se, int(seen.sum()), int(v.size - seen.sum())


def _s5_statements(et, groups) -> list[Statement]:
    n_ev = sum(len(p) for _, p in groups)
    st = []
    med, se, n_ok, n_cens = _pooled_relaxation(et, "force_inplane_sum", 0.5)
    share = n_ok / n_ev if n_ev else math.nan
    if n_ev == 0:
        agree = "unresolved"
    else:
        e = math.sqrt(share * (1 - share) / n_ev) if n_ev > 1 else math.nan
        agree = ("yes" if share - 2 * e > 0.5 else "no" if share + 2 * e < 0.5
                 else "unresolved") if math.isfinite(e) else "unresolved"
    st.append(Statement(
        "As a cell becomes vertical, the in-plane force on it reaches a local maximum "
        "before decaying rapidly", "Supplement, 'Tracking verticalization events'",
        "a peak, then a rapid decay",
        f"{n_ok} of {n_ev} events fall to half their peak force within the recorded trace "
        f"(Kaplan-Meier median {fmt(med / 60.0, se / 60.0, '.2f')} min after t_r; "
        f"{n_cens} censored by the trace's end)",
        agree, "share of events whose force falls to 1/2 of the peak within the trace "
        "> 1/2 by 2 binomial SE"))
    for q, name in ((0.5, "1/2"), (1.0 / math.e, "1/e")):
        med, se, n_ok, n_cens = _pooled_relaxation(et, "pressure", q)
        if n_ok < 3 or not math.isfinite(se):
            agree = "unresolved"
        elif med - 2 * se > 600.0 or med + 2 * se < 60.0:
            agree = "no"
        elif med - 2 * se >= 60.0 and med + 2 * se <= 600.0:
            agree = "yes"
        else:
            agree = "unresolved"
        st.append(Statement(
            f"The time it takes for the surface pressure to relax is roughly a few minutes "
            f"(relaxation to {name} of the peak)",
            "Supplement, 'Facilitation' (Suppl. Figs. 5, 8)", "a few minutes",
            f"Kaplan-Meier median {fmt(med / 60.0, se / 60.0, '.2f')} min; {n_ok} events "
            f"relaxed within their trace, {n_cens} censored by its end", agree,
            "median ± 2 SE inside 1-10 min; outside it: no; no median (over half "
            "censored): unresolved", note="depends on the level (1/2 or 1/e)"))
    return st


def fig_s6(ctx: Context, out: Path):
    from ..analysis.event_traces import ContactThresholds, merge_probes

    plt = _plt()
    groups = recorded_probes(ctx)
    ct = ContactThresholds().compute(merge_probes([p for _, p in groups]))
    f, ax = plt.subplots(figsize=(4.8, 3.8), constrained_layout=True)
    ct.plot(ax)
    r, rs, n = ct.ratio_contacts_uniform
    ax.set_title(f"Suppl. Fig. 6: all events, l0 = "
                 f"{', '.join(f'{l0:g}' for l0, _ in groups)} µm\n"
                 f"<p_contacts / p_t> = {fmt(r, rs, '.2f')} over {n} events", fontsize=8)
    files = save(f, out, "s6")
    edges = ct.length_edges
    centre = 0.5 * (edges[1:] + edges[:-1])
    files.append(write_csv(out / "s6.csv", ["l_um", "mean_p_r", "mean_p_t", "mean_p_contacts"],
                           zip(centre, ct.mean_pressure, ct.mean_uniform, ct.mean_contacts)))
    if n < 3 or not math.isfinite(rs):
        agree = "unresolved"
    elif abs(r - 1.0) + 2 * rs < SAME_WITHIN:
        agree = "yes"
    elif abs(r - 1.0) - 2 * rs > SAME_WITHIN:
        agree = "no"
    else:
        agree = "unresolved"
    st = [Statement(
        "Incorporating the recorded cell-cell contact forces does not yield a substantially "
        "different prediction for <p_r> than uniform surface pressure",
        "Supplement, 'The effect of the cell-cell contact distribution'",
        "not substantially different",
        f"mean p_contacts / p_t = {fmt(r, rs, '.2f')} over {n} events", agree,
        f"|ratio - 1| ± 2 SEM within {SAME_WITHIN:g}; outside it: no",
        note=f"{int(np.sum(~np.isfinite(ct.p_contacts)))} events whose rescaled forces never "
             f"destabilise the cell are left out")]
    ok = np.isfinite(ct.p_contacts) & np.isfinite(ct.pressures)
    if ok.sum() >= 3:
        d_c = np.abs(ct.pressures[ok] - ct.p_contacts[ok])
        d_t = np.abs(ct.pressures[ok] - ct.p_uniform[ok])
        diff = d_t - d_c
        m, e = float(diff.mean()), float(diff.std(ddof=1) / math.sqrt(diff.size))
        st.append(Statement(
            "The contact-force prediction does not significantly improve the prediction for "
            "<p_r>", "main text, 'Cell division can trigger verticalization'",
            "no significant improvement",
            f"|p_r - p_t| - |p_r - p_contacts| = {fmt(m, e, '.3g')} pN/µm per event "
            f"({int(ok.sum())} events)",
            "yes" if m - 2 * e <= 0.0 else "no",
            "improvement per event (mean ± 2 SEM) not above 0"))
    return files, st
