"""The pyvista (VTK) offscreen renderer, for publication-quality images (extra ``render``).

Same scene and camera as the matplotlib renderer (:mod:`.mpl`): the capsules of
:func:`.scene.capsule_mesh` as one smooth-shaded triangle mesh coloured per cell, a
brown surface plane with the cells' soft shadows (their stadiums projected along the
key light, as in the matplotlib renderer), and contact forces as yellow tubes whose
diameter is proportional to the force.  Caption, legend, scale bar and force key are
the 2D annotations of :mod:`.annotate`, drawn over the rendered image.

On a curved substrate the plane is replaced by the sphere's or cylinder's visible surface
(the quads of :func:`.scene.substrate_quads`, as the matplotlib renderer draws them) and
the shadows are contact shadows on it (:func:`.scene.contact_shadows`); the depth buffer
hides what the substrate's body hides.

Rendering is offscreen with super-sampling anti-aliasing.  Without a display
(``DISPLAY`` and ``WAYLAND_DISPLAY`` unset) VTK would first try X and print ``bad X
server connection`` before falling back: :func:`offscreen_environment` asks for its EGL
window directly when libEGL is installed, and otherwise keeps VTK's own fallback with its
warnings below the error level silenced.
"""

from __future__ import annotations

import ctypes.util
import os

import numpy as np

from ..io.formats._optional import require
from .annotate import Annotations, draw_annotations
from .mpl import _light, force_reference
from .scene import (COLORS, Camera, Scene, capsule_mesh, contact_shadows, stadium,
                    substrate_quads)

__all__ = ["render_pyvista", "offscreen_environment"]

#: Opacity and radius (in R) of the shadows, as in the matplotlib renderer.
SHADOW_ALPHA = 0.28
SHADOW_RADIUS = 1.05
#: Height of the shadow mesh over the surface [R]: clear of the depth buffer's resolution.
SHADOW_LIFT = 0.02


def offscreen_environment() -> str:
    """Choose VTK's offscreen window before the first one is made; returns the choice.

    With a display nothing changes (``"display"``).  Without one, ``EGL`` when libEGL is
    installed (``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow``, unless the user set that
    variable), else ``"fallback"``: VTK tries X, fails, and falls back to EGL/OSMesa;
    its warnings are then silenced (errors still print).
    """
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return "display"
    if "VTK_DEFAULT_OPENGL_WINDOW" in os.environ:
        return os.environ["VTK_DEFAULT_OPENGL_WINDOW"]
    if ctypes.util.find_library("EGL"):
        os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkEGLRenderWindow"
        return "vtkEGLRenderWindow"
    try:
        from vtkmodules.vtkCommonCore import vtkLogger

        vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_ERROR)
    except ImportError:  # pragma: no cover - very old VTK
        pass
    return "fallback"


def _cells_mesh(pv, scene: Scene):
    n = scene.n_cells
    around, cap = (48, 12) if n <= 20 else (32, 8) if n <= 400 else (20, 6) if n <= 2000 \
        else (12, 4)
    verts, normals, quads = capsule_mesh(scene.position, scene.director, scene.length,
                                         scene.radius, around, cap)
    nv = verts.shape[1]
    tri = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    offsets = (np.arange(n) * nv)[:, None, None]
    faces = (tri[None, :, :] + offsets).reshape(-1, 3)
    cells = np.hstack([np.full((len(faces), 1), 3), faces]).ravel()
    mesh = pv.PolyData(verts.reshape(-1, 3), cells)
    mesh.point_data["Normals"] = normals.reshape(-1, 3)
    colour = np.where(scene.vertical[:, None], COLORS["vertical"], COLORS["horizontal"])
    rgb = (np.repeat(colour, nv, axis=0) * 255).astype(np.uint8)
    mesh.point_data["rgb"] = rgb
    return mesh


def _shadow_mesh(pv, scene: Scene, light: np.ndarray):
    """The cells' shadows on the surface: stadiums around the ends of each cell's axis
    projected along ``light`` onto z = 0, as triangle fans just above the plane."""
    R = scene.radius
    half = 0.5 * scene.length[:, None] * scene.director
    feet = [e[:, :2] - (e[:, 2:3] / light[2]) * light[None, :2]
            for e in (scene.position - half, scene.position + half)]
    poly = stadium(feet[0], feet[1], SHADOW_RADIUS * R, k=24)      # (N, K, 2)
    n, k = poly.shape[:2]
    z = np.full((n, k, 1), SHADOW_LIFT * R)
    centre = np.concatenate([0.5 * (feet[0] + feet[1]), np.full((n, 1), SHADOW_LIFT * R)], axis=1)
    points = np.concatenate([centre[:, None, :], np.concatenate([poly, z], axis=2)], axis=1)
    base = (np.arange(n) * (k + 1))[:, None]
    j = np.arange(k)[None, :]
    faces = np.stack([np.full((n, k), 3), base + 0 * j, base + 1 + j, base + 1 + (j + 1) % k],
                     axis=-1)
    return pv.PolyData(points.reshape(-1, 3), faces.ravel())


def _substrate_mesh(pv, scene: Scene, camera: Camera):
    """The curved substrate's visible surface as a quad mesh with per-point normals."""
    quads, _ = substrate_quads(scene, camera, n=64)
    points = quads.reshape(-1, 3)
    faces = np.hstack([np.full((len(quads), 1), 4),
                       np.arange(4 * len(quads)).reshape(-1, 4)]).ravel()
    mesh = pv.PolyData(points, faces)
    mesh.point_data["Normals"] = scene.substrate.normal(points)
    return mesh


def _contact_shadow_mesh(pv, scene: Scene):
    """Contact shadows on a curved substrate as triangle fans (:func:`.scene.contact_shadows`)."""
    poly = contact_shadows(scene, SHADOW_RADIUS, k=12, lift=SHADOW_LIFT)   # (N, K, 3)
    n, k = poly.shape[:2]
    centre = poly.mean(axis=1)
    points = np.concatenate([centre[:, None, :], poly], axis=1)
    base = (np.arange(n) * (k + 1))[:, None]
    j = np.arange(k)[None, :]
    faces = np.stack([np.full((n, k), 3), base + 0 * j, base + 1 + j, base + 1 + (j + 1) % k],
                     axis=-1)
    return pv.PolyData(points.reshape(-1, 3), faces.ravel())


def _px_per_um(plotter, camera: Camera, width: int, height: int) -> float:
    """Image pixels per µm: exact in the top view; at the colony centre's depth (across
    the line of sight) in a perspective view."""
    if camera.view == "top":
        return height / (2.0 * plotter.camera.parallel_scale)
    renderer = plotter.renderer
    c = np.array([camera.centre[0], camera.centre[1], 0.0])
    right, _, _ = camera.basis()
    pts = []
    for p in (c, c + right):
        renderer.SetWorldPoint(float(p[0]), float(p[1]), float(p[2]), 1.0)
        renderer.WorldToDisplay()
        pts.append(np.array(renderer.GetDisplayPoint()[:2]))
    size = renderer.GetSize()
    return float(np.linalg.norm(pts[1] - pts[0])) * width / max(size[0], 1)


def render_pyvista(scene: Scene, camera: Camera, size: tuple[int, int] = (1280, 960),
                   scale_bar: bool = True, legend: bool = True, caption: bool = True,
                   force_width: float | None = None, force_ref: float | None = None
                   ) -> np.ndarray:
    """Render ``scene`` offscreen with pyvista; returns the image (H, W, 3) uint8."""
    offscreen_environment()
    pv = require("pyvista", "render", "the pyvista renderer")
    R = scene.radius
    width, height = int(size[0]), int(size[1])
    plotter = pv.Plotter(off_screen=True, window_size=(width, height))
    overlays: list = []
    light_dir = _light(camera)
    try:
        plotter.set_background(COLORS["background"])
        c = np.array([camera.centre[0], camera.centre[1], 0.0])
        r = camera.half_width
        curved = scene.substrate.curved
        if curved:
            ground = _substrate_mesh(pv, scene, camera)
        else:
            ground = pv.Plane(center=(c[0], c[1], 0.0), direction=(0, 0, 1), i_size=30 * r,
                              j_size=30 * r, i_resolution=1, j_resolution=1)
        if ground.n_points:
            plotter.add_mesh(ground, color=COLORS["surface"], ambient=0.35, diffuse=0.7,
                             specular=0.0, smooth_shading=curved)
        if scene.n_cells:
            shadow = _contact_shadow_mesh(pv, scene) if curved else \
                _shadow_mesh(pv, scene, light_dir)
            plotter.add_mesh(shadow, color="black",
                             opacity=SHADOW_ALPHA, ambient=1.0, diffuse=0.0, specular=0.0,
                             lighting=False)
            plotter.add_mesh(_cells_mesh(pv, scene), scalars="rgb", rgb=True,
                             smooth_shading=True, ambient=0.25, diffuse=0.75, specular=0.45,
                             specular_power=40.0)
        drawn = scene.force is not None and scene.pairs is not None and len(scene.force) > 0
        scale = force_width
        if drawn:
            fmax = float(np.max(scene.force))
            scale = force_width if force_width is not None else 0.5 * R / max(fmax, 1e-300)
            # The forces act between the centres, inside the cells: draw them in an
            # overlay layer with the same camera so that they stay visible (no border:
            # pyvista's renderers draw a white one by default).
            overlay = pv.Renderer(plotter, border=False)
            overlay.SetLayer(1)
            overlay.SetActiveCamera(plotter.renderer.GetActiveCamera())
            overlay.InteractiveOff()
            plotter.ren_win.SetNumberOfLayers(2)
            plotter.ren_win.AddRenderer(overlay)
            pull = (scene.attractive if scene.attractive is not None
                    else np.zeros(len(scene.force), dtype=bool))
            # repulsive (yellow) and adhesive (green) pair forces, one tube mesh each
            for group, colour in ((~pull, COLORS["force"]), (pull, COLORS["adhesion"])):
                if not np.any(group):
                    continue
                a = scene.position[scene.pairs[group, 0]]
                b = scene.position[scene.pairs[group, 1]]
                points = np.empty((2 * len(a), 3))
                points[0::2], points[1::2] = a, b
                lines = np.hstack([np.full((len(a), 1), 2),
                                   np.arange(2 * len(a)).reshape(-1, 2)]).ravel()
                segments = pv.PolyData(points, lines=lines)
                segments.point_data["radius"] = np.repeat(0.5 * scale * scene.force[group], 2)
                tubes = segments.tube(scalars="radius", absolute=True, n_sides=12,
                                      capping=True)
                actor = plotter.add_mesh(tubes, color=colour, ambient=0.45, diffuse=0.6,
                                         specular=0.2, show_scalar_bar=False)
                plotter.renderer.RemoveActor(actor)
                overlay.AddActor(actor)
            overlays.append(overlay)
        if camera.view == "top":
            plotter.enable_parallel_projection()
            top = max(scene.height(), 2 * R)
            plotter.camera.position = (c[0], c[1], top + 10.0 * r)
            plotter.camera.focal_point = (c[0], c[1], 0.0)
            plotter.camera.up = (0.0, 1.0, 0.0)
            half_h = r if width >= height else r * height / width
            plotter.camera.parallel_scale = half_h
        else:
            focal, angle = _aim(scene, camera, width / height)
            plotter.camera.position = camera.eye
            plotter.camera.focal_point = focal
            plotter.camera.up = (0.0, 0.0, 1.0)
            plotter.camera.view_angle = angle
        dist = float(np.linalg.norm(np.subtract(plotter.camera.position,
                                                plotter.camera.focal_point)))
        plotter.camera.clipping_range = (0.05 * dist, 3.0 * dist + 30.0 * r)
        # A key light from the upper left (as in the matplotlib renderer; the shadows
        # fall away from it) and a soft headlight to fill the shadowed sides.
        plotter.remove_all_lights()
        plotter.add_light(pv.Light(position=tuple(c + 100.0 * r * light_dir),
                                   focal_point=tuple(c), intensity=0.85, positional=False))
        plotter.add_light(pv.Light(light_type="headlight", intensity=0.4))
        plotter.enable_anti_aliasing("ssaa")
        image = plotter.screenshot(return_img=True)
        px_per_um = _px_per_um(plotter, camera, width, height)
    finally:
        for overlay in overlays:
            overlay.close()
        plotter.close()
    image = np.ascontiguousarray(image[..., :3]).astype(np.uint8)
    if not (caption or legend or scale_bar):
        return image
    ref = force_ref if force_ref is not None else force_reference(scene.force if drawn else None)
    return _annotate(image, Annotations(
        width, height, caption=scene.caption() if caption else "", legend=legend,
        scale_bar=scale_bar, px_per_um=px_per_um, perspective=camera.view != "top",
        force_px_per_pn=scale * px_per_um if drawn else None, force_ref=ref if drawn else 0.0,
        force_label=scene.force_label, adhesive=scene.has_adhesive_forces,
        curved=scene.substrate.curved))


def _annotate(image: np.ndarray, notes: Annotations) -> np.ndarray:
    """``image`` with the 2D annotations drawn over it (matplotlib, Agg)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    h, w = image.shape[:2]
    fig = Figure(figsize=(w / 100.0, h / 100.0), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_axis_off()
    ax.imshow(image, extent=(0, w, 0, h), interpolation="nearest", origin="upper")
    ax.set_xlim(0, w)
    ax.set_ylim(0, h)
    draw_annotations(fig, notes)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def _aim(scene: Scene, camera: Camera, aspect: float) -> tuple[np.ndarray, float]:
    """Focal point and vertical view angle [deg] that frame the colony as the matplotlib
    renderer does (the projected colony centred in the image)."""
    c = np.array([camera.centre[0], camera.centre[1], 0.0])
    r = camera.half_width
    ang = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
    rim = np.column_stack([c[0] + r * np.cos(ang), c[1] + r * np.sin(ang), np.zeros_like(ang)])
    top = rim.copy()
    top[:, 2] = max(scene.height(), 2 * scene.radius)
    frame_pts = scene.rim_points(r) if scene.substrate.curved else np.concatenate([rim, top])
    screen, _ = camera.project(frame_pts)
    lo, hi = screen.min(axis=0), screen.max(axis=0)
    mid = 0.5 * (lo + hi)
    right, up, f = camera.basis()
    direction = f + mid[0] * right + mid[1] * up
    direction /= np.linalg.norm(direction)
    dist = float(np.linalg.norm(np.subtract(camera.target, camera.eye)))
    focal = np.asarray(camera.eye) + dist * direction
    # Re-measure in the turned camera, so that the whole colony fits.
    turned = Camera("perspective", camera.centre, r, camera.eye, tuple(focal), camera.fov)
    screen, _ = turned.project(frame_pts)
    half_y = max(np.abs(screen[:, 1]).max(), np.abs(screen[:, 0]).max() / aspect) * 1.06
    return focal, float(np.degrees(2.0 * np.arctan(half_y)))
