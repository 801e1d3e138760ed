"""The run folder's tracks layout (sim.run.folder): every live track row with the tracker's
state after KITTI's 18 columns. Re-scoring a run's own tracks with --tracks-from reproduces its
metrics.json exactly for every shipped tracker; a KITTI consumer (TrackEval's Kitti2DBox) sees
exactly the reported rows of before; a plain 18-column file gets exact values for what it
supports and null with the reason for the rest; a malformed state column is one error naming
file, line and column; `robmot view`'s check counts the reported rows."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sim.base.errors import UserError
from sim.cli import main
from sim.run.runner import run_scenario
from sim.run.scenario import load_scenario

TRACKERS = ("robmot", "robmot-no-dt", "robmot-no-validity", "robmot-code", "robmot-std",
            "nearest", "oracle", "oracle-cv", "castrack")
SCENARIOS = (("prolonged_occlusion", "duration=8"), ("ghost_storm", "duration=4"),
             ("parked_drift", "duration=6"), ("distant_objects", "duration=4"))


def cli(argv, capsys):
    rc = main(argv)
    return rc, capsys.readouterr().err


@pytest.mark.parametrize("scenario,duration", SCENARIOS)
@pytest.mark.parametrize("tracker", TRACKERS)
def test_tracks_from_a_runs_own_tracks_reproduces_its_metrics(tmp_path, tracker, scenario,
                                                              duration):
    sc = load_scenario(scenario, [duration])
    first = run_scenario(sc, out_dir=tmp_path / "a", tracker=tracker)
    again = run_scenario(sc, out_dir=tmp_path / "b", tracks_from=tmp_path / "a" / "tracks")
    a, b = first.metrics, again.metrics
    assert again.tracker_name == "external" and "unavailable" not in b
    for k, v in a["summary"].items():          # every value, exactly (floats too)
        assert b["summary"][k] == v, k
    assert b["by_range"] == a["by_range"] and b["raw"] == a["raw"]
    saved = json.loads((tmp_path / "a" / "metrics.json").read_text())
    from sim.metrics.units import for_output  # the file: rates in percent

    assert saved["summary"] == for_output(b)["summary"] and saved["units"] == {"rates": "percent"}
    # the file read back is the tracker's history, field by field
    for t1, t2 in zip(first.tracks, again.tracks, strict=True):
        for f in ("ids", "xyz", "xyz_pred", "lwh", "yaw", "confirmed", "matched", "det_index",
                  "reported"):
            np.testing.assert_array_equal(np.asarray(getattr(t2, f)), np.asarray(getattr(t1, f)),
                                          err_msg=f)
    # re-written from what was read, the file is the same bytes
    assert (tmp_path / "b/tracks/0000.txt").read_bytes() == \
        (tmp_path / "a/tracks/0000.txt").read_bytes()
    # the folder itself works as --tracks-from too, and the stress metrics are real numbers
    if tracker == "nearest" and scenario == "ghost_storm":
        s = a["summary"]
        assert s["ghost_tracks_confirmed"] > 0 and s["ghost_frames_reported"] > 0
        via_folder = run_scenario(sc, tracks_from=tmp_path / "a")
        assert via_folder.metrics["summary"] == a["summary"]


@pytest.fixture(scope="module")
def po_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("po") / "run"
    return run_scenario(load_scenario("prolonged_occlusion", ["duration=8"]), out_dir=out)


def _old_file(result, path):
    """What tracks/0000.txt was before the state layout: the reported rows, 18 columns."""
    from sim.io.kitti import write_tracking

    rep = [t.take(t.reported) for t in result.tracks]
    poses = np.stack([f.ego_pose for f in result.truth])
    cat = np.concatenate
    write_tracking(path, cat([np.full(len(r), i) for i, r in enumerate(rep)]),
                   cat([r.ids for r in rep]), "Car", cat([r.xyz for r in rep]),
                   cat([r.lwh for r in rep]), cat([r.yaw for r in rep]),
                   score=np.nan_to_num(cat([r.certainty for r in rep])), poses=poses)


def test_the_layout_has_every_live_row_and_its_car_rows_are_the_former_file(po_run, tmp_path):
    text = (po_run.out_dir / "tracks/0000.txt").read_text().splitlines()
    rows = [ln.split() for ln in text]
    assert {len(r) for r in rows} == {32}
    assert len(rows) == sum(len(t) for t in po_run.tracks)
    n_rep = sum(int(t.reported.sum()) for t in po_run.tracks)
    car = [r for r in rows if r[2] == "Car"]
    assert len(car) == n_rep and 0 < n_rep < len(rows)
    assert {r[2] for r in rows} == {"Car", "DontCare"}
    assert all(r[18] == ("1" if r[2] == "Car" else "0") for r in rows)
    _old_file(po_run, tmp_path / "old.txt")
    assert (tmp_path / "old.txt").read_text().splitlines() == [" ".join(r[:18]) for r in car]
    # det_index points into the frame's detections in detections/0000.txt order
    det = [ln.split() for ln in (po_run.out_dir / "detections/0000.txt").read_text().splitlines()]
    by_frame = {}
    for d in det:
        by_frame.setdefault(int(d[0]), []).append(d)
    r = next(r for r in rows if r[2] == "Car" and r[21] != "-1")
    d = by_frame[int(r[0])][int(r[21])]
    assert d[13:16] == r[13:16] or np.allclose(np.array(d[13:16], float),
                                               np.array(r[13:16], float), atol=1.0)


def _trackeval_car_rows(path: Path):
    """TrackEval Kitti2DBox's reading of a tracker file: {frame: rows of the car class}
    (its _load_simple_text_file with the tracker-side filters, then the class conversion)."""
    from trackeval.datasets import Kitti2DBox
    from trackeval.datasets._base_dataset import _BaseDataset

    ids = {"car": 1, "van": 2, "truck": 3, "pedestrian": 4, "person": 5, "cyclist": 6,
           "tram": 7, "misc": 8, "dontcare": 9, "car_2": 1}
    read, _ = _BaseDataset._load_simple_text_file(
        str(path), time_col=0, id_col=1, remove_negative_ids=True,
        valid_filter={2: ["car"]}, crowd_ignore_filter=None, convert_filter={2: ids})
    assert Kitti2DBox.get_default_dataset_config()["CLASSES_TO_EVAL"] == ["car", "pedestrian"]
    out = {}
    for t, rows in read.items():
        a = np.asarray(rows, dtype=float)          # every column is read as a number
        car = a[a[:, 2] == ids["car"]]
        # what Kitti2DBox keeps of a tracker row: id, class, 2D box, confidence (column 17)
        out[int(t)] = car[:, [1, 2, 6, 7, 8, 9, 17]].tolist()
    return {t: v for t, v in out.items() if v}


def test_trackeval_reads_exactly_the_reported_rows(po_run, tmp_path):
    _old_file(po_run, tmp_path / "old.txt")
    new = _trackeval_car_rows(po_run.out_dir / "tracks/0000.txt")
    assert new == _trackeval_car_rows(tmp_path / "old.txt")
    assert sum(len(v) for v in new.values()) == sum(int(t.reported.sum()) for t in po_run.tracks)


def test_robmot_eval_reader_accepts_the_layout(po_run):
    from sim.io.kitti import read_sequence

    seq = read_sequence(po_run.out_dir / "tracks/0000.txt")
    assert seq.layout == "tracking" and seq.state is not None
    assert set(seq.type) == {"Car", "DontCare"}
    np.testing.assert_array_equal(seq.state["reported"] == 1, seq.type == "Car")


def test_a_plain_kitti_file_gets_what_it_supports_and_null_with_the_reason(po_run, tmp_path):
    rows = [ln.split() for ln in (po_run.out_dir / "tracks/0000.txt").read_text().splitlines()]
    plain = tmp_path / "0000.txt"
    plain.write_text("".join(" ".join(r[:18]) + "\n" for r in rows if r[2] == "Car"))
    sc = load_scenario("prolonged_occlusion", ["duration=8"])
    r = run_scenario(sc, out_dir=tmp_path / "o", tracks_from=plain)
    m, full = r.metrics, po_run.metrics["summary"]
    gone = m["unavailable"]
    assert set(gone) == {"drift_mean_m", "drift_max_m", "drift_at_reappearance_m",
                         "drift_coverage", "reid_rate", "ghost_tracks_confirmed",
                         "ghost_frames_reported", "legit_never_confirmed",
                         "confirm_latency_frames"}
    assert gone["drift_mean_m"] == ("needs det_index, matched, xyz_pred: the tracks file has no "
                                    "state columns (a plain 18-column KITTI file)")
    s = m["summary"]
    for k in gone:
        assert s[k] is None and all(m["by_range"][b][k] is None for b in m["by_range"])
    for k in ("IDSW", "FP", "FN", "TP", "MT", "ML", "PT", "Frag", "hidden_frames",
              "n_occlusion_episodes"):
        assert s[k] == full[k], k
    for k in ("HOTA", "MOTA", "IDF1", "DetA", "AssA", "MOTP"):   # the boxes at 6 decimals
        assert s[k] == pytest.approx(full[k], abs=1e-6), k
    assert json.loads((tmp_path / "o/metrics.json").read_text())["unavailable"] == gone
    # the folder written from it keeps nan where the file had nothing, so a re-score agrees
    again = run_scenario(sc, tracks_from=tmp_path / "o")
    assert again.metrics["summary"] == s and set(again.metrics["unavailable"]) == set(gone)
    assert "the tracks file's matched column is nan" in again.metrics["unavailable"]["reid_rate"]


class _BoxesOnly:
    name = "boxes-only"
    provides = frozenset({"ids", "xyz", "lwh", "yaw", "reported", "certainty", "confirmed"})

    def __init__(self, config):
        from sim.trackers import make_tracker

        self._inner = make_tracker("nearest", config)

    def step(self, frame, ego_pose):
        return self._inner.step(frame, ego_pose)

    def finalize(self, history):
        return self._inner.finalize(history)


def test_fields_a_tracker_did_not_provide_are_nan_columns_and_stay_unavailable(tmp_path):
    sc = load_scenario("ghost_storm", ["duration=3"])
    first = run_scenario(sc, tracker=_BoxesOnly(sc.tracker_config), out_dir=tmp_path / "a")
    rows = [ln.split() for ln in (tmp_path / "a/tracks/0000.txt").read_text().splitlines()]
    assert {r[20] for r in rows} == {r[21] for r in rows} == {"nan"}   # matched, det_index
    assert {r[19] for r in rows} <= {"0", "1"}                                      # confirmed
    again = run_scenario(sc, tracks_from=tmp_path / "a")
    assert again.metrics["summary"] == first.metrics["summary"]
    assert set(again.metrics["unavailable"]) == set(first.metrics["unavailable"])
    assert again.provided == _BoxesOnly.provides
    # without `reported`, even the standard metrics are unavailable, read back or not
    tracker = _BoxesOnly(sc.tracker_config)
    tracker.provides = _BoxesOnly.provides - {"reported"}
    first = run_scenario(sc, tracker=tracker, out_dir=tmp_path / "c")
    again = run_scenario(sc, tracks_from=tmp_path / "c")
    assert first.metrics["summary"]["HOTA"] is None and "HOTA" in first.metrics["unavailable"]
    assert again.metrics["summary"] == first.metrics["summary"]
    assert again.provided == tracker.provides
    assert "reported column is nan" in again.metrics["unavailable"]["HOTA"]


@pytest.mark.parametrize("col,value,message", [
    (22, "1.5", "column 22 'det_index': expected an integer from -1 to"),
    (22, "999", "column 22 'det_index': expected an integer from -1 to"),
    (21, "2", "column 21 'matched': expected 0 or 1, got 2"),
    (23, "nan", "column 23 'pred_x': nan, though other rows give this field"),
    (19, "0", "column 19 'reported': 0 on a Car row"),
    (26, "abc", "column 'world_x': expected a number, got 'abc'"),
])
def test_a_malformed_state_column_is_one_error_naming_file_line_and_column(
        po_run, tmp_path, capsys, col, value, message):
    lines = (po_run.out_dir / "tracks/0000.txt").read_text().splitlines()
    i = next(i for i, ln in enumerate(lines) if ln.split()[2] == "Car" and ln.split()[21] != "-1")
    tok = lines[i].split()
    tok[col - 1] = value
    lines[i] = " ".join(tok)
    bad = tmp_path / "bad.txt"
    bad.write_text("\n".join(lines) + "\n")
    rc, err = cli(["run", "prolonged_occlusion", "--set", "duration=8", "--quiet", "--out",
                   str(tmp_path / "o"), "--tracks-from", str(bad)], capsys)
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert f"bad.txt:{i + 1}: " in err and message in err, err
    assert not (tmp_path / "o").exists()


def test_view_check_counts_the_reported_rows(po_run, tmp_path):
    import shutil

    from sim.viz.load import load_run

    r = load_run(po_run.out_dir)
    assert sum(int(t.reported.sum()) for t in r.tracks) == \
        sum(int(t.reported.sum()) for t in po_run.tracks)
    copy = tmp_path / "run"
    shutil.copytree(po_run.out_dir, copy)
    lines = (copy / "tracks/0000.txt").read_text().splitlines()
    i = next(i for i, ln in enumerate(lines) if ln.split()[2] == "Car")
    (copy / "tracks/0000.txt").write_text("\n".join(lines[:i] + lines[i + 1:]) + "\n")
    with pytest.raises(UserError, match="reported track boxes, the folder has"):
        load_run(copy)
