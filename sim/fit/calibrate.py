"""The detector's noise D_t from truth and detections over whole folders, as a library
(`robmot calibrate`, sim/cli/calibrate.py, is the command; the reproductions call it):
calibrate_folders. The matching (match_frame, matched_pairs) is sim.fit.match's and the
estimates (estimate, estimate_by_range, fit_variance) are sim.fit.dt's, re-exported here.
"""
from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from sim.base.errors import UserError
from sim.fit.dt import RANGE_EDGES_M, NoiseEstimate, RangeNoise, estimate, estimate_by_range
from sim.fit.dt import fit_variance as _fit_variance
from sim.fit.match import match_frame, matched_pairs
from sim.io.kitti import LidarBoxes, load_sequence, sequence_files, sequence_name
from sim.kitti.splits import resolve_split
from sim.truth.kitti import KITTI_KINDS

# the names' older home (sim.cli.calibrate re-exports them from here)
__all__ = ["RANGE_EDGES_M", "NoiseEstimate", "RangeNoise", "_fit_variance", "calibrate_folders",
           "estimate", "estimate_by_range", "match_frame", "matched_pairs"]


def _select(boxes: LidarBoxes, types: set[str], min_score: float | None) -> LidarBoxes:
    keep = np.isin(boxes.type, list(types))
    if min_score is not None:
        keep &= ~(boxes.score < min_score)
    return LidarBoxes(boxes.frame[keep], boxes.track_id[keep], boxes.type[keep],
                      boxes.xyz[keep], boxes.lwh[keep], boxes.yaw[keep], boxes.score[keep],
                      boxes.bbox2d[keep])


def calibrate_folders(truth_dir: str | Path, det_dir: str | Path,
                      calib_dir: str | Path | None = None, gate: float = 2.0,
                      types: Iterable[str] = ("Car",), min_score: float | None = None,
                      split: str | None = None,
                      by_range: bool = False) -> tuple[NoiseEstimate | RangeNoise, list[str]]:
    """Estimate over every sequence present in both folders (and in `split`, a split name or
    list as `robmot eval --split` takes, when given); returns (estimate, sequences) — a
    NoiseEstimate, or with by_range a RangeNoise."""
    if not (gate > 0 and math.isfinite(gate)):
        raise UserError(f"--gate: expected a finite distance > 0 m, got {gate}")
    if min_score is not None and not math.isfinite(min_score):
        raise UserError(f"--min-score: expected a finite score, got {min_score}")
    unknown = [t for t in types if t not in KITTI_KINDS]
    if unknown:
        raise UserError(f"--types: {', '.join(map(repr, unknown))} is not a KITTI object type "
                        f"(expected some of {', '.join(KITTI_KINDS)})")
    if calib_dir is not None and not Path(calib_dir).is_dir():
        raise UserError(f"{calib_dir}: calibration folder not found")
    truth_files = {sequence_name(p): p for p in sequence_files(truth_dir, "truth")}
    det_files = {sequence_name(p): p for p in sequence_files(det_dir, "detections")}
    common = sorted(set(truth_files) & set(det_files))
    if split is not None:
        common = [c for c in common
                  if c in resolve_split(split, list(truth_files), str(truth_dir))]
    if not common:
        raise UserError(f"{truth_dir} and {det_dir}: no sequence NNNN.txt in both folders")
    types = set(types)
    res: Any   # the pairs' arrays, then their concatenation
    xy: Any
    res, xy = [], []
    for name in common:
        _, truth, _ = load_sequence(truth_files[name], calib_dir)
        _, dets, _ = load_sequence(det_files[name], calib_dir)
        e, p = matched_pairs(_select(truth, types, None), _select(dets, types, min_score), gate)
        res.append(e)
        xy.append(p)
    res, xy = np.concatenate(res), np.concatenate(xy)
    return (estimate_by_range(res, xy) if by_range else estimate(res)), common
