"""E. The cache: which tracks to drop after a frame.

RobMOT drops a track when its estimation uncertainty is high: diag(P) in x or y above
σ_est_certainty (the authors' code compares the variance P_xx, P_yy with 4 m²; reading the
paper's "4 meters" as a standard deviation is the `certainty_as="std"` switch). The baseline
(validity off) drops a track after a fixed number of frames without an observation.
"""
from __future__ import annotations

import numpy as np


def uncertain(P_xx: np.ndarray, P_yy: np.ndarray, sigma_est: float, as_: str = "variance"):
    limit = sigma_est if as_ == "variance" else sigma_est * sigma_est
    return (P_xx > limit) | (P_yy > limit)


def too_old(frames_unmatched: np.ndarray, max_age: int) -> np.ndarray:
    return frames_unmatched >= max_age
