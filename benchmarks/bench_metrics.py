"""Time all metrics (HOTA/CLEAR/Identity overall and per range bin, plus the testbed metrics)
for a 1,000-frame, 50-vehicle run, against the tracker on the same run. Target (issue 29): the
metrics of a run (centre similarity) cost at most twice the tracker's time.

    .venv/bin/python benchmarks/bench_metrics.py [--frames 1000] [--vehicles 50] [--repeats 5]

The run is synthetic and built once (not timed): 50 vehicles on parallel lanes around a
moving ego, each leaving and being replaced at random, 10 % missed detections, occlusion
episodes, ghost sequences and clutter, tracked by RobMOT (casa preset) with the oracle as
fallback. Prints the median wall time and the median process CPU time of tracking the run and
of `evaluate` per similarity, repeats alternating the three (CPU time is the figure to trust on
a shared, loaded machine), the share of the testbed metrics, and metrics / tracker.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from robmot.config import preset  # noqa: E402
from robmot.types import Detections  # noqa: E402
from sim.base.frames import ORIGIN_CLUTTER, ORIGIN_GHOST, ORIGIN_TRUE, SensorFrame, TruthFrame  # noqa: E402
from sim.metrics import evaluate  # noqa: E402
from sim.metrics.similarity import SIMILARITIES  # noqa: E402
from sim.metrics.tables import build_tables  # noqa: E402
from sim.metrics.testbed import raw_counts  # noqa: E402
from sim.trackers import make_tracker  # noqa: E402


def synthetic_run(n_frames: int, n_veh: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    lane_y = np.repeat(np.arange(-2, 3) * 3.5, int(np.ceil(n_veh / 5)))[:n_veh]
    x = rng.uniform(-20, 80, n_veh)
    speed = rng.uniform(5, 15, n_veh)
    ids = np.arange(n_veh)
    next_id = n_veh
    hidden_until = np.full(n_veh, -1)
    truth, sensor = [], []
    for t in range(n_frames):
        ego_x = 10.0 * 0.1 * t
        pose = np.eye(4)
        pose[0, 3] = ego_x
        x = x + speed * 0.1
        gone = (x - ego_x > 90) | (x - ego_x < -30)
        if gone.any():                              # replace vehicles that left
            k = int(gone.sum())
            ids[gone] = np.arange(next_id, next_id + k)
            next_id += k
            x[gone] = ego_x + rng.uniform(-20, 80, k)
        start = rng.random(n_veh) < 0.004           # occlusion episodes of 5-25 frames
        hidden_until[start] = t + rng.integers(5, 26, start.sum())
        seen = (hidden_until < t) & (rng.random(n_veh) > 0.1)
        xyz = np.column_stack([x, lane_y, np.zeros(n_veh)])
        truth.append(TruthFrame(frame=t, t=0.1 * t, ids=ids.copy(), xyz=xyz,
                                lwh=np.tile([4.2, 1.8, 1.5], (n_veh, 1)), yaw=np.zeros(n_veh),
                                velocity=np.column_stack([speed, np.zeros(n_veh)]),
                                kind=np.zeros(n_veh, np.int8), ego_pose=pose))
        n_false = rng.poisson(3)
        det = np.concatenate([xyz[seen] - [ego_x, 0, 0] + rng.normal(0, 0.15, (seen.sum(), 3)),
                              rng.uniform([-20, -10, 0], [90, 10, 0], (n_false, 3))])
        m = det.shape[0]
        origin = np.r_[np.full(seen.sum(), ORIGIN_TRUE),
                       np.where(np.arange(n_false) % 2, ORIGIN_GHOST, ORIGIN_CLUTTER)]
        score = np.r_[rng.uniform(3, 10, seen.sum()), rng.uniform(-1, 4, n_false)]
        sensor.append(SensorFrame(
            detections=Detections(det, np.tile([4.2, 1.8, 1.5], (m, 1)), np.zeros(m), score),
            truth_id=np.r_[ids[seen], np.full(n_false, -1)].astype(np.int64),
            origin=origin.astype(np.int8), ghost_id=np.full(m, -1),
            visible=seen.astype(float), evaluable=hidden_until < t))
    return truth, sensor


def track(truth, sensor):
    try:
        trk = make_tracker("robmot", preset("casa"))
    except ImportError:
        trk = make_tracker("oracle", preset("casa"))
    hist = [trk.step(s, tf.ego_pose) for tf, s in zip(truth, sensor, strict=False)]
    return trk.name if hasattr(trk, "name") else "tracker", trk.finalize(hist)


def _timed(f):
    t0, c0 = time.perf_counter(), time.process_time()
    out = f()
    return out, time.perf_counter() - t0, time.process_time() - c0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--vehicles", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args(argv)
    truth, sensor = synthetic_run(a.frames, a.vehicles)
    name, tracks = track(truth, sensor)             # warm-up: imports, kernels
    for sim in SIMILARITIES:
        evaluate(truth, sensor, tracks, similarity=sim, tracker_name=name, seed=0)
    n_rows = sum(len(k) for k in tracks)
    print(f"run: {a.frames} frames, {a.vehicles} vehicles, {n_rows} track rows ({name}); "
          f"median of {a.repeats} repeats after one warm-up")
    wall: dict[str, list[float]] = {k: [] for k in ("tracker", "testbed") + SIMILARITIES}
    cpu: dict[str, list[float]] = {k: [] for k in wall}
    out = {}
    for _ in range(a.repeats):
        _, w, c = _timed(lambda: track(truth, sensor))
        wall["tracker"].append(w)
        cpu["tracker"].append(c)
        for sim in SIMILARITIES:
            out[sim], w, c = _timed(lambda sim=sim: evaluate(
                truth, sensor, tracks, similarity=sim, tracker_name=name, seed=0))
            wall[sim].append(w)
            cpu[sim].append(c)
        tb = build_tables(truth, sensor, tracks, "center")
        _, w, c = _timed(lambda tb=tb: raw_counts(tb))
        wall["testbed"].append(w)
        cpu["testbed"].append(c)
    med = {k: (statistics.median(wall[k]), statistics.median(cpu[k])) for k in wall}
    print(f"tracker wall {med['tracker'][0]:.3f} s, cpu {med['tracker'][1]:.3f} s")
    for sim in SIMILARITIES:
        s = out[sim]["summary"]
        ratio = med[sim][1] / med["tracker"][1]
        # a run's metrics use the centre similarity (sim.run.runner); the rotated IoU's own cost
        # (numpy, sim.metrics.similarity) comes on top when it is asked for
        verdict = f" — target <= 2x: {'OK' if ratio <= 2.0 else 'OVER'}" if sim == "center" else ""
        print(f"{sim:6s} wall median {med[sim][0]:.3f} s (min {min(wall[sim]):.3f}), "
              f"cpu median {med[sim][1]:.3f} s | HOTA {s['HOTA']:.3f} MOTA {s['MOTA']:.3f} "
              f"IDSW {s['IDSW']} drift {s['drift_mean_m']:.2f} m reid {s['reid_rate']:.2f} "
              f"ghost tracks {s['ghost_tracks_confirmed']} | metrics / tracker (cpu) "
              f"{ratio:.2f}x{verdict}")
    print(f"testbed metrics (drift, re-id, ghosts, latency; of the centre run) cpu "
          f"{med['testbed'][1]:.3f} s, {med['testbed'][1] / med['center'][1]:.0%} of the metrics")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
