"""Throughput of the sensor model + noise layers: truth boxes per second on one core.

    .venv/bin/python benchmarks/bench_sensor.py [--vehicles 50] [--frames 4000] [--repeats 5]
                                                [--profile casa]

Builds a synthetic scene (vehicles scattered within 100 m of an ego driving straight, four
building polygons), then times `SensorModel.observe` over every frame. Prints the median of
the repeats, wall clock and process CPU time (CPU time is the fairer figure on a shared
machine); a warm-up run that compiles the numba kernels is not timed.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from sim.base.frames import KIND_CODE, TruthFrame  # noqa: E402
from sim.sensor import NoiseConfig, SensorConfig, SensorModel  # noqa: E402


def scene(n_vehicles: int, n_frames: int, seed: int = 1) -> tuple[list[TruthFrame], list]:
    rng = np.random.default_rng(seed)
    start = rng.uniform(-100, 100, (n_vehicles, 2))
    heading = rng.uniform(-np.pi, np.pi, n_vehicles)
    speed = rng.uniform(0, 15, n_vehicles)
    vel = np.column_stack([speed * np.cos(heading), speed * np.sin(heading)])
    lwh = np.tile([4.5, 1.8, 1.6], (n_vehicles, 1))
    lwh[: n_vehicles // 8] = [10.0, 2.5, 3.2]  # some trucks
    frames = []
    for f in range(n_frames):
        t = 0.1 * f
        pose = np.eye(4)
        pose[0, 3], pose[2, 3] = 10.0 * t % 200 - 100, 1.73
        xy = (start + t * vel + 100) % 200 - 100
        xyz = np.column_stack([xy, np.full(n_vehicles, 0.8)])
        frames.append(TruthFrame(frame=f, t=t, ids=np.arange(n_vehicles, dtype=np.int64),
                                 xyz=xyz, lwh=lwh, yaw=heading, velocity=vel,
                                 kind=np.full(n_vehicles, KIND_CODE["car"], np.int8),
                                 ego_pose=pose))
    occluders = [np.array([[x, y], [x + 15, y], [x + 15, y + 10], [x, y + 10]], float)
                 for x, y in ((-60, 20), (-20, -35), (25, 25), (60, -30))]
    return frames, occluders


def run(frames, occluders, profile: str) -> tuple[float, float]:
    """(wall, CPU) seconds to observe every frame once."""
    model = SensorModel(SensorConfig(), NoiseConfig(profile=profile), occluders,
                        np.random.SeedSequence(7))
    t0, c0 = time.perf_counter(), time.process_time()
    for fr in frames:
        model.observe(fr)
    return time.perf_counter() - t0, time.process_time() - c0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=50)
    ap.add_argument("--frames", type=int, default=4000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--profile", default="casa")
    a = ap.parse_args(argv)
    frames, occ = scene(a.vehicles, a.frames)
    run(frames[:300], occ, a.profile)  # warm-up: numba compile / cache load of every kernel
    runs = [run(frames, occ, a.profile) for _ in range(a.repeats)]
    wall = statistics.median(w for w, _ in runs)
    cpu = statistics.median(c for _, c in runs)
    boxes = a.vehicles * a.frames
    print(f"sensor+noise [{a.profile}]: {a.vehicles} vehicles x {a.frames} frames: "
          f"median wall {wall:.3f} s -> {boxes / wall:,.0f} truth boxes/s "
          f"({a.frames / wall:,.0f} frames/s); median CPU {cpu:.3f} s -> "
          f"{boxes / cpu:,.0f} truth boxes/s (wall repeats: "
          f"{', '.join(f'{w:.3f}' for w, _ in runs)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
