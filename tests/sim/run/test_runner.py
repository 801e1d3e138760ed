"""Runner and `robmot run`: every named scenario end to end, run folder, determinism, seeds,
tracks from another tool, the truth cache, and nothing half-written on errors."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from sim.base.errors import UserError
from sim.cli import main
from sim.io.kitti import read_sequence
from sim.run.runner import oracle_config, run_scenario
from sim.run.scenario import load_scenario

NAMED = ("parked_drift", "prolonged_occlusion", "distant_objects", "ghost_storm", "dense_traffic")
FILES = (".robmot-run", "truth/0000.txt", "detections/0000.txt", "detections_meta/0000.txt",
         "tracks/0000.txt", "metrics.json", "config.yaml")


@pytest.fixture(autouse=True)
def _own_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def folder_bytes(d: Path) -> dict:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("name", NAMED)
def test_named_scenario_end_to_end(name, tmp_path):
    s = load_scenario(name, ["duration=4"])
    r = run_scenario(s, out_dir=tmp_path / "run")
    assert len(r.truth) == len(r.sensor) == len(r.tracks) == 40
    assert sorted(folder_bytes(tmp_path / "run")) == sorted(FILES)
    # truth file: one line per truth box, DontCare exactly where the sensor says not evaluable
    seq = read_sequence(tmp_path / "run/truth/0000.txt")
    assert len(seq) == sum(len(f) for f in r.truth)
    evaluable = np.concatenate([f.evaluable for f in r.sensor])
    np.testing.assert_array_equal(seq.type == "DontCare", ~evaluable)
    np.testing.assert_array_equal(seq.track_id, np.concatenate([f.ids for f in r.truth]))
    det = read_sequence(tmp_path / "run/detections/0000.txt")
    assert len(det) == sum(len(f.detections) for f in r.sensor) and np.all(det.track_id == -1)
    meta = np.loadtxt(tmp_path / "run/detections_meta/0000.txt", dtype=np.int64, ndmin=2)
    np.testing.assert_array_equal(meta[:, 1], np.concatenate([f.truth_id for f in r.sensor]))
    m = json.loads((tmp_path / "run/metrics.json").read_text())
    assert m["tracker"] == "robmot" and m["seed"] == s.seed and m["summary"] is not None
    cfg = yaml.safe_load((tmp_path / "run/config.yaml").read_text())
    assert cfg["scenario"]["seed"] == s.seed and cfg["scenario"]["n_frames"] == 40
    assert cfg["run"]["tracker_config"]["sigma"] == s.tracker_config.sigma
    assert cfg["truth"]["resolved"]["actors"]                         # every actor, resolved


def test_truth_boxes_in_camera_coordinates_of_each_frame(tmp_path):
    r = run_scenario(load_scenario("parked_drift", ["duration=2"]), out_dir=tmp_path / "run")
    seq = read_sequence(tmp_path / "run/truth/0000.txt")
    f = r.truth[15]
    rows = seq.frame == 15
    # LiDAR frame of this frame's ego: camera z = LiDAR x, camera x = -LiDAR y
    lidar = (f.xyz - f.ego_pose[:3, 3]) @ f.ego_pose[:3, :3]
    np.testing.assert_allclose(seq.xyz_cam[rows, 2], lidar[:, 0], atol=1e-5)
    np.testing.assert_allclose(seq.xyz_cam[rows, 0], -lidar[:, 1], atol=1e-5)
    assert set(seq.type[rows]) <= {"Car", "Van", "Truck", "Tram", "DontCare"}


def test_prolonged_occlusion_hides_a_car_for_50_frames_and_it_reappears():
    r = run_scenario(load_scenario("prolonged_occlusion"))
    for vid in (1, 2):
        vis = np.array(
            [sf.visible[tf.ids == vid][0] for tf, sf in zip(r.truth, r.sensor, strict=False)]
        )
        ev = np.array(
            [sf.evaluable[tf.ids == vid][0] for tf, sf in zip(r.truth, r.sensor, strict=False)]
        )
        hidden = vis == 0
        # longest run of fully hidden, not-evaluable frames
        runs, best = 0, (0, 0)
        for i, h in enumerate(hidden & ~ev):
            runs = runs + 1 if h else 0
            if runs > best[0]:
                best = (runs, i - runs + 1)
        length, first = best
        assert length >= 50, (vid, length)
        assert (
            vis[:first].max() > 0.5 and vis[first + length :].max() > 0.5
        )  # seen before and after


def test_dense_traffic_has_40_vehicles_hiding_each_other():
    r = run_scenario(load_scenario("dense_traffic", ["duration=3"]))
    assert min(len(f) for f in r.truth) >= 40
    sf, tf = r.sensor[20], r.truth[20]
    in_range = np.hypot(*(tf.xyz[:, :2] - tf.ego_pose[:2, 3]).T) < s_range(r)
    partly = (sf.visible > 0) & (sf.visible < 0.9) & in_range
    hidden = (sf.visible == 0) & in_range
    assert in_range.sum() >= 30 and partly.sum() >= 5 and hidden.sum() >= 5


def s_range(r):
    return r.scenario.sensor.range_max


def test_same_seed_byte_identical_other_seed_other_detections(tmp_path):
    s = load_scenario("ghost_storm", ["duration=3"])
    run_scenario(s, out_dir=tmp_path / "a")
    run_scenario(s, out_dir=tmp_path / "b", use_cache=False)        # cache miss vs hit too
    a, b = folder_bytes(tmp_path / "a"), folder_bytes(tmp_path / "b")
    assert a == b
    run_scenario(s.with_overrides(["seed=1"]), out_dir=tmp_path / "c")
    c = folder_bytes(tmp_path / "c")
    assert c["detections/0000.txt"] != a["detections/0000.txt"]
    assert c["truth/0000.txt"] == a["truth/0000.txt"]                 # scripted truth has no dice


def test_rerun_into_existing_run_folder_replaces_it_but_never_a_user_folder(tmp_path):
    s = load_scenario("ghost_storm", ["duration=1"])
    out = tmp_path / "run"
    run_scenario(s, out_dir=out)
    assert (out / ".robmot-run").is_file()
    (out / "metrics.json").write_text("old")       # edited since the run wrote it: refused
    with pytest.raises(UserError, match="'metrics.json', which was changed since"):
        run_scenario(s, out_dir=out)
    assert (out / "metrics.json").read_text() == "old"
    (out / "metrics.json").unlink()                 # what the run wrote, less a file: replaced
    run_scenario(s, out_dir=out)
    assert (out / "metrics.json").read_text() != "old" and (out / "config.yaml").is_file()
    (out / "stale.txt").write_text("old")          # not a file a run writes: refused
    with pytest.raises(UserError, match="'stale.txt', which robmot did not write"):
        run_scenario(s, out_dir=out)
    assert (out / "stale.txt").read_text() == "old"
    user = tmp_path / "mine"
    user.mkdir()
    (user / "thesis.tex").write_text("precious")
    with pytest.raises(UserError, match="not a run folder"):
        run_scenario(s, out_dir=user)
    assert [p.name for p in user.iterdir()] == ["thesis.tex"]


class Exploding:
    name = "exploding"

    def __init__(self):
        self.n = 0

    def step(self, frame, ego_pose):
        self.n += 1
        if self.n == 5:
            raise RuntimeError("boom")
        from robmot import Tracker, preset
        return Tracker(preset("casa")).step(frame.detections, ego_pose)

    def finalize(self, history):
        return history


def test_error_mid_run_leaves_nothing(tmp_path):
    s = load_scenario("ghost_storm", ["duration=1"])
    from sim.base.errors import UserError

    # a plugin's exception is said in one line (the tracker, the frame, where), chained
    with pytest.raises(UserError, match=r"step\(\) raised RuntimeError: boom") as exc:
        run_scenario(s, out_dir=tmp_path / "run", tracker=Exploding())
    assert isinstance(exc.value.__cause__, RuntimeError)
    assert list(tmp_path.iterdir()) == []


class Silent:
    """A user's own tracker through the step protocol: reports nothing."""

    name = "silent"

    def step(self, frame, ego_pose):
        from robmot import Tracker, preset
        return Tracker(preset("casa")).step(frame.detections.take(np.zeros(0, int)), ego_pose)

    def finalize(self, history):
        return history


def test_own_tracker_object_and_oracle():
    s = load_scenario("prolonged_occlusion", ["duration=3"])
    r = run_scenario(s, tracker=Silent())
    assert r.tracker_name == "silent" and r.metrics["summary"]["FP"] == 0
    assert r.metrics["summary"]["FN"] == sum(int(f.evaluable.sum()) for f in r.sensor)
    cfg = oracle_config(s)
    # the true jitter at range 0: the fitted profile's σ² times its error scale there squared
    from sim.sensor import PROFILES

    loc = PROFILES["pvrcnn"].localisation
    s0 = loc.scale_at(np.zeros(1))[0]
    assert s0 == loc.error_scale_by_range[0]
    want_x, want_y = (v * s0 ** 2 for v in (loc.var_x_m2, loc.var_y_m2))
    assert cfg.dt_var_x == pytest.approx(want_x) and cfg.dt_var_y == pytest.approx(want_y)
    s2 = s.with_overrides(["noise.sigma_scale=2"])
    assert oracle_config(s2).dt_var_x == pytest.approx(4 * want_x)
    o = run_scenario(s, tracker="oracle")
    assert o.tracker_name == "oracle" and o.metrics["summary"]["HOTA"] > 0.5


def test_tracks_from_another_tool_score_the_same(tmp_path):
    s = load_scenario("prolonged_occlusion", ["duration=6"])
    first = run_scenario(s, out_dir=tmp_path / "ours")
    again = run_scenario(s, out_dir=tmp_path / "theirs", tracks_from=tmp_path / "ours")
    assert again.tracker_name == "external"
    for k in ("HOTA", "MOTA", "IDSW", "FP", "FN", "IDF1"):
        assert again.metrics["summary"][k] == pytest.approx(
            first.metrics["summary"][k], abs=1e-6
        ), k
    # the tracks re-written from what was read are the same boxes (to the files' 6 decimals)
    ours, theirs = (read_sequence(tmp_path / d / "tracks/0000.txt") for d in ("ours", "theirs"))
    np.testing.assert_array_equal(ours.track_id, theirs.track_id)
    np.testing.assert_allclose(ours.xyz_cam, theirs.xyz_cam, atol=2e-6)
    np.testing.assert_allclose(ours.score, theirs.score, atol=2e-6)
    with pytest.raises(UserError, match="tracks-from"):
        run_scenario(s, tracks_from=tmp_path / "nothing_here")


def test_truth_cache_hit_on_second_run():
    s = load_scenario("dense_traffic", ["duration=2"])
    first = run_scenario(s.with_overrides(["noise.sigma_scale=1.5"]))
    second = run_scenario(s.with_overrides(["noise.sigma_scale=3"]))   # a noise sweep
    assert second.truth_cache_hit
    for a, b in zip(first.truth, second.truth, strict=False):
        np.testing.assert_array_equal(a.xyz, b.xyz)


def test_cli_run_writes_folder_and_summary(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "ghost_storm", "--seed", "2", "--out", str(out), "--set", "duration=2",
                 "--tracker", "robmot-no-validity", "--preset", "casa", "--quiet"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        len(err) == 1
        and "ghost_storm seed 2 [robmot-no-validity]" in err[0]
        and str(out) in err[0]
    )
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["run"]["seed"] == 2 and cfg["run"]["tracker"] == "robmot-no-validity"
    assert cfg["run"]["tracker_config"]["use_validity"] is False
    assert cfg["scenario"]["tracker"]["preset"] == "casa"
    assert main(["run", "ghost_storm", "--out", str(tmp_path / "x"), "--tracker", "nosuch"]) == 2
    assert not (tmp_path / "x").exists()
