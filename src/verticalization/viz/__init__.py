"""Pictures and movies of trajectories: cells as spherocylinders on the surface.

Horizontal cells (``|n_z| < 0.5``) are blue, vertical cells red, the surface brown;
optional yellow bands between the centres of touching cells show the contact forces
(width proportional to the force, with a key of a round force), and a scale bar gives the
length (in a perspective view: at the depth of the colony centre) — as in the paper's
Fig. 1b and Supplementary Video 3.  Caption, legend, scale bar and force key are the same
2D annotations (:mod:`.annotate`) for both renderers.

Two renderers draw the same :class:`~.scene.Scene` through the same
:class:`~.scene.Camera`:

* ``matplotlib`` (:mod:`.mpl`): always available, offscreen (Agg);
* ``pyvista`` (:mod:`.pv`): VTK offscreen, smooth shading and anti-aliasing, for
  publication-quality perspective views (extra ``render``).

Example::

    from verticalization.viz import render_frame, render_movie
    render_frame("run.h5", frame=-1, view="perspective", forces=True, out="frame.png")
    render_movie("run.h5", "growth.mp4", view="top")
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from .scene import COLORS, VIEWS, Camera, Scene, pair_forces

__all__ = ["BACKENDS", "COLORS", "VIEWS", "Camera", "Scene", "pair_forces", "render_frame",
           "render_scene", "render_movie", "save_png"]

BACKENDS = ("matplotlib", "pyvista")
DEFAULT_SIZE = {"top": (1000, 1000), "perspective": (1280, 960)}


def _check(view: str, backend: str) -> None:
    from ..io.formats._source import choose

    choose(view, VIEWS, "view")
    choose(backend, BACKENDS, "backend")


def render_scene(scene: Scene, camera: Camera | None = None, view: str = "top",
                 backend: str = "matplotlib", size: tuple[int, int] | None = None,
                 **options: Any) -> np.ndarray:
    """Render a scene; returns the image (H, W, 3) uint8.

    ``options`` (both renderers): ``scale_bar``, ``legend``, ``caption`` (bools),
    ``force_width`` [µm/pN] and ``force_ref`` [pN] (see :func:`.mpl.render_matplotlib`).
    """
    _check(view, backend)
    camera = Camera.frame(scene, view) if camera is None else camera
    size = DEFAULT_SIZE[camera.view] if size is None else size
    if len(size) != 2 or min(int(size[0]), int(size[1])) < 16 or max(size) > 10000:
        shown = "x".join(str(v) for v in size) if len(size) == 2 else repr(size)
        raise ConfigError(f"--size {shown} is not allowed: width and height must each be 16 "
                          f"to 10000 pixels")
    if backend == "pyvista":
        from .pv import render_pyvista

        return render_pyvista(scene, camera, size, **options)
    from .mpl import render_matplotlib

    return render_matplotlib(scene, camera, size, **options)


def save_png(image: np.ndarray, out: str | os.PathLike) -> Path:
    """Write an RGB image (H, W, 3) uint8 as PNG (Pillow, a matplotlib dependency)."""
    from PIL import Image

    Image.fromarray(np.ascontiguousarray(image)).save(out, format="PNG")
    return Path(out)


def render_frame(source, frame: int = -1, view: str = "top", forces: bool = False,
                 out: str | os.PathLike | None = None, backend: str = "matplotlib",
                 size: tuple[int, int] | None = None, overwrite: bool = False,
                 **options: Any) -> np.ndarray:
    """Render frame ``frame`` of a trajectory (or its path); optionally save it as PNG.

    ``view``: ``top`` (orthographic, from above) or ``perspective``; ``forces``: draw
    the cell-cell contact forces (recomputed from the frame's state with the engine's
    kernels).  Returns the image (H, W, 3) uint8.
    """
    from ..io.formats._source import atomic_output, check_new_file, open_source

    _check(view, backend)
    if out is not None and Path(out).suffix.lower() != ".png":
        raise ConfigError(f"image file {out} must end in .png")
    with open_source(source) as traj:
        Scene.check_frame(traj, frame)           # the input first, then the output,
        if out is not None:                      # both before the work
            check_new_file(out, overwrite, "image file")
        scene = Scene.from_trajectory(traj, frame, forces)
    image = render_scene(scene, None, view, backend, size, **options)
    if out is not None:
        with atomic_output(out, overwrite, "image file") as tmp:
            save_png(image, tmp)
    return image


def render_movie(*args: Any, **kwargs: Any) -> Path:
    """See :func:`verticalization.viz.movie.render_movie`."""
    from .movie import render_movie as _render_movie

    return _render_movie(*args, **kwargs)
