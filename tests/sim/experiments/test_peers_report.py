"""`robmot reproduce peers` (sim/experiments/peers.py) on a tiny configuration: two short studies
(the occlusion scene with two occlusion lengths, ghost storm and distant objects through the
CasA profile, two seeds, the four trackers), real KITTI val sequence 0001 on CasA, and two
replays of it. Each number the report gives is recomputed here from what it came from: the
studies' results tables, the scores of each tracker, the vendored reference files."""
from __future__ import annotations

import json
import math
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from scipy.stats import t as student_t

from sim.cli import main
from sim.experiments import peers

ROOT = Path(__file__).parents[3]
OCC = """name: peers_tiny_occ
scenarios: [occlusion_length]
trackers: [robmot, robmot-no-dt, castrack, ab3dmot]
seeds: {count: 2, start: 0}
grid:
  source.actors.1.stops.0.wait: [0, 1]
set:
  noise.profile: casa
  duration: 12.0
couple: {noise.profile: tracker.preset}
"""
STRESS = """name: peers_tiny_stress
scenarios: [distant_objects, ghost_storm]
trackers: [robmot, robmot-no-dt, castrack, ab3dmot]
seeds: {count: 2, start: 0}
grid:
  noise.profile: [casa]
set:
  duration: 6.0
couple: {noise.profile: tracker.preset}
"""


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    root = tmp_path_factory.mktemp("peers")
    (root / "occ.yaml").write_text(OCC)
    (root / "stress.yaml").write_text(STRESS)
    res = peers.run(root / "out", 2, detectors=("casa",), replay_seeds=2, sequences=("0001",),
                    studies={"peers_tiny_occ": root / "occ.yaml",
                             "peers_tiny_stress": root / "stress.yaml"})
    readme = peers.write_report(res, root / "report", "robmot reproduce peers")
    return root, res, readme


def _ci(values):
    xs = list(values)
    n = len(xs)
    m = math.fsum(xs) / n
    sd = math.sqrt(math.fsum((x - m) ** 2 for x in xs) / (n - 1))
    return m, student_t.ppf(0.975, n - 1) * sd / math.sqrt(n)


def _table(folder: Path) -> list[dict]:
    """The study's rows, rates in percent (its robmot.units metadata), as the peers experiment
    keeps them."""
    from sim.metrics.units import UNITS

    t = pq.read_table(folder / "results.parquet")
    assert json.loads(t.schema.metadata[b"robmot.units"]) == UNITS
    return t.to_pylist()


def test_the_occlusion_difference_is_the_one_in_the_results_table(done):
    root, res, _ = done
    rows = _table(root / "out" / "sim" / "peers_tiny_occ")
    assert len(rows) == 16 and {r["tracker"] for r in rows} == set(peers.TRACKERS)
    assert {r["tracker.preset"] for r in rows} == {"casa"}       # each its own CasA config
    cell = {(r["tracker"], r[peers.WAIT], r["seed"]): r for r in rows}
    for metric in ("reid_rate", "HOTA"):
        per_seed = []
        for seed in (0, 1):
            d = [cell[("robmot", w, seed)][metric] - cell[("castrack", w, seed)][metric]
                 for w in (0, 1)]
            per_seed.append(sum(d) / 2)
        mean, half = _ci(per_seed)
        got = res["sim"]["occlusion"]["paired"]["castrack"]["all"][metric]
        assert got["mean"] == pytest.approx(mean, abs=1e-12)
        assert got["half"] == pytest.approx(half, rel=1e-9)
        assert got["n"] == 2
    # per occlusion length: the mean over the two seeds of the hidden-frames setting
    w0 = res["sim"]["occlusion"]["cells"]["ab3dmot"]["0"]["drift_coverage"]["mean"]
    assert w0 == pytest.approx((cell[("ab3dmot", 0, 0)]["drift_coverage"]
                                + cell[("ab3dmot", 0, 1)]["drift_coverage"]) / 2)
    assert res["sim"]["occlusion"]["hidden"] == {"0": 19, "1": 29}


def test_the_stress_differences_and_range_bins_are_the_table_s(done):
    root, res, _ = done
    rows = _table(root / "out" / "sim" / "peers_tiny_stress")
    cell = {(r["scenario"], r["tracker"], r["seed"]): r for r in rows}
    st = res["sim"]["stress"]
    d = [cell[("ghost_storm", "robmot", s)]["ghost_tracks_confirmed"]
         - cell[("ghost_storm", "castrack", s)]["ghost_tracks_confirmed"] for s in (0, 1)]
    got = st["paired"]["castrack"]["ghost_storm"]["casa"]["ghost_tracks_confirmed"]
    assert got["mean"] == pytest.approx(sum(d) / 2)
    # pooled over the scenarios: per seed the mean of its paired runs
    d = [(cell[("ghost_storm", "robmot", s)]["HOTA"] - cell[("ghost_storm", "ab3dmot", s)]["HOTA"]
          + cell[("distant_objects", "robmot", s)]["HOTA"]
          - cell[("distant_objects", "ab3dmot", s)]["HOTA"]) / 2 for s in (0, 1)]
    mean, half = _ci(d)
    got = st["paired"]["ab3dmot"]["all"]["casa"]["HOTA"]
    assert (got["mean"], got["half"]) == (pytest.approx(mean), pytest.approx(half))
    v = [cell[("distant_objects", "castrack", s)]["MOTA@50-inf"] for s in (0, 1)]
    assert st["cells"]["distant_objects"]["castrack"]["all"]["MOTA@50-inf"]["mean"] == \
        pytest.approx(sum(v) / 2)


def test_castrack_and_ab3dmot_on_real_kitti_score_as_their_references(done):
    _, res, _ = done
    for t in peers.PEER_TRACKERS:
        ours, ref = peers.real(res, "casa", t), peers.real(res, "casa", t, "reference")
        rr = ours["reference_rows"]
        assert rr["reference"] > 100 and rr["ours"] == rr["reference"]
        assert (rr["missing"], rr["extra"], rr["conflicts"], rr["boxes_differ"]) == (0, 0, 0, 0)
        # the same rows: the same HOTA, MOTA, IDSW; the localisation scores within 1e-4 points
        # (the reference's 2D boxes are written with fewer decimals)
        for k in ("HOTA", "DetA", "AssA", "MOTA", "IDSW", "IDF1", "FP", "FN"):
            assert ours["summary"][k] == ref["summary"][k], k
        assert ours["summary"] == pytest.approx(ref["summary"], abs=1e-4)
    # the reference's HOTA scored independently here, as `robmot eval` scores a folder
    from sim.io import vendored
    from sim.kitti.evaluate import KittiEvaluation

    ev = KittiEvaluation(split="val")
    hota = ev.evaluate(vendored.reference("castrack-online", "casa"), ["0001"]).combined
    assert peers.real(res, "casa", "castrack")["summary"]["HOTA"] == \
        pytest.approx(100 * hota.summary["HOTA"], abs=1e-10)       # percent; the evaluation's
    assert res["units"] == {"rates": "percent"}                      # fractions in memory


def test_replay_differences_and_rankings(done):
    _, res, _ = done
    assert sorted(r["seed"] for r in res["replay"]) == [0, 1]
    a = peers.replay_scores(res, "casa", "robmot")
    b = peers.replay_scores(res, "casa", "castrack")
    mean, half = _ci([a[s] - b[s] for s in (0, 1)])
    got = peers.replay_diff(res, "casa", "robmot", "castrack")
    assert got["mean"] == pytest.approx(mean) and got["half"] == pytest.approx(half)
    # rank flips: by hand on made-up numbers
    fake = {"real": [{"kind": "ours", "detector": "x", "tracker": t, "summary": {"HOTA": h}}
                     for t, h in zip(peers.TRACKERS, (0.8, 0.7, 0.6, 0.5), strict=False)],
            "replay": [{"detector": "x", "seed": 0,
                        "scores": {t: {"HOTA": h} for t, h in
                                   zip(peers.TRACKERS, (0.8, 0.5, 0.6, 0.4), strict=False)}}]}
    assert peers.rank_flips(fake, "x") == [("robmot-no-dt", "castrack")]
    assert peers.ranking({"castrack": 0.5, "robmot": 0.5, "ab3dmot": 0.9}) == \
        ["ab3dmot", "robmot", "castrack"]


def test_the_report_says_the_numbers(done):
    root, res, readme = done
    text = readme.read_text()
    for head in ("## The paper's comparative claims", "## Drift and re-identification",
                 "## Distant objects: MOTA and HOTA by range bin", "## Ghost storm",
                 "## Real KITTI val and its replays", "**Conditions.** No ego poses"):
        assert head in text
    reid = res["sim"]["occlusion"]["paired"]["castrack"]["all"]["reid_rate"]
    assert f"**{reid['mean']:+.0f} ± {reid['half']:.0f} points**" in text
    ours = peers.real(res, "casa", "castrack")["summary"]
    assert f"{ours['HOTA']:.2f} / {ours['MOTA']:.2f} / {ours['IDSW']}" in text
    rd = peers.real(res, "casa", "robmot")["summary"]["HOTA"] - ours["HOTA"]
    assert f"{rd:+.2f} (RobMOT {'better' if rd > 0 else 'worse'})" in text
    pngs = sorted(p.name for p in readme.parent.glob("*.png"))
    assert pngs == ["fig_kitti.png", "fig_occlusion.png", "fig_range.png"]
    assert all((readme.parent / p).stat().st_size < 150_000 for p in pngs)


def test_the_command_takes_peers(tmp_path, capsys):
    code = main(["reproduce", "peers", "--workers", "0", "--out", str(tmp_path / "r")])
    assert code == 2 and "--workers: expected >= 1" in capsys.readouterr().err
    assert (ROOT / "scenarios" / "studies" / "peers_occlusion.yaml").is_file()
    from sim.study.spec import load_study

    for name, n in (("peers_occlusion", 120), ("peers_stress", 192)):
        study = load_study(ROOT / "scenarios" / "studies" / f"{name}.yaml")
        assert len(study.runs) == n


UNITS_DATA = ROOT / "tests" / "sim" / "data" / "units"


def test_an_old_results_json_is_converted_and_writes_the_report_it_wrote(tmp_path):
    """peers-results-v0.json.gz: the results.json of this module's tiny configuration written
    by the code before rates were percent (fractions, no `units` field); peers-README-v0.md the
    report that code wrote with it (`robmot reproduce peers`)."""
    import gzip

    from sim.base.errors import ConfigError

    old_path = tmp_path / "results.json"
    old_path.write_bytes(gzip.decompress((UNITS_DATA / "peers-results-v0.json.gz").read_bytes()))
    old = json.loads(old_path.read_text())
    res = peers.read_results(old_path)
    assert "units" not in old and res["units"] == {"rates": "percent"}
    o, n = old["real"][0], res["real"][0]
    assert n["summary"]["HOTA"] == 100 * o["summary"]["HOTA"] and n["rows"] == o["rows"]
    assert res["replay"][1]["scores"]["castrack"]["MOTA"] == \
        100 * old["replay"][1]["scores"]["castrack"]["MOTA"]
    assert res["replay"][1]["scores"]["castrack"]["IDSW"] == \
        old["replay"][1]["scores"]["castrack"]["IDSW"]
    po = old["sim"]["occlusion"]["paired"]["castrack"]["all"]
    pn = res["sim"]["occlusion"]["paired"]["castrack"]["all"]
    assert pn["reid_rate"]["mean"] == 100 * po["reid_rate"]["mean"]
    assert pn["reid_rate"]["half"] == 100 * po["reid_rate"]["half"]
    assert pn["reid_rate"]["per_seed"] == {k: 100 * v for k, v in po["reid_rate"]["per_seed"]
                                           .items()}
    assert pn["drift_mean_m"]["mean"] == po["drift_mean_m"]["mean"]            # metres
    assert pn["drift_mean_m"]["coverage"] == [100 * c for c in po["drift_mean_m"]["coverage"]]
    assert pn["drift_mean_m"]["coverage_note"] == po["drift_mean_m"]["coverage_note"]
    cs = res["sim"]["stress"]["cells"]["distant_objects"]["castrack"]["all"]
    os_ = old["sim"]["stress"]["cells"]["distant_objects"]["castrack"]["all"]
    assert cs["MOTA@50-inf"]["mean"] == 100 * os_["MOTA@50-inf"]["mean"]
    assert cs["IDSW"] == os_["IDSW"]                                           # a count
    path = peers.write_report(res, tmp_path / "report", "robmot reproduce peers")
    assert path.read_bytes() == (UNITS_DATA / "peers-README-v0.md").read_bytes()
    new = tmp_path / "new.json"
    new.write_text(json.dumps(res, indent=1) + "\n")
    assert peers.read_results(new) == res
    new.write_text(json.dumps(old | {"units": {"rates": "fraction"}}))
    with pytest.raises(ConfigError, match="new.json: field 'units'"):
        peers.read_results(new)


def test_the_report_is_the_one_the_code_before_wrote(done):
    """The same tiny configuration run now (rates in percent from the start) writes the report
    the code before wrote (peers-README-v0.md), but for the minutes it took (its first lines)."""
    _, res, readme = done
    assert res["units"] == {"rates": "percent"}

    def body(text: str) -> list[str]:
        return [line for line in text.splitlines() if not line.startswith("Regenerate:")]

    want = (UNITS_DATA / "peers-README-v0.md").read_text(encoding="utf-8")
    assert body(readme.read_text(encoding="utf-8")) == body(want)
