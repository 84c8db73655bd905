"""Movies of a trajectory: every selected frame rendered with one fixed camera.

The camera, the force-band width and the scale bar are fixed by the last selected frame
(the largest colony), so that the colony grows in a still picture.  MP4 needs imageio
and imageio-ffmpeg (extra ``render``); an animated GIF needs only Pillow (a matplotlib
dependency).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import ConfigError
from ..io.formats._optional import require
from ..io.formats._source import (FrameSelection, atomic_output, check_new_file, choose,
                                  open_source, select_frames)
from .scene import VIEWS, Camera, Scene

__all__ = ["MOVIE_FORMATS", "render_movie"]

MOVIE_FORMATS = (".mp4", ".gif")
#: Movie sizes are multiples of 16 (what H.264 encoders want).
DEFAULT_MOVIE_SIZE = {"top": (1024, 1024), "perspective": (1280, 960)}


def render_movie(source, out: str | os.PathLike, view: str = "top", forces: bool = False,
                 fps: float = 10.0, frames: FrameSelection = None,
                 backend: str = "matplotlib", size: tuple[int, int] | None = None,
                 overwrite: bool = False, progress: Callable[[int, int], Any] | None = None,
                 **options: Any) -> Path:
    """Render the selected frames of ``source`` into the movie ``out`` (.mp4 or .gif).

    ``progress(done, total)`` is called after each frame.  Other options as for
    :func:`verticalization.viz.render_scene`.  Returns the path written.
    """
    from . import BACKENDS, render_scene

    choose(view, VIEWS, "view")
    choose(backend, BACKENDS, "backend")
    suffix = Path(out).suffix.lower()
    if suffix not in MOVIE_FORMATS:
        raise ConfigError(f"movie file {out} must end in .mp4 or .gif, not "
                          f"{suffix or 'no extension'!s}")
    if not (isinstance(fps, (int, float)) and np.isfinite(fps) and 0 < fps <= 120):
        raise ConfigError(f"--fps {fps!r} is out of range: allowed above 0, at most 120")
    if suffix == ".mp4":
        imageio = require("imageio.v2", "render", "writing MP4 movies")
        require("imageio_ffmpeg", "render", "writing MP4 movies")
    size = DEFAULT_MOVIE_SIZE[view] if size is None else size
    if suffix == ".mp4" and (int(size[0]) % 2 or int(size[1]) % 2):
        raise ConfigError(f"movie size {size!r}: width and height must be even for MP4")
    with open_source(source) as traj:
        index = select_frames(traj.n_frames, frames)
        if not index:
            raise ConfigError(f"no frames selected from {traj.path} "
                              f"({traj.n_frames} frames)")
        check_new_file(out, overwrite, "movie file")   # after the input, before the work
        last = Scene.from_trajectory(traj, index[-1], forces)
        camera = Camera.frame(last, view)
        if forces and last.force is not None and len(last.force):
            from .mpl import force_reference

            fmax = float(np.max(last.force))
            options.setdefault("force_width", 0.5 * last.radius / max(fmax, 1e-300))
            options.setdefault("force_ref", force_reference(last.force))
        with atomic_output(out, overwrite, "movie file") as tmp:
            if suffix == ".mp4":
                writer = imageio.get_writer(str(tmp), format="FFMPEG", mode="I", fps=fps,
                                            codec="libx264", quality=8, macro_block_size=1,
                                            pixelformat="yuv420p")
                try:
                    for j, k in enumerate(index):
                        scene = last if k == index[-1] else Scene.from_trajectory(traj, k,
                                                                                  forces)
                        writer.append_data(render_scene(scene, camera, view, backend, size,
                                                        **options))
                        if progress is not None:
                            progress(j + 1, len(index))
                finally:
                    writer.close()
            else:
                from PIL import Image

                images = []
                for j, k in enumerate(index):
                    scene = last if k == index[-1] else Scene.from_trajectory(traj, k, forces)
                    image = render_scene(scene, camera, view, backend, size, **options)
                    images.append(Image.fromarray(image).quantize(colors=255, dither=0))
                    if progress is not None:
                        progress(j + 1, len(index))
                images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                               duration=max(int(round(1000.0 / fps)), 20), loop=0)
    return Path(out)
