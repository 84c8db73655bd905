"""The matplotlib renderer: always available, no display needed (Agg canvas).

Cells are tessellated spherocylinders (:func:`.scene.capsule_mesh`) drawn with the
painter's algorithm: faces turned away from the camera are dropped, the rest are
Blinn–Phong shaded (ambient, diffuse and a specular highlight from one light) and drawn
far to near.  Each cell casts a soft shadow on the surface (its stadium projected along
the light), which is what makes a perspective view read as cells standing on a
surface.  The tessellation follows the cells' size on screen (:func:`tessellation`):
facets about 2.5 pixels wide, so that a founder cell filling the image is as smooth as
a thousand small ones.  Contact forces are yellow bands between the cell centres, their
width proportional to the force (green for adhesive pairs, with cell-cell adhesion).  Caption, legend, scale bar and force key are the 2D
annotations of :mod:`.annotate`.

On a curved substrate (:class:`~verticalization.substrate.Substrate` of the scene) the
surface is a shaded sphere or cylinder (:func:`.scene.substrate_quads`, Lambert shading
from the same light) drawn under the cells, the shadows are contact shadows on it
(:func:`.scene.contact_shadows`) and the cells that a bead or a fibre hides are left out
(:func:`.scene.hidden_by_substrate`); the top view then shows the substrate on the dark
background.  The plane is drawn as before.
"""

from __future__ import annotations

import numpy as np

from .annotate import Annotations, draw_annotations
from .scene import (COLORS, Camera, Scene, capsule_mesh, contact_shadows, hidden_by_substrate,
                    nice_number, stadium, substrate_quads)

__all__ = ["render_matplotlib", "tessellation"]

#: Width of a facet on screen [px] and the most quads a frame may hold.
FACET_PX = 2.5
MAX_QUADS = 150_000


def _fit_view(ax, screen: np.ndarray, aspect: float) -> None:
    """Axis limits holding the projected points ``screen`` (K, 2) with a 4 % margin, widened
    to the image's ``aspect`` (width / height)."""
    lo, hi = screen.min(axis=0), screen.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * 1.04
    if half[0] / half[1] < aspect:
        half[0] = half[1] * aspect
    else:
        half[1] = half[0] / aspect
    ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
    ax.set_ylim(mid[1] - half[1], mid[1] + half[1])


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


def _draw_substrate(ax, scene: Scene, camera: Camera, light: np.ndarray, rgb) -> None:
    """The curved substrate's visible quads, Lambert shaded, far to near (zorder 0)."""
    from matplotlib.collections import PolyCollection

    quads, normal = substrate_quads(scene, camera)
    if not len(quads):
        return
    shade = np.clip(normal @ light, 0.0, None)[:, None]
    colour = np.clip(np.asarray(rgb)[None, :] * (0.38 + 0.72 * shade), 0.0, 1.0)
    screen, depth = camera.project(quads)
    order = np.argsort(-depth.mean(axis=1), kind="stable")
    ax.add_collection(PolyCollection(list(screen[order]), facecolors=colour[order],
                                     edgecolors=colour[order], linewidths=0.3,
                                     antialiaseds=True, zorder=0))


def tessellation(radius_px: float, n_cells: int, facet_px: float = FACET_PX,
                 max_quads: int = MAX_QUADS) -> tuple[int, int]:
    """``(n_around, n_cap)`` for capsules whose radius is ``radius_px`` pixels on screen:
    facets about ``facet_px`` wide around the axis (``n_around = 2 pi r / facet_px``,
    a multiple of 4, 8 to 256) and as fine over the caps (``n_cap = n_around / 4``
    rings per quarter circle), coarsened until ``n_cells`` capsules hold at most
    ``max_quads`` quads."""
    n_around = int(np.clip(4 * np.ceil(2.0 * np.pi * max(radius_px, 0.0) / facet_px / 4.0),
                           8, 256))
    while n_around > 8 and n_cells * n_around * (n_around // 2 + 1) > max_quads:
        n_around -= 4
    return n_around, max(2, n_around // 4)


def _without(scene: Scene, shown: np.ndarray) -> Scene:
    """``scene`` with only the cells ``shown`` and the forces between them."""
    index = np.full(len(shown), -1)
    index[shown] = np.arange(int(shown.sum()))
    pairs, force, attractive = scene.pairs, scene.force, scene.attractive
    if pairs is not None and force is not None:
        keep = shown[pairs[:, 0]] & shown[pairs[:, 1]]
        pairs, force = index[pairs[keep]], force[keep]
        if attractive is not None and len(attractive) == len(keep):
            attractive = attractive[keep]
    return Scene(scene.position[shown], scene.director[shown], scene.length[shown],
                 scene.radius, scene.time, pairs, force, scene.label, scene.force_label,
                 attractive, scene.substrate)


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
    from matplotlib.patches import Polygon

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
    curved = scene.substrate.curved
    caption_text = scene.caption()     # every cell, drawn or hidden behind the substrate
    if curved and scene.n_cells:
        shown = ~hidden_by_substrate(scene.substrate, scene.position, camera)
        if not shown.all():
            scene = _without(scene, shown)

    # --- framing and the surface ------------------------------------------------------
    if top:
        cx, cy = camera.centre
        hy = camera.half_width
        hx = hy * aspect
        if hx < camera.half_width:
            hx, hy = camera.half_width, camera.half_width / aspect
        ax.set_xlim(cx - hx, cx + hx)
        ax.set_ylim(cy - hy, cy + hy)
        back = COLORS["background"] if curved else surface_rgb
        ax.set_facecolor(back)
        fig.set_facecolor(back)
        if curved:
            _draw_substrate(ax, scene, camera, light, surface_rgb)
    elif curved:
        fig.set_facecolor(COLORS["background"])
        ax.set_facecolor(COLORS["background"])
        _fit_view(ax, camera.project(scene.rim_points(camera.half_width))[0], aspect)
        _draw_substrate(ax, scene, camera, light, surface_rgb)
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
        _fit_view(ax, camera.project(np.concatenate([rim, top_rim]))[0], aspect)
        dist = float(np.linalg.norm(np.subtract(camera.eye, camera.target)))
        ang = np.linspace(0.0, 2.0 * np.pi, 160, endpoint=False)
        disk = np.column_stack([c[0] + 10.0 * r * np.cos(ang), c[1] + 10.0 * r * np.sin(ang),
                                np.zeros_like(ang)])
        disk = _clip_near(disk, camera, 0.02 * dist)
        ground, _ = camera.project(disk)
        ax.add_patch(Polygon(ground, closed=True, facecolor=surface_rgb, edgecolor="none",
                             zorder=0))

    n = scene.n_cells
    x0, x1 = ax.get_xlim()
    px_per_unit = width / (x1 - x0)          # pixels per µm (top) or per screen unit
    if top:
        px_per_um = px_per_unit
        nearest = 1.0
    else:
        # The scale at the colony centre's depth; cells nearer the camera look larger.
        _, d_centre = camera.project(np.array([camera.centre[0], camera.centre[1], 0.0]))
        px_per_um = px_per_unit / max(float(d_centre), 1e-9)
        nearest = (float(camera.project(scene.position)[1].min()) if n else 1.0)
    r_px = R * px_per_unit / (1.0 if top else max(nearest, 1e-9))
    around, cap = tessellation(r_px, n)
    # --- shadows -------------------------------------------------------------------------
    if n and curved:
        shadow = contact_shadows(scene, 1.05, k=max(8, around // 2))
        mid = shadow.mean(axis=1)
        seen = np.sum(scene.substrate.normal(mid) * camera.towards_camera(mid), axis=1) > 0
        shadow = camera.project(shadow[seen])[0]
        ax.add_collection(PolyCollection(list(shadow), facecolors=(0.0, 0.0, 0.0, 0.28),
                                         edgecolors="none", zorder=1))
    elif n:
        half = 0.5 * scene.length[:, None] * scene.director
        ends = [scene.position - half, scene.position + half]
        feet = [e[:, :2] - (e[:, 2:3] / light[2]) * light[None, :2] for e in ends]
        shadow = stadium(feet[0], feet[1], 1.05 * R, k=max(8, around // 2))
        if not top:
            shadow = camera.project(np.concatenate([shadow, np.zeros(shadow.shape[:2] + (1,))],
                                                   axis=-1))[0]
        ax.add_collection(PolyCollection(list(shadow), facecolors=(0.0, 0.0, 0.0, 0.28),
                                         edgecolors="none", zorder=1))

    # --- cells ---------------------------------------------------------------------------
    if n:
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
        face = scene.force_colors()
        edge = np.tile((0.35, 0.27, 0.0, 0.6), (len(face), 1))
        if scene.attractive is not None and len(scene.attractive) == len(face):
            edge[scene.attractive] = (0.05, 0.35, 0.12, 0.6)
            top_last = np.argsort(scene.attractive, kind="stable")  # adhesive bands on top
            bands, face, edge = bands[top_last], face[top_last], edge[top_last]
        ax.add_collection(PolyCollection(list(bands), facecolors=face,
                                         edgecolors=edge, linewidths=0.3,
                                         alpha=0.95, zorder=3))
    else:
        scale = force_width

    # --- annotations -----------------------------------------------------------------------
    forces_drawn = drawn_forces and scale is not None
    draw_annotations(fig, Annotations(
        width, height, caption=caption_text if caption else "", legend=legend,
        scale_bar=scale_bar, px_per_um=px_per_um, perspective=not top,
        force_px_per_pn=(scale * px_per_um) if forces_drawn else None,
        force_ref=(force_ref if force_ref is not None else
                   force_reference(scene.force)) if forces_drawn else 0.0,
        force_label=scene.force_label, adhesive=scene.has_adhesive_forces, curved=curved))
    canvas.draw()
    image = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    return image
