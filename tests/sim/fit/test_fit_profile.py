"""`robmot fit-profile`: a profile simulated and fitted back within stated tolerances, the YAML
format read back as written, one clear error for bad input, the bivariate normal, latents'
persistence, the committed profiles fitted on train-minus-val only."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from sim.base.errors import ConfigError
from sim.base.paths import REPO_ROOT
from sim.cli import main
from sim.fit.detection import bvn_cdf
from sim.fit.profile import fit_profile
from sim.io import vendored
from sim.kitti.splits import VAL
from sim.run.folder import write_detections
from sim.run.replay import replay_of
from sim.run.runner import all_occluders, load_scenario_truth, make_sensor
from sim.run.scenario import load_scenario
from sim.sensor.detector import Latents
from sim.sensor.fitted import Persistence, dump_profile, profile_from_dict, read_profile
from sim.sensor.profiles import quantile

PROFILES = REPO_ROOT / "data" / "profiles"
ROUND_TRIP = ("0002", "0003", "0005", "0011")      # 1,047 frames, cars out to 83-86 m


@pytest.fixture(autouse=True)
def _own_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def simulate(profile: Path, sequences, out: Path, seed: int = 7) -> Path:
    """Replay `sequences` through `profile` and write the detections as KITTI files."""
    (out / "meta").mkdir(parents=True, exist_ok=True)
    for s in sequences:
        sc = load_scenario("kitti_replay", [f"source.sequence={s}", f"noise.profile={profile}",
                                            f"seed={seed}"])
        truth = load_scenario_truth(sc)
        sensor = make_sensor(sc, all_occluders(sc, truth))
        write_detections(out / f"{s}.txt", out / "meta" / f"{s}.txt",
                         [sensor.observe(tf) for tf in truth.frames], replay_of(sc))
    return out


def check_round_trip(want, got, *, far_cars: bool = True) -> None:
    """The tolerances of a fit of simulated detections against the profile simulated
    (docs/sim_to_real.md): persistence keeps whole objects easy or hard, so a few thousand
    frames pin a cell's rate to a few per cent, not to its binomial error."""
    d0, d1 = np.array(want.detection.p), np.array(got.detection.p)
    big = np.array(got.detection.n) >= 300
    assert big.sum() >= 4
    assert np.abs(d0 - d1)[big].mean() <= 0.04 and np.abs(d0 - d1)[big].max() <= 0.15
    if far_cars:
        assert abs(want.detection.crop_x_m - got.detection.crop_x_m) <= 1.5
    assert abs(want.detection.kinds["van"] - got.detection.kinds["van"]) <= 0.1
    # a detector that rarely misses (CasA: 1 % at 0-40 m) pins its detection persistence
    # loosely: few frame pairs hold a miss
    for a, b, tol in ((want.detection.persistence, got.detection.persistence, (0.1, 0.25)),
                      (want.true_scores.persistence, got.true_scores.persistence, (0.08, 0.12)),
                      (want.localisation.persistence_xy, got.localisation.persistence_xy,
                       (0.08, 0.12)),
                      (want.localisation.persistence_size, got.localisation.persistence_size,
                       (0.08, 0.12))):
        assert abs(a.acf(1) - b.acf(1)) <= tol[0] and abs(a.acf(10) - b.acf(10)) <= tol[1]
    ts0, ts1 = want.true_scores, got.true_scores
    for i, row in enumerate(ts1.n):
        for j, n in enumerate(row):
            if n >= 300:
                q0, q1 = (quantile(t.quantiles[i][j], [0.1, 0.5, 0.9]) for t in (ts0, ts1))
                assert abs(q0[1] - q1[1]) <= 0.15 * (q0[2] - q0[0])
    l0, l1 = want.localisation, got.localisation
    # the simulation applies the tables' errors times the error scale (the labels' own error
    # is not counted twice), so a refit sees errors that much smaller. D_t is a variance: the
    # few largest errors carry it, and the refit gates them at 2 m again. With a scale per
    # range bin the refit's D_t lies between the profile's times the smallest and the largest
    # squared scale (the far bins' large errors are the ones the 2 m gate cuts: CasA refits
    # 0.029 against 0.040 · 0.52² .. 1.72²)
    for k in ("dt_var_x", "dt_var_y"):
        if l0.error_scale_by_range:
            s = np.asarray(l0.error_scale_by_range)
            assert getattr(l0, k) * s.min() ** 2 * 0.8 <= getattr(l1, k) <= \
                getattr(l0, k) * s.max() ** 2
        else:
            assert getattr(l1, k) == pytest.approx(getattr(l0, k) * l0.error_scale ** 2,
                                                   rel=0.25)
    if l0.error_scale_by_range:
        # the simulated boxes meet the labels' 2D boxes, range bin by range bin, as the real
        # detections the profile was fitted on do (what the scales were fitted to): within 0.02
        # in bins of >= 1000 boxes, 0.04 in bins of >= 100 (a car keeps its error scale for
        # life, `volatility`: a bin of a few far cars is a few draws)
        real, sim = (np.array(x.summary["mean_iou_real_by_range"]) for x in (l0, l1))
        n = np.array(l1.summary["error_scale_boxes"])
        assert (n >= 100).sum() >= 3
        tol = np.where(n >= 1000, 0.02, 0.04)
        assert np.all((np.abs(real - sim) <= tol)[n >= 100]), (real, sim, n)
    else:
        assert l1.error_scale == pytest.approx(1.0, abs=0.15)
    assert abs(l0.yaw_flip_prob - l1.yaw_flip_prob) <= 0.01
    f0, f1 = want.false_boxes, got.false_boxes
    # runs are re-linked from the simulated boxes: some clutter pairs up, some runs split
    assert f1.clutter_per_frame == pytest.approx(f0.clutter_per_frame, rel=0.3)
    assert f1.ghost_births_per_frame == pytest.approx(f0.ghost_births_per_frame, rel=0.2)
    assert abs(want.duplicates.prob - got.duplicates.prob) <= 0.015


def without_head_start(name: str, tmp_path: Path) -> Path:
    """The profile without its head_start section. The round trip is of the sections fitted
    from matched boxes: a head start adds unlabelled truth (cars before their label tracks),
    which the refit's geometry (the labels) does not hold and which changes every other draw
    of the replay (with it, the seed-7 van factor refits to 0.75 against 0.93; seeds 8-10 give
    0.89-0.96). The head start's own fit is tested in tests/sim/fit/test_head_start.py."""
    import yaml

    d = yaml.safe_load((PROFILES / f"{name}.yaml").read_text())
    d.pop("head_start", None)
    out = tmp_path / f"{name}-no-head-start.yaml"
    out.write_text(yaml.safe_dump(d, sort_keys=False))
    return out


def test_simulate_then_fit_gives_the_profile_back(tmp_path):
    want = read_profile(PROFILES / "pointrcnn.yaml")
    dets = simulate(without_head_start("pointrcnn", tmp_path), ROUND_TRIP, tmp_path / "sim")
    got, _ = fit_profile(vendored.LABELS, dets, None, ",".join(ROUND_TRIP), "pointrcnn")
    check_round_trip(want, got)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["casa", "second"])
def test_round_trip_on_train_minus_val(name, tmp_path):
    from sim.kitti.splits import TRAIN_MINUS_VAL

    want = read_profile(PROFILES / f"{name}.yaml")
    dets = simulate(without_head_start(name, tmp_path), TRAIN_MINUS_VAL, tmp_path / "sim")
    got, _ = fit_profile(vendored.LABELS, dets, None, "train-minus-val", name)
    check_round_trip(want, got)


@pytest.mark.slow
def test_fit_of_the_whole_training_split_takes_under_30_s(tmp_path):
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        fit_profile(vendored.LABELS, vendored.detections("casa"), None, "0000,0001,0002,0003,"
                    "0004,0005,0006,0007,0008,0009,0010,0011,0012,0013,0014,0015,0016,0017,0018,"
                    "0020", "casa")   # CasA has no 0019
        times.append(time.perf_counter() - t0)
    assert np.median(times) < 30.0


def test_profile_yaml_reads_back_as_written(tmp_path):
    prof = read_profile(PROFILES / "second.yaml")
    text = dump_profile(prof)
    again = profile_from_dict(yaml.safe_load(text), where="x.yaml")
    assert dump_profile(again) == text


def test_committed_profiles_never_saw_val():
    for name in ("casa", "pointrcnn", "pvrcnn", "second"):
        prof = read_profile(PROFILES / f"{name}.yaml")
        assert prof.source["split"] == "train-minus-val"
        assert not set(prof.source["sequences"]) & set(VAL)
    assert "derived from the PV-RCNN profile" in read_profile(PROFILES / "virconv.yaml").derived


def test_bvn_cdf_matches_scipy():
    from scipy.stats import multivariate_normal

    rng = np.random.default_rng(0)
    for h, k, r in zip(
        rng.normal(0, 1.5, 20), rng.normal(0, 1.5, 20), rng.uniform(0, 0.99, 20), strict=False
    ):
        want = multivariate_normal([0, 0], [[1, r], [r, 1]]).cdf([h, k])
        assert bvn_cdf(np.array([h]), np.array([k]), r)[0] == pytest.approx(want, abs=1e-6)


def test_latents_are_stationary_with_the_stated_correlation():
    p = Persistence(weight_slow=0.6, rho_slow=0.95, rho_fast=0.3)
    lat = Latents([p, p], corr=[[1.0, 0.5], [0.5, 1.0]])
    rng = np.random.default_rng(1)
    ids = np.arange(2000)
    series = np.stack([lat.step(ids, t, rng.standard_normal((2000, 4))) for t in range(30)])
    assert series.std() == pytest.approx(1.0, abs=0.03)
    for lag in (1, 5, 10):
        got = np.corrcoef(series[:-lag, :, 0].ravel(), series[lag:, :, 0].ravel())[0, 1]
        assert got == pytest.approx(float(p.acf(lag)), abs=0.03)
    assert np.corrcoef(series[:, :, 0].ravel(), series[:, :, 1].ravel())[0, 1] == \
        pytest.approx(0.5, abs=0.03)
    # an object gone for g frames moves on by ρ^g: both parts decay, no innovation here
    one = Latents([p])
    one.step(np.array([5]), 0, np.array([[1.0, -2.0]]))
    got = one.step(np.array([5]), 10, np.zeros((1, 2)))[0, 0]
    assert got == pytest.approx(np.sqrt(0.6) * 0.95 ** 10 - 2 * np.sqrt(0.4) * 0.3 ** 10)


# ----------------------------------------------------------------------------------------
# bad input: one line, exit 2

def test_fit_profile_cli_writes_a_profile_that_runs(tmp_path, capsys):
    out = tmp_path / "p.yaml"
    assert main(["fit-profile", "--labels", str(vendored.LABELS), "--detections",
                 str(vendored.detections("second")), "--split", "0012,0014", "--out",
                 str(out)]) == 0
    assert "fitted 'second'" in capsys.readouterr().out
    s = load_scenario("kitti_replay", ["source.sequence=0012", f"noise.profile={out}"])
    assert s.noise.profile == str(out)


@pytest.mark.parametrize("args, message", [
    (["--split", "0099"], "0099"),
    (["--detections", "EMPTY"], "nothing to fit"),
    (["--detections", "MISSING"], "no detections for sequence"),
    (["--out", "p.txt"], ".yaml"),
    (["--gate", "0"], "--gate"),
])
def test_fit_profile_bad_input_is_one_line_exit_2(args, message, tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    for s in ("0012", "0014"):
        (empty / f"{s}.txt").write_text("")
    missing = tmp_path / "missing"
    missing.mkdir()
    (missing / "0012.txt").write_text("")
    base = {"--labels": str(vendored.LABELS), "--detections": str(vendored.detections("second")),
            "--split": "0012,0014", "--out": str(tmp_path / "p.yaml")}
    for k, v in zip(args[::2], args[1::2], strict=False):
        base[k] = {"EMPTY": str(empty), "MISSING": str(missing)}.get(v, v)
        if k == "--out":
            base[k] = str(tmp_path / v)
    argv = ["fit-profile"] + [x for kv in base.items() for x in kv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not (tmp_path / "p.yaml").exists()


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda d: d["detection"].pop("crop_x_m"), "detection.crop_x_m"),
        (
            lambda d: d["detection"].update(
                persistence={"weight_slow": 2, "rho_slow": 0.5, "rho_fast": 0.1}
            ),
            "detection.persistence.weight_slow",
        ),
        (lambda d: d["detection"]["p"][3].__setitem__(2, 1.5), "detection.p[3]"),
        (lambda d: d["true_scores"]["quantiles"][0][0].reverse(), "true_scores.quantiles[0][0]"),
        (
            lambda d: d["localisation"]["correlation"][0].__setitem__(1, 0.9),
            "localisation.correlation",
        ),
        (lambda d: d["false_boxes"].update(clutter_per_frame=-1), "false_boxes.clutter_per_frame"),
        (
            lambda d: d["false_boxes"]["ghost_classes"][0].update(share=0.9),
            "false_boxes.ghost_classes",
        ),
        (lambda d: d.update(format="robmot-detector-profile/1"), "format"),
        (
            lambda d: d["localisation"].pop("error_scale_range_edges_m"),
            "localisation.error_scale_range_edges_m",
        ),
        (
            lambda d: d["localisation"]["error_scale_by_range"].__setitem__(1, -0.5),
            "localisation.error_scale_by_range",
        ),
        (
            lambda d: d["localisation"]["error_scale_by_range"].pop(),
            "localisation.error_scale_by_range",
        ),
        (
            lambda d: d["localisation"]["error_scale_range_edges_m"].__setitem__(0, 5.0),
            "localisation.error_scale_range_edges_m",
        ),
    ],
)
def test_bad_profile_is_one_error_naming_the_field(edit, field, tmp_path,
                                                   assert_profile_refused):
    d = yaml.safe_load((PROFILES / "second.yaml").read_text())
    edit(d)
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(d))
    assert_profile_refused(bad, field)


def test_unknown_profile_name_or_file(tmp_path):
    with pytest.raises(ConfigError) as e:
        load_scenario("kitti_replay", ["noise.profile=nowhere.yaml"])
    assert e.value.field == "noise.profile"
    with pytest.raises(ConfigError):
        load_scenario("kitti_replay", ["noise.profile=nosuchdetector"])
