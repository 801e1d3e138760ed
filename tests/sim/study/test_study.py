"""Studies: expansion (grid × list × trackers × seeds, couple), validation errors naming the
study file and field, run-id stability, resume after deletion and after Ctrl-C, failed runs,
the results table's columns and dtypes, and local vs Ray equality on the smoke study."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml
from child_signals import CTRL_C_AT_FORK  # tests/support: shared with tests/system

from sim.base.errors import ConfigError, UserError
from sim.cli import main
from sim.study import column_groups, load_study, read_table, run_study, study_from_dict
from sim.study.spec import build_scenario, run_id
from sim.study.table import build_table, flatten_metrics

REPO = Path(__file__).parents[3]
SMOKE = REPO / "scenarios" / "studies" / "smoke.yaml"


@pytest.fixture(autouse=True)
def _own_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def write_study(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


TINY = {"name": "tiny", "scenarios": ["prolonged_occlusion"], "trackers": ["robmot"],
        "seeds": [0, 1], "grid": {"noise.sigma_scale": [1.0, 2.0]}, "set": {"duration": 2.0}}


# --------------------------------------------------------------------------------------------
# expansion
# --------------------------------------------------------------------------------------------
def test_grid_times_list_times_trackers_times_seeds_in_order():
    s = study_from_dict({
        "name": "x", "scenarios": ["ghost_storm", "parked_drift"],
        "trackers": ["robmot", "oracle"], "seeds": {"count": 2, "start": 5},
        "grid": {"noise.sigma_scale": [0.5, 1, 2], "noise.ghost_birth_rate": [0.1, 0.5]},
        "list": [{"tracker.set.association": "greedy"}, {"tracker.set.association": "hungarian"}],
        "set": {"duration": 3}})
    assert len(s.runs) == 2 * 3 * 2 * 2 * 2 * 2
    assert s.param_keys == ("noise.sigma_scale", "noise.ghost_birth_rate",
                            "tracker.set.association", "duration")
    first = s.runs[:8]
    # seeds vary fastest, then trackers, then list points, then the last grid key
    assert [r.seed for r in first[:4]] == [5, 6, 5, 6]
    assert [r.tracker for r in first[:4]] == ["robmot", "robmot", "oracle", "oracle"]
    assert [r.overrides()["tracker.set.association"] for r in (first[0], first[4])] == \
        ["greedy", "hungarian"]
    assert s.runs[8].overrides()["noise.ghost_birth_rate"] == 0.5
    assert s.runs[0].overrides() == {"noise.sigma_scale": 0.5, "noise.ghost_birth_rate": 0.1,
                                     "tracker.set.association": "greedy", "duration": 3}
    assert {r.scenario for r in s.runs[:48]} == {"ghost_storm"}
    assert len({r.run_id for r in s.runs}) == len(s.runs)
    scn = build_scenario(s.scenario_files["ghost_storm"], s.runs[13])
    o = s.runs[13].overrides()
    assert scn.noise.sigma_scale == o["noise.sigma_scale"] and scn.seed == s.runs[13].seed
    assert scn.tracker_config.association == o["tracker.set.association"]
    assert scn.n_frames == 30 and scn.tracker_name == s.runs[13].tracker


def test_couple_copies_the_profile_into_the_preset():
    from robmot.config import PRESETS

    s = study_from_dict({"name": "c", "scenarios": ["ghost_storm"],
                         "grid": {"noise.profile": ["casa", "pvrcnn", "second"]},
                         "couple": {"noise.profile": "tracker.preset"}})
    assert s.param_keys == ("noise.profile", "tracker.preset")
    assert [r.overrides() for r in s.runs] == [
        {"noise.profile": p, "tracker.preset": p} for p in ("casa", "pvrcnn", "second")]
    for r in s.runs:
        scn = build_scenario(s.scenario_files["ghost_storm"], r)
        assert scn.tracker_preset == scn.noise.profile
        assert scn.tracker_config.alpha_legit == PRESETS[scn.noise.profile]["alpha_legit"]


def test_defaults_are_the_scenarios_own_tracker_and_seed():
    s = study_from_dict({"name": "d", "scenarios": ["parked_drift"]})
    assert [(r.tracker, r.seed, r.params) for r in s.runs] == [("robmot", 0, ())]
    assert [r.seed for r in study_from_dict({"name": "d", "scenarios": ["parked_drift"],
                                             "seeds": 7}).runs] == [7]


def test_list_points_may_set_different_keys():
    s = study_from_dict({"name": "l", "scenarios": ["ghost_storm"], "list": [
        {"noise.ghost_birth_rate": 0.0}, {"noise.clutter_rate": 0.0, "noise.miss_rate": 0.1}]})
    assert s.param_keys == ("noise.ghost_birth_rate", "noise.clutter_rate", "noise.miss_rate")
    assert [r.overrides() for r in s.runs] == [
        {"noise.ghost_birth_rate": 0.0}, {"noise.clutter_rate": 0.0, "noise.miss_rate": 0.1}]


# --------------------------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------------------------
BAD = [
    ({"scenarios": ["parked_drift"]}, "name"),
    ({"name": "b", "scenarios": []}, "scenarios"),
    ({"name": "b", "scenarios": ["no_such_scenario"]}, "scenarios[0]"),
    ({"name": "b", "scenarios": ["parked_drift"], "trackers": ["robmot", "nope"]}, "trackers[1]"),
    ({"name": "b", "scenarios": ["parked_drift"], "seeds": [1, 1]}, "seeds"),
    ({"name": "b", "scenarios": ["parked_drift"], "seeds": {"count": 0}}, "seeds.count"),
    ({"name": "b", "scenarios": ["parked_drift"], "grid": {"noise.sigma_scale": 2}},
     "grid.noise.sigma_scale"),
    ({"name": "b", "scenarios": ["parked_drift"], "grid": {"noise.sigma_scale": [1, -1]}},
     "grid.noise.sigma_scale"),
    ({"name": "b", "scenarios": ["parked_drift"], "list": [{"noise.miss_rate": 0.1},
                                                           {"noise.sigma_scalee": 1}]},
     "list[1].noise.sigma_scalee"),
    ({"name": "b", "scenarios": ["parked_drift"], "set": {"tracker.set.use_dt_noise": "no"}},
     "set.tracker.set.use_dt_noise"),
    ({"name": "b", "scenarios": ["parked_drift"], "grid": {"seed": [0, 1]}}, "grid"),
    ({"name": "b", "scenarios": ["parked_drift"], "set": {"tracker.name": "oracle"}}, "set"),
    ({"name": "b", "scenarios": ["parked_drift"], "grid": {"duration": [1, 2]},
      "set": {"duration": 3}}, "grid.duration"),
    ({"name": "b", "scenarios": ["parked_drift"], "couple": {"noise.profile": "tracker.preset"}},
     "couple.noise.profile"),
    ({"name": "b", "scenarios": ["parked_drift"], "list": [{"duration": 2}, {"duration": 2}]},
     "list[1]"),
    ({"name": "b", "scenarios": ["parked_drift"], "sweep": {}}, "sweep"),
]


@pytest.mark.parametrize("data,field", BAD, ids=[f for _, f in BAD])
def test_a_wrong_study_names_the_file_and_the_field(tmp_path, data, field):
    path = write_study(tmp_path / "bad.yaml", data)
    with pytest.raises(ConfigError) as err:
        load_study(path)
    assert err.value.where == str(path)
    assert err.value.field == field, str(err.value)


def test_cli_refuses_a_wrong_study_and_runs_nothing(tmp_path, capsys):
    path = write_study(tmp_path / "bad.yaml", {**TINY, "grid": {"noise.sigma_scale": [1, -2]}})
    assert main(["study", str(path), "--out", str(tmp_path / "out"), "--no-report"]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml" in err and "grid.noise.sigma_scale" in err and ">= 0" in err
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------------------------
# run ids
# --------------------------------------------------------------------------------------------
def test_run_id_is_a_stable_content_hash():
    # pinned: a change of the scheme would orphan every study folder's results
    assert run_id("parked_drift", "0" * 64, "robmot", {"noise.sigma_scale": 2}, 3) == \
        run_id("parked_drift", "0" * 64, "robmot", {"noise.sigma_scale": 2.0}, 3)
    assert run_id("parked_drift", "0" * 64, "robmot", {"b": 1, "a": 2}, 0) == \
        run_id("parked_drift", "0" * 64, "robmot", {"a": 2, "b": 1}, 0)
    assert run_id("parked_drift", "0" * 64, "robmot", {"noise.sigma_scale": 2}, 3) == \
        "fbdc59ede4743744"
    a = study_from_dict(dict(TINY, grid={"noise.sigma_scale": [1.0, 2.0],
                                         "noise.miss_rate": [0.0, 0.1]}))
    b = study_from_dict(dict(TINY, name="renamed", grid={"noise.miss_rate": [0.1, 0.0],
                                                         "noise.sigma_scale": [2, 1]}))
    assert {r.run_id for r in a.runs} == {r.run_id for r in b.runs}       # order, name: same
    assert [r.run_id for r in a.runs] == [r.run_id for r in study_from_dict(
        dict(TINY, grid={"noise.sigma_scale": [1.0, 2.0], "noise.miss_rate": [0.0, 0.1]})).runs]
    c = study_from_dict(dict(TINY, set={"duration": 3.0}))
    assert not {r.run_id for r in c.runs} & {r.run_id for r in study_from_dict(TINY).runs}


# --------------------------------------------------------------------------------------------
# running, resuming, failing
# --------------------------------------------------------------------------------------------
def test_resume_runs_only_the_missing_run(tmp_path):
    study = study_from_dict(TINY)
    out = tmp_path / "out"
    first = run_study(study, out, workers=2, progress=False)
    assert (first.ran, first.skipped, first.failed) == (4, 0, 0)
    records = sorted((out / "results.d").glob("*.json"))
    assert [p.stem for p in records] == sorted(r.run_id for r in study.runs)
    gone = study.runs[2].run_id
    (out / "results.d" / f"{gone}.json").unlink()
    for p in (out / "results.d").glob("*.json"):      # mark the survivors
        rec = json.loads(p.read_text())
        p.write_text(json.dumps({**rec, "marker": True}))
    table_before = read_table(out)
    again = run_study(study, out, workers=2, progress=False)
    assert (again.ran, again.skipped) == (1, 3)
    marks = {p.stem: json.loads(p.read_text()).get("marker")
             for p in (out / "results.d").glob("*.json")}
    assert marks == {r.run_id: (None if r.run_id == gone else True) for r in study.runs}
    table = read_table(out)
    assert table.drop(["wall_s"]).equals(table_before.drop(["wall_s"]))
    # a grown study (one more seed) into the same folder runs only the new runs
    grown = run_study(study_from_dict(dict(TINY, seeds=[0, 1, 2])), out, workers=1,
                      progress=False)
    assert (grown.ran, grown.skipped) == (2, 4) and read_table(out).num_rows == 6


def test_another_study_in_the_same_folder_is_refused(tmp_path):
    run_study(study_from_dict(dict(TINY, seeds=[0], grid={"noise.sigma_scale": [1]})),
              tmp_path / "out", workers=1, progress=False)
    with pytest.raises(UserError, match="holds the results of study 'tiny'"):
        run_study(study_from_dict(dict(TINY, name="other")), tmp_path / "out", workers=1,
                  progress=False)
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "file.txt").write_text("x")
    with pytest.raises(UserError, match="not a study folder"):
        run_study(study_from_dict(TINY), tmp_path / "junk", workers=1, progress=False)


class _Boom:
    name = "boom"

    def __init__(self, config):
        self.config = config

    def step(self, frame, ego_pose=None):
        raise RuntimeError("boom tracker exploded")

    def finalize(self, history):
        return history


def test_failed_runs_are_reported_and_retried(tmp_path):
    from sim.trackers import register_tracker

    register_tracker("boom", _Boom, robmot_config=True)
    try:
        study = study_from_dict(dict(TINY, trackers=["robmot", "boom"], seeds=[0],
                                     grid={"noise.sigma_scale": [1]}))
        out = run_study(study, tmp_path / "out", workers=2, progress=False)
    finally:
        from sim.trackers import _unregister

        _unregister("boom")
    assert (out.ran, out.failed) == (1, 1)
    boom = next(r for r in study.runs if r.tracker == "boom")
    assert (
        "boom tracker exploded" in (tmp_path / "out/errors.d" / f"{boom.run_id}.txt").read_text()
    )
    assert read_table(tmp_path / "out")["tracker"].to_pylist() == ["robmot"]


def test_ctrl_c_stops_cleanly_and_a_rerun_resumes(tmp_path):
    path = write_study(tmp_path / "s.yaml", dict(TINY, seeds={"count": 30},
                                                 set={"duration": 5.0}))
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", CTRL_C_AT_FORK,
           "study", str(path), "--out", str(out), "--workers", "1", "--no-report", "--quiet"]
    proc = subprocess.Popen(cmd, cwd=REPO, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(REPO)})
    _, err = proc.communicate(timeout=120)
    saved = len(list((out / "results.d").glob("*.json")))
    assert proc.returncode == 130, err
    assert "run the same command again to resume" in err
    assert 1 <= saved < 60   # 60 runs: the interrupt lands well before the end
    assert not list((out / "results.d").glob(".*.tmp"))      # no half-written record
    again = run_study(load_study(path), out, workers=2, progress=False)
    assert (again.skipped, again.ran) == (saved, 60 - saved)


# --------------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------------
def test_results_table_columns_and_dtypes(tmp_path):
    study = study_from_dict({**TINY, "trackers": ["robmot", "oracle"], "seeds": [0],
                             "list": [{"tracker.set.use_dt_noise": True},
                                      {"tracker.set.use_dt_noise": False}]})
    run_study(study, tmp_path / "out", workers=2, progress=False)
    t = pq.read_table(tmp_path / "out" / "results.parquet")
    names = t.column_names
    assert names[:8] == ["run_id", "study", "scenario", "tracker", "seed", "noise.sigma_scale",
                         "tracker.set.use_dt_noise", "duration"]
    assert names[-1] == "wall_s" and t.num_rows == len(study.runs) == 8
    assert t["run_id"].to_pylist() == [r.run_id for r in study.runs]   # expansion order
    sch = t.schema
    for col, typ in [("run_id", pa.string()), ("seed", pa.int64()),
                     ("noise.sigma_scale", pa.float64()), ("tracker.set.use_dt_noise", pa.bool_()),
                     ("duration", pa.float64()), ("HOTA", pa.float64()), ("MOTA", pa.float64()),
                     ("IDSW", pa.int64()), ("MT", pa.int64()), ("drift_mean_m", pa.float64()),
                     ("ghost_tracks_confirmed", pa.int64()), ("MOTA@0-30", pa.float64()),
                     ("MOTA@50-inf", pa.float64()), ("IDSW@30-50", pa.int64()),
                     ("wall_s", pa.float64())]:
        assert sch.field(col).type == typ, col
    groups = column_groups(t)
    assert groups["params"] == ["noise.sigma_scale", "tracker.set.use_dt_noise", "duration"]
    assert groups["range_bins"] == ["0-30", "30-50", "50-inf"]
    assert "MOTA@30-50" in groups["metrics"] and "HOTA" in groups["metrics"]
    assert names.index("MOTA@0-30") + 1 == names.index("MOTA@30-50")      # metric by metric
    # the values are the runs' metrics.json values (rates in percent), nulls kept
    from sim.metrics.units import UNITS, for_output
    from sim.run.runner import run_scenario

    assert json.loads(t.schema.metadata[b"robmot.units"]) == UNITS == {"rates": "percent"}
    r = study.runs[3]
    frac = run_scenario(build_scenario(study.scenario_files[r.scenario_key], r),
                        tracker=r.tracker).metrics
    m = for_output(frac)
    row = t.slice(3, 1).to_pylist()[0]
    assert row["MOTA"] == m["summary"]["MOTA"] and row["IDSW"] == m["summary"]["IDSW"]
    assert row["MOTA"] == pytest.approx(100 * frac["summary"]["MOTA"], abs=1e-12)
    assert 1 < row["HOTA"] <= 100 and row["IDSW"] == frac["summary"]["IDSW"]   # counts stay
    assert row["MOTA@50-inf"] == m["by_range"]["50-inf"]["MOTA"]
    assert row["reid_rate"] == m["summary"]["reid_rate"]           # None stays None
    assert row["tracker.set.use_dt_noise"] is False and row["tracker"] == r.tracker


def test_table_typing_of_mixed_null_and_structured_values():
    study = study_from_dict({"name": "t", "scenarios": ["ghost_storm"], "list": [
        {"noise.ghost_score_band": [0.0, 0.4]}, {"noise.miss_rate": 0.1}]})
    recs = {}
    for i, r in enumerate(study.runs):
        recs[r.run_id] = {"run_id": r.run_id, "study": "t", "scenario": r.scenario,
                          "tracker": r.tracker, "seed": r.seed, "params": r.overrides(),
                          "metrics": flatten_metrics({"summary": {
                              "A": [1, 2.5][i], "B": None, "C": [3, None][i], "D": [0.1, 0.2]},
                              "by_range": {"0-30": {"A": i}, "30-inf": {"A": None}}}),
                          "wall_s": 1.0}
    t = build_table(study, recs)
    assert t.schema.field("A").type == pa.float64() and t["A"].to_pylist() == [1.0, 2.5]
    assert t.schema.field("B").type == pa.float64() and t["B"].to_pylist() == [None, None]
    assert t.schema.field("C").type == pa.int64() and t["C"].to_pylist() == [3, None]
    assert "D" not in t.column_names                         # not a scalar
    assert t["A@0-30"].to_pylist() == [0, 1] and t["A@30-inf"].to_pylist() == [None, None]
    assert t["noise.ghost_score_band"].to_pylist() == ["[0.0, 0.4]", None]
    assert t["noise.miss_rate"].to_pylist() == [None, 0.1]


# --------------------------------------------------------------------------------------------
# executors agree
# --------------------------------------------------------------------------------------------
def test_smoke_study_gives_the_same_table_on_local_and_ray(tmp_path):
    pytest.importorskip("ray")
    study = load_study(SMOKE)
    assert len(study.runs) >= 4
    local = run_study(study, tmp_path / "local", executor="local", workers=2, progress=False)
    ray_ = run_study(study, tmp_path / "ray", executor="ray", workers=2, progress=False)
    assert local.failed == ray_.failed == 0
    a = read_table(tmp_path / "local")
    b = read_table(tmp_path / "ray")
    assert a.num_rows == b.num_rows == len(study.runs)
    a, b = a.sort_by("run_id"), b.sort_by("run_id")
    assert a.drop(["wall_s"]).equals(b.drop(["wall_s"]), check_metadata=True)   # bitwise
    assert a.schema == b.schema
