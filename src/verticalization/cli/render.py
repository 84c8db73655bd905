"""``verticalization render RUN.h5``: draw one frame as a PNG image.

Cells are spherocylinders, blue when horizontal (``|n_z| < 0.5``) and red when vertical,
on a brown surface with their shadows; ``--forces`` adds the cell-cell contact forces as
yellow bands between the cell centres (width proportional to the force, recomputed from
the frame with the engine's kernels) and a force key beside the length scale bar (the
paper's Fig. 1b and Supplementary Video 3).  In a perspective view the scale bar holds at
the depth of the colony centre.  Imported data are labelled as imported, and their forces
as the model's, computed from the overlaps of the imported cells.
"""

from __future__ import annotations

import click

from ._common import OneLineCommand, choose


def parse_size(text: str | None):
    """``"1200x900"`` into (1200, 900); None stays None (the view's default)."""
    from ..errors import ConfigError

    if text is None:
        return None
    try:
        w, h = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise ConfigError(f"--size {text!r} must look like WIDTHxHEIGHT in pixels, e.g. "
                          f"1200x900") from None
    return w, h


@click.command("render", cls=OneLineCommand)
@click.argument("path", metavar="RUN.h5")
@click.option("--frame", type=int, default=-1, show_default=True,
              help="frame index (negative counts from the end)")
@click.option("--view", default="top", show_default=True, help="top or perspective")
@click.option("--forces", is_flag=True, help="draw the cell-cell contact forces")
@click.option("--no-scale-bar", is_flag=True, help="leave out the scale bar")
@click.option("--no-legend", is_flag=True, help="leave out the colour legend")
@click.option("--no-caption", is_flag=True, help="leave out the time and cell counts")
@click.option("--backend", default="matplotlib", show_default=True,
              help="matplotlib (always available) or pyvista (extra 'render')")
@click.option("--size", default=None, metavar="WxH",
              help="image size in pixels [default: 1000x1000 top, 1280x960 perspective]")
@click.option("--out", default="frame.png", show_default=True, help="PNG file to write")
@click.option("--overwrite", is_flag=True, help="replace an existing --out file")
def command(path, frame, view, forces, no_scale_bar, no_legend, no_caption, backend, size,
            out, overwrite):
    """Render one frame of a run as a PNG image."""
    from ..viz import BACKENDS, VIEWS, render_frame

    choose(view, VIEWS, "--view")
    choose(backend, BACKENDS, "--backend")
    image = render_frame(path, frame=frame, view=view, forces=forces, out=out,
                         backend=backend, size=parse_size(size), overwrite=overwrite,
                         scale_bar=not no_scale_bar, legend=not no_legend,
                         caption=not no_caption)
    click.echo(f"wrote {out} ({image.shape[1]}x{image.shape[0]})", err=True)
