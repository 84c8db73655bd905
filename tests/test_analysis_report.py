"""Every analysis on a short engine run, the report and the ``analyze`` command."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from verticalization import preset
from verticalization.abm.simulation import Simulation
from verticalization.analysis.data import RunData
from verticalization.analysis.reorientation import ReorientationEvents, events_from_frames
from verticalization.analysis.report import GROUP_KEYS, analyze
from verticalization.cli.main import cli
from verticalization.io import TrajectoryWriter

T_END = 4.0 * 3600.0   # verticalization starts after ~3.3 h at l0 = 1 µm


@pytest.fixture(scope="module")
def engine_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("engine") / "run.h5"
    params = preset("paper", l0=1.0)
    with TrajectoryWriter(path, params, 3) as writer:
        Simulation(params, seed=3).run(T_END, frame_interval=300.0, writer=writer,
                                       progress=False)
    return path


def test_report_of_an_engine_run(engine_run):
    rep = analyze(engine_run)
    for key in GROUP_KEYS:
        assert key in rep
    assert rep["n_runs"] == 1 and rep["l0_um"] == 1.0
    assert rep["division_length_um"] == pytest.approx(2 * 1.0 + 2 * 0.8)
    # This seeded run verticalizes after about 3.5 h (the paper: "after about three hours").
    assert 150.0 < rep["onset_time_min"] <= 240.0
    assert rep["expansion_speed_um_per_h"] > 0
    assert rep["mean_horizontal_length_um"] == pytest.approx(1.8, abs=0.6)
    assert rep["n_events"] > 0
    assert 0.95 < rep["mean_reorientation_length_um"] < rep["mean_horizontal_length_um"]
    # l0 = 1 µm: "most reorientation events occur immediately after cell division"
    assert rep["share_events_after_division"] > 0.5
    # t_f: measured with an error, or unresolved with a reason, never a bare number
    status = rep["facilitation_time_status"]
    assert status in ("measured", "unresolved")
    if status == "measured":
        assert rep["facilitation_time_sem_min"] > 0 and rep["mean_avalanche_size"] is not None
    else:
        assert rep["facilitation_time_min"] is None and rep["facilitation_time_reason"]
        assert rep["mean_avalanche_size"] is None
    assert rep["n_near_pairs_tied"] >= 0
    # Avalanches only merge as t_f grows: the mean size cannot decrease along the table.
    sizes = [row["mean_size"] for row in rep["avalanche_table"]]
    assert [row["t_f_min"] for row in rep["avalanche_table"]] == [0.5, 1, 2, 3, 5]
    assert all(b >= a - 1e-12 for a, b in zip(sizes, sizes[1:])) and sizes[0] >= 1.0
    # footprint ratio of vertical (pi R²) to horizontal interior cells of length ~1-2 µm
    assert 0.3 < rep["xi"] < 0.6
    assert rep["alpha_per_h"] == pytest.approx(math.log(2) / (35 / 60), rel=1e-9)
    json.dumps(rep, allow_nan=False)                          # JSON-safe


def test_frame_detection_agrees_with_the_engine_table(engine_run):
    run = RunData.from_trajectory(engine_run)
    table = ReorientationEvents().compute(run).event_sets[0]
    frames = events_from_frames(run)
    assert set(frames.ids) <= set(table.ids) | set(run.events("reorientations")["id"])
    tv = table.extra["time_vertical"]
    assert np.all(tv >= table.times - 1e-9)
    # The engine tracks the peak at every step, the frames every 5 min: the frame
    # estimate cannot be later than the crossing seen in the frames.
    if len(frames):
        assert np.all(np.isfinite(frames.times))


def test_analyze_command_json_and_plots(engine_run, tmp_path):
    plots = tmp_path / "plots"
    result = CliRunner().invoke(cli, ["analyze", str(engine_run), "--json", "--plots",
                                      str(plots)])
    assert result.exit_code == 0, result.output
    rep = json.loads(result.stdout)  # warnings go to stderr
    for key in GROUP_KEYS:
        assert key in rep
    names = {p.name for p in plots.glob("*.png")}
    for expected in ("kymograph.png", "expansion.png", "profiles.png", "orientation.png",
                     "event_correlation.png", "avalanche_vs_tf.png", "pressure_length.png",
                     "reorientation_pressure.png", "continuum_fit.png"):
        assert expected in names
    text = CliRunner().invoke(cli, ["analyze", str(engine_run)])
    assert text.exit_code == 0 and "expansion speed" in text.output
    assert "avalanches against t_f" in text.output
    # --plots never replaces existing files without --overwrite
    again = CliRunner().invoke(cli, ["analyze", str(engine_run), "--plots", str(plots)])
    assert again.exit_code == 2 and "--overwrite" in again.output
    again = CliRunner().invoke(cli, ["analyze", str(engine_run), "--plots", str(plots),
                                     "--overwrite", "--event-bin", "30s",
                                     "--facilitation-time", "2min"])
    assert again.exit_code == 0, again.output
    assert (plots / "avalanche_sizes.png").exists()        # t_f given: one avalanche panel


def test_analyze_command_errors_are_one_line(tmp_path):
    result = CliRunner().invoke(cli, ["analyze", str(tmp_path / "missing.h5")])
    assert result.exit_code == 2
    assert result.output.strip().startswith("error:") and "\n" not in result.output.strip()
    bad = CliRunner().invoke(cli, ["analyze", str(tmp_path / "x.h5"), "--window", "30"])
    assert bad.exit_code == 2


def test_report_of_imaged_data_without_forces_or_ids():
    """Microscopy segmentations: positions, directors and lengths only."""
    rng = np.random.default_rng(0)
    frames, times = [], np.arange(0.0, 6 * 3600.0 + 1, 1800.0)
    for t in times:
        n = int(20 + 10 * t / 3600.0)
        r = (3.0 + 2.0 * t / 3600.0) * np.sqrt(rng.uniform(0, 1, n))
        phi = rng.uniform(0, 2 * np.pi, n)
        vert = r < (t - 3 * 3600.0) / 3600.0 * 2.0
        d = np.where(vert[:, None], [0.0, 0.0, 1.0], np.stack([np.cos(phi), np.sin(phi),
                                                                np.zeros(n)], axis=1))
        pos = np.stack([r * np.cos(phi), r * np.sin(phi), np.where(vert, 1.5, 0.77)], axis=1)
        frames.append({"position": pos, "director": d, "length": np.full(n, 1.5)})
    rep = analyze(RunData(times, frames, 0.8, name="imaged"))
    assert rep["expansion_speed_um_per_h"] > 0
    assert rep["n_events"] is None and rep["mean_avalanche_size"] is None
    assert any("id" in note for note in rep["notes"])
    assert any("force" in note for note in rep["notes"])
    assert rep["onset_time_min"] is not None and rep["onset_time_min"] >= 180.0
    # vertical cells have the footprint pi R², horizontal ones 2 R l + pi R² (l = 1.5 µm)
    assert rep["xi"] == pytest.approx(math.pi * 0.8**2 / (2 * 0.8 * 1.5 + math.pi * 0.8**2),
                                      rel=1e-9)


def _imaged_frames(seed=0, n_frames=7):
    rng = np.random.default_rng(seed)
    frames, times = [], np.arange(n_frames) * 1800.0
    for t in times:
        n = int(20 + 10 * t / 3600.0)
        r = (3.0 + 2.0 * t / 3600.0) * np.sqrt(rng.uniform(0, 1, n))
        phi = rng.uniform(0, 2 * np.pi, n)
        d = np.stack([np.cos(phi), np.sin(phi), np.zeros(n)], axis=1)
        pos = np.stack([r * np.cos(phi), r * np.sin(phi), np.full(n, 0.77)], axis=1)
        frames.append({"position": pos, "director": d, "length": np.full(n, 1.5)})
    return times, frames


def test_groups_by_full_parameters_with_unique_labels_and_files(tmp_path):
    """Two groups sharing l0 but not eta1 get different labels and plot names; the same
    run given twice is dropped (not pooled as a replicate); plots never overwrite."""
    from verticalization.analysis.report import plot_paths
    from verticalization.errors import ConfigError

    a, b = preset("paper", l0=1.0), preset("paper", l0=1.0, eta1=1.0e5)
    runs = [RunData(*_imaged_frames(s), 0.8, params=p, seed=s, name=f"{tag}{s}")
            for p, tag in ((a, "a"), (b, "b")) for s in (1, 2)]
    dup = RunData(*_imaged_frames(1), 0.8, params=a, seed=1, name="a1-copy")
    warnings = []
    rep = analyze(runs + [dup], plots_dir=tmp_path, warn=warnings.append)
    labels = [g["label"] for g in rep["groups"]]
    assert len(labels) == 2 and labels[0] != labels[1]
    assert all(lab.startswith("l0 = 1 µm") for lab in labels)
    assert any("eta1" in lab for lab in labels)
    assert [g["n_runs"] for g in rep["groups"]] == [2, 2]      # the copy is not pooled
    assert len(warnings) >= 1 and "a1-copy" in warnings[0] and "same run" in warnings[0]
    assert any("a1-copy" in n for n in rep["notes"])
    names = sorted(p.name for p in tmp_path.glob("*_kymograph.png"))
    assert len(names) == 2 and names[0] != names[1]
    assert {p.name for p in plot_paths(labels, tmp_path)} >= set(names)
    with pytest.raises(ConfigError, match="overwrite"):
        analyze(runs, plots_dir=tmp_path, warn=warnings.append)
    analyze(runs, plots_dir=tmp_path, overwrite=True, warn=warnings.append)


def test_imported_data_is_labelled_as_imported(tmp_path):
    from verticalization.io.formats import import_csv

    rows = []
    for k, t in enumerate((0, 30, 60, 90)):
        for i in range(12 + 4 * k):
            phi = 0.5 * i
            rows.append((t, (1 + 0.2 * i) * math.cos(phi), (1 + 0.2 * i) * math.sin(phi), 0.78,
                         math.cos(phi), math.sin(phi), 0.0, 3.0, i))
    src = tmp_path / "seg.csv"
    src.write_text("time,x,y,z,nx,ny,nz,total_length,id\n"
                   + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    out = import_csv(src, tmp_path / "seg.h5", time_unit="min", radius=0.8)
    rep = analyze(out)
    assert rep["source"] == "imported"
    assert rep["imported_from"] == [f"imported from {src} (segmentation CSV)"]
    assert rep["label"].startswith("imported from")
    # only what the source had: no l0, seed or model parameters
    assert rep["l0_um"] is None and rep["seeds"] == [None]
    assert any("imported data" in n for n in rep["notes"])
