"""Cell-cell Hertz contact (:mod:`verticalization.abm.contact`), Supplementary
"Cell-to-cell repulsion": forces are minus the gradient of the kernel's own energy,
the pair obeys Newton's third law and angular-momentum balance, the energy is
invariant under translations, rotations and ``n -> -n``, the smooth law equals the
paper's above ``phi_c`` and has no kink at parallel (the paper's law does).
"""

import numpy as np
import pytest

from verticalization.abm.contact import LAW_EXACT, LAW_SMOOTH, contact_distance, pair_contact

R = 0.8                       # µm
E0 = 450.0 / (2.0 - 2.0 * 0.49**2)   # pN/µm², the paper's stiffness
PHI_C = 0.1
LAWS = (LAW_EXACT, LAW_SMOOTH)


def _unit(v):
    return v / np.linalg.norm(v)


def _perp(rng, n):
    return _unit(np.cross(n, rng.normal(size=3)))


def energy_forces(cfg, law, phi_c=PHI_C):
    out = np.full((4, 3), np.nan)
    ri, ni, li, rj, nj, lj = cfg
    e = pair_contact(ri, ni, li, rj, nj, lj, R, E0, law, phi_c, out)
    return e, out


# --- slow numpy reference of the two energies ---------------------------------------------

def _golden_min(fun, lo, hi, iterations=120):
    """Minimum of a convex scalar function on [lo, hi] (golden section plus the ends)."""
    g = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    for _ in range(iterations):
        x1, x2 = b - g * (b - a), a + g * (b - a)
        if fun(x1) <= fun(x2):
            b = x2
        else:
            a = x1
    return min(fun(0.5 * (a + b)), fun(lo), fun(hi))


def reference_energy(cfg, law, phi_c=PHI_C):
    """E0 R^(1/2) delta^(5/2) with delta from brute-force minimisations (docstring of
    :mod:`verticalization.abm.contact`)."""
    ri, ni, li, rj, nj, lj = cfg
    hi, hj = li / 2, lj / 2

    def inner(s):   # min over t of the distance, t a clamped projection
        q = ri + s * ni - rj
        t = np.clip(q @ nj / (nj @ nj), -hj, hj) if hj > 0 else 0.0
        return np.linalg.norm(q - t * nj)

    dp = _golden_min(inner, -hi, hi) if hi > 0 else inner(0.0)
    d = dp
    if law == LAW_SMOOTH:
        cosphi = min(1.0, abs(ni @ nj) / np.linalg.norm(ni) / np.linalg.norm(nj))
        x = np.sin(np.arccos(cosphi)) ** 2
        tau = x / np.sin(phi_c) ** 2
        if tau < 1.0:
            w = tau * (2.0 - tau)
            sigma = 1.0 if ni @ nj >= 0 else -1.0
            dm = _golden_min(
                lambda lam: np.linalg.norm(ri + lam * hi * ni - rj + lam * hj * sigma * nj),
                -1.0, 1.0)
            d = w * dp + (1.0 - w) * dm
    delta = 2 * R - d
    return E0 * np.sqrt(R) * delta**2.5 if delta > 0 else 0.0


# --- configurations -----------------------------------------------------------------------

def make_pair(rng, kind, phi=None):
    """A random pair of cells in contact, ``(ri, ni, li, rj, nj, lj)``.

    kind: 'generic' (random directions), 'crossing' (lines cross inside both
    segments), 'parallel' (phi = 0 exactly, side by side), 'near' (side by side at
    angle ``phi``), 'end' (nearly collinear, end to end), 'sphere' (one l = 0),
    'nonunit' (generic with directors of length 0.8 .. 1.2).
    """
    while True:
        ri = rng.uniform(-2.0, 2.0, 3)
        ni = _unit(rng.normal(size=3))
        li, lj = rng.uniform(0.5, 3.0, 2)
        if kind in ("generic", "nonunit", "sphere"):
            nj = _unit(rng.normal(size=3))
            if kind == "sphere":
                li = 0.0 if rng.random() < 0.5 else li
                lj = 0.0 if li > 0 else lj
            rj = ri + rng.uniform(-1.5, 1.5, 3) * np.array([1.0, 1.0, 1.0]) * (1 + (li + lj) / 4)
            if kind == "nonunit":
                ni = ni * rng.uniform(0.8, 1.2)
                nj = nj * rng.uniform(0.8, 1.2)
        elif kind == "crossing":
            nj = _unit(rng.normal(size=3))
            m = np.cross(ni, nj)
            if np.linalg.norm(m) < 0.3:
                continue
            s0, t0 = rng.uniform(-0.9, 0.9, 2) * np.array([li, lj]) / 2
            rj = ri + s0 * ni - t0 * nj + rng.uniform(0.05, 1.9) * R * _unit(m)
        else:
            ang = 0.0 if kind == "parallel" else phi
            e = _perp(rng, ni)
            sign = 1.0 if rng.random() < 0.5 else -1.0
            nj = sign * _unit(np.cos(ang) * ni + np.sin(ang) * e)
            off = _perp(rng, ni)
            if kind == "end":
                gap = rng.uniform(0.3, 1.9) * R
                rj = ri + (li / 2 + lj / 2 + gap) * ni * (1 if rng.random() < 0.5 else -1) \
                    + rng.uniform(-0.3, 0.3) * R * off
            else:
                axial = rng.uniform(-0.8, 0.8) * (li + lj) / 2
                rj = ri + axial * ni + rng.uniform(0.3, 1.9) * R * off
        cfg = (ri, ni, li, rj, nj, lj)
        d = contact_distance(ri, ni, li, rj, nj, lj, LAW_EXACT, 0.0)
        if 0.1 * R < d < 1.95 * R:
            return cfg


def _angles(n):
    return np.geomspace(1e-6, 0.3, n)


def configurations(law, seed=1):
    """The test set: every kind; law 0 only away from its kink (phi >= 1e-2)."""
    rng = np.random.default_rng(seed)
    cfgs = []
    for kind in ("generic", "crossing", "sphere", "nonunit"):
        cfgs += [make_pair(rng, kind) for _ in range(25)]
    for phi in _angles(25):
        if law == LAW_SMOOTH or phi >= 1e-2:
            cfgs.append(make_pair(rng, "near", phi))
        cfgs.append(make_pair(rng, "end", phi))
    if law == LAW_SMOOTH:
        cfgs += [make_pair(rng, "parallel") for _ in range(15)]
    return cfgs


def _flat(cfg):
    ri, ni, li, rj, nj, lj = cfg
    return np.concatenate([ri, ni, rj, nj]), li, lj


def _unflat(q, li, lj):
    return (q[0:3], q[3:6], li, q[6:9], q[9:12], lj)


def fd_gradient(cfg, law, h=1e-6):
    q, li, lj = _flat(cfg)
    grad = np.empty(12)
    for k in range(12):
        qp, qm = q.copy(), q.copy()
        qp[k] += h
        qm[k] -= h
        grad[k] = (energy_forces(_unflat(qp, li, lj), law)[0]
                   - energy_forces(_unflat(qm, li, lj), law)[0]) / (2 * h)
    return grad.reshape(4, 3)


# --- tests --------------------------------------------------------------------------------

@pytest.mark.parametrize("law", LAWS)
def test_energy_matches_numpy_reference(law):
    for cfg in configurations(law, seed=2):
        e, _ = energy_forces(cfg, law)
        assert e == pytest.approx(reference_energy(cfg, law), rel=1e-8, abs=1e-12)


@pytest.mark.parametrize("law", LAWS)
def test_forces_are_minus_energy_gradient(law):
    worst = 0.0
    for cfg in configurations(law, seed=3):
        e, out = energy_forces(cfg, law)
        assert e > 0.0
        grad = fd_gradient(cfg, law)
        scale = np.max(np.abs(out))
        err = np.max(np.abs(out + grad)) / scale
        worst = max(worst, err)
    assert worst < 1e-6, worst


@pytest.mark.parametrize("law", LAWS)
def test_newton_and_angular_momentum(law):
    for cfg in configurations(law, seed=4):
        ri, ni, li, rj, nj, lj = cfg
        _, out = energy_forces(cfg, law)
        scale = np.max(np.abs(out)) * (1 + np.abs(ri).max() + np.abs(rj).max())
        np.testing.assert_allclose(out[0] + out[2], 0.0, atol=1e-13 * scale)
        for origin in (np.zeros(3), np.array([5.0, -3.0, 2.0])):
            torque = (np.cross(ri - origin, out[0]) + np.cross(ni, out[1])
                      + np.cross(rj - origin, out[2]) + np.cross(nj, out[3]))
            np.testing.assert_allclose(torque, 0.0, atol=1e-12 * scale)


def _rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


@pytest.mark.parametrize("law", LAWS)
def test_translation_and_rotation_invariance(law):
    rng = np.random.default_rng(5)
    for cfg in configurations(law, seed=5):
        ri, ni, li, rj, nj, lj = cfg
        e, out = energy_forces(cfg, law)
        c = rng.uniform(-10, 10, 3)
        e2, out2 = energy_forces((ri + c, ni, li, rj + c, nj, lj), law)
        assert e2 == pytest.approx(e, rel=1e-10)
        np.testing.assert_allclose(out2, out, atol=1e-9 * np.abs(out).max())
        Q = _rotation(rng)
        e3, out3 = energy_forces((Q @ ri, Q @ ni, li, Q @ rj, Q @ nj, lj), law)
        assert e3 == pytest.approx(e, rel=1e-10)
        np.testing.assert_allclose(out3, out @ Q.T, atol=1e-9 * np.abs(out).max())


@pytest.mark.parametrize("law", LAWS)
def test_nematic_symmetry(law):
    for cfg in configurations(law, seed=6):
        ri, ni, li, rj, nj, lj = cfg
        e, out = energy_forces(cfg, law)
        for flip_i, flip_j in ((-1, 1), (1, -1), (-1, -1)):
            e2, out2 = energy_forces((ri, flip_i * ni, li, rj, flip_j * nj, lj), law)
            assert e2 == pytest.approx(e, rel=1e-12)
            expect = out * np.array([1, flip_i, 1, flip_j])[:, None]
            np.testing.assert_allclose(out2, expect, atol=1e-11 * np.abs(out).max())


def test_smooth_law_is_the_paper_law_above_phi_c():
    rng = np.random.default_rng(7)
    n = 0
    cfgs = [make_pair(rng, k) for k in ("generic", "crossing", "nonunit") for _ in range(30)]
    cfgs += [make_pair(rng, "near", phi) for phi in np.linspace(1.001 * PHI_C, 0.5, 30)]
    for cfg in cfgs:
        ni, nj = cfg[1], cfg[4]
        sinphi = np.linalg.norm(np.cross(ni, nj)) / np.linalg.norm(ni) / np.linalg.norm(nj)
        if sinphi <= np.sin(PHI_C):
            continue
        n += 1
        e0, out0 = energy_forces(cfg, LAW_EXACT)
        e1, out1 = energy_forces(cfg, LAW_SMOOTH)
        assert e1 == e0
        assert np.array_equal(out1, out0)
    assert n > 100


def test_smooth_law_never_stiffer_than_paper_law():
    for cfg in configurations(LAW_SMOOTH, seed=8):
        assert energy_forces(cfg, LAW_SMOOTH)[0] <= energy_forces(cfg, LAW_EXACT)[0] * (1 + 1e-14)


def _side_by_side(phi, axial=0.3, lj=2.0):
    """Two cells of length 2 µm side by side, j offset by 1.4 µm, at angle phi in the
    plane of the pair (phi = 0: parallel, overlap 2 - axial)."""
    ri, ni = np.zeros(3), np.array([1.0, 0.0, 0.0])
    rj = np.array([axial, 1.4, 0.0])
    nj = np.array([np.cos(phi), np.sin(phi), 0.0])
    return (ri, ni, 2.0, rj, nj, lj)


def test_smooth_law_continuous_through_parallel_exact_law_jumps():
    """Forces at phi = +-1e-7 rad: the paper's torque flips, the smooth law's does not."""
    eps = 1e-7
    _, p0 = energy_forces(_side_by_side(+eps), LAW_EXACT)
    _, m0 = energy_forces(_side_by_side(-eps), LAW_EXACT)
    _, p1 = energy_forces(_side_by_side(+eps), LAW_SMOOTH)
    _, m1 = energy_forces(_side_by_side(-eps), LAW_SMOOTH)
    f = np.linalg.norm(p0[0])   # 59.2 pN repulsion for delta = 0.2 µm
    jump0 = np.max(np.abs(p0 - m0))
    jump1 = np.max(np.abs(p1 - m1))
    # paper: F_n jumps by (overlap length 1.7 µm) x f ~ 100 pN µm
    assert jump0 == pytest.approx(1.7 * f, rel=1e-5)
    assert jump1 < 1e-4 * f
    # the smooth torque at parallel is the point contact at the middle of the overlap
    _, out = energy_forces(_side_by_side(0.0), LAW_SMOOTH)
    # overlap [-0.7, 1] on the axis, middle 0.15: s_m = 0.15, t_m = 0.15 - 0.3
    np.testing.assert_allclose(out[1], 0.15 * out[0], atol=1e-12)
    np.testing.assert_allclose(out[3], -0.15 * out[2], atol=1e-12)


def _max_increment(path, law, n):
    """Largest change of the forces between neighbouring points of an n-point path."""
    outs = np.array([energy_forces(path(u), law)[1] for u in np.linspace(-1, 1, n)])
    return np.max(np.abs(np.diff(outs, axis=0)))


PATHS = {
    # rotate j through parallel (overlapping)
    "angle": lambda u: _side_by_side(0.2 * u),
    # slide j along i at a small angle: the ends align (axial = 0 for equal lengths,
    # +-0.5 for lj = 1) and the overlap vanishes (|lam*| reaches 1 near axial = +-1.6)
    "slide": lambda u: _side_by_side(0.03, axial=2.0 * u, lj=1.0),
    "slide-parallel": lambda u: _side_by_side(0.0, axial=2.0 * u, lj=1.0),
    # rotate through phi_c
    "blend": lambda u: _side_by_side(0.1 + 0.05 * u),
}


@pytest.mark.parametrize("name", sorted(PATHS))
def test_smooth_law_forces_are_lipschitz_along_paths(name):
    """Halving the spacing halves the largest increment: no jump anywhere."""
    coarse = _max_increment(PATHS[name], LAW_SMOOTH, 801)
    fine = _max_increment(PATHS[name], LAW_SMOOTH, 1601)
    assert fine < 0.6 * coarse


def test_exact_law_jumps_on_the_angle_path():
    coarse = _max_increment(PATHS["angle"], LAW_EXACT, 800)
    fine = _max_increment(PATHS["angle"], LAW_EXACT, 1600)
    assert fine > 0.9 * coarse > 50.0     # pN µm: a jump, not a slope


def test_spheres_and_no_contact():
    ri, rj, n = np.zeros(3), np.array([0.0, 0.0, 1.2]), np.array([1.0, 0.0, 0.0])
    for law in LAWS:
        e, out = energy_forces((ri, n, 0.0, rj, n, 0.0), law)
        delta = 2 * R - 1.2
        assert e == pytest.approx(E0 * np.sqrt(R) * delta**2.5, rel=1e-14)
        f = 2.5 * E0 * np.sqrt(R) * delta**1.5
        np.testing.assert_allclose(out[0], [0.0, 0.0, -f], rtol=1e-14)
        np.testing.assert_allclose(out[2], [0.0, 0.0, f], rtol=1e-14)
        np.testing.assert_array_equal(out[[1, 3]], 0.0)
        # out of contact: zero energy and every row overwritten with zeros
        for cfg in ((ri, n, 2.0, ri + [0.0, 0.0, 1.61], n, 2.0),
                    (ri, n, 2.0, ri + [0.0, 1.7, 0.1], n * [1, 1, 1], 2.0),
                    (ri, n, 1.0, ri + [3.2, 0.0, 0.0], n, 2.0)):
            e, out = energy_forces(cfg, law)
            assert e == 0.0
            np.testing.assert_array_equal(out, 0.0)


def test_crossing_centre_lines_give_finite_forces():
    """Centre lines that intersect (d = 0): maximal overlap, a fixed force direction."""
    ri, rj = np.zeros(3), np.array([0.2, 0.0, 0.0])
    for law in LAWS:
        for nj in (np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])):
            e, out = energy_forces((ri, np.array([1.0, 0.0, 0.0]), 2.0, rj, nj, 2.0), law)
            assert e == pytest.approx(E0 * np.sqrt(R) * (2 * R) ** 2.5)
            assert np.all(np.isfinite(out))
            np.testing.assert_allclose(out[0] + out[2], 0.0)
