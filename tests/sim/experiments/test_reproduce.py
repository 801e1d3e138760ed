"""`robmot reproduce`: the paper's KITTI validation tables on the vendored real detections."""
from __future__ import annotations

from pathlib import Path

import pytest

from sim.experiments.kitti_real import PEERS, VARIANTS, Job, jobs, run_job
from sim.experiments.kitti_val import val_sequences

REPO = Path(__file__).resolve().parents[3]


def test_jobs_cover_every_detector_variant_and_reference():
    js = jobs()
    assert len(js) == 4 * len(VARIANTS) + sum(len(d) for _, d in PEERS.values())
    assert {j.detector for j in js} == {"casa", "pointrcnn", "pvrcnn", "second"}
    assert val_sequences("casa") == val_sequences("pvrcnn")[:-1]        # CasA lacks 0019
    assert "0019" not in val_sequences("casa")


def test_one_tracker_run_and_one_reference_score_as_measured(tmp_path):
    r = run_job(Job("tracker", "pvrcnn", "robmot-no-dt"), str(tmp_path))
    assert r["frames"] == 3908 and sorted(p.name for p in (tmp_path / "pvrcnn" / "robmot-no-dt")
                                          .glob("*.txt"))[0] == "0001.txt"
    s = r["summary"]
    assert round(100 * s["HOTA"], 2) == 72.57 and s["IDSW"] == 11
    ref = run_job(Job("peer", "pvrcnn", "castrack-online"), str(tmp_path))
    # data/kitti/reference/README: CasTrack pvrcnn 77.86 / 83.12 / 25
    assert round(100 * ref["summary"]["HOTA"], 2) == 77.86
    assert round(100 * ref["summary"]["MOTA"], 2) == 83.12 and ref["summary"]["IDSW"] == 25
    assert ref["by_range"]["0-30"]["MOTA"] is not None
    # the headline's trackers are also scored in 3D (AB3DMOT's evaluation; reports/kitti_real:
    # CasTrack PV-RCNN sAMOTA 91.71 / 91.30 / 78.93, HOTA on 3D IoU 71.38)
    e = ref["eval3d"]
    assert [round(100 * e[t]["sAMOTA"], 2) for t in ("0.25", "0.5", "0.7")] == [91.71, 91.30,
                                                                               78.93]
    assert round(100 * e["HOTA"], 2) == 71.38
    assert "eval3d" not in r                  # robmot-no-dt: 2D only


@pytest.mark.slow
def test_reproduction_regenerates_the_committed_report(tmp_path):
    """The committed reports/kitti_real is what `robmot reproduce` writes, byte for byte."""
    from sim.experiments.kitti_real import run, write_report

    res = run(tmp_path / "tracks")
    path = write_report(res, tmp_path / "report", "robmot reproduce")
    assert path.read_text() == (REPO / "reports" / "kitti_real" / "README.md").read_text()
    assert (tmp_path / "report" / "fig_kitti_val_hota.png").stat().st_size > 10_000


def test_range_dt_fit_grows_with_range_and_maps_to_configs():
    from robmot.config import preset
    from sim.experiments.range_dt import dt_changes, fit_job

    fit = fit_job("pvrcnn")
    r = fit["range"]
    assert r["dt_model"] == "range" and r["dt_var_x_r2"] > 0 and r["dt_var_y_r2"] > 0
    # near the sensor the range model is below the refit constant, beyond 60 m above it
    c = fit["constant"]
    assert r["dt_var_x"] < c["dt_var_x"] < r["dt_var_x"] + r["dt_var_x_r2"] * 70 ** 2
    assert dt_changes(fit, "appendix") == {}
    cfg = preset("pvrcnn", **dt_changes(fit, "range-fit"))
    assert cfg.dt_model == "range" and cfg.dt_var_y == pytest.approx(r["dt_var_y"])
    assert preset("pvrcnn", **dt_changes(fit, "constant-fit")).dt_model == "constant"


@pytest.mark.slow
def test_range_dt_reproduction_regenerates_the_committed_report(tmp_path):
    from sim.experiments import range_dt

    res = range_dt.run(tmp_path / "tracks")
    path = range_dt.write_report(res, tmp_path / "report", "robmot reproduce range_dt")
    assert path.read_text() == (REPO / "reports" / "range_adaptive_dt" / "README.md").read_text()
