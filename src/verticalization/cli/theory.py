"""``verticalization theory``: single-cell verticalization thresholds.

``theory thresholds --l 1.0`` prints the closed forms of the Supplement ("Models for cell
instabilities") beside the numerics of the same energy (the engine's surface kernel);
``theory table`` prints the comparison for several lengths; ``theory plot --out
thresholds.png`` draws p_t(l) and tau_t(l) as in Fig. 2a,b.
Units: µm, pN; pressure pN/µm (per length of footprint perimeter), torque pN µm.  Every
length option takes µm (``--l 1.0``) or a multiple of the cell radius (``--l 1.25R``);
``table`` also takes ``--l-over-R 0.5,1,2``.
"""

from __future__ import annotations

import json

import click

from ..errors import ConfigError
from ..params import PRESETS, preset as make_preset
from ._common import OneLineGroup, check_output

__all__ = ["command"]

_PRESET = click.option("--preset", "preset_name", default="paper", show_default=True,
                       help=f"parameter preset ({', '.join(PRESETS)})")
_EPS = click.option("--engine-cutoff", is_flag=True, default=False,
                    help="use the engine's adhesion regularisation (adhesion_cutoff * R) "
                         "instead of the paper's exact law")


def _params(name: str, l0: float | None = None):
    return make_preset(name) if l0 is None else make_preset(name, l0=l0)


_UM = ("µm", "um", "μm")


def parse_length(text: str, option: str, radius: float) -> float:
    """A cylinder length [µm] from ``"1.2"`` or ``"1.2um"`` (µm) or ``"1.5R"`` (in units
    of the cell radius ``radius`` [µm]); positive and finite."""
    t = str(text).strip()
    scale, number = 1.0, t
    if t[-1:] in ("R", "r"):
        scale, number = radius, t[:-1]
    else:
        for suffix in _UM:
            if t.endswith(suffix):
                number = t[: -len(suffix)]
                break
    try:
        value = float(number) * scale
    except ValueError:
        raise ConfigError(f"{option} {text!r} is not a length: give µm (1.2 or 1.2um) or a "
                          f"multiple of R (1.5R)") from None
    if not (value > 0 and value < float("inf")):
        raise ConfigError(f"{option} {text!r}: expected a positive cylinder length (µm, or "
                          f"a multiple of R such as 1.5R)")
    return value


def _length_list(text: str, option: str, radius: float, unit_R: bool = False) -> list[float]:
    parts = [p for p in str(text).split(",") if p.strip()]
    if not parts:
        raise ConfigError(f"{option} {text!r}: expected lengths separated by commas")
    if unit_R:
        return [parse_length(p.strip().rstrip("Rr") + "R", option, radius) for p in parts]
    return [parse_length(p, option, radius) for p in parts]


@click.group(name="theory", cls=OneLineGroup)
def command() -> None:
    """Single-cell theory: compression and peeling thresholds."""


@command.command("thresholds")
@click.option("--l", "l_text", required=True, metavar="LENGTH",
              help="cell cylinder length l: µm (1.0) or a multiple of R (1.25R)")
@_PRESET
@_EPS
@click.option("--json", "as_json", is_flag=True, help="print JSON instead of a table")
def thresholds_cmd(l_text: str, preset_name: str, engine_cutoff: bool, as_json: bool) -> None:
    """Thresholds p_t and tau_t at one cell length."""
    from ..theory.thresholds import thresholds

    params = _params(preset_name)
    l_um = parse_length(l_text, "--l", params.radius)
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
        ("tau_t numerical (one end leaves surface)", f"{res['tau_t_numerical']:.6g}",
         "pN µm"),
        ("tau_t numerical (fold, max torque)", f"{res['tau_t_fold']:.6g}", "pN µm"),
        ("tau_t small penetration delta0 E0 l^2/2", f"{res['tau_t_small_penetration']:.6g}",
         "pN µm"),
    ]
    w = max(len(r[0]) for r in rows)
    for name, val, unit in rows:
        click.echo(f"{name:<{w}}  {val} {unit}".rstrip())
    if not res["unstable_without_load"]:
        ratio = res["tau_t_numerical"] / res["tau_t_closed_form"]
        click.echo(f"note: 'tau_t numerical (one end leaves surface)' is the model's exact "
                   f"lift-off torque; the closed form 2 b3 delta0 / l is the paper's "
                   f"approximation (the linear tilt extrapolated to detachment), {ratio:.3g}x "
                   f"lower here (docs/theory.md)")
    if res["unstable_without_load"]:
        click.echo(f"note: l < {res['critical_length_um']:.4g} µm: b3 < 0, the horizontal cell "
                   "is unstable without load (negative p_t: it would need tension)")


@command.command("table")
@click.option("--l", "l_text", default=None, metavar="LENGTHS",
              help="comma-separated cylinder lengths: µm (0.8,1.6) or multiples of R (1R,2R)")
@click.option("--l-over-R", "ls", default=None, metavar="RATIOS",
              help="comma-separated cylinder lengths in units of R [default: 0.5,1,1.25,2,3,5]")
@_PRESET
@_EPS
@click.option("--vertical", is_flag=True, default=False,
              help="add p_v, the pressure at which the tilted cell verticalizes (slower)")
def table_cmd(l_text: str | None, ls: str | None, preset_name: str, engine_cutoff: bool,
              vertical: bool) -> None:
    """Markdown table of p_t and tau_t, closed form against numerical."""
    from ..theory.model_cell import ModelCell
    from ..theory.piston import verticalization_pressure
    from ..theory.thresholds import thresholds

    if l_text is not None and ls is not None:
        raise ConfigError("give the lengths with --l (µm or multiples of R) or with "
                          "--l-over-R, not both")
    params = _params(preset_name)
    R = params.radius
    if l_text is not None:
        lengths = _length_list(l_text, "--l", R)
    else:
        lengths = _length_list("0.5,1,1.25,2,3,5" if ls is None else ls, "--l-over-R", R,
                               unit_R=True)
    eps = None if engine_cutoff else 0.0
    head = ("| l/R [-] | l [µm] | p_t closed [pN/µm] | p_t numerical [pN/µm] | rel. diff [-] | "
            "tau_t closed 2b3δ0/l [pN µm] | tau_t numerical (end leaves) [pN µm] | ratio [-] | "
            "tau_t fold [pN µm] | δ0E0l²/2 [pN µm] |")
    if vertical:
        head += " p_v [pN/µm] | p_v/p_t [-] |"
    click.echo(head)
    click.echo("|" + "---|" * (head.count("|") - 1))
    for l_um in lengths:
        x = l_um / R
        r = thresholds(params, l_um, eps=eps)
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
                    ModelCell.from_params(params, l=l_um, eps=eps))
                row += f" {pv:.4g} | {pv / r['p_t_numerical']:.3g} |"
        click.echo(row)


@command.command("plot")
@click.option("--out", "out", type=click.Path(dir_okay=False), default="thresholds.png",
              show_default=True, help="output image (PNG, PDF, SVG)")
@_PRESET
@_EPS
@click.option("--l-min", default="0.2R", show_default=True, metavar="LENGTH",
              help="smallest cylinder length: µm (0.16) or a multiple of R (0.2R)")
@click.option("--l-max", default="6R", show_default=True, metavar="LENGTH",
              help="largest cylinder length: µm (4.8) or a multiple of R (6R)")
@click.option("--overwrite", is_flag=True, help="replace an existing --out file")
def plot_cmd(out: str, preset_name: str, engine_cutoff: bool, l_min: str,
             l_max: str, overwrite: bool) -> None:
    """Draw p_t(l) and tau_t(l), Fig. 2a,b's magenta and orange curves."""
    from ..theory.plots import plot_thresholds

    params = _params(preset_name)
    R = params.radius
    lo, hi = parse_length(l_min, "--l-min", R), parse_length(l_max, "--l-max", R)
    if not lo < hi:
        raise ConfigError(f"--l-min {l_min} --l-max {l_max}: expected l-min < l-max")
    check_output(out, overwrite, "image file")
    fig = plot_thresholds(params, lo / R, hi / R, eps=None if engine_cutoff else 0.0)
    try:
        fig.savefig(out, dpi=150)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"could not write {out!r}: {exc}") from exc
    click.echo(f"wrote {out}")
