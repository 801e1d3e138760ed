"""Scripted kinematic truth source and the truth cache: hand-computed kinematics."""
from __future__ import annotations

import time

import numpy as np
import pytest

from sim.base.errors import ConfigError
from sim.base.frames import KIND_CODE
from sim.truth.cache import cache_key, load_truth
from sim.truth.scripted import KIND_DEFAULTS, LIDAR_HEIGHT, make_source

DT = 0.1


def frames(settings, n_frames=100, seed=0):
    return list(
        make_source(settings, where="t.yaml", seed=seed, dt=DT, n_frames=n_frames).frames()
    )


def track_of(fr, vid):
    """(times, xyz, yaw, velocity) of vehicle `vid` over the frames it exists in."""
    rows = [
        (f.t, f.xyz[i], f.yaw[i], f.velocity[i]) for f in fr for i in np.nonzero(f.ids == vid)[0]
    ]
    t, xyz, yaw, vel = zip(*rows, strict=False)
    return np.array(t), np.array(xyz), np.array(yaw), np.array(vel)


def test_constant_acceleration_position_and_speed_cap():
    fr = frames({"actors": [{"start": [10, 2], "speed": 2.0, "accel": 1.5, "max_speed": 8.0}]},
                n_frames=80)
    t, xyz, yaw, vel = track_of(fr, 1)
    t_cap = (8.0 - 2.0) / 1.5                       # 4 s to reach 8 m/s
    before = t <= t_cap
    np.testing.assert_allclose(
        xyz[before, 0], 10 + 2 * t[before] + 0.75 * t[before] ** 2, atol=1e-9
    )
    x_cap = 10 + 2 * t_cap + 0.75 * t_cap ** 2
    np.testing.assert_allclose(xyz[~before, 0], x_cap + 8.0 * (t[~before] - t_cap), atol=1e-9)
    np.testing.assert_allclose(vel[:, 0], np.minimum(2 + 1.5 * t, 8.0), atol=1e-9)
    np.testing.assert_allclose(xyz[:, 1], 2.0)
    np.testing.assert_allclose(xyz[:, 2], KIND_DEFAULTS["car"][0][2] / 2)   # centre above ground
    np.testing.assert_allclose(yaw, 0.0)


def test_lane_change_ends_at_offset_with_smooth_heading():
    fr = frames({"actors": [{"start": [0, 0], "heading_deg": 90, "speed": 10.0,
                             "lane_changes": [{"t": 1.0, "offset": 3.5, "duration": 4.0}]}]})
    t, xyz, yaw, vel = track_of(fr, 1)
    # heading 90° (north): + left is -x
    np.testing.assert_allclose(xyz[t >= 5.0, 0], -3.5, atol=1e-9)
    np.testing.assert_allclose(xyz[t <= 1.0, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(xyz[np.isclose(t, 3.0), 0], -1.75, atol=1e-9)   # symmetric midpoint
    np.testing.assert_allclose(xyz[:, 1], 10.0 * t, atol=1e-9)                   # lateral only
    mid = np.isclose(t, 3.0)
    lat_speed = 3.5 / 4.0 * 30 * (0.5**2 - 2 * 0.5**3 + 0.5**4)                   # quintic ḋ(½)
    np.testing.assert_allclose(yaw[mid], np.pi / 2 + np.arctan2(lat_speed, 10.0), atol=1e-9)
    np.testing.assert_allclose(yaw[t >= 5.0], np.pi / 2, atol=1e-9)


def test_stop_decelerate_wait_and_go():
    fr = frames({"actors": [{"start": [0, 0], "speed": 10.0,
                             "stops": [{"t": 2.0, "decel": 5.0, "wait": 3.0, "accel": 2.0}]}]},
                n_frames=150)
    t, xyz, _, vel = track_of(fr, 1)
    # 20 m at 10 m/s, then 2 s braking covers 10 m: stands at x = 30 from t = 4 to t = 7
    standing = (t >= 4.0 - 1e-9) & (t <= 7.0 + 1e-9)
    np.testing.assert_allclose(xyz[standing, 0], 30.0, atol=1e-9)
    np.testing.assert_allclose(vel[standing], 0.0, atol=1e-9)
    k = np.isclose(t, 3.0)
    np.testing.assert_allclose(xyz[k, 0], 20 + 10 * 1 - 2.5 * 1, atol=1e-9)
    k = np.isclose(t, 9.0)   # 2 s of driving off at 2 m/s²: 4 m, 4 m/s
    np.testing.assert_allclose(xyz[k, 0], 34.0, atol=1e-9)
    np.testing.assert_allclose(vel[k, 0], 4.0, atol=1e-9)
    assert vel[-1, 0] == pytest.approx(10.0)        # back to the speed before the stop


def test_heading_follows_polyline_and_at_end_policies():
    path = [[0, 0], [20, 0], [20, 30]]
    fr = frames({"actors": [
        {"id": 5, "path": path, "speed": 10.0},                      # leaves at the end (50 m)
        {"id": 6, "path": path, "speed": 10.0, "at_end": "stop"},
        {"id": 7, "path": path, "speed": 10.0, "at_end": "extend"}]}, n_frames=80)
    t5, xyz5, yaw5, _ = track_of(fr, 5)
    assert t5.max() == pytest.approx(5.0)                          # 50 m at 10 m/s
    np.testing.assert_allclose(yaw5[t5 < 2.0], 0.0)
    np.testing.assert_allclose(yaw5[(t5 > 2.0)], np.pi / 2)
    t6, xyz6, yaw6, vel6 = track_of(fr, 6)
    assert t6.max() == pytest.approx(7.9)
    np.testing.assert_allclose(xyz6[t6 >= 5.0, :2], [[20, 30]] * int((t6 >= 5.0).sum()), atol=1e-9)
    np.testing.assert_allclose(vel6[t6 > 5.0], 0.0)
    np.testing.assert_allclose(yaw6[t6 > 5.0], np.pi / 2)        # stands facing its last heading
    t7, xyz7, _, _ = track_of(fr, 7)
    np.testing.assert_allclose(xyz7[-1, :2], [20, 30 + 10 * (7.9 - 5.0)], atol=1e-9)


def test_ids_stable_spawn_despawn_and_order():
    fr = frames({"actors": [
        {"id": 9, "kind": "truck", "start": [0, 0], "speed": 5},
        {"id": 3, "kind": "parked", "start": [10, -4], "heading_deg": 180},
        {"id": 4, "kind": "bus", "start": [0, 4], "speed": 5, "spawn": 2.0, "despawn": 6.0}]})
    for f in fr:
        assert list(f.ids) == sorted(f.ids)
        assert len(set(f.ids)) == len(f.ids)
    present = np.array([4 in f.ids for f in fr])
    t = np.array([f.t for f in fr])
    np.testing.assert_array_equal(present, (t >= 2.0 - 1e-9) & (t < 6.0 - 1e-9))
    t4, xyz4, _, _ = track_of(fr, 4)
    np.testing.assert_allclose(xyz4[:, 0], 5.0 * (t4 - 2.0), atol=1e-9)   # motion starts at spawn
    f = fr[50]
    i9, i3 = np.nonzero(f.ids == 9)[0][0], np.nonzero(f.ids == 3)[0][0]
    np.testing.assert_allclose(f.lwh[i9], (12.0, 2.5, 3.6))
    assert f.kind[i9] == KIND_CODE["truck"] and f.kind[i3] == KIND_CODE["parked"]
    np.testing.assert_allclose(f.yaw[i3], np.pi)
    np.testing.assert_allclose(f.velocity[i3], 0.0)
    np.testing.assert_allclose(fr[0].xyz[fr[0].ids == 3][0], [10, -4, 0.75])


def test_ego_pose_lidar_at_centre_and_heading():
    fr = frames({"ego": {"path": [[0, 0], [10, 0], [10, 100]], "speed": 5.0},
                 "actors": [{"start": [30, 0]}]}, n_frames=60)
    assert all(list(f.ids) == [1] for f in fr)                      # ego is not a truth vehicle
    p = fr[10].ego_pose                                             # t = 1 s: x = 5, heading 0
    np.testing.assert_allclose(p[:3, 3], [5.0, 0.0, LIDAR_HEIGHT])
    np.testing.assert_allclose(p[:3, :3], np.eye(3), atol=1e-12)
    p = fr[40].ego_pose  # t = 4 s: 20 m = (10, 10), north
    np.testing.assert_allclose(p[:3, 3], [10.0, 10.0, LIDAR_HEIGHT], atol=1e-9)
    np.testing.assert_allclose(p[:3, 0], [0, 1, 0], atol=1e-12)     # LiDAR x forward = heading
    np.testing.assert_allclose(p[:3, 1], [-1, 0, 0], atol=1e-12)    # y left
    np.testing.assert_allclose(p[3], [0, 0, 0, 1])


def test_random_traffic_seeded_and_collision_free():
    settings = {
        "traffic": {
            "n": 30,
            "lanes": [
                {"start": [0, 0], "length": 800},
                {"start": [800, 3.5], "heading_deg": 180, "length": 800},
            ],
            "gap": [4, 20],
        }
    }
    a, b, c = (
        frames(settings, 50, seed=1),
        frames(settings, 50, seed=1),
        frames(settings, 50, seed=2),
    )
    assert len(a[0]) == 30
    for fa, fb in zip(a, b, strict=False):
        np.testing.assert_array_equal(fa.xyz, fb.xyz)
        np.testing.assert_array_equal(fa.kind, fb.kind)
    assert not np.array_equal(a[0].xyz, c[0].xyz)
    for f in (a[0], a[-1]):
        for y in (0.0, 3.5):
            on = np.isclose(f.xyz[:, 1], y)
            order = np.argsort(f.xyz[on, 0])
            x, half = f.xyz[on, 0][order], f.lwh[on, 0][order] / 2
            assert np.all(x[1:] - half[1:] - (x[:-1] + half[:-1]) >= 4.0 - 1e-9)


def test_truth_for_many_vehicles_is_fast():
    settings = {
        "ego": {"start": [0, 0], "speed": 10},
        "traffic": {"n": 60, "lanes": [{"start": [-200, y], "length": 1500} for y in (0, 3.5, 7)]},
    }
    t0 = time.perf_counter()
    fr = frames(settings, 300)
    assert time.perf_counter() - t0 < 0.5
    assert len(fr) == 300 and len(fr[0]) == 60


@pytest.mark.parametrize(
    "settings, field",
    [
        ({"actors": [{"start": [0, 0], "sped": 3}]}, "source.actors[0].sped"),
        ({"actors": [{"start": [0, 0], "speed": "fast"}]}, "source.actors[0].speed"),
        ({"actors": [{"speed": 3}]}, "source.actors[0].start"),
        ({"actors": [{"start": [0, 0], "kind": "tank"}]}, "source.actors[0].kind"),
        ({"actors": [{"path": [[0, 0]]}]}, "source.actors[0].path"),
        ({"actors": [{"start": [0, 0]}, {"id": 1, "start": [5, 0]}]}, "source.actors[1].id"),
        (
            {"actors": [{"start": [0, 0], "stops": [{"t": 1, "decel": -2}]}]},
            "source.actors[0].stops[0].decel",
        ),
        ({"ego": {"start": [0, 0], "at_end": "leave"}}, "source.ego.at_end"),
        ({"traffic": {"n": 500, "lanes": [{"start": [0, 0], "length": 100}]}}, "source.traffic.n"),
        ({"bogus": 1}, "source.bogus"),
    ],
)
def test_bad_settings_name_the_field(settings, field):
    with pytest.raises(ConfigError) as e:
        make_source(settings, where="scen.yaml", seed=0, dt=DT, n_frames=10)
    assert e.value.field == field
    assert str(e.value).startswith("scen.yaml: field")


# --------------------------------------------------------------------------------------------
# truth cache
# --------------------------------------------------------------------------------------------
SETTINGS = {"ego": {"start": [0, 0], "speed": 8},
            "actors": [{"kind": "van", "start": [20, 3], "speed": 5, "accel": 0.5},
                       {"kind": "parked", "start": [40, -3], "spawn": 1.0}],
            "traffic": {"n": 6, "lanes": [{"start": [-50, 7], "length": 400}]}}


def _load(tmp_path, **kw):
    args = dict(where="t.yaml", seed=4, dt=DT, n_frames=50, directory=tmp_path)
    args.update(kw)
    return load_truth("scripted", SETTINGS, **args)


def test_cache_hit_returns_equal_arrays(tmp_path):
    miss = _load(tmp_path)
    assert not miss.cache_hit and len(list(tmp_path.glob("*.npz"))) == 1
    hit = _load(tmp_path)
    assert hit.cache_hit and hit.key == miss.key
    assert len(hit.frames) == len(miss.frames) == 50
    for a, b in zip(miss.frames, hit.frames, strict=False):
        assert (a.frame, a.t) == (b.frame, b.t)
        for name in ("ids", "xyz", "lwh", "yaw", "velocity", "kind", "ego_pose"):
            x, y = getattr(a, name), getattr(b, name)
            assert x.dtype == y.dtype
            np.testing.assert_array_equal(x, y)
    assert len(hit.frames[0]) == 7 and len(hit.frames[20]) == 8     # the parked car spawns at 1 s


def test_cache_key_changes_with_inputs_and_bypass(tmp_path):
    k = cache_key("scripted", "1", SETTINGS, dt=DT, n_frames=50, seed=4)
    assert k != cache_key("scripted", "1", SETTINGS, dt=DT, n_frames=50, seed=5)
    assert k != cache_key("scripted", "2", SETTINGS, dt=DT, n_frames=50, seed=4)
    assert k != cache_key("scripted", "1", SETTINGS, dt=DT, n_frames=51, seed=4)
    assert k != cache_key("scripted", "1", {**SETTINGS, "actors": []}, dt=DT, n_frames=50, seed=4)
    assert not _load(tmp_path, use_cache=False).cache_hit
    assert not list(tmp_path.glob("*.npz"))  # use_cache=False writes nothing


def test_corrupt_cache_file_is_a_miss_and_rewritten(tmp_path):
    first = _load(tmp_path)
    (path,) = tmp_path.glob("*.npz")
    path.write_bytes(b"not a zip")
    again = _load(tmp_path)
    assert not again.cache_hit
    np.testing.assert_array_equal(again.frames[10].xyz, first.frames[10].xyz)
    assert _load(tmp_path).cache_hit
    assert not list(tmp_path.glob(".*tmp"))                          # no temporary left behind
