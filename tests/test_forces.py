"""The compiled assembly of forces and velocities against a slow numpy assembly:
all pairs by brute force, the surface energy's gradient by central differences,
and the constrained mobility by a dense solve of the KKT system."""

import numpy as np
import pytest

from verticalization import preset
from verticalization.abm.contact import pair_contact
from verticalization.abm.drag import friction_matrix
from verticalization.abm.forces import LAW_CODES, pack_params, velocities
from verticalization.abm.neighbours import build_pairs
from verticalization.abm.surface import contact_moments, surface_energy


def _config(seed, n=25):
    rng = np.random.default_rng(seed)
    pos = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n),
                           rng.uniform(0.6, 0.85, n)])
    ang = rng.uniform(0, 2 * np.pi, n)
    tilt = rng.uniform(-0.6, 0.6, n)
    dirs = np.column_stack([np.cos(ang), np.sin(ang), tilt])
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    return pos, dirs, rng.uniform(0.5, 3.0, n), rng.normal(size=(n, 6)) * 1e-3


def _reference(p, pos, dirs, lengths, noise, law):
    n = len(pos)
    R, eps = p.radius, p.adhesion_cutoff * p.radius
    args = (R, p.E_cyl, p.E_sph, p.sigma_cyl, p.sigma_sph, eps)
    F = noise.copy()
    out = np.zeros((4, 3))
    contacts = np.zeros(n)
    for i in range(n):
        for j in range(i + 1, n):
            if pair_contact(pos[i], dirs[i], lengths[i], pos[j], dirs[j], lengths[j], R, p.E0,
                            LAW_CODES[law], p.smooth_angle, out) > 0:
                F[i, :3] += out[0]
                F[i, 3:] += out[1]
                F[j, :3] += out[2]
                F[j, 3:] += out[3]
                contacts[[i, j]] += 1
    v = np.zeros((n, 6))
    for i in range(n):
        z, nz, l = pos[i, 2], dirs[i, 2], lengths[i]
        h = 1e-7
        F[i, 2] -= (surface_energy(z + h, nz, l, *args) - surface_energy(z - h, nz, l, *args)) / (2 * h)
        F[i, 5] -= (surface_energy(z, nz + h, l, *args) - surface_energy(z, nz - h, l, *args)) / (2 * h)
        Z = friction_matrix(l, p.eta0, p.eta1 / R, *contact_moments(z, nz, l, R, eps))
        e = np.concatenate([np.zeros(3), dirs[i]])
        K = np.zeros((7, 7))
        K[:6, :6], K[:6, 6], K[6, :6] = Z, -e, e
        v[i] = np.linalg.solve(K, np.concatenate([F[i], [0.0]]))[:6]
    return v, contacts


@pytest.mark.parametrize("law", ["exact", "smooth"])
def test_compiled_assembly_matches_numpy_reference(law):
    p = preset("paper", contact_law=law)
    pos, dirs, lengths, noise = _config(7)
    n = len(pos)
    prm = pack_params(p)
    pairs = np.zeros((1000, 2), dtype=np.int32)
    npairs = build_pairs(pos, dirs, lengths, n, p.radius, p.skin * p.radius, pairs)
    v = np.zeros((n, 6))
    diag = np.zeros((n, 8))
    velocities(pos, dirs, lengths, n, pairs, npairs, prm, noise, v, diag, np.zeros((4, 3)))
    ref, contacts = _reference(p, pos, dirs, lengths, noise, law)
    assert contacts.sum() > 10
    np.testing.assert_array_equal(diag[:, 7], contacts)
    scale = np.abs(ref).max(axis=0)
    assert np.all(np.abs(v - ref) <= 1e-6 * scale + 1e-12)
