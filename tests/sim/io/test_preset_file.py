"""Preset files (YAML preset + set, as `robmot tune` writes them): written and read back, and
read by `robmot track --config`, `robmot run --config` and a scenario's `tracker.config`."""
from __future__ import annotations

from pathlib import Path

import pytest

from robmot.config import preset
from sim.base.errors import ConfigError
from sim.cli import main
from sim.run.scenario import load_scenario
from sim.trackers.preset_file import read_preset_file, write_preset_file

REPO = Path(__file__).parents[3]
SCENARIO = """\
name: tiny
duration: 1.0
source:
  name: scripted
  ego: {start: [0, 0], speed: 5}
  actors: [{kind: car, start: [20, 0], speed: 5}]
tracker: {name: robmot, config: presets/p.yaml, set: {sigma: 2.5}}
"""


def test_write_then_read_gives_preset_replace(tmp_path):
    changes = {"output": "online", "alpha_legit": 3.25, "score_floor": 0.5}
    tuned = {"objective": "HOTA", "value": 81.0, "units": {"rates": "percent"},
             "space": {"alpha_legit": {"low": 0.1}}}
    path = write_preset_file(tmp_path / "p.yaml", "second", changes, tuned,
                             header="tuned by: robmot tune ...")
    assert path.read_text().startswith("# tuned by: robmot tune ...\n")
    pf = read_preset_file(path)
    assert pf.preset == "second" and pf.set == changes and pf.tuned["value"] == 81.0
    assert pf.config == preset("second", **changes)


def test_a_tuned_block_written_in_fractions_reads_in_percent(tmp_path):
    """Preset files written before the objective was stored in percent (no tuned.units)."""
    p = tmp_path / "old.yaml"
    p.write_text("preset: casa\nset: {output: online}\ntuned:\n  objective: HOTA\n"
                 "  value: 0.791424\n  start_value: 0.701034\n  best_trial: 199\n"
                 "  metrics: {HOTA: 0.791424, MOTA: -0.25, IDSW: 26, FP: 779, latency: 1.7715}\n")
    t = read_preset_file(p).tuned
    assert t["value"] == 79.1424 and t["start_value"] == 70.1034 and t["best_trial"] == 199
    assert t["metrics"] == {"HOTA": 79.1424, "MOTA": -25.0, "IDSW": 26, "FP": 779,
                            "latency": 1.7715}
    assert t["units"] == {"rates": "percent"}
    p.write_text(p.read_text() + "  units: {rates: fractions}\n")
    with pytest.raises(ConfigError, match="tuned.units"):
        read_preset_file(p)


@pytest.mark.parametrize("text, field", [
    ("preset: nope\n", "preset"),
    ("preset: casa\nset: {alpha_legit: x}\n", "set.alpha_legit"),
    ("preset: casa\nset: {no_such: 1}\n", "set.no_such"),
    ("preset: casa\nset: {alpha_conf: 2.0, alpha_nconf: 1.0}\n", "set."),
    ("preset: casa\nsets: {}\n", "sets"),
])
def test_a_wrong_file_names_file_and_field(tmp_path, text, field):
    p = tmp_path / "p.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as e:
        read_preset_file(p)
    assert str(p) in str(e.value) and e.value.field.startswith(field)


def test_scenario_tracker_config_is_relative_to_the_scenario(tmp_path):
    (tmp_path / "presets").mkdir()
    write_preset_file(tmp_path / "presets" / "p.yaml", "pvrcnn", {"alpha_legit": 4.0})
    (tmp_path / "s.yaml").write_text(SCENARIO)
    s = load_scenario(tmp_path / "s.yaml")
    assert s.tracker_preset == "pvrcnn"
    # the file's set, then the scenario's set on top
    assert s.tracker_config == preset("pvrcnn", alpha_legit=4.0, sigma=2.5)
    assert s.to_dict()["tracker"]["config_file"] == "presets/p.yaml"
    with pytest.raises(ConfigError, match="tracker.preset"):
        load_scenario(tmp_path / "s.yaml", ["tracker.preset=casa"])
    with pytest.raises(ConfigError, match="tracker.config"):
        load_scenario(tmp_path / "s.yaml", ["tracker.config=missing.yaml"])


def test_track_and_run_take_config(tmp_path, capsys):
    p = write_preset_file(tmp_path / "p.yaml", "casa", {"alpha_legit": 5.0})
    det = REPO / "data" / "kitti" / "detections" / "casa"
    calib = REPO / "data" / "kitti" / "calib"
    out_a, out_b = tmp_path / "a", tmp_path / "b"
    # the same tracks as --preset casa --set alpha_legit=5; a tiny split keeps it quick
    from sim.cli.track import track_folder

    track_folder(det, out_a, preset("casa", alpha_legit=5.0), calib, sequences=["0012"])
    assert main(["track", str(det), str(tmp_path / "full"), "--config", str(p),
                 "--calib", str(calib)]) == 0
    assert (tmp_path / "full" / "0012.txt").read_bytes() == (out_a / "0012.txt").read_bytes()
    assert main(["track", str(det), str(out_b), "--config", str(p), "--preset", "casa"]) == 2
    assert "one of --preset" in capsys.readouterr().err
    assert main(["run", "ghost_storm", "--out", str(tmp_path / "run"), "--config", str(p),
                 "--set", "duration=1", "--quiet"]) == 0
    import yaml

    cfg = yaml.safe_load((tmp_path / "run" / "config.yaml").read_text())
    assert cfg["run"]["tracker_config"]["alpha_legit"] == 5.0
    assert cfg["scenario"]["tracker"]["preset"] == "casa"


def test_a_study_sets_tracker_config_for_every_run(tmp_path):
    from sim.study.spec import build_scenario, study_from_dict

    p = write_preset_file(tmp_path / "p.yaml", "second", {"alpha_legit": 2.0})
    study = study_from_dict({"name": "s", "scenarios": ["ghost_storm"],
                             "grid": {"tracker.config": [str(p)]},
                             "set": {"tracker.preset": None}})
    (run,) = study.runs
    s = build_scenario(study.scenario_files["ghost_storm"], run)
    assert s.tracker_preset == "second" and s.tracker_config.alpha_legit == 2.0


def test_bench_takes_a_preset_file_and_refuses_a_bad_one(tmp_path, capsys):
    from sim.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_text("preset: nosuch\n")
    assert main(["bench", "--quick", "--config", str(bad)]) == 2
    assert "bad.yaml" in capsys.readouterr().err
