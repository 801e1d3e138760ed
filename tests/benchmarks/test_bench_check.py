"""benchmarks/bench_check.py's comparison (`make bench-check`): which figures fail, on which
machine kinds. The timing itself is not tested (benchmarks, not timed tests)."""
from __future__ import annotations

import copy
import importlib.util
import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def bc():
    path = REPO / "benchmarks" / "bench_check.py"
    spec = importlib.util.spec_from_file_location("bench_check", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


MACHINE = {"cpu": "AMD EPYC", "cores": 2, "python": "3.11.7"}
RECORDED = {"machine": MACHINE, "figures": {
    "run.parked_drift": {"value": 1.0, "unit": "s"},
    "run.sensor_per_tracker": {"value": 10.0, "unit": "x"},
}}


def verdicts(rows):
    return {r["name"]: r["verdict"] for r in rows}


def test_equal_figures_pass(bc):
    rows, ok = bc.compare(RECORDED, copy.deepcopy(RECORDED))
    assert ok
    assert verdicts(rows) == {"run.parked_drift": "ok", "run.sensor_per_tracker": "ok"}
    assert [r["factor"] for r in rows] == [1.0, 1.0]


def test_a_slower_time_fails_and_a_faster_one_passes(bc):
    now = copy.deepcopy(RECORDED)
    now["figures"]["run.parked_drift"]["value"] = 1.51
    rows, ok = bc.compare(RECORDED, now)
    assert not ok
    assert verdicts(rows)["run.parked_drift"] == "SLOWER"
    assert verdicts(rows)["run.sensor_per_tracker"] == "ok"
    now["figures"]["run.parked_drift"]["value"] = 1.5        # exactly the bar: passes
    assert bc.compare(RECORDED, now)[1]
    now["figures"]["run.parked_drift"]["value"] = 0.2        # faster never fails
    assert bc.compare(RECORDED, now)[1]


def test_a_slower_ratio_fails(bc):
    now = copy.deepcopy(RECORDED)
    now["figures"]["run.sensor_per_tracker"]["value"] = 16.0
    rows, ok = bc.compare(RECORDED, now)
    assert not ok and verdicts(rows)["run.sensor_per_tracker"] == "SLOWER"
    assert [r for r in rows if r["name"] == "run.sensor_per_tracker"][0]["factor"] == 1.6


def test_another_machine_kind_compares_only_ratios(bc):
    now = copy.deepcopy(RECORDED)
    now["machine"] = {**MACHINE, "cpu": "Intel Xeon"}
    now["figures"]["run.parked_drift"]["value"] = 5.0        # 5x slower: not compared
    rows, ok = bc.compare(RECORDED, now)
    assert ok
    assert verdicts(rows) == {"run.parked_drift": "other machine kind: not compared",
                              "run.sensor_per_tracker": "ok"}
    now["figures"]["run.sensor_per_tracker"]["value"] = 20.0  # a ratio still is
    assert not bc.compare(RECORDED, now)[1]


def test_machine_kind_ignores_the_python_patch_level(bc):
    assert bc.same_kind(MACHINE, {**MACHINE, "python": "3.11.9"})
    assert not bc.same_kind(MACHINE, {**MACHINE, "python": "3.12.1"})
    assert not bc.same_kind(MACHINE, {**MACHINE, "cores": 4})


def test_missing_figures_are_listed_not_failed(bc):
    now = copy.deepcopy(RECORDED)
    del now["figures"]["run.parked_drift"]
    now["figures"]["new.figure"] = {"value": 3.0, "unit": "s"}
    rows, ok = bc.compare(RECORDED, now)
    assert ok
    assert verdicts(rows) == {"new.figure": "not recorded", "run.parked_drift": "not measured",
                              "run.sensor_per_tracker": "ok"}
    assert "not measured" in bc.format_rows(rows)


def test_the_committed_figures_are_complete(bc):
    """benchmarks/figures.json (make bench-record) names its machine and load and has every
    figure the check measures, each a positive number with a unit."""
    rec = json.loads((REPO / "benchmarks" / "figures.json").read_text())
    assert {"cpu", "cores", "python"} <= set(rec["machine"])
    assert len(rec["load"]) == 2
    names = {"tracker.step_casa", "tracker.sequence_casa", "tracker.step_per_sequence",
             "run.parked_drift", "run.sensor_per_tracker", "run.metrics_per_tracker",
             "sensor.observe_50x300", "study.cpu_per_run", "startup.robmot_help",
             "startup.import_robmot"}
    assert set(rec["figures"]) == names
    for f in rec["figures"].values():
        assert f["unit"] in ("s", "x") and f["value"] > 0


def test_the_machine_kind_and_bench_tracker_name_one_cpu(bc):
    kind = bc.machine_kind()
    import bench_tracker  # machine_kind put benchmarks/ on the path, as the scripts do

    assert kind["cpu"] == bench_tracker.cpu_model() != ""
    models = [line.split(":", 1)[1].strip() for line in
              Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("model name")] \
        if Path("/proc/cpuinfo").exists() else []
    if models:
        assert kind["cpu"] == models[0]
