"""highway-env truth source: ids, classes, world frame, determinism, occlusion behind a truck."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from sim.base.errors import ConfigError
from sim.base.frames import KIND_CODE
from sim.sensor import visible_fraction
from sim.truth.base import get_source_factory
from sim.truth.highway import make_source

pytest.importorskip("highway_env")

ROOT = Path(__file__).parents[3]
TRUCK = ROOT / "scenarios" / "highway_truck_occlusion.yaml"


def source(settings, seed=0, n_frames=30, dt=0.1, where="test_highway.yaml"):
    return make_source(settings, where=where, seed=seed, dt=dt, n_frames=n_frames)


def scenario_source(path: Path, seed=None, n_frames=None):
    sc = yaml.safe_load(path.read_text())
    settings = {k: v for k, v in sc["source"].items() if k != "name"}
    n = n_frames if n_frames is not None else round(sc["duration"] / sc["dt"])
    return make_source(settings, where=str(path), seed=sc["seed"] if seed is None else seed,
                       dt=sc["dt"], n_frames=n)


def vis_all(frame) -> np.ndarray:
    """Visible fraction of every vehicle from the ego, vehicles occluding each other."""
    boxes = np.column_stack([frame.xyz[:, :2], frame.lwh[:, :2], frame.yaw])
    return visible_fraction(frame.ego_pose[:2, 3], boxes)


def longest_run(flags) -> tuple[int, int]:
    best, start = (0, 0), None
    for k, f in enumerate(list(flags) + [False]):
        if f and start is None:
            start = k
        if not f and start is not None:
            best = max(best, (start, k), key=lambda r: r[1] - r[0])
            start = None
    return best


DENSE = {"env": "highway-v0", "config": {"lanes_count": 4, "vehicles_count": 30},
         "classes": {"truck": {"fraction": 0.3}, "van": {"fraction": 0.1}}}


def test_highway_short_run_ids_classes_and_world_frame():
    src = source(DENSE, n_frames=30)
    fs = list(src.frames())
    assert len(fs) == 30 and [f.frame for f in fs] == list(range(30))
    sizes = {}
    for f in fs:
        assert len(f) == 30  # the ego is not among the truth vehicles
        assert f.ids.dtype == np.int64 and len(np.unique(f.ids)) == 30
        ego = f.ego_pose[:2, 3]
        assert np.min(np.linalg.norm(f.xyz[:, :2] - ego, axis=1)) > 1.0
        assert f.ego_pose[2, 3] == pytest.approx(1.73)
        np.testing.assert_allclose(f.xyz[:, 2], f.lwh[:, 2] / 2)
        for vid, lwh, kind in zip(f.ids, f.lwh, f.kind, strict=False):
            assert sizes.setdefault(int(vid), (tuple(lwh), int(kind))) == (tuple(lwh), int(kind))
    kinds = {k for _, k in sizes.values()}
    assert {KIND_CODE["car"], KIND_CODE["truck"]} <= kinds
    trucks = [lwh for lwh, k in sizes.values() if k == KIND_CODE["truck"]]
    assert all(lwh == (12.0, 2.5, 3.8) for lwh in trucks)
    # world frame: traffic drives east (yaw ~ 0) in lanes at y = 0, -4, -8, -12 (y mirrored)
    f = fs[-1]
    assert np.all(np.cos(f.yaw) > 0.95)
    assert np.all((f.xyz[:, 1] < 0.5) & (f.xyz[:, 1] > -12.5))
    # ids follow vehicles: a step's displacement matches the reported velocity (its speed
    # exactly; its direction except mid lane change, where highway-env steers hard between steps)
    err = []
    for a, b in zip(fs[10:], fs[11:], strict=False):
        common, ia, ib = np.intersect1d(a.ids, b.ids, return_indices=True)
        assert len(common) == 30
        disp = (b.xyz[ib, :2] - a.xyz[ia, :2]) / 0.1
        np.testing.assert_allclose(
            np.linalg.norm(disp, axis=1), np.linalg.norm(a.velocity[ia], axis=1), atol=0.05
        )
        err += list(np.linalg.norm(disp - a.velocity[ia], axis=1))
    assert np.mean(np.array(err) < 0.1) > 0.9


def test_same_seed_same_truth_other_seed_other_truth():
    settings = {**DENSE, "config": {"lanes_count": 3, "vehicles_count": 15}}
    a, b, c = (list(source(settings, seed=s, n_frames=15).frames()) for s in (7, 7, 8))
    for fa, fb in zip(a, b, strict=False):
        for name in ("ids", "xyz", "lwh", "yaw", "velocity", "kind", "ego_pose"):
            np.testing.assert_array_equal(getattr(fa, name), getattr(fb, name))
    assert not np.array_equal(a[-1].xyz, c[-1].xyz)


def test_truck_hides_car_in_next_lane_for_40_frames():
    src = scenario_source(TRUCK)
    fs = list(src.frames())
    assert len(fs) == 250
    f0 = fs[0]
    ego = f0.ego_pose[:2, 3]
    rel = f0.xyz[:, :2] - ego
    car = int(f0.ids[np.argmin(np.hypot(rel[:, 0] + 12.0, rel[:, 1] + 8.0))])   # placed car
    truck = int(f0.ids[np.argmin(np.hypot(rel[:, 0] - 8.0, rel[:, 1] + 4.0))])  # placed truck
    assert (
        f0.kind[f0.ids == truck][0] == KIND_CODE["truck"]
        and f0.kind[f0.ids == car][0] == KIND_CODE["car"]
    )
    vis = []
    for f in fs:
        i = int(np.flatnonzero(f.ids == car)[0])
        vis.append(vis_all(f)[i])
    a, b = longest_run(v == 0.0 for v in vis)
    assert b - a >= 40, (a, b)
    assert max(vis[:a]) > 0.5 and max(vis[b:]) > 0.5  # seen before, seen again after
    # the truck is the occluder: without it the car is in plain view mid-occlusion
    f = fs[(a + b) // 2]
    keep = f.ids != truck
    boxes = np.column_stack([f.xyz[keep, :2], f.lwh[keep, :2], f.yaw[keep]])
    j = int(np.flatnonzero(f.ids[keep] == car)[0])
    assert visible_fraction(f.ego_pose[:2, 3], boxes)[j] > 0.9
    # and it is near: both within 40 m of the ego the whole time
    for f in fs[a:b]:
        d = np.linalg.norm(f.xyz[np.isin(f.ids, [car, truck]), :2] - f.ego_pose[:2, 3], axis=1)
        assert np.all(d < 40.0)


@pytest.mark.parametrize("env", ["merge-v0", "roundabout-v0", "intersection-v0"])
def test_other_scenes_run_headless_with_an_idm_ego(env):
    src = source({"env": env, "classes": {"van": {"fraction": 0.5}}}, n_frames=40)
    fs = list(src.frames())
    assert len(fs) == 40 and all(len(f) > 0 for f in fs)
    ego_xy = np.array([f.ego_pose[:2, 3] for f in fs])
    assert np.linalg.norm(ego_xy[-1] - ego_xy[0]) > 10.0  # the IDM ego drives itself
    assert not src._ego.crashed


def test_roundabout_traffic_circulates_counter_clockwise_in_the_world_frame():
    """highway-env draws right-hand traffic with y down; mirrored into z-up world coordinates it
    must still be right-hand traffic, i.e. counter-clockwise round the roundabout."""
    fs = list(source({"env": "roundabout-v0"}, n_frames=60).frames())
    moments = []
    for f in fs:
        r = np.hypot(f.xyz[:, 0], f.xyz[:, 1])
        ring = (r > 15) & (r < 25)  # on the circle (radius ~20 m), not on the approaches
        moments += list(
            f.xyz[ring, 0] * f.velocity[ring, 1] - f.xyz[ring, 1] * f.velocity[ring, 0]
        )
    assert len(moments) > 10 and np.mean(np.array(moments) > 0) > 0.9


def test_intersection_spawns_new_vehicles_with_new_ids():
    fs = list(source({"env": "intersection-v0"}, n_frames=120, seed=1).frames())
    first = set(fs[0].ids.tolist())
    seen = set().union(*(set(f.ids.tolist()) for f in fs))
    assert len(seen - first) >= 2
    assert max(seen) == len(seen)  # ids 1..n handed out once, never reused


def test_substeps_follow_simulation_frequency():
    src = source({"env": "highway-v0", "simulation_frequency": 15}, n_frames=2)
    assert src.substeps == 2
    assert source({"env": "highway-v0"}, n_frames=2).substeps == 1


@pytest.mark.parametrize("settings, field", [
    ({"env": "parking-v0"}, "source.env"),
    ({"egoo": {}}, "source.egoo"),
    ({"classes": {"tank": {"fraction": 0.1}}}, "source.classes.tank"),
    ({"classes": {"truck": {"fraction": 0.8}, "van": {"fraction": 0.5}}}, "source.classes"),
    ({"placed": [{"kind": "truck", "lane": 1}]}, r"source.placed\[0\].dx"),
    ({"env": "merge-v0", "placed": [{"dx": 1.0}]}, "source.placed"),
    ({"ego": {"target_speed": -3}}, "source.ego.target_speed"),
])
def test_bad_settings_raise_config_error(settings, field):
    with pytest.raises(ConfigError, match=field):
        source(settings)


def test_bad_env_config_key_and_lane_are_config_errors():
    with pytest.raises(ConfigError, match="source.config.lane_count"):
        list(source({"config": {"lane_count": 3}}).frames())
    bad = {"config": {"lanes_count": 3, "initial_lane_id": 0}, "placed": [{"lane": 3, "dx": 5.0}]}
    with pytest.raises(ConfigError, match=r"source.placed\[0\].lane"):
        list(source(bad).frames())


def test_registry_resolves_highway():
    assert get_source_factory("highway") is make_source


@pytest.mark.slow
def test_truck_occlusion_holds_across_seeds():
    for seed in range(1, 6):
        fs = list(scenario_source(TRUCK, seed=seed).frames())
        f0 = fs[0]
        rel = f0.xyz[:, :2] - f0.ego_pose[:2, 3]
        car = int(f0.ids[np.argmin(np.hypot(rel[:, 0] + 12.0, rel[:, 1] + 8.0))])
        vis = [vis_all(f)[int(np.flatnonzero(f.ids == car)[0])] for f in fs]
        a, b = longest_run(v == 0.0 for v in vis)
        assert b - a >= 40 and max(vis[:a]) > 0.5 and max(vis[b:]) > 0.5, (seed, a, b)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["highway_merge", "highway_roundabout", "highway_dense"])
def test_scenario_files_run_full_length_without_ego_crash(name):
    src = scenario_source(ROOT / "scenarios" / f"{name}.yaml")
    fs = list(src.frames())
    assert len(fs) == src.n_frames and not src._ego.crashed
