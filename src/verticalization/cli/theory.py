"""``verticalization theory``: single-cell verticalization thresholds.

``theory thresholds --l 1.0`` prints the closed forms of the Supplement ("Models for cell
instabilities") beside the numerics of the same energy (the engine's surface kernel);
``theory table`` prints the comparison for several lengths; ``theory plot --out
thresholds.png`` draws p_t(l) and tau_t(l) as in Fig. 2a,b.
Units: µm, pN; pressure pN/µm (per length of footprint perimeter), torque pN µm.
"""

from __future__ import annotations

import json

import click

from ..errors import ConfigError
from ..params import PRESETS, preset as make_preset

__all__ = ["command"]

_PRESET = click.option("--preset", "preset_name", default="paper", show_default=True,
                       help=f"parameter preset ({', '.join(PRESETS)})")
_EPS = click.option("--engine-cutoff", is_flag=True, default=False,
                    help="use the engine's adhesion regularisation (adhesion_cutoff * R) "
                         "instead of the paper's exact law")


def _params(name: str, l0: float | None = None):
    return make_preset(name) if l0 is None else make_preset(name, l0=l0)


@click.group(name="theory")
def command() -> None:
    """Single-cell instability theory: compression and peeling thresholds."""


@command.command("thresholds")
@click.option("--l", "l_um", type=float, required=True, help="cell cylinder length l [µm]")
@_PRESET
@_EPS
@click.option("--json", "as_json", is_flag=True, help="print JSON instead of a table")
def thresholds_cmd(l_um: float, preset_name: str, engine_cutoff: bool, as_json: bool) -> None:
    """Compression threshold p_t [pN/µm] and peeling torque tau_t [pN µm] at length l."""
    from ..theory.thresholds import thresholds

    if not l_um > 0:
        raise ConfigError(f"--l {l_um!r}: expected a positive cylinder length in µm")
    params = _params(preset_name)
    res = thresholds(params, l_um, eps=None if engine_cutoff else 0.0)
    if as_json:
        click.echo(json.dumps(res, indent=2, ensure_ascii=False))
        return
    rows = [
        ("l", f"{res['l_um']:.4g} µm = {res['l_over_R']:.4g} R", ""),
        ("delta0 (formula / numerical minimum)",
         f"{res['delta0_um']:.6g} / {res['delta0_numerical_um']:.6g}", "µm"),
        ("p_t closed form", f"{res['p_t_closed_form']:.6g}", "pN/µm"),
        ("p_t numerical", f"{res['p_t_numerical']:.6g}", "pN/µm"),
        ("p_t linear approx E0(b1 l - b2 R)", f"{res['p_t_linear_approx']:.6g}", "pN/µm"),
        ("p_t long-cell limit 3 E0 R", f"{res['p_t_long_cell']:.6g}", "pN/µm"),
        ("tau_t closed form 2 b3 delta0 / l", f"{res['tau_t_closed_form']:.6g}", "pN µm"),
        ("tau_t numerical (end leaves surface)", f"{res['tau_t_numerical']:.6g}", "pN µm"),
        ("tau_t numerical (fold, max torque)", f"{res['tau_t_fold']:.6g}", "pN µm"),
        ("tau_t small penetration delta0 E0 l^2/2", f"{res['tau_t_small_penetration']:.6g}",
         "pN µm"),
    ]
    w = max(len(r[0]) for r in rows)
    for name, val, unit in rows:
        click.echo(f"{name:<{w}}  {val} {unit}".rstrip())
    if res["unstable_without_load"]:
        click.echo(f"note: l < {res['critical_length_um']:.4g} µm: b3 < 0, the horizontal cell "
                   "is unstable without load (negative p_t: it would need tension)")


@command.command("table")
@click.option("--l-over-R", "ls", default="0.5,1,1.25,2,3,5", show_default=True,
              help="comma-separated cylinder lengths in units of R")
@_PRESET
@_EPS
@click.option("--vertical", is_flag=True, default=False,
              help="add p_v, the pressure at which the tilted cell verticalizes (slower)")
def table_cmd(ls: str, preset_name: str, engine_cutoff: bool, vertical: bool) -> None:
    """Markdown table of p_t [pN/µm] and tau_t [pN µm], closed form vs numerical."""
    from ..theory.model_cell import ModelCell
    from ..theory.piston import verticalization_pressure
    from ..theory.thresholds import thresholds

    try:
        xs = [float(x) for x in ls.split(",") if x.strip()]
    except ValueError as exc:
        raise ConfigError(f"--l-over-R {ls!r}: expected numbers separated by commas") from exc
    if not xs or min(xs) <= 0:
        raise ConfigError(f"--l-over-R {ls!r}: expected positive lengths")
    params = _params(preset_name)
    eps = None if engine_cutoff else 0.0
    head = ("| l/R | l [µm] | p_t closed [pN/µm] | p_t numerical | rel. diff | "
            "tau_t closed 2b3δ0/l [pN µm] | tau_t numerical (end leaves) | ratio | "
            "tau_t fold | δ0E0l²/2 |")
    if vertical:
        head += " p_v [pN/µm] | p_v/p_t |"
    click.echo(head)
    click.echo("|" + "---|" * (head.count("|") - 1))
    for x in xs:
        r = thresholds(params, x * params.radius, eps=eps)
        unstable = r["unstable_without_load"]
        tau_num = "unstable unloaded" if unstable else f"{r['tau_t_numerical']:.4g}"
        ratio = "-" if unstable else f"{r['tau_t_numerical'] / r['tau_t_closed_form']:.3g}"
        fold = "-" if unstable else f"{r['tau_t_fold']:.4g}"
        row = (f"| {x:g} | {r['l_um']:.3g} | {r['p_t_closed_form']:.6g} | "
               f"{r['p_t_numerical']:.6g} | {r['p_t_rel_diff']:.1e} | "
               f"{r['tau_t_closed_form']:.4g} | {tau_num} | {ratio} | "
               f"{fold} | {r['tau_t_small_penetration']:.4g} |")
        if vertical:
            if r["unstable_without_load"]:
                row += " - | - |"
            else:
                pv, _ = verticalization_pressure(
                    ModelCell.from_params(params, l=x * params.radius, eps=eps))
                row += f" {pv:.4g} | {pv / r['p_t_numerical']:.3g} |"
        click.echo(row)


@command.command("plot")
@click.option("--out", "out", type=click.Path(dir_okay=False), default="thresholds.png",
              show_default=True, help="output image (PNG, PDF, SVG)")
@_PRESET
@_EPS
@click.option("--l-min", type=float, default=0.2, show_default=True, help="smallest l / R")
@click.option("--l-max", type=float, default=6.0, show_default=True, help="largest l / R")
def plot_cmd(out: str, preset_name: str, engine_cutoff: bool, l_min: float,
             l_max: float) -> None:
    """Draw p_t(l) and tau_t(l) (Fig. 2a,b magenta and orange curves)."""
    from ..theory.plots import plot_thresholds

    if not 0 < l_min < l_max:
        raise ConfigError(f"--l-min {l_min!r} --l-max {l_max!r}: expected 0 < l-min < l-max")
    fig = plot_thresholds(_params(preset_name), l_min, l_max,
                          eps=None if engine_cutoff else 0.0)
    try:
        fig.savefig(out, dpi=150)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"could not write {out!r}: {exc}") from exc
    click.echo(f"wrote {out}")
