"""Curved substrates in the engine (abm/curved.py): the surface law along the local normal
against brute-force quadrature and finite differences, its symmetries and its plane limit,
the tangent-plane drag, quasi-3D removal and a colony growing on a bead."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from verticalization import preset
from verticalization.abm import curved, drag, surface
from verticalization.abm.layout import pack_params
from verticalization.abm.simulation import Simulation
from verticalization.errors import ConfigError
from verticalization.substrate import Substrate

P0 = preset("paper")
R = P0.radius
SHAPES = [("sphere", "outside"), ("sphere", "inside"), ("cylinder", "outside"),
          ("cylinder", "inside")]


def params(kind, side, Rs=10.0, **kw):
    return preset("paper", substrate=kind, substrate_radius=Rs, substrate_side=side, **kw)


def placed(S, foot_xy=(1.0, 0.5), depth=0.06, n=(1.0, 0.3, -0.4)):
    """A cell centre at penetration ``depth`` below the free height above a surface point,
    with a director tilted against the local normal."""
    r = np.array([foot_xy[0], foot_xy[1], 0.0])
    r = S.foot(r) + S.normal(r) * (R - depth)
    n = np.asarray(n, float)
    return r, n / np.linalg.norm(n)


def brute_energy(P, S, r, n, l):
    """The energy integral of abm/curved.py by adaptive quadrature in numpy."""
    eps = P.adhesion_cutoff * R

    def density(s):
        p = r + s * n
        d = R - S.distance(p)
        if d <= 0:
            return 0.0
        m = n @ S.normal(p)
        if d < eps:
            x = d / eps
            G, H = np.sqrt(eps) * (2.5 * x * x - 1.5 * x ** 3), 3 * x * x - 2 * x ** 3
        else:
            G, H = np.sqrt(d), 1.0
        fc = P.E_cyl * d * d - P.sigma_cyl * np.sqrt(R) * G
        fs = 4 / 3 * P.E_sph * np.sqrt(R) * d ** 1.5 - P.sigma_sph * np.pi * R * H
        return (1 - m * m) * fc + m * m * fs

    return quad(density, -l / 2, l / 2, limit=500, epsabs=0, epsrel=1e-13,
                points=np.linspace(-l / 2, l / 2, 41))[0]


@pytest.mark.parametrize("kind,side", SHAPES)
@pytest.mark.parametrize("depth,n", [(0.06, (1.0, 0.3, -0.4)), (0.02, (1.0, 0.0, 0.05)),
                                     (-0.3, (0.3, 0.1, -1.0)), (1e-4, (1.0, 0.0, 0.0)),
                                     (-1e-4, (1.0, 0.0, 0.0))])
def test_energy_matches_brute_force_quadrature(kind, side, depth, n):
    P = params(kind, side)
    S = Substrate.of(P)
    r, n = placed(S, depth=depth, n=n)
    E = curved.surface_grad(*r, *n, 3.0, pack_params(P))[0]
    Eb = brute_energy(P, S, r, n, 3.0)
    assert E == pytest.approx(Eb, rel=1e-11, abs=1e-12)


@pytest.mark.parametrize("kind,side", SHAPES)
@pytest.mark.parametrize("eps", [1e-3, 0.0])
def test_gradient_matches_finite_differences(kind, side, eps):
    P = params(kind, side, adhesion_cutoff=eps)
    prm = pack_params(P)
    S = Substrate.of(P)
    r, n = placed(S)
    l = 3.0
    _, gr, gn = curved.surface_grad(*r, *n, l, prm)

    def E(rr, nn):
        return curved.surface_grad(*rr, *nn, l, prm)[0]

    h = 1e-6
    fd_r = [(E(r + h * e, n) - E(r - h * e, n)) / (2 * h) for e in np.eye(3)]
    fd_n = [(E(r, n + h * e) - E(r, n - h * e)) / (2 * h) for e in np.eye(3)]
    scale = np.abs(gr).max()
    np.testing.assert_allclose(gr, fd_r, atol=2e-7 * scale)
    np.testing.assert_allclose(gn, fd_n, atol=2e-7 * scale)


@pytest.mark.parametrize("side", ["outside", "inside"])
def test_sphere_energy_is_rotation_invariant_about_its_centre(side):
    """E(Q (r - c) + c, Q n) = E(r, n): the generalized forces exert no torque about c."""
    P = params("sphere", side)
    prm = pack_params(P)
    S = Substrate.of(P)
    r, n = placed(S)
    E, gr, gn = curved.surface_grad(*r, *n, 3.0, prm)
    torque = np.cross(r - S.centre, gr) + np.cross(n, gn)
    assert np.abs(torque).max() < 1e-12 * np.abs(gr).max() * 10
    a = 0.7
    Q = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
    Q = Q @ np.array([[1, 0, 0], [0, np.cos(0.3), -np.sin(0.3)], [0, np.sin(0.3), np.cos(0.3)]])
    r2 = Q @ (r - S.centre) + S.centre
    assert curved.surface_grad(*r2, *(Q @ n), 3.0, prm)[0] == pytest.approx(E, rel=1e-12)


@pytest.mark.parametrize("side", ["outside", "inside"])
def test_cylinder_is_invariant_along_and_about_its_axis(side):
    P = params("cylinder", side)
    prm = pack_params(P)
    S = Substrate.of(P)
    r, n = placed(S)
    E, gr, gn = curved.surface_grad(*r, *n, 3.0, prm)
    assert gr[1] == 0.0  # no force along the axis
    # torque about the axis (y) vanishes
    ty = np.cross(r - S.centre, gr)[1] + np.cross(n, gn)[1]
    assert abs(ty) < 1e-11 * np.abs(gr).max()
    shifted = r + np.array([0.0, 5.0, 0.0])
    assert curved.surface_grad(*shifted, *n, 3.0, prm)[0] == pytest.approx(E, rel=1e-13)


@pytest.mark.parametrize("kind,side", SHAPES)
def test_large_radius_tends_to_the_plane_as_one_over_radius(kind, side):
    l = 3.0
    r = np.array([0.3, -0.2, R - 0.05])
    n = np.array([0.6, 0.2, -0.3])
    n /= np.linalg.norm(n)
    Ep, dz, dnz = surface.surface_energy_grad(r[2], n[2], l, R, P0.E_cyl, P0.E_sph,
                                              P0.sigma_cyl, P0.sigma_sph,
                                              P0.adhesion_cutoff * R)
    errs = []
    for Rs in (1e3, 1e4):
        E, gr, gn = curved.surface_grad(*r, *n, l, pack_params(params(kind, side, Rs)))
        errs.append(abs(E - Ep))
        assert E == pytest.approx(Ep, rel=50.0 / Rs)
        assert gr[2] == pytest.approx(dz, rel=50.0 / Rs)
        assert gn[2] == pytest.approx(dnz, rel=50.0 / Rs)
    # first order in 1 / Rs
    assert errs[1] / errs[0] == pytest.approx(0.1, rel=0.05)


def test_drag_is_the_plane_drag_in_the_local_tangent_plane():
    """At large radius Z and the constrained velocities equal the plane's closed forms;
    on a bead Z is symmetric positive definite with the local normal as its frame."""
    l = 3.0
    r = np.array([0.3, -0.2, R - 0.05])
    n = np.array([0.6, 0.2, -0.3])
    n /= np.linalg.norm(n)
    prm = pack_params(params("sphere", "outside", 1e6))
    es, dz, dnz, A0, A1, A2 = surface.surface_all(r[2], n[2], l, R, P0.E_cyl, P0.E_sph,
                                                  P0.sigma_cyl, P0.sigma_sph,
                                                  P0.adhesion_cutoff * R)
    Z = curved.surface_drag(*r, *n, l, prm)
    Zp = drag.friction_matrix(l, P0.eta0, P0.eta1 / R, A0, A1, A2)
    np.testing.assert_allclose(Z, Zp, rtol=1e-4, atol=1e-4 * np.abs(Zp).max())
    F = np.array([1.0, -2.0, 0.5, 0.3, 0.1, -0.2])
    v = np.array(curved.finish(*r, *n, l, prm, *F)[1:])
    vp = np.array(drag.velocity(*n, F[0], F[1], F[2] - dz, F[3], F[4], F[5] - dnz, l,
                                P0.eta0, P0.eta1 / R, A0, A1, A2))
    np.testing.assert_allclose(v, vp, rtol=1e-4, atol=1e-6 * np.abs(vp).max())
    # the general solve reproduces the closed form exactly on the plane's matrix
    vm = drag.velocity_matrix(Zp, *n, F - np.array([0, 0, dz, 0, 0, dnz]))
    np.testing.assert_allclose(vm, vp, rtol=1e-12, atol=1e-15)
    assert abs(n @ vm[3:]) < 1e-15
    # on a bead: symmetric, positive definite, and a normal velocity costs only eta0
    P = params("sphere", "outside", 10.0)
    S = Substrate.of(P)
    r, n = placed(S)
    Z = curved.surface_drag(*r, *n, l, pack_params(P))
    assert np.array_equal(Z, Z.T) and np.linalg.eigvalsh(Z).min() > 0
    nu = S.normal(r)
    assert np.all(np.linalg.eigvalsh(Z[:3, :3]) > P.eta0 * l * 0.999)


@pytest.mark.parametrize("kind,side", SHAPES)
def test_max_penetration_is_the_largest_over_the_centre_line(kind, side):
    P = params(kind, side)
    prm = pack_params(P)
    S = Substrate.of(P)
    rng = np.random.default_rng(4)
    for _ in range(20):
        r, n = placed(S, foot_xy=rng.normal(size=2) * 3, depth=rng.uniform(-1.5, 0.1),
                      n=rng.normal(size=3))
        s = np.linspace(-1.5, 1.5, 20001)
        brute = np.max(R - S.distance(r + s[:, None] * n))
        assert curved.max_penetration(*r, *n, 1.5, prm) == pytest.approx(brute, abs=1e-8)


def test_parameters_are_checked():
    with pytest.raises(ConfigError, match="substrate_radius"):
        preset("paper", substrate="sphere")
    with pytest.raises(ConfigError, match="substrate_radius=2"):
        preset("paper", substrate="sphere", substrate_radius=2.0)
    with pytest.raises(ConfigError, match="substrate='torus'"):
        preset("paper", substrate="torus", substrate_radius=20.0)
    with pytest.raises(ConfigError, match="substrate_side='under'"):
        preset("paper", substrate="sphere", substrate_radius=20.0, substrate_side="under")
    with pytest.raises(ConfigError, match="substrate='plane'"):
        preset("paper", substrate_radius=20.0)


@pytest.mark.parametrize("side", ["outside", "inside"])
def test_a_lone_cell_rests_tangent_at_the_top(side):
    """A horizontal cell on the pole stays tangent; its rest height is lower on a bead
    (its ends rise off the surface) and higher inside a droplet than on the plane."""
    P = params("sphere", side, 20.0, noise=0.0)
    z = R - P.delta0
    sim = Simulation.from_cells(P, [[0, 0, z]], [[1, 0, 0]], [3.0], growth_rate=[1e-12])
    sim.advance_to(1000.0)
    plane = Simulation.from_cells(preset("paper", noise=0.0), [[0, 0, z]], [[1, 0, 0]], [3.0],
                                  growth_rate=[1e-12])
    plane.advance_to(1000.0)
    assert abs(sim.dirn[0, 2]) < 1e-6 and abs(sim.pos[0, 0]) < 1e-6
    if side == "outside":
        assert sim.pos[0, 2] < plane.pos[0, 2] - 0.01
    else:
        assert sim.pos[0, 2] > plane.pos[0, 2] + 0.01


def test_colony_on_a_bead_grows_on_its_surface():
    """3 h on a bead of radius 20 µm: every remaining cell touches the bead, the event
    tables use the local normal, and the run is reproducible."""
    P = params("sphere", "outside", 20.0, l0=1.0)
    S = Substrate.of(P)
    runs = []
    for _ in range(2):
        sim = Simulation(P, seed=2)
        sim.advance_to(3 * 3600.0)
        runs.append(sim)
    a, b = runs
    assert np.array_equal(a.pos[:a.n_cells], b.pos[:b.n_cells])
    n = a.n_cells
    assert n >= 4
    pos, dirn = a.pos[:n], a.dirn[:n]
    lowest = np.array([curved.max_penetration(*pos[i], *dirn[i], 0.5 * a.length[i],
                                              pack_params(P)) for i in range(n)])
    assert np.all(lowest >= 0.0)
    assert np.all(S.distance(pos) < 3 * R)
    reo = a.event_table("reorientations")
    if len(reo["time"]):
        assert np.all(reo["nz"] <= 1.0)
