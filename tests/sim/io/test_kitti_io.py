"""KITTI file layer: round trips (both layouts, with/without calib and poses), the coordinate
convention on hand-checked values, every error case, atomic writes."""
from __future__ import annotations

import gzip
import math
from pathlib import Path

import numpy as np
import pytest
from kitti_calib import R_RECT, TR_VELO_CAM  # a real KITTI calibration (tests/support)

from sim.base.errors import InputFormatError, UserError
from sim.io import kitti

REPO = Path(__file__).parents[3]
CASA = REPO / "data" / "kitti" / "detections" / "casa"


def ang_diff(a, b):
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


def random_boxes(rng, k=300, frames=25):
    frame = np.sort(rng.integers(0, frames, k))
    xyz = np.column_stack([rng.uniform(2, 70, k), rng.uniform(-30, 30, k), rng.uniform(-2, 1, k)])
    lwh = np.column_stack([rng.uniform(3, 5, k), rng.uniform(1.5, 2, k), rng.uniform(1.3, 1.8, k)])
    yaw = rng.uniform(-np.pi, np.pi, k)
    score = rng.uniform(-2, 20, k)
    bbox = np.column_stack([rng.uniform(0, 600, k), rng.uniform(0, 200, k),
                            rng.uniform(600, 1200, k), rng.uniform(200, 370, k)])
    return frame, xyz, lwh, yaw, score, bbox


def write_calib(path, object_style=False):
    if object_style:
        text = ("P2: " + " ".join(["0"] * 12) + "\n"
                "R0_rect: " + " ".join(map(str, R_RECT)) + "\n"
                "Tr_velo_to_cam: " + " ".join(map(str, TR_VELO_CAM)) + "\n")
    else:
        text = ("P0: " + " ".join(["0"] * 12) + "\n"
                "R_rect " + " ".join(map(str, R_RECT)) + "\n"
                "Tr_velo_cam " + " ".join(map(str, TR_VELO_CAM)) + "\n"
                "Tr_imu_velo " + " ".join(["0"] * 12) + "\n")
    path.write_text(text)
    return kitti.read_calib(path)


def random_poses(rng, n, with_frame):
    poses = np.tile(np.eye(4), (n, 1, 1))
    lines = []
    for f in range(n):
        th = rng.uniform(-np.pi, np.pi)
        poses[f, :2, :2] = [[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]]
        poses[f, :3, 3] = rng.uniform(-500, 500, 3)
        nums = " ".join(f"{v:.17g}" for v in poses[f, :3, :].ravel())
        lines.append(f"{f} {nums}" if with_frame else nums)
    return poses, "\n".join(lines) + "\n"


def drop_track_id(text: str) -> str:
    """18-col tracking layout -> 17-col detection layout (column 2 removed)."""
    out = []
    for line in text.splitlines():
        t = line.split()
        out.append(" ".join([t[0]] + t[2:]))
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------------------
# coordinates on hand-checked values

def test_no_calib_convention_on_a_real_line(tmp_path):
    # first line of CasA 0000: h w l = 1.9076 1.8383 4.2836, x y z = -4.4399 1.8422 13.2796
    p = tmp_path / "0000.txt"
    p.write_text("0 Car -1 -1 -1.8310 296.7559 168.5779 462.8036 293.8951 1.9076 1.8383 4.2836 "
                 "-4.4399 1.8422 13.2796 -2.1485 -0.0491\n")
    seq = kitti.read_sequence(p)
    assert seq.layout == "detection" and seq.has_score and seq.track_id[0] == -1
    b = kitti.to_lidar(seq)
    np.testing.assert_allclose(b.xyz[0], [13.2796, 4.4399, -1.8422 + 1.9076 / 2], atol=1e-12)
    np.testing.assert_allclose(b.lwh[0], [4.2836, 1.8383, 1.9076])
    assert ang_diff(b.yaw[0], 2.1485 - math.pi / 2) < 1e-12
    assert b.score[0] == pytest.approx(-0.0491)
    np.testing.assert_allclose(b.bbox2d[0], [296.7559, 168.5779, 462.8036, 293.8951])


def test_heading_along_lidar_x_is_ry_minus_half_pi():
    # a car driving straight ahead (LiDAR yaw 0) has KITTI rotation_y = -pi/2
    loc, hwl, ry = kitti.lidar_to_cam(np.array([[10.0, 0, 0]]), np.array([[4.0, 2, 1.5]]),
                                      np.array([0.0]))
    assert ry[0] == pytest.approx(-math.pi / 2)
    np.testing.assert_allclose(loc[0], [0.0, 0.75, 10.0], atol=1e-12)  # bottom centre, y down


def test_alpha_written_is_ry_minus_atan2_x_z(tmp_path):
    rng = np.random.default_rng(1)
    frame, xyz, lwh, yaw, score, _ = random_boxes(rng, 50)
    p = tmp_path / "0001.txt"
    kitti.write_detections(p, frame, xyz, lwh, yaw, score)
    seq = kitti.read_sequence(p)
    want = np.angle(
        np.exp(1j * (seq.rotation_y - np.arctan2(seq.xyz_cam[:, 0], seq.xyz_cam[:, 2])))
    )
    assert np.max(ang_diff(seq.alpha, want)) < 2e-6
    assert np.all(np.abs(seq.alpha) <= math.pi)


# ----------------------------------------------------------------------------------------
# round trips

@pytest.mark.parametrize("layout", ["tracking", "detection"])
@pytest.mark.parametrize("calib_kind", [None, "tracking", "object"])
def test_round_trip_detections(tmp_path, layout, calib_kind):
    rng = np.random.default_rng(7)
    frame, xyz, lwh, yaw, score, bbox = random_boxes(rng)
    calib = (write_calib(tmp_path / "calib.txt", calib_kind == "object") if calib_kind else None)
    p = tmp_path / "0003.txt"
    kitti.write_detections(p, frame, xyz, lwh, yaw, score, bbox2d=bbox, calib=calib)
    if layout == "detection":
        p.write_text(drop_track_id(p.read_text()))
    seq = kitti.read_sequence(p)
    assert seq.layout == layout and seq.has_score and len(seq) == len(frame)
    b = kitti.to_lidar(seq, calib)
    np.testing.assert_array_equal(b.frame, frame)
    np.testing.assert_array_equal(b.track_id, -1)
    np.testing.assert_allclose(b.xyz, xyz, atol=1e-6, rtol=0)
    np.testing.assert_allclose(b.lwh, lwh, atol=1e-6, rtol=0)
    assert np.max(ang_diff(b.yaw, yaw)) < 1e-6
    np.testing.assert_allclose(b.score, score, atol=1e-6, rtol=0)
    np.testing.assert_allclose(b.bbox2d, bbox, atol=1e-6, rtol=0)


def test_calib_keys_both_styles_agree_and_are_not_the_default(tmp_path):
    a = write_calib(tmp_path / "a.txt")
    b = write_calib(tmp_path / "b.txt", object_style=True)
    np.testing.assert_array_equal(a.velo_to_cam, b.velo_to_cam)
    r = np.eye(4)
    r[:3, :3] = np.reshape(R_RECT, (3, 3))
    tr = np.eye(4)
    tr[:3] = np.reshape(TR_VELO_CAM, (3, 4))
    np.testing.assert_allclose(a.velo_to_cam, r @ tr)
    assert np.max(np.abs(a.velo_to_cam[:3, :3] - kitti.DEFAULT_VELO_TO_CAM[:3, :3])) > 1e-3


@pytest.mark.parametrize("with_frame", [False, True])
@pytest.mark.parametrize("use_calib", [False, True])
def test_round_trip_labels_with_poses(tmp_path, with_frame, use_calib):
    rng = np.random.default_rng(11)
    frame, xyz_w, lwh, yaw_w, _, _ = random_boxes(rng, 200, frames=15)
    track_id = rng.integers(0, 40, frame.size)
    types = rng.choice(np.array(["Car", "Van", "DontCare"]), frame.size)
    poses, text = random_poses(rng, 15, with_frame)
    (tmp_path / "pose").mkdir()
    (tmp_path / "pose" / "0002.txt").write_text(text)
    calib = None
    if use_calib:
        (tmp_path / "calib").mkdir()
        calib = write_calib(tmp_path / "calib" / "0002.txt")
    p = tmp_path / "0002.txt"
    kitti.write_labels(p, frame, track_id, types, xyz_w, lwh, yaw_w, calib=calib, poses=poses)
    assert len(p.read_text().splitlines()[0].split()) == 17
    seq, boxes, _ = kitti.load_sequence(p, tmp_path / "calib" if use_calib else None,
                                        tmp_path / "pose")
    assert seq.layout == "tracking" and not seq.has_score
    np.testing.assert_array_equal(seq.track_id, track_id)
    np.testing.assert_array_equal(seq.type, types)
    np.testing.assert_allclose(boxes.ego_pose, poses, atol=1e-12)
    w = kitti.to_world(boxes, boxes.ego_pose, p)
    np.testing.assert_allclose(w.xyz, xyz_w, atol=1e-6, rtol=0)
    np.testing.assert_allclose(w.lwh, lwh, atol=1e-6, rtol=0)
    assert np.max(ang_diff(w.yaw, yaw_w)) < 1e-6


def test_pose_moves_boxes_like_the_tracker_does():
    from robmot.projection import to_world

    rng = np.random.default_rng(3)
    poses, _ = random_poses(rng, 1, False)
    xyz = rng.normal(size=(5, 3)) * 10
    yaw = rng.uniform(-3, 3, 5)
    mine = kitti.lidar_to_world(xyz, yaw, np.repeat(poses, 5, axis=0))
    theirs = to_world(xyz, yaw, poses[0])
    np.testing.assert_allclose(mine[0], theirs[0], atol=1e-9)
    assert np.max(ang_diff(mine[1], theirs[1])) < 1e-12


def test_fast_and_slow_parsers_agree(tmp_path):
    rng = np.random.default_rng(5)
    frame, xyz, lwh, yaw, score, bbox = random_boxes(rng, 40)
    a = tmp_path / "0000.txt"
    kitti.write_detections(a, frame, xyz, lwh, yaw, score, bbox2d=bbox)
    b = tmp_path / "0001.txt"  # extra spaces and blank lines: pyarrow refuses, the slow path reads
    b.write_text("\n\n" + a.read_text().replace(" Car ", "  Car ").replace("\n", "  \n\n"))
    sa, sb = kitti.read_sequence(a), kitti.read_sequence(b)
    for name in ("frame", "track_id", "type", "alpha", "bbox2d", "hwl", "xyz_cam", "rotation_y",
                 "score", "truncated", "occluded"):
        np.testing.assert_array_equal(getattr(sa, name), getattr(sb, name), err_msg=name)


def test_blank_lines_and_empty_files(tmp_path):
    p = tmp_path / "0000.txt"
    p.write_text("")
    assert len(kitti.read_sequence(p)) == 0 and kitti.read_sequence(p).n_frames == 0
    p.write_text("\n   \n\n")
    assert len(kitti.read_sequence(p)) == 0
    p.write_text(
        "\n3 Car 0 0 0 1 2 3 4 1.5 1.6 4 1 2 10 0 0.5\n"
        "\n4 Car 0 0 0 1 2 3 4 1.5 1.6 4 1 2 11 0 0.7\n"
    )
    seq = kitti.read_sequence(p)
    np.testing.assert_array_equal(seq.frame, [3, 4])
    assert seq.n_frames == 5
    np.testing.assert_allclose(seq.score, [0.5, 0.7])


def test_dontcare_may_have_negative_sizes(tmp_path):
    p = tmp_path / "0000.txt"
    p.write_text("0 -1 DontCare -1 -1 -10 100 100 200 200 -1 -1 -1 -1000 -1000 -1000 -10\n"
                 "0 0 Car 0 0 0 1 2 3 4 1.5 1.6 4 1 2 10 0\n")
    seq = kitti.read_sequence(p)
    assert list(seq.type) == ["DontCare", "Car"] and seq.layout == "tracking"


def test_real_casa_file_parses_completely():
    p = CASA / "0012.txt.gz"
    seq = kitti.read_sequence(p)
    n_lines = sum(1 for line in gzip.decompress(p.read_bytes()).splitlines() if line.strip())
    assert len(seq) == n_lines and seq.layout == "detection" and seq.has_score
    assert set(seq.type) == {"Car"} and np.all(seq.hwl > 0) and (seq.score < 0).any()


# ----------------------------------------------------------------------------------------
# errors: one line, naming file and line

GOOD = "0 Car -1 -1 -1.8 296.7 168.5 462.8 293.8 1.9 1.8 4.2 -4.4 1.8 13.2 -2.1 0.5"
GOOD_T = "0 -1 Car -1 -1 -1.8 296.7 168.5 462.8 293.8 1.9 1.8 4.2 -4.4 1.8 13.2 -2.1 0.5"


def _sub(line, col, value):
    t = line.split()
    t[col] = value
    return " ".join(t)


ERRORS = [
    ([GOOD, GOOD, GOOD + " 7"], 3, "columns"),
    ([GOOD, GOOD[:-4]], 2, "columns"),
    ([GOOD, "", _sub(GOOD, 12, "abc")], 3, "expected a number"),
    ([_sub(GOOD, 13, "nan")], 1, "finite"),
    ([GOOD, _sub(GOOD, 16, "inf")], 2, "finite"),
    ([GOOD, _sub(GOOD, 16, "-inf")], 2, "finite"),
    ([GOOD, GOOD, _sub(GOOD, 10, "-1.8")], 3, "size"),
    ([_sub(GOOD, 0, "-3")], 1, "frame"),
    ([GOOD, _sub(GOOD, 0, "1.5")], 2, "integer"),
    (["1 2 3"], 1, "columns"),
    ([GOOD_T, _sub(GOOD_T, 1, "x7")], 2, "integer"),
    ([GOOD_T, _sub(GOOD_T, 11, "-0.5")], 2, "size"),
    ([GOOD_T, _sub(GOOD_T, 0, "-1")], 2, "frame"),
    ([GOOD_T, GOOD], 2, "columns"),
]


@pytest.mark.parametrize("lines,bad_line,words", ERRORS)
def test_malformed_files_name_file_and_line(tmp_path, lines, bad_line, words):
    p = tmp_path / "0042.txt"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputFormatError) as err:
        kitti.read_sequence(p)
    msg = str(err.value)
    assert err.value.line == bad_line and Path(err.value.path).name == "0042.txt"
    assert f"0042.txt:{bad_line}:" in msg and words in msg and "\n" not in msg


def test_missing_folder_and_no_sequences(tmp_path):
    with pytest.raises(UserError, match="not found"):
        kitti.sequence_files(tmp_path / "nope")
    (tmp_path / "readme.txt").write_text("x")
    with pytest.raises(UserError, match="no sequence files"):
        kitti.sequence_files(tmp_path)


def test_bad_calib_and_poses(tmp_path):
    c = tmp_path / "c.txt"
    c.write_text("R_rect 1 0 0 0 1 0 0 0 1\n")
    with pytest.raises(InputFormatError, match="Tr_velo_cam"):
        kitti.read_calib(c)
    c.write_text("R_rect 1 0 0 0 1 0 0 0\nTr_velo_cam " + " ".join(["0"] * 12) + "\n")
    with pytest.raises(InputFormatError) as err:
        kitti.read_calib(c)
    assert err.value.line == 1 and "9 numbers" in str(err.value)
    p = tmp_path / "p.txt"
    p.write_text("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n")
    with pytest.raises(InputFormatError) as err:
        kitti.read_poses(p)
    assert err.value.line == 2
    p.write_text("1 0 0 0 0 1 0 0 0 0 1 nan\n")
    with pytest.raises(InputFormatError, match="finite"):
        kitti.read_poses(p)
    # a sequence whose frames outrun its poses
    (tmp_path / "pose").mkdir()
    (tmp_path / "pose" / "0000.txt").write_text("1 0 0 0 0 1 0 0 0 0 1 0\n")
    d = tmp_path / "0000.txt"
    d.write_text(GOOD + "\n" + _sub(GOOD, 0, "3") + "\n")
    with pytest.raises(InputFormatError, match="no pose for frame 1"):
        kitti.load_sequence(d, None, tmp_path / "pose")


# ----------------------------------------------------------------------------------------
# atomic writes

def test_writes_are_atomic_and_leave_no_temp_files(tmp_path):
    p = tmp_path / "0000.txt"
    p.write_text("old\n")
    with pytest.raises(ValueError):
        kitti.write_detections(p, [0], [[1.0, 2, 3]], [[4.0, 2, 1.5]], [np.nan], [1.0])
    assert p.read_text() == "old\n"
    kitti.write_detections(p, [0], [[1.0, 2, 3]], [[4.0, 2, 1.5]], [0.3], [1.0])
    assert len(p.read_text().split()) == 18
    assert sorted(x.name for x in tmp_path.iterdir()) == ["0000.txt"]
    kitti.write_detections(p, [], np.zeros((0, 3)), np.zeros((0, 3)), [], [])
    assert p.read_text() == "" and len(kitti.read_sequence(p)) == 0


def test_atomic_writes_get_the_usual_file_mode(tmp_path):
    """mkstemp makes 0600 files; a result file gets the mode of any new file (umask)."""
    import os
    import stat

    from sim.io.files import write_atomic

    mask = os.umask(0o022)
    os.umask(mask)
    p = tmp_path / "out.txt"
    write_atomic(p, "x")
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    assert stat.S_IMODE(p.stat().st_mode) == stat.S_IMODE(plain.stat().st_mode)
    if not mask & 0o044:                    # the usual umask: group and others may read
        assert stat.S_IMODE(p.stat().st_mode) & 0o044


# ----------------------------------------------------------------------------------------
# gzip-compressed files (the vendored data is .txt.gz)

def test_gzipped_files_read_as_their_text(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    text = (GOOD + "\n" + GOOD.replace("0 Car", "3 Car", 1) + "\n").encode()
    (tmp_path / "a" / "0007.txt").write_bytes(text)
    (tmp_path / "b" / "0007.txt.gz").write_bytes(gzip.compress(text))
    plain, packed = (kitti.read_sequence(tmp_path / d / n)
                     for d, n in (("a", "0007.txt"), ("b", "0007.txt.gz")))
    assert len(plain) == len(packed) == 2 and plain.n_frames == packed.n_frames == 4
    np.testing.assert_array_equal(plain.xyz_cam, packed.xyz_cam)
    files = kitti.sequence_files(tmp_path / "b")
    assert [kitti.sequence_name(f) for f in files] == ["0007"]
    # a calib companion may be compressed too
    (tmp_path / "calib").mkdir()
    (tmp_path / "calib" / "0007.txt.gz").write_bytes(gzip.compress(
        b"R0_rect: 1 0 0 0 1 0 0 0 1\nTr_velo_to_cam: 0 -1 0 0 0 0 -1 0 1 0 0 0\n"))
    assert kitti.companion(tmp_path / "calib", files[0], "calibration").name == "0007.txt.gz"
    np.testing.assert_allclose(kitti.read_calib(tmp_path / "calib" / "0007.txt.gz").velo_to_cam,
                               kitti.DEFAULT_VELO_TO_CAM)


def test_both_forms_of_one_sequence_and_corrupt_gzip_are_errors(tmp_path):
    (tmp_path / "0001.txt").write_text(GOOD + "\n")
    (tmp_path / "0001.txt.gz").write_bytes(gzip.compress((GOOD + "\n").encode()))
    with pytest.raises(UserError, match="sequence 0001 is there twice"):
        kitti.sequence_files(tmp_path)
    bad = tmp_path / "x" / "0002.txt.gz"
    bad.parent.mkdir()
    bad.write_bytes(gzip.compress((GOOD + "\n").encode())[:-9])     # truncated
    with pytest.raises(UserError, match=r"0002\.txt\.gz: cannot read: .*gzip"):
        kitti.read_sequence(bad)
    bad.write_bytes(b"not gzip at all")
    with pytest.raises(UserError, match=r"0002\.txt\.gz: cannot read"):
        kitti.read_sequence(bad)


def test_results_without_sizes_read_with_check_sizes_off(tmp_path):
    # tracker results may carry no 3D size (2D trackers write -1; the authors' C++ writes its
    # world x, y and -1 in the h w l slots)
    p = tmp_path / "0042.txt"
    p.write_text("0 1 Car -1 -1 -10 716 179 856 280 13.4719 -2.9578 -1 2.9753 1.6721 13.1815 "
                 "-10 2.5759 \n")
    with pytest.raises(InputFormatError, match="size"):
        kitti.read_sequence(p)
    seq = kitti.read_sequence(p, check_sizes=False)
    assert seq.layout == "tracking" and seq.track_id.tolist() == [1]
    assert seq.hwl.tolist() == [[13.4719, -2.9578, -1.0]]
    assert np.allclose(seq.xyz_cam, [[2.9753, 1.6721, 13.1815]]) and seq.score[0] == 2.5759


def test_calib_p2_is_read_when_present(tmp_path):
    obj = write_calib(tmp_path / "a.txt", object_style=True)      # P2: all zeros
    assert obj.P2 is not None and obj.P2.shape == (3, 4) and not obj.P2.any()
    assert write_calib(tmp_path / "b.txt").P2 is None             # no P2 line: still a Calib
    assert kitti.Calib.default().P2 is None
    real = kitti.read_calib(REPO / "data" / "kitti" / "calib" / "0001.txt")
    assert real.P2[0, 0] == pytest.approx(721.5377) and real.P2[2, 3] == pytest.approx(2.745884e-3)


@pytest.mark.parametrize("use_calib", [False, True])
def test_bottom_point_is_kitti_location_in_the_lidar_frame(tmp_path, use_calib):
    cal = write_calib(tmp_path / "c.txt") if use_calib else None
    rng = np.random.default_rng(5)
    _, xyz, lwh, yaw, _, _ = random_boxes(rng, k=50)
    loc, hwl, ry = kitti.lidar_to_cam(xyz, lwh, yaw, cal)
    bottom, lwh_b, yaw_b = kitti.cam_to_lidar(loc, hwl, ry, cal, point="bottom")
    tinv = (cal or kitti.Calib.default()).cam_to_velo
    np.testing.assert_allclose(bottom, loc @ tinv[:3, :3].T + tinv[:3, 3], atol=1e-12)
    np.testing.assert_allclose(lwh_b, lwh)
    assert_angles_close(yaw_b, yaw)
    # the bottom face's centre: h/2 below the centre along the camera's y axis
    np.testing.assert_allclose(bottom, xyz + lwh[:, 2:3] / 2 * tinv[:3, 1], atol=1e-9)
    bev = np.hypot(*(bottom - xyz)[:, :2].T)
    if use_calib:      # a real calibration is tilted: about a centimetre apart in BEV
        assert np.all(bev > 1e-3) and np.all(bev < 0.02)
    else:
        assert np.all(bev < 1e-12)
    # and back, exactly
    loc2, hwl2, ry2 = kitti.lidar_to_cam(bottom, lwh_b, yaw_b, cal, point="bottom")
    np.testing.assert_allclose(loc2, loc, atol=1e-9)
    np.testing.assert_allclose(hwl2, hwl)
    assert_angles_close(ry2, ry)
    with pytest.raises(ValueError, match="box point"):
        kitti.cam_to_lidar(loc, hwl, ry, cal, point="top")


def assert_angles_close(a, b):
    assert np.all(ang_diff(a, b) < 1e-9)


def test_load_and_write_with_the_bottom_point(tmp_path):
    cal_dir = tmp_path / "calib"
    cal_dir.mkdir()
    cal = write_calib(cal_dir / "0000.txt")
    rng = np.random.default_rng(6)
    frame, xyz, lwh, yaw, score, bbox = random_boxes(rng, k=40)
    kitti.write_detections(tmp_path / "0000.txt", frame, xyz, lwh, yaw, score, bbox, calib=cal)
    seq, centre, _ = kitti.load_sequence(tmp_path / "0000.txt", cal_dir)
    _, bottom, _ = kitti.load_sequence(tmp_path / "0000.txt", cal_dir, point="bottom")
    np.testing.assert_allclose(bottom.xyz, kitti.cam_to_lidar(seq.xyz_cam, seq.hwl,
                                                              seq.rotation_y, cal, "bottom")[0])
    assert not np.allclose(bottom.xyz[:, :2], centre.xyz[:, :2], atol=1e-4, rtol=0)
    kitti.write_tracking(tmp_path / "b.txt", frame, 1, "Car", bottom.xyz, bottom.lwh, bottom.yaw,
                         calib=cal, point="bottom")
    np.testing.assert_allclose(kitti.read_sequence(tmp_path / "b.txt").xyz_cam, seq.xyz_cam,
                               atol=2e-6)
