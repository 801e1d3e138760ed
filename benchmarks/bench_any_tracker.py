"""Frames/s of any tracker of the testbed on KITTI detection files (`robmot bench --tracker`).

    python benchmarks/bench_any_tracker.py --tracker ab3dmot --preset pointrcnn \
        --detections data/kitti/detections/pointrcnn --split val

Two figures, medians over --repeats, measured in one process: "step" is tracker.step alone on
frames already built (the protocol's KittiFrame: detections, bbox2d, kitti rows, calib), the
figure trackers' papers quote; "end-to-end" is `robmot track` in process (parse, track frame
by frame, write every file). RobMOT itself has the fuller benchmark (benchmarks/bench_tracker.py,
`robmot bench` without --tracker): its compiled sequence call is not a per-frame step.
"""
from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _frames(det_dir: Path, calib_dir: Path | None, sequences):
    """[(sequence, [(KittiFrame, pose)])] of the chosen sequences."""
    import numpy as np

    from robmot.types import Detections
    from sim.io.kitti import load_sequence, sequence_files, sequence_name
    from sim.kitti.track import _KITTI_COLUMNS, KittiFrame

    out = []
    for f in sequence_files(det_dir, "detections"):
        name = sequence_name(f)
        if sequences is not None and name not in sequences:
            continue
        seq, boxes, calib = load_sequence(f, calib_dir, None)
        order = np.argsort(boxes.frame, kind="stable")
        cut = np.searchsorted(boxes.frame[order], np.arange(seq.n_frames + 1))
        frames = []
        for t in range(seq.n_frames):
            sel = order[cut[t]:cut[t + 1]]
            det = Detections(boxes.xyz[sel], boxes.lwh[sel], boxes.yaw[sel], boxes.score[sel])
            raw = {k: getattr(seq, k)[sel] for k in _KITTI_COLUMNS}
            frames.append(KittiFrame(det, t, boxes.bbox2d[sel], raw, calib))
        out.append((name, frames))
    return out


def _make(name: str, settings: dict, preset: str | None):
    from robmot.config import preset as robmot_preset
    from sim.trackers import make_tracker, uses_robmot_config

    if uses_robmot_config(name):
        config = robmot_preset(preset or "casa")
        return lambda: make_tracker(name, config)
    ctx = {"dt": 0.1, **({"preset": preset} if preset else {})}
    return lambda: make_tracker(name, settings=settings, context=ctx)


def time_steps(seqs, make) -> float:
    t0 = time.perf_counter()
    for _, frames in seqs:
        trk = make()
        for fr in frames:
            trk.step(fr, None)
    return time.perf_counter() - t0


def time_end_to_end(det_dir: Path, calib_dir, name: str, settings: dict, preset, sequences):
    from robmot.config import preset as robmot_preset
    from sim.kitti.track import track_folder
    from sim.trackers import uses_robmot_config

    out = Path(tempfile.mkdtemp(prefix="robmot-bench-any-"))
    config = robmot_preset(preset or "casa") if uses_robmot_config(name) else None
    ctx = {"dt": 0.1, **({"preset": preset} if preset else {})}
    try:
        t0 = time.perf_counter()
        track_folder(det_dir, out / "o", config, calib_dir, None, sequences=sequences,
                     tracker=(name, settings, ctx))
        return time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)


def run(name: str, settings: dict, preset, det_dir, calib_dir, split: str, repeats: int,
        out=print) -> dict:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_tracker import machine

    from sim.io import vendored
    from sim.io.kitti import sequence_files, sequence_name
    from sim.kitti.splits import label_sequences, resolve_split

    det_dir = Path(det_dir)
    have = [sequence_name(f) for f in sequence_files(det_dir, "detections")]
    named = resolve_split(split, list(label_sequences(vendored.LABELS)), str(vendored.LABELS))
    sequences = [s for s in named if s in have]      # e.g. CasA has no 0019
    seqs = _frames(det_dir, calib_dir, set(sequences))
    n = sum(len(f) for _, f in seqs)
    boxes = sum(len(fr.detections) for _, f in seqs for fr in f)
    make = _make(name, settings, preset)
    time_steps(seqs[:1], make)                           # warm imports and caches
    step = statistics.median(time_steps(seqs, make) for _ in range(repeats))
    e2e = statistics.median(time_end_to_end(det_dir, calib_dir, name, settings, preset,
                                            sequences) for _ in range(repeats))
    row = dict(tracker=name, preset=preset, sequences=len(seqs), frames=n,
               boxes_per_frame=boxes / max(n, 1), step_fps=n / step, e2e_fps=n / e2e,
               step_s=step, e2e_s=e2e)
    out(f"machine: {machine()}")
    out(f"{name}{f' --preset {preset}' if preset else ''} on {det_dir} ({split}: {len(seqs)} "
        f"sequences, {n} frames, {row['boxes_per_frame']:.1f} boxes a frame), medians of "
        f"{repeats}: step {row['step_fps']:,.0f} frames/s ({step:.2f} s), robmot track in "
        f"process {row['e2e_fps']:,.0f} frames/s ({e2e:.2f} s)")
    return row


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tracker", required=True)
    p.add_argument("--tracker-set", action="append", default=[], dest="tracker_set")
    p.add_argument("--preset", default=None)
    p.add_argument("--detections", default=str(REPO / "data/kitti/detections/casa"))
    p.add_argument("--calib", default=str(REPO / "data/kitti/calib"))
    p.add_argument("--split", default="val")
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args(argv)
    from sim.cli.tracker_args import parse_tracker_set

    run(a.tracker, parse_tracker_set(a.tracker_set), a.preset, a.detections, a.calib, a.split,
        a.repeats)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
