"""sim.io.camera: KITTI boxes into the image as the authors' C++ projects them."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sim.io import kitti
from sim.io.camera import (
    IMAGE_SIZE,
    box_corners_cam,
    image_boxes,
    image_boxes_cam,
    in_lidar_range,
    project,
    round_half_away,
)
from sim.kitti.rows import match_rows

DATA = Path(__file__).parents[3] / "data" / "kitti"
P_SIMPLE = np.array([[700.0, 0, 600, 0], [0, 700.0, 180, 0], [0, 0, 1, 0]])


def test_round_half_away_from_zero_like_c():
    x = np.array([0.5, 1.5, 2.5, -0.5, -2.5, 0.49999999999999994, 2.4999999, -0.3, 7.0, np.inf])
    np.testing.assert_array_equal(round_half_away(x), [1, 2, 3, -1, -3, 0, 2, -0.0, 7, np.inf])
    assert np.round(2.5) == 2.0          # numpy rounds halves to even: not what the C++ does


def test_corners_of_a_hand_checked_box():
    c = box_corners_cam([[1.0, 1.5, 10.0]], [[2.0, 1.0, 4.0]], [0.0])[0]
    np.testing.assert_allclose(c[:, 0], [3, 3, -1, -1, 3, 3, -1, -1])      # x ± l/2
    np.testing.assert_allclose(c[:, 1], [1.5] * 4 + [-0.5] * 4)            # bottom, then top
    np.testing.assert_allclose(c[:, 2], [10.5, 9.5, 9.5, 10.5] * 2)        # z ± w/2
    # rotation_y = pi/2: the length runs along -z (KITTI: heading cos(ry)·x − sin(ry)·z)
    r = box_corners_cam([[0.0, 0.0, 10.0]], [[2.0, 1.0, 4.0]], [np.pi / 2])[0]
    np.testing.assert_allclose(r[:4, 2], [8, 8, 12, 12], atol=1e-12)
    np.testing.assert_allclose(r[:4, 0], [0.5, -0.5, -0.5, 0.5], atol=1e-12)
    np.testing.assert_allclose(project([[1.0, 2.0, 10.0]], P_SIMPLE), [[670.0, 320.0]])


def test_touches_needs_a_corner_strictly_inside():
    def one(x1, y1, x2, y2):
        # a flat box facing the camera at depth 10: its 2D box spans exactly (x1..x2, y1..y2)
        xc, zc = (x1 + x2) / 2, 10.0
        loc = [[(xc - 600) / 70, (y2 - 180) / 70, zc]]
        hwl = [[(y2 - y1) / 70, 0.0, (x2 - x1) / 70]]
        return image_boxes_cam(loc, hwl, [0.0], P_SIMPLE)

    a = one(100, 100, 200, 200)
    np.testing.assert_allclose(a.box, [[100, 100, 200, 200]])
    assert a.touches.all()
    assert one(-50, 100, 20, 200).touches.all()              # partly left of the image
    b = one(-50, -20, 1300, 400)                             # covers the image, no corner in it
    assert not b.touches.any()
    np.testing.assert_allclose(b.box, [[0, 0, 1242, 375]])   # clamped as the C++ clamps
    assert not one(-100, 100, 0, 200).touches.any()          # a corner on the edge x = 0
    assert one(-100, 100, 1, 200).touches.all()
    assert not one(1242, 10, 1300, 20).touches.any()         # x = 1242 is outside
    assert one(100, 100, 200, 200).box.dtype == np.float64


def test_lidar_boxes_project_like_their_camera_boxes():
    cal = kitti.read_calib(DATA / "calib" / "0001.txt")
    rng = np.random.default_rng(3)
    k = 200
    xyz = np.column_stack(
        [rng.uniform(3, 60, k), rng.uniform(-20, 20, k), rng.uniform(-1.5, 0, k)]
    )
    lwh = np.column_stack([rng.uniform(3, 5, k), rng.uniform(1.5, 2, k), rng.uniform(1.3, 1.8, k)])
    yaw = rng.uniform(-np.pi, np.pi, k)
    loc, hwl, ry = kitti.lidar_to_cam(xyz, lwh, yaw, cal)
    want = image_boxes_cam(loc, hwl, ry, cal.P2)
    for point in ("centre", "bottom"):
        p = kitti.cam_to_lidar(loc, hwl, ry, cal, point)[0]
        got = image_boxes(p, lwh, yaw, cal, point=point)
        np.testing.assert_array_equal(got.box, want.box)
        np.testing.assert_array_equal(got.touches, want.touches)
    assert want.touches.mean() > 0.3 and not want.touches.all()
    assert np.all(want.box[:, [0, 2]] <= IMAGE_SIZE[0]) and np.all(
        want.box[:, [1, 3]] <= IMAGE_SIZE[1]
    )
    with pytest.raises(ValueError, match="P2"):
        image_boxes(xyz, lwh, yaw, kitti.Calib(cal.velo_to_cam))


def test_the_authors_2d_boxes_are_their_detections_projected():
    """Every row of the C++'s output on CasA 0012 and SECOND 0013 carries the projected box of
    the detection at its centre, to the pixel (in the C++'s float precision), touching the
    image; without float32 all but the .5 rounding edges agree."""
    for det, name in (("casa", "0012"), ("second", "0013"), ("pvrcnn", "0001")):
        ref = kitti.read_sequence(DATA / "reference" / "authors-cpp" / det / f"{name}.txt.gz",
                                  check_sizes=False)
        d = kitti.read_sequence(DATA / "detections" / det / f"{name}.txt.gz")
        cal = kitti.read_calib(DATA / "calib" / f"{name}.txt")
        m = match_rows(replace(d, track_id=np.arange(len(d)), layout="tracking"), ref)
        assert m.missing.size == 0
        j = np.empty(len(ref), dtype=np.intp)
        j[m.ref] = m.ours
        got = image_boxes_cam(d.xyz_cam[j], d.hwl[j], d.rotation_y[j], cal.P2, float32=True)
        assert got.touches.all()
        np.testing.assert_array_equal(got.box, ref.bbox2d)
        dbl = image_boxes_cam(d.xyz_cam[j], d.hwl[j], d.rotation_y[j], cal.P2)
        assert np.abs(dbl.box - ref.bbox2d).max() <= 1


def test_lidar_range_is_strict():
    xyz = np.array([[0.0, 0, 0], [0.1, 0, 0], [119.9, 119.9, 0], [120, 0, 0], [5, -120, 0],
                    [5, -119.99, 0], [-3, 0, 0]])
    assert in_lidar_range(xyz).tolist() == [False, True, True, False, False, True, False]
