"""sim.experiments.assa_gap (and the life of a track it reads, sim.fit.life): the label-box life
(match, gate, track, report) on detections made from
the labels themselves, the statistics' building blocks, the AssA proxy and its swap, and the
prototype profile fields detection.score_coupling / score_from_margin (absent = 0 = the draws
as before)."""
from __future__ import annotations

import gzip
from dataclasses import replace

import numpy as np
import pytest

from sim.base.paths import REPO_ROOT
from sim.experiments import assa_gap as ag
from sim.fit import life as fl
from sim.io import vendored

SEQ = "0012"            # 78 val frames, a few cars
VEHICLES = ("Car", "Van", "Truck", "Tram")


@pytest.fixture(autouse=True)
def _own_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def _label_detections(folder, drop=None, score: float = 10.0, seq: str = SEQ):
    """The sequence's vehicle labels written as a detector's file (frame type trunc occ alpha
    bbox hwl xyz ry score); `drop(frame, track_id)` removes boxes."""
    folder.mkdir(parents=True, exist_ok=True)
    lines = []
    with gzip.open(vendored.LABELS / f"{seq}.txt.gz", "rt") as fh:
        for line in fh:
            p = line.split()
            if p[2] not in VEHICLES or (drop and drop(int(p[0]), int(p[1]))):
                continue
            lines.append(" ".join([p[0], p[2], "0", "0", *p[5:17], f"{score}"]))
    (folder / f"{seq}.txt").write_text("\n".join(lines) + "\n")
    return folder


def test_perfect_detections_are_matched_exactly_and_reported_once_confirmed(tmp_path):
    cfg = fl.tracker_config("casa")
    lf = fl.life(_label_detections(tmp_path / "det"), "casa", [SEQ], config=cfg)
    car = lf.car
    assert car.sum() > 100 and np.all(lf.det[car] >= 0)
    assert np.allclose(lf.err[car], 0, atol=1e-3) and np.allclose(lf.iou[car], 1, atol=1e-3)
    s = ag.summarise(lf, cfg)
    assert sum(s["outcome"].values()) == pytest.approx(1.0)
    assert s["outcome"]["missed"] == 0 and s["outcome"]["gated"] == 0
    # a score of 10 confirms on the third frame (f = 10, 20, 30 > α_legit = 25): two frames
    # unconfirmed per track
    assert s["confirm_latency_mean"] == pytest.approx(2.0)
    assert s["rebirths"] == 0 and s["reported_id_switches"] == 0
    assert s["tracks_per_label_track"] == pytest.approx(1.0)
    assert s["miss_rate"] == 0 and s["interior_miss_runs"] == 0
    assert s["tp_score_below_alpha_conf"] == 0
    assert s["err_diff_rms"] == pytest.approx(0, abs=1e-3)
    assert 0.8 < s["assa_proxy"] <= 1.0
    # every track starts on its label's first box, and most are reported nearly whole
    assert s["first_track_born_before_label"] == 0
    assert s["label_tracks_over_90pct_reported"] >= 0.5 * s["label_tracks"]
    assert s["unreported_before_first_report"] == pytest.approx(s["outcome"]["unconfirmed"])
    # the swap of an arm with itself is the arm's own proxy
    sw = ag.swapped_iou(lf, lf)
    for a, v in s["assa_proxy_by_alpha"].items():
        assert sw["sim_tracking_real_iou"][a] == pytest.approx(v)


def test_a_miss_run_is_counted_and_a_long_one_rebirths_the_track(tmp_path):
    cfg = fl.tracker_config("casa")
    full = fl.life(_label_detections(tmp_path / "full"), "casa", [SEQ], config=cfg)
    rows = fl.tracks_of(full, full.car)
    longest = max(rows, key=len)
    tid = int(full.label[longest[0]])
    f0 = int(full.frame[longest[len(longest) // 2]])
    gap = range(f0, f0 + 30)          # long enough for the cache to drop the track
    lf = fl.life(_label_detections(tmp_path / "gap", drop=lambda f, t: t == tid and f in gap),
                 "casa", [SEQ], config=cfg)
    s = ag.summarise(lf, cfg)
    assert s["interior_miss_runs"] == 1 and s["miss_run_share"][-1] == 1.0
    assert s["p_miss_after_miss"] == pytest.approx(29 / 30)
    assert s["rebirths"] == 1 and s["rebirth_causes"]["deleted"] == 1
    assert s["tracks_per_label_track"] > 1.0
    assert s["assa_proxy"] < ag.summarise(full, cfg)["assa_proxy"]


def test_building_blocks():
    a = np.array([[0, 0, 10, 10], [0, 0, 10, 10]], float)
    b = np.array([[0, 0, 10, 10], [5, 0, 15, 10]], float)
    assert fl.box_iou(a, b) == pytest.approx([1.0, 1 / 3])
    z = ag.normal_scores(np.array([1.0, 2.0, 3.0, np.nan, 5.0, 6.0]),
                         np.array([5.0, 5.0, 5.0, 5.0, 50.0, 50.0]))
    assert np.isnan(z[3]) and z[0] < z[1] < z[2] and z[1] == pytest.approx(0.0)
    assert z[4] < 0 < z[5]                       # ranked within its own range bin
    frame = np.arange(200)
    x = np.cumsum(np.random.default_rng(0).standard_normal(200))
    tracks = [np.arange(200)]
    assert ag.lag_corr(tracks, x, frame, 1) > 0.8
    assert ag.lag_corr(tracks, np.random.default_rng(1).standard_normal(200), frame, 1) < 0.3


def test_score_coupling_defaults_to_zero_and_round_trips(tmp_path):
    import yaml

    from sim.base.errors import UserError
    from sim.sensor.fitted import dump_profile, profile_from_dict, read_profile

    path = REPO_ROOT / "data" / "profiles" / "casa.yaml"
    prof = read_profile(path)
    assert prof.detection.score_coupling == 0.0
    assert "score_coupling" not in dump_profile(prof)      # files stay as they were
    c = ag.with_coupling(path, 0.7, tmp_path / "c.yaml")
    back = read_profile(c)
    assert back.detection.score_coupling == 0.7
    assert replace(back, path="") == replace(prof, detection=replace(prof.detection,
                                                                     score_coupling=0.7), path="")
    d = yaml.safe_load(c.read_text())
    d["detection"]["score_coupling"] = 1.5
    with pytest.raises(UserError, match="score_coupling"):
        profile_from_dict(d, "x.yaml")
    assert prof.detection.score_from_margin == 0.0
    assert "score_from_margin" not in dump_profile(prof)
    m = read_profile(ag.with_coupling(path, 0.5, tmp_path / "m.yaml", "score_from_margin"))
    assert m.detection.score_from_margin == 0.5 and m.detection.score_coupling == 0.0
    d = yaml.safe_load((tmp_path / "m.yaml").read_text())
    d["detection"]["score_from_margin"] = -0.1
    with pytest.raises(UserError, match="score_from_margin"):
        profile_from_dict(d, "x.yaml")


@pytest.mark.slow
def test_coupling_lowers_the_scores_next_to_a_miss(tmp_path):
    from sim.experiments.sim_to_real import replay_folder

    path = REPO_ROOT / "data" / "profiles" / "pointrcnn.yaml"
    seqs = ["0012", "0014", "0015"]
    got = {}
    for field, c in (("score_coupling", 0.0), ("score_coupling", 0.95),
                     ("score_from_margin", 1.0)):
        prof = ag.with_coupling(path, c, tmp_path / f"p{field}{c}.yaml", field)
        folder = replay_folder(str(prof), seqs, 0, tmp_path / f"r{field}{c}")
        lf = fl.life(folder, "pointrcnn", seqs)
        got[field, c] = ag.score_near_miss(lf)
        if field == "score_from_margin":       # the scores' marginal is kept
            base = fl.life(tmp_path / "rscore_coupling0.0", "pointrcnn", seqs)
            q = [np.nanquantile(x.score[x.car & (x.det >= 0)], [0.25, 0.5, 0.75])
                 for x in (lf, base)]
            assert np.allclose(q[0], q[1], rtol=0.15, atol=0.5)
    assert got["score_coupling", 0.95] < got["score_coupling", 0.0] - 0.2
    assert got["score_from_margin", 1.0] < got["score_coupling", 0.0] - 0.3


def test_the_sim_to_real_report_names_the_largest_part_of_the_gap():
    from sim.experiments.sim_to_real import Arm, _why

    def arm(det, ass, loc):           # scores in percent, statistics as fractions
        s = {"HOTA": 70.0, "MOTA": 70.0, "DetA": det, "AssA": ass, "LocA": loc, "FP": 10.0}
        return Arm({"robmot": dict(s), "robmot-code": dict(s)},
                   {"recall_by_range": [0.99, 0.9, 0.6]})

    e = {"real": arm(70.0, 80.0, 90.0), "sim": [arm(66.0, 74.0, 89.0), arm(66.0, 74.0, 89.0)],
         "real_fit": arm(70.0, 80.0, 90.0)}
    text = " ".join(_why({"detectors": {"casa": e}}))
    assert "most of the HOTA gap" not in text
    assert "LocA itself is the smallest part" in text
    assert "CasA -4.00 / -6.00 / -1.00" in text and "the largest is AssA for CasA" in text


def test_a_head_start_gives_label_tracks_a_running_track(tmp_path):
    cfg = fl.tracker_config("casa")
    seq = "0014"                  # 106 frames; 11 of its 14 Car label tracks start later
    src = _label_detections(tmp_path / "det", seq=seq)
    plain = ag.summarise(fl.life(src, "casa", [seq], config=cfg), cfg)
    cf = ag.with_head_start(src, tmp_path / "head", [seq], heads=[6], score=10.0)
    lf = fl.life(cf, "casa", [seq], config=cfg)
    s = ag.summarise(lf, cfg)
    assert plain["first_track_born_before_label"] == 0
    assert s["first_track_born_before_label"] > 0.3
    assert s["outcome"]["reported"] > plain["outcome"]["reported"]
    hs = fl.head_starts(lf)
    assert hs.max() <= 6 and (hs > 0).mean() == pytest.approx(s["first_track_born_before_label"])


UNITS_DATA = REPO_ROOT / "tests" / "sim" / "data" / "units"


def _unzip(name: str, tmp_path):
    p = tmp_path / name.removesuffix(".gz")
    p.write_bytes(gzip.decompress((UNITS_DATA / name).read_bytes()))
    return p


def test_an_old_results_json_prints_the_tables_the_old_code_printed(tmp_path):
    """assa-gap-results-v0.json.gz: the results.json `python -m sim.experiments.assa_gap
    --detectors casa --split fit --seeds 1` wrote before rates were percent (a bare list,
    fractions), and assa-gap-table-v0.md what it printed: converted on read, the tables are
    the same bytes; written again it says its unit and reads back equal."""
    import json

    res = ag.read_results(_unzip("assa-gap-results-v0.json.gz", tmp_path))
    real = res[0]["real"]
    assert 60 < real["tracker"]["HOTA"] <= 100 and 60 < real["assa_proxy"] <= 100
    assert all(v is None or 0 <= v <= 100 for v in real["tracker"]["by_alpha"]["AssA"])
    assert 0 < real["outcome"]["reported"] < 1            # box shares stay fractions
    assert real["tracker"]["IDSW"] == json.loads(
        gzip.decompress((UNITS_DATA / "assa-gap-results-v0.json.gz").read_bytes())
    )[0]["real"]["tracker"]["IDSW"]                        # counts stay counts
    assert ag.table(res) + "\n" == (UNITS_DATA / "assa-gap-table-v0.md").read_text("utf-8")
    assert ag.write_report(res, tmp_path / "new") == ag.table(res)
    written = json.loads((tmp_path / "new" / "results.json").read_text())
    assert written["units"] == {"rates": "percent"}
    assert ag.read_results(tmp_path / "new" / "results.json") == res
    (tmp_path / "bad.json").write_text(json.dumps({"results": res, "units": {"rates": "x"}}))
    from sim.base.errors import ConfigError

    with pytest.raises(ConfigError, match="units"):
        ag.read_results(tmp_path / "bad.json")


def test_an_old_head_start_json_prints_the_lines_the_old_code_printed(tmp_path):
    """assa-gap-head-start-v0.json.gz: head_start_casa.json as `--head-start --detectors casa
    --seeds 1` wrote it before rates were percent, and the lines it printed: converted on read,
    head_start_text prints them again; the new format reads back equal."""
    import json

    rows = ag.read_head_start(_unzip("assa-gap-head-start-v0.json.gz", tmp_path))
    assert 60 < rows[0]["real"]["HOTA"] <= 100
    assert 60 < rows[1]["with_head_start"]["tracker"]["by_alpha"]["HOTA"][0] <= 100
    assert 0 < rows[1]["replay"]["first_track_born_before_label"] < 1     # a share: a fraction
    text = (UNITS_DATA / "assa-gap-head-start-v0.txt").read_text("utf-8")
    assert ag.head_start_text("casa", rows) + "\n" == text
    p = tmp_path / "new.json"
    p.write_text(json.dumps({"rows": rows, "units": {"rates": "percent"}}))
    assert ag.read_head_start(p) == rows
