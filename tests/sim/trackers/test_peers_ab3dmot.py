"""The built-in `ab3dmot` (sim/trackers/ab3dmot.py) writes the rows AB3DMOT's own code writes.

data/kitti/reference/ab3dmot/<det>/ is what AB3DMOT (xinshuoweng/AB3DMOT, snapshot 61f3bd7,
its KITTI configuration, detections with score > 0, online output) wrote on the vendored CasA
and PointRCNN detections of the val sequences (data/kitti/README.md). `robmot track --tracker
ab3dmot --preset DET` must write every one of its rows (same frame, camera-frame centre within
2e-3 m, the same 2D box), no other row, with ids one to one per sequence (sim.kitti.rows), and
so score the reference's HOTA. The pieces are checked against hand-computed values and dense
matrices; on simulated runs it must give the stress metrics.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from robmot.types import Detections
from sim.base.errors import ConfigError
from sim.cli import main
from sim.kitti.rows import compare_folders
from sim.trackers import ab3dmot
from sim.trackers.ab3dmot import affinity, footprint, hull_area, hull_area_exact, make_tracker

DATA = Path(__file__).parents[3] / "data" / "kitti"
DETECTORS = ("casa", "pointrcnn")


def _val(det: str) -> list[str]:
    return sorted(p.name[:4] for p in (DATA / "reference" / "ab3dmot" / det).glob("*.txt.gz"))


@pytest.fixture(scope="module")
def tracked(tmp_path_factory):
    """ab3dmot's output folder per detector, tracked by `robmot track` on the val sequences
    the reference has (their detection files copied into a folder of their own)."""
    root = tmp_path_factory.mktemp("ab3dmot")
    out = {}
    for det in DETECTORS:
        dets = root / f"{det}-val"
        dets.mkdir()
        for name in _val(det):
            src = DATA / "detections" / det / f"{name}.txt.gz"
            if src.exists():                       # CasA has no 0019 upstream
                shutil.copy(src, dets / src.name)
        out[det] = root / det
        assert main(["track", str(dets), str(out[det]), "--tracker", "ab3dmot", "--preset", det,
                     "--calib", str(DATA / "calib")]) == 0
    return out


@pytest.mark.parametrize("det", DETECTORS)
def test_ab3dmot_writes_every_row_of_the_reference(tracked, det):
    result = compare_folders(tracked[det], DATA / "reference" / "ab3dmot" / det,
                             sequences=_val(det))
    t = result.total
    assert t.reference == {"casa": 9226, "pointrcnn": 12455}[det] and len(result.sequences) == 11
    assert (t.missing, t.extra, t.conflicts) == (0, 0, 0), result.table()
    assert t.boxes_differ == 0, result.table()     # the last detection's 2D box, as AB3DMOT
    assert result.identical


def test_ab3dmot_scores_the_reference_hota(tracked):
    from sim.kitti.evaluate import evaluate_folder

    det = "pointrcnn"
    ours = evaluate_folder(tracked[det], split="val", calib=DATA / "calib", by_range=False)
    ref = evaluate_folder(DATA / "reference" / "ab3dmot" / det, split="val",
                          calib=DATA / "calib", by_range=False)
    h, r = ours.combined.summary["HOTA"], ref.combined.summary["HOTA"]
    assert 0.70 < r < 0.74                         # README: 72.00
    assert abs(h - r) <= 0.0005


def test_the_comparison_catches_another_configuration(tracked, tmp_path):
    """min_hits 1 instead of 3 on one sequence: extra rows, caught."""
    dets = tmp_path / "dets"
    dets.mkdir()
    shutil.copy(DATA / "detections" / "pointrcnn" / "0012.txt.gz", dets)
    assert main(["track", str(dets), str(tmp_path / "out"), "--tracker", "ab3dmot", "--preset",
                 "pointrcnn", "--tracker-set", "min_hits=1", "--calib", str(DATA / "calib")]) == 0
    t = compare_folders(tmp_path / "out", DATA / "reference" / "ab3dmot" / "pointrcnn",
                        sequences=["0012"]).total
    assert t.extra > 0 and t.missing == 0 and not t.identical


# --------------------------------------------------------------------------------------------
def _box(x=0.0, y=1.5, z=10.0, theta=0.0, ln=4.0, w=2.0, h=1.5):
    return np.array([[x, y, z, theta, ln, w, h]])


def test_giou_by_hand():
    a = _box()
    assert affinity(a, a)[0, 0] == pytest.approx(1.0, abs=1e-6)
    assert affinity(a, _box(theta=np.pi))[0, 0] == pytest.approx(1.0, abs=1e-6)
    # θ = 0: length along the camera x. Half a length apart: I = A/2, U = C = 3A/2
    assert affinity(a, _box(x=2.0))[0, 0] == pytest.approx(1 / 3, abs=1e-6)
    # two lengths apart: I = 0, U = 2A, C = 3A -> 2/3 - 1
    assert affinity(a, _box(x=8.0))[0, 0] == pytest.approx(-1 / 3, abs=1e-6)
    # half the height apart (y down): I = V/2, U = 3V/2, C = 3V/2 -> 1/3
    assert affinity(a, _box(y=1.5 + 0.75))[0, 0] == pytest.approx(1 / 3, abs=1e-6)
    assert affinity(a, _box(x=2.0), "iou_2d")[0, 0] == pytest.approx(1 / 3, abs=1e-6)
    assert affinity(a, _box(x=8.0), "iou_3d")[0, 0] == 0.0
    assert affinity(a, _box(x=2.0)).dtype == np.float32      # as the code stores it


def test_hull_area_against_the_exact_one():
    rng = np.random.default_rng(3)
    n = 4000
    b = np.column_stack([rng.uniform(-20, 20, n), np.ones(n), rng.uniform(5, 50, n),
                         rng.uniform(-4, 4, n), rng.uniform(3, 5, n), rng.uniform(1.4, 2, n)])
    c = b.copy()
    c[:, [0, 2]] += rng.normal(0, 3, (n, 2))
    c[:, 3] += rng.normal(0, 1, n)
    c[:200] = b[:200]                                # equal boxes (ties: the exact path)
    b[200:400, 3] = 0.0                              # aligned edges: one a metre along x
    c[200:400] = b[200:400]
    c[200:400, 0] += 1.0
    pts = np.concatenate([footprint(b[:, 0], b[:, 2], b[:, 3], b[:, 4], b[:, 5]),
                          footprint(c[:, 0], c[:, 2], c[:, 3], c[:, 4], c[:, 5])], axis=1)
    fast, exact = hull_area(pts), hull_area_exact(pts)
    assert np.abs(fast - exact).max() < 1e-9
    assert fast[:200] == pytest.approx(b[:200, 4] * b[:200, 5], rel=1e-9)
    assert fast[200:400] == pytest.approx((b[200:400, 4] + 1) * b[200:400, 5], rel=1e-9)


def test_the_kalman_filter_is_the_dense_one():
    """The tracker's per-component filter against filterpy's dense equations (F, H, P_0, Q,
    R of kalman_filter.py, Joseph-form update) on one track over a few frames."""
    F = np.eye(10)
    F[[0, 1, 2], [7, 8, 9]] = 1
    H = np.eye(7, 10)
    P = np.diag([10.0] * 7 + [10000.0] * 3)
    Q = np.diag([1.0] * 7 + [0.01] * 3)
    R = np.eye(7)
    zs = [np.array([1.0 + 0.8 * t, 1.6, 20.0 - 1.1 * t, 0.1, 4.0, 1.7, 1.5]) for t in range(5)]
    x = np.r_[zs[0], 0, 0, 0]
    trk = ab3dmot.AB3DMOT()
    frame = _kitti_frame(zs[0], 0)
    trk.step(frame, None)
    for t, z in enumerate(zs[1:], 1):
        x, P = F @ x, F @ P @ F.T + Q
        K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
        x = x + K @ (z - H @ x)
        A = np.eye(10) - K @ H
        P = A @ P @ A.T + K @ R @ K.T
        trk.step(_kitti_frame(z, t), None)
        assert trk.x[0] == pytest.approx(x, abs=1e-9)
        assert trk.P_box[0] == pytest.approx(np.diag(P)[:7], rel=1e-9)
        assert trk.P_pv[0] == pytest.approx(P[[0, 1, 2], [7, 8, 9]], rel=1e-9)
        assert trk.P_vel[0] == pytest.approx(np.diag(P)[7:], rel=1e-9)


class _Frame:
    def __init__(self, detections, frame, kitti=None, bbox2d=None):
        self.detections, self.frame, self.kitti, self.bbox2d, self.calib = \
            detections, frame, kitti, bbox2d, None


def _kitti_frame(z, t):
    z = np.atleast_2d(z)
    kitti = {"xyz_cam": z[:, :3], "hwl": z[:, [6, 5, 4]], "rotation_y": z[:, 3],
             "score": np.ones(len(z))}
    det = Detections(np.zeros((len(z), 3)), np.ones((len(z), 3)), np.zeros(len(z)),
                     np.ones(len(z)))
    return _Frame(det, t, kitti)


def test_output_rules_of_the_code():
    """Reported in the first min_hits frames, then only with min_hits detections; a coasting
    track is reported for max_age - 1 frames at its prediction, with its last 2D box."""
    trk = make_tracker(preset="casa")
    steps = []
    for t in range(6):
        z = [_box(z=10 + 0.5 * t)[0]] + ([_box(x=-8.0, z=15.0)[0]] if t == 4 else [])
        steps.append(trk.step(_kitti_frame(np.array(z), t), None))
    assert [len(s) for s in steps] == [1, 1, 1, 1, 2, 2]
    assert all(s.reported[0] and s.confirmed[0] == (t >= 2) for t, s in enumerate(steps))
    assert not steps[4].reported[1] and steps[4].matched[1]       # a new track, unconfirmed
    empty = np.zeros((0, 7))
    assert not steps[5].reported[1]                  # coasting, unconfirmed
    a = trk.step(_kitti_frame(empty, 6), None)           # the car missed once: coasting
    assert a.reported.tolist() == [True] and not a.matched[0] and a.det_index[0] == -1
    assert a.xyz_pred[0] == pytest.approx(a.xyz[0])      # its row is the prediction
    assert trk.step(_kitti_frame(empty, 7), None).ids.size == 0        # max_age 2: dropped


def test_presets_and_settings(capsys):
    assert make_tracker(preset="casa").config == ab3dmot.KITTI == make_tracker().config
    assert make_tracker(preset="pvrcnn", min_hits=1).config.min_hits == 1
    with pytest.raises(ConfigError, match="preset.*casa-online"):
        make_tracker(preset="casa-online")
    with pytest.raises(ConfigError, match="algorithm"):
        make_tracker(algorithm="auction")
    assert main(["track", str(DATA / "detections" / "casa"), "unused-out", "--tracker",
                 "ab3dmot", "--tracker-set", "bogus=1"]) == 2
    assert "--tracker-set bogus" in capsys.readouterr().err


def test_the_world_adapter_does_not_depend_on_the_ego_pose():
    """The same world-frame cars, seen from a moving, turning ego: the same world tracks."""
    rng = np.random.default_rng(0)
    cars = np.array([[10.0, 2.0, 0.8], [25.0, -4.0, 0.8], [40.0, 6.0, 0.9]])
    vel = np.array([[1.0, 0.0, 0.0], [-0.8, 0.1, 0.0], [0.5, 0.5, 0.0]])
    lwh = np.array([[4.2, 1.8, 1.5], [3.9, 1.7, 1.6], [4.5, 1.9, 1.5]])
    a, b = make_tracker(), make_tracker()
    for t in range(8):
        xyz = cars + t * vel + rng.normal(0, 0.05, (3, 3))
        yaw = np.array([0.0, 3.0, 0.78]) + rng.normal(0, 0.02, 3)
        ang = 0.1 * t
        pose = np.eye(4)
        pose[:2, :2] = [[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]]
        pose[:3, 3] = [2.0 * t, 0.5 * t, 0.0]
        inv = np.linalg.inv(pose)
        lidar = xyz @ inv[:3, :3].T + inv[:3, 3]
        ta = a.step(_Frame(Detections(xyz, lwh, yaw, np.ones(3)), t), None)
        tb = b.step(_Frame(Detections(lidar, lwh, yaw - ang, np.ones(3)), t), pose)
        assert ta.ids.tolist() == tb.ids.tolist() == [1, 2, 3]
        assert tb.xyz == pytest.approx(ta.xyz, abs=1e-9)
        assert tb.velocity == pytest.approx(ta.velocity, abs=1e-9)
    # it follows the cars: world positions and velocities [m/s] (dt 0.1)
    assert ta.xyz == pytest.approx(cars + 7 * vel, abs=0.15)
    assert ta.velocity == pytest.approx(vel[:, :2] / 0.1, abs=2.5)


def test_a_simulated_run_gives_the_stress_metrics():
    from sim.run.runner import run_scenario
    from sim.run.scenario import load_scenario

    s = load_scenario("prolonged_occlusion", ["seed=0", "duration=8"])
    m = run_scenario(s, tracker="ab3dmot").metrics["summary"]
    for k in ("HOTA", "MOTA", "drift_mean_m", "ghost_tracks_confirmed", "legit_never_confirmed",
              "confirm_latency_frames"):
        assert m[k] is not None, k
    assert 0.3 < m["HOTA"] < 1.0
    assert m["ghost_tracks_confirmed"] >= 1             # confirmed after 3 hits, no validity


def test_a_study_sweeps_its_settings(tmp_path):
    """Built in like any tracker: a study takes `ab3dmot` and sweeps a setting of it."""
    from sim.study import run_study, study_from_dict
    from sim.study.table import read_table

    study = study_from_dict({"name": "peers", "scenarios": ["prolonged_occlusion"],
                             "trackers": ["ab3dmot"], "seeds": [0],
                             "grid": {"tracker.set.max_age": [2, 30]},
                             "set": {"duration": 8.0}})
    out = run_study(study, tmp_path / "st", workers=1, progress=False)
    assert (out.ran, out.failed) == (2, 0)
    tab = read_table(tmp_path / "st")
    cov = dict(
        zip(
            tab["tracker.set.max_age"].to_pylist(), tab["drift_coverage"].to_pylist(), strict=False
        )
    )
    assert cov[2] < cov[30]                       # kept longer, it coasts through more frames
