"""sim.metrics.standard / kernels: the compiled HOTA, CLEAR and Identity equal TrackEval's own
classes bit for bit (metrics.json's "raw" compared as JSON text, so every float to its last
digit and every int/float type), on random streams with exact ties (hypothesis), on the
scenarios, and through combine(); the numpy and scipy pieces the kernels replicate (numpy's
pairwise sum, scipy's assignment) equal the originals."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as hst
from scipy.optimize import linear_sum_assignment

from robmot.types import Detections, Tracks
from sim.base.frames import ORIGIN_TRUE, SensorFrame, TruthFrame
from sim.metrics import combine, core, evaluate, kernels, standard
from sim.metrics import trackeval_adapter as te
from sim.metrics.tables import build_tables


def _same(a, b) -> bool:
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def _assert_tables_match_trackeval(tb):
    for g in core.GROUPS:
        ours, ref = core.standard_raw(tb, g), core.trackeval_raw(tb, g)
        assert list(ours) == list(ref) and _same(ours, ref), (g, _diff(ours, ref))


def _diff(a, b):
    return {(m, k): (a[m][k], b[m].get(k)) for m in a for k in a[m] if a[m][k] != b[m].get(k)}


# ------------------------------------------------------------------- numpy's and scipy's
@pytest.mark.parametrize("n", [0, 1, 7, 8, 9, 15, 16, 17, 127, 128, 129, 130, 255, 256, 257,
                               1000, 8191, 8192, 8193, 100_003])
def test_pairwise_sums_equal_numpy_sum(n):
    rng = np.random.default_rng(n)
    x = rng.random(n) * 10.0 ** rng.uniform(-6, 6, n)
    x[rng.random(n) < 0.6] = 0.0                     # the sparse sum skips these
    nz = np.nonzero(x)[0]
    assert kernels._pairwise_sum(x, 0, n) == np.sum(x)
    assert kernels._sparse_pairwise_sum(nz, x[nz], 0, n) == np.sum(x)
    m = x[: (n // 7) * 7].reshape(-1, 7) if n >= 7 else x.reshape(1, -1)
    assert kernels._sparse_pairwise_sum(np.nonzero(m.ravel())[0], m.ravel()[m.ravel() > 0], 0,
                                        m.size) == np.sum(m)   # a G x T matrix: its flat sum


def test_lsap_equals_scipy_with_ties():
    rng = np.random.default_rng(3)
    for trial in range(3000):
        nr, nc = rng.integers(0, 9, size=2)
        cost = (rng.integers(0, 3, (nr, nc)).astype(float) if trial % 2
                else -rng.uniform(0, 1, (nr, nc)) * (rng.random((nr, nc)) < 0.5))
        r, c = kernels.lsap(cost)
        r0, c0 = linear_sum_assignment(cost)
        np.testing.assert_array_equal(r, r0)
        np.testing.assert_array_equal(c, c0)


# --------------------------------------------------------------------- random streams
def _stream(seed, n_frames, n_ids, grid, dontcare, moving, iou):
    """Truth and track boxes on a 0.5 m grid (exact similarity ties) or anywhere, ids reused
    at random (switches), unreported rows, DontCare truth, an ego crossing the range bins."""
    rng = np.random.default_rng(seed)
    truth, sensor, tracks = [], [], []
    for t in range(n_frames):
        pose = np.eye(4)
        pose[0, 3] = 8.0 * t if moving else 0.0
        n = int(rng.integers(0, n_ids + 1))
        ids = rng.choice(n_ids, n, replace=False)
        xy = (np.round(rng.uniform(0, 12, (n, 2)) * 2) / 2 if grid
              else rng.uniform(0, 12, (n, 2)))
        xy[:, 0] += pose[0, 3] + 25.0 * (ids % 3)           # some in each range bin
        lwh = np.column_stack([rng.choice([4.0, 4.5], n), rng.choice([1.8, 2.0], n),
                               np.full(n, 1.5)]) if iou else np.tile([4.0, 1.8, 1.5], (n, 1))
        yaw = rng.choice([0.0, 0.3, np.pi / 2], n) if iou else np.zeros(n)
        truth.append(TruthFrame(frame=t, t=0.1 * t, ids=ids.astype(np.int64),
                                xyz=np.column_stack([xy, np.zeros(n)]), lwh=lwh, yaw=yaw,
                                velocity=np.zeros((n, 2)), kind=np.zeros(n, np.int8),
                                ego_pose=pose))
        ev = rng.random(n) > (0.3 if dontcare else 0.0)
        sensor.append(SensorFrame(
            detections=Detections(np.zeros((n, 3)), lwh, yaw, np.ones(n)),
            truth_id=ids.astype(np.int64), origin=np.full(n, ORIGIN_TRUE, np.int8),
            ghost_id=np.full(n, -1), visible=np.ones(n), evaluable=ev))
        # tracks: on a truth box (exactly, or a grid step off), or anywhere
        m = int(rng.integers(0, n_ids + 2))
        src = rng.integers(0, max(n, 1), m)
        k_xy = rng.uniform(0, 12, (m, 2)) + [pose[0, 3], 0]
        if n:
            near = rng.random(m) < 0.8
            step = rng.choice([0.0, 0.5, 1.0, 1.5, 2.0], (m, 2)) if grid else \
                rng.normal(0, 0.8, (m, 2))
            k_xy[near] = xy[src[near]] + step[near]
        k_ids = rng.choice(n_ids + 4, m, replace=False).astype(np.int64)
        k_lwh = lwh[src] if n else np.tile([4.0, 1.8, 1.5], (m, 1))
        k_yaw = yaw[src] if n else np.zeros(m)
        xyz = np.column_stack([k_xy, np.zeros(m)])
        tracks.append(Tracks(ids=k_ids, xyz=xyz, xyz_pred=xyz, lwh=k_lwh, yaw=k_yaw,
                             velocity=np.zeros((m, 2)), P_diag=np.ones((m, 6)),
                             confirmed=np.ones(m, bool), certainty=np.ones(m),
                             matched=np.zeros(m, bool), det_index=np.full(m, -1),
                             score=np.ones(m), reported=rng.random(m) < 0.85, frame=t))
    return truth, sensor, tracks


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=hst.integers(0, 2**32 - 1), n_frames=hst.integers(0, 30),
       n_ids=hst.integers(1, 12), grid=hst.booleans(), dontcare=hst.booleans(),
       moving=hst.booleans(), similarity=hst.sampled_from(["center", "iou"]))
def test_compiled_metrics_equal_trackeval_on_random_streams(seed, n_frames, n_ids, grid,
                                                            dontcare, moving, similarity):
    truth, sensor, tracks = _stream(seed, n_frames, n_ids, grid, dontcare, moving,
                                    similarity == "iou")
    _assert_tables_match_trackeval(build_tables(truth, sensor, tracks, similarity))


def test_random_streams_reach_the_hard_cases():
    """The streams above exercise what could break bit-equality: exact ties, id switches,
    DontCare removals, every range bin, rows of more than 8 and more than 128 columns."""
    truth, sensor, tracks = _stream(1, 30, 12, True, True, True, False)
    tb = build_tables(truth, sensor, tracks, "center")
    raw = {g: core.standard_raw(tb, g) for g in core.GROUPS}
    assert raw["all"]["CLEAR"]["IDSW"] > 0 and raw["all"]["CLEAR"]["CLR_FP"] > 0
    assert all(raw[g]["CLEAR"]["CLR_TP"] > 0 for g in core.GROUPS)
    assert (tb.k_reported & ~tb.k_keep).any()                   # DontCare removed some
    sims = tb.frame_similarities()
    assert any(len(np.unique(s[s > 0])) < (s > 0).sum() for s in sims)     # exact ties
    wide = _one_frame(n_truth=20, n_tracks=300)
    _assert_tables_match_trackeval(build_tables(*wide, "center"))


@pytest.mark.parametrize("first", [1, 2])
def test_exact_ties_are_broken_as_trackeval_breaks_them(first):
    """One car between two tracks at the same distance, then only track 2 on it: whether
    frame 1 is an id switch depends on which track the tied frame 0 matched, in HOTA's and
    CLEAR's assignments as in the DontCare match (scipy's choice)."""
    def box(t, ids, x):
        n = len(ids)
        return dict(ids=np.asarray(ids, np.int64), xyz=np.c_[x, np.zeros((n, 2))],
                    lwh=np.tile([4.0, 1.8, 1.5], (n, 1)), yaw=np.zeros(n))

    truth = [TruthFrame(frame=t, t=0.1 * t, velocity=np.zeros((1, 2)), kind=np.zeros(1, np.int8),
                        ego_pose=np.eye(4), **box(t, [7], [10.0])) for t in range(3)]
    k0 = [9.0, 11.0] if first == 1 else [11.0, 9.0]
    xs = [(k0, [1, 2] if first == 1 else [2, 1]), ([11.0], [2]), ([11.0], [2])]
    tracks = []
    for t, (x, ids) in enumerate(xs):
        b, m = box(t, ids, x), len(ids)
        tracks.append(Tracks(xyz_pred=b["xyz"], velocity=np.zeros((m, 2)),
                             P_diag=np.ones((m, 6)), confirmed=np.ones(m, bool),
                             certainty=np.ones(m), matched=np.zeros(m, bool),
                             det_index=np.full(m, -1), score=np.ones(m),
                             reported=np.ones(m, bool), frame=t, **b))
    tb = build_tables(truth, None, tracks, "center")
    _assert_tables_match_trackeval(tb)
    assert core.standard_raw(tb, "all")["CLEAR"]["CLR_TP"] == 3


def _one_frame(n_truth, n_tracks):
    """Many tracks on few truth boxes: rows of the similarity matrix past 128 columns."""
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 6, (n_truth, 2))
    truth = [TruthFrame(frame=0, t=0.0, ids=np.arange(n_truth), xyz=np.c_[xy, np.zeros(n_truth)],
                        lwh=np.tile([4.0, 1.8, 1.5], (n_truth, 1)), yaw=np.zeros(n_truth),
                        velocity=np.zeros((n_truth, 2)), kind=np.zeros(n_truth, np.int8),
                        ego_pose=np.eye(4))]
    k = rng.uniform(0, 6, (n_tracks, 3)) * [1, 1, 0]
    m = n_tracks
    tracks = [Tracks(ids=np.arange(m), xyz=k, xyz_pred=k, lwh=np.tile([4.0, 1.8, 1.5], (m, 1)),
                     yaw=np.zeros(m), velocity=np.zeros((m, 2)), P_diag=np.ones((m, 6)),
                     confirmed=np.ones(m, bool), certainty=np.ones(m), matched=np.zeros(m, bool),
                     det_index=np.full(m, -1), score=np.ones(m), reported=np.ones(m, bool),
                     frame=0)]
    return truth, None, tracks


@settings(max_examples=25, deadline=None)
@given(seeds=hst.lists(hst.integers(0, 2**32 - 1), min_size=1, max_size=4))
def test_combine_equals_trackeval_combine_sequences(seeds):
    results = [evaluate(*_stream(s, 12, 6, s % 2 == 0, True, s % 3 == 0, False),
                        similarity="center", tracker_name="t", seed=0) for s in seeds]
    total = combine(results)
    for g in core.GROUPS:
        ref = te.to_jsonable(te.combine_raw([te.from_jsonable(r["raw"][g]["trackeval"])
                                             for r in results]))
        assert _same(total["raw"][g]["trackeval"], ref)


def test_empty_sequences_keep_trackevals_types():
    """TrackEval's shortcuts without truth or without tracks leave ints where a full
    evaluation has floats (Frag, MOTP_sum): metrics.json keeps them as TrackEval writes them."""
    empty = standard.sequence(3, [], [], [0, 1], [5, 5], [], [], [])
    raw = te.to_jsonable(standard.combine_raw([standard.eval_sequence(empty)]))
    assert raw["CLEAR"]["Frag"] == 0 and isinstance(raw["CLEAR"]["Frag"], int)
    assert raw["CLEAR"]["CLR_FP"] == 2 and raw["HOTA"]["LocA"][0] == 1.0
    ref = te.to_jsonable(te.combine_raw([te.eval_sequence(te.sequence_data(
        [np.zeros(0, np.int64)] * 3, [np.array([5]), np.array([5]), np.zeros(0, np.int64)],
        [np.zeros((0, 1)), np.zeros((0, 1)), np.zeros((0, 0))]))]))
    assert _same(raw, ref)


# ----------------------------------------------------------------------------- scenarios
def _scenario_tables(name, overrides, similarity):
    from sim.run.runner import run_scenario
    from sim.run.scenario import load_scenario

    r = run_scenario(load_scenario(name, overrides), use_cache=False)
    return build_tables(r.truth, r.sensor, r.tracks, similarity)


@pytest.mark.parametrize("name", ["parked_drift", "ghost_storm", "dense_traffic"])
def test_compiled_metrics_equal_trackeval_on_scenarios(name):
    _assert_tables_match_trackeval(_scenario_tables(name, ["duration=6"], "center"))


def _every_scenario():
    from sim.run.scenario import REPO_ROOT

    return sorted(p.stem for p in (REPO_ROOT / "scenarios").glob("*.yaml"))


@pytest.mark.slow
@pytest.mark.parametrize("similarity", ["center", "iou"])
@pytest.mark.parametrize("name", _every_scenario())
def test_compiled_metrics_equal_trackeval_on_every_scenario(name, similarity):
    _assert_tables_match_trackeval(_scenario_tables(name, [], similarity))


def test_scores_derive_from_the_same_raw_counts():
    """evaluate's summary is read from the raw counts; the same counts through TrackEval's
    combine give the same summary (a sanity check of the layout, not of the kernels)."""
    truth, sensor, tracks = _stream(5, 20, 8, False, True, True, False)
    m = evaluate(truth, sensor, tracks, similarity="center", tracker_name="t", seed=0)
    ref = te.summary(te.from_jsonable(m["raw"]["all"]["trackeval"]))
    assert m["summary"]["HOTA"] == ref["HOTA"] and m["summary"]["MOTA"] == ref["MOTA"]
    assert not math.isnan(m["summary"]["HOTA"])
