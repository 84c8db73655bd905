"""What a render draws, independent of the renderer: cells, contact forces, camera, meshes.

A :class:`Scene` is one frame: the cells (centre, director, cylinder length, the
classification ``|n_z| > 0.5``), optionally the cell-cell contact forces of the frame,
and the framing.  The pair forces are not stored in the trajectory (it holds per-cell
sums); :func:`pair_forces` recomputes them from the stored state with the engine's own
kernels (:func:`verticalization.abm.neighbours.build_pairs`,
:func:`verticalization.abm.forces.pair_term`), so a drawn force is the force the
engine integrated, the cell-cell adhesion (``adhesion_cc``) included.

The colours follow the paper's Fig. 1b and Supplementary Video 3: horizontal cells
blue, vertical cells red, the surface brown, contact forces yellow lines between the
cell centres with thickness proportional to the force.  With cell-cell adhesion
(beyond the paper), a pair whose net force is attractive (adhesion stronger than the
Hertz repulsion, shallow overlaps) is drawn green (``COLORS["adhesion"]``), with its
own legend entry.

Curved substrates (beyond the paper; the run's ``substrate`` parameter, docs/substrates.md):
the scene knows its :class:`~verticalization.substrate.Substrate`; a cell is vertical when
``|n . nu| > 0.5`` with nu the local surface normal at its centre, and the renderers draw
the substrate's surface around the colony (:func:`substrate_quads`: a shaded sphere or
cylinder, seen from its cells' side; on the inside of a droplet or a tube the wall nearer
the camera is cut away), the cells' contact shadows on it (:func:`contact_shadows`) and
hide the cells that the body of a bead or a fibre hides (:func:`hidden_by_substrate`).
On the plane nothing changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..params import VERTICAL_NZ, ModelParams
from ..substrate import Substrate, surface_patch, surface_point
from ..units import format_duration

__all__ = [
    "ADHESIVE_FORCE_LABEL",
    "COLORS",
    "VIEWS",
    "Camera",
    "Scene",
    "capsule_mesh",
    "contact_shadows",
    "hidden_by_substrate",
    "nice_number",
    "pair_forces",
    "stadium",
    "substrate_quads",
]

#: RGB colours in [0, 1].
COLORS = {
    "horizontal": (0.20, 0.42, 0.85),
    "vertical": (0.86, 0.18, 0.14),
    "surface": (0.50, 0.33, 0.19),
    "force": (1.00, 0.84, 0.10),
    "adhesion": (0.25, 0.92, 0.45),
    "background": (0.11, 0.11, 0.12),
    "text": (1.0, 1.0, 1.0),
}
VIEWS = ("top", "perspective")
#: The legend's name for the forces drawn on imported data.
IMPORTED_FORCE_LABEL = "model contact force, from overlaps"
#: The legend's name for attractive (adhesive) pair forces.
ADHESIVE_FORCE_LABEL = "adhesive contact force"


def pair_forces(cells: dict[str, np.ndarray], params: ModelParams, vectors: bool = False,
                signs: bool = False) -> tuple[np.ndarray, ...]:
    """Contact pairs of a frame and the force between them.

    Returns ``pairs`` (M, 2) int (row indices into the frame's arrays, i < j) and the
    magnitude ``|F_ri|`` [pN] of the contact force on cell i of each touching pair
    under the run's contact law (Supplementary "Cell-to-cell repulsion", plus the
    cell-cell adhesion ``adhesion_cc`` when set), or with ``vectors`` the force vectors
    ``F_ri`` (M, 3) (cell j feels ``-F_ri``).  With ``signs`` a third array
    ``attractive`` (M,) bool says which pairs pull together (``-dE/dd < 0``: the
    adhesion beats the Hertz repulsion).  A pair touches when its pair energy is non-zero,
    as in the engine's force assembly, so the per-cell sums of these forces are the stored
    ``contact_force``, ``force_inplane_sum`` and ``n_contacts``.
    """
    from ..abm.contact import _distance_and_gradient
    from ..abm.forces import LAW_CODES, pair_term
    from ..abm.layout import pack_params
    from ..abm.neighbours import build_pairs

    pos = np.ascontiguousarray(cells["position"], dtype=np.float64)
    dirn = np.ascontiguousarray(cells["director"], dtype=np.float64)
    length = np.ascontiguousarray(cells["length"], dtype=np.float64)
    n = len(length)
    empty = np.zeros((0, 3)) if vectors else np.zeros(0)
    if n < 2:
        none = (np.zeros((0, 2), dtype=np.int64), empty)
        return none + (np.zeros(0, dtype=bool),) if signs else none
    R = params.radius
    buf = np.zeros((max(64, 8 * n), 2), dtype=np.int32)
    while True:
        count = build_pairs(pos, dirn, length, n, R, 0.0, buf)
        if count >= 0:
            break
        buf = np.zeros((2 * -count, 2), dtype=np.int32)
    law, phi_c = LAW_CODES[params.contact_law], params.smooth_angle
    prm = pack_params(params)
    out = np.zeros((4, 3))
    keep, force, pull = [], [], []
    for a in range(count):
        i, j = int(buf[a, 0]), int(buf[a, 1])
        energy = pair_term(law, pos[i], dirn[i], length[i], pos[j], dirn[j], length[j], prm,
                           out)
        if energy != 0.0:
            keep.append((i, j))
            force.append(out[0].copy())
            if signs:
                # F_ri = (-dE/dd) dd/dr_i: attractive when -dE/dd < 0
                _, gri, _, _ = _distance_and_gradient(pos[i], dirn[i], 0.5 * length[i],
                                                      pos[j], dirn[j], 0.5 * length[j], law,
                                                      phi_c, math.inf)
                pull.append(float(np.dot(out[0], gri)) < 0.0)
    pairs = np.array(keep, dtype=np.int64).reshape(-1, 2)
    f = np.array(force, dtype=np.float64).reshape(-1, 3)
    result = (pairs, (f if vectors else np.linalg.norm(f, axis=1)))
    return result + (np.array(pull, dtype=bool),) if signs else result


def nice_number(x: float, how: str = "nearest") -> float:
    """A round number (1, 2, 3 or 5 times a power of ten) near ``x`` (> 0).

    ``how``: ``nearest`` (in log scale) or ``below`` (the largest not above ``x``).
    """
    if not x > 0 or not math.isfinite(x):
        return 1.0
    exp = math.floor(math.log10(x))
    candidates = [m * 10.0 ** e for e in (exp - 1, exp, exp + 1) for m in (1, 2, 3, 5)]
    if how == "below":
        return max(c for c in candidates if c <= x * (1 + 1e-12))
    return min(candidates, key=lambda c: abs(math.log(c / x)))


@dataclass
class Scene:
    """One frame to draw.

    ``position`` (N, 3) [µm], ``director`` (N, 3), ``length`` (N,) [µm]; ``pairs``
    (M, 2) and ``force`` (M,) [pN] when forces are drawn.  ``label`` is a second caption
    line (``imported from cells.csv (segmentation CSV)``); ``force_label`` names the
    forces in the legend (for imported data: the model's contact law applied to the
    overlaps of the imported cells, not a measured force).  ``attractive`` (M,) bool
    marks the adhesive pairs (drawn in ``COLORS["adhesion"]``; None: all repulsive).
    ``substrate``: the surface the cells grow on (default the plane z = 0); ``vertical``
    is ``|n . nu| > 0.5`` with nu its normal at each cell centre.
    """

    position: np.ndarray
    director: np.ndarray
    length: np.ndarray
    radius: float
    time: float = 0.0
    pairs: np.ndarray | None = None
    force: np.ndarray | None = None
    label: str = ""
    force_label: str = "contact force"
    attractive: np.ndarray | None = None
    substrate: Substrate = field(default_factory=Substrate)
    vertical: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.position = np.asarray(self.position, dtype=np.float64).reshape(-1, 3)
        d = np.asarray(self.director, dtype=np.float64).reshape(-1, 3)
        norm = np.linalg.norm(d, axis=1, keepdims=True)
        self.director = d / np.where(norm > 0, norm, 1.0)
        self.length = np.asarray(self.length, dtype=np.float64).reshape(-1)
        if not isinstance(self.substrate, Substrate):
            raise ConfigError(f"substrate={self.substrate!r} must be a "
                              "verticalization.substrate.Substrate")
        if self.substrate.curved:
            nu = self.substrate.normal(self.position)
            self.vertical = np.abs(np.sum(self.director * nu, axis=1)) > VERTICAL_NZ
        else:
            self.vertical = np.abs(self.director[:, 2]) > VERTICAL_NZ
        if self.attractive is not None:
            self.attractive = np.asarray(self.attractive, dtype=bool).reshape(-1)

    def force_colors(self) -> np.ndarray:
        """RGB (M, 3) of the drawn pair forces: repulsive ``force``, adhesive ``adhesion``."""
        m = 0 if self.force is None else len(self.force)
        rgb = np.tile(np.array(COLORS["force"]), (m, 1))
        if self.attractive is not None and len(self.attractive) == m:
            rgb[self.attractive] = COLORS["adhesion"]
        return rgb

    @property
    def has_adhesive_forces(self) -> bool:
        return (self.force is not None and self.attractive is not None
                and bool(np.any(self.attractive)))

    @staticmethod
    def check_frame(traj, frame: int) -> int:
        """The index of frame ``frame`` (negative from the end) of ``traj``, checked."""
        n = traj.n_frames
        if n == 0:
            raise ConfigError(f"{traj.path} holds no frames to draw")
        if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)):
            raise ConfigError(f"frame {frame!r} is not an integer index")
        if not -n <= frame < n:
            raise ConfigError(f"frame {frame} is out of range: {traj.path} has {n} frames "
                              f"(allowed {-n} to {n - 1})")
        return int(frame) % n

    @classmethod
    def from_trajectory(cls, traj, frame: int = -1, forces: bool = False) -> "Scene":
        """The scene of frame ``frame`` of an open trajectory (forces recomputed)."""
        k = cls.check_frame(traj, frame)
        cells = traj.frame(k, ["position", "director", "length"])
        params = traj.params
        pairs = force = attractive = None
        if forces:
            pairs, force, attractive = pair_forces(cells, params, signs=True)
        t = traj.time(k)
        from ..io.formats.provenance import imported_from, source_label

        source = imported_from(traj.meta, traj.params_dict)
        return cls(cells["position"], cells["director"], cells["length"], params.radius, t,
                   pairs, force, label=source_label(source),
                   force_label=IMPORTED_FORCE_LABEL if source else "contact force",
                   attractive=attractive, substrate=Substrate.of(params))

    @property
    def n_cells(self) -> int:
        return int(self.length.shape[0])

    def caption(self) -> str:
        t = self.time
        when = format_duration(t, digits=2 if t >= 3600.0 else 1)
        nv = int(self.vertical.sum())
        cells = "1 cell" if self.n_cells == 1 else f"{self.n_cells} cells"
        return (f"t = {when}   {cells}, {nv} vertical"
                + (f"\n{self.label}" if self.label else ""))

    def centre(self) -> np.ndarray:
        """In-plane centre of the colony (2,) [µm]."""
        if self.n_cells == 0:
            return np.zeros(2)
        lo, hi = self.position[:, :2].min(axis=0), self.position[:, :2].max(axis=0)
        return 0.5 * (lo + hi)

    def extent(self) -> float:
        """Radius of the colony around :meth:`centre`, caps included [µm]."""
        if self.n_cells == 0:
            return 4.0 * self.radius
        c = self.centre()
        ends = np.concatenate([self.position + 0.5 * self.length[:, None] * self.director,
                               self.position - 0.5 * self.length[:, None] * self.director])
        return float(np.linalg.norm(ends[:, :2] - c, axis=1).max()) + self.radius

    def height(self) -> float:
        if self.n_cells == 0:
            return self.radius
        top = self.position[:, 2] + 0.5 * self.length * np.abs(self.director[:, 2])
        return float(top.max()) + self.radius

    def surface_centre(self) -> np.ndarray:
        """Surface coordinates (2,) [µm] of the foot of the mean cell centre (the origin
        without cells)."""
        if self.n_cells == 0:
            return np.zeros(2)
        return self.substrate.surface_xy(self.position.mean(axis=0))

    def rim_points(self, half_width: float) -> np.ndarray:
        """Points (K, 3) that a view must hold: on the plane the circle of radius
        ``half_width`` about the centre at z = 0 and at the colony's height; on a curved
        substrate the surface at distance ``half_width`` along it from
        :meth:`surface_centre` and the same points raised by the colony's thickness."""
        top = max(self.height(), 2 * self.radius)
        if not self.substrate.curved:
            c = self.centre()
            ang = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
            rim = np.column_stack([c[0] + half_width * np.cos(ang),
                                   c[1] + half_width * np.sin(ang), np.zeros_like(ang)])
            raised = rim.copy()
            raised[:, 2] = top
            return np.concatenate([rim, raised])
        pts, nu = surface_patch(self.substrate, self.surface_centre(), half_width, 16)
        if self.substrate.kind == "sphere":
            pts, nu = pts[-1], nu[-1]
        else:
            pts = np.concatenate([pts[0], pts[-1], pts[:, 0], pts[:, -1]])
            nu = self.substrate.normal(pts)
        thick = top - (float(self.substrate.distance(self.position).min())
                       if self.n_cells else 0.0) + self.radius
        out = [pts, pts + max(thick, 2 * self.radius) * nu]
        if self.n_cells:
            # the cells themselves (a pile on a small bead rises above the raised rim):
            # their end caps, widened by R along the local normal
            h = 0.5 * self.length[:, None] * self.director
            ends = np.concatenate([self.position + h, self.position - h])
            out.append(ends + self.radius * self.substrate.normal(ends))
        return np.concatenate(out)


@dataclass(frozen=True)
class Camera:
    """A view of the scene.

    ``top``: orthographic, looking down the z axis, the square ``centre ± half_width``.
    ``perspective``: a pinhole camera at ``eye`` looking at ``target`` (z up) with a
    vertical field of view ``fov`` [deg].
    """

    view: str
    centre: tuple[float, float]
    half_width: float
    eye: tuple[float, float, float] = (0.0, 0.0, 1.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    fov: float = 30.0

    @classmethod
    def frame(cls, scene: Scene, view: str = "top", elevation: float = 38.0,
              azimuth: float = -60.0, margin: float = 1.08) -> "Camera":
        """A camera that shows the whole colony of ``scene``."""
        if view not in VIEWS:
            raise ConfigError(f"view {view!r} is not known: allowed {', '.join(VIEWS)}")
        c = scene.centre()
        r = max(scene.extent(), 3.0 * scene.radius)
        if view == "top":
            return cls("top", (float(c[0]), float(c[1])), margin * r)
        fov = 30.0
        dist = 1.25 * margin * r / math.tan(math.radians(fov / 2.0))
        el, az = math.radians(elevation), math.radians(azimuth)
        target = (float(c[0]), float(c[1]), 0.25 * scene.height())
        eye = (target[0] + dist * math.cos(el) * math.cos(az),
               target[1] + dist * math.cos(el) * math.sin(az),
               target[2] + dist * math.sin(el))
        return cls("perspective", (float(c[0]), float(c[1])), margin * r, eye, target, fov)

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Right, up and forward unit vectors of a perspective camera."""
        f = np.subtract(self.target, self.eye).astype(float)
        f /= np.linalg.norm(f)
        right = np.cross(f, (0.0, 0.0, 1.0))
        right /= np.linalg.norm(right)
        up = np.cross(right, f)
        return right, up, f

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Screen coordinates (..., 2) and depth (...) of world points (..., 3).

        Top view: screen = (x, y) [µm], depth = -z.  Perspective: screen in units of
        the focal length (tan of the angle off the axis), depth along the view axis.
        """
        p = np.asarray(points, dtype=np.float64)
        if self.view == "top":
            return p[..., :2].copy(), -p[..., 2]
        right, up, f = self.basis()
        d = p - np.asarray(self.eye)
        depth = d @ f
        z = np.maximum(depth, 1e-6)
        screen = np.stack([(d @ right) / z, (d @ up) / z], axis=-1)
        return screen, depth

    def towards_camera(self, points: np.ndarray) -> np.ndarray:
        """Unit vectors from ``points`` (..., 3) towards the camera."""
        if self.view == "top":
            v = np.zeros(np.shape(points))
            v[..., 2] = 1.0
            return v
        v = np.asarray(self.eye) - np.asarray(points)
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _eye_rays(points: np.ndarray, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Origins and directions of the rays from ``points`` (N, 3) towards the camera."""
    if camera.view == "top":
        d = np.zeros_like(points)
        d[:, 2] = 1.0
        return points, d
    return points, np.asarray(camera.eye, dtype=np.float64) - points


def hidden_by_substrate(substrate: Substrate, points, camera: Camera) -> np.ndarray:
    """Which ``points`` (N, 3) the body of a bead or a fibre (cells outside a sphere or a
    cylinder) hides from the camera: the ray from the point to the eye (top view: straight
    up) meets the solid ``rho < Rs``.  Nothing is hidden on the plane or inside (the near
    wall of a droplet or a tube is not drawn)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if not substrate.curved or substrate.side == "inside" or not len(p):
        return np.zeros(len(p), dtype=bool)
    o, d = _eye_rays(p, camera)
    o = o - substrate.centre
    if substrate.kind == "cylinder":
        o, d = o.copy(), d.copy()
        o[:, 1] = d[:, 1] = 0.0
    # |o + t d|^2 = Rs^2 for some t in (0, t_max): t_max 1 for the eye, inf from above
    a = np.sum(d * d, axis=1)
    b = 2.0 * np.sum(o * d, axis=1)
    c = np.sum(o * o, axis=1) - substrate.radius ** 2
    disc = b * b - 4.0 * a * c
    ok = (disc > 0.0) & (a > 0.0)
    root = np.sqrt(np.where(ok, disc, 0.0))
    safe = np.where(a > 0.0, a, 1.0)
    t1, t2 = (-b - root) / (2.0 * safe), (-b + root) / (2.0 * safe)
    t_max = np.inf if camera.view == "top" else 1.0
    eps = 1e-9
    return ok & (t2 > eps) & (t1 < t_max) & ((t1 > eps) | (c < 0.0))


def substrate_quads(scene: Scene, camera: Camera, reach: float = 3.0, n: int = 48
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The curved substrate's surface as quads (Q, 4, 3) [µm] with their normals (Q, 3)
    (towards the cells' side), the ones the camera sees from the cells' side: about
    :meth:`Scene.surface_centre` out to ``reach`` times the camera's half width along the
    surface (at most the whole sphere, or the whole circumference of a cylinder; inside,
    half of it).  Empty on the plane."""
    sub = scene.substrate
    if not sub.curved:
        return np.zeros((0, 4, 3)), np.zeros((0, 3))
    span = reach * camera.half_width
    if sub.side == "inside":
        span = min(span, 0.5 * np.pi * sub.radius)
    pts, _ = surface_patch(sub, scene.surface_centre(), span, n)
    quads = np.stack([pts[:-1, :-1], pts[1:, :-1], pts[1:, 1:], pts[:-1, 1:]], axis=2)
    quads = quads.reshape(-1, 4, 3)
    mid = quads.mean(axis=1)
    normal = sub.normal(mid)
    facing = np.sum(normal * camera.towards_camera(mid), axis=1) > 1e-6
    return quads[facing], normal[facing]


def contact_shadows(scene: Scene, radius_factor: float = 1.05, k: int = 10,
                    lift: float = 0.02) -> np.ndarray:
    """Polygons (N, 2k+2, 3) [µm] on a curved substrate under each cell: the stadium of
    radius ``radius_factor R`` around the feet of the cell's axis ends, drawn in surface
    coordinates and raised ``lift R`` along the normal (a contact shadow: straight down to
    the surface rather than along the light, which would need the ray's surface hit)."""
    sub = scene.substrate
    half = 0.5 * scene.length[:, None] * scene.director
    feet = [sub.surface_xy(scene.position - half), sub.surface_xy(scene.position + half)]
    poly = stadium(feet[0], feet[1], radius_factor * scene.radius, k=k)
    foot = surface_point(sub, poly)
    return foot + lift * scene.radius * sub.normal(foot)


def _frames(director: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors u, v perpendicular to each director (N, 3)."""
    helper = np.zeros_like(director)
    use_x = np.abs(director[:, 0]) < 0.9
    helper[use_x, 0] = 1.0
    helper[~use_x, 1] = 1.0
    u = np.cross(director, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(director, u)
    return u, v


def capsule_mesh(position: np.ndarray, director: np.ndarray, length: np.ndarray,
                 radius: float, n_around: int = 16, n_cap: int = 4
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quad meshes of N spherocylinders.

    Returns ``vertices`` (N, V, 3) [µm], ``normals`` (N, V, 3) (unit, outward) and the
    quad ``faces`` (F, 4) indexing into each cell's V vertices (the same for every
    cell; quads at the poles are degenerate triangles).  Rings run from the bottom
    pole over the two hemispherical caps; the band between the caps' equators is the
    cylinder.
    """
    n = len(length)
    phi = np.concatenate([np.linspace(-0.5 * np.pi, 0.0, n_cap + 1),
                          np.linspace(0.0, 0.5 * np.pi, n_cap + 1)])
    shift = np.concatenate([-np.ones(n_cap + 1), np.ones(n_cap + 1)])
    psi = np.linspace(0.0, 2.0 * np.pi, n_around, endpoint=False)
    cp, sp = np.cos(phi)[:, None], np.sin(phi)[:, None]
    # Unit-sphere offsets in the local frame (rings, around, 3): (u, v, axis) components.
    local = np.stack([cp * np.cos(psi)[None, :], cp * np.sin(psi)[None, :],
                      np.broadcast_to(sp, (len(phi), n_around))], axis=-1).reshape(-1, 3)
    shift_v = np.repeat(shift, n_around)
    u, v = _frames(np.asarray(director, dtype=np.float64))
    d = np.asarray(director, dtype=np.float64)
    normals = (local[None, :, 0:1] * u[:, None, :] + local[None, :, 1:2] * v[:, None, :]
               + local[None, :, 2:3] * d[:, None, :])
    half = 0.5 * np.asarray(length, dtype=np.float64)
    vertices = (np.asarray(position, dtype=np.float64)[:, None, :] + radius * normals
                + (shift_v[None, :, None] * half[:, None, None]) * d[:, None, :])
    rings = len(phi)
    faces = []
    for a in range(rings - 1):
        for b in range(n_around):
            b2 = (b + 1) % n_around
            faces.append((a * n_around + b, a * n_around + b2, (a + 1) * n_around + b2,
                          (a + 1) * n_around + b))
    faces = np.array(faces, dtype=np.int64)
    if n == 0:
        return np.zeros((0, rings * n_around, 3)), np.zeros((0, rings * n_around, 3)), faces
    return vertices, normals, faces


def stadium(a: np.ndarray, b: np.ndarray, radius: float | np.ndarray, k: int = 10
            ) -> np.ndarray:
    """2D stadiums (the shadow or silhouette of a capsule): polygons (N, 2k + 2, 2)
    around the segments ``a``–``b`` (N, 2) at distance ``radius``."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
    r = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(a),))[:, None]
    d = b - a
    norm = np.linalg.norm(d, axis=1, keepdims=True)
    e = np.where(norm > 1e-12, d / np.where(norm > 1e-12, norm, 1.0), [[1.0, 0.0]])
    base = np.arctan2(e[:, 1], e[:, 0])[:, None]
    t = np.linspace(-0.5 * np.pi, 0.5 * np.pi, k + 1)[None, :]
    cap_b = b[:, None, :] + r[:, :, None] * np.stack([np.cos(base + t), np.sin(base + t)], -1)
    cap_a = a[:, None, :] + r[:, :, None] * np.stack([np.cos(base + t + np.pi),
                                                      np.sin(base + t + np.pi)], -1)
    return np.concatenate([cap_b, cap_a], axis=1)
