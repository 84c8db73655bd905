"""The compression threshold of one cell under recorded contact forces (Suppl. Fig. 6):
uniform pressure against the closed form, analytic point loads, symmetries."""

from __future__ import annotations

import math

import numpy as np
import pytest

from verticalization import preset
from verticalization.theory import closed_forms as cf
from verticalization.theory.contact_threshold import contact_threshold, uniform_contacts
from verticalization.theory.model_cell import ModelCell


@pytest.fixture(scope="module")
def params():
    return preset("paper")


@pytest.mark.parametrize("l", [1.0, 1.6, 3.0])
def test_uniform_pressure_gives_the_closed_form_p_t(params, l):
    cell = ModelCell.from_params(params, l=l)
    f, a, s = uniform_contacts(cell, pressure=7.0)
    res = contact_threshold(cell, f, a, s)
    p_t = cf.compression_threshold(l, cell.R, cell.E_cyl, cell.E_sph, cell.S_cyl, cell.S_sph)
    assert res.pressure == pytest.approx(p_t, rel=1e-6)
    assert res.scale == pytest.approx(p_t / 7.0, rel=1e-6)
    assert res.total_force == pytest.approx(7.0 * (2 * l + 2 * math.pi * cell.R), rel=1e-9)
    assert np.allclose(res.net_force, 0.0, atol=1e-9) and abs(res.net_torque) < 1e-9
    assert abs(res.mode[1]) > 0.99            # the tilt mode goes first (the Supplement)


def test_two_side_loads_at_the_centre_destabilise_the_height(params):
    """Forces F at s = 0 on both sides: each piston moves in by h²/(4R), so W_zz = F/R
    and no tilt stiffness is lost: the height goes unstable at F* = k_z R."""
    l = 1.6
    cell = ModelCell.from_params(params, l=l)
    res = contact_threshold(cell, [5.0, 5.0], [-math.pi / 2, math.pi / 2], [0.0, 0.0])
    k_z = cf.vertical_stiffness(l, cell.R, cell.E_cyl, cell.S_cyl)
    assert res.pressure == pytest.approx(2 * k_z * cell.R / (2 * l + 2 * math.pi * cell.R),
                                         rel=1e-4)
    assert abs(res.mode[0]) > 0.99


def test_rescaling_and_mirror_symmetry(params):
    rng = np.random.default_rng(5)
    l = 2.0
    cell = ModelCell.from_params(params, l=l)
    f = rng.uniform(1.0, 10.0, 8)
    s = rng.uniform(-l / 2, l / 2, 8)
    a = np.where(rng.uniform(size=8) < 0.5, -math.pi / 2, math.pi / 2)
    base = contact_threshold(cell, f, a, s)
    assert contact_threshold(cell, 3.0 * f, a, s).pressure == pytest.approx(base.pressure,
                                                                             rel=1e-8)
    # mirror x -> -x (s -> -s, a -> pi - a) and y -> -y (a -> -a)
    assert contact_threshold(cell, f, math.pi - a, -s).pressure == pytest.approx(
        base.pressure, rel=1e-6)
    assert contact_threshold(cell, f, -a, s).pressure == pytest.approx(base.pressure,
                                                                        rel=1e-6)
    # loads concentrated at the ends tilt the cell more easily than a uniform pressure
    ends = contact_threshold(cell, [5.0, 5.0], [0.0, math.pi], [-l / 2, l / 2])
    p_t = cf.compression_threshold(l, cell.R, cell.E_cyl, cell.E_sph, cell.S_cyl, cell.S_sph)
    assert 0.0 < ends.pressure < p_t


def test_bad_records_fail_clearly(params):
    from verticalization.errors import ConfigError

    cell = ModelCell.from_params(params, l=1.0)
    with pytest.raises(ConfigError, match="same length"):
        contact_threshold(cell, [1.0, 2.0], [0.0], [0.0])
    with pytest.raises(ConfigError, match=">= 0"):
        contact_threshold(cell, [-1.0], [0.0], [0.0])
