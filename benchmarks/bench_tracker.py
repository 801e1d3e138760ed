"""Frames per second of RobMOT: tracker only, end to end, and against a per-track filterpy one.

Workloads
  dense   synthetic KITTI-like load, one sequence: 15 cars driving (scores 3-8, box jitter of
          the casa D_t) + 40 low-score boxes (0-0.3) scattered in 80 m x 80 m, every frame;
          seeded
  casa    the real CasA detections, data/kitti/detections/casa (20 files, 6,949 frames)

Figures (medians over --repeats)
  tracker-only  Tracker.step over detections pre-built as robmot.Detections, one fresh
                tracker per sequence (the paper's 3,221 FPS is this kind of figure)
  sequence      robmot.track_sequence over each sequence's pre-built arrays: the whole
                sequence in one compiled call (what `robmot track` runs)
  end-to-end    `robmot track` in process: parse every file, track, write every result file
  process       one `robmot track` subprocess, interpreter start and imports included
  filterpy      benchmarks/filterpy_baseline.py (one filterpy KalmanFilter per track, greedy
                association) on the first frames of every sequence (~--baseline-frames in all);
                ratio = tracker-only / filterpy, both timed on those same frames

Run:  robmot bench [--quick]     or     python benchmarks/bench_tracker.py [--quick]
"""
from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DEFAULT_CASA = REPO / "data" / "kitti" / "detections" / "casa"


# ----------------------------------------------------------------------------------------
# workloads

def dense_sequence(n_frames: int, seed: int = 0, n_cars: int = 15, n_low: int = 40):
    """(frame, xyz, lwh, yaw, score) of the dense synthetic load, LiDAR frame."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    dt, span = 0.1, 80.0
    lane_y = rng.uniform(-20, 20, n_cars)
    x0 = rng.uniform(0, span, n_cars)
    speed = rng.uniform(0, 15, n_cars)               # some parked, some driving [m/s]
    sx, sy = np.sqrt(0.034966), np.sqrt(0.019720)    # casa D_t as the detector's jitter
    f = np.arange(n_frames)
    car_x = (x0[None, :] + speed[None, :] * dt * f[:, None]) % span   # wrap: a new car enters
    car = np.stack([car_x, np.broadcast_to(lane_y, car_x.shape), np.full(car_x.shape, -0.8)], -1)
    car[..., 0] += rng.normal(0, sx, car_x.shape)
    car[..., 1] += rng.normal(0, sy, car_x.shape)
    low = np.stack(
        [
            rng.uniform(0, span, (n_frames, n_low)),
            rng.uniform(-40, 40, (n_frames, n_low)),
            np.full((n_frames, n_low), -0.8),
        ],
        -1,
    )
    xyz = np.concatenate([car, low], axis=1).reshape(-1, 3)
    score = np.concatenate([rng.uniform(3, 8, (n_frames, n_cars)),
                            rng.uniform(0, 0.3, (n_frames, n_low))], axis=1).ravel()
    k = xyz.shape[0]
    frame = np.repeat(f, n_cars + n_low)
    lwh = np.tile([4.2, 1.8, 1.6], (k, 1)) + rng.normal(0, 0.05, (k, 3))
    yaw = np.where(np.tile(np.r_[np.ones(n_cars), np.zeros(n_low)], n_frames) > 0, 0.0,
                   rng.uniform(-np.pi, np.pi, k))
    return frame, xyz, lwh, yaw, score


def write_dense_folder(folder: Path, n_frames: int, seed: int = 0) -> None:
    from sim.io.kitti import write_detections

    frame, xyz, lwh, yaw, score = dense_sequence(n_frames, seed)
    folder.mkdir(parents=True, exist_ok=True)
    bbox = np.tile([100.0, 150.0, 200.0, 250.0], (frame.size, 1))
    write_detections(folder / "0000.txt", frame, xyz, lwh, yaw, score, bbox2d=bbox)


def load_frames(folder: Path):
    """Per sequence, the list of robmot.Detections per frame (pre-built, as the paper times)."""
    from robmot import Detections
    from sim.io.kitti import load_sequence, sequence_files

    seqs = []
    for path in sequence_files(folder):
        seq, boxes, _ = load_sequence(path)
        order = np.argsort(boxes.frame, kind="stable")
        fr = boxes.frame[order]
        b = np.searchsorted(fr, np.arange(seq.n_frames + 1))
        xyz, lwh, yaw, sc = (
            boxes.xyz[order],
            boxes.lwh[order],
            boxes.yaw[order],
            boxes.score[order],
        )
        seqs.append([Detections(xyz[b[i]:b[i + 1]], lwh[b[i]:b[i + 1]], yaw[b[i]:b[i + 1]],
                                sc[b[i]:b[i + 1]]) for i in range(seq.n_frames)])
    return seqs


def plain_copy(folder: Path, dest: Path) -> Path:
    """dest/NNNN.txt for every NNNN.txt or NNNN.txt.gz of folder (gunzipped)."""
    from sim.io.kitti import read_bytes, sequence_files, sequence_name

    dest.mkdir(parents=True, exist_ok=True)
    for path in sequence_files(folder):
        (dest / f"{sequence_name(path)}.txt").write_bytes(read_bytes(path))
    return dest


def load_arrays(folder: Path):
    """Per sequence, (frame, xyz, lwh, yaw, score, n_frames) arrays, as track_sequence takes."""
    from sim.io.kitti import load_sequence, sequence_files

    out = []
    for path in sequence_files(folder):
        seq, b, _ = load_sequence(path)
        out.append((b.frame, b.xyz, b.lwh, b.yaw, b.score, seq.n_frames))
    return out


# ----------------------------------------------------------------------------------------
# timings

def time_tracker(seqs, config) -> float:
    from robmot.tracker import Tracker

    t0 = time.perf_counter()
    for frames in seqs:
        tracker = Tracker(config)
        for dets in frames:
            tracker.step(dets)
    return time.perf_counter() - t0


def time_sequence(arrays, config) -> float:
    from robmot import track_sequence

    t0 = time.perf_counter()
    for frame, xyz, lwh, yaw, score, n in arrays:
        track_sequence(frame, xyz, lwh, yaw, score, config, n_frames=n)
    return time.perf_counter() - t0


def time_end_to_end(folder: Path, config) -> float:
    from sim.kitti.track import track_folder

    out = Path(tempfile.mkdtemp(prefix="robmot-bench-out-"))
    try:
        t0 = time.perf_counter()
        track_folder(folder, out, config)
        return time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)


def time_process(folder: Path, tracker_args: list[str]) -> float:
    """One whole `robmot track FOLDER OUT <tracker_args>` subprocess [s]."""
    out = Path(tempfile.mkdtemp(prefix="robmot-bench-proc-"))
    code = "import sys; from sim.cli import main; sys.exit(main())"
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    try:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code, "track", str(folder), str(out / "o"),
                        *tracker_args], check=True, capture_output=True, env=env)
        return time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)


def baseline_subset(seqs, max_frames: int):
    """The first frames of every sequence, about max_frames in all (a prefix of one sequence
    would be unrepresentative: KITTI sequences differ a lot in load)."""
    per = -(-max_frames // max(len(seqs), 1))
    return [frames[:per] for frames in seqs]


def time_filterpy(seqs, config) -> float:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from filterpy_baseline import FilterpyTracker

    t0 = time.perf_counter()
    for frames in seqs:
        tracker = FilterpyTracker(config)
        for dets in frames:
            tracker.step(dets.xyz, dets.score)
    return time.perf_counter() - t0


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo, else platform.processor(), else "unknown CPU":
    the CPU that machine() names and bench_check.py's machine kind records."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def machine() -> str:
    cpu = cpu_model()
    import pyarrow

    from robmot import _kernels

    k = _kernels.kernels()
    kernels = k.origin + (f" ({k.note})" if k.note else "")
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"numpy {np.__version__}, pyarrow {pyarrow.__version__}; tracker kernels: {kernels}")


# ----------------------------------------------------------------------------------------
def bench_workload(name, folder, config, tracker_args, repeats, baseline_frames, process=True):
    seqs = load_frames(folder)
    frames = sum(len(s) for s in seqs)
    boxes = sum(len(d) for s in seqs for d in s)
    time_tracker(seqs[:1], config)                       # warm imports / caches
    trk = statistics.median(time_tracker(seqs, config) for _ in range(repeats))
    arrays = load_arrays(folder)
    seq_t = statistics.median(time_sequence(arrays, config) for _ in range(repeats))
    e2e = statistics.median(time_end_to_end(folder, config) for _ in range(repeats))
    proc = time_process(folder, tracker_args) if process else float("nan")
    sub = baseline_subset(seqs, baseline_frames)
    fp_n = sum(len(f) for f in sub)
    fp = fp_n / time_filterpy(sub, config)
    ours_sub = fp_n / statistics.median(time_tracker(sub, config) for _ in range(repeats))
    return dict(
        name=name,
        frames=frames,
        per_frame=boxes / max(frames, 1),
        tracker=frames / trk,
        sequence=frames / seq_t,
        e2e=frames / e2e,
        process=frames / proc,
        filterpy=fp,
        filterpy_frames=fp_n,
        ratio=ours_sub / fp,
    )


def format_table(rows) -> str:
    head = (f"{'workload':<26}{'frames':>8}{'boxes/fr':>9}{'tracker fps':>13}{'sequence':>10}"
            f"{'end-to-end':>12}{'process':>10}{'filterpy fps':>14}{'ratio':>8}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['name']:<26}{r['frames']:>8}{r['per_frame']:>9.1f}{r['tracker']:>13,.0f}"
                     f"{r['sequence']:>10,.0f}{r['e2e']:>12,.0f}{r['process']:>10,.0f}{r['filterpy']:>14,.0f}"
                     f"{r['ratio']:>7,.1f}x")
    return "\n".join(lines)


def run_bench(quick=False, casa=None, frames=None, repeats=None, baseline_frames=None,
              preset_name="casa", out=print, config_file=None) -> list[dict]:
    """`config_file`: a preset file (robmot tune's) timed instead of the named preset."""
    from robmot.config import preset

    if config_file is not None:
        from sim.trackers.preset_file import read_preset_file

        config = read_preset_file(config_file).config
        tracker_args = ["--config", str(Path(config_file).resolve())]
        preset_name = f"file {config_file}"
    else:
        config = preset(preset_name)
        tracker_args = ["--preset", preset_name]
    n_dense = frames or (500 if quick else 5000)
    repeats = repeats or (1 if quick else 3)
    baseline_frames = baseline_frames or (200 if quick else 1000)
    out(f"machine: {machine()}")
    out(
        f"preset {preset_name}; medians over {repeats} repeat(s); the filterpy baseline and the "
        f"ratio use the first ~{baseline_frames} frames of each workload "
        "(spread over its sequences)"
    )
    rows = []
    tmp = Path(tempfile.mkdtemp(prefix="robmot-bench-"))
    try:
        write_dense_folder(tmp / "dense", n_dense)
        rows.append(bench_workload("dense 15 cars + 40 low", tmp / "dense", config, tracker_args,
                                   repeats, baseline_frames))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    casa = Path(casa) if casa else DEFAULT_CASA
    note = None
    if casa.is_dir() and any(casa.glob("[0-9][0-9][0-9][0-9].txt*")):
        tmp = Path(tempfile.mkdtemp(prefix="robmot-bench-"))
        try:   # timed on plain text, as the detectors write it (the vendored copy is gzipped)
            rows.append(bench_workload("CasA (real KITTI)", plain_copy(casa, tmp / "casa"),
                                       config, tracker_args, repeats, baseline_frames))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    else:
        note = f"note: real CasA detections not found at {casa}: that row is skipped"
    out(format_table(rows))
    if note:
        out(note)
    out("tracker = Tracker.step on pre-built arrays; sequence = robmot.track_sequence on "
        "pre-built arrays; end-to-end = parse + track + write in process; process = one "
        "`robmot track` subprocess; ratio = tracker / filterpy on the same frames")
    return rows


def main(argv=None) -> int:
    from sim.cli.bench import add_arguments, run

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main())
