"""sim.trackers.oracle: true association, true-noise Kalman filter, every Tracks field."""
from __future__ import annotations

import math

import numpy as np
import pytest

from robmot.config import TrackerConfig
from robmot.kalman import full_matrices
from robmot.types import Detections
from sim.base.frames import (
    ORIGIN_CLUTTER,
    ORIGIN_DUPLICATE,
    ORIGIN_GHOST,
    ORIGIN_TRUE,
    SensorFrame,
    TruthFrame,
)
from sim.metrics import evaluate
from sim.trackers import make_tracker

VAR = (0.03, 0.01)                                  # true LiDAR-frame jitter variances [m²]
CFG = TrackerConfig(dt_var_x=VAR[0], dt_var_y=VAR[1])


def pose(x, y, yaw):
    T = np.eye(4)
    T[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    T[:2, 3] = (x, y)
    return T


def stream(n_frames=80, n_veh=5, hide=(2, range(20, 35)), seed=0):
    """Straight-line vehicles seen from a moving, turned ego: jittered true detections in the
    LiDAR frame, one duplicate of vehicle 0, one ghost and one clutter box per frame."""
    rng = np.random.default_rng(seed)
    start = np.column_stack([15.0 + 8.0 * np.arange(n_veh), np.linspace(-6, 6, n_veh)])
    vel = np.column_stack([np.linspace(5, 12, n_veh), np.linspace(0.5, -0.5, n_veh)])
    truth, sensor = [], []
    for t in range(n_frames):
        P = pose(2.0 * 0.1 * t, 1.0, 0.3)           # ego drives at 2 m/s, heading 0.3 rad
        xy = start + vel * 0.1 * t
        ids = np.arange(n_veh) + 10
        truth.append(TruthFrame(frame=t, t=0.1 * t, ids=ids,
                                xyz=np.column_stack([xy, np.zeros(n_veh)]),
                                lwh=np.tile([4.0, 1.8, 1.5], (n_veh, 1)),
                                yaw=np.zeros(n_veh), velocity=vel.copy(),
                                kind=np.zeros(n_veh, np.int8), ego_pose=P))
        seen = np.ones(n_veh, bool)
        if t in hide[1]:
            seen[hide[0]] = False
        inv = np.linalg.inv(P)
        local = (np.column_stack([xy, np.zeros(n_veh), np.ones(n_veh)]) @ inv.T)[:, :3]
        local[:, :2] += rng.normal(0, np.sqrt(VAR), (n_veh, 2))
        d_xyz = [
            local[seen],
            local[:1] + [0.6, 0.3, 0],
            [[30.0, -4, 0]],
            rng.uniform(5, 60, (1, 3)),
        ]
        tid = [ids[seen], [ids[0]], [-1], [-1]]
        org = [
            np.full(seen.sum(), ORIGIN_TRUE),
            [ORIGIN_DUPLICATE],
            [ORIGIN_GHOST],
            [ORIGIN_CLUTTER],
        ]
        xyz = np.concatenate(d_xyz)
        m = xyz.shape[0]
        score = np.r_[np.full(seen.sum(), 0.9), 0.95, 0.99, 0.99]   # duplicate scores higher
        sensor.append(
            SensorFrame(
                detections=Detections(
                    xyz, np.tile([4.0, 1.8, 1.5], (m, 1)), np.full(m, -0.3), score
                ),
                truth_id=np.concatenate(tid).astype(np.int64),
                origin=np.concatenate(org).astype(np.int8),
                ghost_id=np.where(np.concatenate(org) == ORIGIN_GHOST, 0, -1),
                visible=seen.astype(float),
                evaluable=seen,
            )
        )
    return truth, sensor


def run_oracle(truth, sensor, config=CFG):
    trk = make_tracker("oracle", config)
    hist = [trk.step(s, tf.ego_pose) for tf, s in zip(truth, sensor, strict=False)]
    return trk, trk.finalize(hist)


def test_oracle_straight_line_is_near_perfect():
    truth, sensor = stream()
    trk, hist = run_oracle(truth, sensor)
    assert trk.name == "oracle"
    m = evaluate(truth, sensor, hist, similarity="center", tracker_name="oracle", seed=0)
    s = m["summary"]
    assert s["MOTA"] > 0.99 and s["IDSW"] == 0 and s["FP"] == 0
    assert s["HOTA"] > 0.85 and s["IDF1"] == 1.0
    assert s["reid_rate"] == 1.0 and s["n_occlusion_episodes"] == 1
    # 15 hidden frames (1.5 s) coasting on a constant-acceleration estimate
    assert s["drift_mean_m"] < 0.5 and s["drift_max_m"] < 1.0
    assert s["confirm_latency_frames"] == 0.0        # reported from the first detection
    assert s["ghost_tracks_confirmed"] == 0 and s["ghost_frames_reported"] == 0
    assert s["legit_never_confirmed"] == 0


def test_cv_oracle_coasts_with_less_drift():
    from sim.trackers.oracle import make_cv_tracker

    truth, sensor = stream()
    trk = make_cv_tracker(CFG)
    hist = [trk.step(s, tf.ego_pose) for tf, s in zip(truth, sensor, strict=False)]
    assert trk.name == "oracle-cv" and hist[-1].velocity.shape == (5, 2)
    assert all((h.P_diag[:, 4:] == 0).all() for h in hist)        # acceleration pinned
    cv = evaluate(truth, sensor, hist, tracker_name="oracle-cv", seed=0)["summary"]
    _, hist_ca = run_oracle(truth, sensor)
    ca = evaluate(truth, sensor, hist_ca, tracker_name="oracle", seed=0)["summary"]
    assert cv["MOTA"] > 0.99 and cv["drift_mean_m"] < 0.3
    assert cv["drift_mean_m"] < ca["drift_mean_m"]


def test_every_tracks_field_and_reporting():
    truth, sensor = stream(n_frames=30)
    _, hist = run_oracle(truth, sensor)
    h = hist[25]                                      # vehicle 12 (index 2) is hidden here
    T = len(h)
    assert T == 5                                     # one per vehicle, ghosts/duplicates ignored
    for name, shape in (("xyz", (T, 3)), ("xyz_pred", (T, 3)), ("lwh", (T, 3)), ("yaw", (T,)),
                        ("velocity", (T, 2)), ("P_diag", (T, 6)), ("certainty", (T,))):
        assert getattr(h, name).shape == shape, name
    assert np.isfinite(h.P_diag).all() and (h.P_diag > 0).all()
    coasting = ~h.matched
    assert coasting.sum() == 1 and (h.det_index[coasting] == -1).all()
    assert np.isnan(h.score[coasting]).all() and (h.score[h.matched] == 0.9).all()
    # the duplicate of vehicle 10 scores higher, but the true-origin detection is kept
    s = sensor[25]
    assert (s.origin[h.det_index[h.matched]] == ORIGIN_TRUE).all()
    assert h.reported.tolist() == h.matched.tolist()          # report_coasting is False
    assert h.confirmed.all() and hist[0].reported.all()
    # velocities converge to the truth
    np.testing.assert_allclose(h.velocity[h.matched], truth[25].velocity[h.matched], atol=1.0)
    # coasting rows report the prediction
    np.testing.assert_allclose(h.xyz[coasting], h.xyz_pred[coasting])
    _, hist2 = run_oracle(truth, sensor, CFG.replace(report_coasting=True))
    assert hist2[25].reported.all()


def test_projection_lidar_to_world():
    P = pose(100.0, 50.0, math.pi / 2)
    det = Detections(np.array([[10.0, 0.0, 1.0]]), np.array([[4.0, 2, 1.5]]), np.array([0.0]),
                     np.array([1.0]))
    s = SensorFrame(det, np.array([5]), np.array([ORIGIN_TRUE], np.int8), np.array([-1]),
                    np.ones(1), np.ones(1, bool))
    h = make_tracker("oracle", CFG).step(s, P)
    np.testing.assert_allclose(h.xyz[0], [100.0, 60.0, 1.0], atol=1e-12)
    assert h.yaw[0] == pytest.approx(math.pi / 2)


def test_filter_matches_filterpy_with_rotated_noise():
    from filterpy.kalman import KalmanFilter

    truth, sensor = stream(n_frames=25, hide=(2, range(10, 14)))
    _, hist = run_oracle(truth, sensor)
    F, Q, H = full_matrices(CFG.dt, CFG.q_v, CFG.q_a)
    C = truth[0].ego_pose[:2, :2]
    kf = KalmanFilter(dim_x=6, dim_z=2)
    kf.F, kf.Q, kf.H = F, Q, H
    kf.R = C @ np.diag(VAR) @ C.T
    kf.P = np.diag([CFG.p0_pos] * 2 + [CFG.p0_vel] * 2 + [CFG.p0_acc] * 2)
    v = 12                                             # the vehicle hidden on frames 10..13
    for t, (tf, s, h) in enumerate(zip(truth, sensor, hist, strict=False)):
        j = int(np.nonzero(s.truth_id == v)[0][0]) if (s.truth_id == v).any() else None
        z = None if j is None else (s.detections.xyz[j] @ tf.ego_pose[:3, :3].T
                                    + tf.ego_pose[:3, 3])[:2]
        row = int(np.nonzero(h.ids == hist[0].ids[2])[0][0])
        if t == 0:
            kf.x = np.r_[z, np.zeros(4)]
        else:
            kf.predict()
            np.testing.assert_allclose(h.xyz_pred[row, :2], kf.x[:2], atol=1e-9)
            if z is not None:
                kf.update(z)
        assert bool(h.matched[row]) == (z is not None)
        np.testing.assert_allclose(h.xyz[row, :2], kf.x[:2], atol=1e-9)
        np.testing.assert_allclose(h.P_diag[row], np.diag(kf.P), atol=1e-9)


def test_track_dropped_after_horizon_and_id_kept():
    from sim.trackers.oracle import OracleTracker

    truth, sensor = stream(n_frames=40, hide=(2, range(5, 30)))
    trk = OracleTracker(CFG, horizon_frames=10)
    hist = [trk.step(s, tf.ego_pose) for tf, s in zip(truth, sensor, strict=False)]
    vid_track = hist[0].ids[2]
    assert vid_track in hist[13].ids and vid_track not in hist[15].ids
    assert vid_track in hist[30].ids                   # back under the same id
