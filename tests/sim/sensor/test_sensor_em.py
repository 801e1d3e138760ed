"""The retired model of the older score-histogram profiles ("<name>-em", sim/sensor/em): its
logistic detection probability and scores, jitter variance vs D_t, range-dependent σ, misses,
ghost sequences, clutter, duplicates, independence of the layers' random streams, and its EM
fit (the fitted profiles' detector: tests/sim/sensor/test_detector.py)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sim.base.frames import (
    KIND_CODE,
    ORIGIN_CLUTTER,
    ORIGIN_DUPLICATE,
    ORIGIN_GHOST,
    ORIGIN_TRUE,
    TruthFrame,
)
from sim.sensor import NoiseConfig, SensorConfig, SensorModel
from sim.sensor.em.noise import Jitter
from sim.sensor.em.profiles import LEGACY_PROFILES, fit_profile, load_kitti_scores
from sim.sensor.em.scores import detection_probability, true_scores
from sim.sensor.tables import quantile

QUIET = dict(ghost_birth_rate=0.0, clutter_rate=0.0, duplicate_prob=0.0)
LEGACY = "casa-em"
EMPTY_POSE = np.eye(4)


def truth(xy, t=0.0, frame=0, pose=None):
    xy = np.asarray(xy, float).reshape(-1, 2)
    n = xy.shape[0]
    return TruthFrame(frame=frame, t=t, ids=np.arange(n, dtype=np.int64) + 100,
                      xyz=np.column_stack([xy, np.full(n, 0.8)]),
                      lwh=np.tile([4.5, 1.8, 1.6], (n, 1)), yaw=np.zeros(n),
                      velocity=np.zeros((n, 2)), kind=np.full(n, KIND_CODE["car"], np.int8),
                      ego_pose=EMPTY_POSE if pose is None else pose)


def frames(model, tf_fn, n):
    return [model.observe(tf_fn(k)) for k in range(n)]


# --- jitter -----------------------------------------------------------------------------------

@pytest.mark.parametrize("name,scale", [("casa", 1.0), ("pvrcnn", 2.0), ("virconv", 0.5)])
def test_jitter_variance_matches_dt_times_scale_squared(name, scale):
    prof = LEGACY_PROFILES[name]
    j = Jitter(NoiseConfig(profile=f"{name}-em", sigma_scale=scale), prof,
               np.random.default_rng(1))
    n = 200_000
    f = np.zeros((n, 8))
    f[:, 3:6] = [4.5, 1.8, 1.6]
    out = j(f, np.full(n, 30.0))
    var = out[:, :2].var(axis=0)
    np.testing.assert_allclose(var, np.array([prof.dt_var_x, prof.dt_var_y]) * scale ** 2,
                               rtol=0.02)
    assert abs(out[:, 0].mean()) < 4 * np.sqrt(prof.dt_var_x) * scale / np.sqrt(n) + 1e-12
    assert np.corrcoef(out[:, 0], out[:, 1])[0, 1] == pytest.approx(0.0, abs=0.01)


def test_range_dependent_sigma():
    prof = LEGACY_PROFILES["second"]
    j = Jitter(
        NoiseConfig(profile="second-em", sigma_range_k=0.02), prof, np.random.default_rng(2)
    )
    n = 100_000
    f = np.zeros((n, 8))
    f[:, 3:6] = 1.0
    r = np.where(np.arange(n) % 2 == 0, 0.0, 50.0)
    out = j(f, r)
    near, far = out[r == 0, 0].var(), out[r == 50, 0].var()
    assert near == pytest.approx(prof.dt_var_x, rel=0.03)
    assert far == pytest.approx(prof.dt_var_x * (1 + 0.02 * 50) ** 2, rel=0.03)


def test_size_and_yaw_jitter():
    cfg = NoiseConfig(size_sigma_rel=0.05, yaw_sigma=0.1, yaw_flip_prob=0.2)
    j = Jitter(cfg, LEGACY_PROFILES["casa"], np.random.default_rng(3))
    n = 100_000
    f = np.zeros((n, 8))
    f[:, 3:6] = [4.0, 2.0, 1.5]
    out = j(f, np.zeros(n))
    assert (out[:, 3] / 4.0).std() == pytest.approx(0.05, rel=0.03)
    flipped = np.abs(out[:, 6]) > np.pi / 2
    assert flipped.mean() == pytest.approx(0.2, abs=0.01)
    assert out[~flipped, 6].std() == pytest.approx(0.1, rel=0.03)


def test_model_jitter_of_static_car_matches_dt():
    """Through the whole model: a parked car 20 m ahead, 4,000 frames."""
    name = "pointrcnn"
    m = SensorModel(SensorConfig(p_max=1.0), NoiseConfig(profile=f"{name}-em", **QUIET), [],
                    np.random.SeedSequence(4))
    tf = truth([[20.0, 0.0]])
    xy = np.vstack([m.observe(tf).detections.xyz[:, :2] for _ in range(4000)])
    assert len(xy) > 3900  # p_det at 20 m is 0.996
    p = LEGACY_PROFILES[name]
    np.testing.assert_allclose(xy.var(axis=0), [p.dt_var_x, p.dt_var_y], rtol=0.1)
    np.testing.assert_allclose(xy.mean(axis=0), [20.0, 0.0], atol=0.02)


# --- misses -----------------------------------------------------------------------------------

def test_miss_rate_scales_detections():
    tf = truth([[15, 0], [0, 15], [-15, 0], [0, -15]])
    rates = []
    for miss in (0.0, 0.5):
        m = SensorModel(
            SensorConfig(p_max=1.0),
            NoiseConfig(profile=LEGACY, miss_rate=miss, **QUIET),
            [],
            np.random.SeedSequence(5),
        )
        rates.append(np.mean([len(m.observe(tf).detections) for _ in range(1000)]) / 4)
    assert rates[0] == pytest.approx(1.0, abs=0.01)
    assert rates[1] == pytest.approx(0.5, abs=0.04)


# --- ghosts -----------------------------------------------------------------------------------

def _ghost_run(n_frames=3000, **kw):
    cfg = NoiseConfig(profile=LEGACY, clutter_rate=0.0, duplicate_prob=0.0, ghost_birth_rate=0.3,
                      **kw)
    m = SensorModel(SensorConfig(), cfg, [], np.random.SeedSequence(6))
    return frames(m, lambda k: truth(np.zeros((0, 2)), t=0.1 * k, frame=k), n_frames)


def test_ghost_sequences_last_several_frames_and_are_intermittent():
    out = _ghost_run(ghost_lifetime=12.0, ghost_min_lifetime=4, ghost_appear_prob=0.6)
    seen: dict[int, list[int]] = {}
    for k, f in enumerate(out):
        assert np.all(f.origin == ORIGIN_GHOST) and np.all(f.truth_id == -1)
        for g in f.ghost_id:
            seen.setdefault(int(g), []).append(k)
    assert len(seen) == pytest.approx(0.3 * 3000, rel=0.12)
    spans = np.array([fr[-1] - fr[0] + 1 for fr in seen.values()])
    counts = np.array([len(fr) for fr in seen.values()])
    assert np.median(spans) >= 6                  # several frames
    assert np.mean(spans) == pytest.approx(12.0, rel=0.2)
    assert spans.max() <= 12 * 8
    # intermittent: appearances < span for most sequences; per-frame rate ≈ appear prob
    assert np.mean(counts < spans) > 0.7
    after_first = (counts - 1).sum() / (spans - 1).clip(min=1).sum()
    assert 0.45 < after_first <= 0.65            # later frames shown with p = 0.6, edges lost


def test_ghost_scores_low_to_moderate_and_places_static_or_slow():
    out = _ghost_run(n_frames=1500, ghost_speed_max=1.0)
    prof = LEGACY_PROFILES["casa"]
    lo, hi = quantile(prof.true_q, 0.0), quantile(prof.true_q, 0.4)
    pos: dict[int, list] = {}
    for k, f in enumerate(out):
        assert np.all((f.detections.score >= lo - 1e-9) & (f.detections.score <= hi + 1e-9))
        for g, xyz in zip(f.ghost_id, f.detections.xyz, strict=False):
            pos.setdefault(int(g), []).append((k, xyz[:2]))
    for _g, seq in pos.items():
        (k0, p0), (k1, p1) = seq[0], seq[-1]
        # ≤ speed_max·Δt plus a few σ of D_t jitter
        assert np.linalg.norm(p1 - p0) <= 1.0 * 0.1 * (k1 - k0) + 1.5


def test_ghosts_are_not_born_on_vehicles_and_stay_in_view():
    cfg = NoiseConfig(profile=LEGACY, clutter_rate=0.0, duplicate_prob=0.0, ghost_birth_rate=2.0,
                      ghost_min_gap=6.0, ghost_speed_max=0.0)
    m = SensorModel(SensorConfig(range_max=30.0, fov_deg=90.0), cfg, [],
                    np.random.SeedSequence(7))
    cars = np.array([[10.0, 0.0], [20.0, 5.0], [15.0, -8.0]])
    births = {}
    for k in range(500):
        f = m.observe(truth(cars, t=0.1 * k, frame=k))
        g = f.origin == ORIGIN_GHOST
        xy = f.detections.xyz[g, :2]
        assert np.all(np.hypot(xy[:, 0], xy[:, 1]) <= 30.0 + 1.0)
        assert np.all(np.abs(np.arctan2(xy[:, 1], xy[:, 0])) <= np.pi / 4 + 0.05)
        for gid, p in zip(f.ghost_id[g], xy, strict=False):
            births.setdefault(int(gid), p)
    d = np.linalg.norm(np.array(list(births.values()))[:, None] - cars[None], axis=2).min(axis=1)
    assert len(births) > 200 and d.min() >= 6.0 - 1.0


def test_ghosts_stay_put_in_world_while_ego_drives():
    cfg = NoiseConfig(profile=LEGACY, clutter_rate=0.0, duplicate_prob=0.0, ghost_birth_rate=1.0,
                      ghost_speed_max=0.0, ghost_lifetime=30.0, sigma_scale=0.0)
    m = SensorModel(SensorConfig(), cfg, [], np.random.SeedSequence(8))
    world: dict[int, list] = {}
    for k in range(100):
        pose = np.eye(4)
        pose[0, 3] = 1.0 * k  # ego drives 10 m/s along +x
        f = m.observe(truth(np.zeros((0, 2)), t=0.1 * k, frame=k, pose=pose))
        for gid, xyz in zip(f.ghost_id, f.detections.xyz, strict=False):
            world.setdefault(int(gid), []).append(xyz[:2] + [1.0 * k, 0.0])
    spread = [np.ptp(np.array(v), axis=0).max() for v in world.values() if len(v) > 1]
    assert len(spread) > 20 and max(spread) < 1e-9


# --- clutter ----------------------------------------------------------------------------------

def test_clutter_count_mean_is_rate_and_in_view():
    cfg = NoiseConfig(profile=LEGACY, ghost_birth_rate=0.0, duplicate_prob=0.0, clutter_rate=5.0)
    m = SensorModel(SensorConfig(range_max=60.0, fov_deg=120.0), cfg, [],
                    np.random.SeedSequence(9))
    out = frames(m, lambda k: truth(np.zeros((0, 2)), t=0.1 * k), 3000)
    counts = np.array([len(f.detections) for f in out])
    assert counts.mean() == pytest.approx(5.0, abs=4 * np.sqrt(5.0 / 3000))
    assert counts.var() == pytest.approx(5.0, rel=0.1)  # Poisson
    xy = np.vstack([f.detections.xyz[:, :2] for f in out])
    r = np.hypot(xy[:, 0], xy[:, 1])
    assert r.max() <= 60.0 and r.min() >= 3.0
    assert np.abs(np.arctan2(xy[:, 1], xy[:, 0])).max() <= np.radians(60) + 1e-9
    o = np.concatenate([f.origin for f in out])
    assert np.all(o == ORIGIN_CLUTTER) and all(np.all(f.truth_id == -1) for f in out)
    # clutter scores come from the false component: mostly negative for CasA
    s = np.concatenate([f.detections.score for f in out])
    assert (s < 0).mean() > 0.95


def test_default_clutter_rate_is_profiles_kitti_rate():
    m = SensorModel(SensorConfig(), NoiseConfig(profile="second-em", ghost_birth_rate=0.0,
                                                duplicate_prob=0.0), [], np.random.SeedSequence(1))
    counts = [len(m.observe(truth(np.zeros((0, 2)), t=0.1 * k)).detections) for k in range(2000)]
    assert np.mean(counts) == pytest.approx(LEGACY_PROFILES["second"].false_per_frame, rel=0.05)


# --- duplicates -------------------------------------------------------------------------------

def test_duplicates_keep_truth_id_lower_score_and_small_offset():
    cfg = NoiseConfig(profile=LEGACY, ghost_birth_rate=0.0, clutter_rate=0.0, duplicate_prob=0.3,
                      duplicate_offset=0.5)
    m = SensorModel(SensorConfig(p_max=1.0), cfg, [], np.random.SeedSequence(10))
    tf = truth([[15, 0], [0, 25], [-20, 0]])
    n_true = n_dup = 0
    offsets = []
    for _ in range(2000):
        f = m.observe(tf)
        t, d = f.origin == ORIGIN_TRUE, f.origin == ORIGIN_DUPLICATE
        n_true, n_dup = n_true + t.sum(), n_dup + d.sum()
        for i in np.flatnonzero(d):
            j = np.flatnonzero(t & (f.truth_id == f.truth_id[i]))
            assert j.size == 1 and f.truth_id[i] >= 100
            assert f.detections.score[i] <= f.detections.score[j[0]]
            offsets.append(f.detections.xyz[i, :2] - f.detections.xyz[j[0], :2])
    assert n_dup / n_true == pytest.approx(0.3, abs=0.03)
    assert np.std(np.array(offsets), axis=0) == pytest.approx([0.5, 0.5], rel=0.1)


# --- stream independence ----------------------------------------------------------------------

def test_changing_clutter_or_ghosts_leaves_true_detections_unchanged():
    tf_xy = np.random.default_rng(0).uniform(-40, 40, (20, 2))

    def true_boxes(**kw):
        m = SensorModel(SensorConfig(), NoiseConfig(profile=LEGACY, **kw), [],
                        np.random.SeedSequence(11))
        out = []
        for k in range(50):
            f = m.observe(truth(tf_xy, t=0.1 * k, frame=k))
            t = f.origin == ORIGIN_TRUE
            order = np.argsort(f.truth_id[t])
            out.append(np.column_stack([f.truth_id[t][order], f.detections.xyz[t][order],
                                        f.detections.score[t][order]]))
        return out

    a = true_boxes(clutter_rate=0.0, ghost_birth_rate=0.0)
    b = true_boxes(clutter_rate=20.0, ghost_birth_rate=2.0, duplicate_prob=0.5)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=False))


# --- detection probability and scores ------------------------------------------------------

def test_detection_probability_monotone_in_range_and_visibility():
    cfg = SensorConfig()
    r = np.linspace(0, 80, 200)
    p = detection_probability(r, np.ones_like(r), cfg)
    assert np.all(np.diff(p) < 0) and p[0] > 0.9 and p[-1] < 0.3
    v = np.linspace(0.01, 1, 100)
    pv = detection_probability(np.full_like(v, 20.0), v, cfg)
    assert np.all(np.diff(pv) > 0)
    assert detection_probability(np.array([20.0, 81.0]), np.array([0.0, 1.0]), cfg).tolist() \
        == [0.0, 0.0]


def test_detection_rate_falls_with_range_in_model():
    m = SensorModel(SensorConfig(), NoiseConfig(profile="casa-em", **QUIET), [],
                    np.random.SeedSequence(1))
    tf = truth([[0, 15], [0, -45], [75, 0]])  # far apart: no mutual occlusion
    counts = np.zeros(3)
    for _ in range(1000):
        counts += np.isin([100, 101, 102], m.observe(tf).truth_id)
    rate = counts / 1000
    assert rate[0] > rate[1] > rate[2]
    assert rate[0] == pytest.approx(0.95, abs=0.03)


@pytest.mark.parametrize("name", list(LEGACY_PROFILES))
def test_scores_fall_with_range_and_occlusion(name):
    rng = np.random.default_rng(0)
    u = rng.random(20000)
    cfg, prof = NoiseConfig(profile=f"{name}-em").legacy(), LEGACY_PROFILES[name]
    near, _ = true_scores(u, np.full_like(u, 10.0), np.ones_like(u), prof, cfg)
    far, _ = true_scores(u, np.full_like(u, 70.0), np.ones_like(u), prof, cfg)
    hidden, _ = true_scores(u, np.full_like(u, 10.0), np.full_like(u, 0.3), prof, cfg)
    assert np.all(far <= near) and np.mean(far) < np.mean(near) - 0.3
    assert np.mean(hidden) < np.mean(near) - 0.3
    assert near.min() >= prof.score_min and near.max() <= prof.score_max


# the real files' statistics (all boxes): mean score and share of negative scores
REAL = {"casa": (-3.68, 0.90), "pointrcnn": (3.29, 0.38), "pvrcnn": (1.59, 0.44),
        "second": (-0.45, 0.65)}


@pytest.mark.parametrize("name", list(REAL))
def test_profile_mixture_reproduces_real_score_distribution(name):
    """True and false components, mixed at the fitted per-frame rates, give back the real
    files' mean and negative share (the older, unlabelled "-em" profiles)."""
    p = LEGACY_PROFILES[name]
    rng = np.random.default_rng(0)
    n_t = int(20000 * p.true_per_frame / (p.true_per_frame + p.false_per_frame))
    s = np.concatenate([quantile(p.true_q, rng.random(n_t)),
                        quantile(p.false_q, rng.random(20000 - n_t))])
    mean, neg = REAL[name]
    assert s.mean() == pytest.approx(mean, abs=0.25)
    assert (s < 0).mean() == pytest.approx(neg, abs=0.04)


@pytest.mark.slow
def test_fit_reproduces_stored_constants_from_real_files():
    data = Path(__file__).resolve().parents[3] / "data" / "kitti" / "detections"
    s, r, n = load_kitti_scores(data / "pvrcnn")
    p = fit_profile("pvrcnn", s, r, n)
    np.testing.assert_allclose(p.true_q, LEGACY_PROFILES["pvrcnn"].true_q, atol=1e-3)
    assert p.range_slope == pytest.approx(LEGACY_PROFILES["pvrcnn"].range_slope, abs=1e-4)


def test_the_live_model_loads_the_retired_one_only_when_an_em_profile_is_named():
    """sim/sensor/em stays out of the live path: a fitted profile's run never imports it, an
    "-em" name does, and the names the package gave before still resolve."""
    import subprocess
    import sys

    code = ("import sys, numpy as np\n"
            "from sim.sensor import NoiseConfig, SensorConfig, SensorModel\n"
            "SensorModel(SensorConfig(), NoiseConfig(profile='casa'))\n"
            "print(any(m.startswith('sim.sensor.em') for m in sys.modules))\n"
            "m = SensorModel(SensorConfig(), NoiseConfig(profile='casa-em'))\n"
            "print(type(m.detector).__module__, m.noise.ghost_lifetime)\n"
            "import sim.sensor as s\n"
            "print(s.detection_probability.__module__, s.DetectorProfile.__module__)\n")
    root = Path(__file__).resolve().parents[3]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=root, env={"PYTHONPATH": str(root)}, check=True).stdout.split()
    assert out == ["False", "sim.sensor.em.detector", "12.0", "sim.sensor.em.scores",
                   "sim.sensor.em.profiles"]
