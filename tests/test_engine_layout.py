"""The declared engine layout: derived constants, an extended layout through checkpoint and
resume, and force terms chosen by a parameter (an attractive pair law is kept)."""

import json

import numpy as np
import pytest

from verticalization import ConfigError, preset
from verticalization.abm import layout as lay
from verticalization.abm.forces import pair_term, velocities
from verticalization.abm.layout import ENGINE, Column
from verticalization.abm.neighbours import build_pairs
from verticalization.abm.simulation import Simulation
from verticalization.io.layout import EVENT_COLUMNS as FILE_EVENT_COLUMNS


def test_constants_and_file_columns_derive_from_the_declarations():
    # offsets are the running sums of the declared widths
    cols = ENGINE.columns("cell_float")
    assert lay.C_EXT == sum(c.width for c in cols[:[c.name for c in cols].index("external_force")])
    assert lay.N_CF == sum(c.width for c in cols) == 20  # 18 + the recorder's 2
    assert lay.N_PRM == len(lay.PARAMETERS) == len(lay.pack_params(preset("paper")))
    for kind, columns in lay.EVENTS.items():
        assert list(FILE_EVENT_COLUMNS[kind]) == [c.name for c in columns]
        assert ENGINE.width(kind) == sum(c.width for c in columns)
    assert FILE_EVENT_COLUMNS["divisions"]["position"][0] == (3,)
    assert FILE_EVENT_COLUMNS["divisions"]["parent"][1] == np.int64
    with pytest.raises(ValueError, match="twice"):
        ENGINE.extended(cell_float=(Column("birth_time", 1, "s", "again"),))


def _extended():
    return ENGINE.extended(
        cell_float=(Column("test_tag", 2, "-", "a test-only field", init=7.5),),
        cell_int=(Column("test_flag", 1, "-", "a test-only flag", init=3),),
    )


def test_extended_layout_round_trips_through_checkpoint_and_resume():
    p = preset("paper")
    layout = _extended()
    ref = Simulation(p, seed=9, layout=layout)
    assert ref.cf.shape[1] == lay.N_CF + 2 and ref.ci.shape[1] == lay.N_CI + 1
    o = layout.offset("cell_float", "test_tag")
    assert np.all(ref.cf[0, o:o + 2] == 7.5)  # the declared newborn value
    ref.advance_to(1800.0)
    ref.cf[0, o:o + 2] = (1.25, -2.5)       # a value only the checkpoint can carry
    arrays, _ = ref.checkpoint()
    stored = json.loads(arrays["layout"].tobytes())
    assert ["test_tag", 2] in stored["cf"] and ["test_flag", 1] in stored["ci"]
    resumed = Simulation.from_checkpoint(p, 9, arrays, layout=layout)
    assert np.array_equal(resumed.cf[:1, o:o + 2], [[1.25, -2.5]])
    assert resumed.ci[0, layout.offset("cell_int", "test_flag")] == 3
    ref.advance_to(2.5 * 3600)
    resumed.advance_to(2.5 * 3600)
    a, b = ref.cells(), resumed.cells()
    assert len(a["id"]) > 4
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    # daughters got the declared init value; the carried column survived in its cell
    assert np.array_equal(ref.cf[:ref.n_cells], resumed.cf[:resumed.n_cells])
    assert np.all(ref.cf[1:ref.n_cells, o] == 7.5)
    # the engine's own layout reads the extended checkpoint by name (extra columns dropped)
    plain = Simulation.from_checkpoint(p, 9, arrays)
    assert plain.cf.shape[1] == lay.N_CF
    assert np.array_equal(plain.cf[:plain.n_cells], arrays["cf"][:, :lay.N_CF])


def test_checkpoint_without_a_stored_layout_reads_as_the_first_schema():
    p = preset("paper")
    sim = Simulation(p, seed=2)
    sim.advance_to(900.0)
    arrays, _ = sim.checkpoint()
    legacy = {k: v for k, v in arrays.items() if k != "layout"}
    legacy["ist"] = legacy["ist"][:14]  # the integer state of schema 1
    again = Simulation.from_checkpoint(p, 2, legacy)
    assert np.array_equal(again.ist[:14], arrays["ist"][:14])
    assert again.time == sim.time


def test_a_layout_that_moves_the_engine_columns_is_refused():
    moved = lay.Layout(dict(ENGINE.tables, cell_float=ENGINE.columns("cell_float")[1:]))
    with pytest.raises(ConfigError, match="layout"):
        Simulation(preset("paper"), layout=moved)


def _well_prm(depth=50.0):
    p = preset("paper", noise=0.0)
    prm = lay.pack_params(p)
    prm[lay.P_LAW] = lay.LAW_CODES["test_well"]
    prm[lay.P_WELL_DEPTH] = depth
    return p, prm


def test_attractive_test_law_has_negative_energy_and_its_gradient():
    p, prm = _well_prm()
    R, w = p.radius, prm[lay.P_WELL_WIDTH]
    ri, ni = np.array([0.0, 0.0, 0.7]), np.array([1.0, 0.1, 0.05])
    rj, nj = np.array([0.3, 2 * R + 0.4 * w, 0.72]), np.array([0.9, -0.2, 0.0])
    ni, nj = ni / np.linalg.norm(ni), nj / np.linalg.norm(nj)
    out = np.zeros((4, 3))
    e = pair_term(2, ri, ni, 1.5, rj, nj, 1.2, prm, out)
    assert e < 0.0
    h = 1e-6
    q = [ri, ni, rj, nj]
    for a in range(4):
        for k in range(3):
            plus = [x.copy() for x in q]
            minus = [x.copy() for x in q]
            plus[a][k] += h
            minus[a][k] -= h
            scratch = np.zeros((4, 3))
            ep = pair_term(2, plus[0], plus[1], 1.5, plus[2], plus[3], 1.2, prm, scratch)
            em = pair_term(2, minus[0], minus[1], 1.5, minus[2], minus[3], 1.2, prm, scratch)
            assert out[a, k] == pytest.approx(-(ep - em) / (2 * h), rel=1e-5, abs=1e-6)


def test_attractive_pair_is_not_dropped_by_the_assembly():
    p, prm = _well_prm()
    R, w = p.radius, prm[lay.P_WELL_WIDTH]
    z = R - p.delta0
    gap = 2 * R + 0.5 * w          # beyond Hertz contact, inside the well: attraction
    pos = np.array([[0.0, 0.0, z], [0.0, gap, z]])
    dirs = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    lengths = np.array([1.5, 1.5])
    pairs = np.zeros((8, 2), dtype=np.int32)
    npairs = build_pairs(pos, dirs, lengths, 2, 0.5 * (2 * R + w), prm[lay.P_SKIN], pairs)
    assert npairs == 1
    v = np.zeros((2, 6))
    diag = np.zeros((2, lay.N_DIAG))
    energy_well = velocities(pos, dirs, lengths, 2, pairs, npairs, prm, np.zeros((2, 6)), v,
                             diag, np.zeros((4, 3)))
    prm0 = prm.copy()
    prm0[lay.P_WELL_DEPTH] = 0.0
    v0 = np.zeros((2, 6))
    energy_free = velocities(pos, dirs, lengths, 2, pairs, npairs, prm0, np.zeros((2, 6)), v0,
                             np.zeros((2, lay.N_DIAG)), np.zeros((4, 3)))
    assert energy_well < energy_free
    assert v[0, 1] > 0 and v[1, 1] < 0            # pulled towards each other (y)
    assert v0[0, 1] == 0 and v0[1, 1] == 0        # no force without the well
    assert diag[0, lay.D_NCONTACT] == 1 and diag[0, lay.D_FORCE + 1] > 0
    # and in the engine: the pair closes its gap
    sim = Simulation.from_cells(p, pos, dirs, lengths, seed=1)
    sim.prm[:] = prm
    sim.advance_to(60.0)
    assert sim.pos[1, 1] - sim.pos[0, 1] < gap - 0.1 * w
