"""The batched filter equals filterpy's KalmanFilter run per track (same F, Q, H, R + D_t)."""
import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from robmot import Detections, Tracker, preset
from robmot.kalman import CAFilterBank, detection_noise, full_matrices

DT, QV, QA = 0.1, 0.1, 0.01
P0 = (2.0, 4.0, 8.0)
NOISE = (0.034966, 0.019720)


def _reference(z0):
    F, Q, H = full_matrices(DT, QV, QA)
    kf = KalmanFilter(dim_x=6, dim_z=2)
    kf.F, kf.Q, kf.H = F, Q, H
    kf.R = np.diag(NOISE)
    kf.P = np.diag([P0[0], P0[0], P0[1], P0[1], P0[2], P0[2]])
    kf.x = np.array([z0[0], z0[1], 0, 0, 0, 0], dtype=float).reshape(6, 1)
    return kf


def _as6(x, P):
    """(2,3) / (2,3,3) per-axis → (x, y, vx, vy, ax, ay) 6-vector / 6×6."""
    x6 = x.T.reshape(6)
    P6 = np.zeros((6, 6))
    for a in range(2):
        for i in range(3):
            for j in range(3):
                P6[2 * i + a, 2 * j + a] = P[a, i, j]
    return x6, P6


def test_batched_equals_filterpy_over_long_stream_with_misses():
    rng = np.random.default_rng(7)
    n, steps = 12, 400
    bank = CAFilterBank(DT, QV, QA, P0, NOISE)
    z0 = rng.normal(0, 20, (n, 2))
    x, P = bank.init(z0)
    refs = [_reference(z) for z in z0]
    truth = z0.copy()
    vel = rng.normal(0, 5, (n, 2))
    for k in range(steps):
        x, P = bank.predict(x, P)
        for r in refs:
            r.predict()
        truth += vel * DT
        seen = np.flatnonzero(rng.random(n) > 0.3)      # ~30 % misses
        z = truth[seen] + rng.normal(0, 0.2, (seen.size, 2))
        x[seen], P[seen] = bank.update(x[seen], P[seen], z)
        for i, zi in zip(seen, z, strict=False):
            refs[i].update(zi.reshape(2, 1))
        if k % 37 == 0 or k == steps - 1:
            for i in range(n):
                x6, P6 = _as6(x[i], P[i])
                np.testing.assert_allclose(x6, refs[i].x.ravel(), rtol=0, atol=1e-9)
                np.testing.assert_allclose(P6, refs[i].P, rtol=0, atol=1e-9)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_tracker_states_equal_filterpy_per_track(backend):
    """Through the whole Tracker, on both backends: well-separated cars, misses, D_t in S."""
    rng = np.random.default_rng(3)
    cfg = preset("casa", alpha_legit=1e9)   # never confirm: the filter alone is under test
    tracker = Tracker(cfg, backend=backend)
    n = 6
    start = np.stack([np.arange(n) * 30.0, np.zeros(n)], axis=1)
    vel = np.stack([np.ones(n) * 3.0, rng.normal(0, 1, n)], axis=1)
    refs = {}
    for k in range(150):
        pos = start + vel * DT * k
        seen = np.flatnonzero((rng.random(n) > 0.25) | (k == 0))
        z = pos[seen] + rng.normal(0, 0.15, (seen.size, 2))
        dets = Detections(np.c_[z, np.zeros(seen.size)], np.tile([4.5, 1.8, 1.5], (seen.size, 1)),
                          np.zeros(seen.size), np.full(seen.size, 5.0))
        out = tracker.step(dets)
        for tid, di, m, xyz, xp in zip(
            out.ids, out.det_index, out.matched, out.xyz, out.xyz_pred, strict=False
        ):
            if tid not in refs:
                refs[tid] = _reference(z[di])
                np.testing.assert_allclose(xyz[:2], refs[tid].x[:2, 0], atol=1e-12)
                continue
            ref = refs[tid]
            ref.predict()
            np.testing.assert_allclose(xp[:2], ref.x[:2, 0], atol=1e-9)
            if m:
                ref.update(z[di].reshape(2, 1))
            np.testing.assert_allclose(xyz[:2], ref.x[:2, 0], atol=1e-9)
    assert len(refs) == n                      # one track per car, no fragmentation


@pytest.mark.parametrize("dt", [0.05, 0.1, 0.2])
def test_process_noise_is_symmetric_psd(dt):
    _, Q, _ = full_matrices(dt, QV, QA)
    np.testing.assert_allclose(Q, Q.T)
    assert np.linalg.eigvalsh(Q).min() > -1e-15


# --- dt_model="range": D_t(r) along the LiDAR axes, turned into the world axes ---------------

def test_detection_noise_grows_with_range_and_turns_with_the_ego():
    cfg = preset("casa", dt_model="range", dt_var_x=0.01, dt_var_x_r2=2e-5, dt_var_y=0.003,
                 dt_var_y_r2=5e-6, r_var=0.001)
    xyz = np.array([[0.0, 0.0, 0.0], [30.0, 40.0, 1.0]])          # r = 0 and 50 m
    n = detection_noise(cfg, xyz, 0.0)
    np.testing.assert_allclose(n, [[0.011, 0.004], [0.011 + 2e-5 * 2500, 0.004 + 5e-6 * 2500]])
    # a quarter turn of the ego: the LiDAR's x (forward) variance is now along world y
    np.testing.assert_allclose(detection_noise(cfg, xyz, np.pi / 2), n[:, ::-1], atol=1e-15)
    # at 45 degrees each world axis sees the mean of the two
    np.testing.assert_allclose(detection_noise(cfg, xyz, np.pi / 4), np.repeat(
        n.mean(axis=1, keepdims=True), 2, axis=1), atol=1e-15)
    assert np.all(detection_noise(cfg.replace(use_dt_noise=False), xyz, 0.3) == 0.001)


def test_range_model_with_no_growth_is_the_constant_model_bit_for_bit():
    rng = np.random.default_rng(5)
    frames = [Detections(np.c_[rng.uniform(-40, 40, (9, 2)), np.zeros(9)],
                         np.tile([4.5, 1.8, 1.5], (9, 1)), np.zeros(9), rng.uniform(0, 9, 9))
              for _ in range(60)]
    for backend in ("numpy", "numba"):
        a = Tracker(preset("casa"), backend=backend)
        b = Tracker(preset("casa", dt_model="range"), backend=backend)
        for d in frames:
            ta, tb = a.step(d), b.step(d)
            np.testing.assert_array_equal(ta.xyz, tb.xyz)
            np.testing.assert_array_equal(ta.P_diag, tb.P_diag)


def _pose(theta, t):
    p = np.eye(4)
    p[:2, :2] = [[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]]
    p[:2, 3] = t
    return p


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_tracker_with_range_dt_equals_filterpy_per_track(backend):
    """filterpy with each measurement's own R = diag(R + D_t(r)) in world axes, a turning ego."""
    rng = np.random.default_rng(11)
    cfg = preset("pvrcnn", alpha_legit=1e9, alpha_conf=-1e9, alpha_nconf=-1e9,
                 dt_model="range", dt_var_x=0.013, dt_var_x_r2=2e-5, dt_var_y=0.0034,
                 dt_var_y_r2=8e-6)
    tracker = Tracker(cfg, backend=backend)
    n = 5
    start = np.stack([10.0 + np.arange(n) * 15.0, rng.uniform(-8, 8, n)], axis=1)   # world
    vel = np.stack([np.full(n, 2.0), rng.normal(0, 0.5, n)], axis=1)
    F, Q, H = full_matrices(cfg.dt, cfg.q_v, cfg.q_a)
    refs = {}
    for k in range(120):
        pose = _pose(0.01 * k, [0.5 * k * 0.1, 0.0])
        world = start + vel * cfg.dt * k
        seen = np.flatnonzero((rng.random(n) > 0.25) | (k == 0))
        zw = world[seen] + rng.normal(0, 0.1, (seen.size, 2))
        # into the LiDAR frame of this pose: x_l = Rᵀ (x_w − t)
        zl = (zw - pose[:2, 3]) @ pose[:2, :2]
        dets = Detections(np.c_[zl, np.zeros(seen.size)], np.tile([4.5, 1.8, 1.5], (seen.size, 1)),
                          np.zeros(seen.size), np.full(seen.size, 5.0))
        noise = detection_noise(cfg, dets.xyz, 0.01 * k)
        out = tracker.step(dets, pose)
        for tid, di, m, xyz, xp in zip(
            out.ids, out.det_index, out.matched, out.xyz, out.xyz_pred, strict=False
        ):
            if tid not in refs:
                kf = KalmanFilter(dim_x=6, dim_z=2)
                kf.F, kf.Q, kf.H = F, Q, H
                kf.P = np.diag([2.0, 2.0, 4.0, 4.0, 8.0, 8.0])
                kf.x = np.array([*xyz[:2], 0, 0, 0, 0], dtype=float).reshape(6, 1)
                refs[tid] = kf
                continue
            ref = refs[tid]
            ref.predict()
            np.testing.assert_allclose(xp[:2], ref.x[:2, 0], atol=1e-9)
            if m:
                ref.update(zw[di].reshape(2, 1), R=np.diag(noise[di]))
            np.testing.assert_allclose(xyz[:2], ref.x[:2, 0], atol=1e-9)
    assert len(refs) == n
