"""Footprint areas against exact stadium geometry."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from verticalization import ConfigError
from verticalization.analysis.footprint import basal_radius, footprint_area

R = 0.8


def stadium_area(length: float, nz: float, radius: float = R) -> float:
    """Exact area 2 R L + π R² of one footprint, L = l sqrt(1 - n_z²)."""
    return 2.0 * radius * length * math.sqrt(1.0 - nz * nz) + math.pi * radius**2


def random_cell(rng: np.random.Generator, tilt: bool = True):
    phi = rng.uniform(0.0, 2.0 * math.pi)
    nz = rng.uniform(-0.95, 0.95) if tilt else 0.0
    s = math.sqrt(1.0 - nz * nz)
    director = np.array([[s * math.cos(phi), s * math.sin(phi), nz]])
    position = np.array([[*rng.uniform(-5.0, 5.0, 2), rng.uniform(0.5, 1.0)]])
    return position, director, float(rng.uniform(0.5, 3.5)), nz


def test_one_stadium_is_exact_up_to_sampling():
    rng = np.random.default_rng(0)
    for _ in range(20):
        position, director, length, nz = random_cell(rng, tilt=bool(rng.integers(2)))
        exact = stadium_area(length, nz)
        assert footprint_area(position, director, [length], R) == pytest.approx(exact, rel=1e-2)
        assert footprint_area(position, director, [length], R, R / 80) == pytest.approx(
            exact, rel=2e-3)


def test_vertical_cell_is_a_disc_and_axis_aligned_cells():
    area = footprint_area([[1.0, 2.0, 1.8]], [[0.0, 0.0, -1.0]], [2.0], R, R / 100)
    assert area == pytest.approx(math.pi * R**2, rel=1e-3)
    assert basal_radius([[1.0, 2.0, 1.8]], [[0.0, 0.0, 1.0]], [2.0], R, R / 100) == pytest.approx(
        R, rel=1e-3)
    for director in ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]):
        area = footprint_area([[0.3, -0.2, 0.77]], [director], [2.0], R, R / 100)
        assert area == pytest.approx(stadium_area(2.0, 0.0), rel=1e-3)


def test_converges_with_resolution():
    rng = np.random.default_rng(1)
    cells = [random_cell(rng) for _ in range(12)]
    errors = []
    for pixels_per_radius in (5, 20, 80):
        err = [abs(footprint_area(p, n, [l], R, R / pixels_per_radius) - stadium_area(l, nz))
               / stadium_area(l, nz) for p, n, l, nz in cells]
        errors.append(float(np.mean(err)))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 5e-4


def test_disjoint_cells_add_and_identical_cells_do_not():
    rng = np.random.default_rng(2)
    cells = [random_cell(rng) for _ in range(4)]
    position = np.concatenate([p + [20.0 * k, 0.0, 0.0] for k, (p, _, _, _) in enumerate(cells)])
    director = np.concatenate([n for _, n, _, _ in cells])
    length = np.array([l for _, _, l, _ in cells])
    singles = [footprint_area(position[k:k + 1], director[k:k + 1], length[k:k + 1], R)
               for k in range(4)]
    assert footprint_area(position, director, length, R) == pytest.approx(sum(singles), rel=1e-12)
    same = footprint_area(np.repeat(position[:1], 5, 0), np.repeat(director[:1], 5, 0),
                          np.repeat(length[:1], 5), R)
    assert same == pytest.approx(singles[0], rel=1e-12)


def test_crossed_cells_overlap_in_a_square():
    """Two perpendicular horizontal cells crossing at their centres (L >= 2R) overlap in a
    2R x 2R square: union = 2 (2 R L + π R²) - 4 R²."""
    length = 2.5
    exact = 2.0 * stadium_area(length, 0.0) - 4.0 * R**2
    area = footprint_area([[0.0, 0.0, 0.8], [0.0, 0.0, 0.8]],
                          [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [length, length], R, R / 80)
    assert area == pytest.approx(exact, rel=1e-3)
    # Rotating the pair by an arbitrary angle changes nothing but the sampling.
    c, s = math.cos(0.7), math.sin(0.7)
    area = footprint_area([[3.0, 1.0, 0.8], [3.0, 1.0, 0.8]], [[c, s, 0.0], [-s, c, 0.0]],
                          [length, length], R, R / 80)
    assert area == pytest.approx(exact, rel=1e-3)


def test_empty_and_bad_input():
    assert footprint_area(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), R) == 0.0
    assert basal_radius(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), R) == 0.0
    with pytest.raises(ConfigError, match=r"\(N, 3\)"):
        footprint_area(np.zeros((2, 2)), np.zeros((2, 2)), np.ones(2), R)
    with pytest.raises(ConfigError, match="director"):
        footprint_area(np.zeros((2, 3)), np.zeros((3, 3)), np.ones(2), R)
    with pytest.raises(ConfigError, match="radius"):
        footprint_area(np.zeros((1, 3)), [[1.0, 0, 0]], [1.0], -1.0)
    with pytest.raises(ConfigError, match="resolution"):
        footprint_area(np.zeros((1, 3)), [[1.0, 0, 0]], [1.0], R, 0.0)


def test_ten_thousand_cells_are_fast():
    rng = np.random.default_rng(3)
    n = 10_000
    position = np.c_[rng.uniform(-40.0, 40.0, (n, 2)), np.full(n, 0.8)]
    director = rng.normal(size=(n, 3))
    director /= np.linalg.norm(director, axis=1, keepdims=True)
    start = time.perf_counter()
    length = rng.uniform(1.0, 2.6, n)
    area = footprint_area(position, director, length, R)
    assert time.perf_counter() - start < 10.0  # about 0.4 s on one core
    box = (80.0 + 2.0 * (R + 1.3)) ** 2
    total = sum(stadium_area(l, nz) for l, nz in zip(length, director[:, 2]))
    assert 0.9 * box < area < min(box, total)  # a dense layer covers nearly all of its box
