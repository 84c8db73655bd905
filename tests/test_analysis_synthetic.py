"""Synthetic biofilms with known answers for the analysis tests (builders and their checks).

The builders place cells deterministically in 1-µm annuli about the origin, so
that the number of cells in each annulus, hence its density, is known:
vertical cells stand on the surface (``n = z``), horizontal ones lie
tangentially.  They are imported by the other ``test_analysis_*`` modules.
"""

from __future__ import annotations

import numpy as np

from verticalization.analysis.data import RunData

R = 0.8  # cell radius [µm]
DELTA = 0.03  # penetration into the surface [µm]


def annulus_count(rho: float, k: int, dr: float = 1.0) -> int:
    """Cells of density ``rho`` [1/µm²] in the annulus [k dr, (k+1) dr]."""
    return int(round(rho * np.pi * dr**2 * ((k + 1) ** 2 - k**2)))


def cells_on_ring(n: int, radius: float, vertical: bool, length: float, phase: float = 0.0,
                  centre=(0.0, 0.0)) -> dict[str, np.ndarray]:
    """``n`` cells evenly spaced on a ring, vertical or tangential-horizontal."""
    phi = phase + 2 * np.pi * (np.arange(n) + 0.5) / max(n, 1)
    x = centre[0] + radius * np.cos(phi)
    y = centre[1] + radius * np.sin(phi)
    if vertical:
        z = np.full(n, R - DELTA + 0.5 * length)
        d = np.tile([0.0, 0.0, 1.0], (n, 1))
    else:
        z = np.full(n, R - DELTA)
        d = np.stack([-np.sin(phi), np.cos(phi), np.zeros(n)], axis=1)
    return {"position": np.stack([x, y, z], axis=1), "director": d,
            "length": np.full(n, float(length))}


def merge(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    keys = parts[0].keys()
    return {k: np.concatenate([p[k] for p in parts]) for k in keys}


def step_colony(rho_v: float, rho_h: float, r1: int, r2: int, length_h: float = 1.5,
                length_v: float = 1.5, dr: float = 1.0, phase: float = 0.0):
    """Vertical cells at density rho_v for r < r1, horizontal at rho_h for r1 < r < r2
    (radii in units of dr, integer); returns the frame and the per-annulus counts."""
    parts, counts = [], []
    for k in range(r2):
        vertical = k < r1
        n = annulus_count(rho_v if vertical else rho_h, k, dr)
        counts.append((n, vertical))
        if n:
            parts.append(cells_on_ring(n, (k + 0.5) * dr, vertical,
                                       length_v if vertical else length_h, phase + 0.1 * k))
    return merge(parts), counts


def run_from(times, frames, name="synthetic", **kw) -> RunData:
    return RunData(times, frames, R, name=name, **kw)


def test_step_colony_counts():
    frame, counts = step_colony(0.4, 0.2, 3, 6)
    assert frame["position"].shape[0] == sum(n for n, _ in counts)
    r = np.hypot(frame["position"][:, 0], frame["position"][:, 1])
    for k, (n, _) in enumerate(counts):
        assert np.count_nonzero((r >= k) & (r < k + 1)) == n


def test_builder_cells_touch_the_surface():
    from verticalization.analysis.cells import on_surface

    frame, _ = step_colony(0.4, 0.2, 3, 6)
    assert on_surface(frame, R, 0.0).all()
