"""`robmot sim-to-real`: real and replayed detections scored the same way, deterministic per
seed, a profile fitted on val refused, the visibility table, the report."""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from sim.cli import main
from sim.errors import UserError
from sim.eval.sim_to_real import mean_ci, validate, verdicts, visibility_table
from sim.report.sim_to_real import write_report
from sim.scenario import REPO_ROOT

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
    from sim.eval.kitti import evaluate_folder

    real = evaluate_folder(tmp_path / "a" / "second" / "real" / "robmot", split="0012,0014",
                           by_range=False)
    assert ea["real"].scores["robmot"]["HOTA"] == pytest.approx(real.combined.summary["HOTA"])
    v = verdicts(ea)
    assert set(v) >= {("robmot", "HOTA"), ("robmot-code", "MOTA"), ("recall", 0)}
    path = write_report(a, visibility_table(["0012"]), tmp_path / "report", "robmot sim-to-real")
    text = path.read_text()
    for heading in ("## The certificate", "## Recall per range bin", "## SECOND",
                    "## Visibility against KITTI's labels"):
        assert heading in text
    assert (tmp_path / "report" / "fig_hota.png").stat().st_size > 1000
