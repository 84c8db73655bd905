"""Cell-cell adhesion (``adhesion_cc``; :func:`verticalization.abm.contact.pair_contact_adhesive`,
docs/adhesion.md): an energy ``-Gamma A(delta)`` on the Hertz contact area
``A = pi R delta / 2`` of the pair law's point contact, regularised below ``eps``.

Checked: the area's closed form and C^1 joins, forces = minus the gradient of the
energy in all twelve generalized coordinates (both laws, side by side, near-parallel,
crossed, V-shaped, end to end, tilted, and inside the regularised layer), Newton's third
law and zero total torque, invariance under translation, rotation and i <-> j, the
closed-form equilibrium overlap ``delta* = (pi Gamma R^(1/2) / (5 E0))^(2/3)`` for several
geometries, bit-for-bit identity with the adhesion-free code path at ``Gamma = 0``, and an
engine run in which two cells settle at ``delta*``.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from verticalization import preset
from verticalization.abm.contact import (LAW_EXACT, LAW_SMOOTH, adhesion_area, pair_contact,
                                         pair_contact_adhesive)
from verticalization.abm.forces import pair_range, pair_term
from verticalization.abm.layout import P_ADH_CC, P_LAW, pack_params
from verticalization.abm.simulation import Simulation
from verticalization.errors import ConfigError
from verticalization.params import ModelParams

P = preset("paper")
R = P.radius                       # µm
E0 = P.E0                          # Pa
EPS = P.adhesion_cutoff * R        # µm, the engine's regularisation depth
PHI_C = P.smooth_angle
GAMMA = 20.0                       # pN/µm
LAWS = (LAW_EXACT, LAW_SMOOTH)


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def delta_star(gamma):
    """Closed form of docs/adhesion.md: (5/2) E0 R^(1/2) delta^(3/2) = gamma pi R / 2."""
    return (math.pi * gamma * math.sqrt(R) / (5.0 * E0)) ** (2.0 / 3.0)


def energy_forces(cfg, law, gamma=GAMMA, eps=EPS):
    ri, ni, li, rj, nj, lj = (np.asarray(c, dtype=float) if np.ndim(c) else float(c)
                              for c in cfg)
    out = np.full((4, 3), np.nan)
    e = pair_contact_adhesive(ri, ni, li, rj, nj, lj, R, E0, law, PHI_C, gamma, eps, out)
    return e, out


def side_by_side(delta, l=2.0, shift=0.0, angle=0.0):
    """Two horizontal cells, parallel to x (j turned by ``angle`` about z), at centre-line
    distance 2R - delta, j shifted by ``shift`` along x."""
    nj = np.array([math.cos(angle), math.sin(angle), 0.0])
    return (np.array([0.0, 0.0, 0.7]), np.array([1.0, 0.0, 0.0]), l,
            np.array([shift, 2 * R - delta, 0.7]), nj, l)


def crossed(delta, l=2.0):
    """j on top of i, crossed at 90 degrees (closest points at the two centres)."""
    return (np.array([0.0, 0.0, 0.7]), np.array([1.0, 0.0, 0.0]), l,
            np.array([0.0, 0.0, 0.7 + 2 * R - delta]), np.array([0.0, 1.0, 0.0]), l)


def end_to_end(delta, l=1.5):
    """Collinear along x, the facing ends at distance 2R - delta."""
    return (np.array([0.0, 0.0, 0.7]), np.array([1.0, 0.0, 0.0]), l,
            np.array([l + 2 * R - delta, 0.0, 0.7]), np.array([1.0, 0.0, 0.0]), l)


def geometries():
    rng = np.random.default_rng(11)
    tilted = (np.array([0.1, -0.2, 0.9]), _unit([1.0, 0.3, 0.4]), 1.7,
              np.array([0.3, 1.2, 1.1]), _unit([0.8, -0.5, 0.2]), 2.3)
    rand = []
    for _ in range(3):
        ni, nj = _unit(rng.normal(size=3)), _unit(rng.normal(size=3))
        ri = rng.normal(size=3)
        rj = ri + _unit(rng.normal(size=3)) * rng.uniform(0.9, 1.4)
        rand.append((ri, ni, rng.uniform(0.5, 2.5), rj, nj, rng.uniform(0.5, 2.5)))
    return {
        "side by side": side_by_side(0.1, shift=0.3),
        "near-parallel": side_by_side(0.12, shift=0.4, angle=0.03),      # phi < phi_c
        "V-shape": side_by_side(0.1, shift=0.2, angle=0.4),
        "crossed": crossed(0.08),
        "end to end": end_to_end(0.06),
        "tilted": tilted,
        **{f"random {k}": c for k, c in enumerate(rand)},
    }


GEOMS = geometries()


def geometry(law, name):
    """``GEOMS[name]``; for the paper's law the exactly parallel pair is turned by 2 mrad:
    that law has its kink there (docs/contact.md: non-unique closest points, no gradient,
    the choice of contact point depends on the order of the cells), the adhesion is not
    what is tested at the kink."""
    if law == LAW_EXACT and name == "side by side":
        return side_by_side(0.1, shift=0.3, angle=2e-3)
    return GEOMS[name]


# --- the area law ------------------------------------------------------------------------

def test_area_closed_form_and_smooth_joins():
    c = 0.5 * math.pi * R
    assert adhesion_area(-0.1, R, EPS) == (0.0, 0.0)
    assert adhesion_area(0.0, R, EPS) == (0.0, 0.0)
    a, da = adhesion_area(0.1, R, EPS)
    assert a == pytest.approx(c * (0.1 - EPS / 2), rel=1e-15) and da == c
    # value and slope continuous at delta = eps and at delta = 0 (h(1) = 1, h(0) = 0)
    lo, hi = adhesion_area(EPS * (1 - 1e-12), R, EPS), adhesion_area(EPS, R, EPS)
    assert lo[0] == pytest.approx(hi[0], rel=1e-10) and lo[1] == pytest.approx(hi[1], rel=1e-10)
    small = adhesion_area(1e-6 * EPS, R, EPS)
    assert small[0] < 1e-17 * c * EPS and small[1] < 1e-11 * c
    xs = np.linspace(1e-4, 1 - 1e-4, 999)
    slopes = np.array([adhesion_area(x * EPS, R, EPS)[1] for x in xs])
    # the attraction grows monotonically to the exact one and never exceeds it
    assert np.all(np.diff(slopes) > 0) and slopes.max() < c
    for x in (0.1, 0.37, 0.8):  # derivative = FD of the value inside the layer
        fd = (adhesion_area((x + 1e-7) * EPS, R, EPS)[0]
              - adhesion_area((x - 1e-7) * EPS, R, EPS)[0]) / (2e-7 * EPS)
        assert adhesion_area(x * EPS, R, EPS)[1] == pytest.approx(fd, rel=1e-6)
        assert 0.0 < adhesion_area(x * EPS, R, EPS)[0] <= c * x * EPS
    # eps = 0: the unregularised law
    assert adhesion_area(1e-12, R, 0.0) == (c * 1e-12, c)


# --- forces are minus the gradient of the energy -----------------------------------------

def _numeric_gradient(cfg, law, eps, h=1e-7):
    ri, ni, li, rj, nj, lj = cfg
    coords = [np.array(ri, float), np.array(ni, float), np.array(rj, float), np.array(nj, float)]
    grad = np.zeros((4, 3))
    for a in range(4):
        for k in range(3):
            up = [c.copy() for c in coords]
            dn = [c.copy() for c in coords]
            up[a][k] += h
            dn[a][k] -= h
            eu = energy_forces((up[0], up[1], li, up[2], up[3], lj), law, eps=eps)[0]
            ed = energy_forces((dn[0], dn[1], li, dn[2], dn[3], lj), law, eps=eps)[0]
            grad[a, k] = (eu - ed) / (2 * h)
    return grad


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("name", list(GEOMS))
def test_forces_are_minus_the_energy_gradient(law, name):
    cfg = geometry(law, name)
    e, out = energy_forces(cfg, law)
    assert e != 0.0, "the configuration must be in contact"
    grad = _numeric_gradient(cfg, law, EPS)
    scale = np.abs(out).max()
    assert np.abs(out + grad).max() <= 1e-6 * scale


@pytest.mark.parametrize("law", LAWS)
def test_gradient_inside_the_regularised_layer(law):
    # delta = eps/2 with a wide layer (eps = 0.02 µm) so that the FD step resolves it;
    # the energy is negative there (adhesion beats the Hertz term at small overlap).
    eps = 0.02
    parallel = 0.0 if law == LAW_SMOOTH else 2e-3   # the exact law's kink, as above
    for cfg in (side_by_side(0.01, shift=0.3, angle=parallel), crossed(0.013),
                end_to_end(0.005),
                side_by_side(0.011, shift=0.4, angle=0.05)):
        e, out = energy_forces(cfg, law, eps=eps)
        assert e < 0.0
        grad = _numeric_gradient(cfg, law, eps, h=1e-8)
        assert np.abs(out + grad).max() <= 1e-5 * np.abs(out).max()


@pytest.mark.parametrize("law", LAWS)
def test_force_is_continuous_through_detachment(law):
    # the pair force along the separation, from deep contact through delta = 0: no jump
    # (the unregularised law, eps = 0, jumps by Gamma pi R / 2)
    deltas = np.linspace(-2 * EPS, 3 * EPS, 2001)
    f_reg = np.array([energy_forces(side_by_side(d), law)[1][0, 1] for d in deltas])
    f_raw = np.array([energy_forces(side_by_side(d), law, eps=0.0)[1][0, 1] for d in deltas])
    jump = GAMMA * math.pi * R / 2
    assert np.abs(np.diff(f_raw)).max() == pytest.approx(jump, rel=1e-3)
    assert np.abs(np.diff(f_reg)).max() < 0.01 * jump
    # the largest slope of the regularised adhesion is 1.5 Gamma (pi R / 2) / eps (h' at 1/2)
    slope = np.abs(np.diff(f_reg) / np.diff(deltas)).max()
    assert slope <= 1.5 * jump / EPS * 1.001


# --- balance laws and invariances --------------------------------------------------------

def _torque(cfg, out):
    ri, ni, _, rj, nj, _ = cfg
    return (np.cross(ri, out[0]) + np.cross(ni, out[1]) + np.cross(rj, out[2])
            + np.cross(nj, out[3]))


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("name", list(GEOMS))
def test_newton_third_law_and_zero_torque(law, name):
    cfg = geometry(law, name)
    _, out = energy_forces(cfg, law)
    scale = np.abs(out).max()
    assert np.abs(out[0] + out[2]).max() <= 1e-13 * scale
    assert np.abs(_torque(cfg, out)).max() <= 1e-12 * scale * 5.0


def _rot(axis, angle):
    axis = _unit(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("name", list(GEOMS))
def test_invariances(law, name):
    ri, ni, li, rj, nj, lj = cfg = geometry(law, name)
    e, out = energy_forces(cfg, law)
    scale = np.abs(out).max()
    # translation
    t = np.array([3.1, -2.2, 0.4])
    e2, out2 = energy_forces((ri + t, ni, li, rj + t, nj, lj), law)
    assert e2 == pytest.approx(e, rel=1e-12, abs=1e-14)
    assert np.abs(out2 - out).max() <= 1e-11 * scale
    # rotation about z, and a general rotation: energy invariant, forces rotate
    for Q in (_rot([0, 0, 1], 0.77), _rot([0.3, -1.0, 0.5], 1.9)):
        e3, out3 = energy_forces((Q @ ri, Q @ ni, li, Q @ rj, Q @ nj, lj), law)
        assert e3 == pytest.approx(e, rel=1e-11, abs=1e-14)
        assert np.abs(out3 - out @ Q.T).max() <= 1e-10 * scale
    # swap i <-> j
    e4, out4 = energy_forces((rj, nj, lj, ri, ni, li), law)
    assert e4 == pytest.approx(e, rel=1e-12, abs=1e-14)
    assert np.abs(out4 - out[[2, 3, 0, 1]]).max() <= 1e-11 * scale
    # n -> -n of either cell
    e5, _ = energy_forces((ri, -ni, li, rj, nj, lj), law)
    assert e5 == pytest.approx(e, rel=1e-12, abs=1e-14)


# --- no adhesion: the paper's code path, bit for bit --------------------------------------

@pytest.mark.parametrize("law", LAWS)
def test_gamma_zero_is_the_adhesion_free_law_bit_for_bit(law):
    prm = pack_params(P)
    assert prm[P_ADH_CC] == 0.0 and P.adhesion_cc == 0.0
    prm_law = prm.copy()
    prm_law[P_LAW] = law
    for cfg in GEOMS.values():
        ri, ni, li, rj, nj, lj = cfg
        a, b, c = np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 3))
        ea = pair_contact(ri, ni, li, rj, nj, lj, R, E0, law, PHI_C, a)
        eb = pair_contact_adhesive(ri, ni, li, rj, nj, lj, R, E0, law, PHI_C, 0.0, EPS, b)
        ec = pair_term(law, ri, ni, li, rj, nj, lj, prm_law, c)
        assert ea == eb == ec
        assert np.array_equal(a, b) and np.array_equal(a, c)


def test_adhesion_adds_no_range():
    p = pack_params(P.replace(adhesion_cc=GAMMA))
    assert pair_range(p) == 2 * R
    e, out = energy_forces(side_by_side(-1e-9), LAW_SMOOTH)
    assert e == 0.0 and not out.any()


def test_parameter_validation():
    for bad in (-1.0, math.nan, math.inf, "10"):
        with pytest.raises(ConfigError, match="adhesion_cc"):
            ModelParams(adhesion_cc=bad)
    assert ModelParams(adhesion_cc=12.5).adhesion_cc == 12.5
    assert pack_params(ModelParams(adhesion_cc=12.5))[P_ADH_CC] == 12.5


# --- equilibrium overlap of an isolated adhering pair -------------------------------------

def _normal_force(make, law, delta, gamma):
    """Repulsion along the pair's separation (> 0 pushes apart) at overlap ``delta``."""
    cfg = make(delta)
    _, out = energy_forces(cfg, law, gamma=gamma)
    return float(out[0] @ _unit(cfg[0] - cfg[3]))


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("make", [side_by_side, crossed, end_to_end])
@pytest.mark.parametrize("gamma", [P.sigma_cyl, 30.0])
def test_equilibrium_overlap_matches_the_closed_form(law, make, gamma):
    ds = delta_star(gamma)
    assert ds > EPS
    root = brentq(lambda d: _normal_force(make, law, d, gamma), 0.2 * ds, 3 * ds, xtol=1e-14)
    assert root == pytest.approx(ds, rel=1e-9)
    # stable: attraction below delta*, repulsion above; the bound pair's energy
    e, _ = energy_forces(make(ds), law, gamma=gamma)
    # E(delta*) = (2/5) Gamma (pi R/2) delta* - Gamma A(delta*), A = (pi R/2)(delta* - eps/2)
    closed = gamma * math.pi * R / 2 * (0.4 * ds - (ds - EPS / 2))
    assert e == pytest.approx(closed, rel=1e-9)
    assert _normal_force(make, law, 0.9 * ds, gamma) < 0 < _normal_force(make, law, 1.1 * ds,
                                                                           gamma)


def test_two_cells_settle_at_the_equilibrium_overlap():
    """Engine: two parallel horizontal cells on the surface, not growing, placed apart by
    more than the equilibrium distance but in contact; the adhesion pulls them to
    2R - delta*, at which the pair force vanishes."""
    gamma = 30.0
    params = P.replace(adhesion_cc=gamma)
    z0 = R - params.delta0
    l = 2.0
    sim = Simulation.from_cells(params, [[0.0, 0.0, z0], [0.0, 2 * R - 0.02, z0]],
                                [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [l, l],
                                growth_rate=[1e-12, 1e-12], seed=1)
    distance = []
    for t in (300.0, 600.0, 900.0, 1200.0):
        sim.advance_to(t)
        distance.append(sim.pos[1, 1] - sim.pos[0, 1])
    ds = delta_star(gamma)
    assert 2 * R - distance[0] > 0.02       # pulled closer
    assert 2 * R - distance[-1] == pytest.approx(ds, rel=2e-3)
    assert abs(distance[-1] - distance[-2]) < 1e-3 * ds   # settled
    assert sim.n_cells == 2 and np.allclose(sim.dirn[:2, 2], 0.0, atol=1e-6)


# --- rendering: adhesive pairs drawn in their own colour ---------------------------------

def _row_of_cells(deltas):
    """Horizontal cells along y, parallel to x, neighbours at overlaps ``deltas`` [µm]."""
    y = np.concatenate([[0.0], np.cumsum([2 * R - d for d in deltas])])
    n = len(y)
    return {"position": np.column_stack([np.zeros(n), y, np.full(n, R - P.delta0)]),
            "director": np.tile([1.0, 0.0, 0.0], (n, 1)), "length": np.full(n, 2.0)}


def test_pair_forces_classify_adhesive_pairs():
    from verticalization.viz import pair_forces

    gamma = 30.0
    ds = delta_star(gamma)
    cells = _row_of_cells([0.5 * ds, 2.0 * ds, 0.8 * ds])
    params = P.replace(adhesion_cc=gamma)
    pairs, f, pull = pair_forces(cells, params, vectors=True, signs=True)
    assert pairs.tolist() == [[0, 1], [1, 2], [2, 3]]
    assert pull.tolist() == [True, False, True]
    # attractive: the force on the lower cell points towards its upper neighbour (+y)
    assert f[0, 1] > 0 > f[1, 1] and f[2, 1] > 0
    for (i, j), fi in zip(pairs, f):
        out = np.zeros((4, 3))
        prm = pack_params(params)
        args = (cells["position"][i], cells["director"][i], 2.0,
                cells["position"][j], cells["director"][j], 2.0)
        pair_term(int(prm[P_LAW]), *args, prm, out)
        assert np.array_equal(out[0], fi)
    # without adhesion the same frame gives the adhesion-free forces, all repulsive
    pairs0, f0, pull0 = pair_forces(cells, P, vectors=True, signs=True)
    assert not pull0.any()
    for (i, j), fi in zip(pairs0, f0):
        out = np.zeros((4, 3))
        pair_contact(cells["position"][i], cells["director"][i], 2.0, cells["position"][j],
                     cells["director"][j], 2.0, R, E0, LAW_SMOOTH, PHI_C, out)
        assert np.array_equal(out[0], fi)


def test_render_draws_adhesive_forces_green_with_a_legend_entry():
    from verticalization.viz import Scene, render_scene
    from verticalization.viz.annotate import legend_entries
    from verticalization.viz.scene import COLORS, pair_forces

    gamma = 30.0
    ds = delta_star(gamma)
    cells = _row_of_cells([0.5 * ds, 2.0 * ds, 0.5 * ds, 2.0 * ds])
    pairs, f, pull = pair_forces(cells, P.replace(adhesion_cc=gamma), signs=True)
    scene = Scene(cells["position"], cells["director"], cells["length"], R, 3600.0, pairs, f,
                  attractive=pull)
    assert scene.has_adhesive_forces
    image = render_scene(scene, view="top", size=(400, 400)).astype(float)
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    green = (g > 180) & (r < 0.6 * g) & (b < 0.7 * g)
    yellow = (r > 190) & (g > 150) & (b < 110)
    assert green.mean() > 1e-3 and yellow.mean() > 1e-3
    labels = [t for t, _ in legend_entries(True, "contact force", True)]
    assert labels[-2:] == ["repulsive contact force", "adhesive contact force"]
    assert dict((t, c) for t, c in legend_entries(True, "contact force", True))[
        "adhesive contact force"] == COLORS["adhesion"]
    # no adhesion: no green, the legend as before
    plain = Scene(cells["position"], cells["director"], cells["length"], R, 3600.0, pairs, f)
    img0 = render_scene(plain, view="top", size=(400, 400)).astype(float)
    g0 = (img0[..., 1] > 180) & (img0[..., 0] < 0.6 * img0[..., 1])
    assert not g0.any() and not plain.has_adhesive_forces
    assert [t for t, _ in legend_entries(True)][-1] == "contact force"
