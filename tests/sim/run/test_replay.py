"""KITTI replay run folders: files named by the sequence, the real calibration and projected 2D
boxes, the label file as truth, and `robmot track` + `robmot eval` scoring a replay as they
score a real detector's files."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sim.cli import main
from sim.io import vendored
from sim.io.camera import kitti_image_boxes
from sim.io.kitti import load_sequence, read_bytes, read_sequence
from sim.kitti.evaluate import evaluate_folder
from sim.run.runner import run_scenario
from sim.run.scenario import load_scenario

SEQ = "0012"     # 78 frames


@pytest.fixture(autouse=True)
def _own_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


@pytest.fixture(scope="module")
def replay_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay") / "run"
    r = run_scenario(load_scenario("kitti_replay", [f"source.sequence={SEQ}"]), out_dir=out)
    return r, out


def folder_bytes(d: Path) -> dict:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def test_replay_folder_is_named_by_the_sequence_and_truth_is_the_labels(replay_run):
    r, out = replay_run
    assert sorted(folder_bytes(out)) == sorted([f"truth/{SEQ}.txt", f"detections/{SEQ}.txt",
                                                f"detections_meta/{SEQ}.txt", f"tracks/{SEQ}.txt",
                                                "metrics.json", "config.yaml", ".robmot-run"])
    assert (out / f"truth/{SEQ}.txt").read_bytes() == read_bytes(vendored.LABELS / f"{SEQ}.txt.gz")
    assert len(r.truth) == 78


def test_replay_detections_are_in_the_real_camera_frame_with_projected_boxes(replay_run):
    r, out = replay_run
    seq, boxes, calib = load_sequence(out / f"detections/{SEQ}.txt", vendored.CALIB)
    sim = np.concatenate([f.detections.xyz for f in r.sensor])
    np.testing.assert_allclose(boxes.xyz, sim, atol=2e-5)          # 6 decimals, through calib
    lwh = np.concatenate([f.detections.lwh for f in r.sensor])
    yaw = np.concatenate([f.detections.yaw for f in r.sensor])
    np.testing.assert_allclose(seq.bbox2d, kitti_image_boxes(sim, lwh, yaw, calib, (1242, 375)),
                               atol=2e-6)
    assert np.all(seq.bbox2d[:, 2] <= 1241) and np.all(seq.bbox2d[:, 0] >= 0)
    assert np.all(seq.bbox2d[:, 2] >= seq.bbox2d[:, 0])


def test_a_car_projects_where_its_label_box_is():
    lab, boxes, calib = load_sequence(vendored.LABELS / "0001.txt.gz", vendored.CALIB)
    car = np.flatnonzero((lab.type == "Car") & (lab.truncated == 0) & (lab.occluded == 0))[:50]
    got = kitti_image_boxes(boxes.xyz[car], boxes.lwh[car], boxes.yaw[car], calib, (1242, 375))
    # KITTI's own 2D boxes are drawn by hand around the pixels: a few px off the 3D box's hull
    assert np.median(np.abs(got - lab.bbox2d[car])) < 4.0


def test_robmot_track_and_eval_score_a_replay_as_the_run_does(replay_run, tmp_path, capsys):
    r, out = replay_run
    assert main(["track", str(out / "detections"), str(tmp_path / "t"), "--preset", "casa",
                 "--calib", str(vendored.CALIB)]) == 0
    res = evaluate_folder(tmp_path / "t", split=SEQ)
    from sim.metrics.units import for_output

    saved = json.loads((out / "metrics.json").read_text())
    inrun = saved["kitti"]                      # the file: rates in percent, counts as counts
    assert inrun["sequence"] == SEQ and inrun == for_output(r.metrics)["kitti"]
    assert saved["units"] == {"rates": "percent"}
    for k in ("HOTA", "MOTA"):
        assert 100 * res.combined.summary[k] == pytest.approx(inrun[k], abs=1e-7), k
    for k in ("IDSW", "MT", "FP", "FN"):
        assert res.combined.summary[k] == inrun[k], k
    # robmot-code on the replay: the authors' rows (projected boxes, its output rule) score too
    assert main(["track", str(out / "detections"), str(tmp_path / "c"), "--preset", "casa",
                 "--tracker", "robmot-code", "--calib", str(vendored.CALIB), "--eval", SEQ]) == 0
    assert "combined" in capsys.readouterr().out


def test_replay_is_byte_identical_per_seed_and_differs_across_seeds(replay_run, tmp_path):
    _, out = replay_run
    s = load_scenario("kitti_replay", [f"source.sequence={SEQ}"])
    run_scenario(s, out_dir=tmp_path / "again")
    assert folder_bytes(tmp_path / "again") == folder_bytes(out)
    run_scenario(s.with_overrides(["seed=1"]), out_dir=tmp_path / "other")
    assert (tmp_path / "other" / f"detections/{SEQ}.txt").read_bytes() != \
        (out / f"detections/{SEQ}.txt").read_bytes()


def test_replay_truth_reads_as_kitti_labels(replay_run):
    _, out = replay_run
    seq = read_sequence(out / f"truth/{SEQ}.txt")
    assert seq.layout == "tracking" and "DontCare" in set(seq.type)


def test_tracks_from_is_refused_for_a_replay(tmp_path, capsys):
    assert main(["run", "kitti_replay", "--out", str(tmp_path / "x"), "--set",
                 f"source.sequence={SEQ}", "--tracks-from", str(tmp_path)]) == 2
    assert "robmot eval" in capsys.readouterr().err and not (tmp_path / "x").exists()
