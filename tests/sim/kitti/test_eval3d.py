"""The KITTI 3D MOT evaluation (sim.kitti.eval3d, `robmot eval --similarity 3d`) against
AB3DMOT's own evaluation code: tests/sim/data/ab3dmot_eval3d.json holds what AB3DMOT's
scripts/KITTI/evaluate.py printed on the vendored outputs (commit and command inside; made by
tests/sim/data/ab3dmot_eval3d.py)."""
from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np
import pytest

from sim.io import vendored
from sim.kitti import eval3d

ROOT = Path(__file__).resolve().parents[3]
FIXTURE = json.loads((Path(__file__).parents[1] / "data" / "ab3dmot_eval3d.json").read_text())
RATES = ("sAMOTA", "AMOTA", "AMOTP", "MOTA", "MOTP", "MT", "ML")
COUNTS = ("IDSW", "Frag", "FP", "FN", "TP", "recall_points")


def _box(h=1.5, w=1.6, ln=4.0, x=0.0, y=1.5, z=20.0, ry=0.0):
    return [h, w, ln, x, y, z, ry]


def test_iou3d_is_ab3dmots_on_its_pairs():
    pairs = FIXTURE["iou_pairs"]
    a = np.array([p["a"] for p in pairs])
    b = np.array([p["b"] for p in pairs])
    ref = np.array([p["iou3d"] for p in pairs])
    ours = np.array([eval3d.iou3d(x, y)[0, 0] for x, y in zip(a, b, strict=False)])
    assert (ref > 0.3).sum() >= 20 and (ref == 0).sum() >= 3     # the pairs cover both
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-9)
    # the matrix form gives the same values
    np.testing.assert_allclose(np.diag(eval3d.iou3d(a, b)), ours, rtol=0, atol=1e-12)


def test_iou3d_geometry():
    iou = lambda a, b: float(eval3d.iou3d(np.array(a), np.array(b))[0, 0])  # noqa: E731
    assert iou(_box(), _box()) == pytest.approx(1.0)
    # half the length along the heading: 1/3 (intersection 1/2 of each, union 3/2)
    assert iou(_box(), _box(x=2.0)) == pytest.approx(1 / 3)
    # rotation_y = 0 points along camera x; a box turned by pi is the same box
    assert iou(_box(), _box(ry=math.pi)) == pytest.approx(1.0)
    # half the height (y is the bottom, pointing down): 1/3 again
    assert iou(_box(), _box(y=1.5 - 0.75)) == pytest.approx(1 / 3)
    assert iou(_box(), _box(y=1.5 - 1.5)) == 0.0          # touching in height
    assert iou(_box(), _box(z=30.0)) == 0.0
    # a square footprint turned by 45 degrees inside its circumscribed square: the octagon
    s = _box(w=2.0, ln=2.0)
    octagon = 8 * (math.sqrt(2) - 1)                       # area of the square ∩ its 45° turn
    assert iou(s, _box(w=2.0, ln=2.0, ry=math.pi / 4)) == pytest.approx(octagon / (8 - octagon))


def _prepared(folder, seqs):
    from sim.io.kitti import read_sequence
    from sim.kitti.splits import label_sequences

    labels = label_sequences(vendored.LABELS)
    out = []
    for s in seqs:
        lab = read_sequence(labels[s])
        f = Path(folder) / f"{s}.txt.gz"
        f = f if f.exists() else Path(folder) / f"{s}.txt"
        out.append(eval3d.prepare_sequence(s, lab, read_sequence(f, check_sizes=False),
                                           lab.n_frames))
    return out


def _check_case(case: dict, folder) -> None:
    seqs = _prepared(folder, case["sequences"])
    data = eval3d._combine(seqs)
    for t, ref in case["thresholds"].items():
        # the sweep, pass by pass (AB3DMOT prints each at 4 decimals)
        passes = eval3d._Passes(data, float(t))
        first, scores = passes.run(eval3d._FIRST_PASS_THRESHOLD)
        thresholds, recalls = eval3d._thresholds(scores.tolist(), first["TP"] + first["FN"])
        assert len(thresholds) == len(ref["sweep"])
        for thr, rec, line in zip(thresholds, recalls, ref["sweep"], strict=False):
            c = passes.run(thr, rec)[0]
            assert thr == pytest.approx(line[0], abs=1e-6) and rec == pytest.approx(line[1])
            got = [c["sMOTA"], c["MOTA"], c["MOTP"], c["IDSW"], c["Frag"], c["TP"], c["FP"],
                   c["FN"]]
            np.testing.assert_allclose(got, line[2:], rtol=0, atol=5.1e-5, err_msg=f"{t} {thr}")
        # the summary, through the public entry point
        ours = eval3d.ab3dmot_scores(seqs, float(t), data)
        for k in RATES:
            assert ours[k] == pytest.approx(ref[k], abs=5.1e-5), (t, k)
            assert abs(100 * ours[k] - 100 * ref[k]) <= 0.01, (t, k)
        for k in COUNTS:
            assert ours[k] == ref[k], (t, k)


def test_reproduces_ab3dmots_evaluation_of_its_pointrcnn_output():
    case = FIXTURE["cases"]["ab3dmot_pointrcnn"]
    _check_case(case, ROOT / case["tracks"])


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in FIXTURE["cases"] if n != "ab3dmot_pointrcnn"])
def test_reproduces_ab3dmots_evaluation(name, tmp_path):
    case = FIXTURE["cases"][name]
    if case["tracks"] is not None:
        folder = ROOT / case["tracks"]
    else:                                    # `robmot track` output, made again here
        from sim.cli import main

        folder = tmp_path / "tracks"
        assert main(case["made_by"].replace("OUT", str(folder)).split()[1:]) == 0
    _check_case(case, folder)


def test_perfect_tracks_score_100(tmp_path):
    """The labels' own Car rows as tracks: every figure perfect, at every threshold."""
    seqs = ("0006", "0014")
    for s in seqs:
        text = (vendored.LABELS / f"{s}.txt.gz").read_bytes()
        rows = [line for line in gzip.decompress(text).decode().splitlines()
                if line.split()[2] == "Car"]
        (tmp_path / f"{s}.txt").write_text("\n".join(r + " 1.0" for r in rows) + "\n")
    res = eval3d.evaluate_folder_3d(tmp_path, split=",".join(seqs))
    for r in res.by_threshold.values():
        assert r["sAMOTA"] == 1.0 and r["MOTA"] == 1.0 and r["AMOTP"] == pytest.approx(1.0)
        assert r["IDSW"] == r["FP"] == r["FN"] == 0
        assert r["AMOTA"] == pytest.approx(1.0)
    assert res.hota["HOTA"] == pytest.approx(1.0)
    assert res.hota["HOTA(0.7)"] == pytest.approx(1.0)


@pytest.mark.slow
def test_hota_path_gives_trackevals_2d_hota_on_2d_iou():
    """The 3D HOTA is TrackEval's HOTA on data this module builds: with 2D box IoU as the
    similarity the same data give `robmot eval`'s (TrackEval Kitti2DBox's) HOTA."""
    from trackeval.datasets._base_dataset import _BaseDataset

    from sim.kitti.evaluate import evaluate_folder
    from sim.kitti.splits import VAL

    folder = vendored.reference("ab3dmot", "pointrcnn")
    seqs = _prepared(folder, VAL)
    for s in seqs:
        s.raw["similarity_scores"] = [
            _BaseDataset._calculate_box_ious(g, t, box_format="x0y0x1y1")
            for g, t in zip(s.raw["gt_dets"], s.raw["tracker_dets"], strict=False)]
    ours = eval3d.hota_scores(seqs)
    ref = evaluate_folder(folder, split="val", by_range=False).combined.summary
    for k in ("HOTA", "DetA", "AssA", "LocA"):
        assert ours[k] == pytest.approx(ref[k], abs=1e-12), k


def test_cli_json_and_table(tmp_path, capsys):
    from sim.cli import main

    folder = str(vendored.reference("ab3dmot", "pointrcnn"))
    assert main(["eval", folder, "--similarity", "3d", "--split", "0006,0014", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "combined" not in out and out["split"] == ["0006", "0014"]
    three = out["3d"]
    assert set(three["thresholds"]) == {"0.25", "0.5", "0.7"}
    r = three["thresholds"]["0.5"]
    # rates in percent as in the table (AB3DMOT's MT and ML: shares of the tracks), said so
    assert out["units"] == {"rates": "percent"} and "units" not in three
    assert 1 < r["sAMOTA"] <= 100 and 1 < r["AMOTP"] <= 100 and r["TP"] > 0
    assert 0 <= r["MT"] <= 100 and isinstance(r["IDSW"], int)
    assert 1 < three["HOTA"] <= 100 and 1 < three["HOTA(0.25)"] <= 100
    assert main(["eval", folder, "--similarity", "3d", "--split", "0006,0014"]) == 0
    text = capsys.readouterr().out
    assert "sAMOTA" in text and "HOTA on 3D IoU" in text
    assert f"{r['sAMOTA']:.2f}" in text


def test_cli_refuses_tracks_without_3d_boxes(capsys):
    from sim.cli import main

    folder = str(vendored.reference("authors-cpp", "casa"))
    assert main(["eval", folder, "--similarity", "3d"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "0001.txt.gz:1: no 3D box" in err[0]


def test_cli_refuses_repeated_ids(tmp_path, capsys):
    from sim.cli import main

    row = "0 7 Car 0 0 0 100 100 200 200 1.5 1.6 4.0 1.0 1.5 20.0 0.0 1.0"
    (tmp_path / "0006.txt").write_text(row + "\n" + row + "\n")
    assert main(["eval", str(tmp_path), "--similarity", "3d"]) == 2
    err = capsys.readouterr().err
    assert "0006.txt:2: track id 7 appears twice in frame 0" in err
