"""One unit for rates (issue 28 item 4): percent in every file and printout, files written
before (fractions, no `units` field) read correctly.

tests/sim/data/units/ holds files in the formats of before, written by the code of before:
metrics-v0.json (`robmot run ghost_storm --seed 1 --set duration=3`), record-v0.json (a study's
results.d record of that run) and baseline-robmot-v1.json (the committed regress baseline of
format robmot-regress-baseline/1, before `robmot regress --update` rewrote it in percent).
The experiments' old results files there (sim-to-real-*, kitti-real-*, range-dt-*, peers-*) are
read by the experiments' own tests (tests/sim/experiments/).
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from sim.base.errors import ConfigError
from sim.metrics.units import UNITS, as_fractions, for_output, read_metrics, to_percent

DATA = Path(__file__).parents[1] / "data" / "units"
RATES_SEEN = ("HOTA", "DetA", "AssA", "MOTA", "MOTP", "IDF1", "LocA", "DetRe", "IDP")
COUNTS = ("IDSW", "FP", "FN", "MT", "ML", "TP", "Frag", "ghost_tracks_confirmed")


def test_for_output_scales_rates_only_and_states_the_unit():
    m = {"summary": {"HOTA": 0.5, "MOTA": -0.25, "IDSW": 3, "MT": 2, "reid_rate": None,
                     "drift_coverage": 0.75, "drift_mean_m": 0.4, "MOTP_m": 0.1},
         "by_range": {"0-30": {"HOTA@x": 0.1, "IDF1": 1.0}},
         "raw": {"all": {"trackeval": {"HOTA": {"HOTA": [0.5, 0.4]}}}},
         "unavailable": {"HOTA": "needs ids"}, "seed": 3, "n_frames": 10}
    out = for_output(m)
    assert out["units"] == UNITS == {"rates": "percent"}
    s = out["summary"]
    assert (s["HOTA"], s["MOTA"], s["drift_coverage"]) == (50.0, -25.0, 75.0)
    assert (s["IDSW"], s["MT"], s["drift_mean_m"], s["MOTP_m"]) == (3, 2, 0.4, 0.1)   # kept
    assert s["reid_rate"] is None and out["by_range"]["0-30"] == {"HOTA@x": 10.0, "IDF1": 100.0}
    assert out["raw"] == m["raw"] and out["unavailable"] == m["unavailable"]   # raw counts kept
    assert out["seed"] == 3 and out["n_frames"] == 10
    assert m["summary"]["HOTA"] == 0.5                                 # the input is unchanged
    assert for_output(out) == out                                      # once, never twice
    assert as_fractions(out["summary"])["HOTA"] == 0.5 and to_percent(None) is None


def test_read_metrics_converts_only_an_old_file_and_refuses_other_units():
    old = {"summary": {"HOTA": 0.5, "IDSW": 1}}
    assert read_metrics(old, "m.json")["summary"] == {"HOTA": 50.0, "IDSW": 1}
    new = for_output(old)
    assert read_metrics(new, "m.json") is new          # current: as written, whatever magnitude
    tiny = {"summary": {"HOTA": 0.5}, "units": dict(UNITS)}       # 0.5 % is a legal value
    assert read_metrics(tiny, "m.json")["summary"]["HOTA"] == 0.5
    with pytest.raises(ConfigError, match=r"m\.json: field 'units': expected .*percent.*"
                                          r"got \{'rates': 'fraction'\}"):
        read_metrics({"summary": {}, "units": {"rates": "fraction"}}, "m.json")


def test_old_metrics_json_reads_as_todays_run_folder(tmp_path, monkeypatch, capsys):
    """The committed metrics.json of before (fractions) read in today's unit equals the
    metrics.json and the `robmot run` line that the same run writes today."""
    from sim.cli import main

    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path / "cache"))
    old = json.loads((DATA / "metrics-v0.json").read_text())
    assert "units" not in old and 0 < old["summary"]["HOTA"] < 1
    conv = read_metrics(old, str(DATA / "metrics-v0.json"))
    assert main(["run", "ghost_storm", "--seed", "1", "--set", "duration=3", "--out",
                 str(tmp_path / "r"), "--quiet"]) == 0
    line = capsys.readouterr().err
    now = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert now["units"] == UNITS
    for group in ("summary", *(f"by_range.{b}" for b in now["by_range"])):
        a, b = ((d["summary"] if group == "summary" else d["by_range"][group.split(".", 1)[1]])
                for d in (conv, now))
        for k in RATES_SEEN:
            if b[k] is None:                   # undefined in a bin without boxes: both null
                assert a[k] is None, (group, k)
                continue
            assert a[k] == pytest.approx(b[k], rel=1e-12, abs=1e-12), (group, k)
        for k in COUNTS:
            assert a[k] == b[k] and isinstance(b[k], int), (group, k)
    assert now["summary"]["HOTA"] == pytest.approx(100 * old["summary"]["HOTA"], rel=1e-12)
    assert 1 < now["summary"]["HOTA"] <= 100
    assert now["raw"] == old["raw"]                     # the summed counts are unit-free
    # the run line: the same numbers, in percent, said so
    assert f"HOTA {now['summary']['HOTA']:.2f} %" in line
    assert f"MOTA {now['summary']['MOTA']:.2f} %" in line
    assert f"IDSW {now['summary']['IDSW']}," in line


def test_old_study_record_and_table_are_converted(tmp_path):
    import pyarrow as pa

    from sim.study.table import current_units, read_records, record_problem

    d = tmp_path / "study" / "results.d"
    d.mkdir(parents=True)
    shutil.copy(DATA / "record-v0.json", d / "00000000000000aa.json")
    old = json.loads((DATA / "record-v0.json").read_text())
    (rec,) = read_records(tmp_path / "study").values()
    assert "units" not in old and rec["units"] == UNITS
    assert rec["metrics"]["HOTA"] == pytest.approx(100 * old["metrics"]["HOTA"], rel=1e-12)
    assert rec["metrics"]["MOTA@0-30"] == pytest.approx(100 * old["metrics"]["MOTA@0-30"])
    assert rec["metrics"]["IDSW"] == old["metrics"]["IDSW"]
    assert rec["metrics"]["drift_max_m"] == old["metrics"]["drift_max_m"]
    assert record_problem({**old, "units": {"rates": "fraction"}}, old["run_id"]).startswith(
        "field 'units'")
    # a results.parquet of before: no robmot.units metadata, rate columns converted
    t = pa.table({"HOTA": [0.5, None], "IDSW": [1, 2], "MOTA@0-30": [0.25, 1.0],
                  "drift_mean_m": [0.3, 0.4]})
    c = current_units(t)
    assert c.column("HOTA").to_pylist() == [50.0, None]
    assert c.column("MOTA@0-30").to_pylist() == [25.0, 100.0]
    assert c.column("IDSW").to_pylist() == [1, 2] and c.column("drift_mean_m").to_pylist() == [
        0.3, 0.4]
    assert json.loads(c.schema.metadata[b"robmot.units"]) == UNITS
    assert current_units(c).column("HOTA").to_pylist() == [50.0, None]      # once
    bad = t.replace_schema_metadata({"robmot.units": json.dumps({"rates": "fraction"})})
    with pytest.raises(ConfigError, match=r"robmot\.units"):
        current_units(bad, "x/results.parquet")


def test_old_regress_baseline_reads_as_the_new_one():
    """The /1 baseline (fractions) read today gives the values and tolerances of the /2 one
    --update wrote (percent, tolerance 0.01 -> 1 point), so the verdicts are the same."""
    from sim.regress.baseline import FORMAT, check, read_baseline
    from sim.regress.suite import DEFAULT_SUITE, load_suite

    suite = load_suite()
    old = read_baseline(DATA / "baseline-robmot-v1.json", suite)
    new = read_baseline(DEFAULT_SUITE.parent / "baseline-robmot.json", suite)
    assert json.loads((DATA / "baseline-robmot-v1.json").read_text())["format"] == (
        "robmot-regress-baseline/1")
    assert FORMAT == "robmot-regress-baseline/2"
    assert len(old.expected) == len(new.expected) == 70
    for a, b in zip(old.expected, new.expected, strict=True):
        assert (a.case, a.metric) == (b.case, b.metric)
        if a.value is None:
            assert b.value is None
            continue
        assert a.value == pytest.approx(b.value, abs=2e-4), (a.case, a.metric)
        assert a.tol_abs == pytest.approx(b.tol_abs, abs=2e-4), (a.case, a.metric)
        assert a.per_seed == pytest.approx(b.per_seed, abs=2e-4), (a.case, a.metric)
        # today's run (the new baseline's values) against the old baseline: not a regression
        v = check(a, b.value, dict(zip(b.seeds, b.per_seed, strict=True))).verdict
        assert v == "ok", (a.case, a.metric, v)
    hota = next(e for e in old.expected if e.metric == "HOTA")
    assert 1 < hota.value <= 100 and hota.floor_abs == 1.0 and hota.tol_abs >= 1.0
    idsw = next(e for e in old.expected if e.metric == "IDSW")
    raw = json.loads((DATA / "baseline-robmot-v1.json").read_text())
    assert idsw.value == raw["cases"][idsw.case]["metrics"]["IDSW"]["value"]   # counts stay


def test_suite_floors_keep_their_unit(tmp_path):
    import yaml

    from sim.regress.suite import load_suite

    base = {"name": "t", "seeds": [0], "cases": [{"name": "a", "scenario": "ghost_storm",
                                                   "duration": 1.0}],
            "metrics": {"HOTA": {"floor_abs": 0.01}, "FP": {"floor_abs": 1.0}}}
    old = tmp_path / "old.yaml"
    old.write_text(yaml.safe_dump(base))                      # no units: fractions
    new = tmp_path / "new.yaml"
    new.write_text(yaml.safe_dump({**base, "units": {"rates": "percent"},
                                   "metrics": {"HOTA": {"floor_abs": 1.0},
                                               "FP": {"floor_abs": 1.0}}}))
    for p in (old, new):
        rules = {r.name: r for r in load_suite(p).metrics}
        assert rules["HOTA"].floor_abs == pytest.approx(1.0) and rules["FP"].floor_abs == 1.0
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({**base, "units": {"rates": "fraction"}}))
    with pytest.raises(ConfigError, match=r"bad\.yaml: field 'units'"):
        load_suite(bad)


def test_one_table_cell_formatter_for_both_rate_sets():
    from sim.kitti import eval3d, evaluate
    from sim.metrics.units import cell

    row = {"HOTA": 0.76514, "MT": 87.0, "IDSW": 0, "sAMOTA": 0.7782, "HOTA(0.5)": 0.80018,
           "MOTA": None}
    assert cell(row, "HOTA", {"HOTA"}) == "76.51"
    assert cell(row, "HOTA", set()) == "0"          # not a rate of this table: a count
    assert cell(row, "MOTA", {"MOTA"}) == "-" and cell(row, "FP", set()) == "-"
    # the 2D table's rates: MT is a count; the 3D table's (AB3DMOT's): MT is a share
    assert evaluate._cell(row, "MT") == "87" and eval3d._cell(row, "MT") == "8700.00"
    assert eval3d._cell(row, "sAMOTA") == "77.82" and evaluate._cell(row, "sAMOTA") == "0"
    assert eval3d._cell(row, "HOTA(0.5)") == "80.02" and evaluate._cell(row, "IDSW") == "0"


def test_read_json_keeps_a_current_file_converts_an_old_one_and_refuses_another_unit(tmp_path):
    from sim.metrics.units import read_json

    def convert(data):
        rows = data if isinstance(data, list) else data["rows"]
        return {"rows": [{"HOTA": to_percent(r["HOTA"])} for r in rows], "units": dict(UNITS)}

    p = tmp_path / "r.json"
    now = {"rows": [{"HOTA": 55.5}], "units": dict(UNITS)}
    p.write_text(json.dumps(now))
    assert read_json(p, convert) == now
    for old in ({"rows": [{"HOTA": 0.25}]}, [{"HOTA": 0.25}]):     # no units; a bare list
        p.write_text(json.dumps(old))
        assert read_json(p, convert) == {"rows": [{"HOTA": 25.0}], "units": dict(UNITS)}
    p.write_text(json.dumps({"rows": [], "units": {"rates": "fractions"}}))
    with pytest.raises(ConfigError, match="units") as exc:
        read_json(p, convert)
    assert str(p) in str(exc.value)
