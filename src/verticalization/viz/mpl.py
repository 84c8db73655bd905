"""The matplotlib renderer: always available, no display needed (Agg canvas).

Cells are tessellated spherocylinders (:func:`.scene.capsule_mesh`) drawn with the
painter's algorithm: faces turned away from the camera are dropped, the rest are
Blinn–Phong shaded (ambient, diffuse and a specular highlight from one light) and drawn
far to near.  Each cell casts a soft shadow on the surface (its stadium projected along
the light), which is what makes a perspective view read as cells standing on a
surface.  Contact forces are yellow bands between the cell centres, their width
proportional to the force; the scale bar's thickness is the width of the reference
force named under it.
"""

from __future__ import annotations

import numpy as np

from .scene import COLORS, Camera, Scene, capsule_mesh, nice_number, stadium

__all__ = ["render_matplotlib"]


def _light(camera: Camera) -> np.ndarray:
    if camera.view == "top":
        light = np.array([-0.45, 0.45, 1.0])
    else:
        right, up, f = camera.basis()
        light = -0.45 * right + 0.35 * up - 0.6 * f + np.array([0.0, 0.0, 0.9])
    return light / np.linalg.norm(light)


def _shade(base: np.ndarray, normal: np.ndarray, view: np.ndarray, light: np.ndarray
           ) -> np.ndarray:
    diffuse = np.clip(normal @ light, 0.0, None)[:, None]
    half = light[None, :] + view
    half /= np.linalg.norm(half, axis=1, keepdims=True)
    spec = np.clip(np.sum(normal * half, axis=1), 0.0, None)[:, None] ** 40
    return np.clip(base * (0.32 + 0.75 * diffuse) + 0.35 * spec, 0.0, 1.0)


def _clip_near(poly: np.ndarray, camera: Camera, near: float) -> np.ndarray:
    """Clip a world polygon (K, 3) to the half space in front of the camera."""
    _, depth = camera.project(poly)
    out = []
    k = len(poly)
    for i in range(k):
        a, b = poly[i], poly[(i + 1) % k]
        da, db = depth[i] - near, depth[(i + 1) % k] - near
        if da >= 0:
            out.append(a)
        if (da >= 0) != (db >= 0):
            out.append(a + (b - a) * (da / (da - db)))
    return np.array(out)


def _resolution(n: int) -> tuple[int, int]:
    if n <= 20:
        return 40, 10
    if n <= 400:
        return 20, 5
    if n <= 1500:
        return 14, 4
    return 10, 3


def force_reference(force: np.ndarray | None) -> float:
    """A round force [pN] near half the largest, for the scale bar."""
    if force is None or not len(force) or not np.max(force) > 0:
        return 0.0
    return nice_number(0.5 * float(np.max(force)))


def render_matplotlib(scene: Scene, camera: Camera, size: tuple[int, int] = (1000, 1000),
                      scale_bar: bool = True, legend: bool = True, caption: bool = True,
                      force_width: float | None = None, force_ref: float | None = None,
                      dpi: int = 100) -> np.ndarray:
    """Render ``scene`` through ``camera``; returns the image (H, W, 3) uint8.

    ``force_width`` [µm per pN] scales the force bands (default: the largest force is
    half a radius wide); ``force_ref`` [pN] the force whose width the scale bar shows.
    Fix both (and the camera) to keep the frames of a movie comparable.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import PolyCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch, Polygon

    width, height = int(size[0]), int(size[1])
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_axis_off()
    aspect = width / height
    R = scene.radius
    light = _light(camera)
    top = camera.view == "top"
    surface_rgb = np.array(COLORS["surface"])

    # --- framing and the surface ------------------------------------------------------
    if top:
        cx, cy = camera.centre
        hy = camera.half_width
        hx = hy * aspect
        if hx < camera.half_width:
            hx, hy = camera.half_width, camera.half_width / aspect
        ax.set_xlim(cx - hx, cx + hx)
        ax.set_ylim(cy - hy, cy + hy)
        ax.set_facecolor(surface_rgb)
        fig.set_facecolor(surface_rgb)
    else:
        fig.set_facecolor(COLORS["background"])
        ax.set_facecolor(COLORS["background"])
        c = np.array([camera.centre[0], camera.centre[1], 0.0])
        r = camera.half_width
        ang = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
        rim = np.column_stack([c[0] + r * np.cos(ang), c[1] + r * np.sin(ang),
                               np.zeros_like(ang)])
        top_rim = rim.copy()
        top_rim[:, 2] = max(scene.height(), 2 * R)
        screen, _ = camera.project(np.concatenate([rim, top_rim]))
        lo, hi = screen.min(axis=0), screen.max(axis=0)
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * 1.04
        if half[0] / half[1] < aspect:
            half[0] = half[1] * aspect
        else:
            half[1] = half[0] / aspect
        ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
        ax.set_ylim(mid[1] - half[1], mid[1] + half[1])
        dist = float(np.linalg.norm(np.subtract(camera.eye, camera.target)))
        ang = np.linspace(0.0, 2.0 * np.pi, 160, endpoint=False)
        disk = np.column_stack([c[0] + 10.0 * r * np.cos(ang), c[1] + 10.0 * r * np.sin(ang),
                                np.zeros_like(ang)])
        disk = _clip_near(disk, camera, 0.02 * dist)
        ground, _ = camera.project(disk)
        ax.add_patch(Polygon(ground, closed=True, facecolor=surface_rgb, edgecolor="none",
                             zorder=0))

    n = scene.n_cells
    # --- shadows -------------------------------------------------------------------------
    if n:
        half = 0.5 * scene.length[:, None] * scene.director
        ends = [scene.position - half, scene.position + half]
        feet = [e[:, :2] - (e[:, 2:3] / light[2]) * light[None, :2] for e in ends]
        shadow = stadium(feet[0], feet[1], 1.05 * R, k=8)
        if not top:
            shadow = camera.project(np.concatenate([shadow, np.zeros(shadow.shape[:2] + (1,))],
                                                   axis=-1))[0]
        ax.add_collection(PolyCollection(list(shadow), facecolors=(0.0, 0.0, 0.0, 0.28),
                                         edgecolors="none", zorder=1))

    # --- cells ---------------------------------------------------------------------------
    if n:
        around, cap = _resolution(n)
        verts, normals, faces = capsule_mesh(scene.position, scene.director, scene.length, R,
                                             around, cap)
        quad = verts[:, faces]                      # (N, F, 4, 3)
        centre = quad.mean(axis=2)
        normal = normals[:, faces].mean(axis=2)
        normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
        towards = camera.towards_camera(centre)
        visible = np.sum(normal * towards, axis=-1) > 1e-6
        cell_of = np.broadcast_to(np.arange(n)[:, None], visible.shape)[visible]
        quad, centre, normal, towards = (quad[visible], centre[visible], normal[visible],
                                         towards[visible])
        base = np.where(scene.vertical[cell_of, None], COLORS["vertical"], COLORS["horizontal"])
        rgb = _shade(base, normal, towards, light)
        screen, depth = camera.project(quad)
        order = np.argsort(-depth.mean(axis=1), kind="stable")
        ax.add_collection(PolyCollection(list(screen[order]), facecolors=rgb[order],
                                         edgecolors=rgb[order], linewidths=0.35,
                                         antialiaseds=True, zorder=2))

    # --- contact forces --------------------------------------------------------------------
    drawn_forces = scene.force is not None and scene.pairs is not None
    if drawn_forces and len(scene.force):
        fmax = float(np.max(scene.force))
        scale = force_width if force_width is not None else 0.5 * R / max(fmax, 1e-300)
        (sa, da) = camera.project(scene.position[scene.pairs[:, 0]])
        (sb, db) = camera.project(scene.position[scene.pairs[:, 1]])
        along = sb - sa
        norm = np.linalg.norm(along, axis=1, keepdims=True)
        perp = np.column_stack([-along[:, 1], along[:, 0]]) / np.where(norm > 0, norm, 1.0)
        w = 0.5 * scale * scene.force[:, None]   # half width [µm]
        wa = w if top else w / np.maximum(da, 1e-9)[:, None]
        wb = w if top else w / np.maximum(db, 1e-9)[:, None]
        bands = np.stack([sa + wa * perp, sb + wb * perp, sb - wb * perp, sa - wa * perp],
                         axis=1)
        ax.add_collection(PolyCollection(list(bands), facecolors=COLORS["force"],
                                         edgecolors=(0.35, 0.27, 0.0, 0.6), linewidths=0.3,
                                         alpha=0.95, zorder=3))
    else:
        scale = force_width

    # --- annotations -----------------------------------------------------------------------
    font = max(8.0, 0.016 * height)
    text_kw = dict(color=COLORS["text"], fontsize=font, transform=ax.transAxes, zorder=5)
    if caption:
        ax.text(0.02, 0.975, scene.caption(), ha="left", va="top", **text_kw)
    if legend:
        handles = [Patch(facecolor=COLORS["horizontal"], label="horizontal  |n_z| < 0.5"),
                   Patch(facecolor=COLORS["vertical"], label="vertical  |n_z| > 0.5")]
        if drawn_forces:
            handles.append(Patch(facecolor=COLORS["force"], label="contact force"))
        leg = ax.legend(handles=handles, loc="lower left", fontsize=0.85 * font, frameon=True,
                        framealpha=0.35, facecolor="black", edgecolor="none",
                        labelcolor=COLORS["text"])
        leg.set_zorder(5)
    if scale_bar:
        _scale_bar(ax, scene, camera, scale if drawn_forces else None,
                   force_ref if force_ref is not None else
                   force_reference(scene.force if drawn_forces else None), font)
    canvas.draw()
    image = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    return image


def _scale_bar(ax, scene: Scene, camera: Camera, width_per_pn: float | None,
               force_ref: float, font: float) -> None:
    from matplotlib.patches import Polygon

    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    if camera.view == "top":
        length = nice_number(0.18 * (x1 - x0), "below")
        thick = width_per_pn * force_ref if width_per_pn and force_ref else 0.012 * (y1 - y0)
        right, bottom = x1 - 0.05 * (x1 - x0), y0 + 0.06 * (y1 - y0)
        corners = np.array([[right - length, bottom], [right, bottom],
                            [right, bottom + thick], [right - length, bottom + thick]])
        mid_x, label_y = right - 0.5 * length, bottom + thick + 0.012 * (y1 - y0)
    else:
        right_v, _, f = camera.basis()
        c = np.array([camera.centre[0], camera.centre[1], 0.0])
        toward = -f.copy()
        toward[2] = 0.0
        toward /= max(np.linalg.norm(toward), 1e-12)
        side = right_v.copy()
        side[2] = 0.0
        side /= max(np.linalg.norm(side), 1e-12)
        length = nice_number(0.3 * camera.half_width, "below")
        anchor = c + 1.02 * camera.half_width * toward + 0.55 * camera.half_width * side
        ends, depth = camera.project(np.array([anchor - 0.5 * length * side,
                                               anchor + 0.5 * length * side]))
        # Thickness in screen space, like the force bands: width / depth.
        along = ends[1] - ends[0]
        perp = np.array([-along[1], along[0]]) / max(np.linalg.norm(along), 1e-12)
        if perp[1] < 0:
            perp = -perp
        if width_per_pn and force_ref:
            thick = width_per_pn * force_ref
            t0, t1 = thick / max(depth[0], 1e-9), thick / max(depth[1], 1e-9)
        else:
            t0 = t1 = 0.012 * (y1 - y0)
        corners = np.array([ends[0], ends[1], ends[1] + t1 * perp, ends[0] + t0 * perp])
        mid_x = float(corners[:, 0].mean())
        label_y = float(corners[:, 1].max()) + 0.012 * (y1 - y0)
    ax.add_patch(Polygon(corners, closed=True, facecolor="white", edgecolor="none", zorder=4))
    ax.text(mid_x, label_y, f"{length:g} µm", ha="center", va="bottom", color="white",
            fontsize=font, zorder=5)
    if width_per_pn and force_ref:
        below = float(corners[:, 1].min()) - 0.012 * (y1 - y0)
        ax.text(mid_x, below, f"{force_ref:g} pN", ha="center", va="top", color="white",
                fontsize=0.85 * font, zorder=5)
