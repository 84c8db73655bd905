"""Reorientation events (Fig. 2a-c, Supplementary Fig. 5): from frames and from the engine's
table, with planted answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from test_analysis_synthetic import R, run_from
from verticalization.analysis.reorientation import (EventSet, ReorientationEvents,
                                                    ReorientationTrace, events_from_frames,
                                                    events_from_table)
from verticalization.errors import ConfigError


def _cell(x, nz, length, force, cid, birth=0.0):
    d = np.array([math.sqrt(1 - nz**2), 0.0, nz])
    return {"position": np.array([x, 0.0, R - 0.03 + 0.5 * length * nz]), "director": d,
            "length": length, "force_inplane_sum": force, "contact_torque": 0.1 * force,
            "id": cid, "birth_time": birth}


def _frames(rows_per_frame):
    frames = []
    for rows in rows_per_frame:
        frames.append({k: np.array([r[k] for r in rows]) for k in rows[0]})
    return frames


def planted_run(with_forces=True):
    """Cell 1: horizontal, force peaks at frame 2, |n_z| > 0.25 at frame 5.
    Cell 2: first seen vertical (no event).  Cell 3: never stands up."""
    nz1 = [0.0, 0.02, 0.05, 0.1, 0.2, 0.6, 0.95]
    f1 = [10.0, 30.0, 80.0, 50.0, 40.0, 20.0, 5.0]
    rows = []
    for k in range(7):
        rows.append([_cell(0.0, nz1[k], 1.0 + 0.1 * k, f1[k], 1, birth=-120.0),
                     _cell(5.0, 0.9, 1.5, 100.0, 2),
                     _cell(10.0, 0.01, 2.0, 200.0, 3)])
    frames = _frames(rows)
    if not with_forces:
        for f in frames:
            del f["force_inplane_sum"], f["contact_torque"]
    return run_from(np.arange(7) * 60.0, frames, division_length=3.6)


def test_event_from_frames_is_at_the_force_peak_before_crossing():
    ev = events_from_frames(planted_run())
    assert len(ev) == 1
    assert ev.ids.tolist() == [1]
    assert ev.times[0] == 120.0
    assert ev.lengths[0] == pytest.approx(1.2)
    per = 2 * 1.2 * math.sqrt(1 - 0.05**2) + 2 * math.pi * R
    assert ev.pressures[0] == pytest.approx(80.0 / per)
    assert ev.torques[0] == pytest.approx(8.0)
    assert ev.birth_times[0] == -120.0
    assert ev.division_length == 3.6


def test_event_from_frames_without_forces_is_the_last_horizontal_frame():
    ev = events_from_frames(planted_run(with_forces=False))
    assert ev.times.tolist() == [240.0]
    assert math.isnan(ev.pressures[0])


def test_frames_without_ids_are_refused():
    run = planted_run()
    frames = [{k: v for k, v in run.frame(i).items() if k != "id"} for i in range(7)]
    with pytest.raises(ConfigError, match="id"):
        events_from_frames(run_from(run.times, frames))


def _table_run():
    # Cell 5 is born from a vertical mother (row to drop), cell 7 from a horizontal one.
    divisions = {"time": np.array([100.0, 300.0]), "parent": np.array([1, 2]),
                 "child_a": np.array([5, 7]), "child_b": np.array([6, 8]),
                 "position": np.zeros((2, 3)),
                 "director": np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])}
    reo = {"id": np.array([5, 7, 0]), "time": np.array([100.0, 420.0, 50.0]),
           "position": np.array([[1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]]),
           "length": np.array([1.0, 1.4, 1.8]), "force_inplane_sum": np.array([5.0, 6, 7]),
           "pressure": np.array([1.0, 2.0, 3.0]), "torque": np.array([0.5, 1.0, 2.0]),
           "nz": np.array([1.0, 0.01, 0.02]), "time_vertical": np.array([100.0, 450, 60])}
    frame = {"position": np.array([[0.0, 0.0, R - 0.03], [3.0, 0.0, R - 0.03]]),
             "director": np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
             "length": np.array([1.0, 3.0])}
    return run_from([0.0, 600.0], [frame, frame], division_length=3.6,
                    events={"divisions": divisions, "reorientations": reo})


def test_table_events_drop_daughters_born_vertical():
    run = _table_run()
    ev = events_from_table(run)
    assert ev.ids.tolist() == [7, 0]
    assert ev.birth_times.tolist() == [300.0, 0.0]   # the founder is born at 0
    assert ev.extra["time_vertical"].tolist() == [450.0, 60.0]
    assert np.allclose(ev.centres, [[1.5, 0.0], [1.5, 0.0]])
    assert len(events_from_table(run, drop_born_vertical=False)) == 3


def test_statistics_of_reorientation_events():
    a = ReorientationEvents(division_window=150.0).compute(_table_run())
    assert a.n_events == 2
    assert a.mean_reorientation_length == pytest.approx(1.6)
    assert a.mean_horizontal_length == pytest.approx(2.0)   # lengths 1 and 3, two frames
    assert a.time_since_birth.tolist() == [120.0, 50.0]
    assert a.share_after_division == 1.0
    b = ReorientationEvents(division_window=60.0).compute(_table_run())
    assert b.share_after_division == 0.5
    both = ReorientationEvents.combine([a, b])
    assert both.n_events == 4 and len(both.event_sets) == 2
    for kind in ("pressure", "torque", "lengths", "division"):
        assert a.plot(kind=kind).get_xlabel()
    with pytest.raises(ConfigError):
        a.plot(kind="nope")


def test_binned_means_of_pressure_and_log_torque():
    rng = np.random.default_rng(0)
    n = 400
    lengths = rng.uniform(1.0, 3.0, n)
    es = EventSet(np.arange(n) * 10.0, np.zeros((n, 2)), np.zeros(2), 3.6, lengths,
                  10.0 * lengths, lengths**2, np.zeros(n))
    a = ReorientationEvents.from_event_sets([es], length_bins=np.arange(1.0, 3.01, 0.5))
    assert a.n_events == n and math.isnan(a.mean_horizontal_length)
    centres = np.array([1.25, 1.75, 2.25, 2.75])
    assert a.mean_pressure_by_length == pytest.approx(10.0 * centres, rel=0.03)
    assert a.mean_log_torque_by_length == pytest.approx(2 * np.log10(centres), abs=0.03)


def test_trace_of_one_cell():
    tr = ReorientationTrace(cell_id=1).compute(planted_run())
    assert tr.times.size == 7
    assert tr.time_vertical == 300.0          # first frame with |n_z| > 0.25
    assert tr.forces[2] == 80.0
    assert tr.plot().get_xlabel().startswith("time since")
