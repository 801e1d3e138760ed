"""`robmot sim-to-real`: real and replayed detections scored the same way, deterministic per
seed, a profile fitted on val refused, the visibility table, the report."""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from sim.base.errors import UserError
from sim.base.paths import REPO_ROOT
from sim.cli import main
from sim.experiments.sim_to_real import mean_ci, validate, verdicts, visibility_table, write_report

PROFILES = REPO_ROOT / "data" / "profiles"
SHORT = ["0012", "0014"]          # 184 val frames


@pytest.fixture(autouse=True)
def _own_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def test_a_profile_fitted_on_val_is_refused(tmp_path):
    d = yaml.safe_load((PROFILES / "second.yaml").read_text())
    d["source"]["sequences"] = d["source"]["sequences"] + ["0012"]
    (tmp_path / "second.yaml").write_text(yaml.safe_dump(d))
    with pytest.raises(UserError, match="never validate on what a profile was fitted on"):
        validate(("second",), seeds=2, profiles=tmp_path, work=tmp_path / "w")


def test_mean_ci():
    m, ci = mean_ci([1.0, 2.0, 3.0])
    assert m == 2.0 and ci == pytest.approx(4.303 * 1.0 / np.sqrt(3), rel=1e-3)
    assert mean_ci([5.0]) == (5.0, 0.0)


@pytest.mark.parametrize("args", [["--seeds", "1"], ["--detectors", ","], ["--workers", "0"],
                                  ["--detectors", "virconv2"]])
def test_bad_arguments_are_one_line(args, capsys):
    assert main(["sim-to-real", *args]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


@pytest.mark.slow
def test_replays_are_scored_as_real_files_and_reruns_are_identical(tmp_path):
    run = lambda w: validate(("second",), seeds=2, work=tmp_path / w, sequences=SHORT,  # noqa
                             in_sample=False, workers=1)
    a, b = run("a"), run("b")
    ea, eb = a["detectors"]["second"], b["detectors"]["second"]
    assert [s.scores for s in ea["sim"]] == [s.scores for s in eb["sim"]]
    assert [s.stats for s in ea["sim"]] == [s.stats for s in eb["sim"]]
    assert ea["sim"][0].scores != ea["sim"][1].scores           # seeds differ
    # the real arm is robmot track + robmot eval on the vendored files
    from sim.kitti.evaluate import evaluate_folder

    real = evaluate_folder(tmp_path / "a" / "second" / "real" / "robmot", split="0012,0014",
                           by_range=False)
    assert ea["real"].scores["robmot"]["HOTA"] == \
        pytest.approx(100 * real.combined.summary["HOTA"])           # percent
    v = verdicts(ea)
    assert set(v) >= {("robmot", "HOTA"), ("robmot-code", "MOTA"), ("recall", 0)}
    path = write_report(a, tmp_path / "report", "robmot sim-to-real",
                        visibility=visibility_table(["0012"]))
    text = path.read_text()
    for heading in ("## The certificate", "## Recall per range bin", "## SECOND",
                    "## Visibility against KITTI's labels"):
        assert heading in text
    assert (tmp_path / "report" / "fig_hota.png").stat().st_size > 1000


def test_a_missed_target_says_whether_the_seeds_cover_the_real_value():
    from sim.experiments.sim_to_real import METRICS, VARIANTS, Arm, _missed

    def arm(hota):          # scores in percent (sim.metrics.units), statistics as fractions
        s = {m: 50.0 for m in METRICS} | {"HOTA": hota, "MOTA": 70.0}
        return Arm({v: dict(s) for v in VARIANTS}, {"recall_by_range": [0.99, 0.9, 0.6]})

    real = arm(60.0)
    # a spread-out replay: mean 63.5 (+3.5 points), the real value inside the seeds' range
    wide = {"real": real, "sim": [arm(h) for h in (58.0, 62.0, 66.0, 68.0)],
            "real_fit": arm(55.0), "sim_fit": [arm(56.0), arm(58.0)]}
    text = " ".join(_missed({"detectors": {"second": wide}}))
    assert "misses HOTA" in text and "on its own fit sequences (2 seeds): ΔHOTA +2.00" in text
    assert "inside the replays' 95 % interval and inside their per-seed range 58.00–68.00" \
        in text
    # a tight one: outside both
    tight = {"real": real, "sim": [arm(64.0), arm(64.1), arm(63.9)]}
    text = " ".join(_missed({"detectors": {"second": tight}}))
    assert "outside the replays' 95 % interval and outside their per-seed range" in text
    assert "on its own fit sequences" not in text


def test_the_in_sample_table_gives_the_targets_on_the_fit_sequences():
    from sim.experiments.sim_to_real import METRICS, VARIANTS, Arm, _in_sample_table

    def arm(hota, mota=70.0):      # percent
        s = {m: 50.0 for m in METRICS} | {"HOTA": hota, "MOTA": mota}
        return Arm({v: dict(s) for v in VARIANTS}, {})

    near = {"real": arm(60.0), "sim": [arm(60.0)], "real_fit": arm(55.0),
            "sim_fit": [arm(56.0, 69.0), arm(55.5, 71.0), arm(56.5, 70.0)]}
    far = {"real": arm(60.0), "sim": [arm(60.0)], "real_fit": arm(55.0),
           "sim_fit": [arm(58.0), arm(59.0), arm(60.0)]}
    rows = _in_sample_table({"detectors": {"casa": near, "second": far}})
    assert "in-sample, 3 seeds" in rows[1]
    assert rows[-3].startswith("| CasA | `robmot-code` | 55.00 | +1.00 ± 1.24 | 70.00 | +0.00")
    assert rows[-3].endswith("| met |")
    assert rows[-1].startswith("| SECOND | `robmot-code` | 55.00 | +4.00 ± 2.48 |")
    assert rows[-1].endswith("| missed |")
    assert _in_sample_table({"detectors": {"casa": {"real": arm(60.0), "sim": []}}}) == []


def test_a_miss_inside_the_seeds_range_is_named_as_the_trackers_spread():
    from sim.experiments.sim_to_real import METRICS, VARIANTS, Arm, _why

    def arm(hota):          # percent
        s = {m: 50.0 for m in METRICS} | {"HOTA": hota, "MOTA": 70.0, "FP": 10.0}
        return Arm({v: dict(s) for v in VARIANTS}, {"recall_by_range": [0.99, 0.9, 0.6]})

    wide = {"real": arm(60.0), "sim": [arm(h) for h in (58.0, 62.0, 66.0, 68.0)]}
    text = " ".join(_why({"detectors": {"second": wide}}))
    assert "The tracker's own spread**: for SECOND `robmot` (real 60.00, replays 58.00–68.00)" \
        in text
    tight = {"real": arm(60.0), "sim": [arm(64.0), arm(64.1), arm(63.9)]}
    assert "own spread" not in " ".join(_why({"detectors": {"second": tight}}))


UNITS_DATA = REPO_ROOT / "tests" / "sim" / "data" / "units"
S2R_COMMAND = "robmot sim-to-real --detectors casa,second --sequences 0012,0014 --seeds 2"


def test_an_old_results_json_is_read_in_percent_and_writes_the_report_it_wrote(tmp_path):
    """sim-to-real-results-v0.json: the results.json of the code before rates were percent
    (`robmot sim-to-real --detectors casa,second --sequences 0012,0014 --seeds 2
    --no-in-sample`, scores as fractions, no `units` field), with in-sample arms added (the val
    arms' copies, HOTA and MOTA scaled) so every table is filled; sim-to-real-README-v0.md the
    report that code wrote from it (no visibility section)."""
    import json

    from sim.experiments.sim_to_real import read_results, results_json

    old = json.loads((UNITS_DATA / "sim-to-real-results-v0.json").read_text())
    assert "units" not in old
    res = read_results(UNITS_DATA / "sim-to-real-results-v0.json")
    o, n = old["detectors"]["casa"], res["detectors"]["casa"]
    assert n["real"].scores["robmot"]["HOTA"] == 100 * o["real"]["scores"]["robmot"]["HOTA"]
    assert n["sim"][1].scores["castrack"]["LocA"] == \
        100 * o["sim"][1]["scores"]["castrack"]["LocA"]
    assert n["real_fit"].scores["robmot-code"]["MOTA"] == \
        100 * o["real_fit"]["scores"]["robmot-code"]["MOTA"]
    for k in ("IDSW", "FP", "FN", "MT", "confirm_latency_frames"):       # counts stay counts
        assert n["real"].scores["robmot"][k] == o["real"]["scores"]["robmot"][k]
    assert n["real"].stats == o["real"]["stats"]       # detector statistics: fractions, as fitted
    md = (UNITS_DATA / "sim-to-real-README-v0.md").read_bytes()
    assert write_report(res, tmp_path / "a", S2R_COMMAND).read_bytes() == md
    # written again (percent, `units`) and read back: the same results, the same report
    new = tmp_path / "results.json"
    new.write_text(results_json(res) + "\n")
    data = json.loads(new.read_text())
    assert data["units"] == {"rates": "percent"}
    assert data["detectors"]["casa"]["real"]["scores"]["robmot"]["HOTA"] == \
        n["real"].scores["robmot"]["HOTA"]
    again = read_results(new)
    assert again == res
    assert write_report(again, tmp_path / "b", S2R_COMMAND).read_bytes() == md
    # the effect certificate: HOTA points as before, now with its unit
    eff_old = json.loads((UNITS_DATA / "sim-to-real-effects-v0.json").read_text())
    eff = json.loads((tmp_path / "b" / "effects.json").read_text())
    assert eff.pop("units") == {"rates": "percent"} and "units" not in eff_old
    for det, rows in eff_old["detectors"].items():
        for key, row in rows.items():
            for f in ("real", "mean", "ci"):
                assert eff["detectors"][det][key][f] == pytest.approx(row[f], rel=1e-9, abs=1e-12)
            assert eff["detectors"][det][key]["met"] == row["met"]


def test_a_results_json_in_another_unit_is_refused_naming_the_file_and_field(tmp_path):
    import json

    from sim.base.errors import ConfigError
    from sim.experiments.sim_to_real import read_results
    from sim.report.real_effects import load_certificate

    data = json.loads((UNITS_DATA / "sim-to-real-results-v0.json").read_text())
    p = tmp_path / "results.json"
    p.write_text(json.dumps(data | {"units": {"rates": "fraction"}}))
    with pytest.raises(ConfigError, match=r"results.json: field 'units': expected"):
        read_results(p)
    # the certificate: one written before (no `units`) already held HOTA points; read as is
    old = UNITS_DATA / "sim-to-real-effects-v0.json"
    assert load_certificate(old) == json.loads(old.read_text())
    committed = load_certificate(REPO_ROOT / "reports" / "sim_to_real" / "effects.json")
    assert committed["units"] == {"rates": "percent"}
    assert committed["detectors"]["casa"]["dt_robmot"]["real"] > 0.5     # points, not a fraction
    bad = tmp_path / "effects.json"
    bad.write_text(json.dumps(json.loads(old.read_text()) | {"units": "fraction"}))
    with pytest.raises(ConfigError, match="effects.json: field 'units'"):
        load_certificate(bad)
