"""Tracker.step speed, numpy vs numba backend, and how it grows with the number of objects.

Loads (detections pre-built as robmot.Detections, outside every timed loop)
  casa    the real CasA detections, data/kitti/detections/casa (one fresh tracker
          per sequence)
  dense   15 cars + 40 low-score (0-0.3) boxes a frame, 5,000 frames (bench_tracker.py's load)
  scale   1,000 vehicles + 1,000 false boxes a frame, 200 frames, 400 m² of road per vehicle
  sweep   N vehicles + N false boxes, N = 50 … 2000, same density: frames/s and µs per box

Figures: median over --repeats of frames/s per backend, after an untimed warm-up run (numba's
first call loads or compiles its kernel, never inside a timed loop); ratio = frames/s over the
per-track filterpy tracker of benchmarks/filterpy_baseline.py (one KalmanFilter per track,
greedy), timed in the same process on a prefix of the same load (it is slow). The numpy
backend is timed on a prefix of the scale / sweep loads (all-pairs distances: slow at scale).

Run:  .venv/bin/python benchmarks/bench_speed.py [--quick]
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from bench_tracker import DEFAULT_CASA, dense_sequence, load_frames, machine  # noqa: E402
from filterpy_baseline import FilterpyTracker  # noqa: E402

from robmot import Detections, preset  # noqa: E402
from robmot.tracker import Tracker  # noqa: E402


def split_frames(frame, xyz, lwh, yaw, score, n_frames):
    b = np.searchsorted(frame, np.arange(n_frames + 1))
    return [Detections(xyz[b[i]:b[i + 1]], lwh[b[i]:b[i + 1]], yaw[b[i]:b[i + 1]],
                       score[b[i]:b[i + 1]]) for i in range(n_frames)]


def scale_sequence(n_vehicles: int, n_false: int, n_frames: int, seed: int = 0):
    """Vehicles driving straight on random headings in a square that wraps, with casa-D_t
    jitter and scores 3-8; false boxes uniform, scores 0-0.3. 400 m² of area per vehicle."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, n_vehicles]))
    side = float(np.sqrt(400.0 * n_vehicles))
    p0 = rng.uniform(0, side, (n_vehicles, 2))
    head = rng.uniform(-np.pi, np.pi, n_vehicles)
    speed = rng.uniform(0, 15, n_vehicles)                       # [m/s]
    vel = np.c_[np.cos(head), np.sin(head)] * speed[:, None]
    jitter = np.sqrt([0.034966, 0.019720])
    lwh_v = np.array([4.2, 1.8, 1.6])
    frames = []
    for k in range(n_frames):
        car = (p0 + vel * 0.1 * k) % side + rng.normal(0, 1, (n_vehicles, 2)) * jitter
        xy = np.r_[car, rng.uniform(0, side, (n_false, 2))]
        m = xy.shape[0]
        score = np.r_[rng.uniform(3, 8, n_vehicles), rng.uniform(0, 0.3, n_false)]
        yaw = np.r_[head, rng.uniform(-np.pi, np.pi, n_false)]
        frames.append(Detections(np.c_[xy, np.full(m, -0.8)],
                                 lwh_v + rng.normal(0, 0.05, (m, 3)), yaw, score))
    return [frames]


# ----------------------------------------------------------------------------------------
def run_tracker(seqs, config, backend, max_frames=None) -> tuple[float, int]:
    """Seconds for Tracker.step over the load (a fresh tracker per sequence), frames run."""
    n, t0 = 0, time.perf_counter()
    for frames in seqs:
        tracker = Tracker(config, backend=backend)
        for dets in frames[:max_frames]:
            tracker.step(dets)
            n += 1
    return time.perf_counter() - t0, n


def run_filterpy(seqs, config, max_frames) -> tuple[float, int]:
    n, t0 = 0, time.perf_counter()
    for frames in seqs:
        tracker = FilterpyTracker(config)
        for dets in frames:
            if n >= max_frames:
                return time.perf_counter() - t0, n
            tracker.step(dets.xyz, dets.score)
            n += 1
    return time.perf_counter() - t0, n


def fps(seqs, config, backend, repeats, max_frames=None) -> float:
    run_tracker([s[:50] for s in seqs[:1]], config, backend)          # warm-up, untimed
    runs = [run_tracker(seqs, config, backend, max_frames) for _ in range(repeats)]
    return runs[0][1] / statistics.median(t for t, _ in runs)


def bench_load(name, seqs, config, repeats, numpy_frames=None, filterpy_frames=0, numpy=True):
    frames = sum(len(s) for s in seqs)
    boxes = sum(len(d) for s in seqs for d in s) / max(frames, 1)
    row = dict(name=name, frames=frames, boxes=boxes,
               numba=fps(seqs, config, "numba", repeats),
               numpy=fps(seqs, config, "numpy", repeats, numpy_frames) if numpy else float("nan"),
               filterpy=float("nan"))
    if filterpy_frames:
        t, n = run_filterpy(seqs, config, filterpy_frames)
        row["filterpy"] = n / t
    return row


def format_rows(rows) -> str:
    head = (f"{'load':<30}{'frames':>7}{'boxes/fr':>9}{'numba fps':>11}{'numpy fps':>11}"
            f"{'numba/numpy':>12}{'filterpy fps':>13}{'numba/fp':>9}{'µs/box':>8}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['name']:<30}{r['frames']:>7}{r['boxes']:>9.0f}{r['numba']:>11,.0f}"
            f"{r['numpy']:>11,.0f}{r['numba'] / r['numpy']:>11.1f}x{r['filterpy']:>13,.0f}"
            f"{r['numba'] / r['filterpy']:>8.0f}x{1e6 / (r['numba'] * r['boxes']):>8.2f}")
    return "\n".join(lines).replace("nanx", "   -").replace(" nan", "   -")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer frames and repeats (a smoke run)")
    p.add_argument("--repeats", type=int, default=None, help="repeats per figure (default 5)")
    p.add_argument("--preset", default="casa")
    a = p.parse_args(argv)
    repeats = a.repeats or (2 if a.quick else 5)
    config = preset(a.preset)
    scale_frames = 40 if a.quick else 200
    print(f"machine: {machine()}; load average {os.getloadavg()[0]:.1f}")
    print(f"preset {a.preset}, hungarian; median of {repeats} repeats after a warm-up run; "
          f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}")
    rows = []
    if DEFAULT_CASA.is_dir():
        rows.append(bench_load("casa (real KITTI)", load_frames(DEFAULT_CASA), config, repeats,
                               filterpy_frames=300 if a.quick else 1000))
    dense = [split_frames(*dense_sequence(1000 if a.quick else 5000), 1000 if a.quick else 5000)]
    rows.append(bench_load("dense 15 cars + 40 low", dense, config, repeats,
                           filterpy_frames=200 if a.quick else 500))
    rows.append(bench_load("scale 1000 + 1000 false", scale_sequence(1000, 1000, scale_frames),
                           config, repeats, numpy_frames=20))
    print(format_rows(rows))
    print("numpy on the scale load: its first 20 frames only (track population still growing)")
    print()
    sweep = []
    for n in (50, 100, 200, 500, 1000, 2000):
        seqs = scale_sequence(n, n, 30 if a.quick else 100)
        sweep.append(bench_load(f"sweep N={n} + {n} false", seqs, config, repeats,
                                numpy_frames=20, numpy=n <= 500,
                                filterpy_frames=20 if n <= 100 else 0))
    print(format_rows(sweep))
    print("sweep: numpy on the first 20 frames, up to N = 500; filterpy on 20 frames, N <= 100")
    return 0


if __name__ == "__main__":
    sys.exit(main())
