"""Study reports: statistics by hand, a report from a small synthetic results table, skipped
sections, and the `robmot report` command's errors."""
from __future__ import annotations

import math

import numpy as np
import pytest
from study_table import write_table  # tests/support: shared with tests/system

from sim.report.occlusion import longest_interior_gap
from sim.report.stats import mean_ci, paired_difference, per_seed

PROFILES = ("virconv", "casa", "pointrcnn", "pvrcnn", "second")


# --------------------------------------------------------------------------------------------
# statistics
# --------------------------------------------------------------------------------------------
def test_mean_ci_hand_computed_on_three_values():
    iv = mean_ci([1.0, 2.0, 6.0])
    # mean 3, s² = ((−2)² + (−1)² + 3²) / 2 = 7, t(0.975, 2) = 4.302653, half = t·sqrt(7/3)
    assert iv.n == 3
    assert iv.mean == pytest.approx(3.0)
    assert iv.half == pytest.approx(4.302653 * math.sqrt(7.0 / 3.0), rel=1e-6)
    assert iv.lo == pytest.approx(3.0 - iv.half) and iv.hi == pytest.approx(3.0 + iv.half)


def test_mean_ci_drops_nulls_and_has_no_interval_for_one_value():
    iv = mean_ci([None, 4.0, float("nan")])
    assert (iv.mean, iv.half, iv.n) == (4.0, None, 1)
    assert mean_ci([]).mean is None and mean_ci([]).n == 0


def test_per_seed_averages_or_sums_within_a_seed_and_pairs_by_seed():
    rows = [{"seed": s, "g": g, "scenario": sc, "m": v}
            for s, g, sc, v in [(0, "a", "x", 1.0), (0, "a", "y", 3.0), (1, "a", "x", 5.0),
                                (0, "b", "x", 0.0), (0, "b", "y", 1.0), (1, "b", "x", 4.0)]]
    assert per_seed(rows, ("g",), "m") == {("a",): {0: 2.0, 1: 5.0}, ("b",): {0: 0.5, 1: 4.0}}
    assert per_seed(rows, ("g",), "m", "sum")[("a",)] == {0: 4.0, 1: 5.0}
    d = paired_difference({0: 2.0, 1: 5.0, 2: 9.0}, {0: 0.5, 1: 4.0})   # seed 2 unpaired
    assert d.n == 2 and d.mean == pytest.approx((1.5 + 1.0) / 2)


def test_longest_interior_gap_needs_a_visible_frame_on_both_sides():
    assert longest_interior_gap(np.array([0, 1, 1, 0, 0, 0, 1, 0, 1, 0, 0], bool)) == 3
    assert longest_interior_gap(np.array([0, 0, 1, 1], bool)) == 0


# --------------------------------------------------------------------------------------------
# a synthetic results table in the study engine's format (sim/study/table.py)
# --------------------------------------------------------------------------------------------


def _nonblank(png) -> bool:
    import matplotlib.image as mpimg

    img = mpimg.imread(png)
    return img.ndim == 3 and img.shape[0] > 100 and float(img[..., :3].std()) > 0.02


def test_report_on_a_synthetic_table_has_its_sections_and_figures(tmp_path):
    from sim.report import write_report

    recs = write_table(tmp_path / "study")
    pub = tmp_path / "published"
    path = write_report(tmp_path / "study", publish=pub)
    text = path.read_text()
    for heading in ("# Study `synthetic`", "## D_t ablation by detector profile",
                    "## Trajectory validity ablation by detector profile",
                    "## Per-tracker summary", "## HOTA and MOTA vs noise σ",
                    "## MOTA and ghosts confirmed vs ghost rate",
                    "## MOTA per range bin"):
        assert heading in text, heading
    # the paper's numbers beside ours, in the ref_analysis shape (CasA, PV-RCNN columns)
    assert "| Metric | D_t | CasA | PV-RCNN |" in text
    assert "(82.2)" in text and "(78.6)" in text          # paper HOTA Y for CasA, PV-RCNN
    assert "**Agreement with the paper**" in text
    # robmot HOTA of casa (mean over σ and ghost settings per seed), n = 3 seeds
    hota = [r["HOTA"] for r in recs if r["tracker"] == "robmot" and r["noise.profile"] == "casa"]
    assert f"{100 * np.mean(hota):.1f} ±" in text
    # no occlusion knob swept: the section says why it is skipped
    assert "skipped — no swept parameter sets an occlusion length" in text
    figs = sorted(p.name for p in (tmp_path / "study").glob("fig_*.png"))
    assert figs == ["fig_dt_ablation.png", "fig_ghost_rate.png", "fig_mota_by_range.png",
                    "fig_sigma.png", "fig_validity_ablation.png"]
    for f in figs:
        assert f"]({f})" in text
        assert _nonblank(tmp_path / "study" / f)
        assert (pub / f).is_file()
    readme = (pub / "README.md").read_text()
    assert "robmot report runs/synthetic --publish" in readme
    assert str(tmp_path) not in readme                    # no machine paths in published files


def test_missing_columns_skip_plots_with_a_note(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from sim.report import write_report

    d = tmp_path / "bare"
    d.mkdir()
    pq.write_table(pa.table({"run_id": ["a", "b"], "study": ["bare", "bare"],
                             "scenario": ["s", "s"], "tracker": ["robmot", "robmot"],
                             "seed": [0, 1], "HOTA": [0.5, 0.7], "wall_s": [1.0, 1.0]}),
                   d / "results.parquet")
    text = write_report(d).read_text()
    assert "*HOTA and MOTA vs noise σ: skipped — needs `noise.sigma_scale` swept" in text
    assert "*MOTA and ghosts confirmed vs ghost rate: skipped" in text
    assert "*MOTA per range bin: skipped — the table has no MOTA@<bin> columns" in text
    assert "| robmot | 2 | 60.0 ± " in text                # HOTA mean of 0.5 and 0.7, in %
    assert not list(d.glob("*.png"))


@pytest.mark.parametrize("make", ["missing", "empty_dir", "empty_table"])
def test_report_cli_on_a_missing_or_empty_dir_is_a_one_line_error(tmp_path, capsys, make):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from sim.cli import main

    d = tmp_path / "study"
    if make != "missing":
        d.mkdir()
    if make == "empty_table":
        pq.write_table(pa.table({"run_id": pa.array([], pa.string()),
                                 "scenario": pa.array([], pa.string()),
                                 "tracker": pa.array([], pa.string()),
                                 "seed": pa.array([], pa.int64())}), d / "results.parquet")
    assert main(["report", str(d)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("robmot report: error: ")
    assert str(d) in err


# --------------------------------------------------------------------------------------------
# paired comparisons between any two trackers; drift with its coverage
# --------------------------------------------------------------------------------------------
def _cell(text: str, section: str, row: str, column: str) -> str:
    """The cell of a Markdown table under `section` (its first table), row by first cell."""
    lines = text[text.index(section):].splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("| "))
    header = [c.strip() for c in lines[start].strip("|").split("|")]
    for ln in lines[start + 2:]:
        if not ln.startswith("| "):
            break
        cells = [c.strip() for c in ln.strip("|").split("|")]
        if cells[0] == row:
            return cells[header.index(column)]
    raise KeyError(row)


def _hand_paired(rows, metric, ref="robmot", other="nearest", key=("noise.sigma_scale",)):
    """other − ref per (scenario, key, seed), averaged per seed; mean and t half-width."""
    from scipy.stats import t

    val = {(r["tracker"], r["scenario"], r["seed"]) + tuple(r[k] for k in key): r[metric]
           for r in rows}
    by_seed = {}
    for (tr, *rest), v in val.items():
        if tr != other:
            continue
        b = val.get((ref, *rest))
        if v is not None and b is not None:
            by_seed.setdefault(rest[1], []).append(v - b)
    d = [float(np.mean(x)) for _, x in sorted(by_seed.items())]
    n = len(d)
    return float(np.mean(d)), float(t.ppf(0.975, n - 1) * np.std(d, ddof=1) / math.sqrt(n)), d


PAIRED_STUDY = {"name": "paired", "scenarios": ["prolonged_occlusion"],
                "trackers": ["robmot", "nearest"], "seeds": [0, 1, 2],
                "grid": {"noise.sigma_scale": [1.0, 2.0]}, "set": {"duration": 8.0}}


def test_paired_differences_of_a_small_study_match_the_results_table(tmp_path, monkeypatch):
    """12 runs of 80 frames: nearest against robmot (the first of `trackers:`), paired by
    (scenario, noise.sigma_scale, seed); every figure recomputed by hand from the table."""
    import pyarrow.parquet as pq

    from sim.report import write_report
    from sim.study import run_study, study_from_dict

    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "study"
    run_study(study_from_dict(PAIRED_STUDY), out, workers=1, progress=False)
    rows = pq.read_table(out / "results.parquet").to_pylist()
    text = write_report(out).read_text()
    sec = "## Paired differences between trackers"
    assert "Reference: `robmot` (the first tracker of the study's `trackers:`)" in text
    assert _cell(text, sec, "nearest", "paired runs") == "6"
    assert _cell(text, sec, "nearest", "seeds") == "3"
    # the table's rates are percent already (its robmot.units): shown as they are
    for metric, column, digits in (("HOTA", "HOTA [%]", 1), ("MOTA", "MOTA [%]", 1),
                                   ("IDSW", "IDSW", 1), ("FP", "FP", 1),
                                   ("drift_mean_m", "drift mean [m]", 2),
                                   ("drift_coverage", "drift coverage [%]", 1)):
        mean, half, _ = _hand_paired(rows, metric)
        want = f"{mean:+.{digits}f} ± {half:.{digits}f}"
        assert _cell(text, sec, "nearest", column).removesuffix(" †") == want, metric
    # the per-seed HOTA differences
    _, _, d = _hand_paired(rows, "HOTA")
    for s, v in enumerate(d):
        assert _cell(text, "Per seed, HOTA [%]", "nearest", f"seed {s}") == f"{v:+.1f}"
    # drift is shown with its coverage and the comparison is flagged (nearest keeps few hidden
    # cars: its coverage is far below robmot's)
    cov = {t: float(np.mean([np.mean([r["drift_coverage"] for r in rows
                                      if r["tracker"] == t and r["seed"] == s])
                             for s in range(3)])) for t in ("robmot", "nearest")}
    assert cov["nearest"] < 0.75 * cov["robmot"]
    assert _cell(text, sec, "nearest", "drift mean [m]").endswith(" †")
    assert (f"† `nearest` − `robmot`, drift mean [m]: drift at very different coverage: robmot "
            f"covers {cov['robmot']:.0f} % of hidden frames, nearest "
            f"{cov['nearest']:.0f} %.") in text
    summary = text[text.index("## Per-tracker summary"):text.index(sec)]
    assert "| drift mean [m] | drift coverage [%] |" in summary


def _null_table(path):
    """robmot and a plugin ('mine') that provides no HOTA and no drift (null), 2 seeds × 2
    settings; a third tracker ('wide') sweeps a setting only it has. Written as a table of
    before rates were percent (fractions, no robmot.units metadata): the report converts it."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    recs = []
    for tracker in ("robmot", "mine", "wide"):
        for sigma in (1.0, 2.0):
            for seed in (0, 1):
                for k in ((None,) if tracker != "wide" else (1, 2)):
                    base = 0.5 + 0.1 * seed + 0.01 * sigma
                    recs.append({
                        "run_id": f"{len(recs):04x}", "study": "nulls", "scenario": "s",
                        "tracker": tracker, "seed": seed, "noise.sigma_scale": sigma,
                        "wide.k": None if k is None else float(k),
                        "HOTA": None if tracker == "mine" else base + (0.02 * k if k else 0.0),
                        "MOTA": base - (0.1 if tracker == "mine" else 0.0) + 0.01 * seed * (
                            tracker == "mine"),
                        "IDSW": {"robmot": 1, "mine": 3, "wide": 2}[tracker] + seed,
                        "drift_mean_m": None if tracker == "mine" else 1.0 + 0.1 * seed,
                        "drift_coverage": {"robmot": 0.6, "mine": None, "wide": 0.46}[tracker],
                        "wall_s": 0.1})
    cols = {k: [r[k] for r in recs] for k in recs[0]}
    path.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table(cols), path / "results.parquet")
    return recs


def test_null_metrics_are_na_and_not_compared(tmp_path):
    from sim.report import write_report

    _null_table(tmp_path / "nulls")
    text = write_report(tmp_path / "nulls").read_text()
    sec = "## Paired differences between trackers"
    assert "Reference: `robmot` (the tracker of the table's first run)" in text
    assert _cell(text, sec, "mine", "HOTA [%]") == "n/a"
    assert _cell(text, sec, "mine", "drift mean [m]") == "n/a"
    # MOTA: mine − robmot = -0.1 + 0.01·seed per run: seeds -10.0 and -9.0 points, mean -9.5,
    # half = t(0.975, 1) 12.706205 × std(ddof=1) 0.7071 / sqrt(2) = 6.353
    assert _cell(text, sec, "mine", "MOTA [%]") == "-9.5 ± 6.4"
    assert _cell(text, sec, "mine", "IDSW") == "+2.0 ± 0.0"
    assert _cell(text, "## Per-tracker summary", "mine", "HOTA [%]") == "n/a"
    # wide: two runs per (scenario, sigma, seed) of robmot (its own wide.k 1, 2): averaged there
    # (HOTA + 0.02 k: +0.03 on average = +3.0 points), and said
    assert _cell(text, sec, "wide", "HOTA [%]") == "+3.0 ± 0.0"
    assert "`wide` has several runs per (scenario, parameters, seed) of `robmot` at 4 keys" in text
    # coverage 0.46 against 0.6: ratio 0.767 >= 0.75, comparable, not flagged
    assert _cell(text, sec, "wide", "drift mean [m]") == "+0.00 ± 0.00"


def test_coverage_rule():
    from sim.report.paired import coverage_note

    # coverages in percent, as the results table holds them
    assert coverage_note("a", 57.0, "b", 15.0) == (
        "drift at very different coverage: a covers 57 % of hidden frames, b 15 %")
    assert coverage_note("a", 40.0, "b", 30.0) is None               # 30 = 0.75 × 40
    assert coverage_note("a", 40.0, "b", 29.99) is not None
    assert coverage_note("a", 0.0, "b", 0.0) is None                  # no hidden frame covered
    assert coverage_note("a", None, "b", 0.3).startswith("drift coverage not available for a")


def test_paired_differences_per_scenario(tmp_path):
    """Two scenarios: the overall cell averages a seed's paired runs over both scenarios; the
    per-scenario rows pair within each."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from sim.report import write_report

    recs = []
    for scen, gap in (("a", 0.10), ("b", 0.02)):
        for tracker in ("robmot", "other"):
            for seed in (0, 1, 2):
                hota = 0.6 + 0.05 * seed - (gap + 0.01 * seed if tracker == "other" else 0.0)
                recs.append({"run_id": f"{len(recs):04x}", "study": "two", "scenario": scen,
                             "tracker": tracker, "seed": seed, "HOTA": hota, "wall_s": 0.1})
    d = tmp_path / "two"
    d.mkdir()
    pq.write_table(pa.table({k: [r[k] for r in recs] for k in recs[0]}), d / "results.parquet")
    text = write_report(d).read_text()
    sec = "## Paired differences between trackers"
    # per seed: a -(0.10 + 0.01 s), b -(0.02 + 0.01 s); overall -(0.06 + 0.01 s): -6, -7, -8
    # points, mean -7.0, half = 4.302653 * 1.0 / sqrt(3) = 2.484
    assert _cell(text, sec, "other", "HOTA [%]") == "-7.0 ± 2.5"
    per = text[text.index("Per scenario:"):]
    assert "| a | other | 3 | -11.0 ± 2.5 |" in per and "| b | other | 3 | -3.0 ± 2.5 |" in per
