"""Figures and the animation of continuum runs.

* :func:`profile_figure`: densities versus the shifted coordinate for one or
  more runs side by side (Supplementary Fig. 11b), with the travelling wave
  dashed, and the edge position versus time with its fit;
* :func:`phase_diagram_figure`: simulated phases over (alpha/beta, xi) with the
  analytic boundaries of Supplementary Fig. 11a;
* :func:`curvature_figure`: Supplementary Fig. 14;
* :func:`animate`: the density profiles over time (Supplementary Video 4), as
  GIF or MP4 through imageio (extra ``render``).

All figures use matplotlib's Agg canvas and are returned; :func:`save` writes
one and closes it.
"""

from __future__ import annotations

import pathlib

import numpy as np

from ..errors import ConfigError
from .measure import FrontProfile, FrontSpeed
from .solver import ContinuumSolution
from .theory import TravellingWave

__all__ = ["profile_figure", "phase_diagram_figure", "curvature_figure", "animate", "save"]


def _figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save(fig, path) -> pathlib.Path:
    """Write ``fig`` to ``path`` (format from the suffix) at 150 dpi."""
    path = pathlib.Path(path)
    fig.savefig(path, dpi=150)
    return path


def _title(sol: ContinuumSolution) -> str:
    p = sol.params
    return (rf"{p.regime}: $\beta/\alpha$ = {p.beta / p.alpha:.3g}, $\xi$ = {p.xi:g}, "
            rf"$\tilde\rho_t/\tilde\rho_0$ = {p.rho_t / p.rho0:g}"
            + (", vertical transport" if sol.config.vertical_transport else ""))


def profile_figure(*solutions: ContinuumSolution, show_front: bool = True):
    """Fig. 11b-style profiles of each solution's last snapshot (one panel each),
    the travelling wave dotted where it exists, and (``show_front``) a last
    panel with the edge position versus time."""
    if not solutions:
        raise ConfigError("profile_figure needs at least one solution")
    n = len(solutions) + (1 if show_front else 0)
    fig = _figure(5.2 * n, 4.2)
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax, sol in zip(axes, solutions):
        prof = FrontProfile().compute(sol)
        tw = None
        if sol.params.regime != "no-steady-front" and sol.grid.geometry == "planar":
            tw = TravellingWave.solve(sol.params)
        prof.plot(ax, theory=tw)
        geo = "x" if sol.grid.geometry == "planar" else "r"
        ax.set_xlabel(rf"shifted coordinate $\tilde {geo} = {geo} - {geo}_{{\rm interface}}$ "
                      r"(length)")
        ax.set_title(_title(sol) + f"\n{sol.grid.geometry}, t = {prof._get('time'):.3g}",
                     fontsize="medium")
    if show_front:
        ax = axes[-1]
        for sol, color in zip(solutions, ("k", "tab:purple", "tab:brown", "tab:olive")):
            fs = FrontSpeed().compute(sol)
            label = f"{sol.params.regime}: c* = {fs.speed:.4g} ± {fs.uncertainty:.1g}"
            if sol.params.regime != "no-steady-front":
                label += f" (wave: {TravellingWave.solve(sol.params).speed:.4g})"
            ax.plot(sol.times, sol.front, color=color, lw=1.5, label=label)
            t0, t1 = fs.window
            ax.plot([t0, t1], [fs.intercept + fs.speed * t0, fs.intercept + fs.speed * t1],
                    color="tab:orange", lw=3, alpha=0.5)
        ax.set_xlabel(r"time $t$")
        ax.set_ylabel("edge position (length units)")
        ax.set_title("edge position; orange: linear fit window", fontsize="medium")
        ax.legend(frameon=False, fontsize="small")
    return fig


def phase_diagram_figure(diagram):
    """Phase diagram (:class:`~verticalization.continuum.phase_diagram.PhaseDiagram`)."""
    fig = _figure(8.6, 4.8)
    diagram.plot(fig.add_subplot())
    return fig


def curvature_figure(radius: float = 1.0):
    """Supplementary Fig. 14: pressure at the origin versus extent, sphere and flat."""
    from .incompressible import plot_curvature_pressure

    fig = _figure(5.0, 4.0)
    ax = plot_curvature_pressure(fig.add_subplot(), radius=radius)
    ax.set_title("incompressible biofilm growing at rate α", fontsize="medium")
    return fig


def _frame(sol: ContinuumSolution, k: int, xmax: float, ymax: float) -> np.ndarray:
    fig = _figure(6.4, 4.0)
    ax = fig.add_subplot()
    x = sol.x
    p = sol.params
    ax.plot(x, sol.rho_h[k], color="tab:blue", lw=2, label=r"$\rho_h$")
    ax.plot(x, sol.rho_v[k], color="tab:red", lw=2, label=r"$\rho_v$")
    ax.plot(x, sol.rho_tot[k], color="k", lw=2, label=r"$\tilde\rho_{\rm tot}$")
    ax.axhline(p.rho_t, color="0.6", ls="--", lw=1, label=r"$\tilde\rho_t$")
    ax.set_xlim(0, xmax)
    ax.set_ylim(0, ymax)
    coord = "x" if sol.grid.geometry == "planar" else "r"
    ax.set_xlabel(f"{'position' if coord == 'x' else 'radial coordinate'} ${coord}$ (length units)")
    ax.set_ylabel("density")
    ax.set_title(f"{p.regime}, t = {sol.snapshot_times[k]:.2f}", fontsize="medium")
    ax.legend(frameon=False, loc="upper right")
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def animate(solution: ContinuumSolution, path, fps: int = 10) -> pathlib.Path:
    """Write the profiles over time to ``path`` (.gif, or .mp4 with imageio-ffmpeg).

    Needs the ``render`` extra (imageio); raises :class:`ConfigError` with the
    install command when it is missing.
    """
    try:
        import imageio.v2 as imageio
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ConfigError(
            "animation needs imageio, part of the 'render' extra: "
            "pip install 'verticalization[render]'") from exc
    path = pathlib.Path(path)
    if path.suffix.lower() not in (".gif", ".mp4"):
        raise ConfigError(f"animation path {str(path)!r} must end in .gif or .mp4")
    xmax = 1.1 * max(solution.snapshot_front(-1), 1e-12)
    ymax = 1.15 * max(float(np.max(solution.rho_tot)), float(np.max(solution.rho_v)),
                      solution.params.rho_t)
    frames = [_frame(solution, k, xmax, ymax) for k in range(solution.rho_h.shape[0])]
    try:
        if path.suffix.lower() == ".gif":
            imageio.mimsave(path, frames, duration=1.0 / fps, loop=0)
        else:
            imageio.mimsave(path, frames, fps=fps)
    except (ImportError, ValueError, RuntimeError) as exc:
        raise ConfigError(f"could not write {str(path)!r} ({exc}); for .mp4 install "
                          "imageio-ffmpeg (extra 'render') or write a .gif") from exc
    return path
