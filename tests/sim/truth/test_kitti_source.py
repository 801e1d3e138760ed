"""The `kitti` truth source: a real sequence's labels as truth, its camera's view, and the
loader's `duration: null` (the source's own length)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sim.base.errors import ConfigError
from sim.base.frames import KIND_CODE, N_VEHICLE_KINDS
from sim.io import vendored
from sim.io.kitti import load_sequence, read_calib
from sim.run.scenario import load_scenario, scenario_from_dict
from sim.truth.kitti import make_source


def source(seq="0001", **kw):
    return make_source({"sequence": seq, **kw}, where="<test>", seed=0, dt=0.1, n_frames=None)


def test_truth_is_the_labels_in_the_lidar_frame():
    src = source("0001")
    lab, boxes, _ = load_sequence(vendored.LABELS / "0001.txt.gz", vendored.CALIB)
    frames = list(src.frames())
    assert len(frames) == lab.n_frames == 447
    f = frames[100]
    rows = np.flatnonzero((lab.frame == 100) & (lab.type != "DontCare"))
    assert sorted(f.ids.tolist()) == sorted(lab.track_id[rows].tolist())
    for i, tid in enumerate(f.ids):
        r = rows[lab.track_id[rows] == tid][0]
        np.testing.assert_allclose(f.xyz[i], boxes.xyz[r], atol=1e-12)
        np.testing.assert_allclose(f.lwh[i], boxes.lwh[r], atol=1e-12)
        assert f.kind[i] == KIND_CODE[{"Car": "car", "Van": "van", "Pedestrian": "pedestrian",
                                       "Cyclist": "cyclist", "Truck": "truck"}[lab.type[r]]]
    assert np.array_equal(f.ego_pose, np.eye(4)) and f.t == pytest.approx(10.0)
    # velocity relative to the sensor: the ego drives forward, parked cars come towards it
    car = f.kind == KIND_CODE["car"]
    assert np.all(np.isfinite(f.velocity)) and np.median(f.velocity[car, 0]) < -3


def test_pedestrians_and_cyclists_only_occlude():
    kinds = np.concatenate([f.kind for f in source("0016").frames()])
    assert (kinds >= N_VEHICLE_KINDS).any() and (kinds == KIND_CODE["pedestrian"]).any()


def test_camera_fov_from_p2_and_image_width():
    src = source("0001")
    width, centre = src.camera.fov()
    calib = read_calib(vendored.CALIB / "0001.txt")
    P, t = calib.P2, calib.velo_to_cam
    for bearing, u_want in ((centre + width / 2, 0.0), (centre - width / 2, 1242.0)):
        b = math.radians(bearing)
        far = t @ np.array([1000 * math.cos(b), 1000 * math.sin(b), 0.0, 1.0])
        u = (P @ far)[0] / (P @ far)[2]
        assert u == pytest.approx(u_want, abs=1.0)       # 1000 m away: parallax < 1 px
    assert 81 < width < 82 and abs(centre) < 1
    view = src.sensor_view()
    assert view["range_max"] == 80.0 and view["fov_deg"] == pytest.approx(width, abs=1e-4)
    assert source("0014").camera.image_size == (1224, 370)   # a narrower KITTI image
    assert source("0012").camera.image_size == (1242, 375)   # its labels stop at row 272


def test_scenario_duration_null_is_the_sequence_length():
    s = scenario_from_dict({"name": "r", "duration": None,
                            "source": {"name": "kitti", "sequence": "0012"},
                            "sensor": {"view": "source"}})
    assert s.n_frames == 78 and s.duration == pytest.approx(7.8)
    assert s.sensor.fov_deg == pytest.approx(source("0012").camera.fov()[0], abs=1e-4)
    s = scenario_from_dict({"name": "r", "duration": 2.0,
                            "source": {"name": "kitti", "sequence": 12},
                            "sensor": {"view": "source", "range_max": 50.0}})
    assert s.n_frames == 20 and s.sensor.range_max == 50.0     # given fields win


def test_named_replay_scenario_and_set_sequence():
    s = load_scenario("kitti_replay", ["source.sequence=0006"])
    assert s.source_name == "kitti" and s.n_frames == 270 and s.sensor.occlusion == "height"


@pytest.mark.parametrize("data, field", [
    ({"duration": None, "source": {"name": "kitti", "sequence": "0099"}}, "source.sequence"),
    ({"duration": None, "source": {"name": "kitti", "sequence": "one"}}, "source.sequence"),
    ({"duration": None, "dt": 0.05, "source": {"name": "kitti", "sequence": "1"}}, "dt"),
    ({"duration": 99.0, "source": {"name": "kitti", "sequence": "0012"}}, "duration"),
    ({"duration": None, "source": {"name": "kitti", "sequence": "1", "lables": "x"}},
     "source.lables"),
    ({"duration": None, "source": {"name": "scripted"}}, "duration"),
    ({"source": {"name": "kitti", "sequence": "1"}}, "duration"),
    ({"duration": 1.0, "source": {"name": "scripted"}, "sensor": {"view": "source"}},
     "sensor.view"),
])
def test_bad_replay_settings_are_one_error(data, field):
    with pytest.raises(ConfigError) as e:
        scenario_from_dict({"name": "r", **data}, where="r.yaml")
    assert e.value.field == field and "r.yaml" in str(e.value)
