"""`robmot regress`: the committed suite passes against the committed baseline, degraded
trackers fail it, numbers are identical run to run, bad baseline files give one clear error,
JUnit XML parses, and the pytest plugin works in a user's test suite."""
from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from sim.base.errors import ConfigError
from sim.cli import SUBCOMMANDS, main
from sim.pytest_plugin import Testbed, assert_metrics, testbed  # noqa: F401 (the fixture)
from sim.regress import DEFAULT_BASELINE, format_table, load_suite, read_baseline, regress
from sim.regress.baseline import Expected, check, derive_tolerance, paired_verdict, verdict
from sim.regress.suite import SuiteResult, run_suite

pytest_plugins = ["pytester"]

ROOT = Path(__file__).parents[3]
TINY = {
    "name": "tiny",
    "seeds": [0, 1],
    "cases": [{"name": "ghosts", "scenario": "ghost_storm", "duration": 4.0},
              {"name": "occl", "scenario": "prolonged_occlusion", "duration": 4.0, "seeds": [2]}],
    "tolerance": {"k_se": 2.0},
    "metrics": {"HOTA": {"floor_abs": 0.01}, "FP": {"floor_abs": 1.0, "rel": 0.02},
                "reid_rate": {"floor_abs": 0.02}, "ghost_frames_reported": {"floor_abs": 1.0}},
}


@pytest.fixture(autouse=True)
def _cli_and_cache(tmp_path_factory, monkeypatch):
    # `regress` is called through the real CLI entry point, registered here until the lead
    # adds it to sim/cli/__init__.py's SUBCOMMANDS
    monkeypatch.setitem(SUBCOMMANDS, "regress", ("sim.cli.regress", "regression suite"))
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> tuple[Path, Path]:
    """A 3-run suite and the baseline `--update` writes for it."""
    d = tmp_path_factory.mktemp("tiny")
    suite = d / "suite.yaml"
    suite.write_text(yaml.safe_dump(TINY, sort_keys=False))
    base = d / "baseline.json"
    mp = pytest.MonkeyPatch()
    mp.setitem(SUBCOMMANDS, "regress", ("sim.cli.regress", "regression suite"))
    try:
        assert main(["regress", "--suite", str(suite), "--baseline", str(base), "--update"]) == 0
    finally:
        mp.undo()
    return suite, base


def cli(*args) -> int:
    return main(["regress", *map(str, args)])


# --------------------------------------------------------------------------------------------
# the committed suite and baseline (this is how .ci/run runs the regression check)
# --------------------------------------------------------------------------------------------
def test_committed_suite_passes_against_committed_baseline(capsys):
    suite = load_suite()
    base = read_baseline(DEFAULT_BASELINE, suite)
    assert base.tracker == "robmot"
    names = {c.name for c in suite.cases}
    assert {"prolonged_occlusion", "distant_objects", "ghost_storm", "parked_drift"} <= names
    assert cli() == 0
    out = capsys.readouterr().out
    n = len(suite.cases) * len(suite.metrics)
    assert f"{n} checks, 0 regressed" in out
    assert "REGRESSED" not in out


def test_committed_baseline_is_what_update_writes():
    """Tolerances in the file follow its rule: abs = max(floor, k_se * std / sqrt(n))."""
    suite = load_suite()
    data = json.loads(DEFAULT_BASELINE.read_text())
    rules = {r.name: r for r in suite.metrics}
    for case, c in data["cases"].items():
        for m, e in c["metrics"].items():
            vals = [v for v in e["per_seed"] if v is not None]
            if vals:
                assert e["value"] == pytest.approx(sum(vals) / len(vals), abs=2e-6)
            tol, std = derive_tolerance(
                e["per_seed"], rules[m].floor_abs, rules[m].rel, suite.k_se
            )
            assert e["tolerance"] == pytest.approx(tol, abs=2e-6), (case, m)
            assert e["direction"] == rules[m].direction


@pytest.mark.parametrize("tracker, cases", [
    ("robmot-no-validity", ["ghost_storm"]),        # ghosts confirmed and reported
    ("robmot-no-dt", ["parked_drift"]),             # drift of coasting parked cars
])
def test_degraded_tracker_fails_against_robmot_baseline(tracker, cases, tmp_path, capsys):
    xml = tmp_path / "r.xml"
    args = ["--tracker", tracker, "--junit", xml]
    for c in cases:
        args += ["--case", c]
    assert cli(*args) == 1
    out = capsys.readouterr().out
    assert "REGRESSED" in out
    root = ET.parse(xml).getroot()
    assert root.tag == "testsuites" and int(root.get("failures")) > 0
    fails = root.findall(".//testcase/failure")
    assert len(fails) == int(root.get("failures")) == out.count("REGRESSED")
    failed_metrics = {
        tc.get("name") for tc in root.iter("testcase") if tc.find("failure") is not None
    }
    key = {"robmot-no-validity": "ghost_frames_reported", "robmot-no-dt": "drift_mean_m"}[tracker]
    assert key in failed_metrics
    assert all(f.get("message") and "baseline" in f.get("message") for f in fails)


@pytest.mark.slow
@pytest.mark.parametrize("tracker", ["robmot-no-validity", "robmot-no-dt"])
def test_degraded_tracker_fails_the_whole_suite(tracker):
    report = regress(tracker)
    assert not report.passed
    # it fails in more than one scenario, not by one unlucky metric
    assert len({c.case for c in report.failed}) >= 3


# --------------------------------------------------------------------------------------------
# comparison rule (hand-computed)
# --------------------------------------------------------------------------------------------
def _e(value, direction, a=0.0, r=0.0):
    return Expected("c", "m", value, direction, a, r)


@pytest.mark.parametrize("e, now, want", [
    (_e(0.5, "higher_better", 0.05), 0.9, "better"),       # a gain never fails
    (_e(0.5, "higher_better", 0.05), 0.46, "ok"),          # within the allowed drop
    (_e(0.5, "higher_better", 0.05), 0.44, "REGRESSED"),
    (_e(10.0, "lower_better", 1.0), 0.0, "better"),
    (_e(10.0, "lower_better", 1.0), 10.9, "ok"),
    (_e(10.0, "lower_better", 1.0), 11.2, "REGRESSED"),
    (_e(100.0, "lower_better", 1.0, 0.05), 104.0, "ok"),   # rel: allowed 5 > abs 1
    (_e(100.0, "lower_better", 1.0, 0.05), 105.5, "REGRESSED"),
    (_e(0.5, "higher_better", 0.0), 0.5, "ok"),            # zero tolerance: equal is fine
    (_e(0.5, "higher_better", 0.05), None, "REGRESSED"),   # undefined now
    (_e(None, "higher_better", 0.05), 0.3, "n/a"),         # undefined in the baseline
])
def test_verdict_is_direction_aware(e, now, want):
    assert verdict(e, now) == want


# the paired rule: per-seed differences now - baseline (hand-computed) ----------------------
SEEDS = (0, 1, 2, 3, 4)


def _pe(per_seed, direction="higher_better", floor=0.01, rel=0.0, k_se=2.0):
    """An Expected as read_baseline builds it, its unpaired tolerance as --update derives it."""
    tol, _ = derive_tolerance(list(per_seed), floor, rel, k_se)
    return Expected("c", "m", sum(per_seed) / len(per_seed), direction, tol["abs"], tol["rel"],
                    floor, SEEDS, tuple(per_seed))


def _now(e, diffs):
    return {s: round(b + d, 6) for s, b, d in zip(e.seeds, e.per_seed, diffs, strict=False)}


def _check(e, diffs):
    now = _now(e, diffs)
    return check(e, sum(now.values()) / len(now), now)


HOTA_BASE = [0.30, 0.40, 0.50, 0.35, 0.45]   # std sqrt(0.025 / 4): 2 SE = 0.0707 (floor 0.01)
FP_BASE = [2.0, 30.0, 8.0, 15.0, 0.0]        # std sqrt(588 / 4) = 12.124: 2 SE = 10.844


@pytest.mark.parametrize("diffs, direction, want, worse, why", [
    ([0.0] * 5, "higher_better", "ok", 0, None),                          # the same tracker
    ([0.02, -0.03, 0.01, -0.02, 0.0], "higher_better", "ok", 2, None),     # ± seed noise
    ([-0.009, -0.005, -0.008, -0.002, -0.009], "higher_better", "ok", 0, None),  # within noise
    # every seed lower by more than the floor 0.01: the sign condition (checked first), though
    # one seed's loss (0.5) widens the t-interval of the mean past zero (mean -0.1116,
    # half 0.2696)
    ([-0.011, -0.012, -0.015, -0.02, -0.5], "higher_better", "REGRESSED", 5, "seeds"),
    ([0.011, 0.012, 0.015, 0.02, 0.011], "higher_better", "better", 0, "seeds"),
    # four seeds beyond the noise, one within: mean -0.0124, s = sqrt(4.12e-5 / 4) = 0.003209,
    # half = 2.776445 * 0.003209 / sqrt(5) = 0.003985: interval (-0.0164, -0.0084) below 0
    ([-0.011, -0.012, -0.015, -0.016, -0.008], "higher_better", "REGRESSED", 4, "ci"),
    # lower_better, one seed better: mean gain -2.7, s = sqrt(17.8 / 4) = 2.1095,
    # half = 2.776445 * 2.1095 / sqrt(5) = 2.6193, interval (-5.32, -0.08) below 0
    ([3.0, 4.0, 5.0, 2.0, -0.5], "lower_better", "REGRESSED", 4, "ci"),
    # the same with a larger opposite seed: mean -2.2, s = sqrt(38.8 / 4) = 3.1145,
    # half = 3.8671: the interval (-6.07, 1.67) holds 0, not every seed is worse, and +2.2 is
    # within the seed-spread tolerance 10.844
    ([3.0, 4.0, 5.0, 2.0, -3.0], "lower_better", "ok", 4, None),
    # heavy tail (robmot-no-dt's drift on ghost_storm looks like this): four seeds far worse,
    # one better; the t-interval (mean +22.0, half 41.66) holds 0, but +22.0 per run is beyond
    # the tolerance 10.844 that the seed spread allows: fails as before pairing
    ([20.0, 9.0, 5.0, 80.0, -4.0], "lower_better", "REGRESSED", 4, "mean"),
])
def test_paired_rule_hand_computed(diffs, direction, want, worse, why):
    hb = direction == "higher_better"
    e = _pe(HOTA_BASE if hb else FP_BASE, direction, floor=0.01 if hb else 1.0)
    assert e.allowed() == pytest.approx(0.070711 if hb else 10.844, abs=1e-3)
    assert paired_verdict(e, diffs) == (want, worse, why)
    c = _check(e, diffs)
    assert c.paired and c.verdict == want and c.n_pairs == 5 and c.n_worse == worse
    assert c.why == why
    assert c.diff == pytest.approx(sum(diffs) / 5, abs=1e-6)


def test_paired_interval_and_table_on_the_issues_distant_objects_example():
    """Issue 23: a gate change lowered distant_objects HOTA on every one of 5 seeds by 2.0 to
    4.4 points (mean -3.0) and the old rule said ok; per seed the loss is beyond the 1-point
    floor on every seed, and the t-interval of the mean lies below zero too."""
    e = _pe([0.25, 0.35, 0.45, 0.30, 0.48])
    assert e.allowed() == pytest.approx(0.087316, abs=1e-6)  # 2 * std / sqrt(5), std 0.097622
    d = [-0.020, -0.026, -0.030, -0.030, -0.044]
    now = _now(e, d)
    assert verdict(e, sum(now.values()) / 5) == "ok"        # the old rule: -3.0 within 8.7
    c = _check(e, d)
    # mean -0.030; s = sqrt((1e-4 + 1.6e-5 + 1.96e-4) / 4) = 0.0088318;
    # half = t(0.975, 4) 2.776445 * 0.0088318 / sqrt(5) = 0.010966
    assert c.verdict == "REGRESSED" and c.n_worse == 5 and c.allowed == 0.01
    assert c.diff == pytest.approx(-0.030, abs=1e-9)
    assert c.half == pytest.approx(0.010966, abs=1e-6)
    row = format_table([c]).splitlines()[2].split()
    assert row[:9] == ["c", "m", "0.3660", "0.3360", "-0.03", "±", "0.011", "0.01", "5/5"]
    assert row[9:] == ["REGRESSED", "paired:", "every", "seed"]
    assert "paired over 5 seeds: now - baseline -0.03 ± 0.011, 5/5 seeds worse" in c.message()


def test_the_issues_dense_traffic_example_fails():
    """IDF1 fell 5.3 points on every seed: the old tolerance 2 SE = 7.6 points let it pass."""
    e = _pe([0.60, 0.70, 0.78, 0.65, 0.80])
    assert e.allowed() == pytest.approx(0.075789, abs=1e-6)   # std sqrt(0.02872 / 4) = 0.084735
    now = _now(e, [-0.053] * 5)
    assert verdict(e, sum(now.values()) / 5) == "ok"
    c = check(e, sum(now.values()) / 5, now)
    assert (c.verdict, c.n_worse, c.half) == ("REGRESSED", 5, pytest.approx(0.0, abs=1e-9))


def test_without_pairing_the_unpaired_rule_applies_and_says_why():
    e = _pe([0.30, 0.40, 0.50, 0.35, 0.45])
    no_seeds = Expected(**{**e.__dict__, "per_seed": None})
    now = _now(e, [-0.02] * 5)
    mean = sum(now.values()) / 5
    c = check(no_seeds, mean, now)
    assert not c.paired and c.unpaired == "the baseline has no per_seed" and c.verdict == "ok"
    assert c.allowed == e.allowed() and c.diff == pytest.approx(-0.02, abs=1e-6)
    other = check(e, mean, {s + 10: v for s, v in now.items()})
    assert other.unpaired.startswith("seeds differ (baseline [0, 1, 2, 3, 4], now [10,")
    line = format_table([c]).splitlines()[2]
    assert "-0.02 (means)" in line and "unpaired (the baseline has no per_seed): mean may " \
        "move -0.07071" in line   # 2 * sqrt(0.025 / 4) / sqrt(5)
    # undefined now on every seed: still a regression; undefined in the baseline: n/a
    assert check(e, None, {s: None for s in SEEDS}).verdict == "REGRESSED"
    none = Expected(**{**e.__dict__, "value": None, "per_seed": (None,) * 5})
    assert check(none, mean, now).verdict == "n/a"


def test_partly_undefined_seeds_pair_on_the_seeds_both_have():
    e = _pe([0.30, 0.40, 0.50, 0.35, 0.45])
    e = Expected(**{**e.__dict__, "per_seed": (0.30, None, 0.50, 0.35, 0.45), "value": 0.4})
    now = {0: 0.28, 1: 0.9, 2: 0.48, 3: None, 4: 0.43}           # pairs: seeds 0, 2, 4
    c = check(e, 0.5225, now)
    assert c.n_pairs == 3 and c.n_worse == 3 and c.verdict == "REGRESSED"


def test_drift_coverage_is_shown_beside_drift():
    res = SuiteResult("robmot", {"k": {0: {"drift_mean_m": 1.0, "HOTA": 0.5,
                                           "drift_coverage": 0.4}}})
    es = [Expected("k", m, v, d, 0.0, 0.0, 0.0, (0,), (v,)) for m, v, d in (
        ("drift_mean_m", 1.0, "lower_better"), ("HOTA", 0.5, "higher_better"),
        ("drift_coverage", 0.4, "higher_better"))]
    from sim.regress.baseline import Baseline, compare

    rows = format_table(compare(Baseline("b", "robmot", tuple(es)), res)).splitlines()[2:]
    assert [r.split()[1] for r in rows] == ["drift_mean_m", "drift_coverage", "HOTA"]


def test_tolerance_from_seed_spread():
    tol, std = derive_tolerance([1.0, 2.0, 3.0, None], floor_abs=0.1, rel=0.01, k_se=2.0)
    assert std == pytest.approx(1.0)                        # ddof=1 over the 3 defined values
    assert tol == {"abs": round(2 / math.sqrt(3), 6), "rel": 0.01}
    tol, _ = derive_tolerance([4.0, 4.0], floor_abs=0.5, rel=0.0, k_se=2.0)
    assert tol["abs"] == 0.5                                # no spread: the floor


# --------------------------------------------------------------------------------------------
# determinism, --update
# --------------------------------------------------------------------------------------------
def test_two_runs_give_identical_numbers(tiny, tmp_path, monkeypatch):
    suite = load_suite(tiny[0])
    a = run_suite(suite, "robmot")                           # truth cache cold (fresh dir)
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path / "other-cache"))
    b = run_suite(suite, "robmot", workers=2)                # another cache, two processes
    c = run_suite(suite, "robmot")                           # warm cache
    assert a.summaries == b.summaries == c.summaries
    assert set(a.summaries) == {"ghosts", "occl"} and set(a.summaries["ghosts"]) == {0, 1}
    assert a.summaries["ghosts"][0] != a.summaries["ghosts"][1]   # seeds do differ


def test_update_rewrites_only_when_asked_and_is_reproducible(tiny, tmp_path, capsys):
    suite, base = tiny
    before = base.read_bytes()
    assert cli("--suite", suite, "--baseline", base) == 0   # a check never writes
    assert base.read_bytes() == before
    again = tmp_path / "again.json"
    assert cli("--suite", suite, "--baseline", again, "--update") == 0
    assert again.read_bytes() == before                       # byte-identical rerun
    assert not list(tmp_path.glob(".again.json.*"))           # no temporary left behind
    data = json.loads(before)
    assert data["tracker"] == "robmot" and "tolerance_rule" in data
    hota = data["cases"]["ghosts"]["metrics"]["HOTA"]
    assert hota["direction"] == "higher_better" and hota["n"] == 2 and "how" in hota
    assert cli("--suite", suite, "--baseline", again, "--update", "--case", "ghosts") == 2


# --------------------------------------------------------------------------------------------
# baselines per tracker
# --------------------------------------------------------------------------------------------
PLUGIN = "sim.trackers.nearest:make_tracker"        # a `package.module:factory` tracker


def test_tracker_slug_and_own_baseline_path():
    import sim.regress as r

    assert r.tracker_slug("mytrack.cvkf:make_tracker") == "mytrack.cvkf-make_tracker"
    assert r.tracker_slug("robmot-no-dt") == "robmot-no-dt"
    assert r.tracker_slug("a b/../c::d") == "a-b-..-c-d"
    assert r.own_baseline("robmot") == r.DEFAULT_BASELINE
    assert r.own_baseline("mytrack.cvkf:make_tracker").name == \
        "baseline-mytrack.cvkf-make_tracker.json"


@pytest.fixture
def suite_dir(tiny, tmp_path, monkeypatch):
    """scenarios/regress/ stand-in holding robmot's (tiny) baseline as baseline-robmot.json."""
    import sim.regress as r

    d = tmp_path / "regress"
    d.mkdir()
    (d / "baseline-robmot.json").write_bytes(tiny[1].read_bytes())
    monkeypatch.setattr(r, "SUITE_DIR", d)
    monkeypatch.setattr(r, "DEFAULT_BASELINE", d / "baseline-robmot.json")
    return d


def test_update_writes_the_trackers_own_baseline(tiny, suite_dir, capsys):
    robmot_before = (suite_dir / "baseline-robmot.json").read_bytes()
    assert cli("--suite", tiny[0], "--tracker", PLUGIN, "--update", "--quiet") == 0
    out = capsys.readouterr().out
    own = suite_dir / "baseline-sim.trackers.nearest-make_tracker.json"
    assert f"wrote {own}" in out                             # says which file
    assert json.loads(own.read_text())["tracker"] == PLUGIN
    assert (suite_dir / "baseline-robmot.json").read_bytes() == robmot_before
    # without --update the plugin is now checked against its own file, without a note
    assert cli("--suite", tiny[0], "--tracker", PLUGIN) == 0
    cap = capsys.readouterr()
    assert f"vs {own}: 8 checks, 0 regressed" in cap.out and "comparing" not in cap.err


def test_a_tracker_without_its_own_baseline_is_compared_with_robmots(tiny, suite_dir, capsys):
    assert cli("--suite", tiny[0], "--tracker", "robmot-no-validity") == 1
    cap = capsys.readouterr()
    robmot = suite_dir / "baseline-robmot.json"
    assert cap.err.strip().splitlines()[0] == (
        f"note: comparing robmot-no-validity against robmot's baseline ({robmot}); `--update` "
        f"writes its own ({suite_dir / 'baseline-robmot-no-validity.json'})")
    assert f"vs {robmot}:" in cap.out and "REGRESSED" in cap.out
    assert not (suite_dir / "baseline-robmot-no-validity.json").exists()


def test_update_refuses_another_trackers_baseline_unless_forced(tiny, tmp_path, capsys):
    base = tmp_path / "b.json"
    base.write_bytes(tiny[1].read_bytes())                   # robmot's
    before = base.read_bytes()
    assert cli("--suite", tiny[0], "--baseline", base, "--tracker", "robmot-no-dt",
               "--update") == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and base.read_bytes() == before
    assert f"--baseline {base}: holds the baseline of tracker 'robmot', not 'robmot-no-dt'; " \
           "not replaced (add --force to replace it, or omit --baseline to write " in err
    assert cli("--suite", tiny[0], "--baseline", base, "--force") == 2     # only with --update
    assert "--force only applies to --update" in capsys.readouterr().err
    assert cli("--suite", tiny[0], "--baseline", base, "--tracker", "robmot-no-dt",
               "--update", "--force", "--quiet") == 0
    cap = capsys.readouterr()
    assert "replaced tracker 'robmot''s baseline" in cap.err and f"wrote {base}" in cap.out
    assert json.loads(base.read_text())["tracker"] == "robmot-no-dt"


def test_yaml_baseline_round_trip(tiny, tmp_path):
    y = tmp_path / "b.yaml"
    assert cli("--suite", tiny[0], "--baseline", y, "--update") == 0
    assert yaml.safe_load(y.read_text()) == json.loads(tiny[1].read_text())
    assert cli("--suite", tiny[0], "--baseline", y) == 0


# --------------------------------------------------------------------------------------------
# bad baseline files: one clear error naming the file and the field, exit code 2
# --------------------------------------------------------------------------------------------
def _edit(data, path, value):
    *head, last = path
    node = data
    for k in head:
        node = node[k]
    if value is KeyError:
        del node[last]
    else:
        node[last] = value


@pytest.mark.parametrize("path, value, field", [
    (("cases", "ghosts", "metrics", "HOTA", "value"), KeyError, "cases.ghosts.metrics.HOTA.value"),
    (("cases", "ghosts", "metrics", "HOTA", "value"), "0.5", "cases.ghosts.metrics.HOTA.value"),
    (("cases", "ghosts", "metrics", "FP", "tolerance", "abs"), [1],
     "cases.ghosts.metrics.FP.tolerance.abs"),
    (("cases", "ghosts", "metrics", "FP", "tolerance", "rel"), -0.1,
     "cases.ghosts.metrics.FP.tolerance.rel"),
    (("cases", "ghosts", "metrics", "FP", "tolerance"), {}, "cases.ghosts.metrics.FP.tolerance"),
    (("cases", "ghosts", "metrics", "HOTA", "direction"), "lower_better",
     "cases.ghosts.metrics.HOTA.direction"),
    (("cases", "ghosts", "metrics", "HOTA", "direction"), KeyError,
     "cases.ghosts.metrics.HOTA.direction"),
    (("cases", "ghosts", "metrics", "SPEED"), {"value": 1}, "cases.ghosts.metrics.SPEED"),
    (("cases", "ghosts", "metrics", "MOTA"), {"value": 1}, "cases.ghosts.metrics.MOTA"),
    (("cases", "ghosts", "metrics", "reid_rate"), KeyError, "cases.ghosts.metrics.reid_rate"),
    # the paired rule compares per_seed: a value that is not their mean is a hand edit
    (("cases", "ghosts", "metrics", "HOTA", "value"), 0.99, "cases.ghosts.metrics.HOTA.value"),
    (("cases", "ghosts", "metrics", "HOTA", "per_seed"), [0.5],
     "cases.ghosts.metrics.HOTA.per_seed"),
    (("cases", "ghosts", "metrics", "HOTA", "per_seed"), [0.5, "x"],
     "cases.ghosts.metrics.HOTA.per_seed"),
    (("cases", "highway"), {"seeds": [0]}, "cases.highway"),
    (("cases", "occl"), KeyError, "cases.occl"),
    (("cases", "ghosts", "seeds"), [0, 1, 2], "cases.ghosts.seeds"),
    (("cases", "ghosts", "duration"), 8.0, "cases.ghosts.duration"),
    (("cases", "ghosts"), [1, 2], "cases.ghosts"),
    (("cases",), KeyError, "cases"),
    (("format",), "v0", "format"),
    (("tracker",), 3, "tracker"),
    (("colour",), "red", "colour"),
])
def test_bad_baseline_field(tiny, tmp_path, capsys, path, value, field):
    data = json.loads(tiny[1].read_text())
    _edit(data, path, value)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    assert cli("--suite", tiny[0], "--baseline", bad) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert str(bad) in err and f"field '{field}'" in err, err


@pytest.mark.parametrize("name, text, field", [
    ("missing.json", None, "<file>"),
    ("b.json", "{\"format\": \"robmot-regress-baseline/1\",\n  \"cases\": [1,", "<JSON line 2>"),
    ("b.json", "format: yaml-in-a-json-file\n", "<JSON line 1>"),
    ("b.yaml", "cases: {ghosts: [unclosed\n", "<YAML line 2>"),
    ("b.yaml", "- just\n- a list\n", "<top level>"),
    ("b.json", "", "<JSON line 1>"),
])
def test_bad_baseline_file(tiny, tmp_path, capsys, name, text, field):
    p = tmp_path / name
    if text is not None:
        p.write_text(text)
    assert cli("--suite", tiny[0], "--baseline", p) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(p) in err and f"field '{field}'" in err, err


def test_bad_arguments_and_suite(tiny, tmp_path, capsys):
    assert cli("--suite", tiny[0], "--baseline", tiny[1], "--tracker", "nope") == 2
    assert "unknown tracker 'nope'" in capsys.readouterr().err
    assert cli("--suite", tiny[0], "--baseline", tiny[1], "--case", "nope") == 2
    assert "nope" in capsys.readouterr().err
    s = tmp_path / "s.yaml"
    s.write_text(yaml.safe_dump({**TINY, "metrics": {"SPEED": {}}}))
    with pytest.raises(ConfigError, match=r"field 'metrics\.SPEED'"):
        load_suite(s)
    s.write_text(yaml.safe_dump({**TINY, "seeds": [0, 0]}))
    with pytest.raises(ConfigError, match=r"field 'seeds'"):
        load_suite(s)


def test_junit_xml_one_testcase_per_case_and_metric(tiny, tmp_path):
    xml = tmp_path / "j" / "r.xml"
    assert cli("--suite", tiny[0], "--baseline", tiny[1], "--junit", xml) == 0
    root = ET.parse(xml).getroot()
    cases = root.findall("testsuite")
    assert [c.get("name") for c in cases] == ["regress.ghosts", "regress.occl"]
    tcs = root.findall(".//testcase")
    assert len(tcs) == int(root.get("tests")) == 2 * len(TINY["metrics"])
    assert int(root.get("failures")) == 0 and not root.findall(".//failure")
    assert {t.get("classname") for t in tcs} == {"regress.ghosts", "regress.occl"}
    # a regression shows as a failure with its message: tighten a baseline value by hand
    data = json.loads(tiny[1].read_text())
    hota = data["cases"]["occl"]["metrics"]["HOTA"]
    hota["value"] += 50.0                                     # points: rates are percent
    hota["per_seed"] = [v + 50.0 for v in hota["per_seed"]]  # compared seed by seed
    b = tmp_path / "tight.json"
    b.write_text(json.dumps(data))
    assert cli("--suite", tiny[0], "--baseline", b, "--junit", xml) == 1
    root = ET.parse(xml).getroot()
    (f,) = root.findall(".//failure")
    assert root.get("failures") == "1" and "occl HOTA" in f.get("message")


# --------------------------------------------------------------------------------------------
# the pytest plugin
# --------------------------------------------------------------------------------------------
def test_testbed_fixture_runs_and_asserts(testbed):  # noqa: F811  (the imported fixture)
    assert isinstance(testbed, Testbed)
    s = testbed.run("ghost_storm", tracker="robmot", seed=1, duration=4)
    assert s == testbed.run("ghost_storm", seed=1, overrides=["duration=4"])
    # an override reaches the run (misses: the fitted SECOND profile's ghosts seldom make a
    # track in 4 s, so a ghost knob may leave the summary as it was)
    assert s != testbed.run("ghost_storm", seed=1, duration=4, noise__miss_rate=0.3)
    assert_metrics(s, HOTA=(">=", 0.0), FP=("<=", s["FP"]))
    # rates in percent, as metrics.json has them; counts as counts
    frac = testbed.result("ghost_storm", seed=1, duration=4).metrics["summary"]
    assert s["HOTA"] == pytest.approx(100 * frac["HOTA"], rel=1e-12) and s["FP"] == frac["FP"]
    with pytest.raises(AssertionError, match=r"HOTA = .*expected > 100.*NOPE: not in the "
                                             r"summary"):
        assert_metrics(s, HOTA=(">", 100), NOPE=("==", 1))      # percent: never above 100
    with pytest.raises(TypeError):
        assert_metrics(s, HOTA=0.5)


def test_testbed_regress_with_a_tracker_class(testbed, tiny):  # noqa: F811  (the imported fixture)
    from sim.trackers import RobmotAdapter

    class NoValidity(RobmotAdapter):     # the protocol: settings as keyword arguments
        def __init__(self, preset_name="second", dt=0.1):
            from robmot import preset

            super().__init__("no-validity", preset(preset_name, use_validity=False, dt=dt))

    assert testbed.regress("robmot", suite=tiny[0], baseline=tiny[1]).passed
    report = testbed.regress(NoValidity, suite=tiny[0], baseline=tiny[1], workers=2)
    assert report.result.tracker == "NoValidity" and not report.passed
    assert "ghost_frames_reported" in {c.metric for c in report.failed}
    assert "REGRESSED" in report.table()


def test_plugin_in_a_user_suite(pytester):
    pytester.makeconftest('pytest_plugins = ["sim.pytest_plugin"]\n')
    pytester.makepyfile(test_user='''
        from sim.pytest_plugin import assert_metrics
        from sim.trackers import RobmotAdapter

        class NoValidity(RobmotAdapter):    # "my tracker": settings as keyword arguments
            def __init__(self, preset_name="second", dt=0.1):   # ghost_storm's preset
                from robmot import preset

                super().__init__("no-validity", preset(preset_name, use_validity=False, dt=dt))

        def test_class_equals_the_registered_variant(testbed):
            mine = testbed.run("ghost_storm", tracker=NoValidity, duration=4)
            assert mine == testbed.run("ghost_storm", tracker="robmot-no-validity", duration=4)

        def test_robmot_keeps_ghosts_out(testbed):
            s = testbed.run("ghost_storm", duration=4)
            assert_metrics(s, ghost_tracks_confirmed=("<=", 1), MOTA=(">", 0.0))

        def test_mine_keeps_ghosts_out(testbed):
            s = testbed.run("ghost_storm", tracker=NoValidity, duration=4)
            assert_metrics(s, ghost_tracks_confirmed=("<=", 1))
    ''')
    res = pytester.runpytest("-p", "no:cacheprovider",
                             "-W", "ignore::pytest.PytestAssertRewriteWarning")
    res.assert_outcomes(passed=2, failed=1)
    res.stdout.fnmatch_lines(["*metrics check failed: ghost_tracks_confirmed = *expected <= 1*"])
