"""Renders: made offscreen, non-trivial (both colours on a mixed frame), forces from the
engine's kernels; movies; the geometry behind them."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from verticalization import preset
from verticalization.abm.simulation import Simulation
from verticalization.cli.main import cli
from verticalization.io import Trajectory, TrajectoryWriter
from verticalization.viz import Camera, Scene, pair_forces, render_frame, render_scene
from verticalization.viz.scene import capsule_mesh, nice_number, stadium


@pytest.fixture(scope="module")
def mixed_run(tmp_path_factory):
    """A run whose last frame has horizontal and vertical cells (l0 = 2 µm, 4 h)."""
    path = tmp_path_factory.mktemp("render") / "run.h5"
    sim = Simulation(preset("paper", l0=2.0), seed=2)
    with TrajectoryWriter(path, sim.params, 2) as w:
        sim.run(4 * 3600.0, frame_interval=3600.0, writer=w, progress=False)
    with Trajectory(path) as traj:
        nz = np.abs(traj.frame(-1)["director"][:, 2])
        assert (nz > 0.5).sum() >= 2 and (nz < 0.5).sum() >= 10
    return path


def colour_fractions(image: np.ndarray) -> dict[str, float]:
    rgb = image.astype(float)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    masks = {
        "red": (r > 90) & (r > 1.8 * g) & (r > 1.8 * b),
        "blue": (b > 80) & (b > 1.3 * r) & (b > 1.2 * g),
        "yellow": (r > 190) & (g > 150) & (b < 110),
        "brown": (np.abs(r - 128) < 25) & (np.abs(g - 84) < 25) & (np.abs(b - 48) < 25),
    }
    return {k: float(v.mean()) for k, v in masks.items()}


def test_pair_forces_are_the_engines_contact_forces(mixed_run):
    """Summing the recomputed pair forces per cell gives the stored diagnostics."""
    with Trajectory(mixed_run) as traj:
        cells, params = traj.frame(-1), traj.params
    pairs, f = pair_forces(cells, params, vectors=True)
    n = len(cells["id"])
    assert len(pairs) > n / 2
    net, inplane, count = np.zeros((n, 3)), np.zeros(n), np.zeros(n, int)
    for (i, j), fi in zip(pairs, f):
        net[i] += fi
        net[j] -= fi
        inplane[i] += np.hypot(fi[0], fi[1])
        inplane[j] += np.hypot(fi[0], fi[1])
        count[i] += 1
        count[j] += 1
    np.testing.assert_array_equal(count, cells["n_contacts"])
    np.testing.assert_allclose(inplane, cells["force_inplane_sum"], rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(net, cells["contact_force"], rtol=1e-9, atol=1e-8)
    _, magnitude = pair_forces(cells, params)
    np.testing.assert_allclose(magnitude, np.linalg.norm(f, axis=1))


@pytest.mark.parametrize("view", ["top", "perspective"])
def test_matplotlib_render_shows_both_classes(mixed_run, view):
    # No legend: its colour patches would make any image look "mixed".
    image = render_frame(mixed_run, frame=-1, view=view, size=(480, 400), legend=False)
    assert image.shape == (400, 480, 3) and image.dtype == np.uint8
    frac = colour_fractions(image)
    assert frac["red"] > 0.002 and frac["blue"] > 0.02, frac
    assert frac["brown"] > 0.2, frac
    assert frac["yellow"] == 0.0
    assert image.std() > 20


def test_forces_are_drawn_yellow(mixed_run):
    image = render_frame(mixed_run, frame=-1, view="perspective", forces=True, size=(480, 400),
                         legend=False)
    assert colour_fractions(image)["yellow"] > 0.002


def test_a_horizontal_frame_has_no_red(mixed_run):
    image = render_frame(mixed_run, frame=0, view="top", size=(300, 300), legend=False)
    frac = colour_fractions(image)
    assert frac["blue"] > 0.005 and frac["red"] == 0.0, frac


def test_render_command_writes_a_png(mixed_run, tmp_path):
    out = tmp_path / "frame.png"
    args = ["render", str(mixed_run), "--frame", "-1", "--view", "top", "--forces",
            "--size", "400x300", "--no-legend", "--out", str(out)]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    with Image.open(out) as im:
        assert im.size == (400, 300) and im.format == "PNG"
        frac = colour_fractions(np.asarray(im.convert("RGB")))
    assert frac["red"] > 0.001 and frac["blue"] > 0.01 and frac["yellow"] > 0.001
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 2 and "already exists" in result.stderr
    assert CliRunner().invoke(cli, args + ["--overwrite", "--no-scale-bar",
                                           "--no-caption"]).exit_code == 0


def test_pyvista_render_shows_both_classes(mixed_run):
    pytest.importorskip("pyvista")
    for view in ("perspective", "top"):
        image = render_frame(mixed_run, frame=-1, view=view, forces=True, backend="pyvista",
                             size=(400, 320), legend=False)
        assert image.shape == (320, 400, 3)
        frac = colour_fractions(image)
        assert frac["red"] > 0.002 and frac["blue"] > 0.02 and frac["yellow"] > 0.001, frac


def test_gif_movie_with_a_fixed_camera(mixed_run, tmp_path):
    out = tmp_path / "growth.gif"
    result = CliRunner().invoke(cli, ["movie", str(mixed_run), "--out", str(out), "--size",
                                      "160x160", "--frames", "-3:", "--forces", "--quiet"])
    assert result.exit_code == 0, result.output
    with Image.open(out) as im:
        assert im.n_frames == 3 and im.size == (160, 160)


def test_mp4_movie(mixed_run, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    iio = pytest.importorskip("imageio.v3")
    out = tmp_path / "growth.mp4"
    result = CliRunner().invoke(cli, ["movie", str(mixed_run), "--out", str(out), "--size",
                                      "192x160", "--view", "perspective", "--quiet"])
    assert result.exit_code == 0, result.output
    frames = iio.imread(out, index=None)
    assert frames.shape[0] == 5 and frames.shape[1:3] == (160, 192)


def test_movie_without_ffmpeg_says_what_to_install(mixed_run, tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails
    result = CliRunner().invoke(cli, ["movie", str(mixed_run), "--out",
                                      str(tmp_path / "m.mp4")])
    assert result.exit_code == 2
    assert "verticalization[render]" in result.stderr
    assert not (tmp_path / "m.mp4").exists()


# --- geometry ------------------------------------------------------------------------------
def test_capsule_mesh_lies_on_the_spherocylinder():
    rng = np.random.default_rng(0)
    n = 7
    pos = rng.normal(size=(n, 3))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    length = rng.uniform(0.5, 3.0, n)
    R = 0.8
    verts, normals, faces = capsule_mesh(pos, d, length, R, 12, 4)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=-1), 1.0)
    # Every vertex is at distance R from the centre-line segment, along its normal.
    s = np.clip(np.einsum("nvk,nk->nv", verts - pos[:, None], d), -length[:, None] / 2,
                length[:, None] / 2)
    closest = pos[:, None] + s[..., None] * d[:, None]
    np.testing.assert_allclose(np.linalg.norm(verts - closest, axis=-1), R, rtol=1e-12)
    np.testing.assert_allclose(verts - closest, R * normals, atol=1e-12)
    assert faces.min() == 0 and faces.max() == verts.shape[1] - 1


def test_camera_and_helpers():
    scene = Scene([[0.0, 0.0, 0.77], [3.0, 0.0, 0.77]], [[1, 0, 0], [0, 0, 1]], [2.0, 2.0], 0.8)
    assert scene.vertical.tolist() == [False, True]
    top = Camera.frame(scene, "top")
    screen, depth = top.project(np.array([[1.0, 2.0, 3.0]]))
    np.testing.assert_allclose(screen, [[1.0, 2.0]])
    persp = Camera.frame(scene, "perspective")
    screen, depth = persp.project(np.array(persp.target)[None])
    np.testing.assert_allclose(screen, 0.0, atol=1e-12)
    assert depth[0] > 0
    assert nice_number(0.7) == 0.5 and nice_number(2.6) == 3.0 and nice_number(7.0, "below") == 5
    poly = stadium([[0.0, 0.0]], [[2.0, 0.0]], 1.0, k=16)[0]
    assert poly[:, 0].min() == pytest.approx(-1.0) and poly[:, 0].max() == pytest.approx(3.0)
    assert np.abs(poly[:, 1]).max() == pytest.approx(1.0)
    image = render_scene(scene, view="top", size=(200, 200), legend=False)
    frac = colour_fractions(image)
    assert frac["red"] > 0 and frac["blue"] > 0


# --- issue 13: faceting, annotations, pyvista, imported data ----------------------------

def _founder_scene():
    return Scene(np.array([[0.0, 0.0, 0.8]]), np.array([[1.0, 0.0, 0.0]]), np.array([2.0]), 0.8)


def test_tessellation_follows_the_size_on_screen():
    from verticalization.viz.mpl import FACET_PX, MAX_QUADS, tessellation

    sizes = [2.0, 10.0, 40.0, 150.0]
    arounds = [tessellation(r, 1)[0] for r in sizes]
    assert arounds == sorted(arounds) and arounds[0] == 8 and arounds[-1] >= 200
    for r, n in zip(sizes[1:3], arounds[1:3]):
        assert 2 * np.pi * r / n <= FACET_PX * 1.01          # facets at most FACET_PX wide
    assert arounds[-1] == 256                                # the cap on one cell
    n_around, n_cap = tessellation(30.0, 2000)               # many cells: the budget holds
    assert 2000 * n_around * (2 * n_cap + 1) <= MAX_QUADS * 1.05


def test_a_founder_cell_is_smooth_not_faceted():
    """Across the founder cell (filling a third of a 1000 px image) the shading changes
    by a few levels from pixel to pixel; the old fixed 40 x 10 mesh made 16-24 level
    steps at every facet edge (docs/img/render_founder_*.png)."""
    scene = _founder_scene()
    image = render_scene(scene, size=(1000, 1000), legend=False, caption=False,
                         scale_bar=False).astype(float)
    col = image[:, 500, :]
    blue = np.flatnonzero((col[:, 2] > 1.3 * col[:, 0]) & (col[:, 2] > 60))
    assert len(blue) > 250
    steps = np.abs(np.diff(col[blue[5]:blue[-5]], axis=0)).max(axis=1)
    assert steps.max() <= 8 and np.percentile(steps, 99) <= 5, steps.max()


def test_annotations_centre_the_label_and_key_the_force_separately():
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    from verticalization.viz.annotate import Annotations, draw_annotations

    fig = Figure(figsize=(8, 6), dpi=100)
    draw_annotations(fig, Annotations(800, 600, caption="t = 1 h", px_per_um=20.0,
                                      perspective=True, force_px_per_pn=0.05, force_ref=100.0))
    ax = fig.axes[-1]
    texts = {t.get_text(): t for t in ax.texts}
    bars = [p for p in ax.patches if isinstance(p, Rectangle)]
    white = [p for p in bars if tuple(p.get_facecolor()[:3]) == (1.0, 1.0, 1.0)]
    assert len(white) == 1
    bar = white[0]
    label = texts["5 µm"]                                    # 0.18 * 800 / 20 = 7.2 -> 5
    assert bar.get_width() == pytest.approx(5 * 20.0)
    assert label.get_position()[0] == pytest.approx(bar.get_x() + 0.5 * bar.get_width())
    assert label.get_ha() == "center"
    assert "100 pN" in texts and not any("/" in t for t in texts)   # a key of its own
    key = [p for p in bars if p is not bar][0]
    assert key.get_height() == pytest.approx(100.0 * 0.05)      # the band width of 100 pN
    assert "scale bar: at the depth of the colony centre" in texts
    legend = ax.get_legend()
    assert [t.get_text() for t in legend.get_texts()][0] == "horizontal  |n$_z$| < 0.5"
    from matplotlib.colors import to_rgb

    assert all(to_rgb(t.get_color()) == (1.0, 1.0, 1.0) for t in legend.get_texts())
    top = Figure(figsize=(8, 6), dpi=100)
    draw_annotations(top, Annotations(800, 600, px_per_um=20.0))
    assert not any("depth" in t.get_text() for t in top.axes[-1].texts)


def test_imported_frames_are_labelled_and_their_forces_named(mixed_run, tmp_path):
    from verticalization.io.formats import export, import_csv
    from verticalization.viz.scene import IMPORTED_FORCE_LABEL

    csv = export(mixed_run, tmp_path / "cells.csv", frames=[-1])
    imported = import_csv(csv, tmp_path / "imported.h5")
    with Trajectory(imported) as traj:
        scene = Scene.from_trajectory(traj, -1, forces=True)
    assert scene.caption().splitlines()[1] == f"imported from {csv} (segmentation CSV)"
    assert scene.force_label == IMPORTED_FORCE_LABEL
    with Trajectory(mixed_run) as traj:
        own = Scene.from_trajectory(traj, -1, forces=True)
    assert len(own.caption().splitlines()) == 1 and own.force_label == "contact force"


def test_pyvista_forces_leave_no_white_border_and_cells_cast_shadows(mixed_run):
    pytest.importorskip("pyvista")
    image = render_frame(mixed_run, frame=-1, view="top", forces=True, backend="pyvista",
                         size=(300, 300), legend=False, caption=False, scale_bar=False)
    border = np.concatenate([image[0], image[-1], image[:, 0], image[:, -1]]).astype(int)
    assert np.all(border.min(axis=1) < 200), "a white frame around the image"
    # A shadow: one lone cell, lit from the upper left, darkens the surface below right.
    scene = _founder_scene()
    camera = Camera.frame(scene, "top")
    lit = render_scene(scene, camera, backend="pyvista", size=(300, 300), legend=False,
                       caption=False, scale_bar=False).astype(float)
    from verticalization.viz.pv import SHADOW_ALPHA

    surface = lit[10, 10].sum()
    row = lit[150 + 55, :, :].sum(axis=1)           # just below the cell's lower edge
    assert row.min() < (1 - 0.7 * SHADOW_ALPHA) * surface


def test_pyvista_without_a_display_prints_no_x_warning(mixed_run, tmp_path):
    pytest.importorskip("pyvista")
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY",
                                                             "VTK_DEFAULT_OPENGL_WINDOW")}
    code = ("from verticalization.viz import render_frame; import sys; "
            f"render_frame({str(mixed_run)!r}, backend='pyvista', size=(64, 64))")
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "bad X server" not in done.stderr and "WARN" not in done.stderr, done.stderr


# --- curved substrates (planted colonies of tests/test_substrate_analysis.py) ---------------
def _planted_trajectory(tmp_path, sub, name):
    from test_substrate_analysis import planted_colony, write_planted

    return write_planted(tmp_path / f"{name}.h5", sub, planted_colony(sub, r1=4, r2=9,
                                                                       density=0.55))


def test_curved_scene_is_vertical_relative_to_the_local_normal():
    from test_substrate_analysis import R, ring

    from verticalization.substrate import Substrate, from_local, lab_point

    sub = Substrate("sphere", 10.0, "outside")
    phi = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
    pos = lab_point(sub, np.column_stack([8 * np.cos(phi), 8 * np.sin(phi), np.full(8, R)]))
    radial = from_local(sub, pos, np.column_stack([np.cos(phi), np.sin(phi), np.zeros(8)]))
    length = np.full(8, 2.0)
    assert Scene(pos, radial, length, R).vertical.all()          # |n_z| = sin 0.8 in the lab
    assert not Scene(pos, radial, length, R, substrate=sub).vertical.any()
    core = ring(sub, 6, 6.0, 1.0)                                # along nu: vertical
    assert Scene(core["position"], core["director"], core["length"], R,
                 substrate=sub).vertical.all()
    with pytest.raises(Exception, match="substrate="):
        Scene(pos, radial, length, R, substrate="sphere")


def test_the_body_of_a_bead_hides_the_cells_behind_it():
    from verticalization.substrate import Substrate
    from verticalization.viz.scene import hidden_by_substrate

    bead = Substrate("sphere", 5.0, "outside")
    top = Camera("top", (0.0, 0.0), 10.0)
    pts = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -11.0], [6.0, 0.0, -5.0], [0.0, 0.0, -5.0]])
    np.testing.assert_array_equal(hidden_by_substrate(bead, pts, top),
                                  [False, True, False, True])
    side = Camera("perspective", (0.0, 0.0), 10.0, eye=(100.0, 0.0, -5.0),
                  target=(0.0, 0.0, -5.0))
    behind = np.array([[0.0, 0.0, 1.0], [-6.0, 0.0, -5.0], [6.0, 0.0, -5.0], [0.0, 0.0, -11.0]])
    np.testing.assert_array_equal(hidden_by_substrate(bead, behind, side),
                                  [False, True, False, False])
    assert not hidden_by_substrate(Substrate("sphere", 5.0, "inside"), pts, top).any()
    assert not hidden_by_substrate(Substrate(), pts, top).any()


@pytest.mark.parametrize("view", ["top", "perspective"])
def test_a_planted_sphere_colony_renders_with_its_substrate(tmp_path, view):
    from verticalization.substrate import Substrate

    sphere = _planted_trajectory(tmp_path, Substrate("sphere", 12.0, "outside"), "sphere")
    plane = _planted_trajectory(tmp_path, Substrate(), "plane")
    out = tmp_path / f"sphere_{view}.png"
    image = render_frame(sphere, view=view, size=(420, 340), legend=False, out=out)
    with Image.open(out) as im:
        assert im.size == (420, 340) and im.format == "PNG"
    flat = render_frame(plane, view=view, size=(420, 340), legend=False)
    frac, frac_flat = colour_fractions(image), colour_fractions(flat)
    assert frac["red"] > 0.01 and frac["blue"] > 0.05, frac
    # the plane fills the background with the surface; a bead leaves the dark background
    # around it and draws its shaded surface (shades of brown darker than the plane's)
    dark = np.all(np.abs(image.astype(int) - [28, 28, 31]) < 8, axis=-1).mean()
    dark_flat = np.all(np.abs(flat.astype(int) - [28, 28, 31]) < 8, axis=-1).mean()
    assert dark > dark_flat + 0.02, (dark, dark_flat)
    assert np.abs(image.astype(int) - flat.astype(int)).mean() > 5
    brownish = (image[..., 0] > image[..., 1]) & (image[..., 1] > image[..., 2]) & \
        (image[..., 0] > 40)
    assert brownish.mean() > 0.05


@pytest.mark.parametrize("kind,side", [("sphere", "inside"), ("cylinder", "outside"),
                                       ("cylinder", "inside")])
def test_other_curved_substrates_render(tmp_path, kind, side):
    from verticalization.substrate import Substrate

    path = _planted_trajectory(tmp_path, Substrate(kind, 10.0, side), f"{kind}_{side}")
    for view in ("top", "perspective"):
        frac = colour_fractions(render_frame(path, view=view, size=(320, 260), legend=False))
        assert frac["red"] > 0.01 and frac["blue"] > 0.05, (view, frac)


def test_pyvista_draws_a_curved_substrate(tmp_path):
    pytest.importorskip("pyvista")
    from verticalization.substrate import Substrate

    path = _planted_trajectory(tmp_path, Substrate("sphere", 12.0, "outside"), "sphere")
    image = render_frame(path, view="perspective", backend="pyvista", size=(360, 300),
                         legend=False)
    frac = colour_fractions(image)
    assert frac["red"] > 0.01 and frac["blue"] > 0.05, frac
    dark = np.all(np.abs(image.astype(int) - [28, 28, 31]) < 8, axis=-1).mean()
    assert dark > 0.05
