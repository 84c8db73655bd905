"""``verticalization continuum``: solve the two-fluid model and compare with theory.

Without a subcommand it runs one simulation from a founder patch, measures the
expansion speed, the periphery and the interior, and prints them beside the
slow-expansion formula (main text eq. 2) and the exact travelling wave.
``phase-diagram`` classifies a grid of (alpha/beta, xi) by simulation
(Supplementary Fig. 11a); ``curvature`` draws Supplementary Fig. 14.
"""

from __future__ import annotations

import contextlib

import json
import math

import click

from ..continuum import (
    CONTINUUM_PRESETS,
    ContinuumSolver,
    FrontProfile,
    FrontSpeed,
    SolverConfig,
    TravellingWave,
    classify_regime,
    continuum_preset,
    slow_expansion_speed,
    verticalizable_fraction,
)
from ..errors import ConfigError
from ._common import OneLineGroup, check_output

__all__ = ["command", "summarize"]

_PARAMS = ("alpha", "beta", "xi", "gamma", "rho0", "rho_t")


def _params(opts: dict):
    name = opts.get("preset") or "fig11b-isobaric"
    overrides = {k: opts[k] for k in _PARAMS if opts.get(k) is not None}
    with _option_form(overrides):
        return continuum_preset(name, **overrides)


@contextlib.contextmanager
def _option_form(given):
    """Re-raise a parameter object's ``"xi=1.5 is out of range: ..."`` as
    ``"--xi 1.5 is out of range: ..."``, naming the option the user typed."""
    try:
        yield
    except ConfigError as exc:
        text = str(exc)
        for key in given:
            if text.startswith(f"{key}="):
                option = "--" + key.replace("_", "-")
                raise ConfigError(f"{option} {text[len(key) + 1:]}") from None
        raise


def _finite(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


def units_of(preset: str | None) -> dict[str, str]:
    """The units the numbers are in: the ``paper`` preset is in µm and hours; the others
    are dimensionless (lengths in the unit L of gamma [L²/T], times in T = 1/alpha's)."""
    if preset == "paper":
        return {"length": "µm", "time": "h", "speed": "µm/h", "rate": "1/h",
                "density": "rho0", "decay_rate": "1/µm"}
    return {"length": "L", "time": "T", "speed": "L/T", "rate": "1/T", "density": "rho0",
            "decay_rate": "1/L"}


def refined_speed(params, cfg: SolverConfig, speed: float) -> dict:
    """Discretisation error of the front speed ``speed`` (measured at ``dx``) from
    refinement: the same run on grids 2 and 4 times as coarse (and ``dt`` scaled with
    ``dx`` when it was given), about 30 % more time.

    With ``c1, c2, c4`` at ``dx, 2 dx, 4 dx`` the observed order is
    ``p = log2((c4 - c2) / (c2 - c1))`` and the error of ``c1`` is
    ``(c1 - c2) / (2^p - 1)`` (Richardson); ``c1`` plus that is the extrapolation to
    ``dx -> 0``.  When the three do not converge monotonically the order is unknown
    (None) and the error given is ``|c1 - c2|``.
    """
    base = cfg.resolved(params)
    speeds = [speed]
    for k in (2.0, 4.0):
        coarse = cfg.replace(dx=k * base.dx, dt=None if cfg.dt is None else k * cfg.dt,
                             n_snapshots=3)
        speeds.append(FrontSpeed().compute(ContinuumSolver(params, coarse).run()).speed)
    c1, c2, c4 = speeds
    d1, d2 = c1 - c2, c2 - c4
    order = None
    if d1 != 0.0 and d2 / d1 > 1.0 and math.isfinite(d2 / d1):
        order = math.log2(d2 / d1)
        err = d1 / (2.0 ** order - 1.0)
    else:
        err = abs(d1)
    return {"front_speed_refinement": {"dx": [base.dx, 2.0 * base.dx, 4.0 * base.dx],
                                       "speed": speeds, "observed_order": order},
            "front_speed_discretisation_error": abs(err),
            "front_speed_extrapolated": c1 + err if order is not None else None}


def summarize(solution) -> dict:
    """The measurements of a run and the predictions for its parameters (JSON-ready)."""
    p = solution.params
    fs = FrontSpeed().compute(solution)
    prof = FrontProfile().compute(solution)
    regime = p.regime
    tw = TravellingWave.solve(p) if regime != "no-steady-front" else None
    theory_decay = tw.decay_rate if tw else None
    out = dict(
        front_speed=fs.speed,
        front_speed_uncertainty=fs.uncertainty,
        front_speed_fit_window=list(fs.window),
        front_speed_slow_limit=slow_expansion_speed(p),
        front_speed_travelling_wave=tw.speed if tw else None,
        front_position=float(solution.front[-1]),
        periphery_width=prof.periphery_width,
        periphery_width_travelling_wave=tw.periphery_width if tw else None,
        interior_total_density=prof.interior_total_density,
        interior_max_total_density=prof.interior_max_total_density,
        interior_total_density_travelling_wave=tw.interior_density if tw else None,
        interior_horizontal_density=prof.interior_horizontal_density,
        interior_vertical_density=prof.interior_vertical_density,
        interior_is_isobaric=prof.is_isobaric,
        interior_decay_rate=prof.decay_rate,
        interior_decay_rate_uncertainty=prof.decay_rate_uncertainty,
        interior_decay_rate_theory=theory_decay,
        verticalizing_fraction=prof.kappa,
        verticalizing_fraction_theory=verticalizable_fraction(p),
        regime=regime,
        regime_simulated=classify_regime(solution),
        mass_balance_error=float((solution.cell_number[-1] - solution.cell_number[0]
                                  - solution.born[-1]) / solution.cell_number[-1]),
        params=p.to_dict(),
        solver=dict(solution.config.to_dict(), dt_used=solution.dt, **solution.stats),
    )
    return {k: _finite(v) for k, v in out.items()}


@click.group("continuum", cls=OneLineGroup, invoke_without_command=True)
@click.option("--preset", type=click.Choice(sorted(CONTINUUM_PRESETS)), default=None,
              help="parameter preset (default fig11b-isobaric); options below override it")
@click.option("--alpha", type=float, default=None, help="growth rate alpha [1/T]")
@click.option("--beta", type=float, default=None, help="verticalization rate beta [1/T]")
@click.option("--xi", type=float, default=None, help="vertical/horizontal footprint ratio")
@click.option("--gamma", type=float, default=None, help="lambda/eta [L^2/T]")
@click.option("--rho0", type=float, default=None, help="close-packing density")
@click.option("--rho-t", "rho_t", type=float, default=None, help="verticalization threshold")
@click.option("--geometry", type=click.Choice(["planar", "radial"]), default="planar",
              show_default=True)
@click.option("--vertical-transport/--no-vertical-transport", default=False,
              help="let vertical cells move with the flow", show_default=True)
@click.option("--t-end", type=float, default=None, help="final time [T] (default 20/alpha)")
@click.option("--dx", type=float, default=None,
              help="grid spacing [L] (default 0.025 sqrt(gamma/alpha))")
@click.option("--dt", type=float, default=None, help="time step [T] (default from dx)")
@click.option("--edge", type=click.Choice(["vof", "enthalpy"]), default="vof",
              show_default=True, help="treatment of the moving edge")
@click.option("--overwrite", is_flag=True, help="replace an existing --plot / --animate file")
@click.option("--refine/--no-refine", default=True, show_default=True,
              help="estimate the discretisation error of c* from runs at 2 dx and 4 dx "
                   "(about 30 %% more time)")
@click.option("--json", "as_json", is_flag=True, help="print the results as JSON")
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="write a profile figure (Supplementary Fig. 11b style)")
@click.option("--animate", "animation", type=click.Path(dir_okay=False), default=None,
              help="write the profiles over time (.gif, or .mp4; needs the render extra)")
@click.pass_context
def command(ctx: click.Context, **opts) -> None:
    """Solve the two-fluid continuum model; measure and predict c*.

    One simulation from a small patch of horizontal cells; the front speed, periphery
    and interior beside the slow-expansion formula (eq. 2) and the travelling wave.
    """
    ctx.obj = dict(ctx.obj or {}, continuum=opts)
    if ctx.invoked_subcommand is not None:
        return
    params = _params(opts)
    with _option_form([k for k in ("dx", "dt", "t_end") if opts.get(k) is not None]):
        cfg = SolverConfig(geometry=opts["geometry"], dx=opts["dx"], dt=opts["dt"],
                           t_end=opts["t_end"], vertical_transport=opts["vertical_transport"],
                           edge=opts["edge"])
    for key, what in (("plot", "figure"), ("animation", "animation")):
        if opts[key]:                            # before the work: refused, nothing is run
            check_output(opts[key], opts["overwrite"], what)
    solution = ContinuumSolver(params, cfg).run()
    result = summarize(solution)
    result["units"] = units_of(opts.get("preset"))
    if opts["refine"] and result["front_speed"] is not None:
        result.update({k: _finite(v) for k, v in
                       refined_speed(params, cfg, result["front_speed"]).items()})
    if opts["plot"]:
        from ..continuum.plots import profile_figure, save

        save(profile_figure(solution), opts["plot"])
        result["plot"] = opts["plot"]
    if opts["animation"]:
        from ..continuum.plots import animate

        animate(solution, opts["animation"])
        result["animation"] = opts["animation"]
    if opts["as_json"]:
        click.echo(json.dumps(result, indent=2))
        return
    _print(result)


def _fmt(x, spec=".5g"):
    return "n/a" if x is None else format(x, spec)


def _print(r: dict) -> None:
    p = r["params"]
    u = r["units"]
    L, T, c = u["length"], u["time"], u["speed"]
    click.echo("two-fluid continuum model: " + ", ".join(f"{k}={v:g}" for k, v in p.items()))
    click.echo(f"units                  lengths {L}, times {T}, densities in rho0"
               + ("" if L == "µm" else " (L: the length unit of gamma [L²/T], T: of 1/alpha)"))
    click.echo(f"regime (theory)        {r['regime']}   (simulated: {r['regime_simulated']})")
    click.echo(f"front speed c*         {_fmt(r['front_speed'])} {c}   (± "
               f"{_fmt(r['front_speed_uncertainty'], '.2g')}: the fit of the front position "
               f"over the window)")
    if "front_speed_discretisation_error" in r:
        ref = r["front_speed_refinement"]
        order = ref["observed_order"]
        how = (f"observed order {order:.2f}; extrapolated to dx -> 0: "
               f"{_fmt(r['front_speed_extrapolated'])} {c}" if order is not None
               else "no monotone convergence: |c*(dx) - c*(2 dx)|")
        click.echo(f"  discretisation error ± {_fmt(r['front_speed_discretisation_error'], '.2g')}"
                   f" {c}   (refinement: " + ", ".join(_fmt(v) for v in ref["speed"])
                   + f" at dx, 2 dx, 4 dx; {how})")
    click.echo(f"  travelling wave      {_fmt(r['front_speed_travelling_wave'])} {c}")
    click.echo(f"  slow limit (eq. 2)   {_fmt(r['front_speed_slow_limit'])} {c}")
    click.echo(f"periphery width        {_fmt(r['periphery_width'])} {L}   (travelling wave "
               f"{_fmt(r['periphery_width_travelling_wave'])} {L})")
    click.echo(f"interior rho_tot       mean {_fmt(r['interior_total_density'])} rho0, max "
               f"{_fmt(r['interior_max_total_density'])} rho0, isobaric: "
               f"{r['interior_is_isobaric']}")
    click.echo(f"rho_h decay rate       {_fmt(r['interior_decay_rate'])} 1/{L}   (theory "
               f"{_fmt(r['interior_decay_rate_theory'])} 1/{L})")
    click.echo(f"verticalizing fraction {_fmt(r['verticalizing_fraction'])} [-]   (theory "
               f"{_fmt(r['verticalizing_fraction_theory'])})")
    click.echo(f"mass balance error     {_fmt(r['mass_balance_error'], '.1e')}")
    s = r["solver"]
    click.echo(f"solver                 {s['geometry']}, dx = {s['dx']:.4g} {L}, dt = "
               f"{s['dt_used']:.4g} {T}, {s['n_steps']} steps, {s['wall_time']:.2f} s wall")
    for key in ("plot", "animation"):
        if key in r:
            click.echo(f"wrote {r[key]}")


def _floats(text: str, name: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ConfigError(f"--{name} {text!r} must be a comma-separated list of numbers") \
            from None


@command.command("phase-diagram")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="figure to write")
@click.option("--ratios", default="0.2,0.4,0.6,0.8,0.92,1.1,1.3,1.5", show_default=True,
              help="alpha/beta values")
@click.option("--xis", default="0.1,0.3,0.5,0.7,0.9", show_default=True, help="xi values")
@click.option("--t-end", type=float, default=None, help="run length [T] (default 30/alpha)")
@click.option("--dx", type=float, default=None,
              help="grid spacing [L] (default 0.1 sqrt(gamma/alpha))")
@click.option("--json", "as_json", is_flag=True, help="print the classification as JSON")
@click.option("--overwrite", is_flag=True, help="replace an existing --out file")
@click.pass_context
def phase_diagram(ctx, out, ratios, xis, t_end, dx, as_json, overwrite):
    """Classify (alpha/beta, xi) runs; draw the phase diagram.

    Each point is simulated and classified; the analytic phase boundaries are overlaid.

    alpha, gamma, rho0 and rho_t come from the options of `continuum`.
    """
    from ..continuum.phase_diagram import PhaseDiagram
    from ..continuum.plots import phase_diagram_figure, save

    base = _params(ctx.obj["continuum"])
    ratio_list, xi_list = _floats(ratios, "ratios"), _floats(xis, "xis")
    check_output(out, overwrite, "figure")
    L = base.length_scale
    cfg = SolverConfig(dx=0.1 * L if dx is None else dx,
                       t_end=30.0 / base.alpha if t_end is None else t_end, n_snapshots=3)
    diagram = PhaseDiagram(ratio_list, xi_list, cfg).compute(base)
    save(phase_diagram_figure(diagram), out)
    if as_json:
        click.echo(json.dumps(dict(diagram.to_dict(), out=out), indent=2))
    else:
        click.echo(f"{diagram.simulated.size} runs, agreement with theory "
                   f"{100 * diagram.agreement:.0f}%; wrote {out}")


@command.command("curvature")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="figure to write")
@click.option("--overwrite", is_flag=True, help="replace an existing --out file")
def curvature(out, overwrite):
    """Draw Supplementary Fig. 14 (pressure against extent).

    The pressure at the origin versus the colony's extent, on a sphere and on a plane.
    """
    from ..continuum.plots import curvature_figure, save

    check_output(out, overwrite, "figure")
    save(curvature_figure(), out)
    click.echo(f"wrote {out}")
