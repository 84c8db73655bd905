"""Cell-cell Hertz contact: the paper's point-contact law and a smooth near-parallel law.

Paper law (``law = 0``; Supplementary "Cell-to-cell repulsion")
------------------------------------------------------------------
Two spherocylinders of radius ``R`` with centre lines ``r_i + s n_i``,
``|s| <= h_i = l_i / 2``, interact with

    E = E0 R^(1/2) delta^(5/2),   delta = 2R - d_p,   (0 when delta <= 0),

where ``d_p`` is the smallest distance between the two centre-line segments
(:func:`.geometry.segment_closest`, parameters ``s*``, ``t*``).  By the envelope
theorem (the bounds on ``s``, ``t`` do not depend on the coordinates) the
gradient of ``d_p`` is that of the point-to-point distance at fixed ``s*``, ``t*``:
with ``u = (r_i + s* n_i - r_j - t* n_j) / d_p`` and the repulsion magnitude
``f = -dE/dd = (5/2) E0 R^(1/2) delta^(3/2)`` [pN],

    F_ri = f u,   F_ni = s* f u,   F_rj = -f u,   F_nj = -t* f u.

``F_n = -dE/dn`` is the gradient in the three components of ``n`` taken as an
unconstrained vector (the constraint is the mobility solve's business).

The kink.  When the axial projections of two nearly parallel segments overlap,
``f(s, t) = |...|^2`` has a nearly flat valley and its minimiser sits at one end of
the overlap or the other depending on the sign of the relative angle.  ``d_p`` is
continuous but its director gradient jumps at exactly parallel by
``(overlap length) x f``: the torque flips sign, and an adaptive explicit
integrator's step collapses when neighbours touch side by side.

Smooth law (``law = 1``)
------------------------
One energy of the same Hertz form, ``E = E0 R^(1/2) (2R - d)^(5/2)``, with a
blended distance

    d = w d_p + (1 - w) d_m,

1. Angle weight.  ``x = sin^2(phi) = |n_i x n_j|^2 / (|n_i|^2 |n_j|^2)`` (phi the
   angle between the two lines, in [0, pi/2]; invariant under ``n -> -n``, smooth
   in the unnormalised directors) and, with ``x_c = sin^2(phi_c)``, ``tau = x/x_c``,

       w = tau (2 - tau)  for tau < 1,   w = 1  for tau >= 1.

   ``w`` is C^1 in ``x`` (``w'(1) = 0``), 0 at parallel, and exactly 1 for
   ``phi >= phi_c``: there ``d = d_p`` and the law *is* the paper's, bit for bit.

2. Mid-overlap distance.  Flip ``n_j`` so that the pair is aligned,
   ``sigma = sign(n_i . n_j)``, and pair the points that sweep the two segments
   in opposite directions at proportional rates:

       P_i(lam) = r_i + lam h_i n_i,   P_j(lam) = r_j - lam h_j sigma n_j,
       P_i - P_j = w0 + lam u,   w0 = r_i - r_j,   u = h_i n_i + sigma h_j n_j,

       d_m = min_{|lam| <= 1} |w0 + lam u|,   lam* = clamp(-(w0 . u) / |u|^2, -1, 1).

   This is the distance between the centre lines at the middle of their axial
   overlap measured along the length-weighted mean axis ``u/|u|``: the
   unclamped ``lam*`` puts the two points at the axial coordinate
   ``(H_j c_i + H_i c_j) / (H_i + H_j)`` (``c`` the projected centres, ``H`` the
   projected half lengths), which always lies inside the axial overlap and is
   its midpoint for equal lengths.  Unlike the midpoint ``(max lo + min hi)/2``
   it has no kink where the ends of the overlap switch.  When the projections
   do not overlap, ``|lam*|`` is clamped to 1 and ``P_i``, ``P_j`` are the two facing
   ends, the paper's closest points for (nearly) collinear end-to-end pairs: the
   no-overlap case needs no separate weight and is continuous by construction.
   ``d_m`` is a one-dimensional convex minimum with a unique minimiser, hence C^1
   (envelope theorem again), and it is a point contact at
   ``s_m = lam* h_i``, ``t_m = -sigma lam* h_j``.  It is invariant under
   ``n_i -> -n_i`` (``sigma``, ``u`` and ``lam*`` change sign, the points do not)
   and since it minimises over a subset of the paper's rectangle, ``d_m >= d_p``.
   ``sigma`` jumps at ``phi = 90 deg``, where ``w = 1`` (``phi_c < pi/2``).

Gradient (with ``u_p``, ``u_m`` the unit vectors of the two point contacts)::

    dd/dr_i =  w u_p + (1 - w) u_m                                   = -dd/dr_j
    dd/dn_i =  w s* u_p + (1 - w) s_m u_m + (d_p - d_m) w'(x) dx/dn_i
    dd/dn_j = -w t* u_p - (1 - w) t_m u_m + (d_p - d_m) w'(x) dx/dn_j
    dx/dn_i = -(2 b / (|n_i|^2 |n_j|^2)) (n_j - (b / |n_i|^2) n_i),   b = n_i . n_j
    (and i <-> j),    F = -dE/dq = f dd/dq.

Properties (tested in ``tests/test_contact.py``):

- forces are exactly minus the gradient of one energy, so the pair conserves
  energy under a gradient flow and obeys Newton's third law; ``x`` is rotation
  invariant, so ``n_i x dx/dn_i + n_j x dx/dn_j = 0`` and, with the two point
  contacts, the total torque ``sum r x F_r + n x F_n`` vanishes;
- C^1 everywhere away from ``d_p = 0``: the only jump of ``grad d_p`` (parallel
  with overlap) is multiplied by ``w = 0``; ``d_m`` is C^1; the term
  ``(d_p - d_m) grad w`` is continuous (``grad x = 0`` at parallel, and
  ``d_p = d_m`` there when the segments overlap);
- identical to the paper's law for ``phi >= phi_c``; ``0 <= d - d_p <= d_m - d_p``:
  the smooth law never makes a contact stiffer.  For a "V"-shaped pair
  ``d_m - d_p ~ phi a``, ``a`` the axial distance between the mid-overlap point
  and the paper's contact point (half the overlap length for equal cells), and
  ``(1 - w) phi`` peaks at ``(16 / (25 sqrt 5)) phi_c = 0.29 phi_c`` (at
  ``phi = phi_c / sqrt 5``): the overlap ``delta`` is reduced by at most about
  ``0.29 phi_c a`` (0.03 µm for ``phi_c = 0.1``, ``a = 1 µm``).  ``phi_c``
  trades faithfulness (small) against the stiffness of the blend (the torque
  varies on the angular scale ``phi_c``).

Degenerate inputs: when a contact distance is exactly 0 (centre lines cross),
its direction is taken along ``n_i x n_j`` (or any normal of ``n_i`` if they are
parallel).  Kernels are unvalidated; ``phi_c`` must lie in ``(0, pi/2)``
(``ModelParams.smooth_angle``; ``phi_c <= 0`` gives the paper's law).

Cell-cell adhesion (:func:`pair_contact_adhesive`; docs/adhesion.md)
---------------------------------------------------------------------
Beyond the paper: an adhesion energy ``Gamma`` per contact area (``adhesion_cc``
[pN/µm]) on the Hertz contact area of the same point contact, in the way the
paper's cell-surface adhesion is ``-Sigma0`` times the Hertz area of its contact
(the Derjaguin approximation).  The pair law is the Hertz contact of two spheres of
radius ``R`` at total approach ``delta`` (effective radius ``R/2``), whose contact
radius is ``a^2 = R delta / 2``, so

    A(delta) = pi R delta / 2,      E = E0 R^(1/2) delta^(5/2) - Gamma A(delta),

with ``delta`` the overlap of the chosen law (0 or 1).  ``A`` is linear in
``delta``: the attraction ``Gamma pi R / 2`` is constant in contact and would jump
to 0 at ``delta = 0``.  As the surface law's ``Theta`` factor, this step in
``dA/ddelta`` is replaced below the regularisation depth ``eps`` (``adhesion_eps``) by
the smoothstep ``h(delta/eps)``, ``h(x) = 3x^2 - 2x^3`` (:func:`adhesion_area`), so the
energy is C^2 in ``delta``, the force continuous and never stronger than
``Gamma pi R / 2``.  The adhesion acts only where the cells overlap: the interaction
range stays ``2R``.

Units: lengths µm, ``E0`` pN/µm^2 (= Pa), energy pN µm, ``F_r`` pN, ``F_n`` pN µm.
"""

from __future__ import annotations

import math

from verticalization._jit import kernel
from verticalization.abm.geometry import closest_params

__all__ = ["LAW_EXACT", "LAW_SMOOTH", "pair_contact", "pair_contact_adhesive", "adhesion_area",
           "contact_distance", "hertz", "hertz_adhesive", "distance_gradient"]

LAW_EXACT = 0
LAW_SMOOTH = 1


@kernel(inline="always")
def _unit_or_normal(vx, vy, vz, norm, nix, niy, niz, njx, njy, njz):
    """``v / norm``, or a fixed unit normal of the pair when ``norm == 0``."""
    if norm > 0.0:
        inv = 1.0 / norm
        return vx * inv, vy * inv, vz * inv
    mx = niy * njz - niz * njy
    my = niz * njx - nix * njz
    mz = nix * njy - niy * njx
    mm = math.sqrt(mx * mx + my * my + mz * mz)
    if mm > 0.0:
        return mx / mm, my / mm, mz / mm
    # parallel: cross n_i with the coordinate axis least aligned with it
    ax, ay, az = abs(nix), abs(niy), abs(niz)
    if ax <= ay and ax <= az:
        mx, my, mz = 0.0, niz, -niy
    elif ay <= az:
        mx, my, mz = -niz, 0.0, nix
    else:
        mx, my, mz = niy, -nix, 0.0
    mm = math.sqrt(mx * mx + my * my + mz * mz)
    if mm > 0.0:
        return mx / mm, my / mm, mz / mm
    return 1.0, 0.0, 0.0


@kernel
def _distance_and_gradient(ri, ni, hi, rj, nj, hj, law, phi_c, cutoff):
    """Contact distance ``d`` of the chosen law and its gradient.

    Returns ``(d, gri, gni, gnj)`` with ``gri = dd/dr_i`` (``dd/dr_j = -gri``),
    ``gni = dd/dn_i``, ``gnj = dd/dn_j`` as 3-tuples.  When the paper's distance
    is ``>= cutoff`` the gradients are zero and ``d`` is only known to be
    ``>= cutoff`` (``cutoff = inf`` always gives the exact ``d``).
    """
    return distance_gradient(ri[0] - rj[0], ri[1] - rj[1], ri[2] - rj[2], ni[0], ni[1], ni[2],
                             hi, nj[0], nj[1], nj[2], hj, law, phi_c, cutoff)


@kernel(inline="always")
def distance_gradient(w0x, w0y, w0z, nix, niy, niz, hi, njx, njy, njz, hj, law, phi_c,
                      cutoff):
    """:func:`_distance_and_gradient` on scalars (the engine's form: no array views):
    ``w0 = r_i - r_j``, ``n_i``, ``n_j`` by components."""
    zero = (0.0, 0.0, 0.0)
    ni2 = nix * nix + niy * niy + niz * niz
    nj2 = njx * njx + njy * njy + njz * njz
    # Cheap bounding-sphere rejection (neighbour lists hand over pairs within a skin):
    # the segments lie within h |n| of their centres, and |n| <= (1 + |n|^2) / 2.
    reach = 0.5 * (hi * (1.0 + ni2) + hj * (1.0 + nj2)) + cutoff
    if w0x * w0x + w0y * w0y + w0z * w0z > reach * reach:
        return cutoff, zero, zero, zero
    s, t = closest_params(w0x, w0y, w0z, nix, niy, niz, hi, njx, njy, njz, hj)
    vx = w0x + s * nix - t * njx
    vy = w0y + s * niy - t * njy
    vz = w0z + s * niz - t * njz
    dp = math.sqrt(vx * vx + vy * vy + vz * vz)
    if dp >= cutoff:
        return dp, zero, zero, zero
    upx, upy, upz = _unit_or_normal(vx, vy, vz, dp, nix, niy, niz, njx, njy, njz)

    w = 1.0
    dw_dx = 0.0
    nn = ni2 * nj2
    if law == 1 and phi_c > 0.0:
        cx = niy * njz - niz * njy
        cy = niz * njx - nix * njz
        cz = nix * njy - niy * njx
        cc = cx * cx + cy * cy + cz * cz
        # x = cc / nn < x_c = sin^2(phi_c) <= phi_c^2: no division, no sine above phi_c^2
        if cc < phi_c * phi_c * nn:
            x = cc / nn
            sc = math.sin(phi_c)
            xc = sc * sc
            if x < xc:
                inv_xc = 1.0 / xc
                tau = x * inv_xc
                w = tau * (2.0 - tau)
                dw_dx = 2.0 * (1.0 - tau) * inv_xc
    if w >= 1.0:
        return (dp, (upx, upy, upz), (s * upx, s * upy, s * upz),
                (-t * upx, -t * upy, -t * upz))

    # mid-overlap point contact (lam* on the anti-diagonal of the (s, t) box)
    b = nix * njx + niy * njy + niz * njz
    sigma = 1.0 if b >= 0.0 else -1.0
    ux = hi * nix + sigma * hj * njx
    uy = hi * niy + sigma * hj * njy
    uz = hi * niz + sigma * hj * njz
    uu = ux * ux + uy * uy + uz * uz
    lam = 0.0
    if uu > 0.0:
        lam = -(w0x * ux + w0y * uy + w0z * uz) / uu
        lam = min(1.0, max(-1.0, lam))
    sm = lam * hi
    tm = -sigma * lam * hj
    mx = w0x + lam * ux
    my = w0y + lam * uy
    mz = w0z + lam * uz
    dm = math.sqrt(mx * mx + my * my + mz * mz)
    umx, umy, umz = _unit_or_normal(mx, my, mz, dm, nix, niy, niz, njx, njy, njz)

    d = w * dp + (1.0 - w) * dm
    v = 1.0 - w
    gri = (w * upx + v * umx, w * upy + v * umy, w * upz + v * umz)
    # angle-weight term (d_p - d_m) w'(x) dx/dn
    inv_ni2 = 1.0 / ni2
    inv_nj2 = 1.0 / nj2
    k = (dp - dm) * dw_dx * (-2.0 * b * (inv_ni2 * inv_nj2))
    pi_ = b * inv_ni2
    pj_ = b * inv_nj2
    gni = (w * s * upx + v * sm * umx + k * (njx - pi_ * nix),
           w * s * upy + v * sm * umy + k * (njy - pi_ * niy),
           w * s * upz + v * sm * umz + k * (njz - pi_ * niz))
    gnj = (-w * t * upx - v * tm * umx + k * (nix - pj_ * njx),
           -w * t * upy - v * tm * umy + k * (niy - pj_ * njy),
           -w * t * upz - v * tm * umz + k * (niz - pj_ * njz))
    return d, gri, gni, gnj


@kernel
def contact_distance(ri, ni, li, rj, nj, lj, law, phi_c):
    """Effective centre-line distance ``d`` [µm] of the chosen law (``2R - d`` is the
    overlap ``delta``); ``law = 0`` gives the paper's minimum distance ``d_p``.
    Arguments as in :func:`pair_contact`."""
    d, gri, gni, gnj = _distance_and_gradient(ri, ni, 0.5 * li, rj, nj, 0.5 * lj, law,
                                              phi_c, math.inf)
    return d


@kernel
def pair_contact(ri, ni, li, rj, nj, lj, R, E0, law, phi_c, out):
    """Hertz contact energy of one pair and its generalized forces.

    Parameters
    ----------
    ri, ni : float64 (3,)
        Centre [µm] and director (unit, or any non-zero vector: the energy is
        defined for unconstrained ``n``) of cell i; ``li`` its cylinder length [µm].
    rj, nj, lj :
        The same for cell j.
    R : float
        Cell radius [µm].
    E0 : float
        Cell stiffness [pN/µm^2 = Pa].
    law : int
        0: the paper's point contact (Supplementary "Cell-to-cell repulsion");
        1: the smooth near-parallel law (module docstring).
    phi_c : float
        Blending angle [rad] of law 1, in (0, pi/2); ignored by law 0.
    out : float64 (4, 3)
        Overwritten with the rows ``F_ri = -dE/dr_i`` [pN], ``F_ni = -dE/dn_i``
        [pN µm], ``F_rj``, ``F_nj``; all zero when the cells do not touch.

    Returns
    -------
    E : float
        ``E0 R^(1/2) delta^(5/2)`` [pN µm], ``delta = 2R - d`` (0 when ``delta <= 0``).
    """
    f, energy, gri, gni, gnj = hertz(ri[0] - rj[0], ri[1] - rj[1], ri[2] - rj[2], ni[0], ni[1],
                                     ni[2], 0.5 * li, nj[0], nj[1], nj[2], 0.5 * lj, R, E0,
                                     law, phi_c)
    write_pair_forces(f, gri, gni, gnj, out)
    return energy


@kernel
def hertz(w0x, w0y, w0z, nix, niy, niz, hi, njx, njy, njz, hj, R, E0, law, phi_c):
    """:func:`pair_contact` on scalars (``w0 = r_i - r_j``, half lengths ``h``):
    ``(f, E, gri, gni, gnj)`` with ``f = -dE/dd`` [pN] and the distance gradients of
    :func:`distance_gradient`; ``f = E = 0`` (and zero gradients) when not touching.
    It is :func:`hertz_adhesive` without adhesion (``gamma = 0`` adds exact zeros)."""
    return hertz_adhesive(w0x, w0y, w0z, nix, niy, niz, hi, njx, njy, njz, hj, R,
                          E0 * math.sqrt(R), law, phi_c, 0.0, 0.0)


@kernel
def write_pair_forces(f, gri, gni, gnj, out):
    """The generalized forces of a pair law ``E(d)`` into ``out`` (4, 3), from
    ``f = -dE/dd`` [pN] and the distance gradients ``dd/dr_i``, ``dd/dn_i``, ``dd/dn_j``
    (``dd/dr_j = -dd/dr_i``): rows ``F_ri, F_ni, F_rj, F_nj``."""
    for k in range(3):
        out[0, k] = f * gri[k]
        out[1, k] = f * gni[k]
        out[2, k] = -f * gri[k]
        out[3, k] = f * gnj[k]


@kernel(inline="always")
def adhesion_area(delta, R, eps):
    """Hertz contact area [µm^2] of the pair law's point contact and its derivative.

    Unregularised (``eps <= 0``): ``A = pi R delta / 2`` for ``delta > 0`` (two spheres of
    radius ``R`` at total approach ``delta``: contact radius ``a^2 = R delta / 2``), 0
    otherwise; ``dA/ddelta`` steps from 0 to ``pi R / 2`` at contact.  With ``eps > 0``
    the step is replaced by the surface law's smoothstep ``h(x) = 3x^2 - 2x^3``,
    ``x = delta/eps``: ``dA/ddelta = (pi R / 2) h(x)`` for ``x < 1``, and ``A`` is its
    integral, ``(pi R / 2) eps (x^3 - x^4 / 2)``, then ``(pi R / 2) (delta - eps/2)``
    for ``delta >= eps`` (the exact slope, a constant ``pi R eps / 4`` less area).
    ``A`` is C^2.  Returns ``(A, dA/ddelta)``.
    """
    c = 0.5 * math.pi * R
    if delta <= 0.0:
        return 0.0, 0.0
    if delta >= eps:
        return c * (delta - 0.5 * eps), c
    x = delta / eps
    x2 = x * x
    return c * eps * x2 * x * (1.0 - 0.5 * x), c * x2 * (3.0 - 2.0 * x)


@kernel(inline="always")
def hertz_adhesive(w0x, w0y, w0z, nix, niy, niz, hi, njx, njy, njz, hj, R, c, law, phi_c,
                   gamma, eps):
    """:func:`hertz` plus the cell-cell adhesion ``-gamma A(delta)`` (scalars, as
    :func:`hertz`, but with the prefactor ``c = E0 R^(1/2)`` [pN/µm^(3/2)] in place of
    ``E0``, computed once by the caller): ``(f, E, gri, gni, gnj)`` with
    ``E = c delta^(5/2) - gamma A(delta)`` [pN µm] and ``f = -dE/dd`` [pN] (> 0 repulsive,
    < 0 adhesive).  ``gamma = 0`` gives :func:`hertz`'s values bit for bit."""
    two_r = 2.0 * R
    d, gri, gni, gnj = distance_gradient(w0x, w0y, w0z, nix, niy, niz, hi, njx, njy, njz, hj,
                                         law, phi_c, two_r)
    if d >= two_r:
        zero = (0.0, 0.0, 0.0)
        return 0.0, 0.0, zero, zero, zero
    delta = two_r - d
    sd = math.sqrt(delta)
    energy = c * delta * delta * sd
    f = 2.5 * c * delta * sd
    if gamma != 0.0:
        area, darea = adhesion_area(delta, R, eps)
        energy -= gamma * area
        f -= gamma * darea
    return f, energy, gri, gni, gnj


@kernel
def pair_contact_adhesive(ri, ni, li, rj, nj, lj, R, E0, law, phi_c, gamma, eps, out):
    """:func:`pair_contact` plus the cell-cell adhesion ``-gamma A(delta)``.

    ``gamma`` [pN/µm] is the adhesion energy per contact area (``adhesion_cc``),
    ``eps`` [µm] the regularisation depth of :func:`adhesion_area`; the other
    arguments and ``out`` are those of :func:`pair_contact`.  Returns the energy
    ``E0 R^(1/2) delta^(5/2) - gamma A(delta)`` [pN µm] (negative for a shallow,
    adhering contact); ``out`` holds minus its gradient.  ``gamma = 0`` gives the
    energy and forces of :func:`pair_contact`.
    """
    f, energy, gri, gni, gnj = hertz_adhesive(ri[0] - rj[0], ri[1] - rj[1], ri[2] - rj[2],
                                              ni[0], ni[1], ni[2], 0.5 * li, nj[0], nj[1],
                                              nj[2], 0.5 * lj, R, E0 * math.sqrt(R), law,
                                              phi_c, gamma, eps)
    write_pair_forces(f, gri, gni, gnj, out)
    return energy
