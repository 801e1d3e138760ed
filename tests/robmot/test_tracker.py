"""Behaviour of the tracker's modules: validity, gate, association, cache, output switches."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robmot import VARIANTS, Detections, Tracker, TrackerConfig, preset
from robmot.association import associate
from robmot.gate import observational_gate
from robmot.kalman import full_matrices
from robmot.tracker import finalize_output
from robmot.validity import certainty_increment


@pytest.fixture(params=["numpy", "numba"])
def backend(request):
    """The hand-computed tests run on both backends: the numpy reference directly, and the
    compiled one (robmot/_fast/)."""
    if request.param == "numba":
        from robmot import _kernels

        if not _kernels.available():
            pytest.skip("the numba kernels are not available")
    return request.param


def dets(xy, score, z=0.0):
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    m = xy.shape[0]
    return Detections(np.c_[xy, np.full(m, z)], np.tile([4.5, 1.8, 1.5], (m, 1)), np.zeros(m),
                      np.asarray(score, dtype=float).reshape(m))


# ---- D. validity score, hand-computed on a grid of (s, d) -------------------------------
@pytest.mark.parametrize("s,d,expected", [
    (5.0, 0, 5.0),                                   # 5·e⁰ − 0/5
    (5.0, 1, 5 * math.exp(-1) - 1 / 5),              # 1.8394 − 0.2
    (2.0, 3, 2 * math.exp(-3) - 3 / 2),              # 0.0996 − 1.5
    (0.5, 2, 0.5 * math.exp(-2) - 2 / 0.5),          # 0.0677 − 4
    (10.0, 0, 10.0),
    (0.2, 0, 0.2),
])
def test_validity_increment_paper(s, d, expected):
    got = certainty_increment(np.array([s]), np.array([float(d)]), code=False)
    assert got[0] == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("s,d,expected", [
    (0.3, 0, 1.0),                      # max(s,1) = 1
    (0.3, 2, math.exp(-2) - 2.0),
    (-1.5, 1, math.exp(-1) - 1.0),
    (4.0, 1, 4 * math.exp(-1) - 0.25),  # s ≥ 1 unchanged
])
def test_validity_increment_code(s, d, expected):
    got = certainty_increment(np.array([s]), np.array([float(d)]), code=True)
    assert got[0] == pytest.approx(expected, abs=1e-12)


def test_nonpositive_score_uses_floor_in_paper_mode():
    got = certainty_increment(np.array([-2.0, 0.0]), np.array([0.0, 1.0]), code=False,
                              score_floor=0.01)
    assert got[0] == pytest.approx(0.01)
    assert got[1] == pytest.approx(0.01 * math.exp(-1) - 100.0)


def test_confirmation_when_f_exceeds_alpha_legit(backend):
    # casa: α_legit = 25. Score 6 every frame: f = 6, 12, 18, 24, 30 → confirmed at frame 4
    tr = Tracker(preset("casa"), backend=backend)
    conf = [bool(tr.step(dets([[10, 0]], [6.0])).confirmed[0]) for _ in range(6)]
    assert conf == [False, False, False, False, True, True]


def test_gap_penalises_certainty(backend):
    tr = Tracker(preset("casa"), backend=backend)
    tr.step(dets([[10, 0]], [6.0]))
    tr.step(Detections.empty())
    tr.step(Detections.empty())
    out = tr.step(dets([[10, 0]], [6.0]))         # d = 3 − (0 + 1) = 2
    assert out.certainty[0] == pytest.approx(6 + 6 * math.exp(-2) - 2 / 6)


def test_confirmed_track_never_reverts_and_survives_coasting(backend):
    tr = Tracker(preset("casa"), backend=backend)
    for _ in range(5):
        tr.step(dets([[10, 0]], [9.0]))
    for _ in range(5):
        out = tr.step(Detections.empty())
        assert out.confirmed.all() and len(out) == 1
        assert not out.matched[0] and not out.reported[0]   # coasting is not reported by default


# ---- A. gate (Algorithm 1) ---------------------------------------------------------------
def test_gate_three_bands():
    score = np.array([-3.0, -2.0, -1.5, -1.5, 0.0, 2.0])
    xy = np.array([[0, 0], [0, 0], [0, 0], [50, 0], [50, 0], [80, 0]], dtype=float)
    confirmed = np.array([[1.0, 0.0]])
    # α_conf = −2 (drop ≤), α_nconf = −1 (pass ≥), σ = 3
    got = observational_gate(score, xy, confirmed, -2.0, -1.0, 3.0)
    assert got.tolist() == [False, False, True, False, True, True]


def test_gate_drops_at_alpha_conf_even_when_it_equals_alpha_nconf():
    # Algorithm 1 tests score ≤ α_conf first: with α_conf = α_nconf = 0, a score of 0 is dropped
    got = observational_gate(np.array([-0.1, 0.0, 1e-9]), np.zeros((3, 2)), np.zeros((0, 2)),
                             0.0, 0.0, 3.0)
    assert got.tolist() == [False, False, True]


def test_gate_code_bounds_keep_alpha_conf_and_exclude_sigma():
    score = np.array([-2.0, -2.0, -1.5, -1.5])
    xy = np.array([[0.0, 0], [3.0, 0], [3.0, 0], [2.999, 0]])
    confirmed = np.array([[0.0, 0.0]])
    # paper: score −2 ≤ α_conf dropped; distance σ is near.  code: −2 kept, σ is not near
    assert observational_gate(score, xy, confirmed, -2, -1, 3.0).tolist() == [
        False,
        False,
        True,
        True,
    ]
    assert observational_gate(score, xy, confirmed, -2, -1, 3.0, "code").tolist() == [
        True,
        False,
        False,
        True,
    ]
    # with α_conf = α_nconf the code keeps a score equal to both (it passes at once)
    assert observational_gate(np.array([0.0]), np.zeros((1, 2)), np.zeros((0, 2)), 0.0, 0.0, 3.0,
                              "code").tolist() == [True]


def test_association_at_exactly_sigma_depends_on_bounds():
    det, trk = np.array([[3.0, 0.0], [10.0, 0.0]]), np.array([[0.0, 0.0], [10.0, 2.0]])
    for method in ("hungarian", "greedy"):
        d, t = associate(det, trk, 3.0, method)
        assert sorted(zip(d.tolist(), t.tolist(), strict=False)) == [(0, 0), (1, 1)]
        d, t = associate(det, trk, 3.0, method, bounds="code")
        assert sorted(zip(d.tolist(), t.tolist(), strict=False)) == [(1, 1)]
    assert VARIANTS["robmot-code"]["bounds"] == "code" and preset("casa").bounds == "paper"


def _cpp_matching(det, trk, sigma):
    """A port of the authors' ObjectAssociation (associationBy3D_KalmanFilterUsingLiDAR +
    matchingByMatrix): distances clipped at σ and divided by σ, then repeatedly Eigen 3.4's
    minCoeff (column-major scan, first strict minimum) until it is >= 1."""
    a = np.minimum(np.hypot(det[:, None, 0] - trk[None, :, 0], det[:, None, 1] - trk[None, :, 1]),
                   sigma) / sigma
    out = set()
    while a.size:
        flat = int(np.argmin(a.T))          # a.T row-major = a column-major: first minimum
        j, i = divmod(flat, a.shape[0])
        if a[i, j] >= 1:
            break
        out.add((i, j))
        a[:, j] = 1.0
        a[i, :] = 1.0
    return out


def test_greedy_gives_the_authors_pairs_on_tie_heavy_frames():
    """Integer positions: many exactly equal distances. Our greedy takes ties detection-major,
    the C++ track-major; the pairs must be the same."""
    rng = np.random.default_rng(8)
    for _ in range(3000):
        m, t = rng.integers(1, 9, size=2)
        det = rng.integers(0, 4, (m, 2)).astype(float)
        trk = rng.integers(0, 4, (t, 2)).astype(float)
        d, k = associate(det, trk, 3.0, "greedy", bounds="code")
        assert set(zip(d.tolist(), k.tolist(), strict=False)) == _cpp_matching(det, trk, 3.0)


def test_gate_middle_band_needs_confirmed_track():
    got = observational_gate(np.array([-1.5]), np.array([[0.0, 0.0]]), np.zeros((0, 2)), -2, -1, 3)
    assert not got[0]


def test_gate_distance_is_inclusive_at_sigma():
    got = observational_gate(np.array([-1.5]), np.array([[3.0, 0.0]]), np.array([[0.0, 0.0]]),
                             -2, -1, 3.0)
    assert got[0]


def test_tracker_gate_uses_confirmed_tracks_only(backend):
    cfg = preset("second")          # α_conf −2, α_nconf −1, σ 3, α_legit 10
    tr = Tracker(cfg, backend=backend)
    tr.step(dets([[0, 0]], [-1.5]))  # middle band, nothing confirmed → dropped
    assert len(tr) == 0
    for _ in range(5):
        tr.step(dets([[0, 0]], [3.0]))
    assert tr.confirmed.all()
    out = tr.step(dets([[0.5, 0]], [-1.5]))   # near a confirmed track → passes and matches
    assert out.matched[0] and out.score[0] == -1.5


# ---- B. association -----------------------------------------------------------------------
def test_hungarian_cost_clipped_vs_max_matches():
    # d0–B 0.1, d0–A 1.0, d1–B 1.1, d1–A 2.2 > σ = 1.5.
    # clipped (a pair beyond σ costs σ): {d0–B 0.1, d1 unmatched 1.5} = 1.6 < {d0–A, d1–B} = 2.1
    # max_matches: two pairs beat one, whatever their distance
    det = np.array([[1.0, 0.0], [2.2, 0.0]])
    trk = np.array([[0.0, 0.0], [1.1, 0.0]])
    dg, tg = associate(det, trk, 1.5, "greedy")
    dc, tc = associate(det, trk, 1.5, "hungarian", "clipped")
    dm, tm = associate(det, trk, 1.5, "hungarian", "max_matches")
    assert sorted(zip(dg.tolist(), tg.tolist(), strict=False)) == [(0, 1)]
    assert sorted(zip(dc.tolist(), tc.tolist(), strict=False)) == [(0, 1)]
    assert sorted(zip(dm.tolist(), tm.tolist(), strict=False)) == [(0, 0), (1, 1)]


def test_hungarian_beats_greedy_when_an_extra_match_pays():
    # greedy: d0–B 0.5 first; d1–A is 1.7 > σ, so d1 is left. Clipped optimum:
    # {d0–A 0.6, d1–B 0.6} = 1.2 < {d0–B 0.5, d1 unmatched σ} = 2.0
    det = np.array([[0.6, 0.0], [1.7, 0.0]])
    trk = np.array([[0.0, 0.0], [1.1, 0.0]])
    dg, tg = associate(det, trk, 1.5, "greedy")
    dh, th = associate(det, trk, 1.5, "hungarian")
    assert sorted(zip(dg.tolist(), tg.tolist(), strict=False)) == [(0, 1)]
    assert sorted(zip(dh.tolist(), th.tolist(), strict=False)) == [(0, 0), (1, 1)]


def test_association_respects_sigma():
    d, t = associate(np.array([[0.0, 0.0]]), np.array([[3.01, 0.0]]), 3.0)
    assert d.size == 0 and t.size == 0


def test_unmatched_detection_starts_track_and_ids_unique(backend):
    tr = Tracker(preset("casa"), backend=backend)
    out = tr.step(dets([[0, 0], [10, 0]], [5, 5]))
    assert out.ids.tolist() == [0, 1]
    out = tr.step(dets([[0.1, 0], [10.1, 0], [30, 0]], [5, 5, 5]))
    assert sorted(out.ids.tolist()) == [0, 1, 2]
    assert out.det_index[out.ids == 2][0] == 2


# ---- E. cache -----------------------------------------------------------------------------
def _frames_until_uncertain(cfg):
    F, Q, _ = full_matrices(cfg.dt, cfg.q_v, cfg.q_a)
    P = np.diag([cfg.p0_pos] * 2 + [cfg.p0_vel] * 2 + [cfg.p0_acc] * 2)
    n = 0
    while True:
        P = F @ P @ F.T + Q
        n += 1
        if P[0, 0] > cfg.sigma_est_certainty:
            return n


def test_unobserved_track_dropped_when_variance_exceeds_sigma_est(backend):
    cfg = preset("casa")
    n = _frames_until_uncertain(cfg)      # predictions after birth until P_xx > 4
    tr = Tracker(cfg, backend=backend)
    tr.step(dets([[0, 0]], [0.5]))
    alive = 1
    for _ in range(20):
        if len(tr) == 0:
            break
        tr.step(Detections.empty())
        alive += 1
    # birth frame + (n − 1) coasting frames are reported in the cache, then it is dropped
    assert alive == n
    assert len(tr) == 0


def test_certainty_as_std_keeps_tracks_longer(backend):
    a = _frames_until_uncertain(preset("casa"))
    tr = Tracker(preset("casa", certainty_as="std"), backend=backend)
    tr.step(dets([[0, 0]], [0.5]))
    for _ in range(a + 1):
        tr.step(Detections.empty())
    assert len(tr) == 1


def test_baseline_max_age_and_score_threshold(backend):
    cfg = preset("casa", use_validity=False, baseline_score_threshold=1.0, baseline_max_age=3)
    tr = Tracker(cfg, backend=backend)
    out = tr.step(dets([[0, 0], [20, 0]], [2.0, 0.5]))
    assert len(out) == 1 and out.reported.all()        # reported from birth, low score dropped
    for _ in range(3):
        out = tr.step(Detections.empty())
        assert len(out) == 1
    assert len(tr) == 0                                  # 3 frames unmatched → dropped


# ---- switches ----------------------------------------------------------------------------
def test_report_box_detection_reports_the_detection(backend):
    tr = Tracker(preset("casa", report_box="detection"), backend=backend)
    tr.step(dets([[0, 0]], [9.0]))
    out = tr.step(dets([[0.3, 0.1]], [9.0], z=0.7))
    np.testing.assert_allclose(out.xyz[0], [0.3, 0.1, 0.7])
    tr2 = Tracker(preset("casa"), backend=backend)
    tr2.step(dets([[0, 0]], [9.0]))
    out2 = tr2.step(dets([[0.3, 0.1]], [9.0]))
    assert not np.allclose(out2.xyz[0, :2], [0.3, 0.1])  # filtered lies between prior and z


def test_no_dt_changes_the_gain(backend):
    a = Tracker(preset("casa"), backend=backend)
    b = Tracker(preset("casa", use_dt_noise=False), backend=backend)
    for k in range(3):
        oa = a.step(dets([[k * 0.1, 0]], [9.0]))
        ob = b.step(dets([[k * 0.1, 0]], [9.0]))
    assert not np.allclose(oa.xyz, ob.xyz)
    assert ob.P_diag[0, 0] < oa.P_diag[0, 0]


def test_retrospective_output_reports_frames_before_confirmation(backend):
    cfg = preset("casa", output="retrospective")
    tr = Tracker(cfg, backend=backend)
    hist = [tr.step(dets([[0, 0]], [6.0])) for _ in range(6)]
    assert [bool(h.reported[0]) for h in hist] == [False] * 4 + [True] * 2   # online
    final = finalize_output(hist, cfg)
    assert all(bool(h.reported[0]) for h in final)


def test_ego_pose_projects_to_world(backend):
    pose = np.eye(4)
    c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
    pose[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    pose[:3, 3] = [100.0, 50.0, 1.7]
    tr = Tracker(preset("casa"), backend=backend)
    out = tr.step(dets([[10, 0]], [5.0]), ego_pose=pose)
    np.testing.assert_allclose(out.xyz[0], [100.0, 60.0, 1.7], atol=1e-12)
    assert out.yaw[0] == pytest.approx(math.pi / 2)


def test_config_rejects_bad_values():
    with pytest.raises(ValueError, match="association"):
        TrackerConfig(association="auction")
    with pytest.raises(ValueError, match="alpha_conf"):
        TrackerConfig(alpha_conf=1.0, alpha_nconf=0.0)
    with pytest.raises(ValueError, match="unknown preset"):
        preset("yolo")
    with pytest.raises(ValueError, match="unknown field"):
        preset("casa", sigmaa=2)


def test_presets_have_appendix_values():
    p = preset("virconv")
    assert (p.sigma, p.alpha_legit, p.alpha_nconf, p.alpha_conf) == (4.0, 20.0, 0.0, -1.0)
    assert (p.dt_var_x, p.dt_var_y) == (0.017221, 0.005901)
    p = preset("pvrcnn")
    assert (p.sigma, p.alpha_legit, p.alpha_nconf, p.alpha_conf) == (2.0, 20.0, 0.5, 0.5)


# ---- properties (hypothesis) -------------------------------------------------------------
frame_st = st.lists(
    st.tuples(st.floats(-60, 60), st.floats(-60, 60), st.floats(-12, 17)), max_size=25)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@settings(max_examples=60, deadline=None)
@given(st.lists(frame_st, min_size=1, max_size=30),
       st.sampled_from(["casa", "pointrcnn", "pvrcnn", "virconv", "second"]),
       st.sampled_from(["hungarian", "greedy"]), st.booleans(), st.booleans())
def test_random_streams_invariants(backend, frames, name, assoc, validity, dt_on):
    tr = Tracker(preset(name, association=assoc, use_validity=validity, use_dt_noise=dt_on),
                 backend=backend)
    ever_confirmed = set()
    for fr in frames:
        xy = np.array([[a, b] for a, b, _ in fr], dtype=float).reshape(-1, 2)
        sc = np.array([s for *_, s in fr], dtype=float)
        out = tr.step(dets(xy, sc))
        assert len(set(out.ids.tolist())) == len(out)                       # unique ids
        for name_ in ("xyz", "xyz_pred", "velocity", "P_diag", "certainty", "lwh", "yaw"):
            assert np.isfinite(getattr(out, name_)).all(), name_             # no NaN leaves
        now = set(out.ids[out.confirmed].tolist())
        assert ever_confirmed & set(out.ids.tolist()) <= now                 # never reverts
        ever_confirmed |= now
        assert (out.det_index[out.matched] >= 0).all()
        assert np.unique(out.det_index[out.matched]).size == out.matched.sum()
        assert (out.P_diag > 0).all()


def test_f_is_a_deprecated_alias_of_the_certainty_score(backend):
    tr = Tracker(preset("casa"), backend=backend)
    out = tr.step(dets([[10, 0]], [6.0]))
    assert tr.certainty[0] == 6.0 == out.certainty[0]          # f = s on the first frame
    with pytest.warns(DeprecationWarning, match="Tracker.certainty"):
        f = tr.f
    np.testing.assert_array_equal(f, tr.certainty)
