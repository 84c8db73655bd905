"""Analyses on curved substrates: planted colonies with known geodesic radii and known
verticalities relative to the local normal, on a sphere (outside, inside) and a cylinder.

The builder :func:`planted_colony` places cells on rings at known geodesic distances
(surface coordinates ``g (cos phi, sin phi)``) about the origin, vertical ones along the
local normal, horizontal ones tangential, tilted ones at a known ``n . nu``, and returns
them in lab coordinates (as the engine writes them).  It is also used by
tests/test_render.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from verticalization import ConfigError, preset
from verticalization.analysis.data import RunData
from verticalization.analysis.expansion import basal_radius_series
from verticalization.analysis.footprint import basal_radius, footprint_area
from verticalization.analysis.kymograph import VerticalityKymograph
from verticalization.analysis.summary import run_summary
from verticalization.io import FRAME_FIELDS, TrajectoryWriter
from verticalization.substrate import (
    Substrate,
    cap_geodesic_radius,
    from_local,
    lab_point,
    surface_point,
    to_surface_frame,
)

R = 0.8        # cell radius [µm]
DELTA = 0.03   # penetration into the surface [µm]
LENGTH = 1.5   # cylinder length of the planted cells [µm]

SHAPES = [("sphere", "outside"), ("sphere", "inside"), ("cylinder", "outside"),
          ("cylinder", "inside")]


def ring(sub: Substrate, n: int, g: float, c_nu: float, phase: float = 0.0,
         length: float = LENGTH) -> dict[str, np.ndarray]:
    """``n`` cells evenly spaced at surface distance ``g`` from the origin (a geodesic
    circle on a sphere, a circle of the unrolled cylinder) with ``n . nu = c_nu`` (1:
    vertical, 0: horizontal and tangential to the ring), the lowest point of each axis
    ``R - DELTA`` above the surface; lab coordinates."""
    phi = phase + 2.0 * np.pi * (np.arange(n) + 0.5) / max(n, 1)
    s = math.sqrt(max(0.0, 1.0 - c_nu * c_nu))
    local = np.stack([-s * np.sin(phi), s * np.cos(phi), np.full(n, c_nu)], axis=1)
    height = R - DELTA + 0.5 * length * abs(c_nu)
    xyd = np.stack([g * np.cos(phi), g * np.sin(phi), np.full(n, height)], axis=1)
    pos = lab_point(sub, xyd)
    return {"position": pos, "director": from_local(sub, pos, local),
            "length": np.full(n, float(length)), "g": np.full(n, float(g)),
            "c_nu": np.full(n, float(c_nu))}


def merge(parts):
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def planted_colony(sub: Substrate, r1: int = 4, r2: int = 8, density: float = 0.6,
                   tilted: float | None = None) -> dict[str, np.ndarray]:
    """Vertical cells on rings at g = k + 0.5 µm for k < r1, horizontal ones for
    r1 <= k < r2 (about ``density`` cells per µm² of the plane); ``tilted``: one ring of
    cells at that ``n . nu`` at g = r2 + 0.5 as well."""
    parts = []
    for k in range(r2):
        g = k + 0.5
        n = max(1, int(round(density * np.pi * ((k + 1) ** 2 - k ** 2))))
        parts.append(ring(sub, n, g, 1.0 if k < r1 else 0.0, phase=0.1 * k))
    if tilted is not None:
        parts.append(ring(sub, 12, r2 + 0.5, tilted, phase=0.3))
    return merge(parts)


def full_frame(cells: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Every per-cell field of the trajectory file (the planted ones, the rest zero)."""
    n = len(cells["length"])
    out = {}
    for name, (shape, dtype) in FRAME_FIELDS.items():
        out[name] = cells[name] if name in cells else np.zeros((n, *shape), dtype=dtype)
    out["id"] = np.arange(n, dtype=np.int64)
    out["parent"] = np.full(n, -1, dtype=np.int64)
    out["growth_rate"] = np.full(n, 1e-4)
    return out


def substrate_params(sub: Substrate):
    if not sub.curved:
        return preset("paper")
    return preset("paper", substrate=sub.kind, substrate_radius=sub.radius,
                  substrate_side=sub.side)


def write_planted(path, sub: Substrate, cells: dict[str, np.ndarray], events=None):
    """A two-frame trajectory of the planted colony (and event rows) on ``sub``."""
    with TrajectoryWriter(path, substrate_params(sub), seed=0) as w:
        for kind, rows in (events or {}).items():
            w.append_events(kind, rows)
        w.write_frame(0.0, full_frame(cells))
        w.write_frame(600.0, full_frame(cells))
    return path


# --- to_surface_frame ------------------------------------------------------------------------
def test_plane_conversion_is_the_identity():
    frame = {"position": np.array([[1.0, 2.0, 0.77]]), "director": np.array([[0.6, 0.0, 0.8]]),
             "length": np.array([1.5])}
    assert to_surface_frame(frame, Substrate()) is frame
    run = RunData([0.0], [frame], R)
    assert not run.substrate.curved
    np.testing.assert_array_equal(run.frame(0)["position"], frame["position"])


@pytest.mark.parametrize("kind,side", SHAPES)
def test_surface_cells_sit_at_r_minus_delta(kind, side):
    sub = Substrate(kind, 12.0, side)
    cells = ring(sub, 30, 5.0, 0.0)
    np.testing.assert_allclose(sub.distance(cells["position"]), R - DELTA, atol=1e-12)
    conv = to_surface_frame(cells, sub)
    np.testing.assert_allclose(conv["position"][:, 2], R - DELTA, atol=1e-12)
    np.testing.assert_allclose(np.hypot(*conv["position"][:, :2].T), 5.0, atol=1e-12)
    np.testing.assert_allclose(conv["director"][:, 2], 0.0, atol=1e-12)


@pytest.mark.parametrize("kind,side", SHAPES)
def test_round_trips(kind, side):
    sub = Substrate(kind, 10.0, side)
    rng = np.random.default_rng(3)
    xy = rng.uniform(-7.0, 7.0, (200, 2))
    xyd = np.column_stack([xy, rng.uniform(-0.5, 3.0, 200)])
    p = lab_point(sub, xyd)
    np.testing.assert_allclose(sub.surface_xy(surface_point(sub, xy)), xy, atol=1e-12)
    np.testing.assert_allclose(np.column_stack([sub.surface_xy(p), sub.distance(p)]), xyd,
                               atol=1e-12)
    v = rng.normal(size=(200, 3))
    local = to_surface_frame({"position": p, "director": v}, sub)["director"]
    np.testing.assert_allclose(from_local(sub, p, local), v, atol=1e-12)
    np.testing.assert_allclose(local[:, 2], np.sum(v * sub.normal(p), axis=1), atol=1e-12)
    if kind == "sphere":
        np.testing.assert_allclose(sub.geodesic_distance(p), np.hypot(*xy.T), atol=1e-12)
    g = np.linspace(0.0, 9.0, 10)
    np.testing.assert_allclose(cap_geodesic_radius(sub, sub.cap_area(g)), g, atol=1e-9)


def test_off_origin_centre_error_bound():
    """Map distances about x0 differ from geodesic ones by less than |x0| a^2 / 6."""
    sub = Substrate("sphere", 20.0)
    rng = np.random.default_rng(7)
    x0 = rng.uniform(-3.0, 3.0, (5000, 2))
    r = rng.uniform(0.0, 15.0, 5000)
    ang = rng.uniform(0.0, 2 * np.pi, 5000)
    x = x0 + r[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
    geo = np.array([sub.geodesic_distance(surface_point(sub, xi), origin=o)
                    for xi, o in zip(x, x0)])
    a = np.maximum(np.hypot(*x.T), r) / sub.radius
    bound = np.hypot(*x0.T) * a ** 2 / 6.0
    assert np.all(np.abs(r - geo) <= bound + 1e-12)
    assert np.max(np.abs(r - geo)) > 0.05      # the map is not an isometry off the origin


# --- RunData on a planted colony ------------------------------------------------------------
@pytest.mark.parametrize("kind,side", SHAPES)
def test_planted_radii_and_verticality_from_a_trajectory(tmp_path, kind, side):
    sub = Substrate(kind, 15.0, side)
    cells = planted_colony(sub, tilted=0.4)
    n = len(cells["length"])
    pick = np.array([0, n // 2, n - 1])
    events = {
        "divisions": {"time": np.array([100.0, 200.0, 300.0]), "parent": pick,
                      "child_a": pick + 1000, "child_b": pick + 2000,
                      "position": cells["position"][pick], "director": cells["director"][pick]},
        "removals": {"time": np.array([150.0]), "id": pick[:1],
                     "position": cells["position"][pick[:1]],
                     "director": cells["director"][pick[:1]],
                     "length": cells["length"][pick[:1]]},
        "reorientations": {"id": pick, "time": np.array([10.0, 20.0, 30.0]),
                           "position": cells["position"][pick], "length": cells["length"][pick],
                           "force_inplane_sum": np.ones(3), "pressure": np.ones(3),
                           "torque": np.ones(3), "nz": cells["c_nu"][pick],
                           "time_vertical": np.full(3, -1.0)},
    }
    path = write_planted(tmp_path / "run.h5", sub, cells, events)
    run = RunData.from_trajectory(path)
    assert run.substrate == sub
    f = run.frame(1)
    np.testing.assert_allclose(np.hypot(*f["position"][:, :2].T), cells["g"], atol=1e-9)
    np.testing.assert_allclose(f["director"][:, 2], cells["c_nu"], atol=1e-9)
    h = R - DELTA + 0.5 * LENGTH * np.abs(cells["c_nu"])
    np.testing.assert_allclose(f["position"][:, 2], h, atol=1e-9)
    np.testing.assert_allclose(run.centre(0), 0.0, atol=1e-9)   # rings about the origin
    for kind_ in ("divisions", "removals"):
        tab = run.events(kind_)
        k = len(tab["time"])
        np.testing.assert_allclose(np.hypot(*tab["position"][:, :2].T), cells["g"][pick[:k]],
                                   atol=1e-9)
        np.testing.assert_allclose(tab["director"][:, 2], cells["c_nu"][pick[:k]], atol=1e-9)
    reo = run.events("reorientations")
    np.testing.assert_allclose(np.hypot(*reo["position"][:, :2].T), cells["g"][pick],
                               atol=1e-9)
    # the kymograph bins by geodesic radius and counts |n . nu| > 0.5 as vertical
    kymo = VerticalityKymograph(dr=1.0, r_max=9.0).compute(run)
    np.testing.assert_array_equal(kymo.fraction[:, :4], 1.0)
    np.testing.assert_array_equal(kymo.fraction[:, 4:], 0.0)   # the tilted ring: 0.4 < 0.5
    counts = kymo.counts[0]
    expected = np.histogram(cells["g"], bins=np.arange(10.0))[0]
    np.testing.assert_array_equal(counts, expected)
    # the summary counts vertical cells relative to the local normal
    summary = run_summary(path)
    assert summary["n_vertical"] == int(np.sum(cells["c_nu"] > 0.5))


def test_the_lab_frame_would_bin_differently(tmp_path):
    """Without the conversion a sphere's colony has the wrong radii and verticalities: the
    planted test above is not trivially passed."""
    sub = Substrate("sphere", 10.0, "outside")
    cells = planted_colony(sub)
    lab_r = np.hypot(*cells["position"][:, :2].T)
    assert np.max(np.abs(lab_r - cells["g"])) > 0.4
    # a horizontal cell pointing along the meridian at g = 8 µm (0.8 rad from the top) has lab |n_z| = sin(0.8) = 0.72: "vertical" in the lab frame
    phi = np.linspace(0.0, 2 * np.pi, 10, endpoint=False)
    xyd = np.column_stack([8.0 * np.cos(phi), 8.0 * np.sin(phi), np.full(10, R - DELTA)])
    pos = lab_point(sub, xyd)
    radial = from_local(sub, pos, np.column_stack([np.cos(phi), np.sin(phi), np.zeros(10)]))
    np.testing.assert_allclose(np.abs(radial[:, 2]), math.sin(0.8), atol=1e-12)
    conv = RunData([0.0], [{"position": pos, "director": radial, "length": np.ones(10)}], R,
                   substrate=sub)
    np.testing.assert_allclose(conv.frame(0)["director"][:, 2], 0.0, atol=1e-12)


def test_hand_built_rundata_stays_on_the_plane_unless_given_a_substrate():
    sub = Substrate("sphere", 15.0, "inside")
    cells = planted_colony(sub)
    frame = {k: cells[k] for k in ("position", "director", "length")}
    plain = RunData([0.0], [frame], R)
    assert plain.substrate == Substrate()
    np.testing.assert_array_equal(plain.frame(0)["position"], cells["position"])
    curved = RunData([0.0], [frame], R, substrate=sub)
    np.testing.assert_allclose(np.hypot(*curved.frame(0)["position"][:, :2].T), cells["g"],
                               atol=1e-9)
    with_params = RunData([0.0], [frame], R, params=substrate_params(sub))
    np.testing.assert_allclose(with_params.frame(0)["director"][:, 2], cells["c_nu"],
                               atol=1e-9)
    with pytest.raises(ConfigError, match="substrate="):
        RunData([0.0], [frame], R, substrate="sphere")


# --- basal radius: a dense disc ------------------------------------------------------------
def dense_disc(sub: Substrate, g0: float, spacing: float = 0.4) -> dict[str, np.ndarray]:
    """Vertical cells on a square lattice of surface coordinates within ``g0`` of the
    origin and on a dense ring at ``g0``: the union of their footprints is the geodesic
    disc of radius ``g0 + R``."""
    g = np.arange(-g0, g0 + 1e-9, spacing)
    xx, yy = np.meshgrid(g, g)
    xy = np.column_stack([xx.ravel(), yy.ravel()])
    xy = xy[np.hypot(*xy.T) < g0 - 0.5 * spacing]
    n_ring = int(2 * np.pi * g0 / 0.05)
    phi = 2 * np.pi * np.arange(n_ring) / n_ring
    xy = np.concatenate([xy, g0 * np.column_stack([np.cos(phi), np.sin(phi)])])
    xyd = np.column_stack([xy, np.full(len(xy), R - DELTA + 0.5 * LENGTH)])
    pos = lab_point(sub, xyd)
    return {"position": pos, "director": sub.normal(pos), "length": np.full(len(xy), LENGTH)}


@pytest.mark.parametrize("side", ["outside", "inside"])
def test_basal_radius_of_a_dense_disc_on_a_sphere_is_its_geodesic_radius(side):
    sub = Substrate("sphere", 12.0, side)
    g0 = 8.0
    cells = dense_disc(sub, g0)
    run = RunData([0.0], [cells], R, substrate=sub)
    rb = basal_radius_series(run)[0]
    assert abs(rb - (g0 + R)) < 0.005
    f = run.frame(0)
    area = footprint_area(f["position"], f["director"], f["length"], R, substrate=sub)
    assert abs(area / float(sub.cap_area(g0 + R)) - 1.0) < 1e-3
    # the map's own (flat) area pi g^2 is 4.7 % more than the cap at g = 8.8 on Rs = 12
    cap, flat = float(sub.cap_area(g0 + R)), np.pi * (g0 + R) ** 2
    assert abs(area - cap) < 0.5 * abs(flat - cap)


def test_one_cell_on_a_sphere_has_its_surface_footprint():
    """A vertical cell's footprint is a geodesic disc of radius R: area 2 pi Rs^2 (1 - cos),
    wherever it sits on the sphere (the map stretch and the area element compensate), even
    beyond the equator (g = 12 µm on Rs = 6 µm, where the map stretches by k = 2.2)."""
    sub = Substrate("sphere", 6.0, "outside")
    expected = float(sub.cap_area(R))
    for g in (0.0, 3.0, 7.0, 12.0):
        cell = ring(sub, 1, g, 1.0)
        conv = to_surface_frame(cell, sub)
        area = footprint_area(conv["position"], conv["director"], conv["length"], R,
                              resolution=R / 80, substrate=sub)
        assert abs(area / expected - 1.0) < 4e-3, (g, area)


def test_a_lying_cell_on_a_sphere_has_the_stadium_area():
    """A horizontal cell (l = 3 µm) in any direction, anywhere on a 10-µm sphere: footprint
    area 2 R l + pi R^2 up to its curvature (l^2 / Rs^2 ~ 1 %) and the pixels."""
    sub = Substrate("sphere", 10.0, "outside")
    expected = 2 * R * 3.0 + np.pi * R ** 2
    for g in (0.0, 4.0, 9.0, 14.0):
        for angle in (0.0, 0.7, np.pi / 2):
            pos = lab_point(sub, np.array([[g, 0.0, R - DELTA]]))
            local = np.array([[np.cos(angle), np.sin(angle), 0.0]])
            cell = to_surface_frame({"position": pos, "director": from_local(sub, pos, local)},
                                    sub)
            area = footprint_area(cell["position"], cell["director"], [3.0], R,
                                  resolution=R / 40, substrate=sub)
            assert abs(area / expected - 1.0) < 0.01, (g, angle, area)


def test_a_large_sphere_gives_the_plane_results():
    big = Substrate("sphere", 1e6, "outside")
    plane = Substrate()
    colony_big, colony_plane = planted_colony(big, tilted=0.7), planted_colony(plane, tilted=0.7)
    runs = [RunData([0.0, 60.0], [c, c], R, substrate=s)
            for c, s in ((colony_big, big), (colony_plane, plane))]
    np.testing.assert_allclose(runs[0].frame(0)["position"], runs[1].frame(0)["position"],
                               atol=1e-6)
    np.testing.assert_allclose(runs[0].frame(0)["director"], runs[1].frame(0)["director"],
                               atol=1e-6)
    k = [VerticalityKymograph(dr=1.0).compute(r) for r in runs]
    np.testing.assert_array_equal(k[0].fraction, k[1].fraction)
    rb = [basal_radius_series(r) for r in runs]
    np.testing.assert_allclose(rb[0], rb[1], rtol=1e-4)
    disc_big, disc_plane = dense_disc(big, 6.0), dense_disc(plane, 6.0)
    a_big = basal_radius(to_surface_frame(disc_big, big)["position"],
                         to_surface_frame(disc_big, big)["director"], disc_big["length"], R,
                         substrate=big)
    a_plane = basal_radius(disc_plane["position"], disc_plane["director"],
                           disc_plane["length"], R)
    assert abs(a_big - a_plane) < 1e-3


def test_expansion_speed_is_measured_along_the_sphere():
    """A dense disc whose geodesic radius grows at 3.6 µm/h on a 10-µm bead: R_B(t) is that
    geodesic radius (plus R) and c* = 3.6 µm/h."""
    from verticalization.analysis.expansion import ExpansionSpeed

    sub = Substrate("sphere", 10.0, "outside")
    speed = 1e-3                                          # µm/s
    times = np.arange(0.0, 3001.0, 500.0)
    frames = [dense_disc(sub, 4.0 + speed * t, spacing=0.5) for t in times]
    run = RunData(times, frames, R, substrate=sub)
    c = ExpansionSpeed(window=(0.0, 3000.0)).compute(run)
    np.testing.assert_allclose(c.basal_radii[0], 4.0 + R + speed * times, atol=0.01)
    assert abs(c.speeds[0] / speed - 1.0) < 0.005
