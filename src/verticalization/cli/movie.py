"""``verticalization movie RUN.h5 --out growth.mp4``: the run as a movie.

Every selected frame is rendered like ``verticalization render`` with one fixed camera
(framed on the last frame).  MP4 needs the extra ``render`` (imageio, imageio-ffmpeg); a
``.gif`` needs nothing extra.
"""

from __future__ import annotations

import sys

import click

from ._common import OneLineCommand, choose
from .render import parse_size


@click.command("movie", cls=OneLineCommand)
@click.argument("path", metavar="RUN.h5")
@click.option("--out", default="growth.mp4", show_default=True,
              help="movie file: .mp4 (extra 'render') or .gif")
@click.option("--view", default="top", show_default=True, help="top or perspective")
@click.option("--forces", is_flag=True, help="draw the cell-cell contact forces")
@click.option("--fps", type=float, default=10.0, show_default=True, help="frames per second")
@click.option("--frames", "frames", default=None, metavar="SEL",
              help="frames to use: a slice start:stop:step (e.g. ::2) or a list 0,5,10")
@click.option("--backend", default="matplotlib", show_default=True,
              help="matplotlib or pyvista (extra 'render')")
@click.option("--size", default=None, metavar="WxH",
              help="movie size in pixels [default: 1024x1024 top, 1280x960 perspective]")
@click.option("--overwrite", is_flag=True, help="replace an existing --out file")
@click.option("--quiet", is_flag=True, help="no progress output")
def command(path, out, view, forces, fps, frames, backend, size, overwrite, quiet):
    """Render the frames of a run into a movie."""
    from ..io.formats import parse_frame_spec
    from ..viz import BACKENDS, VIEWS
    from ..viz.movie import render_movie

    choose(view, VIEWS, "--view")
    choose(backend, BACKENDS, "--backend")
    selection = parse_frame_spec(frames)
    bar = None

    def progress(done: int, total: int) -> None:
        nonlocal bar
        if quiet:
            return
        if sys.stderr.isatty():
            if bar is None:
                from tqdm import tqdm

                bar = tqdm(total=total, unit="frame", desc="rendering", file=sys.stderr)
            bar.update(done - bar.n)
        elif done == total or done % 10 == 0:
            click.echo(f"movie: {done}/{total} frames", err=True)

    try:
        render_movie(path, out, view=view, forces=forces, fps=fps, frames=selection,
                     backend=backend, size=parse_size(size), overwrite=overwrite,
                     progress=progress)
    finally:
        if bar is not None:
            bar.close()
    if not quiet:
        click.echo(f"wrote {out}", err=True)
