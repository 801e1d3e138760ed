"""sim.metrics: metrics a tracker did not supply the fields for are null with the reason
(evaluate's `provided`, sim.metrics.needs), never a number computed from a stand-in; the
table of needs is checked against the code (scrambling a field a metric does not need leaves
the metric unchanged); run_scenario passes a tracker's `provides`; the summary line."""
from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from sim.metrics import RANGE_BINS, combine, evaluate
from sim.metrics.needs import NEEDS, TRACK_FIELDS, needs, unavailable
from sim.run.runner import run_scenario, summary_line
from sim.run.scenario import load_scenario


@pytest.fixture(scope="module")
def ghost_run():
    return run_scenario(load_scenario("ghost_storm", ["duration=4"]), tracker="robmot")


@pytest.fixture(scope="module")
def occlusion_run():
    return run_scenario(load_scenario("prolonged_occlusion", ["duration=8"]), tracker="robmot")


def score(r, tracks=None, **kw):
    return evaluate(r.truth, r.sensor, r.tracks if tracks is None else tracks,
                    tracker_name=r.tracker_name, seed=0, **kw)


def groups(m):
    return {"all": m["summary"], **m["by_range"]}


def test_all_fields_provided_is_todays_metrics(occlusion_run):
    full = score(occlusion_run, provided=TRACK_FIELDS)
    assert json.dumps(full, sort_keys=True) == json.dumps(occlusion_run.metrics, sort_keys=True)
    assert "unavailable" not in full


def test_missing_fields_give_null_with_the_reason_and_exact_values_for_the_rest(occlusion_run):
    full = occlusion_run.metrics
    kitti = frozenset({"ids", "xyz", "lwh", "yaw", "reported", "certainty"})
    m = score(occlusion_run, provided=kitti, missing_why={"det_index": "no det_index column"})
    json.dumps(m, allow_nan=False)
    gone = m["unavailable"]
    assert set(gone) == {"drift_mean_m", "drift_max_m", "drift_at_reappearance_m",
                         "drift_coverage", "reid_rate", "ghost_tracks_confirmed",
                         "ghost_frames_reported", "legit_never_confirmed",
                         "confirm_latency_frames"}
    assert gone["reid_rate"] == ("needs det_index, matched: no det_index column; the tracker "
                                 "does not provide Tracks.matched")
    assert full["summary"]["drift_coverage"] > 0.5 and full["summary"]["reid_rate"] is not None
    for g, s in groups(m).items():
        want = groups(full)[g]
        for k, v in s.items():
            assert v == (None if k in gone else want[k]), (g, k)
    # the raw counts only unavailable metrics read are null too (combine cannot derive them)
    raw = m["raw"]["all"]["testbed"]
    assert raw["drift_n"] is None and raw["reid_same"] is None
    assert raw["hidden_frames"] == full["raw"]["all"]["testbed"]["hidden_frames"] > 0
    both = combine([full, m])
    assert both["unavailable"] == gone
    assert both["summary"]["drift_mean_m"] is None
    assert both["summary"]["ghost_frames_reported"] is None
    assert both["summary"]["hidden_frames"] == 2 * full["summary"]["hidden_frames"]
    assert both["summary"]["FP"] == 2 * full["summary"]["FP"]


def test_drift_coverage_needs_no_prior(occlusion_run):
    m = score(occlusion_run, provided=TRACK_FIELDS - {"xyz_pred"})
    s, full = m["summary"], occlusion_run.metrics["summary"]
    assert set(m["unavailable"]) == {"drift_mean_m", "drift_max_m", "drift_at_reappearance_m"}
    assert s["drift_mean_m"] is None and s["drift_coverage"] == full["drift_coverage"] > 0
    raw, want = m["raw"]["all"]["testbed"], occlusion_run.metrics["raw"]["all"]["testbed"]
    assert raw["drift_n"] == want["drift_n"]


def test_standard_metrics_need_the_boxes():
    assert needs("HOTA", "center") == {"ids", "reported", "xyz"}
    assert needs("HOTA", "iou") == {"ids", "reported", "xyz", "lwh", "yaw"}
    assert needs("hidden_frames") == frozenset()
    gone = unavailable(frozenset({"ids", "reported"}), "center")
    assert gone["MOTA"].startswith("needs xyz:") and "hidden_frames" not in gone
    assert set(unavailable(None, "center", has_sensor=False)) == {
        k for k in NEEDS if not k[0].isupper() and k != "MOTP_m"}


def test_unknown_field_is_refused(occlusion_run):
    with pytest.raises(ValueError, match="'det_idx', not a robmot.types.Tracks field"):
        score(occlusion_run, provided=frozenset({"ids", "det_idx"}))


def _scrambled(tracks, field, rng):
    out = []
    for t in tracks:
        v = getattr(t, field)
        if v.dtype == bool:
            new = v ^ (rng.random(v.shape) < 0.5)
        elif field == "ids":
            new = v * 7 + 3                       # ids stay unique per frame
        elif field == "det_index":
            new = np.where(rng.random(v.shape) < 0.5, -1, v[::-1] if v.size else v)
            new = np.minimum(new, 0)              # a valid index (frames have a detection)
        else:
            new = v + rng.normal(0, 3.0, v.shape)
        out.append(replace(t, **{field: new}))
    return out


@pytest.mark.parametrize("field", sorted(TRACK_FIELDS))
def test_a_field_a_metric_does_not_need_does_not_change_it(ghost_run, occlusion_run, field):
    """The NEEDS table is the code's: scrambling a field leaves every metric (summary and
    bins) that does not need it unchanged; and scrambling changes some metric that does."""
    rng = np.random.default_rng(3)
    changed = set()
    for r in (ghost_run, occlusion_run):
        if field == "det_index" and any(len(s.detections) == 0 for s in r.sensor):
            pytest.skip("needs a detection in every frame")
        m = score(r, _scrambled(r.tracks, field, rng))
        for g, s in groups(m).items():
            want = groups(r.metrics)[g]
            for k in NEEDS:
                if field not in needs(k):
                    assert s[k] == want[k], (k, g)
                elif s[k] != want[k]:
                    changed.add(k)
    if any(field in needs(k) for k in NEEDS) and field != "ids":
        assert changed, f"scrambling {field} changed no metric that needs it"


class _NoState:
    """A tracker that gives boxes and reports only: it declares what it provides."""

    name = "no-state"
    provides = frozenset({"ids", "xyz", "lwh", "yaw", "reported"})

    def __init__(self, config):
        from sim.trackers import make_tracker

        self._inner = make_tracker("nearest", config)

    def step(self, frame, ego_pose):
        return self._inner.step(frame, ego_pose)

    def finalize(self, history):
        return self._inner.finalize(history)


def test_run_scenario_passes_the_trackers_provides_and_the_summary_line_says_na(tmp_path):
    sc = load_scenario("prolonged_occlusion", ["duration=8"])
    full = run_scenario(sc, tracker="nearest")
    r = run_scenario(sc, tracker=_NoState(sc.tracker_config), out_dir=tmp_path / "r")
    assert r.provided == _NoState.provides and full.provided is None
    gone = r.metrics["unavailable"]
    assert gone["drift_mean_m"] == ("needs det_index, matched, xyz_pred: the tracker does not "
                                    "provide Tracks.det_index; the tracker does not provide "
                                    "Tracks.matched; the tracker does not provide "
                                    "Tracks.xyz_pred")
    assert r.metrics["summary"]["HOTA"] == full.metrics["summary"]["HOTA"]
    assert r.metrics["summary"]["ghost_tracks_confirmed"] is None
    assert r.metrics["summary"]["hidden_frames"] == full.metrics["summary"]["hidden_frames"]
    saved = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert saved["unavailable"] == gone
    line = summary_line(r)
    assert "drift_mean_m n/a (needs det_index, matched, xyz_pred)" in line
    assert "ghost_tracks_confirmed n/a (needs confirmed, det_index, matched)" in line
    assert "None" not in line
    s = full.metrics["summary"]                 # fractions in memory, percent on the line
    assert (f"drift_mean_m {s['drift_mean_m']:.3f} (coverage "
            f"{100 * s['drift_coverage']:.1f} %)" in summary_line(full))
    assert f"HOTA {100 * s['HOTA']:.2f} %, MOTA {100 * s['MOTA']:.2f} %" in summary_line(full)


def test_summary_line_without_hidden_frames():
    r = run_scenario(load_scenario("ghost_storm", ["duration=1"]), tracker="nearest")
    s = r.metrics["summary"]
    if s["hidden_frames"]:
        assert s["drift_coverage"] is not None
    else:
        assert "drift_mean_m n/a (no hidden frames)" in summary_line(r)


def test_bad_provides_is_one_error():
    from sim.base.errors import UserError

    sc = load_scenario("ghost_storm", ["duration=1"])
    bad = _NoState(sc.tracker_config)
    bad.provides = frozenset({"ids", "boxes"})
    with pytest.raises(UserError, match="tracker 'no-state': provides names 'boxes', which is no"):
        run_scenario(sc, tracker=bad)


def test_bins_are_null_too(occlusion_run):
    m = score(occlusion_run, provided=TRACK_FIELDS - {"confirmed"})
    for b in RANGE_BINS:
        assert m["by_range"][b]["legit_never_confirmed"] is None
        assert m["by_range"][b]["ghost_tracks_confirmed"] is None
