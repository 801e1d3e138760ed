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
    assert round(s["HOTA"], 2) == 72.57 and s["IDSW"] == 11          # percent
    ref = run_job(Job("peer", "pvrcnn", "castrack-online"), str(tmp_path))
    # data/kitti/reference/README: CasTrack pvrcnn 77.86 / 83.12 / 25
    assert round(ref["summary"]["HOTA"], 2) == 77.86
    assert round(ref["summary"]["MOTA"], 2) == 83.12 and ref["summary"]["IDSW"] == 25
    assert ref["by_range"]["0-30"]["MOTA"] is not None
    # the headline's trackers are also scored in 3D (AB3DMOT's evaluation; reports/kitti_real:
    # CasTrack PV-RCNN sAMOTA 91.71 / 91.30 / 78.93, HOTA on 3D IoU 71.38)
    e = ref["eval3d"]
    assert [round(e[t]["sAMOTA"], 2) for t in ("0.25", "0.5", "0.7")] == [91.71, 91.30, 78.93]
    assert round(e["HOTA"], 2) == 71.38
    assert "eval3d" not in r                  # robmot-no-dt: 2D only


UNITS_DATA = REPO / "tests" / "sim" / "data" / "units"


def _unzip(name: str, tmp_path) -> Path:
    import gzip

    p = tmp_path / name.removesuffix(".gz")
    p.write_bytes(gzip.decompress((UNITS_DATA / name).read_bytes()))
    return p


def test_an_old_results_json_writes_the_committed_report(tmp_path):
    """kitti-real-results-v0.json.gz: the results.json `robmot reproduce` wrote before rates
    were percent (fractions, no `units` field), whose report is the committed
    reports/kitti_real/README.md but for the command line: read_results converts it, and the
    report written from it is the committed one byte for byte."""
    import json

    from sim.base.errors import ConfigError
    from sim.experiments.kitti_real import read_results, write_report

    old_path = _unzip("kitti-real-results-v0.json.gz", tmp_path)
    old = json.loads(old_path.read_text())
    res = read_results(old_path)
    assert "units" not in old and res["units"] == {"rates": "percent"}
    o, n = old["runs"][0], res["runs"][0]
    assert n["summary"]["HOTA"] == 100 * o["summary"]["HOTA"]
    assert n["summary"]["IDSW"] == o["summary"]["IDSW"] and n["frames"] == o["frames"]
    assert n["by_range"]["0-30"]["MOTA"] == 100 * o["by_range"]["0-30"]["MOTA"]
    with_3d = next(i for i, r in enumerate(old["runs"]) if "eval3d" in r)
    assert res["runs"][with_3d]["eval3d"]["0.5"]["sAMOTA"] == \
        100 * old["runs"][with_3d]["eval3d"]["0.5"]["sAMOTA"]
    path = write_report(res, tmp_path / "report", "robmot reproduce")
    assert path.read_bytes() == (REPO / "reports" / "kitti_real" / "README.md").read_bytes()
    # written in percent and read back: the same results
    new = tmp_path / "results.json"
    new.write_text(json.dumps(res, indent=1) + "\n")
    assert read_results(new) == res
    new.write_text(json.dumps(old | {"units": {"rates": "fraction"}}))
    with pytest.raises(ConfigError, match="results.json: field 'units'"):
        read_results(new)


@pytest.mark.slow
def test_reproduction_regenerates_the_committed_report(tmp_path):
    """The committed reports/kitti_real is what `robmot reproduce` writes, byte for byte."""
    from sim.experiments.kitti_real import run, write_report

    res = run(tmp_path / "tracks")
    assert res["units"] == {"rates": "percent"}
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


def test_an_old_range_dt_results_json_writes_the_report_the_old_code_wrote(tmp_path):
    """range-dt-results-v0.json.gz: a results.json in the format before rates were percent
    (fractions, no `units` field) — the D_t fits as fit_job makes them, eval records of
    kitti_real's format with seeded random scores, simulation rows with re-identification rates
    k/8 — and range-dt-README-v0.md the report the code before wrote from it."""
    import json

    from sim.experiments import range_dt

    old_path = _unzip("range-dt-results-v0.json.gz", tmp_path)
    old = json.loads(old_path.read_text())
    res = range_dt.read_results(old_path)
    assert "units" not in old and res["units"] == {"rates": "percent"}
    assert res["runs"][5]["summary"]["MOTA"] == 100 * old["runs"][5]["summary"]["MOTA"]
    assert res["runs"][5]["by_range"]["50-inf"]["HOTA"] == \
        100 * old["runs"][5]["by_range"]["50-inf"]["HOTA"]
    kept = [(n, o) for n, o in zip(res["runs"], old["runs"], strict=True)
            if o["measures"]["id_kept_after_gap"] is not None]
    assert all(n["measures"]["id_kept_after_gap"] == 100 * o["measures"]["id_kept_after_gap"]
               for n, o in kept)
    assert res["sim"][3]["reid_rate"]["mean"] == 100 * old["sim"][3]["reid_rate"]["mean"]
    assert res["sim"][3]["drift_mean_m"] == old["sim"][3]["drift_mean_m"]      # metres
    assert res["fits"] == old["fits"]
    path = range_dt.write_report(res, tmp_path / "report", "robmot reproduce range_dt")
    assert path.read_bytes() == (UNITS_DATA / "range-dt-README-v0.md").read_bytes()
    new = tmp_path / "results.json"
    new.write_text(json.dumps(res, indent=1) + "\n")
    assert range_dt.read_results(new) == res


def test_an_old_range_dt_run_writes_the_committed_report(tmp_path):
    """range-dt-results-real-v0.json.gz: the results.json `robmot reproduce range_dt` wrote
    before rates were percent, whose report is the committed reports/range_adaptive_dt/README.md
    but for the command line: converted on read, it writes that report byte for byte."""
    from sim.experiments import range_dt

    res = range_dt.read_results(_unzip("range-dt-results-real-v0.json.gz", tmp_path))
    assert res["units"] == {"rates": "percent"} and 0 <= res["sim"][0]["reid_rate"]["mean"] <= 100
    path = range_dt.write_report(res, tmp_path / "report", "robmot reproduce range_dt")
    assert path.read_bytes() == \
        (REPO / "reports" / "range_adaptive_dt" / "README.md").read_bytes()
