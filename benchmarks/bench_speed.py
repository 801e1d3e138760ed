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

Per call (--per-call): what Tracker.step costs around its compiled frame, on every vendored
detector (data/kitti/detections/*, each with its preset), on light frames (CasA's boxes scored
>= its alpha_nconf: 4.3 a frame, the size of VirConv's frames) and on empty frames. Per load,
medians of --repeats passes (a fresh tracker per sequence) after a warm-up pass:
  step      Tracker.step frame by frame on pre-built Detections [frames/s, µs a frame]
  sequence  robmot.track_sequence on the same frames (one compiled call a sequence)
  overhead  step − sequence [µs a call]: the frame's work is the same in both, so this is
            what a call costs around it (argument passing, the Tracks, Python)
each as wall time and as CPU time of this process (time.process_time: on a shared machine
the wall time also holds the time other processes had the cores). Against the authors' C++
tracking loop (its own timer), given per load with --cpp NAME=FPS (measured in the same
window); the pass bar is issue 29's: step >= 2x and sequence >= 3x the C++ loop, overhead
<= 5 µs a call (CPU time) on every load. Exit status 1 when a bar is missed.

Run:  .venv/bin/python benchmarks/bench_speed.py [--quick]
      .venv/bin/python benchmarks/bench_speed.py --per-call [--cpp casa=57000 ...]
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


# ----------------------------------------------------------------------------------------
# per call

DETECTIONS = HERE.parent / "data" / "kitti" / "detections"
STEP_VS_CPP = 2.0        # issue 29: Tracker.step >= 2x the authors' C++ loop on every load
SEQUENCE_VS_CPP = 3.0    # ... and robmot.track_sequence >= 3x
MAX_OVERHEAD_US = 5.0    # ... and at most 5 µs a call around the compiled frame


def _clocks():
    return time.perf_counter(), time.process_time()


def _time_step(seqs, config) -> tuple[float, float]:
    """(wall, cpu) seconds of Tracker.step over every frame, a fresh tracker per sequence."""
    w0, c0 = _clocks()
    for frames in seqs:
        tracker = Tracker(config)
        step = tracker.step
        for dets in frames:
            step(dets)
    w1, c1 = _clocks()
    return w1 - w0, c1 - c0


def _as_arrays(seqs):
    """Per sequence, track_sequence's arguments for the same frames."""
    out = []
    for frames in seqs:
        n = len(frames)
        frame = np.repeat(np.arange(n), [len(d) for d in frames])
        cat = [np.concatenate([getattr(d, f) for d in frames]) if n else np.zeros((0, 3))
               for f in ("xyz", "lwh", "yaw", "score")]
        out.append((frame, *cat, n))
    return out


def _time_sequence(arrays, config) -> tuple[float, float]:
    from robmot import track_sequence

    w0, c0 = _clocks()
    for frame, xyz, lwh, yaw, score, n in arrays:
        track_sequence(frame, xyz, lwh, yaw, score, config, n_frames=n)
    w1, c1 = _clocks()
    return w1 - w0, c1 - c0


def per_call_loads(quick: bool):
    """(name, sequences of pre-built Detections, config) of every load --per-call times."""
    loads = []
    for folder in sorted(p for p in DETECTIONS.iterdir() if p.is_dir()):
        seqs = load_frames(folder)
        if quick:
            seqs = [s[:150] for s in seqs]
        loads.append((folder.name, seqs, preset(folder.name)))
    casa = next((s for name, s, _ in loads if name == "casa"), None)
    if casa is not None:
        c = preset("casa")
        loads.append(("light", [[d.take(d.score >= c.alpha_nconf) for d in s] for s in casa], c))
    loads.append(("empty", [[Detections.empty()] * (1000 if quick else 5000)], preset("casa")))
    return loads


def bench_per_call(name, seqs, config, repeats) -> dict:
    frames = sum(len(s) for s in seqs)
    boxes = sum(len(d) for s in seqs for d in s) / max(frames, 1)
    arrays = _as_arrays(seqs)
    _time_step(seqs[:1], config)                       # warm-up, untimed
    _time_sequence(arrays[:1], config)
    step, seq = [], []
    for _ in range(repeats):                            # alternated: the same machine state
        step.append(_time_step(seqs, config))
        seq.append(_time_sequence(arrays, config))
    row = dict(name=name, frames=frames, boxes=boxes)
    for k, clock in enumerate(("wall", "cpu")):
        st = statistics.median(t[k] for t in step) / frames * 1e6
        sq = statistics.median(t[k] for t in seq) / frames * 1e6
        row[clock] = dict(step_us=st, seq_us=sq, step_fps=1e6 / st, seq_fps=1e6 / sq,
                          overhead_us=st - sq)
    return row


def parse_cpp(items) -> dict[str, float]:
    out = {}
    for item in items or ():
        name, sep, fps = item.partition("=")
        try:
            out[name] = float(fps)
        except ValueError:
            raise SystemExit(f"--cpp {item}: expected NAME=FRAMES_PER_SECOND") from None
        if not sep or out[name] <= 0:
            raise SystemExit(f"--cpp {item}: expected NAME=FRAMES_PER_SECOND (> 0)")
    return out


def format_per_call(rows, cpp) -> tuple[str, list[str]]:
    head = (f"{'load':<10}{'frames':>7}{'boxes/fr':>9}{'step fps':>10}{'seq fps':>10}"
            f"{'step µs':>9}{'seq µs':>8}{'ovh µs':>8}{'| cpu: step fps':>16}{'ovh µs':>8}"
            f"{'C++ fps':>9}{'step/C++':>9}{'seq/C++':>8}")
    lines, missed = [head, "-" * len(head)], []
    for r in rows:
        w, c = r["wall"], r["cpu"]
        k = cpp.get(r["name"])
        ratio = (f"{k:>9,.0f}{w['step_fps'] / k:>8.2f}x{w['seq_fps'] / k:>7.2f}x" if k
                 else f"{'-':>9}{'-':>9}{'-':>8}")
        lines.append(f"{r['name']:<10}{r['frames']:>7}{r['boxes']:>9.1f}{w['step_fps']:>10,.0f}"
                     f"{w['seq_fps']:>10,.0f}{w['step_us']:>9.2f}{w['seq_us']:>8.2f}"
                     f"{w['overhead_us']:>8.2f}{c['step_fps']:>16,.0f}{c['overhead_us']:>8.2f}"
                     f"{ratio}")
        if c["overhead_us"] > MAX_OVERHEAD_US:
            missed.append(f"{r['name']}: {c['overhead_us']:.2f} µs a call (CPU) > "
                          f"{MAX_OVERHEAD_US:g}")
        if k and w["step_fps"] < STEP_VS_CPP * k:
            missed.append(f"{r['name']}: step {w['step_fps'] / k:.2f}x the C++ < {STEP_VS_CPP:g}x")
        if k and w["seq_fps"] < SEQUENCE_VS_CPP * k:
            missed.append(f"{r['name']}: sequence {w['seq_fps'] / k:.2f}x the C++ < "
                          f"{SEQUENCE_VS_CPP:g}x")
    return "\n".join(lines), missed


def main_per_call(a) -> int:
    cpp = parse_cpp(a.cpp)
    repeats = a.repeats or (3 if a.quick else 7)
    print(f"machine: {machine()}; load average {os.getloadavg()[0]:.1f}")
    print(f"Tracker.step per call; medians of {repeats} alternated passes after a warm-up pass")
    rows = [bench_per_call(name, seqs, config, repeats)
            for name, seqs, config in per_call_loads(a.quick)]
    table, missed = format_per_call(rows, cpp)
    print(table)
    print("step, seq: wall time; ovh = step − seq µs a call; cpu: the same in this process's "
          "CPU time; C++: the authors' tracking loop as given by --cpp (its own timer, wall)")
    unknown = sorted(set(cpp) - {r["name"] for r in rows})
    if unknown:
        print(f"note: --cpp for loads not timed here: {', '.join(unknown)}")
    if not cpp:
        print("note: no --cpp figures: the ratios to the authors' C++ loop are not checked")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    if missed:
        print("FAIL: " + "; ".join(missed))
        return 1
    print(f"PASS: overhead <= {MAX_OVERHEAD_US:g} µs a call on every load"
          + (f"; step >= {STEP_VS_CPP:g}x and sequence >= {SEQUENCE_VS_CPP:g}x the C++ loop "
             f"on {', '.join(sorted(cpp))}" if cpp else ""))
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer frames and repeats (a smoke run)")
    p.add_argument("--repeats", type=int, default=None,
                   help="repeats per figure (default 5; 7 with --per-call)")
    p.add_argument("--preset", default="casa")
    p.add_argument("--per-call", action="store_true",
                   help="Tracker.step's cost a call on every vendored detector, light and empty "
                        "frames, against track_sequence and the authors' C++ loop (--cpp)")
    p.add_argument("--cpp", action="append", metavar="NAME=FPS",
                   help="with --per-call: the authors' C++ tracking loop on load NAME (casa, "
                        "pointrcnn, pvrcnn, second, light), frames/s by its own timer, measured "
                        "in the same window (repeatable)")
    a = p.parse_args(argv)
    if a.per_call:
        return main_per_call(a)
    if a.cpp:
        p.error("--cpp: only with --per-call")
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
