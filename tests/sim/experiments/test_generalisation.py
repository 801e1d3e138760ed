"""sim/experiments/generalisation.py: the leave-one-detector-out decision reads only the other
detectors' fit sequences, and the validity latency follows robmot/validity.py."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sim.experiments import generalisation as g
from sim.fit.observations import Observations

DETS = ("a", "b", "c", "d")


def _arm(hota, mota):
    """An arm as computed and cached now: scores in percent, with the `units` field."""
    s = {"HOTA": hota, "MOTA": mota, "confirm_latency_frames": 5.0, "LocA": 90.0, "AssA": 80.0}
    return {"scores": {"robmot": dict(s), "robmot-code": dict(s)}, "stats": {},
            "units": {"rates": "percent"}}


def _arms(fit_alt_err: dict, val_alt_err: dict) -> dict:
    """Real 70 / 70 everywhere; the shipped replays 1 point off; the alternative as given."""
    arms = {}
    for d in DETS:
        for where in ("fit", "val"):
            arms[g.arm_key(d, where, None, None)] = _arm(70, 70)
            err = (fit_alt_err if where == "fit" else val_alt_err)[d]
            for k in range(2):
                arms[g.arm_key(d, where, None, k)] = _arm(71, 71)
                arms[g.arm_key(d, where, "volatility", k)] = _arm(70 + err, 70 + err)
    return arms


def test_choice_is_decided_by_the_other_detectors_fit_sequences_only():
    # the alternative is better on a, b, c's fit sequences (0.5 off) and worse on d's (3 off)
    arms = _arms({"a": 0.5, "b": 0.5, "c": 0.5, "d": 3.0}, {d: 0.0 for d in DETS})
    c = g.choose(arms, "d", DETS, "volatility", 2)
    assert c["others"] == ["a", "b", "c"]
    assert c["loss_shipped"] == pytest.approx(2.0)       # |1| + |1| per variant
    assert c["loss_alt"] == pytest.approx(1.0)
    assert c["chosen"] == "volatility"
    # holding out a: d's bad fit enters, mean alt loss (1 + 1 + 6) / 3 > 2 -> shipped
    c = g.choose(arms, "a", DETS, "volatility", 2)
    assert c["loss_alt"] == pytest.approx(8 / 3)
    assert c["chosen"] is None
    # no val number moves a decision
    worse_val = _arms({"a": 0.5, "b": 0.5, "c": 0.5, "d": 3.0}, {d: 9.0 for d in DETS})
    for h in DETS:
        assert g.choose(worse_val, h, DETS, "volatility", 2) == g.choose(arms, h, DETS,
                                                                         "volatility", 2)
    rows = g.loo_table(worse_val, DETS, ("volatility",), 2)
    row = next(r for r in rows if r["held_out"] == "d")
    assert row["val_chosen"][("robmot", "HOTA")] == pytest.approx(9.0)   # the alternative's
    assert row["val_shipped"][("robmot", "HOTA")] == pytest.approx(1.0)


def _obs(tracks):
    """Observations of Car label tracks: tracks = [(first frame, [score or None per frame])]."""
    o = Observations()
    scores = []
    for tid, (f0, seq) in enumerate(tracks):
        for k, s in enumerate(seq):
            o.l_kind.append(np.array(["Car"]))
            o.l_seq.append(np.array([0]))
            o.l_id.append(np.array([tid]))
            o.l_frame.append(np.array([f0 + k]))
            o.l_det.append(np.array([len(scores) if s is not None else -1]))
            if s is not None:
                scores.append(s)
    o.d_score.append(np.array(scores, float))
    return o.finish()


def test_validity_latency_sums_the_certainty_of_matched_boxes():
    # A: 4, 4, miss, 4 (d = 1: + 4/e − 1/4), 4 -> passes 10 at its 5th frame (4 after start)
    # B: one box of 12 at its first frame -> 0; C: never detected; D: 3 boxes of 1 -> never
    obs = _obs([(0, [4.0, 4.0, None, 4.0, 4.0]), (2, [12.0]), (0, [None, None]),
                (5, [1.0, 1.0, 1.0])])
    cert = 8 + 4 / math.e - 0.25
    assert cert < 10 < cert + 4
    out = g.validity_latency(obs, 10.0)
    assert out["tracks"] == 4
    assert out["never_share"] == pytest.approx(0.5)
    assert out["median"] == pytest.approx(2.0)          # of 4 and 0
    assert out["mean"] == pytest.approx(2.0)
    assert g.validity_latency(obs, 20.0)["never_share"] == pytest.approx(1.0)


def test_unknown_choice_is_refused(capsys):
    with pytest.raises(SystemExit) as e:
        g.main(["--choices", "nonsense"])
    assert e.value.code == 2
    assert "--choices: unknown 'nonsense'" in capsys.readouterr().err


def test_miss_episodes_count_runs_between_first_and_last_detection():
    # A: hit, miss, hit (0.5), miss, miss, miss, hit (2.0), miss (after its last hit: not counted)
    # B: one box only: not a tracked label; C: hit, hit
    obs = _obs([(0, [3.0, None, 0.5, None, None, None, 2.0, None]), (0, [5.0]),
                (0, [1.0, 1.0])])
    out = g.miss_episodes(obs)
    assert out["miss_runs_per_100"] == pytest.approx(100 * 2 / 9)      # 7 + 2 boxes
    assert out["miss_long_share"] == pytest.approx(3 / 4)
    assert out["after_miss_below_1"] == pytest.approx(0.5)


def _full(hota, fn):
    a = _arm(hota, hota)
    for v in a["scores"].values():
        v.update(DetA=70.0, FP=50.0, FN=fn, IDSW=1.0, MT=10.0)
    a["scores"]["robmot-no-validity"] = dict(a["scores"]["robmot"], HOTA=hota - 3.0)
    a["stats"] = {"validity_latency": {"median": 6.0, "mean": 7.5, "never_share": 0.1,
                                       "tracks": 20},
                  "tp_below_1": 0.2, "score_between_share": 0.4, "fp_above_0": 0.1,
                  "false_per_frame_pos": 0.3, "runs_per_frame": 2.0,
                  "run_lengths": [0.5, 0.2, 0.1, 0.1, 0.05, 0.05], "recall_by_range": [0.9] * 3,
                  "miss_runs_per_100": 3.0, "miss_long_share": 0.25, "after_miss_below_1": 0.5}
    return a


def _report_arms() -> dict:
    arms = _arms({d: 0.5 for d in DETS}, {d: 0.0 for d in DETS})
    for d in DETS:
        for where in ("val", g.OFF):
            arms[g.arm_key(d, where, None, None)] = _full(70, 100.0)
            for k in range(2):
                arms[g.arm_key(d, where, None, k)] = _full(72, 80.0)
    return arms


def test_report_sets_real_and_replay_side_by_side(tmp_path):
    arms = _report_arms()
    out = g.write_report(arms, DETS, ("volatility",), 2, tmp_path / "rep", "cmd")
    assert out == tmp_path / "rep" / "README.md"
    text = out.read_text()
    assert "| `volatility` | d | 2.00 / 1.00 | alternative |" in text
    assert "| validity latency, median [frames] | 6.00 \\| 6.00 (6.00–6.00) |" in text
    assert "FP / FN `robmot` | 50.0 \\| 50.0 ; 100.0 \\| 80.0 |" in text
    # effects: code choices 0 | 0 (both arms +2 off), validity +3 | +3: misses 0
    assert "| a | +0.00 \\| +0.00 | +0.00 | +2.00 | +2.00 | +0.00 / +0.00 | +3.00 \\| +3.00 | " \
           "+0.00 | +2.00 | 100 \\| 80 |" in text


def test_arms_cached_before_rates_were_percent_are_converted_on_read(tmp_path):
    """A work folder cached by the code before (arms' scores as fractions, no `units` field)
    gives the report the arms computed now give."""
    import json

    from sim.base.errors import ConfigError

    now = _report_arms()
    (tmp_path / "arms").mkdir()
    for key, a in now.items():
        old = {"key": key, "scores": {v: {m: x / 100 if m in ("HOTA", "MOTA", "DetA", "AssA",
                                                              "LocA") else x
                                          for m, x in s.items()} for v, s in a["scores"].items()},
               "stats": a["stats"]}
        (tmp_path / "arms" / f"{key}.json").write_text(json.dumps(old) + "\n")
    arms = g.run(DETS, ("volatility",), seeds=2, work=tmp_path, workers=1,
                 progress=lambda *a, **k: None)          # every arm cached: none computed
    assert set(arms) == {k for k in now if g.OFF not in k}
    key = g.arm_key("a", "val", None, 1)
    assert arms[key]["units"] == {"rates": "percent"}
    assert arms[key]["scores"]["robmot"]["HOTA"] == pytest.approx(72.0)
    assert arms[key]["scores"]["robmot"]["FN"] == 80.0 and arms[key]["stats"] == now[key]["stats"]
    arms = {k: g.read_arm(tmp_path / "arms" / f"{k}.json") for k in now}
    a = g.write_report(arms, DETS, ("volatility",), 2, tmp_path / "old", "cmd").read_text()
    b = g.write_report(now, DETS, ("volatility",), 2, tmp_path / "new", "cmd").read_text()
    assert a == b
    assert "| `volatility` | d | 2.00 / 1.00 | alternative |" in a
    assert "| a | +0.00 \\| +0.00 | +0.00 | +2.00 | +2.00 | +0.00 / +0.00 | +3.00 \\| +3.00 | " \
           "+0.00 | +2.00 | 100 \\| 80 |" in a
    # a cached arm in another unit is refused, naming the file and the field
    (tmp_path / "arms" / f"{key}.json").write_text(json.dumps({**now[key], "units": "x"}))
    with pytest.raises(ConfigError, match=f"{key}.json: field 'units'"):
        g.run(DETS, ("volatility",), seeds=2, work=tmp_path, workers=1,
              progress=lambda *a, **k: None)
