"""Supplementary Fig. 2: the full 3D model against the quasi-3D model.

The Supplement ("Validation of quasi-3D approximation of the agent-based model") grows
full-3D biofilms (detached cells kept) with the ambient viscosity of bulk rheology,
``eta0 = 20 Pa s``, and four ratios of ambient to surface viscosity,

    eta0 / eta1 = 1e-5, 1e-4, 1e-3, 1e-2   (eta1 = 2e6, 2e5, 2e4, 2e3 Pa s),

and shows them at ``t = 250 min`` (a-d: renders; e-h: ``P(|n_z|)`` of the surface-adhered
cells), with, in (f) (``eta0/eta1 = 1e-4``, the measured ``eta1 = 2e5 Pa s``), the
quasi-3D biofilm of the main text in green: detached cells removed and the larger
effective ambient viscosity ``eta0 = 1e-2 eta1 = 2000 Pa s`` (preset ``paper``).

Runs.  The full-3D biofilms are the figure's own sweep (:func:`s2_spec`, in
``RUNS/s2``): preset ``paper-3d`` (no removal, ``eta0 = 20 Pa s``, the RKC stepper),
``eta1 = eta0 / ratio`` for the four ratios, ``l0 = 1 µm`` (the main text's), to
``t_end = 250 min`` with a frame every 10 min; the same sweep holds the quasi-3D model
at the full-3D viscosities (preset ``paper`` with ``eta0 = 20 Pa s``, ``eta1 = 2e5 Pa
s``, with the RKC stepper of ``paper-3d``: at this small ``eta0`` RKF45 needs about 5x
the wall time; removal alone, the Supplement's "removing the detached cells results in a
slightly narrower peak").  The main text's quasi-3D biofilms are the size's own runs at
``l0 = 1 µm`` (:meth:`~verticalization.figures.base.Context.runs_at`), read at their frame
nearest 250 min.  Seeds: ``quick`` 1, 2; ``paper`` 1..5 (the quasi-3D curve: every seed of
the size, 2 or 10).

Measures, per run (the runs are the independent samples), over its surface-adhered cells
at the figure's time (:class:`~verticalization.analysis.orientation.OrientationDistribution`
with its default tolerance: lowest centre-line point below ``1.25 R``, as ``analyze``):

* the vertical fraction ``f_v`` (cells with ``|n_z| > 0.5``);
* the mean verticality of the vertical cells, ``<|n_z|>_v``;
* the width of the vertical peak, ``w = std(|n_z|; |n_z| > 0.5)`` (ddof 1; the estimator
  of ``analyze``'s ``vertical_peak_width``).

Two models are compared by the difference of their means over runs with the error
``sqrt(se_1^2 + se_2^2)`` and Student's t at 97.5 % for the Welch-Satterthwaite degrees of
freedom ``(se_1^2 + se_2^2)^2 / (se_1^4/(n_1 - 1) + se_2^4/(n_2 - 1))``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from .base import Context, Statement, check_size, fmt, mean_sem, save, write_csv

__all__ = ["RATIOS", "S2_SEEDS", "s2_spec", "s2_settings", "fig_s2", "welch"]

#: The Supplement's ratios eta0 / eta1 (panels a-d, e-h).
RATIOS = (1e-5, 1e-4, 1e-3, 1e-2)
#: The panel with the quasi-3D curve (f): the measured eta1 = 2e5 Pa s.
QUASI_RATIO = 1e-4
#: The time of the figure [min] and the birth length of its runs [µm].
TIME_MIN = 250.0
L0 = 1.0
#: Seeds of the full-3D runs per size.
S2_SEEDS = {"quick": [1, 2], "paper": [1, 2, 3, 4, 5]}
#: |difference| of the vertical fraction and of <|n_z|>_v within which quasi-3D
#: "reproduces" full 3D (our tolerance: the Supplement gives none).
SAME_FRACTION = 0.10
SAME_NZ = 0.05


def s2_settings(size: str) -> tuple[list[int], str]:
    """``(seeds, t_end)`` of the full-3D runs of a size: ``S2_SEEDS`` (another size: the
    first two of its seeds, or its ``s2_seeds``) and 250 min (or the size's ``s2_t_end``,
    for tests)."""
    s = check_size(size)
    seeds = list(s.get("s2_seeds", S2_SEEDS.get(size, list(s["seeds"])[:2])))
    return seeds, str(s.get("s2_t_end", f"{TIME_MIN:g}min"))


def eta1_of(ratio: float) -> float:
    """``eta1 = eta0 / ratio`` [Pa s] with the ``paper-3d`` preset's ``eta0`` (20 Pa s),
    rounded to 12 significant digits (2e6, not 1999999.9999999998)."""
    from ..params import preset

    return float(f"{preset('paper-3d').eta0 / ratio:.12g}")


def s2_spec(size: str) -> dict[str, Any]:
    """The sweep of the figure's own runs (see the module docstring)."""
    from ..params import preset

    seeds, t_end = s2_settings(size)
    full = preset("paper-3d")
    return {"preset": "paper-3d", "run": {"frame_interval": "10min"},
            "grid": {"eta1": [eta1_of(r) for r in RATIOS], "l0": [L0], "seed": seeds,
                     "t_end": [t_end]},
            "points": [{"preset": "paper", "eta0": full.eta0, "eta1": full.eta1,
                        "integrator": full.integrator, "l0": L0, "seed": s, "t_end": t_end}
                       for s in seeds]}


def welch(a: tuple[float, float, int], b: tuple[float, float, int]
          ) -> tuple[float, float, float]:
    """``(mean_a - mean_b, its error, t)`` of two means ``(mean, sem, n)``: the error
    ``sqrt(se_a^2 + se_b^2)``, ``t`` Student's 97.5 % point for the Welch-Satterthwaite
    degrees of freedom (NaN where an SEM is missing)."""
    from scipy.stats import t as student

    (ma, sa, na), (mb, sb, nb) = a, b
    d = ma - mb
    if not (math.isfinite(sa) and math.isfinite(sb)) or na < 2 or nb < 2:
        return d, math.nan, math.nan
    e2 = sa * sa + sb * sb
    if e2 == 0.0:
        return d, 0.0, math.nan
    dof = e2 * e2 / (sa ** 4 / (na - 1) + sb ** 4 / (nb - 1))
    return d, math.sqrt(e2), float(student.ppf(0.975, dof))


def _frame_summary(runs, time_s: float) -> dict[str, Any]:
    """The P(|n_z|) of the surface cells of ``runs`` at ``time_s`` (pooled, and mean and
    SEM of the per-run densities) and the per-run measures of the module docstring."""
    from ..analysis.cells import VERTICAL_NZ, on_surface, verticality
    from ..analysis.orientation import OrientationDistribution

    pooled = OrientationDistribution(time=time_s).compute(runs)
    per = [OrientationDistribution(time=time_s).compute([r]) for r in runs]
    dens = np.array([p.density for p in per])
    mean_nz = []
    for r in runs:
        cells = r.frame(r.nearest_frame(time_s))
        nz = verticality(cells["director"])[on_surface(cells, r.radius)]
        v = nz[nz > VERTICAL_NZ]
        mean_nz.append(float(v.mean()) if v.size else math.nan)
    n = len(runs)
    sem = dens.std(axis=0, ddof=1) / math.sqrt(n) if n > 1 else np.full(dens.shape[1], np.nan)
    fv = [p.vertical_fraction for p in per]
    w = [float(p.vertical_peak_widths[0]) for p in per]
    return {"pooled": pooled, "edges": pooled.bin_edges, "mean_density": dens.mean(axis=0),
            "sem_density": sem, "n_runs": n, "times_min": pooled.frame_times / 60.0,
            "n_surface": [p.n_cells for p in per],
            "n_cells": [int(r.frame(r.nearest_frame(time_s))["position"].shape[0])
                        for r in runs],
            "fv": fv, "fv_stat": (*mean_sem(fv), _count(fv)),
            "nz": mean_nz, "nz_stat": (*mean_sem(mean_nz), _count(mean_nz)),
            "w": w, "w_stat": (*mean_sem(w), _count(w))}


def _count(values) -> int:
    return int(sum(1 for v in values if v is not None and math.isfinite(v)))


def _check_time(summary: dict[str, Any], time_min: float, what: str, dt_min: float) -> None:
    off = np.abs(summary["times_min"] - time_min)
    if off.size and float(off.max()) > 0.5 * dt_min + 1e-6:
        raise ConfigError(f"figure s2: the {what} runs have no frame within {0.5 * dt_min:g} "
                          f"min of t = {time_min:g} min (nearest: "
                          f"{summary['times_min'][int(off.argmax())]:g} min): they end "
                          f"earlier, or their frames are further apart")


def _render(ax, run, time_s: float, legend: bool) -> str:
    """A perspective render of ``run``'s frame nearest ``time_s`` into ``ax`` (the package's
    renderer, as ``verticalization render --view perspective``); returns how it was drawn.
    Without a renderer (no Pillow): a side view of the cell centres, said in the title."""
    k = run.nearest_frame(time_s)
    try:
        from ..viz import render_frame

        image = render_frame(run.name, frame=k, view="perspective", size=(960, 720),
                             legend=legend, caption=False, scale_bar=True)
    except ImportError:
        from ..analysis.cells import VERTICAL_NZ, verticality

        cells = run.frame(k)
        pos = cells["position"]
        vert = verticality(cells["director"]) > VERTICAL_NZ
        ax.scatter(pos[:, 0], pos[:, 2], s=6, c=np.where(vert, "#c8373d", "#3b6fb6"))
        ax.axhline(0.0, color="#8b5a2b")
        ax.set_aspect("equal")
        ax.set_xlabel("x [µm]")
        ax.set_ylabel("z [µm]")
        return "side views of the cell centres (renderer unavailable)"
    ax.imshow(image)
    ax.set_axis_off()
    return "perspective renders"


def _stairs(ax, s: dict[str, Any], colour: str, label: str) -> None:
    """The mean over runs of P(|n_z|) as a histogram line, its SEM as a band."""
    edges, m = s["edges"], s["mean_density"]
    e = np.nan_to_num(s["sem_density"])
    ax.stairs(m + e, edges, baseline=np.maximum(m - e, 1e-12), fill=True, color=colour,
              alpha=0.25, lw=0)
    ax.stairs(m, edges, color=colour, lw=1.3, label=label)


def _sci(x: float) -> str:
    """``x`` as mathtext ``a·10^k`` (``10^k`` when a = 1)."""
    k = int(math.floor(math.log10(abs(x)) + 1e-9))
    a = x / 10.0 ** k
    head = "" if math.isclose(a, 1.0) else f"{a:.3g}\\cdot"
    return f"${head}10^{{{k}}}$"


def _counts(run, time_s: float) -> str:
    """"N cells, S on the surface, V vertical" of a run's frame nearest ``time_s``."""
    from ..analysis.cells import VERTICAL_NZ, on_surface, verticality

    cells = run.frame(run.nearest_frame(time_s))
    surf = on_surface(cells, run.radius)
    vert = verticality(cells["director"]) > VERTICAL_NZ
    return (f"{surf.size} cells, {int(surf.sum())} on the surface "
            f"({int((surf & vert).sum())} vertical)")


def fig_s2(ctx: Context, out: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..config import duration

    seeds, t_end = s2_settings(ctx.size)
    time_s = min(TIME_MIN * 60.0, duration(t_end, "t_end"))
    time_min = time_s / 60.0
    dt_min = 10.0
    runs3d = ctx.extra("s2", s2_spec(ctx.size))
    by_ratio: dict[float, list] = {r: [] for r in RATIOS}
    removal = []
    for values, run in runs3d:
        if values.get("preset") == "paper":
            removal.append(run)
            continue
        ratio = min(RATIOS, key=lambda r: abs(math.log(eta1_of(r) / float(values["eta1"]))))
        by_ratio[ratio].append(run)
    missing = [r for r, rs in by_ratio.items() if not rs]
    if missing:
        raise ConfigError(f"figure s2: no finished full-3D run at eta0/eta1 = "
                          f"{', '.join(f'{r:g}' for r in missing)}")
    quasi = ctx.runs_at(L0)
    full = {r: _frame_summary(rs, time_s) for r, rs in by_ratio.items()}
    q = _frame_summary(quasi, time_s)
    rem = _frame_summary(removal, time_s) if removal else None
    for r, s in full.items():
        _check_time(s, time_min, f"full-3D (eta0/eta1 = {r:g})", dt_min)
    _check_time(q, time_min, "quasi-3D", dt_min)

    eta0_3d = float(by_ratio[RATIOS[0]][0].params.eta0)
    qp = quasi[0].params
    fig = plt.figure(figsize=(13.0, 6.6), constrained_layout=True)
    grid = fig.add_gridspec(2, len(RATIOS), height_ratios=[1.05, 1.0])
    how = ""
    letters = "abcdefgh"
    ymax = max(float(np.nanmax(s["mean_density"] + np.nan_to_num(s["sem_density"])))
               for s in [*full.values(), q])
    # log axis: the smallest non-zero density of one run (one cell in a bin) sets the floor
    ylow = 0.5 * min(float(np.min(s["mean_density"][s["mean_density"] > 0]))
                     for s in [*full.values(), q])
    for i, r in enumerate(RATIOS):
        ax = fig.add_subplot(grid[0, i])
        run = by_ratio[r][0]
        how = _render(ax, run, time_s, legend=False)
        ax.set_title(f"{letters[i]}  $\\eta_0/\\eta_1$ = {_sci(r)}, $\\eta_1$ = "
                     f"{_sci(eta1_of(r))} Pa s\nseed {run.seed}: {_counts(run, time_s)}",
                     fontsize=8, loc="left")
        s = full[r]
        ax = fig.add_subplot(grid[1, i])
        _stairs(ax, s, "black", f"full 3D ({s['n_runs']} runs, {sum(s['n_surface'])} cells)")
        if math.isclose(r, QUASI_RATIO):
            _stairs(ax, q, "#2ca02c", f"quasi-3D, $\\eta_0$ = {qp.eta0:g} Pa s "
                                     f"({q['n_runs']} runs, {sum(q['n_surface'])} cells)")
            inset = ax.inset_axes([0.2, 0.42, 0.6, 0.56])
            _render(inset, quasi[0], time_s, legend=False)
            inset.set_title(f"quasi-3D, seed {quasi[0].seed}: {_counts(quasi[0], time_s)}",
                            fontsize=6, pad=1)
        ax.set_xlim(0.0, 1.0)
        ax.set_yscale("log")
        ax.set_ylim(ylow, 2.0 * ymax)
        ax.set_xlabel(r"verticality $|n_z|$")
        if i == 0:
            ax.set_ylabel(r"$P(|n_z|)$ of the surface-adhered cells")
        if math.isclose(r, QUASI_RATIO):  # below the inset, above the histogram's tails
            ax.legend(fontsize=6, loc="center", bbox_to_anchor=(0.5, 0.31), frameon=False)
        else:
            ax.legend(fontsize=6, loc="lower center", frameon=False)
        ax.set_title(f"{letters[4 + i]}  t = {time_min:g} min, vertical fraction "
                     f"{fmt(s['fv_stat'][0], s['fv_stat'][1], '.2f')}", fontsize=8,
                     loc="left")
    fig.suptitle(f"Suppl. Fig. 2: full 3D ($\\eta_0$ = {eta0_3d:g} Pa s, detached cells kept) "
                 f"against quasi-3D (detached cells removed), l0 = {L0:g} µm; "
                 f"\ntop: {how} at t = {time_min:g} min (blue: horizontal, red: vertical, "
                 f"$|n_z|$ > 0.5; brown: the surface); bottom: $P(|n_z|)$ of the surface-adhered "
                 f"cells, mean over runs, band ± SEM", fontsize=9)
    files = save(fig, out, "s2")

    header = ["series", "preset", "eta0_Pa_s", "eta1_Pa_s", "eta0_over_eta1", "time_min",
              "bin_low", "bin_high", "P_pooled", "P_mean_over_runs", "P_sem_over_runs",
              "n_runs", "n_surface_cells", "vertical_fraction_mean", "vertical_fraction_sem",
              "mean_nz_vertical_mean", "mean_nz_vertical_sem", "peak_width_mean",
              "peak_width_sem"]
    series = [(f"full-3D ratio={r:g}", "paper-3d", eta0_3d, eta1_of(r), r, full[r])
              for r in RATIOS]
    series.append(("quasi-3D main text", "paper", float(qp.eta0), float(qp.eta1),
                   float(qp.eta0 / qp.eta1), q))
    if rem is not None:
        rp = removal[0].params
        series.append(("quasi-3D at full-3D viscosities", "paper", float(rp.eta0),
                       float(rp.eta1), float(rp.eta0 / rp.eta1), rem))
    rows = []
    for name, pre, e0, e1, ratio, s in series:
        e = s["edges"]
        for k in range(e.size - 1):
            rows.append((name, pre, e0, e1, ratio, float(np.mean(s["times_min"])),
                         float(e[k]), float(e[k + 1]), float(s["pooled"].density[k]),
                         float(s["mean_density"][k]), float(s["sem_density"][k]), s["n_runs"],
                         int(sum(s["n_surface"])), s["fv_stat"][0], s["fv_stat"][1],
                         s["nz_stat"][0], s["nz_stat"][1], s["w_stat"][0], s["w_stat"][1]))
    files.append(write_csv(out / "s2.csv", header, rows))
    return files, _statements(full, q, rem, qp, eta0_3d, time_min)


def _same(d: float, e: float, t: float, tol: float) -> str:
    """Equivalence within ``tol``: "yes" if ``|d| + t e < tol``, "no" if ``|d| - t e > tol``."""
    if not (math.isfinite(d) and math.isfinite(e) and math.isfinite(t)):
        return "unresolved"
    return "yes" if abs(d) + t * e < tol else "no" if abs(d) - t * e > tol else "unresolved"


def _stat(s: dict[str, Any], key: str, spec: str = ".3f") -> str:
    m, e, n = s[key]
    return f"{fmt(m, e, spec)} ({n} runs)"


def _statements(full, q, rem, qp, eta0_3d: float, time_min: float) -> list[Statement]:
    from .panels import _sign, _slope, _t95

    ref = full[QUASI_RATIO]
    src = "Supplement, 'Validation of quasi-3D approximation' (Suppl. Fig. 2f)"
    at = f"t = {time_min:g} min, l0 = {L0:g} µm"
    st = []
    d, e, t = welch(ref["w_stat"], q["w_stat"])
    st.append(Statement(
        "Removing the detached cells results in a slightly narrower peak of the vertical "
        "cell orientation distribution: main-text quasi-3D against full 3D at "
        "eta0/eta1 = 1e-4", src, "narrower with removal (no number)",
        f"peak width w = std(|n_z| > 0.5): full 3D {_stat(ref, 'w_stat')}, quasi-3D "
        f"(eta0 = {qp.eta0:g} Pa s) {_stat(q, 'w_stat')}; w_3D - w_q3D = "
        f"{fmt(d, e, '.3f')} (t = {t:.3g}); {at}", _sign(d, e, t),
        "w_3D - w_q3D > t x error: yes; < -t x error: no (Welch, Student's t at 97.5 %)",
        note="the main-text quasi-3D model has the larger eta0 = 1e-2 eta1 that the "
             "Supplement chose to match the full-3D distribution"))
    if rem is not None:
        d, e, t = welch(ref["w_stat"], rem["w_stat"])
        st.append(Statement(
            "Removing the detached cells results in a slightly narrower peak (removal "
            f"alone: quasi-3D at the full-3D viscosities, eta0 = {eta0_3d:g} Pa s, eta1 = "
            f"{eta1_of(QUASI_RATIO):.0e} Pa s)", "Supplement, 'Validation of quasi-3D "
            "approximation'", "narrower with removal (no number)",
            f"w: full 3D {_stat(ref, 'w_stat')}, quasi-3D at eta0 = {eta0_3d:g} Pa s "
            f"{_stat(rem, 'w_stat')}; w_3D - w_q3D = {fmt(d, e, '.3f')} (t = {t:.3g}); {at}",
            _sign(d, e, t), "as above", note="not in the figure: our own control"))
    for key, name, tol in (("fv_stat", "vertical fraction of the surface cells", SAME_FRACTION),
                           ("nz_stat", "mean |n_z| of the vertical surface cells", SAME_NZ)):
        d, e, t = welch(q[key], ref[key])
        st.append(Statement(
            f"The quasi-3D model with eta0 = 1e-2 eta1 reproduces the orientational patterning "
            f"of the surface layer of the full 3D model for smaller biofilms ({name})", src,
            "reproduces (no number)",
            f"quasi-3D {_stat(q, key)}, full 3D at 1e-4 {_stat(ref, key)}; difference "
            f"{fmt(d, e, '.3f')} (t = {t:.3g}); {at}", _same(d, e, t, tol),
            f"|difference| + t x error < {tol:g}: yes; |difference| - t x error > {tol:g}: no "
            f"(the tolerance {tol:g} is ours: the Supplement gives none)"))
    ratios = np.array([r for r in RATIOS for _ in full[r]["fv"]], float)
    fv = np.array([v for r in RATIOS for v in full[r]["fv"]], float)
    ok = np.isfinite(fv)
    s, se, dof = _slope(np.log10(ratios[ok]), fv[ok]) if ok.sum() > 2 else \
        (math.nan, math.nan, 0)
    per = "; ".join(f"{r:g}: {fmt(full[r]['fv_stat'][0], full[r]['fv_stat'][1], '.3f')} "
                    f"(cells at t: {sum(full[r]['n_cells'])} in {full[r]['n_runs']} runs, "
                    f"{sum(full[r]['n_surface'])} on the surface)" for r in RATIOS)
    st.append(Statement(
        "How the vertical fraction of the surface cells changes with eta0/eta1 (full 3D)",
        "Supplement, Suppl. Fig. 2e-h", "no number stated (the distributions are shown)",
        f"vertical fraction by eta0/eta1 = {per}; slope d f_v / d log10(eta0/eta1) = "
        f"{fmt(s, se, '.3f')} over {int(ok.sum())} runs", "unresolved",
        f"nothing to compare with; the slope is a least-squares fit over runs (t = "
        f"{_t95(dof):.3g} for {dof} degrees of freedom)" if dof >= 1 else
        "nothing to compare with", note="the paper states no number for it"))
    return st
