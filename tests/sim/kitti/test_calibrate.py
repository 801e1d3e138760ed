"""`robmot calibrate`: the paper's D_t estimate (eq. process_noise_eq) from truth + detections."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from sim.cli import main
from sim.cli.calibrate import calibrate_folders, estimate, match_frame
from sim.io import kitti

MU = (0.05, -0.03)          # truth - detection mean [m]
SIGMA = (0.18, 0.12)        # per-axis std of truth - detection [m]


def make_folders(root, rng, n_seq=3, n_frames=150, n_cars=12):
    """Well separated cars (8 m grid: no pair of cars inside one 2 m gate), 10% missed,
    far-away false boxes, DontCare and Van rows in the truth."""
    (root / "truth").mkdir()
    (root / "det").mkdir()
    gx, gy = np.meshgrid(np.arange(4) * 8.0 + 10, np.arange(3) * 8.0 - 8)
    grid = np.column_stack([gx.ravel(), gy.ravel()])[:n_cars]
    n_true = 0
    for s in range(n_seq):
        tf, tid, ttype, txyz, df, dxyz, dscore = [], [], [], [], [], [], []
        for f in range(n_frames):
            xy = grid + rng.uniform(-1.5, 1.5, grid.shape)
            xyz = np.column_stack([xy, np.full(n_cars, -0.8)])
            types = np.where(np.arange(n_cars) == 0, "Van", "Car")
            tf += [f] * (n_cars + 1)
            tid += list(range(n_cars)) + [-1]
            ttype += list(types) + ["DontCare"]
            txyz += list(xyz) + [[60.0, 0.0, -0.8]]
            seen = (rng.random(n_cars) > 0.1) & (types == "Car")
            res = np.column_stack([rng.normal(MU[0], SIGMA[0], n_cars),
                                   rng.normal(MU[1], SIGMA[1], n_cars), np.zeros(n_cars)])
            det = xyz - res                       # residual = truth - detection
            df += [f] * int(seen.sum()) + [f]
            dxyz += list(det[seen]) + [[80.0, 30.0, -0.8]]       # a false box, never matched
            dscore += [1.0] * int(seen.sum()) + [0.5]
            n_true += int(seen.sum())
        k = len(tf)
        kitti.write_labels(root / "truth" / f"{s:04d}.txt", tf, tid, np.array(ttype), txyz,
                           np.tile([4.0, 1.8, 1.5], (k, 1)), np.zeros(k))
        k = len(df)
        kitti.write_detections(root / "det" / f"{s:04d}.txt", df, dxyz,
                               np.tile([4.0, 1.8, 1.5], (k, 1)), np.zeros(k), dscore)
    return n_true


def test_recovers_known_noise(tmp_path):
    n_true = make_folders(tmp_path, np.random.default_rng(2024))
    est, seqs = calibrate_folders(tmp_path / "truth", tmp_path / "det", gate=2.0, types=("Car",))
    assert seqs == ["0000", "0001", "0002"]
    # every true detection matched once; Van, DontCare and the false boxes never
    assert est.pairs == n_true
    n = est.pairs
    for var, mu, sig, mu_true in ((est.var_x, est.mu_x, SIGMA[0], MU[0]),
                                  (est.var_y, est.mu_y, SIGMA[1], MU[1])):
        # sample variance of n Gaussian draws has std sigma^2·sqrt(2/n) (1.5% at n≈4,400):
        # allow 4 of those; the 2 m gate cuts the residuals at > 10 sigma, and the files'
        # 6 decimals add < 1e-6 m, both negligible
        assert abs(var - sig**2) < 4 * sig**2 * math.sqrt(2 / n)
        assert abs(mu - mu_true) < 4 * sig / math.sqrt(n)


def test_population_variance_exactly_as_the_paper():
    res = np.array([[0.1, 0.0], [-0.1, 0.2], [0.3, -0.4]])
    est = estimate(res)
    assert est.mu_x == pytest.approx(0.1) and est.mu_y == pytest.approx(-0.2 / 3)
    assert est.var_x == pytest.approx(((0.0) ** 2 + 0.2**2 + 0.2**2) / 3)   # 1/N, not 1/(N-1)
    assert est.var_y == pytest.approx(np.var(res[:, 1], ddof=0))
    assert est.pairs == 3


def test_hungarian_not_greedy():
    # greedy would pair truth 1 with detection 0 (0.7 m) and leave truth 0 with 2.4 m > gate;
    # the optimal assignment matches both
    t = np.array([[0.0, 0.0], [1.5, 0.0]])
    d = np.array([[0.8, 0.0], [2.4, 0.0]])
    ti, di = match_frame(t, d, gate=2.0)
    assert sorted(zip(ti.tolist(), di.tolist(), strict=False)) == [(0, 0), (1, 1)]
    ti, di = match_frame(t, np.array([[10.0, 0.0]]), gate=2.0)
    assert ti.size == 0


def test_cli_prints_a_preset_fragment(tmp_path, capsys):
    make_folders(tmp_path, np.random.default_rng(7), n_seq=1, n_frames=40)
    assert main(["calibrate", "--truth", str(tmp_path / "truth"), "--detections",
                 str(tmp_path / "det"), "--gate", "2", "--types", "Car,Van"]) == 0
    text = capsys.readouterr().out
    frag = yaml.safe_load(text)
    assert set(frag) == {"dt_var_x", "dt_var_y"}
    est, _ = calibrate_folders(tmp_path / "truth", tmp_path / "det", types=("Car", "Van"))
    assert frag["dt_var_x"] == pytest.approx(est.var_x, abs=1e-6)
    assert f"# pairs: {est.pairs}" in text and "# mu_x:" in text and "# mu_y:" in text


def test_cli_errors(tmp_path, capsys):
    make_folders(tmp_path, np.random.default_rng(1), n_seq=1, n_frames=3)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "0042.txt").write_text("")
    cases = [
        (["--truth", str(tmp_path / "nope"), "--detections", str(tmp_path / "det")], "not found"),
        (
            ["--truth", str(tmp_path / "truth"), "--detections", str(tmp_path / "other")],
            "no sequence",
        ),
        (
            [
                "--truth",
                str(tmp_path / "truth"),
                "--detections",
                str(tmp_path / "det"),
                "--gate",
                "0",
            ],
            "gate",
        ),
        (
            [
                "--truth",
                str(tmp_path / "truth"),
                "--detections",
                str(tmp_path / "det"),
                "--types",
                "Bus",
            ],
            "is not a KITTI object type",
        ),
    ]   # issue 26, case 25
    for argv, words in cases:
        assert main(["calibrate"] + argv) == 2
        err = capsys.readouterr().err.strip()
        assert words in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_recovers_the_simulated_detectors_dt_from_a_run_folder(tmp_path):
    """Testbed → KITTI run folder → calibrate: the estimate is the variance of the position
    errors the run's true detections carry (computed here from the sensor frames, in the LiDAR
    frame), and of the size of the real CasA's D_t that the preset holds."""
    from robmot import preset
    from sim.base.frames import KIND_CODE, ORIGIN_TRUE
    from sim.run.runner import run_scenario
    from sim.run.scenario import load_scenario

    out = tmp_path / "run"
    r = run_scenario(load_scenario("parked_drift", ["noise.clutter_rate=0",
                                                    "noise.ghost_birth_rate=0",
                                                    "noise.duplicate_prob=0"]), out_dir=out)
    est, _ = calibrate_folders(out / "truth", out / "detections")
    n = est.pairs
    assert n > 1000
    res = []
    for tf, sf in zip(r.truth, r.sensor, strict=True):
        cars = sf.evaluable & np.isin(tf.kind, (KIND_CODE["car"], KIND_CODE["parked"]))
        m = (sf.origin == ORIGIN_TRUE) & np.isin(sf.truth_id, tf.ids[cars])     # "Car" rows
        rows = np.searchsorted(tf.ids, sf.truth_id[m]) if np.all(np.diff(tf.ids) > 0) else \
            np.array([int(np.flatnonzero(tf.ids == i)[0]) for i in sf.truth_id[m]])
        inv = np.linalg.inv(tf.ego_pose)
        truth = tf.xyz[rows] @ inv[:3, :3].T + inv[:3, 3]
        res.append(truth[:, :2] - sf.detections.xyz[m, :2])
    res = np.concatenate(res)
    res = res[np.hypot(res[:, 0], res[:, 1]) <= 2.0]        # calibrate's 2 m matching gate
    direct = ((res - res.mean(axis=0)) ** 2).mean(axis=0)
    assert res.shape[0] == n
    for got, var in zip((est.var_x, est.var_y), direct, strict=False):
        assert got == pytest.approx(var, rel=1e-6)
    # the profile's errors are heavy-tailed and persist per car, so a few parked cars' sample
    # variance is far from a Gaussian's √(2/n) spread: only the size is the preset's
    want = preset("casa")
    for got, var in ((est.var_x, want.dt_var_x), (est.var_y, want.dt_var_y)):
        assert var / 2 < got < 2 * var


# --- D_t by range -------------------------------------------------------------------------

def test_by_range_recovers_a_known_variance_model():
    from sim.cli.calibrate import estimate_by_range

    rng = np.random.default_rng(7)
    a, b = (0.008, 0.002), (1.5e-5, 6e-6)          # sigma^2(r) = a + b r^2 per axis
    n = 60_000
    r = rng.uniform(2, 75, n)
    th = rng.uniform(-0.7, 0.7, n)
    xy = np.column_stack([r * np.cos(th), r * np.sin(th)])
    res = np.column_stack([rng.normal(0, np.sqrt(a[k] + b[k] * r ** 2)) for k in (0, 1)])
    est = estimate_by_range(res, xy)
    assert est.total == n and sum(est.pairs) == n and est.pairs[-1] == 0      # nothing past 80
    assert est.a_x == pytest.approx(a[0], rel=0.05) and est.b_x == pytest.approx(b[0], rel=0.05)
    assert est.a_y == pytest.approx(a[1], rel=0.05) and est.b_y == pytest.approx(b[1], rel=0.05)
    # the per-bin variances follow the model (bin 20-30 m: centre 25 m)
    assert est.var_x[2] == pytest.approx(a[0] + b[0] * 25 ** 2, rel=0.06)
    frag = est.fragment()
    assert "dt_model: range" in frag and "(too few pairs)" in frag
    vals = yaml.safe_load("\n".join(ln for ln in frag.splitlines() if not ln.startswith("#")))
    assert vals["dt_var_x"] == pytest.approx(est.a_x, rel=1e-3)
    assert vals["dt_var_y_r2"] == pytest.approx(est.b_y, rel=1e-3)


def test_by_range_on_real_casa_shows_the_range_dependence(capsys):
    """The labels' story (issue 18): near-sensor variance far below the appendix constant,
    beyond 60 m well above it."""
    from sim.io import vendored

    assert main(["calibrate", "--truth", str(vendored.LABELS), "--detections",
                 str(vendored.detections("casa")), "--calib", str(vendored.CALIB),
                 "--min-score", "0", "--split", "train-minus-val", "--by-range"]) == 0
    out = capsys.readouterr().out
    rows = {ln.split()[1]: ln.split() for ln in out.splitlines() if ln.startswith("# ") and
            ln.split()[1][0].isdigit() and "too few" not in ln}
    near, far = float(rows["0-10"][3]), float(rows["60-80"][3])
    assert near < 0.5 * 0.034966 < 2 * 0.034966 < far
