"""The simulated detector of a fitted profile (sim/sensor/detector.py): what is detected (kinds,
hidden boxes, the crop), persistence, the knobs over the fitted numbers (ghosts, clutter,
duplicates, jitter), and independence of the stages' random streams."""
from __future__ import annotations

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
from sim.sensor import PROFILES, NoiseConfig, SensorConfig, SensorModel
from sim.sensor.detector import detection_probability, kind_factors

QUIET = dict(ghost_birth_rate=0.0, clutter_rate=0.0, duplicate_prob=0.0)


def truth(xy, kind="car", t=0.0, frame=0, pose=None, lwh=(4.5, 1.8, 1.5)):
    xy = np.asarray(xy, float).reshape(-1, 2)
    n = xy.shape[0]
    kinds = np.full(n, KIND_CODE[kind], np.int8) if isinstance(kind, str) else \
        np.array([KIND_CODE[k] for k in kind], np.int8)
    return TruthFrame(frame=frame, t=t, ids=np.arange(n, dtype=np.int64) + 100,
                      xyz=np.column_stack([xy, np.full(n, -1.73 + lwh[2] / 2)]),
                      lwh=np.tile(lwh, (n, 1)), yaw=np.zeros(n), velocity=np.zeros((n, 2)),
                      kind=kinds, ego_pose=np.eye(4) if pose is None else pose)


def model(sensor=None, seed=0, **noise):
    return SensorModel(
        sensor or SensorConfig(),
        NoiseConfig(profile=noise.pop("profile", "pvrcnn"), **noise),
        [],
        np.random.SeedSequence(seed),
    )


def rate(m, tf, ids, n=1000):
    hits = np.zeros(len(ids))
    for k in range(n):
        f = m.observe(TruthFrame(**{**tf.__dict__, "frame": k, "t": 0.1 * k}))
        hits += np.isin(ids, f.truth_id[f.origin == ORIGIN_TRUE])
    return hits / n


def test_only_vehicles_are_detected_and_kinds_take_their_factor():
    prof = PROFILES["pvrcnn"]
    f = kind_factors(prof)
    assert f[KIND_CODE["car"]] == f[KIND_CODE["parked"]] == 1.0
    assert f[KIND_CODE["truck"]] == prof.detection.kinds["truck"]
    assert f[KIND_CODE["pedestrian"]] == f[KIND_CODE["cyclist"]] == f[KIND_CODE["other"]] == 0
    tf = truth([[15, 8], [15, -8], [25, 15]], kind=["car", "truck", "pedestrian"])
    r = rate(model(**QUIET), tf, [100, 101, 102], 2000)
    assert r[0] > 0.99 and r[2] == 0.0
    assert r[1] == pytest.approx(r[0] * prof.detection.kinds["truck"], abs=0.05)


def test_hidden_boxes_detected_only_where_the_sensor_says_so():
    tf = truth([[10, 0], [25, 0]], lwh=(4.5, 1.8, 3.5))      # the far one behind a tall box
    m = model(**QUIET)
    assert m.observe(tf).visible[1] == 0.0
    assert rate(m, tf, [101], 500)[0] == 0.0
    m = model(sensor=SensorConfig(detect_hidden=True), **QUIET)
    got = rate(m, tf, [101], 2000)[0]
    want = detection_probability(PROFILES["pvrcnn"], m.sensor, np.array([25.0]), np.zeros(1),
                                 np.ones(1), np.array([[25.0, 0, 0]]), [KIND_CODE["car"]])[0]
    assert 0 < want < 1 and got == pytest.approx(want, abs=0.06)


def test_nothing_beyond_the_detectors_crop():
    crop = PROFILES["second"].detection.crop_x_m
    tf = truth([[crop - 8, 0], [crop + 3, 0]], lwh=(4.5, 1.8, 1.5))
    r = rate(model(sensor=SensorConfig(range_max=100), profile="second", **QUIET), tf,
             [100, 101], 500)
    assert r[0] > 0.5 and r[1] == 0.0


def test_a_car_stays_easy_or_hard_its_score_persists():
    m = model(**QUIET, seed=3)
    scores = []
    for k in range(400):
        f = m.observe(truth([[45, 3]], t=0.1 * k, frame=k))
        s = f.detections.score[f.origin == ORIGIN_TRUE]
        scores.append(s[0] if s.size else np.nan)
    s = np.array(scores)
    ok = np.isfinite(s[:-1]) & np.isfinite(s[1:])
    assert np.corrcoef(s[:-1][ok], s[1:][ok])[0, 1] > 0.4


def test_ghost_knobs_override_the_fitted_runs():
    m = model(clutter_rate=0.0, duplicate_prob=0.0, ghost_birth_rate=0.3, ghost_lifetime=12.0,
              ghost_min_lifetime=4, ghost_appear_prob=1.0, ghost_min_gap=0.0)
    seen: dict[int, list[int]] = {}
    for k in range(2000):
        f = m.observe(truth(np.zeros((0, 2)), t=0.1 * k, frame=k))
        assert np.all(f.origin == ORIGIN_GHOST)
        for g in f.ghost_id:
            seen.setdefault(int(g), []).append(k)
    spans = np.array([v[-1] - v[0] + 1 for v in seen.values()])
    counts = np.array([len(v) for v in seen.values()])
    assert np.mean(spans[spans >= 4]) == pytest.approx(12.0, rel=0.15) and spans.min() >= 1
    assert np.all(counts == spans)             # appear probability 1: no frame missing
    assert len(seen) == pytest.approx(0.3 * 2000, rel=0.3)   # some are born out of view


def test_default_clutter_is_the_profiles_rate_scaled_by_the_view():
    prof = PROFILES["second"]
    for fov in (prof.false_boxes.fov_deg, 2 * prof.false_boxes.fov_deg):
        m = model(sensor=SensorConfig(fov_deg=fov, range_max=100.0), profile="second",
                  ghost_birth_rate=0.0, duplicate_prob=0.0)
        n = [len(m.observe(truth(np.zeros((0, 2)), t=0.1 * k, frame=k)).detections)
             for k in range(1500)]
        want = prof.false_boxes.clutter_per_frame * fov / prof.false_boxes.fov_deg
        assert np.mean(n) == pytest.approx(want, rel=0.12)
    m = model(ghost_birth_rate=0.0, duplicate_prob=0.0, clutter_rate=5.0)
    out = [m.observe(truth(np.zeros((0, 2)), t=0.1 * k, frame=k)) for k in range(1500)]
    # places beyond the crop are drawn again; only the 3 m near the sensor is left out
    assert np.mean([len(f.detections) for f in out]) == pytest.approx(5.0, rel=0.05)
    assert all(np.all(f.origin == ORIGIN_CLUTTER) for f in out)
    xy = np.vstack([f.detections.xyz[:, :2] for f in out])
    assert np.abs(xy[:, 0]).max() <= PROFILES["pvrcnn"].detection.crop_x_m


def test_duplicates_knob():
    m = model(ghost_birth_rate=0.0, clutter_rate=0.0, duplicate_prob=0.3, duplicate_offset=0.5)
    n_true = n_dup = 0
    for k in range(1500):
        f = m.observe(truth([[15, 3], [25, -4]], t=0.1 * k, frame=k))
        n_true += np.sum(f.origin == ORIGIN_TRUE)
        n_dup += np.sum(f.origin == ORIGIN_DUPLICATE)
    assert n_dup / n_true == pytest.approx(0.3, abs=0.04)


def test_jitter_knobs_and_error_scale():
    exact = model(sigma_scale=0.0, sigma_z=0.0, size_sigma_rel=0.0, yaw_sigma=0.0,
                  yaw_flip_prob=0.0, **QUIET)
    f = exact.observe(truth([[20, 0]]))
    np.testing.assert_allclose(f.detections.xyz[0], [20, 0, -1.73 + 0.75], atol=1e-12)
    np.testing.assert_allclose(f.detections.lwh[0], [4.5, 1.8, 1.5], atol=1e-12)
    # a static car: the spread of x is about the error scale at its range · σ(r) (the tables'
    # spread is ~1)
    m = model(**QUIET, seed=4)
    xs = []
    for k in range(3000):       # new ids each frame: independent draws, not one persistent car
        tf = truth([[20, 0]], t=0.1 * k, frame=k)
        tf = TruthFrame(**{**tf.__dict__, "ids": np.array([k], np.int64)})
        g = m.observe(tf)
        xs += list(g.detections.xyz[g.origin == ORIGIN_TRUE, 0])
    loc = PROFILES["pvrcnn"].localisation
    assert loc.error_scale_by_range      # the committed profiles have a scale per range bin
    want = loc.scale_at(np.array([20.0]))[0] * np.sqrt(loc.var_x_m2 + loc.var_x_r2 * 400)
    assert np.std(xs) == pytest.approx(want, rel=0.3)


def test_changing_clutter_or_ghosts_leaves_true_detections_unchanged():
    xy = np.random.default_rng(0).uniform(-40, 40, (20, 2)) + [45, 0]

    def true_boxes(**kw):
        m = model(**kw, seed=11)
        out = []
        for k in range(50):
            f = m.observe(truth(xy, t=0.1 * k, frame=k))
            t = f.origin == ORIGIN_TRUE
            order = np.argsort(f.truth_id[t])
            out.append(np.column_stack([f.truth_id[t][order], f.detections.xyz[t][order],
                                        f.detections.score[t][order]]))
        return out

    a = true_boxes(clutter_rate=0.0, ghost_birth_rate=0.0)
    b = true_boxes(clutter_rate=20.0, ghost_birth_rate=2.0, duplicate_prob=0.5)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=False))
