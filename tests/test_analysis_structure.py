"""The 3D shape analyses: column intervals, union volume, layers, heights, P(n_z) profiles."""

import math

import numpy as np
import pytest

from verticalization.analysis.data import RunData
from verticalization.analysis.structure import (ColonyStructure, OrientationProfile,
                                                column_intervals, columns, frame_structure,
                                                union_volume)
from verticalization.errors import ConfigError

R = 0.8


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _pile(rng, m, half_width, z_top):
    """m random cells: centres in a box, random directions, cylinder lengths 0.5-2.5 µm."""
    pos = np.column_stack([rng.uniform(-half_width, half_width, m),
                           rng.uniform(-half_width, half_width, m), rng.uniform(0.8, z_top, m)])
    dirn = np.array([_unit(v) for v in rng.normal(size=(m, 3))])
    return pos, dirn, rng.uniform(0.5, 2.5, m)


def _inside(points, c, n, l):
    """Brute force: distance of each point to the segment is at most R."""
    a = c - 0.5 * l * n
    s = np.clip((points - a) @ n, 0.0, l)
    return np.linalg.norm(points - (a + s[:, None] * n), axis=1) <= R


@pytest.mark.parametrize("director", [[1, 0, 0], [0.6, 0.0, 0.8], [0, 0, 1],
                                      [0.3, -0.5, 0.2], [1, 1e-16, 1e-16]])
def test_column_interval_matches_a_dense_scan_of_the_line(director):
    rng = np.random.default_rng(4)
    n = _unit(director)
    c = np.array([0.3, -0.2, 1.5])
    l = 2.1
    zs = np.linspace(-4, 7, 22001)
    for _ in range(60):
        x, y = rng.uniform(-2.5, 2.5, 2)
        lo, hi, hit = column_intervals(x, y, c, n, l, R)
        pts = np.column_stack([np.full_like(zs, x), np.full_like(zs, y), zs])
        inside = _inside(pts, c, n, l)
        assert bool(hit) == inside.any()
        if inside.any():
            dz = zs[1] - zs[0]
            assert abs(lo - zs[inside].min()) <= dz + 1e-12
            assert abs(hi - zs[inside].max()) <= dz + 1e-12
            # one interval: the capsule is convex
            assert inside[np.searchsorted(zs, lo):np.searchsorted(zs, hi)].all() or \
                hi - lo < 2 * dz


@pytest.mark.parametrize("director", [[1, 0, 0], [0.6, 0.0, 0.8], [0, 0, 1], [0.3, 0.5, 0.1]])
def test_union_volume_of_one_capsule_converges_to_its_closed_form(director):
    l = 2.0
    exact = math.pi * R**2 * l + 4.0 / 3.0 * math.pi * R**3
    rng = np.random.default_rng(2)
    rms = []
    for h in (R / 2, R / 4, R / 8, R / 16):
        errs = [union_volume([[*rng.uniform(0, 1, 2), 1.0]], [_unit(director)], [l], R, h)
                / exact - 1.0 for _ in range(30)]
        rms.append(math.sqrt(np.mean(np.square(errs))))
        # the lattice error of a cell is as likely up as down: its mean is small
        assert abs(np.mean(errs)) < 3 * rms[-1] / math.sqrt(30) + 1e-3
    assert rms[-1] < 3e-3
    assert rms[0] > rms[1] > rms[2] > rms[3]


def test_union_counts_an_overlap_once_two_spheres_lens():
    # two spheres (l = 0) with centres d apart: V = 2 (4/3 π R³) - lens
    d = 0.9
    lens = math.pi * (4 * R + d) * (2 * R - d) ** 2 / 12.0
    exact = 2 * 4.0 / 3.0 * math.pi * R**3 - lens
    pos = [[0, 0, 1.0], [d, 0, 1.0]]
    v = union_volume(pos, [[1, 0, 0], [1, 0, 0]], [0.0, 0.0], R, 0.02)
    assert v == pytest.approx(exact, rel=2e-3)
    # fully separated spheres add
    far = union_volume([[0, 0, 1.0], [5, 0, 1.0]], [[1, 0, 0]] * 2, [0.0, 0.0], R, 0.02)
    assert far == pytest.approx(2 * 4.0 / 3.0 * math.pi * R**3, rel=2e-3)


def test_union_volume_agrees_with_monte_carlo_for_a_random_pile():
    rng = np.random.default_rng(11)
    m = 12
    pos, dirn, ln = _pile(rng, m, 2.0, 3.0)
    v = union_volume(pos, dirn, ln, R, 0.05)
    lo = np.array([-4.5, -4.5, -1.5])
    hi = np.array([4.5, 4.5, 5.5])
    pts = rng.uniform(lo, hi, size=(400_000, 3))
    inside = np.zeros(len(pts), bool)
    for i in range(m):
        inside |= _inside(pts, pos[i], dirn[i], ln[i])
    p = inside.mean()
    box = np.prod(hi - lo)
    mc, se = p * box, math.sqrt(p * (1 - p) / len(pts)) * box
    assert abs(v - mc) < 4 * se + 0.003 * mc
    assert v < (math.pi * R**2 * ln + 4 / 3 * math.pi * R**3).sum()


def test_layers_heights_and_counts_of_a_planted_stack():
    # three horizontal cells stacked straight up, a fourth beside them on the surface
    pos = [[0, 0, R], [0, 0, 3 * R], [0, 0, 5 * R], [6, 0, R]]
    dirn = [[1, 0, 0]] * 4
    ln = [2.0, 2.0, 2.0, 2.0]
    cells = {"position": np.array(pos, float), "director": np.array(dirn, float),
             "length": np.array(ln)}
    f = frame_structure(cells, R, 0.05)
    top, vu, vs = f["top_height"], f["union_volume"], f["cell_volume_sum"]
    lmax, lmean, n = f["layers_max"], f["layers_mean"], f["n_cells"]
    assert top == pytest.approx(6 * R)
    assert lmax == 3
    assert 1.0 < lmean < 3.0
    assert n == 4
    one = math.pi * R**2 * 2 + 4 / 3 * math.pi * R**3
    assert vs == pytest.approx(4 * one)
    # touching (not overlapping) cells: the union is the sum
    assert vu == pytest.approx(4 * one, rel=3e-3)
    # a column through the stack's middle sees exactly the three cells, in order
    col = columns(cells["position"], cells["director"], cells["length"], R, 0.05)
    here = (col["ix"] == 0) & (col["iy"] == 0)
    assert list(col["cell"][here]) == [0, 1, 2]
    assert np.all(np.diff(col["lo"][here]) > 0)


def test_grid_does_not_depend_on_where_the_colony_sits():
    pos, dirn, ln = _pile(np.random.default_rng(5), 8, 3.0, 2.0)
    h = 0.1
    v0 = union_volume(pos, dirn, ln, R, h)
    # a shift by whole columns gives the same sum; any shift changes it only at O(h²)
    assert union_volume(pos + [3 * h, -7 * h, 0], dirn, ln, R, h) == pytest.approx(v0, rel=1e-12)
    assert union_volume(pos + [0.37 * h, 0.11 * h, 0], dirn, ln, R, h) == \
        pytest.approx(v0, rel=5e-3)
    # a shift in z changes nothing (exact in z)
    assert union_volume(pos + [0, 0, 1.3], dirn, ln, R, h) == pytest.approx(v0, rel=1e-12)
    # the chunking does not matter
    col_a = columns(pos, dirn, ln, R, h)
    col_b = columns(pos, dirn, ln, R, h, chunk=50)
    for key in ("ix", "iy", "lo", "hi", "cell"):
        np.testing.assert_array_equal(col_a[key], col_b[key])


def _run(frames, times=None):
    times = np.arange(len(frames)) * 600.0 if times is None else times
    return RunData(times, frames, R)


def _hemisphere(n_layers, seed=0):
    """Horizontal cells on a square lattice, fewer per layer going up (a mound)."""
    rng = np.random.default_rng(seed)
    pos, dirn = [], []
    for k in range(n_layers):
        half = n_layers - k
        for i in range(-half, half + 1):
            for j in range(-half, half + 1):
                pos.append([3.2 * i, 1.7 * j, R + 2 * R * k])
                a = rng.uniform(-0.05, 0.05)
                dirn.append([math.cos(a), math.sin(a), 0.0])
    m = len(pos)
    return {"position": np.array(pos), "director": np.array(dirn), "length": np.full(m, 1.5)}


def test_colony_structure_on_planted_mounds():
    small, big = _hemisphere(2), _hemisphere(4)
    s = ColonyStructure().compute(_run([small, big]))
    assert list(s.layers_max[0]) == [2, 4]
    assert s.top_height[0][1] == pytest.approx(R + 6 * R + R)
    # the union volume is at most the summed volume and close to it for touching cells
    assert np.all(s.union_volume[0] <= s.cell_volume_sum[0] * (1 + 1e-3))
    assert np.all(s.union_volume[0] > 0.95 * s.cell_volume_sum[0])
    # the paper's semi-ellipsoid height from V and R_B, by hand
    rb = s.basal_radius[0]
    np.testing.assert_allclose(s.fit_height[0], 1.5 * s.union_volume[0] / rb**2)
    np.testing.assert_allclose(s.aspect_ratio[0], s.top_height[0] / rb)
    # the taller mound has the larger aspect ratio
    assert s.aspect_ratio[0][1] > s.aspect_ratio[0][0]
    last = ColonyStructure(frames="last").compute(_run([small, big]))
    assert last.layers_max[0].tolist() == [4]


def test_orientation_profile_against_height_and_radius():
    # a flat bottom layer and an upright top layer
    pos, dirn = [], []
    for i in range(10):
        pos.append([3.0 * i, 0.0, R])
        dirn.append([1.0, 0.0, 0.0])
        pos.append([3.0 * i, 5.0, 2 * R + 1.5])
        dirn.append([0.0, 0.0, 1.0])
    cells = {"position": np.array(pos), "director": np.array(dirn), "length": np.full(20, 1.5)}
    prof = OrientationProfile(axis="height", bin_width=1.0).compute(_run([cells]))
    assert prof.n.sum() == 20
    assert prof.vertical_fraction[0] == 0.0
    k = int((2 * R + 1.5) // 1.0)
    assert prof.vertical_fraction[k] == 1.0
    assert prof.mean_nz[k] == pytest.approx(1.0)
    np.testing.assert_allclose(np.nansum(prof.density * np.diff(prof.nz_edges), axis=1)[
        prof.n > 0], 1.0)
    # against the radius only the surface cells count: the upright ones sit on z = 2R + 1.5 - 0.75
    # whose lowest point is above (1 + tol) R
    rad = OrientationProfile(axis="radius").compute(_run([cells]))
    assert rad.n.sum() == 10
    assert np.nanmax(rad.vertical_fraction) == 0.0


def test_bad_arguments_are_named():
    with pytest.raises(ConfigError, match="spacing"):
        ColonyStructure(spacing=0.0)
    with pytest.raises(ConfigError, match="frames"):
        ColonyStructure(frames="some")
    with pytest.raises(ConfigError, match="axis"):
        OrientationProfile(axis="depth")
    with pytest.raises(ConfigError, match="nz_bins"):
        OrientationProfile(nz_bins=1)


def test_results_before_compute_raise():
    from verticalization.analysis.base import NotComputedError
    with pytest.raises(NotComputedError, match="top_height"):
        ColonyStructure().top_height


def test_a_full_3d_engine_run_through_analyze(tmp_path):
    import verticalization
    from verticalization.analysis.report import analyze

    out = tmp_path / "r3d.h5"
    verticalization.run("paper-3d", t_end="3h", frame_interval="30min", seed=2, out=out,
                        record="off", progress=False).close()
    plots = tmp_path / "plots"
    rep = analyze([str(out)], plots_dir=plots)
    st = rep["structure"]
    run = RunData.from_trajectory(out)
    cells = run.frame(-1)
    top = float(np.max(cells["position"][:, 2] + 0.5 * cells["length"]
                       * np.abs(cells["director"][:, 2]) + R))
    assert st["top_height_um"][0] == pytest.approx(top)
    assert st["layers_max"][0] >= 1
    assert 0 < st["union_volume_um3"][0] <= st["cell_volume_sum_um3"][0] * 1.01
    assert (plots / "aspect_ratio.png").exists() and (plots / "orientation_height.png").exists()
    # quasi-3D runs have no structure block
    q = tmp_path / "q.h5"
    verticalization.run("paper", t_end="2h", frame_interval="30min", seed=2, out=q,
                        record="off", progress=False).close()
    assert "structure" not in analyze([str(q)])
