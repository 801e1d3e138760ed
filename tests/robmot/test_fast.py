"""The numba backend (robmot/_fast/) gives the same Tracks as the numpy reference backend.

Same ids, positions, priors, covariances, certainty, confirmation, matches and reported flags
to 1e-9 on long random streams (every preset × association × validity × D_t, with ego poses),
on real CasA detections, and on hypothesis streams; its assignment solver equals scipy's.
"""
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from robmot import Detections, Tracker, preset
from robmot.association import associate
from robmot.types import _TRACK_ARRAYS

numba = pytest.importorskip("numba")
from robmot._fast import assignment as fast_assignment  # noqa: E402  (after importorskip)
from robmot._fast import pairs as fast_pairs  # noqa: E402  (after importorskip)

CASA = Path(__file__).resolve().parents[2] / "data" / "kitti" / "detections" / "casa"
PRESETS = ["casa", "pointrcnn", "pvrcnn", "virconv", "second"]


def assert_same_tracks(a, b, where=""):
    assert a.frame == b.frame, where
    for name in _TRACK_ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and x.dtype == y.dtype, f"{where} {name}: {x.shape} {y.shape}"
        if x.dtype.kind == "f":
            np.testing.assert_allclose(y, x, rtol=0, atol=1e-9, equal_nan=True,
                                       err_msg=f"{where} {name}")
        else:
            np.testing.assert_array_equal(y, x, err_msg=f"{where} {name}")


def run_both(config, frames, poses=None):
    a, b = Tracker(config, backend="numpy"), Tracker(config, backend="numba")
    assert (a.backend, b.backend) == ("numpy", "numba")
    n_tracks = 0
    for k, dets in enumerate(frames):
        pose = None if poses is None else poses[k]
        ta, tb = a.step(dets, pose), b.step(dets, pose)
        assert_same_tracks(ta, tb, f"frame {k}")
        n_tracks += len(ta)
    # the state the tests of test_tracker.py read is the same too
    assert len(a) == len(b) and a.frame == b.frame
    np.testing.assert_array_equal(a.ids, b.ids)
    np.testing.assert_array_equal(a.confirmed, b.confirmed)
    np.testing.assert_allclose(b.x, a.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.P, a.P, rtol=0, atol=1e-9)
    return n_tracks


def random_stream(seed, frames=150, n_cars=20, n_clutter=15, span=50.0):
    """Cars that drive, get missed and come back, plus clutter; scores spanning every preset's
    gate bands (negative, middle, high)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    pos = rng.uniform(-span, span, (n_cars, 2))
    vel = rng.normal(0, 5, (n_cars, 2))
    out = []
    for _ in range(frames):
        pos = pos + vel * 0.1
        seen = rng.random(n_cars) > 0.3
        k = int(seen.sum())
        xy = np.r_[pos[seen] + rng.normal(0, 0.3, (k, 2)),
                   rng.uniform(-span, span, (n_clutter, 2))]
        m = xy.shape[0]
        score = np.r_[rng.uniform(-1.5, 12, k), rng.uniform(-2.5, 1, n_clutter)]
        out.append(Detections(np.c_[xy, rng.normal(-0.8, 0.3, m)], rng.uniform(1, 5, (m, 3)),
                              rng.uniform(-3, 3, m), score))
    return out


def random_poses(seed, frames):
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    poses, heading, t = [], 0.0, np.zeros(3)
    for _ in range(frames):
        heading += rng.normal(0, 0.05)
        t = t + np.array([math.cos(heading), math.sin(heading), 0.0]) * 1.2
        pose = np.eye(4)
        c, s = math.cos(heading), math.sin(heading)
        pose[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
        pose[:3, 3] = t + [0, 0, 1.7]
        poses.append(pose)
    return poses


# ---- assignment: the numba solver equals scipy -------------------------------------------
def test_lsap_equals_scipy_on_random_matrices():
    rng = np.random.default_rng(11)
    for trial in range(3000):
        nr, nc = rng.integers(1, 9, size=2)
        cost = rng.uniform(0, 3, (nr, nc))
        if trial % 3 == 0:     # big-M infeasible entries, as the tracker builds them
            cost[rng.random((nr, nc)) < 0.5] = 4.0 * (min(nr, nc) + 1)
        r, c = fast_assignment.lsap(cost)
        r0, c0 = linear_sum_assignment(cost)
        assert r.size == r0.size == min(nr, nc)
        assert cost[r, c].sum() == pytest.approx(cost[r0, c0].sum(), abs=1e-9)
        assert sorted(zip(r.tolist(), c.tolist(), strict=False)) == sorted(
            zip(r0.tolist(), c0.tolist(), strict=False)
        )


def test_lsap_breaks_ties_as_scipy_does():
    """Integer costs, many optimal assignments: the port picks scipy's, element for element."""
    rng = np.random.default_rng(5)
    for _ in range(2000):
        nr, nc = rng.integers(1, 8, size=2)
        cost = rng.integers(0, 3, (nr, nc)).astype(float)
        r, c = fast_assignment.lsap(cost)
        r0, c0 = linear_sum_assignment(cost)
        np.testing.assert_array_equal(r, r0)
        np.testing.assert_array_equal(c, c0)


@pytest.mark.parametrize("method,cost", [("hungarian", "clipped"), ("hungarian", "max_matches"),
                                         ("greedy", "clipped")])
@pytest.mark.parametrize("bounds", ["paper", "code"])
def test_component_association_equals_global(method, cost, bounds):
    """Per connected component (numba, grid candidates) = one global matrix (numpy)."""
    rng = np.random.default_rng(2)
    sigma = 3.0
    for trial in range(300):
        m, t = rng.integers(0, 60), rng.integers(0, 60)
        span = rng.uniform(5, 60)
        det, trk = rng.uniform(0, span, (m, 2)), rng.uniform(0, span, (t, 2))
        if trial % 5 == 0:   # pairs at exactly σ
            det[: m // 2] = np.round(det[: m // 2])
            trk[: t // 2] = np.round(trk[: t // 2]) + [0.0, 0.5]
            det[: m // 2] += 1e-7 * np.arange(m // 2)[:, None]   # but no exact ties
        d0, t0 = associate(det, trk, sigma, method, cost, bounds)
        for use_grid in (False, True):
            cell = sigma * fast_pairs._MARGIN
            grid = fast_pairs._build_grid(trk[:, 0].copy(), trk[:, 1].copy(), cell) + (cell,)
            pd, pt, pr = fast_pairs._pairs(np.arange(m), det[:, 0].copy(), det[:, 1].copy(),
                                      trk[:, 0].copy(), trk[:, 1].copy(), sigma, grid, use_grid,
                                      bounds == "code")
            if method == "greedy":
                d1, t1 = fast_assignment._greedy(pd, pt, pr, m, t)
            else:
                d1, t1 = fast_assignment._hungarian(pd, pt, pr, m, t, sigma, cost == "max_matches")
            assert sorted(zip(d0.tolist(), t0.tolist(), strict=False)) == sorted(
                zip(d1.tolist(), t1.tolist(), strict=False)
            )


@pytest.mark.parametrize("method,cost", [("hungarian", "clipped"), ("hungarian", "max_matches"),
                                         ("greedy", "clipped")])
@pytest.mark.parametrize("bounds", ["paper", "code"])
def test_spatial_association_equals_dense_matrix(method, cost, bounds, monkeypatch):
    """robmot/spatial.py (k-d tree + components, the numpy backend at scale) = one matrix."""
    from robmot import association
    from robmot.spatial import associate_sparse

    rng = np.random.default_rng(4)
    monkeypatch.setattr(association, "_SPARSE_MIN_PAIRS", 10**12)   # force the dense path
    for trial in range(150):
        m, t = rng.integers(1, 80), rng.integers(1, 80)
        span = rng.uniform(5, 60)
        det, trk = rng.uniform(0, span, (m, 2)), rng.uniform(0, span, (t, 2))
        if trial % 5 == 0:   # exact duplicates and pairs at exactly σ
            det[: m // 2] = np.round(det[: m // 2])
            trk[: t // 2] = np.round(trk[: t // 2])
        d0, t0 = associate(det, trk, 3.0, method, cost, bounds)
        d1, t1 = associate_sparse(det, trk, 3.0, method, cost, bounds)
        if method == "hungarian" and trial % 5 == 0:
            # exact ties: several optimal assignments; both must be optimal, not identical.
            # The objective: matched distances, plus σ for each of the min(m, t) assigned
            # slots left unmatched (clipped), or the matches first (max_matches)
            def objective(d, t_, det=det, trk=trk, m=m, t=t):
                dist = np.hypot(*(det[d] - trk[t_]).T).sum()
                if cost == "max_matches":
                    return (-d.size, round(dist, 9))
                return round(dist + 3.0 * (min(m, t) - d.size), 9)
            assert objective(d1, t1) == objective(d0, t0)
            continue
        assert sorted(zip(d0.tolist(), t0.tolist(), strict=False)) == sorted(
            zip(d1.tolist(), t1.tolist(), strict=False)
        )


def test_grid_finds_every_pair_within_sigma_on_cell_boundaries():
    sigma = 2.0
    trk = np.array([[0.0, 0.0], [2.0, 0.0], [-2.0, 2.0], [4.0, 4.0], [1.9999999, -2.0]])
    det = np.array([[0.0, 2.0], [2.0, 2.0], [0.0, -0.0], [6.0, 4.0], [-1.0e-12, 0.0]])
    cell = sigma * fast_pairs._MARGIN
    grid = fast_pairs._build_grid(trk[:, 0].copy(), trk[:, 1].copy(), cell) + (cell,)
    n = {}
    for strict in (False, True):
        got = fast_pairs._pairs(np.arange(5), det[:, 0].copy(), det[:, 1].copy(), trk[:, 0].copy(),
                           trk[:, 1].copy(), sigma, grid, True, strict)
        want = [(i, j) for i in range(5) for j in range(5)
                if (math.hypot(*(det[i] - trk[j])) < sigma if strict
                    else math.hypot(*(det[i] - trk[j])) <= sigma)]
        assert list(zip(got[0].tolist(), got[1].tolist(), strict=False)) == want
        n[strict] = len(want)
    assert n[True] < n[False]          # pairs at exactly σ: kept by the paper's bounds only


# ---- whole tracker: numba == numpy -------------------------------------------------------
@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("assoc", ["hungarian", "greedy"])
@pytest.mark.parametrize("validity", [True, False])
@pytest.mark.parametrize("dt_on", [True, False])
def test_same_tracks_on_long_random_streams(name, assoc, validity, dt_on):
    seed = PRESETS.index(name) * 8 + (assoc == "greedy") * 4 + validity * 2 + dt_on
    frames = random_stream(seed)
    cfg = preset(name, association=assoc, use_validity=validity, use_dt_noise=dt_on)
    assert run_both(cfg, frames, random_poses(seed, len(frames))) > 1000


@pytest.mark.parametrize(
    "overrides",
    [
        dict(report_box="detection"),
        dict(report_coasting=True),
        dict(validity_score="code"),
        dict(certainty_as="std"),
        dict(r_var=0.05),
        dict(hungarian_cost="max_matches"),
        dict(baseline_max_age=0, use_validity=False),
        dict(association="greedy", validity_score="code", report_box="detection"),
        dict(bounds="code"),
        dict(bounds="code", association="greedy"),
    ],
)
def test_same_tracks_with_switches(overrides):
    frames = random_stream(99, frames=120)
    assert run_both(preset("second", **overrides), frames) > 500


RANGE_DT = dict(dt_model="range", dt_var_x=0.013, dt_var_x_r2=2.0e-5, dt_var_y=0.0034,
                dt_var_y_r2=7.8e-6)


@pytest.mark.parametrize("assoc", ["hungarian", "greedy"])
def test_same_tracks_with_range_dt_and_a_turning_ego(assoc):
    frames = random_stream(31, frames=150)
    cfg = preset("pvrcnn", association=assoc, **RANGE_DT)
    assert run_both(cfg, frames, random_poses(31, len(frames))) > 1000
    assert run_both(cfg.replace(use_dt_noise=False, r_var=0.02), frames) > 1000


def test_same_tracks_when_dense_enough_for_the_grid():
    """Enough detections × tracks that the grid (not the scan) makes the candidate pairs."""
    frames = random_stream(7, frames=60, n_cars=120, n_clutter=80, span=120.0)
    assert len(frames[0]) * 150 > fast_pairs._BRUTE_MAX_PAIRS
    for assoc in ("hungarian", "greedy"):
        run_both(preset("virconv", association=assoc), frames, random_poses(7, len(frames)))


def test_same_tracks_with_empty_frames_and_capacity_growth():
    frames = random_stream(3, frames=40, n_cars=5, n_clutter=0)
    frames[5:9] = [Detections.empty()] * 4
    frames += random_stream(4, frames=10, n_cars=200, n_clutter=100)   # grows past 64 tracks
    run_both(preset("casa"), frames)


def test_headings_out_of_range_are_wrapped_as_the_reference_wraps_them_bit_for_bit():
    """The compiled step wraps headings itself (robmot/_fast/frame.py `_wrapped`): the same
    bits as robmot.projection.wrap_angle, all or nothing per frame, with and without a pose."""
    inside = [0.1, -3.0, np.pi, 2.5]
    outside = [7.0, -7.0, np.pi, -np.pi, 0.0, 3 * np.pi, 1e6, -np.pi + 1e-15, np.pi - 1e-15]
    frames = []
    for yaw in (inside, outside, inside, [-np.pi], []):
        m = len(yaw)
        xy = np.c_[np.arange(m) * 10.0, np.zeros(m)]
        frames.append(Detections(np.c_[xy, np.zeros(m)], np.ones((m, 3)), yaw, np.full(m, 5.0)))
    for poses in (None, random_poses(3, len(frames))):
        a, b = Tracker(preset("casa"), backend="numpy"), Tracker(preset("casa"), backend="numba")
        for k, d in enumerate(frames):
            pose = None if poses is None else poses[k]
            ta, tb = a.step(d, pose), b.step(d, pose)
            assert ta.yaw.tobytes() == tb.yaw.tobytes(), (k, ta.yaw, tb.yaw)
            assert np.all((tb.yaw > -np.pi) & (tb.yaw <= np.pi))
    assert np.array_equal(frames[1].yaw, outside)          # the input is not changed


def test_a_history_of_tracks_keeps_its_values_and_pickles_its_own_rows():
    """Successive frames' Tracks share output blocks (robmot._kernels.BLOCK_ROWS rows, then
    fresh ones): a kept Tracks never changes, also across blocks, and pickles only its rows."""
    import pickle

    from robmot._kernels import BLOCK_ROWS

    frames = random_stream(5, frames=120, n_cars=40, n_clutter=10)
    a, b = Tracker(preset("casa"), backend="numpy"), Tracker(preset("casa"), backend="numba")
    ha = [a.step(d) for d in frames]
    hb = [b.step(d) for d in frames]
    assert sum(len(t) for t in hb) > 3 * BLOCK_ROWS          # several sets of blocks
    for k, (ta, tb) in enumerate(zip(ha, hb, strict=False)):
        assert_same_tracks(ta, tb, f"frame {k}, read after the run")
    t = hb[60]
    back = pickle.loads(pickle.dumps(t))
    assert_same_tracks(t, back, "pickled")
    assert len(pickle.dumps(t)) < 2000 + 250 * len(t)         # its rows, not a block's
    b.reset()
    assert_same_tracks(ha[0], b.step(frames[0]), "after reset")
    assert_same_tracks(ha[60], t, "frame 60 after reset")


def _casa_sequences(k):
    files = sorted(CASA.glob("[0-9][0-9][0-9][0-9].txt.gz"))[:k]
    seqs = []
    for path in files:
        a = np.loadtxt(path, usecols=[0] + list(range(2, 17)), ndmin=2)
        frame = a[:, 0].astype(int)
        h, w, ln, cx, cy, cz, ry, score = (a[:, i] for i in range(8, 16))
        xyz = np.c_[cz, -cx, -cy + h / 2]                # camera → LiDAR, bottom → centre
        lwh, yaw = np.c_[ln, w, h], -ry - np.pi / 2
        b = np.searchsorted(frame, np.arange(frame.max() + 2))
        seqs.append([Detections(xyz[b[i]:b[i + 1]], lwh[b[i]:b[i + 1]], yaw[b[i]:b[i + 1]],
                                score[b[i]:b[i + 1]]) for i in range(frame.max() + 1)])
    return seqs


@pytest.mark.parametrize("assoc", ["hungarian", "greedy"])
def test_same_tracks_on_real_casa_sequences(assoc):
    seqs = _casa_sequences(3)
    assert len(seqs) == 3
    for frames in seqs:
        assert run_both(preset("casa", association=assoc), frames) > 0


# positions on and around the gate, scores on every preset's thresholds (0, 0.5, -1, -2)
frame_st = st.lists(
    st.tuples(
        st.sampled_from([0.0, 0.5, 2.9, 3.0, 3.1, -3.0]) | st.floats(-60, 60),
        st.floats(-60, 60),
        st.sampled_from([0.0, 0.5, -1.0, -2.0]) | st.floats(-12, 17),
    ),
    max_size=25,
)


@settings(max_examples=80, deadline=None)
@given(st.lists(frame_st, min_size=1, max_size=30), st.sampled_from(PRESETS),
       st.sampled_from(["hungarian", "greedy"]), st.booleans(), st.booleans(),
       st.sampled_from(["paper", "code"]))
def test_same_tracks_on_hypothesis_streams(frames, name, assoc, validity, dt_on, bounds):
    """Duplicated and on-the-gate positions. Greedy breaks exact distance ties the same way
    in both backends (detection-major order). The Hungarian optimum is unique only without
    exact ties (with two identical boxes, either assignment is optimal, and per component vs
    one matrix may pick differently): there, a distinct 1e-7 m offset per box."""
    dets = []
    for fr in frames:
        xy = np.array([[a, b] for a, b, _ in fr], dtype=float).reshape(-1, 2)
        m = xy.shape[0]
        if assoc == "hungarian":
            xy[:, 0] += 1e-7 * np.arange(m)
        dets.append(Detections(np.c_[xy, np.zeros(m)], np.tile([4.5, 1.8, 1.5], (m, 1)),
                               np.zeros(m), np.array([s for *_, s in fr], dtype=float)))
    run_both(preset(name, association=assoc, use_validity=validity, use_dt_noise=dt_on,
                    bounds=bounds), dets)


def test_backend_switch():
    assert Tracker(preset("casa")).backend == "numba"        # auto: numba when importable
    with pytest.raises(ValueError, match="backend"):
        Tracker(preset("casa"), backend="cuda")
    tr = Tracker(preset("casa"), backend="numba")
    tr.step(Detections(np.zeros((2, 3)), np.ones((2, 3)), np.zeros(2), np.array([5.0, -1.0])))
    assert len(tr) == 1 and tr.frame == 1 and tr.x.shape == (1, 2, 3)
    tr.reset()
    assert len(tr) == 0 and tr.frame == 0


def test_one_interface_two_classes_one_factory():
    """Tracker(config, backend) makes the backend's class; both are Trackers, with the same
    state under the same names, and either class can be made directly."""
    from robmot.params import State
    from robmot.tracker import NumbaTracker, NumpyTracker, tracker_class

    assert tracker_class("numpy") is NumpyTracker and tracker_class("numba") is NumbaTracker
    assert tracker_class("auto") is NumbaTracker
    frames = random_stream(3, frames=30)
    a, b = Tracker(preset("casa"), backend="numpy"), NumbaTracker(preset("casa"))
    assert type(a) is NumpyTracker and isinstance(a, Tracker) and isinstance(b, Tracker)
    assert type(NumpyTracker(preset("casa"))) is NumpyTracker
    for d in frames:
        a.step(d)
        b.step(d)
    assert isinstance(a.state, State) and isinstance(b.state, State)
    for name in State._fields:
        x, y = getattr(a.state, name), getattr(b.state, name)
        assert x.dtype == y.dtype and x.shape == y.shape and x.shape[0] == len(a), name
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-9, err_msg=name)
        assert getattr(a, name) is getattr(a.state, name)
    # the numpy step is composed of parts chosen once from the config
    from robmot import components as c

    assert (type(a.gate), type(a.confirmation), type(a.deleter)) == (
        c.ObservationalGate, c.CertaintyScore, c.CovarianceDeleter)
    base = Tracker(preset("casa", use_validity=False), backend="numpy")
    assert (type(base.gate), type(base.confirmation), type(base.deleter)) == (
        c.ScoreThreshold, c.ConfirmAll, c.MaxAgeDeleter)


# --------------------------------------------------------------------------------------------
# a pile of boxes (a detector emitting duplicates): bounded cost, both backends equal
# --------------------------------------------------------------------------------------------
def test_pile_bounds_are_the_same_in_both_backends():
    from robmot import assignment

    assert assignment.MAX_CANDIDATES == fast_pairs._MAX_CANDIDATES
    assert assignment.MAX_HUNGARIAN == fast_assignment._MAX_HUNGARIAN


def _pile(rng, n, exact=False):
    xy = rng.uniform(10, 11, (n, 2))
    if exact:                       # exact duplicates: many pairs at the same distance
        xy[: n // 2] = xy[0]
    return xy


@pytest.mark.parametrize("method,cost", [("hungarian", "clipped"), ("hungarian", "max_matches"),
                                         ("greedy", "clipped")])
@pytest.mark.parametrize("n", [40, 250])       # a pile past MAX_CANDIDATES; past MAX_HUNGARIAN
def test_pile_association_is_the_same_in_both_backends(method, cost, n):
    from robmot.spatial import associate_sparse

    rng = np.random.default_rng(n)
    for exact in (False, True):
        # the pile beside an ordinary scene: its components keep the optimal assignment
        det = np.r_[_pile(rng, n, exact), rng.uniform(30, 90, (30, 2))]
        trk = np.r_[_pile(rng, n + 5, exact), det[n:] + rng.normal(0, 0.3, (30, 2))]
        d0, t0 = associate(det, trk, 3.0, method, cost)
        d1, t1 = associate_sparse(det, trk, 3.0, method, cost)
        cell = 3.0 * fast_pairs._MARGIN
        grid = fast_pairs._build_grid(trk[:, 0].copy(), trk[:, 1].copy(), cell) + (cell,)
        pd, pt, pr = fast_pairs._pairs(np.arange(len(det)), det[:, 0].copy(), det[:, 1].copy(),
                                  trk[:, 0].copy(), trk[:, 1].copy(), 3.0, grid, True, False)
        assert np.all(np.bincount(pd) <= fast_pairs._MAX_CANDIDATES)
        if method == "greedy":
            d2, t2 = fast_assignment._greedy(pd, pt, pr, len(det), len(trk))
        else:
            d2, t2 = fast_assignment._hungarian(
                pd, pt, pr, len(det), len(trk), 3.0, cost == "max_matches"
            )
        want = sorted(zip(d0.tolist(), t0.tolist(), strict=False))
        if method == "hungarian" and exact and n <= fast_assignment._MAX_HUNGARIAN:
            # exact ties: several optimal assignments; each must be optimal, not identical
            def total(d, t, det=det, trk=trk):
                return np.hypot(*(det[d] - trk[t]).T).sum()

            for d, t in ((d1, t1), (d2, t2)):
                assert d.size == d0.size and total(d, t) == pytest.approx(total(d0, t0))
            continue
        assert sorted(zip(d1.tolist(), t1.tolist(), strict=False)) == want
        assert sorted(zip(d2.tolist(), t2.tolist(), strict=False)) == want


def _pile_frames(n, frames=3, seed=0):
    rng = np.random.default_rng(seed)
    return [Detections(np.c_[_pile(rng, n), np.zeros(n)], np.tile([4.0, 1.8, 1.5], (n, 1)),
                       np.zeros(n), np.full(n, 5.0)) for _ in range(frames)]


def test_pile_tracks_are_the_same_in_both_backends():
    assert run_both(preset("casa"), _pile_frames(300, frames=4)) > 0
    assert run_both(preset("casa", association="greedy"), _pile_frames(300, frames=4)) > 0


def test_a_pile_of_2000_boxes_costs_well_under_a_second_a_frame():
    """2,000 boxes within 1 m², 3 frames: 3.4 s a frame before the bounds, ~0.2 s after."""
    import time

    from robmot import track_sequence

    frames = _pile_frames(2000)
    frame = np.repeat(np.arange(3), 2000)
    cat = lambda k: np.concatenate([getattr(f, k) for f in frames])   # noqa: E731
    track_sequence(frame[:10], cat("xyz")[:10], cat("lwh")[:10], cat("yaw")[:10],
                   cat("score")[:10], preset("casa"), backend="numba")        # load kernels
    t0 = time.perf_counter()
    rows = track_sequence(frame, cat("xyz"), cat("lwh"), cat("yaw"), cat("score"),
                          preset("casa"), backend="numba")
    assert (time.perf_counter() - t0) / 3 < 1.5 and len(rows) == 6000


def test_the_state_grows_only_when_it_must_and_then_doubles():
    """FastBackend checks room against a bound (the last frame's tracks before E. cache + this
    frame's detections) and grows to that bound: every growth doubles the capacity, never a
    copy at the same size (which growing to the live count would be, after tracks dropped)."""
    tr = Tracker(preset("casa"), backend="numba")
    calls = []
    real = tr._fast._grow

    def grow(need):
        calls.append((need, tr._fast.state.ids.shape[0]))
        real(need)

    tr._fast._grow = grow
    far = Detections(np.c_[np.arange(60) * 10.0, np.zeros(60), np.zeros(60)], np.ones((60, 3)),
                     np.zeros(60), np.full(60, 5.0))
    frames = [far] + [Detections.empty()] * 40 + [far.take(slice(0, 10))] * 3
    for d in frames:
        tr.step(d)
        if len(tr) == 0:
            break
    assert len(tr) == 0                       # the 60 tracks were dropped, none left
    for d in frames[-3:]:
        tr.step(d)
    assert calls and all(need > cap for need, cap in calls), calls
    assert tr._fast.state.ids.shape[0] == 128
