"""``verticalization params``: print the fully resolved parameter set as TOML.

The output lists every parameter with its unit, the derived values (E0, Sigma0, delta0,
<alpha>, ...) and a ``[run]`` table, so that it is a complete configuration file::

    verticalization params --preset paper --l0 1.2 > run.toml
    verticalization run --config run.toml
"""

from __future__ import annotations

import json

import click

from ..config import load_config, parse_set, resolve
from ._common import OneLineCommand, check_output


@click.command("params", cls=OneLineCommand)
@click.option("--preset", "preset_name", default=None,
              help="parameter preset: paper, paper-3d or code-compat [default: paper]")
@click.option("--l0", type=float, default=None, help="birth cylinder length l0 [µm]")
@click.option("--contact-law", default=None, help="cell-cell contact law: smooth or exact")
@click.option("--set", "overrides", multiple=True, metavar="NAME=VALUE",
              help="override any model parameter, e.g. --set eta1=1e5 (repeatable)")
@click.option("--config", "config", default=None, metavar="TOML",
              help="start from this configuration file")
@click.option("--json", "as_json", is_flag=True,
              help="print JSON (parameters, derived values, run) instead of TOML")
@click.option("--out", default=None, type=click.Path(), help="write to this file, not stdout")
@click.option("--overwrite", is_flag=True, help="replace an existing --out file")
def command(preset_name, l0, contact_law, overrides, config, as_json, out, overwrite):
    """Print the resolved parameters as TOML (or JSON).

    Every parameter with its unit, the derived values and a [run] table.
    """
    cfg = resolve(load_config(config) if config else None, preset=preset_name, l0=l0,
                  contact_law=contact_law, overrides=parse_set(overrides))
    if out is not None:                          # the inputs first, then the output
        check_output(out, overwrite, "parameter file")
    if as_json:
        text = json.dumps({"preset": cfg.preset, "params": cfg.params.to_dict(),
                           "derived": cfg.params.derived(), "run": cfg.run_table()},
                          indent=2) + "\n"
    else:
        text = cfg.to_toml()
    if out is None:
        click.echo(text, nl=False)
    else:
        with open(out, "w", encoding="utf-8") as fh:
            fh.write(text)
