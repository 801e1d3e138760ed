"""`robmot eval`: the official KITTI evaluation through TrackEval's Kitti2DBox, on the vendored
labels; hand-computed CLEAR / Identity counts on a micro scene; equality with TrackEval's own
evaluator; the testbed measures (range bins, latency, id kept after a gap); bad input."""
from __future__ import annotations

import gzip
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from sim.base.errors import UserError
from sim.cli import main
from sim.io import vendored
from sim.kitti.evaluate import KittiEvaluation, MissingSequenceWarning, evaluate_folder
from sim.kitti.splits import SPLITS, TRAIN_MINUS_VAL, VAL

SMALL = "0012,0014,0016"          # three short val sequences (393 frames)


def _gunzip_folder(src: Path, dst: Path, names=None) -> Path:
    dst.mkdir(parents=True, exist_ok=True)
    for p in sorted(src.glob("*.txt.gz")):
        name = p.name[:-3]
        if names is None or name[:4] in names:
            (dst / name).write_bytes(gzip.decompress(p.read_bytes()))
    return dst


# ----------------------------------------------------------------------------------------
# splits

def test_splits_are_the_published_ones():
    assert VAL == ("0001", "0006", "0008", "0010", "0012", "0013", "0014", "0015", "0016",
                   "0018", "0019")
    assert len(TRAIN_MINUS_VAL) == 10 and not set(VAL) & set(TRAIN_MINUS_VAL)
    assert sorted(VAL + TRAIN_MINUS_VAL) == list(SPLITS["training"])


# ----------------------------------------------------------------------------------------
# the labels as tracks score perfectly

def test_labels_given_as_tracks_score_one_exactly(tmp_path):
    tracks = _gunzip_folder(vendored.LABELS, tmp_path / "tracks")
    r = evaluate_folder(tracks, split="val")
    c = r.combined.summary
    assert c["HOTA"] == 1.0 and c["MOTA"] == 1.0 and c["IDF1"] == 1.0
    assert c["IDSW"] == c["FP"] == c["FN"] == 0 and c["TP"] == 8379
    for b in r.combined.by_range.values():
        assert b["MOTA"] == 1.0 and b["FP"] == b["FN"] == 0
    assert r.combined.measures["confirm_latency_frames"] == 0.0
    assert r.combined.measures["label_tracks_never_reported"] == 0
    assert r.combined.measures["id_kept_after_gap"] == 1.0


# ----------------------------------------------------------------------------------------
# a hand-made scene with hand-computed counts

# label boxes: frame, id, 2D box, camera z (range) and x; all Car, fully visible, 50+ px tall
_CARS = {0: ([100, 150, 200, 250], 10.0, -3.0),     # A, 0-30 m
         1: ([400, 150, 450, 220], 40.0, 0.0),      # B, 30-50 m
         2: ([700, 150, 730, 200], 60.0, 3.0),      # C, 50+ m, never tracked
         3: ([900, 150, 1000, 250], 20.0, 6.0)}     # D, 0-30 m, seen at frames 0-1 and 13-14


def _line(frame, tid, box, z, x):
    x1, y1, x2, y2 = box
    return (f"{frame} {tid} Car 0 0 0.0 {x1} {y1} {x2} {y2} 1.5 1.6 4.0 {x} 1.5 {z} 0.0")


def _micro(tmp_path) -> tuple[Path, Path, Path]:
    labels, tracks, calib = (tmp_path / d for d in ("labels", "tracks", "calib"))
    for d in (labels, tracks, calib):
        d.mkdir()
    shutil.copy(vendored.CALIB / "0000.txt", calib / "0000.txt")
    lab, trk = [], []
    for f in range(15):
        for gid, (box, z, x) in _CARS.items():
            if (gid < 3 and f < 5) or (gid == 3 and f in (0, 1, 13, 14)):
                lab.append(_line(f, gid, box, z, x))
        if f < 5:                                  # A -> 10, B -> 11; swapped at frame 2
            a, b = (11, 10) if f == 2 else (10, 11)
            trk.append(_line(f, a, *_CARS[0]))
            trk.append(_line(f, b, *_CARS[1]))
        if f in (0, 1, 13, 14):                    # D -> 20, then 21 after its gap
            trk.append(_line(f, 20 if f < 2 else 21, *_CARS[3]))
    (labels / "0000.txt").write_text("\n".join(lab) + "\n")
    (tracks / "0000.txt").write_text("\n".join(trk) + "\n")
    return labels, tracks, calib


def test_hand_computed_counts_on_a_micro_scene(tmp_path):
    labels, tracks, calib = _micro(tmp_path)
    r = evaluate_folder(tracks, labels, "0000", calib)
    c = r.combined.summary
    # truth boxes: A, B, C x 5 frames + D x 4 = 19; C never tracked
    assert (c["TP"], c["FN"], c["FP"]) == (14, 5, 0)
    # IDSW: A and B switch at frame 2 and back at frame 3 (4), D 20 -> 21 after its gap (1)
    assert c["IDSW"] == 5
    assert c["MOTA"] == pytest.approx(1 - (5 + 0 + 5) / 19)
    # IDF1: best one-to-one A-10 (4 frames), B-11 (4), D-20 (2): IDTP 10, IDFN 9, IDFP 4
    assert c["IDF1"] == pytest.approx(2 * 10 / (2 * 10 + 9 + 4))
    assert (c["MT"], c["PT"], c["ML"]) == (3, 0, 1)
    # range bins: A and D in 0-30 (9 boxes, IDSW 2 + 1), B in 30-50, C in 50+
    b = r.combined.by_range
    assert (b["0-30"]["TP"], b["0-30"]["FN"], b["0-30"]["FP"], b["0-30"]["IDSW"]) == (9, 0, 0, 3)
    assert b["0-30"]["MOTA"] == pytest.approx(1 - 3 / 9)
    assert (b["30-50"]["TP"], b["30-50"]["IDSW"], b["30-50"]["FP"]) == (5, 2, 0)
    assert b["30-50"]["MOTA"] == pytest.approx(0.6)
    assert (b["50-inf"]["TP"], b["50-inf"]["FN"], b["50-inf"]["FP"]) == (0, 5, 0)
    assert b["50-inf"]["MOTA"] == 0.0
    m = r.combined.measures
    assert m["label_tracks"] == 4 and m["label_tracks_never_reported"] == 1
    assert m["confirm_latency_frames"] == 0.0
    # D's 11-frame gap: matched on both sides, under another id
    assert (m["gap_episodes"], m["gap_episodes_matched"], m["id_kept_after_gap"]) == (1, 1, 0.0)


def test_latency_counts_frames_to_the_first_reported_frame(tmp_path):
    labels, tracks, calib = _micro(tmp_path)
    rows = [r for r in (tracks / "0000.txt").read_text().splitlines()
            if not (r.split()[1] == "10" and int(r.split()[0]) < 3)]   # A reported from frame 3
    (tracks / "0000.txt").write_text("\n".join(rows) + "\n")
    m = evaluate_folder(tracks, labels, "0000", calib).combined.measures
    # A: first seen 0, first matched at frame 2 (by track 11, the swap): 2; B 0; D 0
    assert m["confirm_latency_frames"] == pytest.approx(2 / 3)


# ----------------------------------------------------------------------------------------
# the same numbers as TrackEval's own evaluator on the same folders

def test_equal_to_trackeval_evaluator_called_directly(tmp_path):
    import trackeval

    seqs = SMALL.split(",")
    gt = tmp_path / "gt"
    _gunzip_folder(vendored.LABELS, gt / "label_02", seqs)
    ev = KittiEvaluation(split=SMALL)
    with open(gt / "evaluate_tracking.seqmap.val", "w") as fh:
        for s in seqs:
            fh.write(f"{s} empty 000000 {ev.n_frames[s]:06d}\n")
    trk = tmp_path / "trackers" / "cpp" / "data"
    _gunzip_folder(vendored.reference("authors-cpp", "second"), trk, seqs)
    ours = ev.evaluate(trk)
    ev.close()
    evaluator = trackeval.Evaluator({"USE_PARALLEL": False, "PRINT_RESULTS": False,
                                     "PRINT_CONFIG": False, "TIME_PROGRESS": False,
                                     "OUTPUT_SUMMARY": False, "OUTPUT_DETAILED": False,
                                     "PLOT_CURVES": False})
    dataset = trackeval.datasets.Kitti2DBox({"GT_FOLDER": str(gt),
                                             "TRACKERS_FOLDER": str(tmp_path / "trackers"),
                                             "SPLIT_TO_EVAL": "val", "CLASSES_TO_EVAL": ["car"],
                                             "PRINT_CONFIG": False})
    metrics = [trackeval.metrics.HOTA(), trackeval.metrics.CLEAR({"PRINT_CONFIG": False}),
               trackeval.metrics.Identity({"PRINT_CONFIG": False})]
    res, _ = evaluator.evaluate([dataset], metrics)
    theirs = res["Kitti2DBox"]["cpp"]
    for name, scores in list(ours.sequences.items()) + [("COMBINED_SEQ", ours.combined)]:
        t = theirs[name]["car"]
        s = scores.summary
        assert s["HOTA"] == pytest.approx(np.mean(t["HOTA"]["HOTA"]), abs=1e-12)
        assert s["AssA"] == pytest.approx(np.mean(t["HOTA"]["AssA"]), abs=1e-12)
        assert s["MOTA"] == pytest.approx(t["CLEAR"]["MOTA"], abs=1e-12)
        assert s["IDF1"] == pytest.approx(t["Identity"]["IDF1"], abs=1e-12)
        assert (s["IDSW"], s["FP"], s["FN"], s["MT"]) == (
            t["CLEAR"]["IDSW"], t["CLEAR"]["CLR_FP"], t["CLEAR"]["CLR_FN"], t["CLEAR"]["MT"])


def test_authors_cpp_reference_scores_as_published():
    """The reference README's figures: TrackEval Kitti2DBox on val (CasA without 0019)."""
    expect = {"casa": 81.67, "pointrcnn": 77.77, "pvrcnn": 77.79, "second": 77.58}
    with KittiEvaluation(split="val") as ev:
        for det, hota in expect.items():
            seqs = [s for s in VAL if not (det == "casa" and s == "0019")]
            r = ev.evaluate(vendored.reference("authors-cpp", det), seqs, by_range=False)
            assert round(100 * r.combined.summary["HOTA"], 2) == hota, det


def test_range_bins_partition_the_label_boxes():
    r = evaluate_folder(vendored.reference("castrack-online", "pvrcnn"), split=SMALL)
    c, bins = r.combined.summary, r.combined.by_range.values()
    assert sum(b["TP"] + b["FN"] for b in bins) == c["TP"] + c["FN"]
    assert sum(b["TP"] for b in bins) == pytest.approx(c["TP"], rel=0.01)


# ----------------------------------------------------------------------------------------
# missing sequences, bad input, the CLI

def test_missing_sequence_is_all_misses_and_named(tmp_path):
    tracks = _gunzip_folder(vendored.reference("castrack-online", "pvrcnn"), tmp_path / "t",
                            ["0012", "0014"])
    with pytest.warns(MissingSequenceWarning, match="0016"):
        r = evaluate_folder(tracks, split=SMALL, by_range=False)
    assert r.missing == ("0016",)
    s = r.sequences["0016"].summary
    assert s["TP"] == s["FP"] == 0 and s["FN"] > 0 and s["MOTA"] == 0.0


def _tracks_with(tmp_path, text: str, name="0012.txt") -> Path:
    d = tmp_path / "bad"
    d.mkdir(exist_ok=True)
    (d / name).write_text(text)
    return d


GOOD = "0 1 Car 0 0 -1.8 296.7 168.5 462.8 293.8 1.9 1.8 4.2 -4.4 1.8 13.2 -2.1 0.5"


@pytest.mark.parametrize(
    "text,name,words",
    [
        (
            GOOD + "\n" + GOOD.replace("0 1 Car", "78 1 Car", 1) + "\n",
            "0012.txt",
            r"0012\.txt:2: frame 78 is past the end of sequence 0012 \(78 frames",
        ),
        (
            GOOD + "\n" + GOOD + "\n",
            "0012.txt",
            r"0012\.txt:2: track id 1 appears twice in frame 0",
        ),
        (GOOD.replace("0 1 Car", "0 -1 Car", 1) + "\n", "0012.txt", r"0012\.txt:1: track id -1"),
        (
            " ".join(GOOD.split()[:12]) + "\n",
            "0012.txt",
            r"0012\.txt:1: expected 17 or 18 \(tracking layout\) columns",
        ),
        (GOOD + "\n", "0042.txt", r"0042\.txt: sequence 0042 has no labels"),
        (
            "0 Car -1 -1 -1.8 296.7 168.5 462.8 293.8 1.9 1.8 4.2 -4.4 1.8 13.2 -2.1 0.5\n",
            "0012.txt",
            r"0012\.txt:1: expected KITTI tracking results",
        ),
    ],
)
def test_bad_tracks_files_name_file_and_line(tmp_path, text, name, words):
    d = _tracks_with(tmp_path, text, name)
    with pytest.raises(UserError, match=words):
        evaluate_folder(d, split=SMALL, by_range=False)


def test_cli_errors_are_one_line_exit_2(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["eval", str(tmp_path / "empty")]) == 2
    assert "no sequence files NNNN.txt" in capsys.readouterr().err
    assert main(["eval", str(tmp_path / "nowhere")]) == 2
    assert "tracks folder not found" in capsys.readouterr().err
    d = _tracks_with(tmp_path, GOOD + "\n")
    assert main(["eval", str(d), "--split", "test"]) == 2
    assert "--split 'test': expected val, train-minus-val, training" in capsys.readouterr().err
    assert main(["eval", str(d), "--split", "0001,0099"]) == 2
    assert "sequence(s) 0099 have no labels" in capsys.readouterr().err


def test_cli_table_json_and_warning(tmp_path, capsys):
    tracks = _gunzip_folder(vendored.reference("castrack-online", "pvrcnn"), tmp_path / "t",
                            ["0012", "0014"])
    assert main(["eval", str(tracks), "--split", SMALL, "--json"]) == 0
    out = capsys.readouterr()
    assert "warning:" in out.err and "0016" in out.err
    obj = json.loads(out.out)
    # issue 26, case 27: a missing sequence is not scored by default, and said so
    assert set(obj["sequences"]) == {"0012", "0014"} and obj["missing"] == ["0016"]
    assert obj["split"] == ["0012", "0014", "0016"] and obj["missing_scored_as"] == "not scored"
    # rates in percent, as the table prints them, and said so; counts stay counts
    assert obj["units"] == {"rates": "percent"}
    assert 1 < obj["combined"]["HOTA"] < 100 and isinstance(obj["combined"]["IDSW"], int)
    assert 1 < obj["sequences"]["0012"]["MOTA"] <= 100
    assert set(obj["combined"]["by_range"]) == {"0-30", "30-50", "50-inf"}
    assert main(["eval", str(tracks), "--split", "0012,0014"]) == 0
    text = capsys.readouterr().out
    assert "combined" in text and "HOTA" in text and "MOTA by range" in text


def test_track_then_eval(tmp_path, capsys):
    det = tmp_path / "det"
    det.mkdir()
    for s in ("0012", "0014"):
        shutil.copy(vendored.detections("pvrcnn") / f"{s}.txt.gz", det)
    assert main(["track", str(det), str(tmp_path / "out"), "--preset", "pvrcnn", "--calib",
                 str(vendored.CALIB), "--eval", "0012,0014"]) == 0
    out = capsys.readouterr().out
    assert "tracked 2 sequences" in out and "combined" in out and "Kitti2DBox" in out
    assert main(["track", str(det), str(tmp_path / "out2"), "--preset", "pvrcnn",
                 "--eval", "nonsense"]) == 2
    assert not (tmp_path / "out2").exists()           # checked before tracking
