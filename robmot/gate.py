"""A. Multi-stage observational gate (paper Algorithm 1).

A detection with score ≤ α_conf is dropped (also when α_conf = α_nconf: Algorithm 1 drops
before it passes); one with score ≥ α_nconf passes; one in between passes only when it lies
within σ (BEV Euclidean) of a confirmed track's last state estimate. With bounds="code" (the
authors' C++) the thresholds fall the other way: a score equal to α_conf is kept and a
distance equal to σ is not near.
The paper gates before projecting to the world; distances are frame-invariant, so we compare
world-frame detections with world-frame tracks, which is the same test.
"""
from __future__ import annotations

import numpy as np

from robmot._typing import BoolArray, FloatArray


def observational_gate(score: FloatArray, det_xy: FloatArray, confirmed_xy: FloatArray,
                       alpha_conf: float, alpha_nconf: float, sigma: float,
                       bounds: str = "paper") -> BoolArray:
    """Boolean mask (M,) of the detections that pass."""
    code = bounds == "code"
    above = score >= alpha_conf if code else score > alpha_conf
    passed = above & (score >= alpha_nconf)
    middle = above & ~passed
    if middle.any() and confirmed_xy.shape[0]:
        m = det_xy[middle]
        dx = m[:, 0:1] - confirmed_xy[:, 0]
        dy = m[:, 1:2] - confirmed_xy[:, 1]
        d2 = dx * dx + dy * dy
        near = (d2 < sigma * sigma if code else d2 <= sigma * sigma).any(axis=1)
        passed[np.flatnonzero(middle)[near]] = True
    return passed
