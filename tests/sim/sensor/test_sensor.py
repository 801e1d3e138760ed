"""Sensor model: BEV visibility geometry, FOV/range, profiles by name, configs, determinism.
Hand-made scenes with hand-computed expectations (the fitted profiles' detector:
tests/sim/sensor/test_detector.py; the retired "-em" model: tests/sim/sensor/test_sensor_em.py)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sim.base.errors import ConfigError
from sim.base.frames import KIND_CODE, ORIGIN_TRUE, TruthFrame
from sim.sensor import (
    PROFILES,
    NoiseConfig,
    SensorConfig,
    SensorModel,
    noise_from_dict,
    sensor_from_dict,
    visibility,
    visible_fraction,
)
from sim.sensor.em.profiles import LEGACY_PROFILES
from sim.sensor.tables import LEVELS, cdf, quantile

CAR, TRUCK = (4.5, 1.8, 1.6), (10.0, 2.5, 3.2)
QUIET = dict(ghost_birth_rate=0.0, clutter_rate=0.0, duplicate_prob=0.0)


def truth(xy, lwh=None, yaw=None, pose=None, t=0.0, frame=0):
    xy = np.asarray(xy, float).reshape(-1, 2)
    n = xy.shape[0]
    lwh = np.tile(CAR, (n, 1)) if lwh is None else np.asarray(lwh, float).reshape(n, 3)
    return TruthFrame(frame=frame, t=t, ids=np.arange(n, dtype=np.int64) + 100,
                      xyz=np.column_stack([xy, np.full(n, 0.8)]), lwh=lwh,
                      yaw=np.zeros(n) if yaw is None else np.asarray(yaw, float),
                      velocity=np.zeros((n, 2)),
                      kind=np.full(n, KIND_CODE["car"], np.int8),
                      ego_pose=np.eye(4) if pose is None else pose)


def pose_xy_yaw(x, y, yaw):
    p = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    p[:2, :2] = [[c, -s], [s, c]]
    p[0, 3], p[1, 3], p[2, 3] = x, y, 1.73
    return p


def box(x, y, dims, yaw=0.0):
    return [x, y, dims[0], dims[1], yaw]


# --- visibility geometry ------------------------------------------------------------------

def test_car_directly_behind_truck_is_hidden():
    v = visible_fraction((0, 0), np.array([box(10, 0, TRUCK), box(25, 0, CAR)]))
    assert v[0] == pytest.approx(1.0)
    assert v[1] == pytest.approx(0.0, abs=1e-9)


def test_car_half_behind_truck_is_half_visible():
    # truck's right edge on the x axis: it shadows bearings >= 0, the car spans ±1.9°
    v = visible_fraction((0, 0), np.array([box(10, 1.25, TRUCK), box(25, 0, CAR)]))
    assert v[1] == pytest.approx(0.5, abs=0.05)


def test_nearer_car_is_not_hidden_by_farther_truck():
    v = visible_fraction((0, 0), np.array([box(40, 0, TRUCK), box(15, 0, CAR)]))
    assert v[1] == pytest.approx(1.0)
    assert v[0] < 0.6  # the truck is partly behind the car


def test_building_hides_car_and_partial_building_half_hides():
    wall = np.array([[10, -5], [12, -5], [12, 5], [10, 5]], float)
    assert visible_fraction((0, 0), np.array([box(30, 0, CAR)]), [wall])[0] == 0.0
    half_wall = np.array([[10, 0], [12, 0], [12, 5], [10, 5]], float)
    v = visible_fraction((0, 0), np.array([box(30, 0, CAR)]), [half_wall])[0]
    assert v == pytest.approx(0.5, abs=0.05)
    # a car in front of the building is unaffected
    assert visible_fraction((0, 0), np.array([box(6, 0, CAR)]), [wall])[0] == 1.0


def test_visibility_uses_ego_position_and_heading():
    # ego at (100, 50) looking along +y; truck 10 m ahead, car 25 m ahead, 90° FOV
    boxes = np.array([box(100, 60, TRUCK, math.pi / 2), box(100, 75, CAR, math.pi / 2),
                      box(125, 50, CAR)])
    v = visible_fraction((100, 50), boxes, fov_deg=90, ego_yaw=math.pi / 2)
    assert v[0] == pytest.approx(1.0) and v[1] == 0.0
    assert v[2] == 0.0  # to the ego's right: outside the 90° FOV


def test_fov_edge_truncation_is_fraction_inside():
    # a car on the 45° ray, aligned with it: its outline is symmetric about the FOV edge
    _, in_fov = visibility(np.array([box(20, 20, CAR, math.pi / 4)]), np.zeros((0, 4)),
                           fov_deg=90)
    assert in_fov[0] == pytest.approx(0.5, abs=0.05)
    vis, in_fov = visibility(np.array([box(20, 0, CAR), box(-20, 0, CAR)]), np.zeros((0, 4)),
                             fov_deg=90)
    assert list(in_fov) == [1.0, 0.0] and list(vis) == [1.0, 0.0]


def _brute_force_visible(boxes, n_bins):
    """Independent reference: cast each bin-centre ray against every box edge as a segment."""
    ang = -math.pi + (np.arange(n_bins) + 0.5) * 2 * math.pi / n_bins
    d = np.column_stack([np.cos(ang), np.sin(ang)])
    hits = np.full((len(boxes), n_bins), np.inf)
    for i, (x, y, ln, w, yaw) in enumerate(boxes):
        c, s = math.cos(yaw), math.sin(yaw)
        corners = np.array([[x + a * ln / 2 * c - b * w / 2 * s,
                             y + a * ln / 2 * s + b * w / 2 * c]
                            for a, b in ((1, 1), (-1, 1), (-1, -1), (1, -1))])
        for p0, p1 in zip(corners, np.roll(corners, -1, axis=0), strict=False):
            e = p1 - p0
            den = d[:, 0] * e[1] - d[:, 1] * e[0]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (p0[0] * e[1] - p0[1] * e[0]) / den
                u = (p0[0] * d[:, 1] - p0[1] * d[:, 0]) / den
            ok = (t > 0) & (u >= 0) & (u <= 1)
            hits[i] = np.where(ok, np.minimum(hits[i], t), hits[i])
    nearest = hits.min(axis=0)
    own = np.isfinite(hits)
    seen = own & (hits <= nearest + 1e-9)
    return seen.sum(axis=1) / np.maximum(own.sum(axis=1), 1)


def test_visibility_matches_brute_force_ray_casting():
    rng = np.random.default_rng(3)
    for _ in range(5):
        xy = []
        while len(xy) < 25:  # non-overlapping boxes
            p = rng.uniform(-40, 40, 2)
            if np.hypot(*p) > 6 and all(np.hypot(*(p - q)) > 6 for q in xy):
                xy.append(p)
        boxes = np.array([box(p[0], p[1], CAR, rng.uniform(-3, 3)) for p in xy])
        v, _ = visibility(boxes, np.zeros((0, 4)), n_bins=720)
        ref = _brute_force_visible(boxes, 720)
        np.testing.assert_allclose(v, ref, atol=0.1)
        assert np.mean(np.abs(v - ref)) < 0.02


_NO_SEGMENTS = np.zeros((0, 4))   # _height_vis's default: no occluder segments


def _height_vis(xyz, lwh, segs=_NO_SEGMENTS, fov_deg=360.0, centre=0.0, heights=True):
    from sim.sensor.visibility import sensor_frame_visibility

    xyz, lwh = np.asarray(xyz, float), np.asarray(lwh, float)
    return sensor_frame_visibility(xyz, lwh, np.zeros(len(xyz)), np.eye(4), segs, 1440, fov_deg,
                                   centre, heights)[3]


def test_height_occlusion_sees_a_cars_roof_over_a_car():
    # LiDAR 1.73 m above the road (z = -1.73): two 1.5 m cars in a row, 10 and 20 m ahead.
    # Elevations (z / depth) of the far car's near face (17.75 m): [-1.73, -0.23] / 17.75;
    # the near car's near face (7.75 m) covers [-1.73, -0.23] / 7.75: the far car keeps the
    # share above -0.23 / 7.75 of its extent.
    z, h = -1.73 + 0.75, 1.5
    v = _height_vis([[10, 0, z], [20, 0, z]], [CAR[:2] + (h,)] * 2)
    lo, hi = -1.73 / 17.75, -0.23 / 17.75
    want = (hi - (-0.23 / 7.75)) / (hi - lo)
    assert v[0] == 1.0 and v[1] == pytest.approx(max(want, 0.0), abs=0.02)
    assert 0.15 < v[1] < 0.25
    # BEV: hidden; behind a 3.2 m truck: hidden either way
    assert _height_vis([[10, 0, z], [20, 0, z]], [CAR[:2] + (h,)] * 2, heights=False)[1] == 0.0
    assert _height_vis([[10, 0, -1.73 + 1.6], [25, 0, z]], [TRUCK, CAR[:2] + (h,)])[1] == 0.0


def test_height_occlusion_is_bev_for_tall_boxes_and_walls():
    rng = np.random.default_rng(5)
    xy = []
    while len(xy) < 20:
        p = rng.uniform(-40, 40, 2)
        if np.hypot(*p) > 6 and all(np.hypot(*(p - q)) > 6 for q in xy):
            xy.append(p)
    xyz = np.column_stack([xy, np.zeros(len(xy))])
    tall = np.tile([4.5, 1.8, 1e4], (len(xy), 1))    # to the sky: heights cannot matter
    wall = np.array([[10, -5, 12, -5], [12, -5, 12, 5], [12, 5, 10, 5], [10, 5, 10, -5]], float)
    for segs in (np.zeros((0, 4)), wall):
        for fov, centre in ((360.0, 0.0), (81.4, -0.5)):
            np.testing.assert_allclose(_height_vis(xyz, tall, segs, fov, centre),
                                       _height_vis(xyz, tall, segs, fov, centre, heights=False),
                                       atol=1e-12)


def test_fov_centre_turns_the_field_of_view():
    vis = _height_vis([[20, 5, 0], [20, -5, 0]], [CAR] * 2, fov_deg=20.0, centre=14.0)
    assert vis.tolist() == [1.0, 0.0]


# --- sensor model: evaluable, frames -------------------------------------------------------

def test_out_of_range_and_out_of_fov_not_evaluable():
    cfg = SensorConfig(range_max=50.0, fov_deg=90.0)
    m = SensorModel(cfg, NoiseConfig(**QUIET), [], np.random.SeedSequence(0))
    f = m.observe(truth([[20, 0], [60, 0], [0, 20], [20, 2.5]]))
    assert list(f.evaluable) == [True, False, False, True]
    assert f.visible[1] == 0.0 and f.visible[2] == 0.0


def test_hidden_vehicle_is_not_evaluable_and_not_detected():
    m = SensorModel(SensorConfig(p_max=1.0), NoiseConfig(**QUIET), [],
                    np.random.SeedSequence(0))
    tf = truth([[10, 0], [25, 0]], lwh=[TRUCK, CAR])
    for _ in range(50):
        f = m.observe(tf)
        assert list(f.evaluable) == [True, False]
        assert 101 not in f.truth_id


def test_detections_in_lidar_frame_from_ego_pose():
    noiseless = NoiseConfig(sigma_scale=0.0, sigma_z=0.0, size_sigma_rel=0.0, yaw_sigma=0.0,
                            yaw_flip_prob=0.0, **QUIET)
    m = SensorModel(SensorConfig(p_max=1.0), noiseless, [], np.random.SeedSequence(0))
    pose = pose_xy_yaw(100.0, 50.0, math.pi / 2)  # ego looks along world +y
    f = m.observe(truth([[100, 70]], yaw=[math.pi / 2], pose=pose))  # 20 m ahead
    assert len(f.detections) == 1 and f.origin[0] == ORIGIN_TRUE and f.truth_id[0] == 100
    np.testing.assert_allclose(f.detections.xyz[0], [20.0, 0.0, 0.8 - 1.73], atol=1e-9)
    assert f.detections.yaw[0] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(f.detections.lwh[0], CAR)


def test_occluder_polygon_hides_car_in_model():
    wall = np.array([[10, -5], [12, -5], [12, 5], [10, 5]], float)
    m = SensorModel(SensorConfig(), NoiseConfig(**QUIET), [wall], np.random.SeedSequence(0))
    f = m.observe(truth([[30, 0], [30, 20]]))
    assert f.visible[0] == 0.0 and not f.evaluable[0]
    assert f.visible[1] == 1.0 and f.evaluable[1]


def test_profiles_carry_paper_dt_and_sorted_quantiles():
    from robmot.config import PRESETS
    from sim.sensor.fitted import FittedProfile

    fitted = {"casa", "pointrcnn", "pvrcnn", "virconv", "second"}
    assert set(PROFILES) == fitted | {f"{n}-em" for n in fitted}
    assert all(isinstance(PROFILES[n], FittedProfile) for n in fitted)
    for name, p in LEGACY_PROFILES.items():
        assert (p.dt_var_x, p.dt_var_y) == (PRESETS[name]["dt_var_x"], PRESETS[name]["dt_var_y"])
        assert np.all(np.diff(p.true_q) >= 0) and np.all(np.diff(p.false_q) >= 0)
        assert np.median(p.true_q) > np.median(p.false_q)
        assert p.range_slope < 0
    # quantile and cdf are inverse
    lv = np.array(LEVELS[1:-1])
    np.testing.assert_allclose(cdf(LEGACY_PROFILES["casa"].true_q,
                                   quantile(LEGACY_PROFILES["casa"].true_q, lv)), lv, atol=1e-6)


# --- determinism ------------------------------------------------------------------------------

def _run(seed, n_frames=40, **noise):
    m = SensorModel(SensorConfig(), NoiseConfig(ghost_birth_rate=0.5, **noise), [],
                    np.random.SeedSequence(seed))
    rng = np.random.default_rng(9)
    xy = rng.uniform(-60, 60, (30, 2))
    out = []
    for k in range(n_frames):
        f = m.observe(truth(xy + 0.5 * k, t=0.1 * k, frame=k))
        out.append((f.detections.xyz, f.detections.lwh, f.detections.yaw, f.detections.score,
                    f.truth_id, f.origin, f.ghost_id, f.visible, f.evaluable))
    return out


def test_same_seed_same_frames_other_seed_other_detections():
    a, b, c = _run(5), _run(5), _run(6)
    for fa, fb in zip(a, b, strict=False):
        for x, y in zip(fa, fb, strict=False):
            assert x.dtype == y.dtype and np.array_equal(x, y)
    assert any(fa[0].shape != fc[0].shape or not np.array_equal(fa[0], fc[0])
               for fa, fc in zip(a, c, strict=False))
    # visibility is geometry, not noise: the same under any seed
    assert all(np.array_equal(fa[7], fc[7]) for fa, fc in zip(a, c, strict=False))


# --- configs ----------------------------------------------------------------------------------

def test_from_dict_fills_defaults_and_coerces():
    s = sensor_from_dict({"range_max": 100, "fov_deg": 90}, "s.yaml")
    assert s == SensorConfig(range_max=100.0, fov_deg=90.0) and isinstance(s.range_max, float)
    n = noise_from_dict({"profile": "second", "ghost_score_band": [0.1, 0.5],
                         "clutter_rate": None}, "s.yaml")
    assert n.profile == "second" and n.ghost_score_band == (0.1, 0.5)
    assert sensor_from_dict(None, "s.yaml") == SensorConfig()


@pytest.mark.parametrize("loader,d,field,expected", [
    (sensor_from_dict, {"rnage_max": 80}, "sensor.rnage_max", "known fields"),
    (sensor_from_dict, {"range_max": "far"}, "sensor.range_max", "a finite number"),
    (sensor_from_dict, {"range_max": True}, "sensor.range_max", "a finite number"),
    (sensor_from_dict, {"n_bins": 720.5}, "sensor.n_bins", "an integer"),
    (sensor_from_dict, {"fov_deg": 400}, "sensor.fov_deg", "(0, 360]"),
    (sensor_from_dict, [1, 2], "sensor", "a mapping"),
    (noise_from_dict, {"profile": "yolo"}, "noise.profile", "casa|pointrcnn"),
    (noise_from_dict, {"miss_rate": 1.5}, "noise.miss_rate", "probability"),
    (noise_from_dict, {"ghost_score_band": [0.5]}, "noise.ghost_score_band", "2 numbers"),
    (noise_from_dict, {"ghost_score_band": [0.6, 0.2]}, "noise.ghost_score_band", "lo <= hi"),
    (noise_from_dict, {"sigma_x": -1}, "noise.sigma_x", ">= 0"),
])
def test_config_errors_name_file_and_field(loader, d, field, expected):
    with pytest.raises(ConfigError) as e:
        loader(d, "scenarios/x.yaml")
    assert e.value.field == field and e.value.where == "scenarios/x.yaml"
    assert expected in e.value.expected
    assert str(e.value).startswith(f"scenarios/x.yaml: field '{field}'")
