"""Recording overhead: tracker alone vs tracker + Rerun recording on a synthetic stream.

A 300-frame, 50-vehicle stream (straight-line vehicles around a moving ego, a simple fake
sensor frame with jitter, ghosts, clutter and duplicates, an occluding wall) is tracked by the
real robmot Tracker; the recorded variant also feeds every frame to `sim.viz.RunRecorder`.
The issue's budget: recording adds at most 30 % to a run's time. Two baselines are reported:
the tracker loop alone (the brief's measure; the tracker runs at ~5-10k frames/s, so this is
the harshest one) and, with --scenario, a whole `run_scenario` (truth, sensor model, tracker,
metrics; no file writing) against the same run followed by `sim.viz.log_run`.

    .venv/bin/python benchmarks/bench_rerun.py [--frames 300] [--vehicles 50] [--repeats 3]
                                               [--scenario dense_traffic]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robmot.tracker import Tracker  # noqa: E402
from robmot.types import Detections  # noqa: E402
from sim.base.frames import SensorFrame, TruthFrame  # noqa: E402

WALL = np.array([[10.0, 4.0], [30.0, 4.0], [30.0, 6.0], [10.0, 6.0]])   # occluder [m]


def synthetic_stream(n_frames: int = 300, n_vehicles: int = 50, seed: int = 0, dt: float = 0.1):
    """Truth frames and fake sensor frames (struct of arrays, LiDAR-frame detections)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    start = rng.uniform(-60, 60, (n_vehicles, 2))
    vel = rng.normal(0, 4, (n_vehicles, 2))
    lwh = np.c_[rng.uniform(3.8, 5.0, n_vehicles), rng.uniform(1.6, 2.0, n_vehicles),
                rng.uniform(1.4, 1.8, n_vehicles)]
    kind = rng.integers(0, 3, n_vehicles).astype(np.int8)
    truth, sensor = [], []
    for f in range(n_frames):
        t = f * dt
        pose = _ego_pose(t)
        xy = start + vel * t
        xyz = np.c_[xy, lwh[:, 2] / 2]
        yaw = np.arctan2(vel[:, 1], vel[:, 0])
        truth.append(TruthFrame(frame=f, t=t, ids=np.arange(n_vehicles, dtype=np.int64), xyz=xyz,
                                lwh=lwh, yaw=yaw, velocity=vel.copy(), kind=kind, ego_pose=pose))
        sensor.append(_sensor_frame(rng, xyz, lwh, yaw, pose))
    return truth, sensor


def _ego_pose(t: float) -> np.ndarray:
    pose = np.eye(4)
    th = 0.05 * t
    pose[:3, :3] = [[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]]
    pose[:3, 3] = [5.0 * t, 0.0, 1.73]
    return pose


def _sensor_frame(rng, xyz, lwh, yaw, pose) -> SensorFrame:
    n = xyz.shape[0]
    rel = xyz[:, :2] - pose[:2, 3]
    dist = np.hypot(rel[:, 0], rel[:, 1])
    behind_wall = (xyz[:, 0] > 10) & (xyz[:, 0] < 30) & (xyz[:, 1] > 6)
    visible = np.where(behind_wall, 0.0, 1.0)
    evaluable = (dist < 70) & ~behind_wall
    det_i = np.flatnonzero(evaluable & (rng.random(n) < 0.9))
    dup_i = det_i[rng.random(det_i.size) < 0.03]
    n_ghost, n_clutter = 2, 3
    w_xyz = np.vstack(
        [
            xyz[det_i] + np.r_[rng.normal(0, 0.15, (det_i.size, 2)).T, [np.zeros(det_i.size)]].T,
            xyz[dup_i] + [0.8, 0.3, 0.0],
            np.c_[
                pose[:2, 3] + rng.uniform(-40, 40, (n_ghost + n_clutter, 2)),
                np.full(n_ghost + n_clutter, 0.8),
            ],
        ]
    )
    m = w_xyz.shape[0]
    d_lwh = np.vstack([lwh[det_i], lwh[dup_i], np.tile([4.2, 1.8, 1.6], (n_ghost + n_clutter, 1))])
    d_yaw = np.r_[yaw[det_i], yaw[dup_i], rng.uniform(-np.pi, np.pi, n_ghost + n_clutter)]
    score = np.r_[
        rng.uniform(2, 8, det_i.size + dup_i.size), rng.uniform(0.1, 3, n_ghost + n_clutter)
    ]
    origin = np.r_[np.zeros(det_i.size), np.full(dup_i.size, 3), np.ones(n_ghost),
                   np.full(n_clutter, 2)].astype(np.int8)
    truth_id = np.r_[det_i, dup_i, np.full(n_ghost + n_clutter, -1)].astype(np.int64)
    ghost_id = np.where(origin == 1, np.arange(m), -1).astype(np.int64)
    # world -> LiDAR frame, as a real detector reports
    inv = np.linalg.inv(pose)
    l_xyz = w_xyz @ inv[:3, :3].T + inv[:3, 3]
    l_yaw = d_yaw - np.arctan2(pose[1, 0], pose[0, 0])
    dets = Detections(l_xyz, d_lwh, l_yaw, score)
    return SensorFrame(detections=dets, truth_id=truth_id, origin=origin, ghost_id=ghost_id,
                       visible=visible, evaluable=evaluable)


def track(truth, sensor):
    tracker = Tracker()
    return [
        tracker.step(s.detections, ego_pose=tf.ego_pose)
        for tf, s in zip(truth, sensor, strict=False)
    ]


def track_and_record(truth, sensor, path: Path):
    from sim.viz import RunRecorder
    tracker = Tracker()
    out = []
    with RunRecorder(path, "bench", occluders=[WALL], sensor_range=70.0, fov_deg=360.0,
                     config_text="benchmark") as rec:
        for tf, s in zip(truth, sensor, strict=False):
            tr = tracker.step(s.detections, ego_pose=tf.ego_pose)
            rec.log_frame(tf.frame, tf.t, tf, s, tr)
            out.append(tr)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--vehicles", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenario", default=None, help="also time a full run of this scenario")
    a = ap.parse_args(argv)
    truth, sensor = synthetic_stream(a.frames, a.vehicles)
    import rerun  # noqa: F401  (import cost is paid once per process, not per run)
    with tempfile.TemporaryDirectory() as tmp:
        track_and_record(truth[:5], sensor[:5], Path(tmp) / "warm.rrd")   # warm both paths
        base, rec = [], []
        for r in range(a.repeats):           # interleaved, best of n: robust on a shared machine
            t0 = time.perf_counter()
            track(truth, sensor)
            base.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            track_and_record(truth, sensor, Path(tmp) / f"run{r}.rrd")
            rec.append(time.perf_counter() - t0)
        size = (Path(tmp) / "run0.rrd").stat().st_size
    b, w = min(base), min(rec)
    print(f"frames {a.frames}, vehicles {a.vehicles}, best of {a.repeats}")
    print(f"tracker only        {b:.3f} s  ({a.frames / b:.0f} frames/s)")
    print(
        f"tracker + recording {w:.3f} s  ({a.frames / w:.0f} frames/s), .rrd {size / 1e6:.1f} MB"
    )
    print(f"overhead            {100 * (w / b - 1):+.1f} %  (budget +30 %)")
    if a.scenario:
        bench_scenario(a.scenario, a.repeats)
    return 0


def bench_scenario(name: str, repeats: int) -> None:
    from sim.run.runner import run_scenario
    from sim.run.scenario import load_scenario
    from sim.viz import log_run

    scenario = load_scenario(name)
    run_scenario(scenario)                      # fills the truth cache, warms imports
    base, rec = [], []
    with tempfile.TemporaryDirectory() as tmp:
        log_run(run_scenario(scenario), Path(tmp) / "warm.rrd", config_text="")
        for r in range(repeats):
            t0 = time.perf_counter()
            run_scenario(scenario)
            base.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            result = run_scenario(scenario)
            log_run(result, Path(tmp) / f"run{r}.rrd", config_text="")
            rec.append(time.perf_counter() - t0)
    b, w = min(base), min(rec)
    n = scenario.n_frames
    print(f"\nscenario {name}: {n} frames, best of {repeats}")
    print(f"run_scenario        {b:.3f} s")
    print(f"run + log_run       {w:.3f} s")
    print(f"overhead            {100 * (w / b - 1):+.1f} %  (budget +30 %)")


if __name__ == "__main__":
    sys.exit(main())
