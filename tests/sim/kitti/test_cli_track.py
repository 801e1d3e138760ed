"""`robmot track` end to end: generated folders (with and without calib and poses), two real
CasA sequences, and the user-error paths (exit 2, one line, nothing written)."""
from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from sim.cli import main
from sim.io import kitti
from sim.io.camera import image_boxes_cam, in_lidar_range

REPO = Path(__file__).parents[3]
CASA = REPO / "data" / "kitti" / "detections" / "casa"
CALIB = REPO / "data" / "kitti" / "calib"
from kitti_calib import R_RECT, TR_VELO_CAM  # noqa: E402  (a real KITTI calibration)


def make_scene(rng, n_frames=40, n_cars=4, clutter=3, ego_speed=0.0):
    """Cars at 8 m/s on parallel lanes, jittered detections (score 5) plus low-score clutter.

    Returns world-frame truth (frame, id, xyz) and the detections in the LiDAR frame of an ego
    driving along x at ego_speed, with its LiDAR->world poses."""
    dt = 0.1
    poses = np.tile(np.eye(4), (n_frames, 1, 1))
    poses[:, 0, 3] = ego_speed * dt * np.arange(n_frames)
    th = 0.3   # ego heading: a rotated world exercises the yaw transforms
    rot = np.array([[math.cos(th), -math.sin(th), 0], [math.sin(th), math.cos(th), 0], [0, 0, 1]])
    poses[:, :3, :3] = rot
    poses[:, :3, 3] = poses[:, :3, 3] @ rot.T
    tf, tid, txyz, tlid, df, dxyz, dscore = [], [], [], [], [], [], []
    for f in range(n_frames):
        for c in range(n_cars):
            lidar = np.array([10 + 8 * dt * f + 3 * c, -6 + 4 * c, -0.8])
            world = poses[f, :3, :3] @ lidar + poses[f, :3, 3]
            tf.append(f), tid.append(c), txyz.append(world), tlid.append(lidar)
            df.append(f), dxyz.append(lidar + np.r_[rng.normal(0, 0.05, 2), 0]), dscore.append(5.0)
        for _ in range(clutter):
            # clutter keeps > σ away from the lanes: this test checks the file plumbing,
            # not how association copes with clutter next to a car
            (
                df.append(f),
                dxyz.append([rng.uniform(5, 60), rng.choice([-1, 1]) * rng.uniform(12, 25), -0.8]),
            )
            dscore.append(rng.uniform(-0.5, 0.3))
    k = len(df)
    det = dict(frame=np.array(df), xyz=np.array(dxyz), lwh=np.tile([4.2, 1.8, 1.6], (k, 1)),
               yaw=np.full(k, 0.05), score=np.array(dscore))
    truth = dict(frame=np.array(tf), ids=np.array(tid), xyz=np.array(txyz), lidar=np.array(tlid))
    return truth, det, poses


def write_folder(root, rng, names=("0000", "0001"), calib=False, poses=False, empty=("0002",)):
    det_dir = root / "det"
    det_dir.mkdir()
    scenes = {}
    for name in names:
        truth, det, pz = make_scene(rng, ego_speed=6.0 if poses else 0.0)
        cal = None
        if calib:
            (root / "calib").mkdir(exist_ok=True)
            txt = ("R_rect " + " ".join(map(str, R_RECT)) + "\nTr_velo_cam "
                   + " ".join(map(str, TR_VELO_CAM)) + "\n")
            (root / "calib" / f"{name}.txt").write_text(txt)
            cal = kitti.read_calib(root / "calib" / f"{name}.txt")
        if poses:
            (root / "pose").mkdir(exist_ok=True)
            lines = [
                f"{f} " + " ".join(f"{v:.17g}" for v in p[:3].ravel()) for f, p in enumerate(pz)
            ]
            (root / "pose" / f"{name}.txt").write_text("\n".join(lines) + "\n")
        kitti.write_detections(
            det_dir / f"{name}.txt",
            det["frame"],
            det["xyz"],
            det["lwh"],
            det["yaw"],
            det["score"],
            bbox2d=np.tile([1, 2, 3, 4.5], (len(det["frame"]), 1)),
            calib=cal,
        )
        scenes[name] = (truth, det, pz, cal)
    for name in empty:
        (det_dir / f"{name}.txt").write_text("")
    return det_dir, scenes


def check_unique_ids(seq):
    for f in np.unique(seq.frame):
        ids = seq.track_id[seq.frame == f]
        assert ids.size == np.unique(ids).size, f"duplicate ids in frame {f}"


@pytest.mark.parametrize(
    "calib,poses", [(False, False), (True, False), (True, True), (False, True)]
)
def test_track_generated_folder_recovers_the_cars(tmp_path, capsys, calib, poses):
    rng = np.random.default_rng(42)
    det_dir, scenes = write_folder(tmp_path, rng, calib=calib, poses=poses)
    out = tmp_path / "out"
    argv = ["track", str(det_dir), str(out), "--preset", "casa"]
    if calib:
        argv += ["--calib", str(tmp_path / "calib")]
    if poses:
        argv += ["--poses", str(tmp_path / "pose")]
    assert main(argv) == 0
    summary = capsys.readouterr().out.strip()
    assert "\n" not in summary and "3 sequences" in summary and "80 frames" in summary
    assert (out / "0002.txt").read_text() == ""            # empty sequence -> empty result
    for name, (truth, _det, pz, cal) in scenes.items():
        seq = kitti.read_sequence(out / f"{name}.txt")
        assert seq.layout == "tracking" and seq.has_score and len(seq) > 0
        check_unique_ids(seq)
        b = kitti.to_lidar(seq, cal)
        world = kitti.to_world(b, pz, out / name).xyz if poses else b.xyz
        # 4 cars, score 5, alpha_legit 25: confirmed at the 6th detection, online from there
        assert np.unique(seq.track_id).size == 4
        assert seq.frame.min() == 5 and seq.frame.max() == 39
        for f, xyz in zip(seq.frame, world, strict=False):
            t = truth["xyz" if poses else "lidar"][truth["frame"] == f]
            assert np.min(np.linalg.norm(t[:, :2] - xyz[:2], axis=1)) < 0.3
        np.testing.assert_allclose(seq.bbox2d, np.tile([1, 2, 3, 4.5], (len(seq), 1)))
        assert set(seq.type) == {"Car"}
        assert np.all(seq.score > 25)     # validity score f_t of confirmed tracks


def test_retrospective_output_reports_frames_before_confirmation(tmp_path, capsys):
    det_dir, _ = write_folder(tmp_path, np.random.default_rng(1), names=("0000",), empty=())
    assert main(["track", str(det_dir), str(tmp_path / "o"), "--preset", "casa",
                 "--output", "retrospective", "--association", "greedy"]) == 0
    seq = kitti.read_sequence(tmp_path / "o" / "0000.txt")
    assert seq.frame.min() == 0 and len(seq) == 4 * 40


@pytest.mark.parametrize("writing", [[], ["--box2d", "detection", "--output-rule", "all"]])
def test_track_two_real_casa_sequences(tmp_path, capsys, writing):
    det_dir = tmp_path / "casa"
    det_dir.mkdir()
    for name in ("0012.txt", "0014.txt"):
        shutil.copy(CASA / f"{name}.gz", det_dir / f"{name}.gz")
    out = tmp_path / "out"
    assert main(["track", str(det_dir), str(out), "--preset", "casa", "--tracker", "robmot-code",
                 "--calib", str(CALIB)] + writing) == 0
    assert "2 sequences" in capsys.readouterr().out
    for name in ("0012.txt", "0014.txt"):
        src = kitti.read_sequence(det_dir / f"{name}.gz")
        seq = kitti.read_sequence(out / name)
        cal = kitti.read_calib(CALIB / name)
        assert len(seq) > 100 and seq.layout == "tracking"
        check_unique_ids(seq)
        assert seq.frame.max() <= src.frame.max()
        # report_box=detection: each row is one of that frame's detections; its 2D box is the
        # detection's own, or (robmot-code's default) the detection's 3D box projected
        for i in range(0, len(seq), 97):
            m = src.frame == seq.frame[i]
            d = np.abs(src.xyz_cam[m] - seq.xyz_cam[i]).max(axis=1)
            j = np.argmin(d)
            assert d[j] < 1e-5
            if writing:
                np.testing.assert_allclose(src.bbox2d[m][j], seq.bbox2d[i], atol=1e-6)
            else:
                want = image_boxes_cam(src.xyz_cam[m][j], src.hwl[m][j], src.rotation_y[m][j],
                                       cal.P2, float32=True)
                assert want.touches.all()
                np.testing.assert_array_equal(want.box[0], seq.bbox2d[i])


def test_output_rule_and_projected_boxes(tmp_path, capsys):
    """--output-rule code keeps the rows whose point is 0 < x < 120, |y| < 120 and whose
    projected box touches the image; --box2d projected writes that box; both on any
    variant, and on world-frame tracks (an ego that drives and turns) too."""
    n, rng = 40, np.random.default_rng(4)
    poses = np.tile(np.eye(4), (n, 1, 1))
    th = 0.01 * np.arange(n)
    poses[:, 0, 0], poses[:, 0, 1], poses[:, 1, 0], poses[:, 1, 1] = (
        np.cos(th), -np.sin(th), np.sin(th), np.cos(th))
    poses[:, 0, 3] = 0.6 * np.arange(n)
    # LiDAR frame: ahead (always in view), beside the ego (comes into view), behind it (x < 0
    # at first)
    start = np.array([[15.0, 0.0], [3.0, 9.0], [-12.0, -2.0]])
    f = np.repeat(np.arange(n), 3)
    xy = start[np.tile(np.arange(3), n)] + np.c_[0.5 * f, np.zeros_like(f)]
    xyz = np.c_[xy + rng.normal(0, 0.03, xy.shape), np.full(len(f), -0.9)]
    (tmp_path / "calib").mkdir()
    (tmp_path / "calib" / "0000.txt").write_text(
        "P2: 7.215377e+02 0 6.095593e+02 4.485728e+01 0 7.215377e+02 1.728540e+02 "
        "2.163791e-01 0 0 1 2.745884e-03\nR_rect " + " ".join(map(str, R_RECT))
        + "\nTr_velo_cam " + " ".join(map(str, TR_VELO_CAM)) + "\n")
    (tmp_path / "pose").mkdir()
    (tmp_path / "pose" / "0000.txt").write_text("".join(
        " ".join(f"{v:.17g}" for v in p[:3].ravel()) + "\n" for p in poses))
    cal = kitti.read_calib(tmp_path / "calib" / "0000.txt")
    (tmp_path / "det").mkdir()
    kitti.write_detections(
        tmp_path / "det" / "0000.txt",
        f,
        xyz,
        np.tile([4.2, 1.8, 1.6], (len(f), 1)),
        np.zeros(len(f)),
        np.full(len(f), 5.0),
        bbox2d=np.tile([1, 2, 3, 4.5], (len(f), 1)),
        calib=cal,
    )
    base = ["track", str(tmp_path / "det"), "--preset", "casa", "--calib", str(tmp_path / "calib"),
            "--poses", str(tmp_path / "pose"), "--output", "retrospective"]
    assert main(base[:2] + [str(tmp_path / "all")] + base[2:]) == 0
    assert main(base[:2] + [str(tmp_path / "code")] + base[2:] +
                ["--output-rule", "code", "--box2d", "projected"]) == 0
    a = kitti.read_sequence(tmp_path / "all" / "0000.txt")
    c = kitti.read_sequence(tmp_path / "code" / "0000.txt")
    assert np.unique(a.track_id).size == 3 and len(a) == 3 * n
    proj = image_boxes_cam(a.xyz_cam, a.hwl, a.rotation_y, cal.P2)
    lidar = kitti.cam_to_lidar(a.xyz_cam, a.hwl, a.rotation_y, cal)[0]
    keep = proj.touches & in_lidar_range(lidar)
    assert n < keep.sum() < len(a) - 10 and not np.array_equal(proj.touches, in_lidar_range(lidar))
    np.testing.assert_array_equal(c.frame, a.frame[keep])
    np.testing.assert_array_equal(c.track_id, a.track_id[keep])
    np.testing.assert_allclose(c.xyz_cam, a.xyz_cam[keep], atol=1e-6)
    np.testing.assert_array_equal(c.bbox2d, proj.box[keep])
    np.testing.assert_allclose(a.bbox2d, np.tile([1, 2, 3, 4.5], (len(a), 1)))


def test_writing_options_resolve_per_variant():
    from sim.cli import track

    p = __import__("argparse").ArgumentParser()
    track.add_arguments(p)
    w = track.build_writing(
        p.parse_args(["d", "o", "--preset", "casa", "--tracker", "robmot-code"])
    )
    assert w == track.CODE_WRITING == track.Writing("projected", "code", "bottom")
    w = track.build_writing(p.parse_args(["d", "o", "--preset", "casa", "--tracker", "robmot-code",
                                          "--box2d", "detection", "--track-point", "centre"]))
    assert w == track.Writing("detection", "code", "centre")
    for variant in ("robmot", "robmot-no-dt", "robmot-no-validity"):
        args = p.parse_args(["d", "o", "--preset", "casa", "--tracker", variant])
        assert (
            track.build_writing(args)
            == track.Writing()
            == track.Writing("detection", "all", "centre")
        )
    args = p.parse_args(["d", "o", "--preset", "casa", "--output-rule", "code"])
    assert track.build_writing(args) == track.Writing("detection", "code", "centre")
    # robmot-code's writing is declared once, on its registry entry, as any tracker's is
    from sim.kitti.track import tracker_writing
    from sim.trackers import VARIANT_WRITING, VARIANTS, entry

    assert entry("robmot-code").factory.writing == VARIANT_WRITING["robmot-code"]
    assert tracker_writing("robmot-code") == track.CODE_WRITING
    assert [v for v in VARIANTS if getattr(entry(v).factory, "writing", None)] == ["robmot-code"]
    with pytest.raises(ValueError, match="box2d"):
        track.Writing(box2d="image")


# ----------------------------------------------------------------------------------------
# user errors: exit 2, one line on stderr, no traceback, nothing written

def _err(capsys, argv):
    rc = main(argv)
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


@pytest.fixture
def small(tmp_path):
    det_dir, _ = write_folder(tmp_path, np.random.default_rng(0), names=("0000",), empty=())
    return det_dir, tmp_path / "out"


def test_unknown_preset(small, capsys):
    det, out = small
    err = _err(capsys, ["track", str(det), str(out), "--preset", "nope"])
    assert "unknown preset" in err and "casa" in err and not out.exists()


@pytest.mark.parametrize("setting,words", [("nope=1", "unknown TrackerConfig field"),
                                           ("sigma=abc", "expected a number"),
                                           ("sigma=-1", "sigma"),
                                           ("use_dt_noise=maybe", "true or false"),
                                           ("association=random", "association"),
                                           ("sigma", "FIELD=VALUE")])
def test_bad_set(small, capsys, setting, words):
    det, out = small
    err = _err(capsys, ["track", str(det), str(out), "--preset", "casa", "--set", setting])
    assert words in err and not out.exists()


def test_missing_folders(small, capsys, tmp_path):
    det, out = small
    assert "not found" in _err(
        capsys, ["track", str(tmp_path / "nope"), str(out), "--preset", "casa"]
    )
    assert "calibration folder not found" in _err(
        capsys, ["track", str(det), str(out), "--preset", "casa", "--calib", str(tmp_path / "c")])
    assert "pose" in _err(capsys, ["track", str(det), str(out), "--preset", "casa",
                                   "--poses", str(tmp_path / "p")])
    (tmp_path / "calib").mkdir()
    assert "0000.txt" in _err(capsys, ["track", str(det), str(out), "--preset", "casa",
                                       "--calib", str(tmp_path / "calib")])
    assert not out.exists()
    assert "must differ" in _err(capsys, ["track", str(det), str(det), "--preset", "casa"])


def test_projection_needs_p2(small, capsys, tmp_path):
    det, out = small
    err = _err(
        capsys, ["track", str(det), str(out), "--preset", "casa", "--tracker", "robmot-code"]
    )
    assert "--box2d projected and --output-rule code need P2" in err and not out.exists()
    (tmp_path / "calib").mkdir()
    (tmp_path / "calib" / "0000.txt").write_text(
        "R_rect " + " ".join(map(str, R_RECT)) + "\nTr_velo_cam " + " ".join(map(str, TR_VELO_CAM))
    )
    err = _err(capsys, ["track", str(det), str(out), "--preset", "casa", "--box2d", "projected",
                        "--calib", str(tmp_path / "calib")])
    assert "--box2d projected needs P2" in err and not out.exists()
    assert main(["track", str(det), str(out), "--preset", "casa", "--tracker", "robmot-code",
                 "--box2d", "detection", "--output-rule", "all"]) == 0


def test_malformed_second_file_writes_nothing(small, capsys):
    det, out = small
    good = (det / "0000.txt").read_text().splitlines()
    (det / "0001.txt").write_text(
        "\n".join(good[:5] + [good[5].replace(" Car ", " Car nan ")]) + "\n"
    )
    err = _err(capsys, ["track", str(det), str(out), "--preset", "casa"])
    assert "0001.txt:6:" in err and not out.exists()


def test_detections_without_score(small, capsys):
    det, out = small
    (det / "0000.txt").write_text("0 0 Car 0 0 0 1 2 3 4 1.5 1.6 4 1 2 10 0\n")
    assert "score" in _err(capsys, ["track", str(det), str(out), "--preset", "casa"])


def test_switch_flags_build_the_config():
    from sim.cli import track

    p = __import__("argparse").ArgumentParser()
    track.add_arguments(p)
    args = p.parse_args(["d", "o", "--preset", "pvrcnn", "--tracker", "robmot-code", "--no-dt",
                         "--association", "hungarian", "--set", "sigma=2.5",
                         "--set", "baseline_max_age=7", "--report-coasting"])
    c = track.build_config(args)
    assert (c.sigma, c.alpha_legit, c.use_dt_noise, c.association) == (
        2.5,
        20.0,
        False,
        "hungarian",
    )
    assert (c.validity_score, c.output, c.report_box) == ("code", "retrospective", "detection")
    assert c.baseline_max_age == 7 and c.report_coasting


def test_help_explains_every_switch(capsys):
    with pytest.raises(SystemExit):
        main(["track", "--help"])
    text = capsys.readouterr().out
    for opt in ("--preset", "--calib", "--poses", "--tracker", "--no-dt", "--no-validity",
                "--association", "--validity-score", "--output", "--report-box", "--set",
                "--box2d", "--output-rule", "--track-point"):
        assert opt in text
    assert "authors' code" in text and "paper" in text


def test_bench_argument_errors(capsys):
    # the benchmark itself is never timed in tests; only its argument checks are
    assert "--frames" in _err(capsys, ["bench", "--frames", "0"])
    assert "unknown preset" in _err(capsys, ["bench", "--preset", "nope"])


def test_bench_writes_the_dense_load_that_robmot_track_reads(tmp_path, capsys):
    dense = tmp_path / "dense"
    assert main(["bench", "--write-dense", str(dense), "--frames", "30"]) == 0
    seq = kitti.read_sequence(dense / "0000.txt")
    assert seq.n_frames == 30 and len(seq) == 30 * 55 and seq.has_score
    assert (seq.score[seq.score < 1] <= 0.3).all()         # the 40 low-score boxes a frame
    assert main(["track", str(dense), str(tmp_path / "out"), "--preset", "casa"]) == 0
    assert "tracked 1 sequences, 30 frames, 1650 boxes" in capsys.readouterr().out
    (tmp_path / "file").write_text("x")
    assert "is not a folder" in _err(capsys, ["bench", "--write-dense", str(tmp_path / "file")])
