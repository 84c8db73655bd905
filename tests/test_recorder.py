"""The engine's event recorder (abm/events.py): per-event traces in per-cell ring buffers
and contact records at the force peak, on planted configurations and a real colony."""

from __future__ import annotations

import math

import numpy as np
import pytest

from verticalization import preset
from verticalization.abm import layout as lay
from verticalization.abm.recording import RecordSettings
from verticalization.abm.simulation import Simulation
from verticalization.analysis.probe import ProbeResult, contact_records, probe_events
from verticalization.errors import ConfigError

DT_MAX = 0.25
P = preset("paper", noise=0.0, dt_max=DT_MAX)  # short steps: samples close to their times
R = P.radius


def lifted_pair(record, lift=16.6, overlap=0.08):
    """Cell 0 along x, pressed side by side by cell 1 (overlap [µm]), with an external
    director force ``lift`` [pN µm] along +z that tilts it up (the event); cell 2 far away
    (never touches, never reoriented)."""
    z = R - P.delta0
    pos = [[0.0, 0.0, z], [0.0, 2 * R - overlap, z], [40.0, 0.0, z]]
    sim = Simulation.from_cells(P, pos, [[1, 0, 0]] * 3, [1.5, 1.5, 1.5],
                                growth_rate=[1e-9] * 3, record=record)
    sim.set_external_force(0, director_force=(0.0, 0.0, lift))
    return sim


def trace_of(sim, cid):
    tr = sim.event_table("traces")
    sel = tr["id"] == cid
    return {k: v[sel] for k, v in tr.items()}


@pytest.fixture(scope="module")
def long_run():
    sim = lifted_pair("2s,10min,30s")
    sim.advance_to(120.0)
    return sim


def test_event_fires_and_its_trace_runs_from_birth_to_after_the_event(long_run):
    sim = long_run
    ev = sim.event_table("reorientations")
    assert ev["id"].tolist() == [0]
    tv = float(ev["time_vertical"][0])
    tr = trace_of(sim, 0)
    t = tr["time"]
    # Birth sample, the first state at or after every multiple of 2 s (the steps are not
    # shortened for the recorder: within one step of it), the event's own state, then 30 s
    # after it.
    assert t[0] == pytest.approx(0.0, abs=1e-3)
    pre = t[t <= tv + 1e-6]
    assert pre[-1] == pytest.approx(tv, abs=1e-3)
    grid = pre[:-1]
    lag = grid - 2.0 * np.arange(grid.size)
    assert np.all(lag >= -1e-3) and np.all(lag <= DT_MAX + 1e-3)
    assert tv - grid[-1] < 2.0 + DT_MAX
    post = t[t > tv + 1e-6]
    assert post.size == pytest.approx(15, abs=1)
    assert post[-1] >= tv + 30.0 - 1e-6 and post[-1] < tv + 32.0 + DT_MAX
    assert np.all(np.diff(t) > 0)
    # |n_z| crosses 0.25 exactly at the event's sample; the distant cell 2 left no rows.
    assert tr["nz"][t <= tv - 1e-6].max() <= 0.25 < tr["nz"][np.argmin(abs(t - tv))]
    assert not np.any(sim.event_table("traces")["id"] == 2)


def test_trace_values_are_the_event_definitions(long_run):
    """Pressure = force / footprint perimeter; the peak row equals the largest force sum."""
    sim = long_run
    tr = trace_of(sim, 0)
    ev = sim.event_table("reorientations")
    l = 1.5 + 0.0  # growth rate 1e-9/s: the length stays 1.5 µm to 1e-6
    per = 2 * l * np.sqrt(1 - tr["nz"] ** 2) + 2 * math.pi * R
    assert np.allclose(tr["pressure"], tr["force_inplane_sum"] / per, rtol=1e-5)
    pre = tr["time"] <= ev["time_vertical"][0] + 1e-6
    assert ev["force_inplane_sum"][0] >= tr["force_inplane_sum"][pre].max() * (1 - 1e-6)


def test_ring_buffer_keeps_the_last_samples_in_order(long_run):
    """A buffer of 5 samples commits the newest 5 of the unbounded trace, oldest first."""
    short = lifted_pair("2s,8s,30s")        # ceil(8 / 2) + 1 = 5 samples
    assert short.record.buffer_length == 5
    short.advance_to(120.0)
    full, cut = trace_of(long_run, 0), trace_of(short, 0)
    tv = float(long_run.event_table("reorientations")["time_vertical"][0])
    pre_full = {k: v[full["time"] <= tv + 1e-6] for k, v in full.items()}
    pre_cut = {k: v[cut["time"] <= tv + 1e-6] for k, v in cut.items()}
    assert pre_full["time"].size > 10       # the long buffer did not wrap ...
    assert pre_cut["time"].size == 5        # ... the short one did, several times
    for k in ("time", "force_inplane_sum", "pressure", "torque", "nz"):
        assert np.array_equal(pre_cut[k], pre_full[k][-5:]), k
    # The after-trace does not depend on the buffer length.
    assert np.array_equal(cut["time"][cut["time"] > tv + 1e-6],
                          full["time"][full["time"] > tv + 1e-6])


def test_recording_does_not_change_the_dynamics_and_off_writes_nothing(long_run):
    off = lifted_pair("off")
    off.advance_to(120.0)
    for key in ("pos", "dirn", "length"):
        assert np.array_equal(getattr(off, key)[:3], getattr(long_run, key)[:3]), key
    assert off.stats["steps"] == long_run.stats["steps"]
    assert len(off.event_table("reorientations")["id"]) == 1
    assert len(off.event_table("traces")["id"]) == 0
    assert len(off.event_table("contacts")["id"]) == 0
    assert off.trace.nbytes < 100


def test_contact_record_is_the_peak_state_contacts(long_run):
    """At the peak (the first state: the pressed pair relaxes apart) the record holds the
    one neighbour, with the force sum of the event row, perpendicular to the cell's axis,
    applied at its middle, and equals the probe's Python computation at that state."""
    sim = long_run
    ev = sim.event_table("reorientations")
    co = sim.event_table("contacts")
    assert co["id"].tolist() == [0] and co["neighbour"].tolist() == [1]
    assert ev["time"][0] == 0.0
    assert co["force"][0] == pytest.approx(ev["force_inplane_sum"][0], rel=1e-12)
    assert co["force"][0] > 1.0
    assert abs(abs(co["angle"][0]) - math.pi / 2) < 1e-6
    assert co["angle"][0] < 0                      # pushed towards -y, away from cell 1
    assert abs(co["position"][0]) < 1e-6
    fresh = lifted_pair("2s,10min,30s")
    ids, force, angle, where = contact_records(fresh, 0)
    assert ids.tolist() == [1]
    assert force[0] == pytest.approx(co["force"][0], rel=1e-9)
    assert angle[0] == pytest.approx(co["angle"][0], abs=1e-9)
    assert where[0] == pytest.approx(co["position"][0], abs=1e-9)


def test_contact_record_off_axis_point_of_application():
    """A neighbour touching one end of the cell: the point of application lies there."""
    z = R - P.delta0
    pos = [[0.0, 0.0, z], [1.0, 2 * R - 0.08, z]]   # cell 1 shifted by +1 µm along x
    sim = Simulation.from_cells(P, pos, [[1, 0, 0], [1, 0, 0]], [2.0, 2.0],
                                growth_rate=[1e-9] * 2, record="2s,10min,30s")
    sim.set_external_force(0, director_force=(0.0, 0.0, 60.0))
    ids, force, angle, where = contact_records(Simulation.from_cells(
        P, pos, [[1, 0, 0], [1, 0, 0]], [2.0, 2.0], growth_rate=[1e-9] * 2), 0)
    sim.advance_to(60.0)
    co = sim.event_table("contacts")
    assert len(co["id"]) >= 1 and co["id"][0] == 0
    assert where[0] > 0.2                            # towards +x, where cell 1 is
    assert co["position"][0] == pytest.approx(where[0], abs=1e-9)


def test_engine_trace_equals_the_probe_on_the_same_run():
    """The probe steps advance_to every 2 s on a recording simulation: at the probe's
    sample times the engine sampled the very same states.  (atol 1e-6: the trajectory with
    reorientation events in the window; the preset's tolerance gives another one.)"""
    p = preset("paper", l0=1.0, atol=1e-6)
    sim = Simulation(p, seed=2, record="2s,10min,60s")
    sim.advance_to(3.0 * 3600)
    probe = probe_events(p, 2, 3.0 * 3600, 3.0 * 3600 + 1200.0, cadence=2.0, after=60.0,
                         buffer=600.0, sim=sim)
    eng = sim.event_table("traces")
    ev = sim.event_table("reorientations")
    assert len(probe) >= 1, "no event in the window: choose another seed"
    assert set(probe.events["id"]) <= set(ev["id"])
    key = {(int(c), round(float(t), 3)): k for k, (c, t) in enumerate(zip(eng["id"],
                                                                          eng["time"]))}
    matched = 0
    for k in range(len(probe)):
        cid = int(probe.events["id"][k])
        sel = probe.traces["event"] == k
        for j in np.flatnonzero(sel):
            t = float(probe.traces["time"][j])
            e = key.get((cid, round(t, 3)))
            if e is None:
                continue  # before the engine's window or after its trace
            matched += 1
            for col in ("force_inplane_sum", "pressure", "torque", "nz"):
                assert eng[col][e] == pytest.approx(probe.traces[col][j], rel=2e-6,
                                                    abs=1e-5), (cid, t, col)
    assert matched >= 20


def test_checkpoint_resume_with_recording_is_bit_identical():
    def go(split, resume):
        sim = lifted_pair("2s,8s,30s", lift=LIFT)
        sim.advance_to(split)
        first = {k: sim.event_table(k) for k in ("traces", "contacts", "reorientations")}
        if resume:  # the external load is a cell column: it travels in the checkpoint
            sim = Simulation.from_checkpoint(P, 0, sim.checkpoint()[0])
        sim.advance_to(150.0)
        if not resume:
            first = {k: {c: v[:0] for c, v in t.items()} for k, t in first.items()}
        return sim, first

    LIFT = 16.6
    probe, _ = go(1.0, False)
    tv = float(probe.event_table("reorientations")["time_vertical"][0])
    assert tv > 24.0
    split = 2.0 * round(tv / 4.0) + 0.3             # mid-way, the buffer full and wrapped
    ref, _ = go(split, False)
    res, first = go(split, True)
    for kind in ("traces", "contacts", "reorientations"):
        a = ref.event_table(kind)
        b = {k: np.concatenate([first[kind][k], v]) for k, v in res.event_table(kind).items()}
        for col in a:
            assert np.array_equal(a[col], b[col]), (kind, col)
    assert res.record == ref.record
    assert np.array_equal(res.pos[:3], ref.pos[:3])
    # the state itself, ring-buffer heads included, is the uninterrupted one while the
    # trace is still open: at the split the buffer is full and has wrapped, so refilling it
    # from slot 0 would rotate the buffer and its head
    sim = lifted_pair("2s,8s,30s", lift=LIFT)
    sim.advance_to(split)
    saved = sim.checkpoint()[0]
    assert sim.ci[0, lay.I_TR_COUNT] == sim.trace.shape[1] and sim.ci[0, lay.I_TR_HEAD] != 0
    resumed = Simulation.from_checkpoint(P, 0, saved)
    for s in (sim, resumed):
        s.advance_to(split + 5.0)
    assert sim.ci[0, lay.I_TR_COUNT] > 0                # the trace still open
    a, b = sim.checkpoint()[0], resumed.checkpoint()[0]
    for name in a:
        assert np.array_equal(a[name], b[name]), name


def test_record_settings_parse_and_refuse():
    s = RecordSettings.parse("2s,10min,10min")
    assert (s.cadence, s.window, s.after, s.buffer_length) == (2.0, 600.0, 600.0, 301)
    assert RecordSettings.parse(s.spec()) == s
    assert not RecordSettings.parse("off").enabled
    step = RecordSettings.parse("step,400,2min")
    assert step.cadence == 0 and step.buffer_length == 400
    assert RecordSettings.from_array(step.to_array()) == step
    for bad, what in (("2s,10min", "CADENCE,WINDOW,AFTER"), ("-2s,1min,1min", "cadence"),
                      ("step,x,1min", "number of samples"), ("2s,10min,4", "unit")):
        with pytest.raises(ConfigError, match=what):
            RecordSettings.parse(bad)


def test_trajectory_round_trip_and_analysis_inputs(tmp_path):
    """A run's recorded tables come back from the file as a ProbeResult that the
    analyses take; off writes empty tables and the analyses refuse it in one line."""
    from verticalization.analysis.event_traces import EventTraces
    from verticalization.io import Trajectory, TrajectoryWriter

    for spec in ("2s,10min,30s", "off"):
        sim = lifted_pair(spec)
        path = tmp_path / f"run_{spec.replace(',', '_')}.h5"
        with TrajectoryWriter(path, P, 0, meta={"run": {"record": spec}}) as w:
            sim.run(120.0, frame_interval=60.0, writer=w, progress=False)
        with Trajectory(path) as traj:
            for kind in ("traces", "contacts", "reorientations"):
                a, b = sim.event_table(kind), traj.events(kind)
                for col in a:
                    assert np.array_equal(a[col], b[col]), (spec, kind, col)
            if spec == "off":
                assert traj.n_events("traces") == 0
                with pytest.raises(ConfigError, match="no recorded event traces"):
                    traj.event_records()
                continue
            rec = traj.event_records()
        assert isinstance(rec, ProbeResult) and len(rec) == 1
        assert rec.events["complete"][0] == 1 and rec.events["birth_time"][0] == 0.0
        assert np.all(rec.traces["event"] == 0) and rec.contacts["neighbour"].tolist() == [1]
        et = EventTraces().compute(path, labels=["planted"])
        assert et.n_events == [1]


def test_figures_s5_s6_draw_from_recorded_runs(tmp_path):
    """Supplementary Figs. 5 and 6 come from a run's recorded tables (no probe), with a
    comparison row per statement whose verdict is one of yes/no/unresolved."""
    from types import SimpleNamespace

    from verticalization.figures import FIGURES
    from verticalization.figures.events import fig_s5, fig_s6
    from verticalization.io import TrajectoryWriter

    sim = lifted_pair("2s,10min,30s")
    path = tmp_path / "run.h5"
    with TrajectoryWriter(path, P, 0) as w:
        sim.run(120.0, frame_interval=60.0, writer=w, progress=False)
    ctx = SimpleNamespace(groups=[(1.5, [SimpleNamespace(name=str(path))], None, None)])
    assert FIGURES["s5"].available and FIGURES["s6"].available
    for draw, name in ((fig_s5, "s5"), (fig_s6, "s6")):
        files, statements = draw(ctx, tmp_path / "fig")
        assert (tmp_path / "fig" / f"{name}.png").stat().st_size > 0
        assert any(f.endswith(f"{name}.csv") for f in files)
        assert statements and all(s.agree in ("yes", "no", "unresolved") for s in statements)
    # one event cannot decide a median relaxation time or a mean ratio
    assert statements[0].agree == "unresolved"


def test_removal_moves_the_buffers_with_the_rows():
    """Quasi-3D removal moves the last cell into the freed slot: its ring buffer goes along
    (the committed trace is continuous from birth and is the lifted cell's, pressed by its
    neighbour, not the removed cell's), also with the recorder off (one placeholder row:
    no write beyond it)."""
    z = R - P.delta0
    # slot 0: a lone cell pulled off the surface (removed mid-run); slot 3: the lifted cell.
    pos = [[-40.0, 0.0, z], [40.0, 0.0, z], [0.0, 2 * R - 0.08, z], [0.0, 0.0, z]]
    for spec in ("2s,10min,30s", "off"):
        sim = Simulation.from_cells(P, pos, [[1, 0, 0]] * 4, [1.5] * 4,
                                    growth_rate=[1e-9] * 4, record=spec)
        sim.set_external_force(3, director_force=(0.0, 0.0, 16.6))
        sim.advance_to(10.0)
        sim.set_external_force(0, force=(0.0, 0.0, PULL))   # snaps off at once
        sim.advance_to(150.0)
        rem = sim.event_table("removals")
        ev = sim.event_table("reorientations")
        assert rem["id"].tolist() == [0] and ev["id"].tolist() == [3]
        assert 4.0 < rem["time"][0] < ev["time_vertical"][0] - 4.0
        if spec == "off":
            assert len(sim.event_table("traces")["id"]) == 0
            continue
        tr = trace_of(sim, 3)
        pre = tr["time"] <= ev["time_vertical"][0] + 1e-6
        t = tr["time"][pre]
        assert t[0] == pytest.approx(0.0, abs=1e-3) and np.all(np.diff(t) > 0)
        assert np.all(np.diff(t) <= 2.0 + DT_MAX + 1e-3)
        assert np.all(tr["force_inplane_sum"][pre] > 1.0)


PULL = 2000.0  # pN: detaches the lone cell within a second (200 pN does not)


def test_kaplan_meier_median_of_censored_relaxation_times():
    """Planted exponential durations (median tau ln 2) censored at random times: the KM
    median recovers tau ln 2, the median of the uncensored ones is biased low; with more
    than half censored before the median there is none."""
    from verticalization.analysis.event_traces import km_median

    rng = np.random.default_rng(5)
    tau = 100.0
    d = rng.exponential(tau, 4000)
    c = rng.uniform(0.0, 250.0, d.size)
    seen = d <= c
    t = np.minimum(d, c)
    assert 0.3 < 1 - seen.mean() < 0.5
    assert km_median(t, seen) == pytest.approx(tau * math.log(2), rel=0.05)
    assert np.median(t[seen]) < 0.8 * tau * math.log(2)
    assert km_median([10.0, 20.0, 30.0], [True, True, True]) == 20.0
    assert math.isnan(km_median([10.0, 20.0, 30.0, 40.0], [True, False, False, False]))


def test_probe_uses_the_engines_pair_law_with_adhesion():
    """A shallow, adhering contact (negative pair energy, adhesion_cc = 30 pN/µm): the
    probe finds it and measures the force the engine applies (Hertz plus adhesion)."""
    Pa = preset("paper", noise=0.0, adhesion_cc=30.0)
    z = R - Pa.delta0
    sim = Simulation.from_cells(Pa, [[0.0, 0.0, z], [0.0, 2 * R - 0.05, z]], [[1, 0, 0]] * 2,
                                [1.5, 1.5], growth_rate=[1e-9] * 2)
    ids, force, angle, where = contact_records(sim, 0)
    engine = sim.cells()["force_inplane_sum"][0]
    assert len(ids) == 1 and engine > 0
    assert force[0] == pytest.approx(engine, rel=1e-12)
    # without adhesion the same overlap pushes harder: the adhesive pull is in the number
    plain = Simulation.from_cells(preset("paper", noise=0.0), [[0.0, 0.0, z],
                                  [0.0, 2 * R - 0.05, z]], [[1, 0, 0]] * 2, [1.5, 1.5],
                                  growth_rate=[1e-9] * 2)
    assert contact_records(plain, 0)[1][0] != pytest.approx(force[0], rel=1e-3)
