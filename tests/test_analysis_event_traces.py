"""The event probe, its tables and the analyses of Supplementary Figs. 5 and 6, on a planted
'simulation' whose forces and orientations are known functions of time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from verticalization import preset
from verticalization.analysis.event_traces import (ContactThresholds, EventTraces,
                                                   loading_rates, perimeter_ratio,
                                                   relaxation_times, threshold_ratio,
                                                   uniform_threshold)
from verticalization.analysis.probe import ProbeResult, contact_records, probe_events

PARAMS = preset("paper", l0=1.0)
R = PARAMS.radius
OVERLAP = 0.1


def force_a(t):
    return 50.0 + t / 10.0 if t <= 100.0 else 60.0 * math.exp(-(t - 100.0) / 20.0)


def nz_a(t):
    return min(max((t - 110.0) / 40.0, 0.0), 1.0)


class PlantedSim:
    """Three cells: A (id 10) touches B (id 11) side by side and stands up after a force
    peak at t = 100 s; C (id 12) stays flat.  Only what the probe reads is provided."""

    def __init__(self):
        self.params = PARAMS
        self.time = 0.0
        self.n_cells = 3
        self.length = np.array([1.5, 1.5, 1.5])
        self.pos = np.array([[0.0, 0.0, R], [0.0, 2 * R - OVERLAP, R], [30.0, 0.0, R]])
        self.dirn = np.array([[1.0, 0.0, 0.0]] * 3)
        self._set()

    def _set(self):
        nz = nz_a(self.time)
        self.dirn[0] = [math.sqrt(1 - nz**2), 0.0, nz]

    def advance_to(self, t):
        self.time = float(t)
        self._set()

    def cells(self):
        f = np.array([force_a(self.time), 5.0, 0.0])
        return {"id": np.array([10, 11, 12]), "director": self.dirn.copy(),
                "length": self.length.copy(), "force_inplane_sum": f,
                "contact_torque": np.array([1.0, 0.5, 0.0]),
                "birth_time": np.array([0.0, -600.0, -600.0]),
                "position": self.pos.copy()}


@pytest.fixture(scope="module")
def probe():
    return probe_events(PARAMS, 0, 0.0, 300.0, cadence=2.0, after=100.0, buffer=600.0,
                        sim=PlantedSim())


def test_probe_finds_the_event_at_the_sampled_peak(probe):
    assert len(probe) == 1
    ev = probe.events
    assert ev["id"][0] == 10
    assert ev["time"][0] == pytest.approx(100.0)            # the force peak
    assert ev["time_vertical"][0] == pytest.approx(122.0)   # first sample with |n_z| > 0.25
    assert ev["force_inplane_sum"][0] == pytest.approx(60.0)
    assert ev["pressure"][0] == pytest.approx(60.0 / (2 * 1.5 + 2 * math.pi * R))
    assert ev["complete"][0] == 1                            # born at the window's start
    tr = probe.traces
    t = tr["time"][tr["event"] == 0]
    assert t[0] == 0.0 and t[-1] == pytest.approx(222.0)     # to t_vertical + after
    assert np.all(np.diff(t) == pytest.approx(2.0))


def test_contact_record_is_the_hertz_force_of_the_neighbour(probe):
    co = probe.contacts
    assert co["neighbour"].tolist() == [11]
    # B lies at +y: it pushes A towards -y, perpendicular to A's axis, at A's centre
    assert co["angle"][0] == pytest.approx(-math.pi / 2, abs=1e-6)
    assert co["position"][0] == pytest.approx(0.0, abs=1e-6)
    hertz = 2.5 * PARAMS.E0 * math.sqrt(R) * OVERLAP**1.5
    assert co["force"][0] == pytest.approx(hertz, rel=1e-6)
    ids, f, a, s = contact_records(PlantedSim(), 0)
    assert ids.tolist() == [11] and f[0] == pytest.approx(hertz, rel=1e-6)


def test_relaxation_time_of_the_planted_decay(probe):
    # force 60 exp(-(t - 100)/20): half of the peak at 100 + 20 ln 2 = 113.9 s -> sample 114
    assert relaxation_times(probe, 0.5, "force_inplane_sum")[0] == pytest.approx(14.0)
    et = EventTraces().compute(probe, labels=["planted"])
    row = [r for r in et.summary if r["column"] == "force_inplane_sum" and r["level"] == 0.5]
    assert row[0]["median_s"] == pytest.approx(14.0) and row[0]["n_censored"] == 0
    axes = et.plot(n_examples=1)
    assert "vertical" in axes[-1, 0].get_xlabel()


def test_tables_round_trip_through_npz(probe, tmp_path):
    path = tmp_path / "probe.npz"
    probe.save(path)
    back = ProbeResult.load(path)
    for tab in ("events", "traces", "contacts"):
        for k, v in getattr(probe, tab).items():
            assert np.array_equal(getattr(back, tab)[k], v)
    assert back.params.l0 == PARAMS.l0


def test_contact_thresholds_and_ratio(probe):
    ct = ContactThresholds(min_count=1).compute(probe)
    # one side force at the centre only loads the height mode: far above p_t
    assert ct.p_contacts[0] > ct.p_uniform[0] > 0
    assert ct.p_uniform[0] == pytest.approx(uniform_threshold(PARAMS, [1.5])[0])
    assert ct.plot().get_ylabel().startswith("reorientation")
    # planted ratios: p_r = 2 p_t for old events, 1 p_t for young ones
    l = np.array([1.1, 1.1, 1.3, 1.3, 1.5, 1.5, 1.1, 1.3, 1.5] * 3)
    age = np.array([600.0] * 6 + [10.0] * 3) .repeat(1)
    age = np.tile(age, 3)
    pt = uniform_threshold(PARAMS, l)
    p = np.where(age >= 300.0, 2.0, 1.0) * pt
    out = threshold_ratio(l, p, age, PARAMS, edges=[1.0, 1.2, 1.4, 1.6])
    assert np.allclose(out["old"]["ratio"], 2.0) and np.allclose(out["young"]["ratio"], 1.0)
    assert out["all"]["mean"] == pytest.approx((18 * 2.0 + 9 * 1.0) / 27)


def test_probe_plots_never_overwrite(probe, tmp_path):
    from verticalization.analysis.event_traces import write_probe_plots
    from verticalization.errors import ConfigError

    files = write_probe_plots(probe, tmp_path, labels=["planted"])
    assert len(files) == 3
    with pytest.raises(ConfigError, match="exists"):
        write_probe_plots(probe, tmp_path, labels=["planted"])


def test_loading_rate_is_the_planted_ramp_of_the_pressure(probe):
    """A's force rises as 50 + t/10 pN up to its peak at t = 100 s with n_z = 0, so its
    pressure rises at 0.1 / (2 l + 2 pi R) pN/µm/s over any window before the peak."""
    want = 0.1 / (2 * 1.5 + 2 * math.pi * R)
    for w in (10.0, 30.0, 90.0):
        assert loading_rates(probe, w)[0] == pytest.approx(want, rel=1e-9)
    assert loading_rates(probe, 30.0, column="force_inplane_sum")[0] == pytest.approx(0.1)
    assert np.isnan(loading_rates(probe, 2.0)[0])   # two samples: below min_samples = 3
    with pytest.raises(Exception, match="window"):
        loading_rates(probe, -1.0)


def test_loading_rate_stops_at_birth_and_perimeter_ratio_is_the_projection():
    """An event born at t = 10 s: samples before birth (its mother's) are not used.  The
    full-perimeter pressure over the projected one is (2 l cos + 2 pi R) / (2 l + 2 pi R)."""
    t = np.arange(0.0, 31.0, 2.0)
    p = np.where(t < 10.0, 100.0 - t, 3.0 * t)            # mother falling, daughter rising
    nz = np.where(t == 30.0, 0.2, 0.0)
    ev = {"event": np.array([0]), "id": np.array([1]), "time": np.array([30.0]),
          "time_vertical": np.array([40.0]), "birth_time": np.array([10.0]),
          "length": np.array([2.0]), "pressure": np.array([90.0]),
          "force_inplane_sum": np.array([1.0]), "torque": np.array([0.0]),
          "complete": np.array([1])}
    tr = {"event": np.zeros(t.size, int), "time": t, "force_inplane_sum": p, "pressure": p,
          "torque": 0 * t, "nz": nz}
    pr = ProbeResult(ev, tr, {k: np.zeros(0) for k in ("event", "neighbour", "force", "angle",
                                                        "position")})
    assert loading_rates(pr, 600.0)[0] == pytest.approx(3.0)
    want = (4.0 * math.sqrt(1 - 0.04) + 2 * math.pi * R) / (4.0 + 2 * math.pi * R)
    assert perimeter_ratio(pr, R)[0] == pytest.approx(want, rel=1e-12)
    assert want < 1.0
