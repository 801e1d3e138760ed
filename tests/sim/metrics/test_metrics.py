"""sim.metrics: TrackEval adapter on hand-computed micro scenes, DontCare, range bins,
testbed metrics (drift, re-id, ghosts, latency) on hand-made truth/track pairs,
py-motmetrics cross-check, JSON layout."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from robmot.types import Detections, Tracks
from sim.base.frames import ORIGIN_CLUTTER, ORIGIN_GHOST, ORIGIN_TRUE, SensorFrame, TruthFrame
from sim.metrics import RANGE_BINS, SUMMARY_KEYS, combine, evaluate
from sim.metrics.similarity import bev_iou, center_similarity, similarity_matrix

LWH = (4.0, 2.0, 1.5)


# ---------------------------------------------------------------------------- builders
def ego(x=0.0, y=0.0, yaw=0.0):
    T = np.eye(4)
    T[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    T[:2, 3] = (x, y)
    return T


def truth(t, ids, xy, pose=None):
    n = len(ids)
    xy = np.asarray(xy, float).reshape(n, 2)
    return TruthFrame(frame=t, t=0.1 * t, ids=np.asarray(ids, np.int64),
                      xyz=np.column_stack([xy, np.zeros(n)]), lwh=np.tile(LWH, (n, 1)),
                      yaw=np.zeros(n), velocity=np.zeros((n, 2)), kind=np.zeros(n, np.int8),
                      ego_pose=ego() if pose is None else pose)


def tracks(t, ids, xy, matched=None, det_index=None, reported=None, pred=None, confirmed=None):
    n = len(ids)
    xy = np.asarray(xy, float).reshape(n, 2)
    xyz = np.column_stack([xy, np.zeros(n)])
    m = np.ones(n, bool) if matched is None else np.asarray(matched, bool)
    di = np.where(m, np.arange(n), -1) if det_index is None else np.asarray(det_index)
    p = xyz if pred is None else np.column_stack([np.asarray(pred, float).reshape(n, 2),
                                                  np.zeros(n)])
    return Tracks(ids=np.asarray(ids, np.int64), xyz=xyz, xyz_pred=p, lwh=np.tile(LWH, (n, 1)),
                  yaw=np.zeros(n), velocity=np.zeros((n, 2)), P_diag=np.ones((n, 6)),
                  confirmed=np.ones(n, bool) if confirmed is None else np.asarray(confirmed),
                  certainty=np.ones(n), matched=m, det_index=di,
                  score=np.where(m, 1.0, np.nan),
                  reported=np.ones(n, bool) if reported is None else np.asarray(reported, bool),
                  frame=t)


def sensor(n_truth, det_truth_ids, origins=None, evaluable=None):
    m = len(det_truth_ids)
    d = Detections(np.zeros((m, 3)), np.tile(LWH, (m, 1)), np.zeros(m), np.ones(m))
    o = np.full(m, ORIGIN_TRUE) if origins is None else np.asarray(origins)
    ev = np.ones(n_truth, bool) if evaluable is None else np.asarray(evaluable, bool)
    return SensorFrame(detections=d, truth_id=np.asarray(det_truth_ids, np.int64),
                       origin=o.astype(np.int8), ghost_id=np.full(m, -1), visible=ev.astype(float),
                       evaluable=ev)


def run(T, K, S=None, **kw):
    return evaluate(T, S, K, similarity=kw.pop("similarity", "center"), tracker_name="test",
                    seed=0, **kw)


def straight(n_frames, x0=10.0):
    return [truth(t, [1], [[x0 + t, 0.0]]) for t in range(n_frames)]


# ---------------------------------------------------------------------------- similarity
def test_center_similarity_threshold_is_2m():
    s = center_similarity(np.array([[0.0, 0.0]]), np.array([[2.0, 0.0], [0.0, 1.0], [5.0, 0]]))
    np.testing.assert_allclose(s, [[0.5, 0.75, 0.0]])


def test_bev_iou_exact_values():
    z, sq = np.zeros((1, 2)), np.array([[2.0, 2.0]])
    assert bev_iou(z, sq, np.zeros(1), z, sq, np.zeros(1))[0, 0] == pytest.approx(1.0)
    # square vs itself turned 45°: octagon of area 8(√2−1); IoU = √2/2
    assert bev_iou(z, sq, np.zeros(1), z, sq, np.array([np.pi / 4]))[0, 0] == \
        pytest.approx(math.sqrt(0.5), abs=1e-12)
    # shifted by half a side: IoU = 2 / 6
    assert bev_iou(z, sq, np.zeros(1), np.array([[1.0, 0]]), sq, np.zeros(1))[0, 0] == \
        pytest.approx(1 / 3)
    far = bev_iou(z, sq, np.zeros(1), np.array([[5.0, 0]]), sq, np.zeros(1))
    assert far[0, 0] == 0.0


def test_bev_iou_matches_grid_integration():
    rng = np.random.default_rng(3)
    a = (np.array([[0.3, -0.2]]), np.array([[4.2, 1.8]]), np.array([0.4]))
    b = (np.array([[1.0, 0.5]]), np.array([[3.5, 2.2]]), np.array([-0.9]))
    iou = bev_iou(*a, *b)[0, 0]
    p = rng.uniform(-4, 4, (400_000, 2))

    def inside(xy, lw, yaw):
        d = p - xy
        c, s = math.cos(yaw[0]), math.sin(yaw[0])
        lx, ly = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
        return (abs(lx) <= lw[0, 0] / 2) & (abs(ly) <= lw[0, 1] / 2)

    ia, ib = inside(*a), inside(*b)
    assert iou == pytest.approx((ia & ib).sum() / (ia | ib).sum(), abs=0.01)
    assert 0.2 < iou < 0.8


# ---------------------------------------------------------------------------- micro scenes
def test_perfect_tracking():
    T = [truth(t, [1, 2], [[10 + t, 0], [10 + t, 8]]) for t in range(10)]
    K = [tracks(t, [5, 6], [[10 + t, 0], [10 + t, 8]]) for t in range(10)]
    s = run(T, K)["summary"]
    assert (s["MOTA"], s["IDSW"], s["IDF1"], s["FP"], s["FN"]) == (1.0, 0, 1.0, 0, 0)
    assert s["HOTA"] == pytest.approx(1.0) and s["DetA"] == pytest.approx(1.0)
    assert (s["MT"], s["ML"], s["MOTP"]) == (2, 0, pytest.approx(1.0))


def test_one_id_switch():
    T = straight(10)
    K = [tracks(t, [1 if t < 5 else 2], [[10 + t, 0]]) for t in range(10)]
    s = run(T, K)["summary"]
    assert s["IDSW"] == 1
    assert s["MOTA"] == pytest.approx(0.9)          # (10 − 0 − 1) / 10
    assert s["IDF1"] == pytest.approx(0.5)          # IDTP 5, IDFN 5, IDFP 5
    assert s["DetA"] == pytest.approx(1.0)
    assert s["AssA"] == pytest.approx(0.5)          # each TP: 5 / (5 + 5 + 0)
    assert s["HOTA"] == pytest.approx(math.sqrt(0.5))


def test_one_false_positive():
    T = straight(10)
    K = [tracks(t, [1, 9] if t == 3 else [1], [[10 + t, 0], [20, 5]] if t == 3 else [[10 + t, 0]])
         for t in range(10)]
    s = run(T, K)["summary"]
    assert (s["FP"], s["FN"], s["IDSW"]) == (1, 0, 0)
    assert s["MOTA"] == pytest.approx(0.9)
    assert s["IDF1"] == pytest.approx(10 / 10.5)
    assert s["HOTA"] == pytest.approx(math.sqrt(10 / 11))   # DetA 10/11, AssA 1


def test_one_miss():
    T = straight(10)
    K = [tracks(t, [1] if t != 5 else [], [[10 + t, 0]] if t != 5 else np.zeros((0, 2)))
         for t in range(10)]
    s = run(T, K)["summary"]
    # TrackEval's CLEAR skips a frame without any tracker box before its fragmentation
    # bookkeeping, so this gap is no fragmentation
    assert (s["FP"], s["FN"], s["IDSW"], s["Frag"]) == (0, 1, 0, 0)
    assert s["MOTA"] == pytest.approx(0.9)
    assert s["IDF1"] == pytest.approx(9 / 9.5)
    assert s["HOTA"] == pytest.approx(0.9)          # DetA 0.9, AssA 9/10
    # with some other box in that frame, the gap does fragment the track
    K[5] = tracks(5, [8], [[40, 30]])
    s = run(T, K)["summary"]
    assert (s["FP"], s["FN"], s["Frag"]) == (1, 1, 1)


def test_localisation_error_scores_motp_in_metres():
    T = straight(4)
    K = [tracks(t, [1], [[10 + t, 1.0]]) for t in range(4)]        # 1 m off: similarity 0.75
    s = run(T, K)["summary"]
    assert s["MOTA"] == 1.0 and s["MOTP"] == pytest.approx(0.75)
    assert s["MOTP_m"] == pytest.approx(1.0)
    # HOTA's alphas 0.05..0.75 match (15 of 19), 0.8..0.95 do not
    assert s["DetA"] == pytest.approx(15 / 19)
    far = run(T, [tracks(t, [1], [[10 + t, 2.5]]) for t in range(4)])["summary"]
    assert (far["FP"], far["FN"], far["MOTA"]) == (4, 4, -1.0)    # beyond the 2 m gate


def test_reported_mask_is_what_is_evaluated():
    T = straight(6)
    K = [tracks(t, [1], [[10 + t, 0]], reported=[t >= 2]) for t in range(6)]
    s = run(T, K)["summary"]
    assert (s["FN"], s["FP"]) == (2, 0)


# ---------------------------------------------------------------------------- occlusion
HIDE = range(5, 17)                                 # 12 hidden frames


def occlusion_case(reid: bool, report_coasting=False, coast_offset=0.0):
    """Vehicle detected 0-4 and 17-24, DontCare while hidden. Track 1 coasts with a prior
    0.1 m per hidden frame behind the vehicle; without re-id it dies at 11 and track 2 takes
    over at 17."""
    T, S, K = [], [], []
    for t in range(25):
        T.append(truth(t, [7], [[10 + t, 0]]))
        hidden = t in HIDE
        S.append(sensor(1, [] if hidden else [7], evaluable=[not hidden]))
        k = t - 4                                   # frames since last seen
        if not hidden:
            tid = 1 if (reid or t < 5) else 2
            pred = [[10 + t - (0.1 * k if (t == 17 and reid) else 0), 0]]
            K.append(tracks(t, [tid], [[10 + t, 0]], pred=pred))
        elif reid or t <= 11:
            p = [[10 + t - 0.1 * k, coast_offset]]
            K.append(tracks(t, [1], p, matched=[False], pred=p, reported=[report_coasting]))
        else:
            K.append(tracks(t, [], np.zeros((0, 2))))
    return T, S, K


def test_occlusion_with_reid():
    T, S, K = occlusion_case(reid=True)
    s = run(T, K, S)["summary"]
    assert (s["MOTA"], s["IDSW"], s["FN"], s["FP"]) == (1.0, 0, 0, 0)   # 13 evaluable frames
    assert s["reid_rate"] == 1.0 and s["n_occlusion_episodes"] == 1
    assert s["drift_mean_m"] == pytest.approx(0.1 * np.mean(np.arange(1, 13)))
    assert s["drift_max_m"] == pytest.approx(1.2)
    assert s["drift_at_reappearance_m"] == pytest.approx(1.3)
    assert s["hidden_frames"] == 12 and s["drift_coverage"] == 1.0


def test_occlusion_without_reid():
    T, S, K = occlusion_case(reid=False)
    s = run(T, K, S)["summary"]
    assert s["IDSW"] == 1 and s["MOTA"] == pytest.approx(12 / 13)
    assert s["reid_rate"] == 0.0
    # track 1 coasts frames 5..11 only
    assert s["drift_mean_m"] == pytest.approx(0.1 * np.mean(np.arange(1, 8)))
    assert s["drift_at_reappearance_m"] is None
    assert s["drift_coverage"] == pytest.approx(7 / 12)


def test_dontcare_swallows_coasting_reports_but_not_far_ones():
    T, S, K = occlusion_case(reid=True, report_coasting=True)
    assert run(T, K, S)["summary"]["FP"] == 0       # coasting boxes sit on DontCare truth
    T, S, K = occlusion_case(reid=True, report_coasting=True, coast_offset=3.0)
    assert run(T, K, S)["summary"]["FP"] == 12      # 3 m away: no DontCare match
    # without a sensor every truth box is evaluated: the hidden frames are FN then
    T, S, K = occlusion_case(reid=True)
    s = run(T, K, None)["summary"]
    assert s["FN"] == 12 and s["reid_rate"] is None and s["drift_mean_m"] is None


def test_short_gap_is_not_an_occlusion_episode():
    T, S, K = [], [], []
    for t in range(10):
        T.append(truth(t, [3], [[10 + t, 0]]))
        gap = t in (4, 5)
        S.append(sensor(1, [] if gap else [3]))
        K.append(tracks(t, [1], [[10 + t, 0]], matched=[not gap], pred=[[10 + t, 0.5]]))
    s = run(T, K, S)["summary"]
    assert s["n_occlusion_episodes"] == 0 and s["reid_rate"] is None
    assert s["drift_mean_m"] == pytest.approx(0.5) and s["hidden_frames"] == 2


# ---------------------------------------------------------------------------- ghosts, latency
def test_ghosts_latency_and_never_confirmed():
    """Vehicle 1 detected from frame 0, reported from frame 3 (latency 3); vehicle 2 detected
    twice, never confirmed; a ghost track (ghost detections on frames 0-5, confirmed from 2,
    reported 2-5 and coasting-reported on 6) and a clutter track never confirmed."""
    T, S, K = [], [], []
    for t in range(8):
        ids = [1, 2] if t < 2 else [1]
        T.append(truth(t, ids, [[10 + t, 0], [40, 10]][:len(ids)]))
        dets = [1] + ([2] if t < 2 else []) + ([-1] if t <= 5 else []) + ([-1] if t == 0 else [])
        org = [ORIGIN_TRUE] * (2 if t < 2 else 1) + ([ORIGIN_GHOST] if t <= 5 else []) + \
            ([ORIGIN_CLUTTER] if t == 0 else [])
        S.append(sensor(len(ids), dets, org))
        kid, kxy, km, kdi, krep, kconf = [1], [[10 + t, 0]], [True], [0], [t >= 3], [t >= 3]
        if t < 2:
            kid += [2]
            kxy += [[40, 10]]
            km += [True]
            kdi += [1]
            krep += [False]
            kconf += [False]
        if t <= 6:
            kid += [3]
            kxy += [[25, -8]]
            km += [t <= 5]
            kdi += [len(dets) - 1 - (t == 0) if t <= 5 else -1]
            krep += [t >= 2]
            kconf += [t >= 2]
        if t == 0:
            kid += [4]
            kxy += [[60, 30]]
            km += [True]
            kdi += [len(dets) - 1]
            krep += [False]
            kconf += [False]
        K.append(tracks(t, kid, kxy, matched=km, det_index=kdi, reported=krep, confirmed=kconf))
    m = run(T, K, S)
    s = m["summary"]
    assert s["ghost_tracks_confirmed"] == 1
    assert s["ghost_frames_reported"] == 5          # frames 2..6 of track 3
    assert s["legit_never_confirmed"] == 1          # vehicle 2
    assert s["confirm_latency_frames"] == pytest.approx(3.0)
    assert s["FP"] == 5 and s["FN"] == 3 + 2
    # track 3 sits at ~26 m: its ghost frames land in the 0-30 bin, vehicle 2 (41 m) in 30-50
    assert m["by_range"]["0-30"]["ghost_frames_reported"] == 5
    assert m["by_range"]["30-50"]["legit_never_confirmed"] == 1
    assert m["by_range"]["30-50"]["confirm_latency_frames"] is None


# ---------------------------------------------------------------------------- range bins
def test_range_bins_follow_the_moving_ego():
    # ego drives along x; vehicle A stays 10 m ahead, B 40 m ahead, C 70 m ahead (never tracked)
    T, K = [], []
    for t in range(6):
        ex = 5.0 * t
        T.append(truth(t, [1, 2, 3], [[ex + 10, 0], [ex + 40, 0], [ex + 70, 0]], pose=ego(ex)))
        xy = [[ex + 10, 0], [ex + 40, 0]] + ([[ex + 35, 20]] if t == 0 else [])
        K.append(tracks(t, [1, 2, 9][:len(xy)], xy))
    m = run(T, K)
    br = m["by_range"]
    assert (br["0-30"]["TP"], br["0-30"]["FN"], br["0-30"]["FP"]) == (6, 0, 0)
    assert (br["30-50"]["TP"], br["30-50"]["FP"], br["30-50"]["FN"]) == (6, 1, 0)
    assert (br["50-inf"]["TP"], br["50-inf"]["FN"], br["50-inf"]["MOTA"]) == (0, 6, 0.0)
    assert br["50-inf"]["ML"] == 1 and br["0-30"]["MT"] == 1
    s = m["summary"]
    assert (s["TP"], s["FP"], s["FN"]) == (12, 1, 6)


def test_track_matched_across_bin_edge_counts_in_truth_bin():
    # truth at 29.5 m (bin 0-30), track at 30.5 m: binned with its truth, so no FP/FN split
    T = [truth(0, [1], [[29.5, 0]])]
    K = [tracks(0, [1], [[30.5, 0]])]
    br = run(T, K)["by_range"]
    assert (br["0-30"]["TP"], br["30-50"]["FP"]) == (1, 0)


# ---------------------------------------------------------------------------- layout, combine
def test_json_layout_no_nan_and_empty_groups_are_null():
    T, S, K = occlusion_case(reid=True)
    m = run(T, K, S)
    text = json.dumps(m, allow_nan=False)
    assert set(SUMMARY_KEYS) <= set(m["summary"])
    assert set(m["by_range"]) == set(RANGE_BINS)
    for g in RANGE_BINS:
        assert set(SUMMARY_KEYS) <= set(m["by_range"][g])
    assert (m["similarity"], m["tracker"], m["seed"]) == ("center", "test", 0)
    assert m["by_range"]["50-inf"]["HOTA"] is None and m["by_range"]["50-inf"]["reid_rate"] is None
    for k in ("IDSW", "MT", "ML", "FP", "FN", "ghost_tracks_confirmed", "ghost_frames_reported"):
        assert type(m["summary"][k]) is int
    back = json.loads(text)
    assert back["summary"]["HOTA"] == m["summary"]["HOTA"]


def test_combine_sums_counts_then_derives():
    T1, S1, K1 = occlusion_case(reid=True)
    T2, S2, K2 = occlusion_case(reid=False)
    a, b = run(T1, K1, S1), run(T2, K2, S2)
    c = combine([json.loads(json.dumps(a)), json.loads(json.dumps(b))])
    s = c["summary"]
    assert s["IDSW"] == 1 and s["MOTA"] == pytest.approx(25 / 26)   # (26 − 1) / 26
    assert s["reid_rate"] == 0.5 and s["n_occlusion_episodes"] == 2
    assert s["IDF1"] == pytest.approx(
        (13 + 8) / (13 + 8 + 0.5 * (5 + 5))
    )  # IDTP 21, IDFN 5, IDFP 5
    n_a, n_b = 12, 7
    expect = (a["summary"]["drift_mean_m"] * n_a + b["summary"]["drift_mean_m"] * n_b) / (
        n_a + n_b
    )
    assert s["drift_mean_m"] == pytest.approx(expect)
    assert combine([a])["summary"] == a["summary"]


def test_iou_similarity_option():
    T = straight(5)
    K = [tracks(t, [1], [[10 + t + 1.0, 0]]) for t in range(5)]    # IoU of 4 m boxes 1 m apart
    m = run(T, K, similarity="iou")
    assert m["similarity"] == "iou"
    assert m["summary"]["MOTP"] == pytest.approx(3 / 5)             # 3·2 / (2·8 − 6)
    assert m["summary"]["MOTA"] == 1.0 and m["summary"]["MOTP_m"] is None
    with pytest.raises(ValueError, match="similarity"):
        run(T, K, similarity="giou")


def test_frame_count_mismatch_is_an_error():
    with pytest.raises(ValueError, match="one truth, sensor and tracks frame"):
        run(straight(3), [tracks(0, [], np.zeros((0, 2)))])


# ---------------------------------------------------------------------------- py-motmetrics
def _random_sequence(rng, n_frames=60, n_veh=6):
    """Vehicles ≥ 12 m apart (no ambiguous matches); tracks with noise, misses, id swaps, FPs."""
    base = np.column_stack([np.arange(n_veh) * 12.0, rng.uniform(-3, 3, n_veh)])
    vel = rng.uniform(-1, 1, (n_veh, 2))
    tid = np.arange(n_veh) + 100
    next_id = 200
    T, K = [], []
    for t in range(n_frames):
        alive = (t >= rng.integers(0, 10, n_veh)) | (np.arange(n_veh) % 2 == 0)
        xy = base + 0.1 * t * vel
        T.append(truth(t, np.arange(n_veh)[alive], xy[alive]))
        if rng.random() < 0.1:                      # an id switch or a fresh id
            i = rng.integers(n_veh)
            tid[i], next_id = next_id, next_id + 1
        keep = alive & (rng.random(n_veh) > 0.15)
        noisy = xy + rng.normal(0, 0.9, xy.shape)
        ids, pos = list(tid[keep]), list(noisy[keep])
        for _ in range(rng.poisson(0.5)):
            ids.append(next_id)
            next_id += 1
            pos.append(rng.uniform([-5, -10], [80, 10]))
        K.append(tracks(t, ids, np.asarray(pos).reshape(-1, 2)))
    return T, K


@pytest.mark.parametrize("seed", range(5))
def test_motmetrics_mota_equals_trackeval(seed):
    import motmetrics as mm

    T, K = _random_sequence(np.random.default_rng(seed))
    acc = mm.MOTAccumulator(auto_id=True)
    for tf, kf in zip(T, K, strict=False):
        # our own distances: motmetrics' iou_matrix uses np.asfarray, gone in numpy 2
        d = np.linalg.norm(tf.xyz[:, None, :2] - kf.xyz[None, :, :2], axis=-1)
        acc.update(list(tf.ids), list(kf.ids), np.where(d <= 2.0, d, np.nan))
    mh = mm.metrics.create()
    ref = mh.compute(acc, metrics=["mota", "num_false_positives", "num_misses", "num_switches"],
                     name="x")
    s = run(T, K)["summary"]
    assert s["FP"] == int(ref["num_false_positives"].iloc[0])
    assert s["FN"] == int(ref["num_misses"].iloc[0])
    assert s["IDSW"] == int(ref["num_switches"].iloc[0])
    assert s["MOTA"] == pytest.approx(float(ref["mota"].iloc[0]), abs=1e-12)
    assert s["IDSW"] > 0 and s["FP"] > 0 and s["FN"] > 0


def test_empty_cases_give_null_not_nan():
    m = run([], [])
    json.dumps(m, allow_nan=False)
    assert m["summary"]["HOTA"] is None and m["summary"]["FN"] == 0
    T, K = straight(5), [tracks(t, [], np.zeros((0, 2))) for t in range(5)]
    s = run(T, K, [sensor(1, [1]) for _ in range(5)])["summary"]
    assert (s["HOTA"], s["MOTA"], s["FN"], s["ML"]) == (0.0, 0.0, 5, 1)
    assert s["legit_never_confirmed"] == 1 and s["confirm_latency_frames"] is None
    T = [truth(t, [], np.zeros((0, 2))) for t in range(3)]
    s = run(T, [tracks(t, [1], [[5, 5]]) for t in range(3)])["summary"]
    assert (s["FP"], s["HOTA"], s["MOTA"]) == (3, 0.0, None)   # MOTA divides by zero truth


def test_tracks_from_files_without_provenance():
    # what a KITTI tracks file gives: matched, det_index -1, reported, P unknown
    from dataclasses import replace

    T = straight(4)
    K = [replace(tracks(t, [1], [[10 + t, 0]]), P_diag=np.full((1, 6), np.nan),
                 det_index=np.array([-1])) for t in range(4)]
    m = run(T, K)
    json.dumps(m, allow_nan=False)
    assert m["summary"]["MOTA"] == 1.0 and m["summary"]["drift_mean_m"] is None


def test_duplicate_id_in_a_frame_is_an_error():
    with pytest.raises(ValueError, match="frame 0: an id appears twice"):
        run(straight(1), [tracks(0, [4, 4], [[10, 0], [30, 0]])])


@pytest.mark.parametrize("kind", ["center", "iou"])
def test_candidate_pair_similarities_equal_dense_matrices(kind):
    from sim.metrics.tables import build_tables

    rng = np.random.default_rng(7)
    T, K = [], []
    for t in range(20):
        n, m = rng.integers(0, 8), rng.integers(0, 8)
        T.append(truth(t, np.arange(n), rng.uniform(0, 15, (n, 2))))
        K.append(tracks(t, np.arange(m), rng.uniform(0, 15, (m, 2))))
    tb = build_tables(T, None, K, kind)
    sims = tb.frame_similarities()
    for t in range(20):
        a, b = T[t], K[t]
        ref = similarity_matrix(kind, a.xyz, a.lwh, a.yaw, b.xyz, b.lwh, b.yaw)
        np.testing.assert_allclose(sims[t], ref, atol=1e-12)
    assert sum((s > 0).sum() for s in sims) > 10


def test_trackeval_is_imported_only_when_scoring():
    import subprocess
    import sys

    code = "import sys, sim.metrics; print('trackeval' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=str(__import__("pathlib").Path(__file__).parents[3]))
    assert out.stdout.strip() == "False"
