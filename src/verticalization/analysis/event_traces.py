"""Per-event traces and contact records: Supplementary Figs. 5 and 6, and p_r against p_t.

* :class:`EventTraces` (Supplementary Fig. 5): the in-plane force and ``|n_z|``
  of reorienting cells against the time since they start to become vertical
  (``|n_z|`` first above 0.25), and the **relaxation time** after the peak: for
  each event, the time from t_r (the force peak) until the cell's surface
  pressure (or force) first falls to a fraction ``q`` of its peak value; events
  whose trace ends first are right-censored at its end.  The Kaplan-Meier median
  over events (censoring-aware; NaN, "unresolved", when more than half are censored
  before it) with a bootstrap standard error is reported for ``q = 1/2`` and
  ``q = 1/e`` (the dependence on this choice is part of the result), next to the
  median of the uncensored events alone (biased low).
* :class:`ContactThresholds` (Supplementary Fig. 6): for each event, the
  observed p_r, the uniform-pressure threshold p_t at its length (closed form,
  :func:`verticalization.theory.closed_forms.compression_threshold`) and the
  threshold of its recorded contact forces rescaled uniformly to the onset of
  the single-cell instability
  (:func:`verticalization.theory.contact_threshold.contact_threshold`); their
  binned means against the cell length.
* :func:`threshold_ratio`: ``<p_r> / p_t`` against the length, for all events
  and split by the age of the cell at the event (``t_r - t_birth`` above or
  below ``min_age``, default 5 min): whether p_r is a threshold crossed slowly
  or the pressure a daughter inherits at its birth.

The inputs are the tables of :mod:`.probe` (:class:`.probe.ProbeResult`): those the
engine's recorder wrote into a trajectory (pass the :class:`~verticalization.io.Trajectory`
or its path; :meth:`.probe.ProbeResult.from_trajectory`) or those of a Python-level probe.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from .base import Analysis, check_positive, new_axes, result
from .orientation import RED
from .probe import ProbeResult

__all__ = ["EventTraces", "ContactThresholds", "threshold_ratio", "uniform_threshold",
           "recorded_report", "km_median",
           "write_probe_plots", "merge_probes",
           "relaxation_times", "loading_rates", "perimeter_ratio"]

GREEN, PURPLE, MAGENTA = "#2e9d49", "#7b3fa0", "#d61fbd"
LEVELS = (0.5, 1.0 / math.e)


def _as_probe(d):
    from pathlib import Path

    from ..io import Trajectory

    if isinstance(d, ProbeResult):
        return d
    if isinstance(d, (Trajectory, str, Path)):
        return ProbeResult.from_trajectory(d)
    return None


def _probes(data) -> list[ProbeResult]:
    """ProbeResults from probes, trajectories (the engine's recorded tables) or paths."""
    one = _as_probe(data)
    if one is not None:
        return [one]
    if isinstance(data, (list, tuple)) and data:
        out = [_as_probe(d) for d in data]
        if all(o is not None for o in out):
            return out
    raise ConfigError(f"expected a ProbeResult, a Trajectory (with recorded event traces) or "
                      f"a list of them, got {type(data).__name__}")


def merge_probes(probes) -> ProbeResult:
    """Several ProbeResults (e.g. the replicate runs of one l0) as one: events renumbered
    in order, the parameters of the first (ContactThresholds uses them for every event:
    merge only runs of one parameter set)."""
    probes = _probes(probes)
    if len(probes) == 1:
        return probes[0]
    tabs: dict[str, dict[str, list]] = {"events": {}, "traces": {}, "contacts": {}}
    offset = 0
    for pr in probes:
        for name, tab in (("events", pr.events), ("traces", pr.traces),
                          ("contacts", pr.contacts)):
            for k, v in tab.items():
                tabs[name].setdefault(k, []).append(v + offset if k == "event" else v)
        offset += len(pr)
    common = {name: set.intersection(*[set(getattr(pr, name)) for pr in probes])
              for name in tabs}
    out = {name: {k: np.concatenate(v) for k, v in tab.items() if k in common[name]}
           for name, tab in tabs.items()}
    return ProbeResult(out["events"], out["traces"], out["contacts"], probes[0].params,
                       {"merged": [pr.settings for pr in probes]})


def uniform_threshold(params, lengths) -> np.ndarray:
    """Closed-form uniform-pressure threshold p_t [pN/µm] at each cylinder length [µm]."""
    from ..theory import closed_forms as cf

    return np.array([cf.compression_threshold(float(l), params.radius, params.E_cyl,
                                              params.E_sph, params.sigma_cyl, params.sigma_sph)
                     for l in np.asarray(lengths, float).reshape(-1)])


def _traces(probe: ProbeResult, column: str):
    """Per event ``k``: ``(k, trace times [s], trace of column, t_r [s])``."""
    ev, tr = probe.events, probe.traces
    for k in range(len(probe)):
        sel = tr["event"] == k
        yield k, tr["time"][sel], tr[column][sel], float(ev["time"][k])


def relaxation_times(probe: ProbeResult, level: float, column: str = "pressure",
                     censored: bool = False):
    """Per event: time [s] from the peak t_r until ``column`` first falls to ``level``
    times its value at t_r (NaN: the trace ends first).

    With ``censored``: ``(times, observed)``, where an event whose trace ends first has
    the time from t_r to its last sample and ``observed`` False (NaN: no sample after
    t_r), for :func:`km_median`."""
    ev = probe.events
    out = np.full(len(probe), np.nan)
    seen = np.zeros(len(probe), bool)
    for k, t, y, t_r in _traces(probe, column):
        after = t >= t_r - 1e-9
        if not after.any():
            continue
        t, y = t[after], y[after]
        peak = ev[column][k]
        below = np.flatnonzero(y <= level * peak)
        if below.size:
            out[k] = t[below[0]] - t_r
            seen[k] = True
        elif censored:
            out[k] = t[-1] - t_r
    return (out, seen) if censored else out


def km_median(times, observed) -> float:
    """Kaplan-Meier median of right-censored durations (NaN where the survival never falls
    to 1/2: more than half the events are censored before it)."""
    times = np.asarray(times, float)
    observed = np.asarray(observed, bool)
    ok = np.isfinite(times)
    t, d = times[ok], observed[ok]
    order = np.argsort(t, kind="stable")
    t, d = t[order], d[order]
    n, surv, i = t.size, 1.0, 0
    at_risk = n
    while i < n:
        j = i
        deaths = 0
        while j < n and t[j] == t[i]:
            deaths += int(d[j])
            j += 1
        if deaths:
            surv *= 1.0 - deaths / at_risk
            if surv <= 0.5 + 1e-12:
                return float(t[i])
        at_risk -= j - i
        i = j
    return math.nan


def _km_median_se(times, observed, rng) -> tuple[float, float]:
    """Kaplan-Meier median and its bootstrap SE (NaN when over 10% of the resamples have
    no median)."""
    ok = np.isfinite(times)
    t, d = np.asarray(times)[ok], np.asarray(observed)[ok]
    med = km_median(t, d)
    if t.size < 3 or not math.isfinite(med):
        return med, math.nan
    boots = []
    for _ in range(400):
        pick = rng.integers(0, t.size, t.size)
        boots.append(km_median(t[pick], d[pick]))
    boots = np.asarray(boots)
    if np.mean(np.isfinite(boots)) < 0.9:
        return med, math.nan
    return med, float(np.std(boots[np.isfinite(boots)], ddof=1))


def loading_rates(probe: ProbeResult, window: float = 30.0, column: str = "pressure",
                  min_samples: int = 3) -> np.ndarray:
    """Per event: the loading rate ``d(column)/dt`` before the peak [pN/µm/s for the pressure].

    The least-squares slope of ``column`` against time over the trace samples in
    ``[max(t_r - window, t_birth), t_r]`` (``window`` [s]); NaN where fewer than
    ``min_samples`` samples lie there (a cell whose peak is its first sample after birth
    has no loading history of its own: its pressure is inherited at division).
    """
    window = check_positive("window", window, "s")
    ev = probe.events
    out = np.full(len(probe), np.nan)
    for k, t, y, t_r in _traces(probe, column):
        lo = max(t_r - window, ev["birth_time"][k])
        use = (t >= lo - 1e-9) & (t <= t_r + 1e-9)
        if use.sum() >= max(int(min_samples), 2):
            out[k] = np.polyfit(t[use], y[use], 1)[0]
    return out


def perimeter_ratio(probe: ProbeResult, radius: float) -> np.ndarray:
    """Per event: ``p_r`` normalised by the full perimeter ``2 l + 2 pi R`` over ``p_r``
    normalised by the projected footprint's ``2 l sqrt(1 - n_z²) + 2 pi R`` (the probe's and
    the engine's), with ``n_z`` at t_r (the events' ``nz`` column of a recorded run, else
    the trace sample at t_r); <= 1, NaN without it."""
    ev, tr = probe.events, probe.traces
    out = np.full(len(probe), np.nan)
    for k in range(len(probe)):
        if "nz" in ev:
            sel, nz = True, float(ev["nz"][k])
        else:
            sel = (tr["event"] == k) & (np.abs(tr["time"] - ev["time"][k]) < 1e-9)
            nz = float(tr["nz"][sel][0]) if sel.any() else math.nan
        if np.any(sel):
            l = float(ev["length"][k])
            out[k] = ((2.0 * l * math.sqrt(max(0.0, 1.0 - nz * nz)) + 2.0 * math.pi * radius)
                      / (2.0 * l + 2.0 * math.pi * radius))
    return out


def _median_se(v: np.ndarray, rng) -> tuple[float, float]:
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan, math.nan
    med = float(np.median(v))
    if v.size < 3:
        return med, math.nan
    boots = [np.median(rng.choice(v, v.size)) for _ in range(400)]
    return med, float(np.std(boots, ddof=1))


class EventTraces(Analysis):
    """Traces of reorienting cells (Supplementary Fig. 5) and the relaxation time.

    Parameters
    ----------
    levels : fractions ``q`` of the peak defining the relaxation time.
    seed : seed of the bootstrap.

    Results: ``labels`` (one per probe), ``relaxation`` ``{(label, column, q): array [s]}``
    per event (NaN: censored), ``summary`` (list of dicts: label, column, level,
    median_s (Kaplan-Meier), se_s, median_uncensored_s, n_events, n_censored),
    ``n_events``.
    """

    def __init__(self, levels=LEVELS, seed: int = 0) -> None:
        self.levels = tuple(float(q) for q in levels)
        if not all(0.0 < q < 1.0 for q in self.levels):
            raise ConfigError(f"levels={levels!r} must lie strictly between 0 and 1")
        self.seed = seed

    def compute(self, data, labels=None) -> "EventTraces":
        probes = _probes(data)
        labels = list(labels) if labels is not None else [
            f"l0 = {p.params.l0:g} µm" if p.params is not None else f"probe {k + 1}"
            for k, p in enumerate(probes)]
        if len(labels) != len(probes):
            raise ConfigError(f"{len(labels)} labels for {len(probes)} probes")
        rng = np.random.default_rng(self.seed)
        relax, summary, censor = {}, [], {}
        for lab, pr in zip(labels, probes):
            for col in ("pressure", "force_inplane_sum"):
                for q in self.levels:
                    v, seen = relaxation_times(pr, q, col, censored=True)
                    relax[(lab, col, q)] = np.where(seen, v, np.nan)
                    censor[(lab, col, q)] = (v, seen)
                    med, se = _km_median_se(v, seen, rng)
                    naive, _ = _median_se(np.where(seen, v, np.nan), rng)
                    summary.append({"label": lab, "column": col, "level": q,
                                    "median_s": med, "se_s": se,
                                    "median_uncensored_s": naive, "n_events": len(pr),
                                    "n_censored": int(np.sum(~seen))})
        self._probes, self._labels = probes, labels
        self._relax, self._summary, self._censor = relax, summary, censor
        return self._done()

    @result
    def relaxation_censored(self) -> dict:
        """``{(label, column, q): (times [s], observed)}``: censored events carry the time
        to their trace's end and ``observed`` False (for :func:`km_median`)."""
        return self._censor

    @result
    def labels(self) -> list[str]:
        return self._labels

    @result
    def relaxation(self) -> dict:
        return self._relax

    @result
    def summary(self) -> list[dict]:
        return self._summary

    @result
    def n_events(self) -> list[int]:
        return [len(p) for p in self._probes]

    def plot(self, axes=None, n_examples: int = 3, window=(-6.0, 4.0), seed: int = 1):
        """One column per probe, ``n_examples`` rows: force (green, left) and |n_z|
        (purple, right) against ``t - t_vertical`` [min], t_r dashed grey, the start of
        verticalization (t = 0) red; complete traces (from birth) preferred."""
        self._require()
        import matplotlib.pyplot as plt

        n_col = len(self._probes)
        if axes is None:
            fig, axes = plt.subplots(n_examples, n_col, figsize=(3.4 * n_col, 2.1 * n_examples),
                                     constrained_layout=True, squeeze=False)
        axes = np.asarray(axes).reshape(n_examples, n_col)
        rng = np.random.default_rng(seed)
        for c, (pr, lab) in enumerate(zip(self._probes, self._labels)):
            ev, tr = pr.events, pr.traces
            order = np.flatnonzero(ev["complete"] == 1) if len(pr) else np.zeros(0, int)
            rest = np.setdiff1d(np.arange(len(pr)), order)
            pick = list(rng.permutation(order)) + list(rng.permutation(rest))
            for r in range(n_examples):
                ax = axes[r, c]
                if r >= len(pick):
                    ax.axis("off")
                    continue
                k = int(pick[r])
                sel = tr["event"] == k
                t = (tr["time"][sel] - ev["time_vertical"][k]) / 60.0
                ax.plot(t, tr["force_inplane_sum"][sel], "-", color=GREEN, lw=1.2)
                ax.axvline(0.0, color=RED, ls="--", lw=1.0)
                ax.axvline((ev["time"][k] - ev["time_vertical"][k]) / 60.0, color="0.5",
                           ls=":", lw=1.0)
                ax.set_xlim(max(window[0], float(t.min()) if t.size else window[0]),
                            window[1])
                ax.set_ylabel("in-plane force [pN]", color=GREEN, fontsize=7)
                twin = ax.twinx()
                twin.plot(t, tr["nz"][sel], "-", color=PURPLE, lw=1.2)
                twin.set_ylim(0.0, 1.05)
                twin.set_ylabel(r"$|n_z|$", color=PURPLE, fontsize=7)
                born = "from birth" if ev["complete"][k] else "partial"
                ax.set_title(f"{lab}: ℓ_r = {ev['length'][k]:.2f} µm, {born}", fontsize=7)
                if r == n_examples - 1:
                    ax.set_xlabel("time since starting to become vertical [min]")
        return axes

    def plot_relaxation(self, ax=None):
        """Distribution of the pressure relaxation times (q = 1/2) per probe (events that
        relaxed within their trace; the legend gives the censoring-aware median)."""
        self._require()
        ax = new_axes(ax)
        q = self.levels[0]
        for lab in self._labels:
            v = self._relax[(lab, "pressure", q)]
            n_cens = int(np.sum(~np.isfinite(v)))
            v = v[np.isfinite(v)] / 60.0
            km = next(r["median_s"] for r in self._summary if r["label"] == lab
                      and r["column"] == "pressure" and r["level"] == q)
            if v.size:
                ax.hist(v, bins=np.linspace(0, max(v.max(), 1.0), 25), histtype="step", lw=1.5,
                        label=f"{lab}: Kaplan-Meier median {km / 60.0:.2f} min\n"
                              f"({v.size} relaxed, {n_cens} censored by the trace's end)")
        ax.set_xlabel(f"pressure relaxation time to {q:.2g} of the peak [min]")
        ax.set_ylabel("events")
        ax.legend(fontsize=7, frameon=False)
        return ax


class ContactThresholds(Analysis):
    """Observed p_r, uniform-pressure p_t and the contact-record thresholds (Suppl. Fig. 6).

    Parameters
    ----------
    length_bins : edges of the ℓ bins [µm] (default 0.2 µm wide).
    min_count : fewest events for a bin mean.

    Results (pooled over probes): ``lengths`` [µm], ``pressures`` p_r, ``p_uniform``
    p_t(ℓ), ``p_contacts`` (NaN where the recorded forces never destabilise the cell),
    ``length_edges``, ``mean_pressure``, ``mean_uniform``, ``mean_contacts`` per bin,
    ``ratio_contacts_uniform`` (mean over events of p_contacts / p_t).
    """

    def __init__(self, length_bins=None, min_count: int = 3) -> None:
        self.length_bins = None if length_bins is None else np.asarray(length_bins, float)
        self.min_count = int(min_count)

    def compute(self, data) -> "ContactThresholds":
        from ..theory.contact_threshold import contact_threshold
        from ..theory.model_cell import ModelCell

        probes = _probes(data)
        L, P, PT, PC = [], [], [], []
        for pr in probes:
            if pr.params is None:
                raise ConfigError("ContactThresholds needs the model parameters of each probe")
            ev, co = pr.events, pr.contacts
            pt = uniform_threshold(pr.params, ev["length"])
            for k in range(len(pr)):
                sel = co["event"] == k
                cell = ModelCell.from_params(pr.params, l=float(ev["length"][k]))
                if sel.any():
                    res = contact_threshold(cell, co["force"][sel], co["angle"][sel],
                                            co["position"][sel])
                    PC.append(res.pressure)
                else:
                    PC.append(math.nan)
            L.append(ev["length"])
            P.append(ev["pressure"])
            PT.append(pt)
        self._l, self._p = np.concatenate(L), np.concatenate(P)
        self._pt, self._pc = np.concatenate(PT), np.asarray(PC, float)
        edges = self.length_bins
        if edges is None:
            top = float(np.nanmax(self._l)) if self._l.size else 1.0
            edges = np.arange(0.0, top + 0.2, 0.2)
        self._edges = edges
        self._means = {name: self._binned(v) for name, v in
                       (("p", self._p), ("pt", self._pt), ("pc", self._pc))}
        return self._done()

    def _binned(self, y):
        ok = np.isfinite(y) & np.isfinite(self._l)
        cnt = np.histogram(self._l[ok], bins=self._edges)[0]
        with np.errstate(invalid="ignore", divide="ignore"):
            m = np.histogram(self._l[ok], bins=self._edges, weights=y[ok])[0] / cnt
        m[cnt < self.min_count] = np.nan
        return m

    @result
    def lengths(self):
        return self._l

    @result
    def pressures(self):
        return self._p

    @result
    def p_uniform(self):
        return self._pt

    @result
    def p_contacts(self):
        return self._pc

    @result
    def length_edges(self):
        return self._edges

    @result
    def mean_pressure(self):
        return self._means["p"]

    @result
    def mean_uniform(self):
        return self._means["pt"]

    @result
    def mean_contacts(self):
        return self._means["pc"]

    @result
    def ratio_contacts_uniform(self) -> tuple[float, float, int]:
        """Mean, SEM and count of p_contacts / p_t over the events with both finite."""
        ok = np.isfinite(self._pc) & np.isfinite(self._pt) & (self._pt > 0)
        r = self._pc[ok] / self._pt[ok]
        if not r.size:
            return math.nan, math.nan, 0
        return float(r.mean()), float(r.std(ddof=1) / math.sqrt(r.size)) if r.size > 1 \
            else math.nan, int(r.size)

    def plot(self, ax=None):
        """p_r against ℓ (points), <p_r> (black dashed), p_t (magenta dashed) and the mean
        of the contact-record thresholds (purple dashed), as in Supplementary Fig. 6."""
        self._require()
        ax = new_axes(ax, (4.4, 3.4))
        c = 0.5 * (self._edges[1:] + self._edges[:-1])
        ax.plot(self._l, self._p, "o", color="0.6", ms=2.5, alpha=0.6, label=r"events $p_r$")
        ax.plot(c, self.mean_pressure, "--", color="k", lw=1.8,
                label=r"$\langle p_r\rangle$")
        ax.plot(c, self.mean_uniform, "--", color=MAGENTA, lw=1.5,
                label=r"uniform pressure $p_t$ (mean at the events' ℓ)")
        ax.plot(c, self.mean_contacts, "--", color=PURPLE, lw=1.5,
                label="recorded contact forces, rescaled (mean)")
        ax.set_xlabel(r"cell cylinder length $\ell$ [µm]")
        ax.set_ylabel(r"reorientation pressure $p_r$ [pN/µm]")
        ax.set_ylim(bottom=0.0)
        ax.legend(fontsize=6.5, frameon=False)
        return ax


def threshold_ratio(lengths, pressures, ages, params, edges=None, min_age: float = 300.0,
                    min_count: int = 3) -> dict:
    """``<p_r>/p_t(ℓ)`` per ℓ bin: all events, events at least ``min_age`` [s] after the
    cell's birth (``old``) and the others (``young``).

    Returns ``{"edges", "all", "old", "young"}``; each entry a dict with ``ratio``
    (mean of p_r/p_t per bin), ``sem`` and ``count`` arrays, and the pooled ``mean``,
    ``mean_sem`` and ``n`` over the events with p_t > 0.
    """
    l = np.asarray(lengths, float)
    p = np.asarray(pressures, float)
    age = np.asarray(ages, float)
    pt = uniform_threshold(params, l)
    if edges is None:
        top = float(np.nanmax(l)) if l.size else 1.0
        edges = np.arange(0.8, top + 0.2, 0.2)
    edges = np.asarray(edges, float)
    out = {"edges": edges}
    ok0 = np.isfinite(l) & np.isfinite(p) & (pt > 0)
    for name, sel in (("all", ok0), ("old", ok0 & (age >= min_age)),
                      ("young", ok0 & (age < min_age))):
        r = p[sel] / pt[sel]
        idx = np.digitize(l[sel], edges) - 1
        nb = edges.size - 1
        ratio, sem, cnt = np.full(nb, np.nan), np.full(nb, np.nan), np.zeros(nb, int)
        for b in range(nb):
            v = r[idx == b]
            cnt[b] = v.size
            if v.size >= min_count:
                ratio[b] = v.mean()
                sem[b] = v.std(ddof=1) / math.sqrt(v.size)
        out[name] = {"ratio": ratio, "sem": sem, "count": cnt,
                     "mean": float(r.mean()) if r.size else math.nan,
                     "mean_sem": float(r.std(ddof=1) / math.sqrt(r.size)) if r.size > 1
                     else math.nan, "n": int(r.size)}
    return out


def write_probe_plots(probes, directory, labels=None, overwrite: bool = False) -> list[str]:
    """Supplementary Fig. 5 (``event_traces.png``), the relaxation times
    (``pressure_relaxation.png``) and Supplementary Fig. 6 (``contact_thresholds.png``)
    of one or several probes (e.g. one per l0) into ``directory``."""
    from pathlib import Path

    import matplotlib.pyplot as plt

    out = Path(directory)
    names = ("event_traces.png", "pressure_relaxation.png", "contact_thresholds.png")
    if not overwrite:
        clash = [str(out / n) for n in names if (out / n).exists()]
        if clash:
            raise ConfigError(f"{clash[0]} exists already; pass overwrite=True")
    out.mkdir(parents=True, exist_ok=True)
    probes = _probes(probes)
    et = EventTraces().compute(probes, labels)
    files = []
    axes = et.plot(n_examples=3)
    fig = axes.flat[0].figure
    fig.suptitle("reorienting cells (Suppl. Fig. 5): in-plane force (green), |n_z|\n"
                 "(purple); red: |n_z| = 0.25, grey: force peak t_r", fontsize=8)
    fig.savefig(out / names[0], dpi=150)
    plt.close(fig)
    files.append(str(out / names[0]))
    fig, ax = plt.subplots(figsize=(4.6, 3.4), constrained_layout=True)
    et.plot_relaxation(ax)
    fig.suptitle("pressure relaxation after the force peak", fontsize=9)
    fig.savefig(out / names[1], dpi=150)
    plt.close(fig)
    files.append(str(out / names[1]))
    ct = ContactThresholds().compute(probes)
    fig, ax = plt.subplots(figsize=(4.6, 3.6), constrained_layout=True)
    ct.plot(ax)
    r, rs, n = ct.ratio_contacts_uniform
    fig.suptitle(f"recorded contact forces rescaled to the instability (Suppl. Fig. 6)\n"
                 f"mean p_contacts/p_t = {r:.2f} ± {rs:.2f} over {n} events", fontsize=9)
    fig.savefig(out / names[2], dpi=150)
    plt.close(fig)
    files.append(str(out / names[2]))
    return files


def recorded_report(paths, label: str, seed: int = 0, contacts: bool = True):
    """The recorded-trace part of ``analyze``'s group report: ``(dict, objects)``.

    From the traces and contact records the engine wrote into the runs ``paths``
    (pooled): the number of recorded events and of complete ones (trace from birth), the
    median pressure and force relaxation times after the peak (``q`` = 1/2 and 1/e; SE by
    bootstrap; censored events counted) and, with ``contacts``, the mean ratio of the
    contact-record threshold to the uniform-pressure p_t (Supplementary Fig. 6).  Raises
    ConfigError when the runs recorded no traces.
    """
    from .probe import ProbeResult

    rec = merge_probes([ProbeResult.from_trajectory(p) for p in paths])
    et = EventTraces(seed=seed).compute(rec, [label])
    rep = {"n_recorded_events": len(rec),
           "n_complete_traces": int(np.sum(rec.events["complete"])) if len(rec) else 0,
           "relaxation_after_peak": [
               {"column": s["column"], "level": s["level"],
                "median_min": s["median_s"] / 60.0, "se_min": s["se_s"] / 60.0,
                "median_uncensored_min": s["median_uncensored_s"] / 60.0,
                "n_events": s["n_events"], "n_censored": s["n_censored"]}
               for s in et.summary]}
    objs = {"event_traces": et}
    if contacts and len(rec):
        ct = ContactThresholds().compute(rec)
        r, rs, n = ct.ratio_contacts_uniform
        rep["p_contacts_over_p_t"] = {"mean": r, "sem": rs, "n": n}
        objs["contact_thresholds"] = ct
    return rep, objs
