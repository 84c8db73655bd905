"""The 2D annotations of a render, the same for both renderers: caption, colour legend,
length scale bar and force key, drawn with matplotlib in pixel coordinates over the image.

The scale bar is a screen-space bar whose length is a round number of µm at
``px_per_um`` pixels per µm: exact everywhere in the orthographic top view; in a
perspective view it holds at the depth of the colony centre (nearer cells look larger,
farther ones smaller), and a note under the bar says so.  With contact forces drawn, a
separate force key shows the band width of a round reference force (the bands are
``force_width`` µm per pN wide, converted to pixels the same way).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..params import VERTICAL_NZ
from .scene import ADHESIVE_FORCE_LABEL, COLORS, nice_number

__all__ = ["Annotations", "draw_annotations", "legend_entries"]

#: The legend's text: |n_z| as the paper writes it.
HORIZONTAL_LABEL = f"horizontal  |n$_z$| < {VERTICAL_NZ:g}"
VERTICAL_LABEL = f"vertical  |n$_z$| > {VERTICAL_NZ:g}"
#: On a curved substrate: relative to the local surface normal nu.
HORIZONTAL_LABEL_CURVED = rf"horizontal  |n$\cdot\nu$| < {VERTICAL_NZ:g}"
VERTICAL_LABEL_CURVED = rf"vertical  |n$\cdot\nu$| > {VERTICAL_NZ:g}"


@dataclass
class Annotations:
    """What to draw over an image of ``width`` x ``height`` pixels.

    ``px_per_um``: image scale for the scale bar (at the colony centre's depth in a
    perspective view, ``perspective`` True); ``force_px_per_pn``: width of a force band
    per pN in pixels (None without forces); ``force_ref`` [pN]: the key's force;
    ``force_label``: what the forces are (``contact force``, or for imported data
    ``model contact force, from overlaps``); ``adhesive``: some drawn forces are
    attractive (cell-cell adhesion): the legend gets an entry in their colour; ``curved``:
    the cells lie on a curved substrate (the legend names ``|n . nu|``).
    """

    width: int
    height: int
    caption: str = ""
    legend: bool = True
    scale_bar: bool = True
    px_per_um: float | None = None
    perspective: bool = False
    force_px_per_pn: float | None = None
    force_ref: float = 0.0
    force_label: str = "contact force"
    adhesive: bool = False
    curved: bool = False

    @property
    def font(self) -> float:
        """Font size [pt] at 100 dpi: 1.6 % of the image height, at least 8 pt."""
        return max(8.0, 0.016 * self.height)


def legend_entries(forces: bool, force_label: str = "contact force", adhesive: bool = False,
                   curved: bool = False):
    """(label, colour) of the legend's entries; ``adhesive``: some drawn pair forces are
    attractive (cell-cell adhesion), which get their own entry and colour; ``curved``:
    verticality relative to the local normal of a curved substrate."""
    labels = (HORIZONTAL_LABEL_CURVED, VERTICAL_LABEL_CURVED) if curved else \
        (HORIZONTAL_LABEL, VERTICAL_LABEL)
    entries = [(labels[0], COLORS["horizontal"]), (labels[1], COLORS["vertical"])]
    if forces:
        label = force_label
        if adhesive and force_label == "contact force":
            label = "repulsive contact force"
        entries.append((label, COLORS["force"]))
        if adhesive:
            entries.append((ADHESIVE_FORCE_LABEL, COLORS["adhesion"]))
    return entries


def draw_annotations(fig, notes: Annotations) -> None:
    """Draw ``notes`` on ``fig`` (of ``notes.width`` x ``notes.height`` pixels at 100 dpi)
    in a transparent axes spanning the figure, pixel coordinates from the lower left."""
    from matplotlib.patches import Patch, Rectangle

    W, H = notes.width, notes.height
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0), zorder=10)
    ax.set_xlim(0, W)
    ax.set_ylim(0, H)
    ax.set_axis_off()
    ax.patch.set_alpha(0.0)
    font = notes.font
    px_per_pt = fig.dpi / 72.0
    text_kw = dict(color=COLORS["text"], zorder=12)
    # Dark outline under white text: legible on the brown surface and on the cells.
    from matplotlib import patheffects

    halo = [patheffects.withStroke(linewidth=max(1.5, 0.18 * font), foreground=(0, 0, 0, 0.6))]
    if notes.caption:
        ax.text(0.02 * W, 0.975 * H, notes.caption, ha="left", va="top", fontsize=font,
                path_effects=halo, linespacing=1.35, **text_kw)
    if notes.legend:
        forces = notes.force_px_per_pn is not None
        handles = [Patch(facecolor=c, edgecolor="none", label=t)
                   for t, c in legend_entries(forces, notes.force_label, notes.adhesive,
                                              notes.curved)]
        leg = ax.legend(handles=handles, loc="lower left", fontsize=0.85 * font, frameon=True,
                        framealpha=0.6, facecolor="black", edgecolor="none",
                        labelcolor=COLORS["text"], borderaxespad=0.6)
        leg.set_zorder(12)
    if not (notes.scale_bar and notes.px_per_um and notes.px_per_um > 0):
        return
    right, bottom = 0.95 * W, 0.06 * H
    length = nice_number(0.18 * W / notes.px_per_um, "below")
    bar = length * notes.px_per_um
    thick = max(3.0, 0.008 * H)
    ax.add_patch(Rectangle((right - bar, bottom), bar, thick, facecolor="white",
                           edgecolor=(0, 0, 0, 0.5), linewidth=0.6, zorder=11))
    mid = right - 0.5 * bar
    ax.text(mid, bottom + thick + 0.3 * font * px_per_pt, f"{length:g} µm", ha="center",
            va="bottom", fontsize=font, path_effects=halo, **text_kw)
    if notes.perspective:
        ax.text(right, bottom - 0.4 * font * px_per_pt, "scale bar: at the depth of the "
                "colony centre", ha="right", va="top", fontsize=0.7 * font, path_effects=halo,
                **text_kw)
    if notes.force_px_per_pn and notes.force_ref:
        band = notes.force_ref * notes.force_px_per_pn
        key_len = 3.0 * font * px_per_pt
        y = bottom + thick + 2.6 * font * px_per_pt
        ax.add_patch(Rectangle((right - key_len, y), key_len, band, facecolor=COLORS["force"],
                               edgecolor=(0.35, 0.27, 0.0, 0.8), linewidth=0.5, zorder=11))
        ax.text(right - key_len - 0.5 * font * px_per_pt, y + 0.5 * band,
                f"{notes.force_ref:g} pN", ha="right", va="center", fontsize=0.85 * font,
                path_effects=halo, **text_kw)
