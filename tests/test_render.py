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
