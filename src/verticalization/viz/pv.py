"""The pyvista (VTK) offscreen renderer, for publication-quality images (extra ``render``).

Same scene and camera as the matplotlib renderer (:mod:`.mpl`): the capsules of
:func:`.scene.capsule_mesh` as one smooth-shaded triangle mesh coloured per cell, a
brown surface plane, contact forces as yellow tubes whose radius is proportional to the
force, and a scale bar lying on the surface.  Rendering is offscreen (no display
needed: VTK's EGL or OSMesa window) with super-sampling anti-aliasing.
"""

from __future__ import annotations

import numpy as np

from ..io.formats._optional import require
from .mpl import _light, force_reference
from .scene import COLORS, Camera, Scene, capsule_mesh, nice_number

__all__ = ["render_pyvista"]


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


def render_pyvista(scene: Scene, camera: Camera, size: tuple[int, int] = (1280, 960),
                   scale_bar: bool = True, legend: bool = True, caption: bool = True,
                   force_width: float | None = None, force_ref: float | None = None
                   ) -> np.ndarray:
    """Render ``scene`` offscreen with pyvista; returns the image (H, W, 3) uint8."""
    pv = require("pyvista", "render", "the pyvista renderer")
    R = scene.radius
    width, height = int(size[0]), int(size[1])
    plotter = pv.Plotter(off_screen=True, window_size=(width, height))
    overlays: list = []
    try:
        plotter.set_background(COLORS["background"])
        c = np.array([camera.centre[0], camera.centre[1], 0.0])
        r = camera.half_width
        plane = pv.Plane(center=(c[0], c[1], 0.0), direction=(0, 0, 1), i_size=30 * r,
                         j_size=30 * r, i_resolution=1, j_resolution=1)
        plotter.add_mesh(plane, color=COLORS["surface"], ambient=0.35, diffuse=0.7,
                         specular=0.0)
        if scene.n_cells:
            plotter.add_mesh(_cells_mesh(pv, scene), scalars="rgb", rgb=True,
                             smooth_shading=True, ambient=0.25, diffuse=0.75, specular=0.45,
                             specular_power=40.0)
        drawn = scene.force is not None and scene.pairs is not None and len(scene.force) > 0
        scale = force_width
        if drawn:
            fmax = float(np.max(scene.force))
            scale = force_width if force_width is not None else 0.5 * R / max(fmax, 1e-300)
            a = scene.position[scene.pairs[:, 0]]
            b = scene.position[scene.pairs[:, 1]]
            points = np.empty((2 * len(a), 3))
            points[0::2], points[1::2] = a, b
            lines = np.hstack([np.full((len(a), 1), 2),
                               np.arange(2 * len(a)).reshape(-1, 2)]).ravel()
            segments = pv.PolyData(points, lines=lines)
            segments.point_data["radius"] = np.repeat(0.5 * scale * scene.force, 2)
            tubes = segments.tube(scalars="radius", absolute=True, n_sides=12, capping=True)
            # The forces act between the centres, inside the cells: draw them in an
            # overlay layer with the same camera so that they stay visible.
            overlay = pv.Renderer(plotter)
            overlay.SetLayer(1)
            overlay.SetActiveCamera(plotter.renderer.GetActiveCamera())
            overlay.InteractiveOff()
            plotter.ren_win.SetNumberOfLayers(2)
            plotter.ren_win.AddRenderer(overlay)
            actor = plotter.add_mesh(tubes, color=COLORS["force"], ambient=0.45, diffuse=0.6,
                                     specular=0.2, show_scalar_bar=False)
            plotter.renderer.RemoveActor(actor)
            overlay.AddActor(actor)
            overlays.append(overlay)
        if scale_bar:
            ref = force_ref if force_ref is not None else force_reference(
                scene.force if drawn else None)
            _scale_bar(pv, plotter, camera, R, scale if drawn else None, ref)
        if caption:
            plotter.add_text(scene.caption(), position=(int(0.02 * width), int(0.95 * height)),
                             font_size=max(9, int(0.012 * height)), color=COLORS["text"])
        if legend:
            entries = [["horizontal, abs(nz) < 0.5", COLORS["horizontal"]],
                       ["vertical, abs(nz) > 0.5", COLORS["vertical"]]]
            if drawn:
                entries.append(["contact force", COLORS["force"]])
            plotter.add_legend(entries, bcolor=(0.0, 0.0, 0.0), background_opacity=0.35,
                               border=False, loc="lower left",
                               size=(0.22, 0.04 * len(entries)), face="rectangle")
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
        plotter.camera.clipping_range = (1e-3 * r, 100.0 * r + 1e3)
        # A key light from the upper left (as in the matplotlib renderer) and a soft
        # headlight to fill the shadowed sides.
        plotter.remove_all_lights()
        towards_light = _light(camera)
        plotter.add_light(pv.Light(position=tuple(c + 100.0 * r * towards_light),
                                   focal_point=tuple(c), intensity=0.85, positional=False))
        plotter.add_light(pv.Light(light_type="headlight", intensity=0.4))
        plotter.enable_anti_aliasing("ssaa")
        image = plotter.screenshot(return_img=True)
    finally:
        for overlay in overlays:
            overlay.close()
        plotter.close()
    return np.ascontiguousarray(image[..., :3]).astype(np.uint8)


def _aim(scene: Scene, camera: Camera, aspect: float) -> tuple[np.ndarray, float]:
    """Focal point and vertical view angle [deg] that frame the colony as the matplotlib
    renderer does (the projected colony centred in the image)."""
    c = np.array([camera.centre[0], camera.centre[1], 0.0])
    r = camera.half_width
    ang = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
    rim = np.column_stack([c[0] + r * np.cos(ang), c[1] + r * np.sin(ang), np.zeros_like(ang)])
    top = rim.copy()
    top[:, 2] = max(scene.height(), 2 * scene.radius)
    screen, _ = camera.project(np.concatenate([rim, top]))
    lo, hi = screen.min(axis=0), screen.max(axis=0)
    mid = 0.5 * (lo + hi)
    right, up, f = camera.basis()
    direction = f + mid[0] * right + mid[1] * up
    direction /= np.linalg.norm(direction)
    dist = float(np.linalg.norm(np.subtract(camera.target, camera.eye)))
    focal = np.asarray(camera.eye) + dist * direction
    # Re-measure in the turned camera, so that the whole colony fits.
    turned = Camera("perspective", camera.centre, r, camera.eye, tuple(focal), camera.fov)
    screen, _ = turned.project(np.concatenate([rim, top]))
    half_y = max(np.abs(screen[:, 1]).max(), np.abs(screen[:, 0]).max() / aspect) * 1.06
    return focal, float(np.degrees(2.0 * np.arctan(half_y)))


def _scale_bar(pv, plotter, camera: Camera, R: float, width_per_pn: float | None,
               force_ref: float) -> None:
    c = np.array([camera.centre[0], camera.centre[1], 0.0])
    r = camera.half_width
    thick = width_per_pn * force_ref if width_per_pn and force_ref else 0.25 * R
    if camera.view == "top":
        length = nice_number(0.36 * r, "below")
        centre = c + np.array([0.72 * r, -0.88 * r, 0.0])
        box = pv.Box(bounds=(centre[0] - 0.5 * length, centre[0] + 0.5 * length,
                             centre[1] - 0.5 * thick, centre[1] + 0.5 * thick, 0.0, 0.05 * R))
        label_at = centre + np.array([0.0, 0.6 * R, 0.1 * R])
    else:
        right, _, f = camera.basis()
        toward = np.array([-f[0], -f[1], 0.0])
        toward /= max(np.linalg.norm(toward), 1e-12)
        side = np.array([right[0], right[1], 0.0])
        side /= max(np.linalg.norm(side), 1e-12)
        length = nice_number(0.3 * r, "below")
        centre = c + 1.02 * r * toward + 0.55 * r * side
        corners = np.array([centre - 0.5 * length * side, centre + 0.5 * length * side])
        box = pv.Tube(pointa=corners[0] + [0, 0, 0.5 * thick],
                      pointb=corners[1] + [0, 0, 0.5 * thick], radius=0.5 * thick, n_sides=16)
        label_at = centre + np.array([0.0, 0.0, 0.8 * R])
    plotter.add_mesh(box, color="white", ambient=0.6, diffuse=0.4)
    label = f"{length:g} µm" + (f" / {force_ref:g} pN" if width_per_pn and force_ref else "")
    plotter.add_point_labels(np.array([label_at]), [label], text_color="white",
                             font_size=18, point_size=0, shape=None, show_points=False,
                             always_visible=True)
