"""D. Trajectory validity mechanism (paper eq. "validation_track").

    f_t = s_t · e^(−d_t) − d_t / s_t + f_k,     d_t = t − (k + 1)

s_t is the score of the observation associated at frame t, k the frame of the previous
associated observation (d_t = 0 for consecutive frames). A track is confirmed once f exceeds
α_legit and never reverts.

The formula needs s > 0, but several detectors' native scores are ≤ 0 and the presets admit
them (α_conf < 0). `paper` uses s' = max(s, score_floor) (a tiny positive floor: a ≤ 0 score
earns ~no reward, and a gap after it is heavily penalised, which is the formula's intent for
weak evidence); `code` uses s' = max(s, 1) as the authors' C++ does.
"""
from __future__ import annotations

import numpy as np


def effective_score(s: np.ndarray, mode: str, score_floor: float) -> np.ndarray:
    return np.maximum(s, 1.0) if mode == "code" else np.maximum(s, score_floor)


def certainty_increment(s: np.ndarray, d: np.ndarray, mode: str = "paper",
                        score_floor: float = 0.01) -> np.ndarray:
    """s·e^(−d) − d/s with the score rule of `mode` ("paper" | "code")."""
    s = effective_score(s, mode, score_floor)
    return s * np.exp(-d) - d / s
