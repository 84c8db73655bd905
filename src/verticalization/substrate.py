"""Geometry of the substrate: the plane z = 0 of the paper, or a sphere or a cylinder.

Beyond the paper (its Supplementary Discussion treats curved surfaces in the continuum
model only; docs/substrates.md).  Every substrate touches the plane z = 0 at the origin
with its normal +z there, so the founder cell starts at the same place on all of them and
the plane is the limit of a large radius.  With the substrate radius ``Rs`` and the side
``sigma`` (+1: cells outside, on a bead or a fibre; -1: inside, in a droplet or a tube):

* centre (sphere) or axis point (cylinder, axis along y): ``c = (0, 0, -sigma Rs)``;
* ``q(p) = P (p - c)`` with ``P = I`` (sphere) or ``I - y y`` (cylinder), ``rho = |q|``;
* signed distance of a point from the surface (positive on the cells' side)
  ``d(p) = sigma (rho - Rs)`` (plane: ``d = z``);
* the local unit normal, pointing to the cells' side, ``nu(p) = grad d = sigma q / rho``;
* the foot point on the surface ``c + Rs q / rho``.

Surface coordinates (:func:`to_surface_frame`) map a colony on a curved substrate onto a
flat one, so that every analysis written for the plane measures along the surface:

* sphere: the azimuthal equidistant map about the origin: the in-plane position is the
  geodesic distance from the origin, ``Rs * alpha`` (alpha the angle at the centre between
  the point's foot and the origin), along the point's azimuth;
* cylinder: the cylinder unrolled (an isometry): ``(Rs * phi, y)`` with phi the angle about
  the axis from the origin's generator;
* the height is ``d(p)``; a director is written in the local frame
  (meridian or circumferential direction, azimuthal or axial direction, normal), so its
  third component is ``n . nu``, the verticality relative to the local surface normal.

Units: µm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError

__all__ = ["Substrate", "to_surface_frame", "VECTOR_FIELDS"]

#: Per-cell frame fields that are vectors (rotated into the local frame by
#: :func:`to_surface_frame`); other fields are scalars and pass unchanged.
VECTOR_FIELDS = ("director", "contact_force", "contact_director_force", "velocity",
                 "director_velocity")


@dataclass(frozen=True)
class Substrate:
    """A substrate shape: ``kind`` 'plane', 'sphere' or 'cylinder'; ``radius`` [µm] of a
    curved one; ``side`` 'outside' or 'inside'."""

    kind: str = "plane"
    radius: float = math.inf
    side: str = "outside"

    def __post_init__(self) -> None:
        if self.kind not in ("plane", "sphere", "cylinder"):
            raise ConfigError(f"substrate={self.kind!r} is not known: allowed plane, sphere, "
                              "cylinder")
        if self.side not in ("outside", "inside"):
            raise ConfigError(f"substrate_side={self.side!r} is not known: allowed outside, "
                              "inside")
        if self.kind != "plane" and not (math.isfinite(self.radius) and self.radius > 0):
            raise ConfigError(f"substrate_radius={self.radius!r} must be a positive radius "
                              "[µm] for a curved substrate")

    @classmethod
    def of(cls, params) -> "Substrate":
        """The substrate of a :class:`~verticalization.params.ModelParams` (plane for
        parameters from before substrates existed)."""
        kind = getattr(params, "substrate", "plane")
        if kind == "plane":
            return cls()
        return cls(kind, float(params.substrate_radius), params.substrate_side)

    # --- basics --------------------------------------------------------------------
    @property
    def curved(self) -> bool:
        return self.kind != "plane"

    @property
    def sigma(self) -> float:
        """+1 with the cells outside, -1 inside."""
        return 1.0 if self.side == "outside" else -1.0

    @property
    def centre(self) -> np.ndarray:
        """Centre of the sphere or a point of the cylinder's axis [µm]."""
        return np.array([0.0, 0.0, -self.sigma * self.radius])

    def _q(self, p: np.ndarray) -> np.ndarray:
        q = np.asarray(p, dtype=np.float64) - self.centre
        if self.kind == "cylinder":
            q = q.copy()
            q[..., 1] = 0.0
        return q

    def distance(self, p) -> np.ndarray:
        """Signed distance ``d(p)`` of points (..., 3) from the surface [µm]."""
        p = np.asarray(p, dtype=np.float64)
        if not self.curved:
            return p[..., 2].copy()
        return self.sigma * (np.linalg.norm(self._q(p), axis=-1) - self.radius)

    def normal(self, p) -> np.ndarray:
        """Local unit normal ``nu(p)`` (..., 3), pointing to the cells' side."""
        p = np.asarray(p, dtype=np.float64)
        if not self.curved:
            return np.broadcast_to(np.array([0.0, 0.0, 1.0]), p.shape).copy()
        q = self._q(p)
        return self.sigma * q / np.linalg.norm(q, axis=-1, keepdims=True)

    def foot(self, p) -> np.ndarray:
        """The point of the surface nearest to ``p`` (..., 3) [µm]."""
        p = np.asarray(p, dtype=np.float64)
        if not self.curved:
            out = p.copy()
            out[..., 2] = 0.0
            return out
        q = self._q(p)
        f = self.centre + self.radius * q / np.linalg.norm(q, axis=-1, keepdims=True)
        if self.kind == "cylinder":
            f[..., 1] = p[..., 1]
        return f

    # --- along the surface ------------------------------------------------------------
    def _angles(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sphere: (polar angle alpha from the origin's direction, azimuth psi);
        cylinder: (angle phi about the axis from the origin's generator, axial y)."""
        q = self._q(p)
        s = self.sigma
        if self.kind == "sphere":
            horiz = np.hypot(q[..., 0], q[..., 1])
            alpha = np.arctan2(horiz, s * q[..., 2])
            psi = np.arctan2(q[..., 1], q[..., 0])
            return alpha, psi
        phi = np.arctan2(q[..., 0], s * q[..., 2])
        return phi, np.asarray(p, dtype=np.float64)[..., 1]

    def surface_xy(self, p) -> np.ndarray:
        """Surface coordinates (..., 2) [µm] of the feet of points ``p`` (module docstring):
        the geodesic distance from the origin along the azimuth (sphere), the unrolled
        cylinder ``(Rs phi, y)``, ``(x, y)`` on the plane."""
        p = np.asarray(p, dtype=np.float64)
        if not self.curved:
            return p[..., :2].copy()
        a, b = self._angles(p)
        if self.kind == "sphere":
            g = self.radius * a
            return np.stack([g * np.cos(b), g * np.sin(b)], axis=-1)
        return np.stack([self.radius * a, b], axis=-1)

    def geodesic_distance(self, p, origin=(0.0, 0.0)) -> np.ndarray:
        """Geodesic distance [µm] along the surface from the foot of ``p`` to the surface
        point whose surface coordinates are ``origin`` (default: the origin)."""
        p = np.asarray(p, dtype=np.float64)
        if self.kind == "sphere":
            u = self._unit_from_xy(np.asarray(origin, dtype=np.float64))
            q = self._q(p)
            v = q / np.linalg.norm(q, axis=-1, keepdims=True)
            cross = np.linalg.norm(np.cross(v, u), axis=-1)
            return self.radius * np.arctan2(cross, np.sum(v * u, axis=-1))
        xy = self.surface_xy(p)
        return np.linalg.norm(xy - np.asarray(origin, dtype=np.float64), axis=-1)

    def _unit_from_xy(self, xy: np.ndarray) -> np.ndarray:
        """Unit vector from the sphere's centre to the surface point of coordinates xy."""
        g = float(np.hypot(xy[0], xy[1]))
        a = g / self.radius
        psi = math.atan2(xy[1], xy[0]) if g > 0 else 0.0
        s = self.sigma
        return np.array([math.sin(a) * math.cos(psi), math.sin(a) * math.sin(psi),
                         s * math.cos(a)])

    def cap_area(self, geodesic_radius) -> np.ndarray:
        """Area [µm²] of the surface within geodesic distance ``g`` of a point:
        ``2 pi Rs^2 (1 - cos(g / Rs))`` on a sphere, ``pi g^2`` on the plane and on the
        (developable) cylinder."""
        g = np.asarray(geodesic_radius, dtype=np.float64)
        if self.kind == "sphere":
            return 2.0 * np.pi * self.radius ** 2 * (1.0 - np.cos(np.minimum(g / self.radius,
                                                                           np.pi)))
        return np.pi * g ** 2

    def area_factor(self, p) -> np.ndarray:
        """Ratio of surface area to surface-coordinate area at the feet of ``p``: the
        azimuthal equidistant map's ``sin(alpha) / alpha`` on a sphere, 1 elsewhere."""
        p = np.asarray(p, dtype=np.float64)
        if self.kind != "sphere":
            return np.ones(p.shape[:-1])
        alpha = self._angles(p)[0]
        return np.where(alpha > 1e-12, np.sin(alpha) / np.where(alpha > 1e-12, alpha, 1.0),
                        1.0)

    def local_frame(self, p) -> np.ndarray:
        """Orthonormal frames (..., 3, 3) at the feet of ``p``: rows e1, e2, nu, with e1, e2
        the directions of increasing surface coordinates x, y (the identity on the plane).
        The surface coordinates' Jacobian maps e1 and e2 onto x and y exactly on the
        cylinder and, on a sphere, up to the map's stretch of the azimuthal direction."""
        p = np.asarray(p, dtype=np.float64)
        shape = p.shape[:-1]
        if not self.curved:
            return np.broadcast_to(np.eye(3), shape + (3, 3)).copy()
        nu = self.normal(p)
        if self.kind == "cylinder":
            e2 = np.broadcast_to(np.array([0.0, 1.0, 0.0]), p.shape)
            e1 = np.cross(e2, nu)
            return np.stack([e1, e2, nu], axis=-2)
        alpha, psi = self._angles(p)
        s = self.sigma
        # meridian (away from the origin) and azimuthal unit vectors
        e_a = np.stack([np.cos(alpha) * np.cos(psi), np.cos(alpha) * np.sin(psi),
                        -s * np.sin(alpha)], axis=-1)
        e_p = np.stack([-np.sin(psi), np.cos(psi), np.zeros_like(psi)], axis=-1)
        # in the surface coordinates, e_a maps to (cos psi, sin psi), e_p to (-sin, cos)
        c, sn = np.cos(psi)[..., None], np.sin(psi)[..., None]
        e1 = c * e_a - sn * e_p
        e2 = sn * e_a + c * e_p
        return np.stack([e1, e2, nu], axis=-2)


def to_surface_frame(frame: dict, substrate: Substrate) -> dict:
    """A copy of a frame (per-cell arrays, ``position`` (N, 3) [µm] and ``director`` (N, 3)
    at least) in surface coordinates: positions become ``(surface x, surface y, d)`` and
    the vector fields of :data:`VECTOR_FIELDS` are written in the local frame
    ``(e1, e2, nu)`` (so ``director[:, 2]`` is ``n . nu``).  On the plane: the frame itself."""
    if not substrate.curved:
        return frame
    out = dict(frame)
    pos = np.asarray(frame["position"], dtype=np.float64)
    xy = substrate.surface_xy(pos)
    out["position"] = np.column_stack([xy, substrate.distance(pos)]) if len(pos) else \
        np.zeros((0, 3))
    basis = substrate.local_frame(pos)
    for name in VECTOR_FIELDS:
        if name in frame:
            v = np.asarray(frame[name], dtype=np.float64)
            if v.ndim == 2 and v.shape[1] == 3:
                out[name] = np.einsum("nij,nj->ni", basis, v)
    return out


# --- inverse map, areas and patches (analyses and renders on curved substrates) ----------
__all__ += ["surface_point", "lab_point", "from_local", "cap_geodesic_radius", "map_stretch",
            "surface_patch", "surface_events"]

#: Event-table columns holding a lab position / a director (converted by
#: :func:`surface_events`).
EVENT_POSITION, EVENT_DIRECTOR = "position", "director"


def surface_events(table: dict | None, substrate: Substrate) -> dict | None:
    """A copy of an event table (``{column: array}``) with its ``position`` column (n, 3)
    in surface coordinates ``(surface x, surface y, d)`` and its ``director`` column, if
    any, in the local frame (e1, e2, nu) at that position (as :func:`to_surface_frame`
    does for a frame).  Other columns pass unchanged; so does everything on the plane."""
    if table is None or not substrate.curved or EVENT_POSITION not in table:
        return table
    pos = np.asarray(table[EVENT_POSITION], dtype=np.float64).reshape(-1, 3)
    frame = {"position": pos}
    if EVENT_DIRECTOR in table:
        frame["director"] = np.asarray(table[EVENT_DIRECTOR], dtype=np.float64).reshape(-1, 3)
    conv = to_surface_frame(frame, substrate)
    out = dict(table)
    out[EVENT_POSITION] = conv["position"]
    if EVENT_DIRECTOR in table:
        out[EVENT_DIRECTOR] = conv["director"]
    return out

def surface_point(substrate: Substrate, xy) -> np.ndarray:
    """The surface point (..., 3) [µm] whose surface coordinates are ``xy`` (..., 2): the
    inverse of :meth:`Substrate.surface_xy` on the surface.

    Sphere: ``c + Rs (sin a cos psi, sin a sin psi, sigma cos a)`` with ``a = |xy| / Rs``
    and ``psi`` the azimuth of ``xy`` (``a`` up to pi, the antipode of the origin);
    cylinder: ``c + Rs (sin phi, 0, sigma cos phi) + y e_y`` with ``phi = x / Rs``;
    plane: ``(x, y, 0)``."""
    xy = np.asarray(xy, dtype=np.float64)
    if xy.shape[-1:] != (2,):
        raise ConfigError(f"surface coordinates must have shape (..., 2), got {xy.shape}")
    s, rs = substrate.sigma, substrate.radius
    if substrate.kind == "sphere":
        a = np.hypot(xy[..., 0], xy[..., 1]) / rs
        psi = np.arctan2(xy[..., 1], xy[..., 0])
        q = np.stack([np.sin(a) * np.cos(psi), np.sin(a) * np.sin(psi), s * np.cos(a)],
                     axis=-1)
        return substrate.centre + rs * q
    if substrate.kind == "cylinder":
        phi = xy[..., 0] / rs
        q = np.stack([np.sin(phi), xy[..., 1], s * np.cos(phi)], axis=-1)
        q[..., 0] *= rs
        q[..., 2] *= rs
        return substrate.centre + q
    return np.concatenate([xy, np.zeros(xy.shape[:-1] + (1,))], axis=-1)


def lab_point(substrate: Substrate, xyd) -> np.ndarray:
    """The point (..., 3) [µm] at height ``d`` above the surface point of coordinates
    ``(x, y)``: ``surface_point(x, y) + d nu``, the inverse of the positions written by
    :func:`to_surface_frame`."""
    xyd = np.asarray(xyd, dtype=np.float64)
    foot = surface_point(substrate, xyd[..., :2])
    return foot + xyd[..., 2:3] * substrate.normal(foot)


def from_local(substrate: Substrate, position, vectors) -> np.ndarray:
    """Vectors (..., 3) written in the local frame (e1, e2, nu) at the lab points
    ``position`` back in lab coordinates (the transpose of :meth:`Substrate.local_frame`)."""
    basis = substrate.local_frame(np.asarray(position, dtype=np.float64))
    return np.einsum("...ji,...j->...i", basis, np.asarray(vectors, dtype=np.float64))


def cap_geodesic_radius(substrate: Substrate, area) -> np.ndarray:
    """Geodesic radius [µm] of a geodesic disc of surface area ``area`` [µm²]: the inverse
    of :meth:`Substrate.cap_area`, ``Rs arccos(1 - A / (2 pi Rs²))`` on a sphere (pi Rs for
    ``A >= 4 pi Rs²``), ``sqrt(A / pi)`` on the plane and the cylinder."""
    a = np.asarray(area, dtype=np.float64)
    if substrate.kind == "sphere":
        rs = substrate.radius
        return rs * np.arccos(np.clip(1.0 - a / (2.0 * np.pi * rs ** 2), -1.0, 1.0))
    return np.sqrt(np.maximum(a, 0.0) / np.pi)


def map_stretch(substrate: Substrate, xy) -> np.ndarray:
    """Stretch (...) of the surface coordinates in the direction across the radius from the
    origin at surface coordinates ``xy``: map length per surface length, ``a / sin a`` with
    ``a = |xy| / Rs`` on a sphere (the azimuthal equidistant map keeps radial lengths and
    stretches the others by this factor), 1 on the plane and the unrolled cylinder."""
    xy = np.asarray(xy, dtype=np.float64)
    if substrate.kind != "sphere":
        return np.ones(xy.shape[:-1])
    a = np.hypot(xy[..., 0], xy[..., 1]) / substrate.radius
    small = a < 1e-8
    safe = np.where(small, 1.0, np.minimum(a, np.pi - 1e-9))
    return np.where(small, 1.0, safe / np.sin(safe))


def surface_patch(substrate: Substrate, centre_xy, half_width: float, n: int = 48
                  ) -> tuple[np.ndarray, np.ndarray]:
    """A grid of surface points (n_u, n_v, 3) and their normals, covering the substrate
    around the surface point ``centre_xy`` (surface coordinates, µm) out to ``half_width``
    [µm] along the surface (for drawing).  Sphere: the geodesic disc of radius
    ``min(half_width, pi Rs)`` about the origin's map centre, in polar rings; cylinder:
    ``|x - x_c| <= min(half_width, pi Rs)``, ``|y - y_c| <= half_width``; plane: a square."""
    cx, cy = float(centre_xy[0]), float(centre_xy[1])
    if substrate.kind == "sphere":
        g = np.linspace(0.0, min(half_width, math.pi * substrate.radius), n)
        psi = np.linspace(0.0, 2.0 * math.pi, 2 * n + 1)
        gg, pp = np.meshgrid(g, psi, indexing="ij")
        # geodesic rings built about the origin, then rotated onto the centre point
        ring = surface_point(substrate, np.stack([gg * np.cos(pp), gg * np.sin(pp)], -1))
        rot = _rotation_from_origin(substrate, (cx, cy))
        pts = substrate.centre + (ring - substrate.centre) @ rot.T
    else:
        hx = min(half_width, math.pi * substrate.radius) if substrate.curved else half_width
        u = np.linspace(cx - hx, cx + hx, n)
        v = np.linspace(cy - half_width, cy + half_width, max(2, n // 2))
        uu, vv = np.meshgrid(u, v, indexing="ij")
        pts = surface_point(substrate, np.stack([uu, vv], axis=-1))
    return pts, substrate.normal(pts)


def _rotation_from_origin(substrate: Substrate, xy) -> np.ndarray:
    """Rotation about the sphere's centre taking the origin to the surface point of
    coordinates ``xy`` (the smallest one: about the axis normal to both radii)."""
    g = float(np.hypot(xy[0], xy[1]))
    if g == 0.0 or substrate.kind != "sphere":
        return np.eye(3)
    a = g / substrate.radius
    psi = math.atan2(xy[1], xy[0])
    axis = np.array([-math.sin(psi), math.cos(psi), 0.0]) * substrate.sigma
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(a) * k + (1.0 - math.cos(a)) * (k @ k)
