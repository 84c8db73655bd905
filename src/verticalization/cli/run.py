"""``verticalization run``: grow a model biofilm into a trajectory file."""

from __future__ import annotations

import json
import sys

import click

from ..errors import ConfigError
from ..params import PRESETS, ModelParams, preset
from ..units import parse_duration


def _coerce(key: str, text: str):
    fields = ModelParams.__dataclass_fields__
    if key not in fields and key != "division_length":
        return key, text  # preset() reports the unknown key with a suggestion
    low = text.strip().lower()
    if low in ("true", "false"):
        return key, low == "true"
    if low in ("none", "null"):
        return key, None
    try:
        return key, float(text)
    except ValueError:
        return key, text


def parse_overrides(items: tuple[str, ...]) -> dict:
    """``key=value`` strings into a dict of typed parameter overrides."""
    out = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set {item!r} must look like name=value (e.g. eta1=1e5)")
        key, value = _coerce(*(part.strip() for part in item.split("=", 1)))
        out[key] = value
    return out


@click.command("run")
@click.option("--preset", "preset_name", default="paper", show_default=True,
              type=click.Choice(sorted(PRESETS)), help="parameter preset")
@click.option("--l0", type=float, default=None, help="birth cylinder length l0 [µm]")
@click.option("--t-end", default="6h", show_default=True, help="simulated duration (s, min, h)")
@click.option("--frame-interval", default="10min", show_default=True,
              help="simulated time between frames (s, min, h)")
@click.option("--seed", type=int, default=1, show_default=True, help="random seed (>= 0)")
@click.option("--contact-law", type=click.Choice(["smooth", "exact"]), default=None,
              help="cell-cell contact law (default: the preset's, smooth)")
@click.option("--set", "overrides", multiple=True, metavar="NAME=VALUE",
              help="override any model parameter, e.g. --set eta1=1e5 (repeatable)")
@click.option("--out", "out", default="run.h5", show_default=True, type=click.Path(),
              help="trajectory file to write")
@click.option("--overwrite", is_flag=True, help="replace an existing output file")
@click.option("--quiet", is_flag=True, help="no progress output")
def command(preset_name, l0, t_end, frame_interval, seed, contact_law, overrides, out,
            overwrite, quiet):
    """Grow a biofilm from one founder cell and write its trajectory (HDF5)."""
    from ..abm.simulation import Simulation
    from ..io import TrajectoryWriter

    t_end_s = parse_duration(t_end, "--t-end")
    frame_s = parse_duration(frame_interval, "--frame-interval")
    changes = parse_overrides(overrides)
    if l0 is not None:
        changes["l0"] = l0
    if contact_law is not None:
        changes["contact_law"] = contact_law
    params = preset(preset_name, **changes)
    if seed < 0:
        raise ConfigError(f"--seed={seed} is not allowed: use an integer >= 0")
    sim = Simulation(params, seed=seed)
    meta = {"preset": preset_name, "command": " ".join(sys.argv)}
    with TrajectoryWriter(out, params, seed, meta=meta, overwrite=overwrite) as writer:
        sim.run(t_end_s, frame_interval=frame_s, writer=writer,
                progress=False if quiet else None)
    stats = sim.stats
    if not quiet:
        click.echo(json.dumps({"out": out, "t_end_min": sim.time / 60.0, "n_cells": sim.n_cells,
                               **stats}), err=True)
