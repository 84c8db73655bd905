"""The paper's figures, one command each (``verticalization figure NAME``), and the report.

:data:`FIGURES` lists every figure of the paper this package knows about; the ones it
cannot make yet carry the reason (a capability still being built) instead of a drawing.
:func:`make_figure` runs the missing simulations through the sweep layer, draws the
figure (PDF, PNG), writes its numbers (CSV) and its comparison with the paper
(``NAME.md``).  :func:`verticalization.figures.report.reproduce` does all of them and
writes the report.  See ``docs/figures.md``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ..errors import ConfigError, did_you_mean
from .base import SIZES, Context, Figure, Statement, markdown_table

__all__ = ["FIGURES", "SIZES", "Context", "make_figure", "figure_names", "OUTPUTS"]

#: The files a figure writes into its directory: NAME.pdf, NAME.png, NAME.csv, NAME.md.
OUTPUTS = ("pdf", "png", "csv", "md")


def _registry() -> dict[str, Figure]:
    from . import curvature as c
    from . import events as ev
    from . import panels as p
    from . import quasi3d as q
    from . import shape as sh

    figs = [
        Figure("1c", "Verticality kymograph with onset and edge; P(n_z)", p.fig_1c),
        Figure("2a", "Reorientation pressure p_r against l, with the theory p_t", p.fig_2a),
        Figure("2b", "Reorientation torque log tau_r against l, with tau ~ l^2", p.fig_2b),
        Figure("2c", "Mean reorientation length and mean length against l0", p.fig_2c),
        Figure("2d", "Mean avalanche size against l0, with the null model", p.fig_2d),
        Figure("4b", "Expansion speed against l0, agent-based and continuum", p.fig_4b),
        # Fig. 4c predicted by the full-3D model: runs of its own (RUNS/4c)
        Figure("4c", "Aspect ratio H/R_B against volume by l0 (full-3D model)", sh.fig_4c,
               main_l0=()),
        Figure("s3", "Critical loads of a compressed line of cells against mode (theory)",
               p.fig_s3, needs_runs=False),
        Figure("s4", "Compression and peeling thresholds of a single cell (theory)", p.fig_s4,
               needs_runs=False),
        Figure("s8", "Pair correlations P(dr, dt)/dr of reorientation events", p.fig_s8),
        Figure("s9", "Avalanche size distributions", p.fig_s9),
        Figure("s11", "Phase diagram of the continuum model with the fitted biofilms",
               p.fig_s11),
        Figure("s13", "Continuum-parameter fit p_int against phi_int", p.fig_s13),
        # Supplementary Fig. 2: full-3D runs of its own (RUNS/s2) and the size's l0 = 1 µm
        Figure("s2", "Full 3D against quasi-3D", q.fig_s2, main_l0=(q.L0,)),
        # Supplementary Figs. 5 and 6: from the engine's recorded traces (figures/events.py).
        Figure("s5", "Per-event traces of force and n_z", ev.fig_s5),
        Figure("s6", "Reorientation pressure with the contact-force distribution", ev.fig_s6),
        Figure("s14", "Pressure against extent on a sphere (continuum model)", c.fig_s14,
               needs_runs=False),
        Figure("3", "Continuum profiles and the interior isobaricity", p.fig_3),
        Figure("s10", "Surface pressure by radius", p.fig_s10),
        Figure("s12", "Force per area and pressure against length", p.fig_s12),
    ]
    return {f.name: f for f in figs}


FIGURES: dict[str, Figure] = _registry()


def figure_names(available_only: bool = False) -> list[str]:
    return [n for n, f in FIGURES.items() if f.available or not available_only]


def get_figure(name: str) -> Figure:
    key = name.lower().removeprefix("fig").removeprefix(".").strip()
    if key not in FIGURES:
        raise ConfigError(f"figure {name!r} is not known{did_you_mean(key, FIGURES, 0.5)}: "
                          f"allowed {', '.join(FIGURES)}")
    fig = FIGURES[key]
    if not fig.available:
        raise ConfigError(f"figure {key} is not available yet: {fig.unavailable}")
    return fig


def make_figure(name: str, runs: str | os.PathLike, out: str | os.PathLike,
                size: str = "quick", *, ctx: Context | None = None, scheduler: str = "local",
                workers: int | None = None, progress: bool | None = None,
                checkpoint_wall: str | None = None, overwrite: bool = False
                ) -> dict[str, Any]:
    """Make one figure: ``{"name", "files", "statements", "table"}`` (``table``: the
    Markdown comparison, also written to ``OUT/NAME.md``).  Existing outputs of the figure
    in ``out`` are an error unless ``overwrite`` (checked before anything is run)."""
    from ..io.formats._source import check_new_dir

    fig = get_figure(name)
    # the output rule of every command, checked before anything is made: only the last
    # directory of each path is created
    out_dir = check_new_dir(out, "figure directory")
    if not overwrite:
        clash = [p for p in (out_dir / f"{fig.name}.{ext}" for ext in OUTPUTS) if p.exists()]
        if clash:
            more = f" (and {len(clash) - 1} more of its files)" if len(clash) > 1 else ""
            raise ConfigError(f"figure {fig.name}: {clash[0]} exists already{more}: pass "
                              f"--overwrite to replace it, or choose another --out")
    if fig.needs_runs and ctx is None:
        check_new_dir(runs, "runs directory")
    out_dir.mkdir(exist_ok=True)
    if ctx is None:
        ctx = Context(runs, size, scheduler=scheduler, workers=workers, progress=progress,
                      checkpoint_wall=checkpoint_wall)
    if fig.needs_runs and fig.main_l0 is None:
        ctx.ensure()
    files, statements = fig.draw(ctx, out_dir)
    table = f"# Figure {fig.name}: {fig.title}\n\n" + markdown_table(statements)
    md = out_dir / f"{fig.name}.md"
    md.write_text(table, encoding="utf-8")
    return {"name": fig.name, "title": fig.title, "files": [*files, str(md)],
            "statements": statements, "table": table}


__all__ += ["Statement", "get_figure"]
