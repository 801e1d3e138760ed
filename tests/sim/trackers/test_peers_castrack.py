"""`robmot track --tracker castrack --preset DET` writes the rows CasTrack's own code writes.

data/kitti/reference/castrack-online/<det>/ is what CasTrack's public code (hailanyi/
3D-Multi-Object-Tracker, snapshot 10b7696, its online config per detector, identity ego poses)
wrote on the vendored detections of KITTI val (data/kitti/README.md). For every detector,
castrack must write every one of its rows (same frame, camera-frame centre within 2e-3 m, 2D box
within half a pixel), no other row, with ids that map one to one per sequence (sim.kitti.rows).
The comparison must also see a difference when there is one, and castrack must run under the
testbed's simulated scenarios with its stress metrics defined.
"""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from robmot.types import Detections
from sim.base.errors import UserError
from sim.cli import main
from sim.io.kitti import read_sequence
from sim.kitti.rows import compare_folders
from sim.trackers import make_tracker
from sim.trackers.castrack import CONFIGS, CasTrackConfig
from sim.trackers.castrack import make_tracker as castrack

DATA = Path(__file__).parents[3] / "data" / "kitti"
DETECTORS = ("casa", "pointrcnn", "pvrcnn", "second")
VAL = ("0001", "0006", "0008", "0010", "0012", "0013", "0014", "0015", "0016", "0018", "0019")


def _val_detections(root: Path, det: str) -> Path:
    """A folder of the detector's val files (links): the sequences the reference has."""
    d = root / f"{det}-val"
    d.mkdir()
    for s in VAL:
        src = DATA / "detections" / det / f"{s}.txt.gz"
        if src.exists():
            (d / src.name).symlink_to(src)
    return d


@pytest.fixture(scope="module")
def tracked(tmp_path_factory):
    """castrack's output folder per detector, val sequences (tracked once for the module)."""
    root = tmp_path_factory.mktemp("castrack")
    out = {}
    for det in DETECTORS:
        out[det] = root / det
        assert main(["track", str(_val_detections(root, det)), str(out[det]), "--tracker",
                     "castrack", "--preset", det, "--calib", str(DATA / "calib")]) == 0
    return out


@pytest.mark.parametrize("det", DETECTORS)
def test_castrack_writes_every_row_of_casTracks_own_code(tracked, det):
    result = compare_folders(tracked[det], DATA / "reference" / "castrack-online" / det,
                             sequences=VAL)
    t = result.total
    assert t.reference > 8_000
    assert (t.missing, t.extra, t.conflicts) == (0, 0, 0), result.table()
    assert t.boxes_differ == 0, result.table()        # its projected, unrounded 2D boxes
    assert result.identical


def test_the_comparison_sees_the_last_frame_and_a_setting(tracked, tmp_path):
    """Writing the last frame (which CasTrack's reader never tracks) adds exactly the rows of
    the last frames, and a lower init_score adds rows CasTrack does not write."""
    det = "pvrcnn"
    ref = DATA / "reference" / "castrack-online" / det
    dets = _val_detections(tmp_path, det)
    last = tmp_path / "last"
    assert main(["track", str(dets), str(last), "--tracker", "castrack", "--preset", det,
                 "--calib", str(DATA / "calib"), "--last-frame", "write"]) == 0
    t = compare_folders(last, ref, sequences=VAL).total
    in_last = 0
    for s in VAL:
        seq = read_sequence(last / f"{s}.txt", check_sizes=False)
        in_last += int((seq.frame == read_sequence(dets / f"{s}.txt.gz").n_frames - 1).sum())
    assert in_last > 0
    assert (t.missing, t.extra, t.conflicts) == (0, in_last, 0)
    low = tmp_path / "low"
    assert main(["track", str(dets), str(low), "--tracker", "castrack", "--preset", det,
                 "--calib", str(DATA / "calib"), "--tracker-set", "init_score=0"]) == 0
    t = compare_folders(low, ref, sequences=VAL).total
    assert t.extra > 100 and not t.identical, t.line()


def test_its_shipped_configs_are_the_presets_and_settings_replace_them():
    # config/online/second_iou_mot.yaml and point_rcnn_mot.yaml at 10b7696
    assert CONFIGS["second"] == CasTrackConfig(100.0, 0.001, 0.03, 5, 3, input_score=-1.5,
                                               init_score=0.0, update_score=-1.5,
                                               post_score=-1.0)
    assert (CONFIGS["pointrcnn"].init_score, CONFIGS["pointrcnn"].post_score) == (4.0, 0.5)
    assert (CONFIGS["casa"].prediction_score_decay, CONFIGS["casa"].post_score) == (0.02, 1.0)
    assert castrack(preset="casa").config == CONFIGS["casa"]
    trk = castrack(preset="pvrcnn", init_score=3, max_prediction_num=7)
    assert (trk.config.init_score, trk.config.max_prediction_num) == (3, 7)
    assert trk.config.post_score == CONFIGS["pvrcnn"].post_score
    with pytest.raises(UserError, match="unknown preset 'pvrcnn-online'.*casa, pointrcnn, "
                                        "pvrcnn, second"):
        castrack(preset="pvrcnn-online")
    with pytest.raises(UserError, match="max_prediction_num: expected an integer >= 1"):
        castrack(max_prediction_num=0)


def test_an_unknown_preset_is_one_line_on_the_command_line(tmp_path, capsys):
    code = main(["track", str(DATA / "detections" / "pvrcnn"), str(tmp_path / "o"),
                 "--tracker", "castrack", "--preset", "nope", "--calib", str(DATA / "calib")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert "unknown preset 'nope'" in err and not (tmp_path / "o").exists()


def _frame(t, xyz, score=5.0):
    xyz = np.atleast_2d(np.asarray(xyz, float))
    n = len(xyz)
    det = Detections(xyz, np.tile([4.0, 1.8, 1.5], (n, 1)), np.zeros(n), np.full(n, score))
    return SimpleNamespace(frame=t, detections=det, bbox2d=None)    # what a tracker may read


def test_in_simulation_it_tracks_in_the_world_with_the_ego_pose():
    """A parked car seen from an ego driving at 10 m/s (1 m a frame, beyond the LiDAR-frame
    motion its 2 m gate would stand for long): with the ego pose it is one track, in place in
    the world, its prior there too; it coasts for max_prediction_num frames, then dies."""
    trk = make_tracker("castrack", settings={}, context={"preset": "pvrcnn", "dt": 0.1})
    car = np.array([40.0, 3.0, 0.8])
    ids, n_max = set(), CONFIGS["pvrcnn"].max_prediction_num
    for t in range(36):
        pose = np.eye(4)
        pose[0, 3] = 1.0 * t                          # ego at x = t in the world
        seen = t < 20
        tr = trk.step(_frame(t, car - pose[:3, 3]) if seen else _frame(t, np.zeros((0, 3))),
                      pose)
        if t < 20:
            assert tr.reported.tolist() == [True] and tr.det_index.tolist() == [0]
            np.testing.assert_allclose(tr.xyz[0], car, atol=1e-6)
            np.testing.assert_allclose(tr.xyz_pred[0], car, atol=1e-6)
            ids.add(int(tr.ids[0]))
        elif t < 20 + n_max:
            assert tr.reported.tolist() == [False] and tr.matched.tolist() == [False]
            assert tr.confirmed.tolist() == [True]
        else:
            assert len(tr.ids) == 0
    assert len(ids) == 1


def test_greedy_in_detection_order_weighted_by_its_confidence():
    """Two tracks 1.5 m apart; a detection between them goes to the first detection's pick,
    in detection order, not to the globally nearest pair (CasTrack's greedy)."""
    trk = castrack(preset="pvrcnn")
    tr = trk.step(_frame(0, [[10.0, 0.0, 0.0], [10.0, 1.5, 0.0]]), None)
    assert tr.ids.tolist() == [0, 1]
    # detection 0 at y=0.9 is nearer track 1 (0.6 m) than track 0 (0.9 m); detection 1 at
    # y=1.4 then has only track 0 left (1.4 m * its confidence 0.55 < 2)
    tr = trk.step(_frame(1, [[10.0, 0.9, 0.0], [10.0, 1.4, 0.0]]), None)
    by_det = dict(zip(tr.det_index.tolist(), tr.ids.tolist(), strict=False))
    assert by_det == {0: 1, 1: 0}


def test_prolonged_occlusion_runs_with_its_stress_metrics():
    from sim.run.runner import run_scenario
    from sim.run.scenario import load_scenario

    s = load_scenario("prolonged_occlusion", ["seed=0", "duration=14"])
    m = run_scenario(s, tracker="castrack").metrics["summary"]
    for k in ("HOTA", "MOTA", "drift_mean_m", "drift_coverage", "ghost_tracks_confirmed",
              "reid_rate", "confirm_latency_frames", "legit_never_confirmed"):
        assert m[k] is not None, k
    assert 0.2 < m["HOTA"] < 1 and m["drift_mean_m"] > 0 and m["n_occlusion_episodes"] >= 1
    # its coasting memory (12 frames at PV-RCNN's config) is shorter than the occlusions
    assert m["reid_rate"] == 0.0


def test_identity_poses_change_no_row(tmp_path):
    """--poses runs its registration to the world and back (its register_bbs, then its
    writer's inverse): with identity poses, as its reference was run, the rows are the same."""
    seq = "0012"
    dets = tmp_path / "dets"
    dets.mkdir()
    (dets / f"{seq}.txt.gz").symlink_to(DATA / "detections" / "pvrcnn" / f"{seq}.txt.gz")
    poses = tmp_path / "poses"
    poses.mkdir()
    n = read_sequence(dets / f"{seq}.txt.gz").n_frames
    (poses / f"{seq}.txt").write_text("1 0 0 0 0 1 0 0 0 0 1 0\n" * n)
    common = ["--tracker", "castrack", "--preset", "pvrcnn", "--calib", str(DATA / "calib")]
    assert main(["track", str(dets), str(tmp_path / "a"), *common]) == 0
    assert main(["track", str(dets), str(tmp_path / "b"), *common, "--poses", str(poses)]) == 0
    r = compare_folders(tmp_path / "b", tmp_path / "a").total
    assert r.reference > 100 and r.identical and r.boxes_differ == 0


def test_a_factorys_writing_defaults_and_the_options_over_them():
    from argparse import Namespace

    from sim.cli.track import Writing, build_writing
    from sim.trackers import _unregister, register_tracker

    assert build_writing(Namespace(tracker="castrack")) == Writing(last_frame="skip")
    assert build_writing(Namespace(tracker="castrack", last_frame="write", box2d="projected")) \
        == Writing(box2d="projected")
    assert build_writing(Namespace(tracker="nearest")) == Writing()

    def bad():
        return None

    bad.writing = {"last_frames": "skip"}
    register_tracker("bad-writing", bad)
    try:
        with pytest.raises(UserError, match="'bad-writing'.*names 'last_frames'; expected a "
                                            "dict of box2d, last_frame"):
            build_writing(Namespace(tracker="bad-writing"))
        bad.writing = {"last_frame": "never"}
        with pytest.raises(UserError, match="Writing.last_frame: expected one of"):
            build_writing(Namespace(tracker="bad-writing"))
    finally:
        _unregister("bad-writing")
