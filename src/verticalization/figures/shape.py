"""Fig. 4c, predicted: the aspect ratio H/R_B of full-3D model biofilms against volume, by l0.

The paper shows Fig. 4c for experiments only ("Biofilm aspect ratio H/R_B for
experimental biofilms grown under different treatments, where the biofilm height is
defined as H = 3V/2R_B^2"), and states: "For equal rates of total volume growth, we expect
a biofilm that expands more rapidly along the surface to develop a lower aspect ratio
H/R_B ... In particular, the measured aspect ratio H/R_B increases with cell length over a
wide range of volumes (Fig. 4c)", under the heading "Increasing cell length yields more
rapidly expanding, flatter biofilms".  The heading (flatter: a lower H/R_B for longer
cells) and the sentence (H/R_B increases with cell length) say opposite things; the
figure tests both readings on the model.

Runs.  The figure's own sweep (:func:`c4_spec`, in ``RUNS/4c``): preset ``paper-3d``
(every cell kept, the RKC stepper), ``l0`` = 1 and 2 µm (``quick``; seeds 1, 2, 5 h) or
1, 1.5, 2 and 2.5 µm (``paper``; seeds 1-3, 6 h), a frame every 10 min, no event
recorder.

Measures (:class:`~verticalization.analysis.structure.ColonyStructure`, every frame of a
run): the union volume V of the cells, the basal radius R_B of the surface-adhered cells'
footprints, the top height H_top; the aspect ratio in the paper's reading
``3V/(2 R_B^3)`` (as printed, V the union volume) and measured directly, ``H_top/R_B``.
Each run's series is interpolated in log V at the volumes :data:`VOLUMES` (from 8 cells
on; the runs are the independent samples); at each volume that every run spans, the slope
of the aspect ratio against l0 over runs (least squares, Student's t at 97.5 % for n - 2
degrees of freedom) gives a verdict, and a statement is "yes" or "no" when at least two
volumes give it and none differs.  The expansion speed c* of the same runs (as ``analyze``) tests
"more rapidly expanding".
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from .base import Context, Statement, check_size, fmt, mean_sem, save, write_csv

__all__ = ["C4_SETTINGS", "VOLUMES", "c4_spec", "c4_settings", "fig_4c"]

#: l0 values [µm], seeds and t_end of the figure's runs per size.
C4_SETTINGS = {"quick": {"l0": [1.0, 2.0], "seeds": [1, 2], "t_end": "5h"},
               "paper": {"l0": [1.0, 1.5, 2.0, 2.5], "seeds": [1, 2, 3], "t_end": "6h"}}
#: Volumes [µm³] at which the aspect ratios are compared (each only if every run spans it).
VOLUMES = (100.0, 200.0, 500.0, 1000.0, 2000.0)


def c4_settings(size: str) -> dict[str, Any]:
    """l0 values, seeds and t_end of a size (``C4_SETTINGS``; another size, e.g. a test's:
    its own ``c4_l0``, ``c4_seeds`` and ``c4_t_end``, defaulting to ``quick``'s)."""
    s = check_size(size)
    base = C4_SETTINGS.get(size, C4_SETTINGS["quick"])
    return {"l0": list(s.get("c4_l0", base["l0"])), "seeds": list(s.get("c4_seeds",
                                                                        base["seeds"])),
            "t_end": str(s.get("c4_t_end", base["t_end"]))}


def c4_spec(size: str) -> dict[str, Any]:
    """The sweep of the figure's own runs (module docstring)."""
    c = c4_settings(size)
    return {"preset": "paper-3d", "run": {"frame_interval": "10min", "record": "off"},
            "grid": {"l0": c["l0"], "seed": c["seeds"], "t_end": [c["t_end"]]}}


def _at_volumes(v: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``y`` interpolated in log V at :data:`VOLUMES` (NaN outside the run's range)."""
    ok = np.isfinite(v) & np.isfinite(y) & (v > 0)
    v, y = v[ok], y[ok]
    out = np.full(len(VOLUMES), np.nan)
    if v.size < 2:
        return out
    order = np.argsort(v)
    lv, yy = np.log(v[order]), y[order]
    for k, vs in enumerate(VOLUMES):
        if lv[0] <= math.log(vs) <= lv[-1]:
            out[k] = float(np.interp(math.log(vs), lv, yy))
    return out


def _measure(runs) -> list[dict[str, Any]]:
    from ..analysis.expansion import ExpansionSpeed
    from ..analysis.structure import ColonyStructure

    out = []
    for r in runs:
        try:
            exp = ExpansionSpeed().compute(r)
            c = float(exp.mean_speed * 3600.0)
            rb = exp.basal_radii
        except ConfigError:
            c, rb = math.nan, None
        st = ColonyStructure().compute(r, basal_radii=rb)
        v = st.union_volume[0]
        fit, top = st.fit_aspect_ratio[0], st.aspect_ratio[0]
        # the first frames (a few cells) have no meaningful basal disc: from 8 cells on
        keep = st.n_cells[0] >= 8
        out.append({"l0": float(r.l0), "seed": r.seed, "t_min": st.times[0] / 60.0,
                    "V": v, "fit": fit, "top": top, "keep": keep,
                    "fit_at": _at_volumes(v[keep], fit[keep]),
                    "top_at": _at_volumes(v[keep], top[keep]), "c_star": c,
                    "layers_mean": float(st.layers_mean[0][-1]),
                    "layers_max": float(st.layers_max[0][-1]), "cells": int(st.n_cells[0][-1]),
                    "V_end": float(v[-1])})
    return out


def _slope_at(per: list[dict[str, Any]], key: str, k: int) -> tuple[float, float, int, int]:
    """Slope of ``key`` at volume ``k`` against l0 over the runs, its error, degrees of
    freedom and the number of runs; NaN unless every run spans the volume (a subset of
    the runs, those that grew largest, would bias the comparison)."""
    from .panels import _slope

    x = np.array([p["l0"] for p in per], float)
    y = np.array([p[key][k] for p in per], float)
    if not np.all(np.isfinite(y)):
        return math.nan, math.nan, 0, int(np.isfinite(y).sum())
    s, se, dof = _slope(x, y)
    return s, se, dof, int(y.size)


def fig_4c(ctx: Context, out: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .panels import _sign, _slope, _slope_criterion, _t95

    runs = [run for _, run in ctx.extra("4c", c4_spec(ctx.size))]
    per = sorted(_measure(runs), key=lambda p: (p["l0"], p["seed"] if p["seed"] is not None
                                               else 0))
    if not per:
        raise ConfigError("figure 4c: its sweep has no finished run")
    l0s = sorted({p["l0"] for p in per})
    cmap = plt.get_cmap("viridis")
    colour = {l0: cmap(i / max(len(l0s) - 1, 1) * 0.85) for i, l0 in enumerate(l0s)}
    fig, axes = plt.subplots(1, 3, figsize=(13.0, 4.0), constrained_layout=True)
    for ax, key, what in ((axes[0], "fit", r"$3V/(2R_B^3)$ (Fig. 4c as printed)"),
                          (axes[1], "top", r"$H_{top}/R_B$ (highest cell point)")):
        for p in per:
            m = p["keep"]
            ax.plot(p["V"][m], p[key][m], "-", lw=1.0, color=colour[p["l0"]], alpha=0.8,
                    label=f"l0 = {p['l0']:g} µm" if p["seed"] == min(
                        q["seed"] for q in per if q["l0"] == p["l0"]) else None)
        ax.set_xscale("log")
        ax.set_xlabel("biofilm volume V [µm³] (union of the cells)")
        ax.set_ylabel("aspect ratio " + what)
        ax.legend(fontsize=7, frameon=False)
    axes[0].set_title("a  the paper's reading, one line a run", fontsize=9, loc="left")
    axes[1].set_title("b  measured height, one line a run", fontsize=9, loc="left")
    ax = axes[2]
    for k, vs in enumerate(VOLUMES):
        for key, mk, ls in (("fit", "o", "-"), ("top", "s", "--")):
            ms = [mean_sem([p[f"{key}_at"][k] for p in per if p["l0"] == l0]) for l0 in l0s]
            m = np.array([a for a, _ in ms])
            e = np.array([b for _, b in ms])
            if not np.isfinite(m).any():
                continue
            ax.errorbar(l0s, m, yerr=np.nan_to_num(e), marker=mk, ls=ls, lw=1.0, ms=4,
                        capsize=2, color=plt.get_cmap("plasma")(k / len(VOLUMES)),
                        label=f"V = {vs:g} µm³" if key == "fit" else None)
    ax.set_xlabel("l0 [µm]")
    ax.set_ylabel("aspect ratio")
    ax.set_title("c  at fixed volume, mean ± SEM over runs\n(circles, solid: 3V/(2R_B³); "
                 "squares, dashed: H_top/R_B)", fontsize=8, loc="left")
    ax.legend(fontsize=7, frameon=False)
    seeds = sorted({p["seed"] for p in per})
    fig.suptitle("Fig. 4c predicted by the full-3D model (preset paper-3d, every cell kept): "
                 f"aspect ratio against volume for l0 = {', '.join(f'{x:g}' for x in l0s)} µm "
                 f"(seeds {', '.join(str(s) for s in seeds)})", fontsize=10)
    files = save(fig, out, "4c")

    header = ["l0_um", "seed", "volume_um3", "aspect_fit_3V_over_2RB3", "aspect_top"]
    rows = [(p["l0"], p["seed"], vs, float(p["fit_at"][k]), float(p["top_at"][k]))
            for p in per for k, vs in enumerate(VOLUMES)]
    files.append(write_csv(out / "4c.csv", header, rows))

    st = []
    src = "main text, 'Increasing cell length yields more rapidly expanding, flatter biofilms'"
    for key, name in (("fit_at", "3V/(2 R_B^3) (the paper's H = 3V/2R_B^2)"),
                      ("top_at", "H_top/R_B (the highest point of any cell)")):
        parts, verdicts = [], []
        for k, vs in enumerate(VOLUMES):
            s, se, dof, n = _slope_at(per, key, k)
            if not math.isfinite(s):
                continue
            v = _sign(s, se, _t95(dof))
            verdicts.append(v)
            parts.append(f"V = {vs:g} µm³: {fmt(s, se, '.3f')} per µm ({n} runs, {v})")
        # "over a wide range of volumes": at least two volumes, all with the same verdict
        agree = ("yes" if len(verdicts) >= 2 and all(v == "yes" for v in verdicts) else
                 "no" if len(verdicts) >= 2 and all(v == "no" for v in verdicts) else
                 "unresolved")
        st.append(Statement(
            f"The aspect ratio H/R_B increases with cell length over a wide range of volumes "
            f"(here {name}, the full-3D model)", src + " (Fig. 4c: experiments)",
            "increases with cell length (experiments; the heading says 'flatter')",
            "slope d(H/R_B)/d l0 by volume: " + ("; ".join(parts) or "no volume spanned by "
                                                 "every run"), agree,
            "at every volume that every run spans (at least two): slope > t SE: yes; "
            "< -t SE: no; mixed or within: unresolved (least squares over runs, Student's t "
            "at 97.5 %)",
            note="the paper's heading ('flatter biofilms' for longer cells) and this sentence "
                 "disagree; 'no' here means flatter"))
    x = np.array([p["l0"] for p in per], float)
    c = np.array([p["c_star"] for p in per], float)
    ok = np.isfinite(c)
    s, se, dof = _slope(x[ok], c[ok])
    by = "; ".join(f"{l0:g} µm: {fmt(*mean_sem([p['c_star'] for p in per if p['l0'] == l0]), '.2f')}"
                   for l0 in l0s)
    st.append(Statement(
        "Increasing cell length yields more rapidly expanding biofilms (full-3D model)", src,
        "c* increases with l0 (Fig. 4b, quasi-3D model and experiments)",
        f"c* [µm/h] by l0: {by}; slope {fmt(s, se, '.3f')} µm/h per µm",
        _sign(s, se, _t95(dof)), _slope_criterion("c* against l0 over runs", dof)))
    layers = "; ".join(
        f"{l0:g} µm (t = {max(p['t_min'][-1] for p in per if p['l0'] == l0):g} min): "
        f"{fmt(*mean_sem([p['layers_mean'] for p in per if p['l0'] == l0]), '.2f')}"
        f" (max {max(p['layers_max'] for p in per if p['l0'] == l0):g}; "
        f"{fmt(*mean_sem([p['cells'] for p in per if p['l0'] == l0]), '.0f')} cells, "
        f"V = {fmt(*mean_sem([p['V_end'] for p in per if p['l0'] == l0]), '.0f')} µm³)"
        for l0 in l0s)
    st.append(Statement(
        "Layers of cells at the end of the runs (mean over covered columns of the number "
        "of cells a vertical line meets)", "not in the paper (a model prediction)",
        "no number stated", f"at the end of the runs: {layers}", "unresolved",
        "nothing to compare with"))
    return files, st
