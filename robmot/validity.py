"""D. Trajectory validity mechanism (paper eq. "validation_track").

    f_t = s_t · e^(−d_t) − d_t / s_t + f_k,     d_t = t − (k + 1)

s_t is the score of the observation associated at frame t, k the frame of the previous
associated observation (d_t = 0 for consecutive frames). A track is confirmed once f exceeds
α_legit and never reverts.

The formula needs s > 0, but several detectors' native scores are ≤ 0 and the presets admit
them (α_conf < 0). `paper` uses s' = max(s, score_floor) (a tiny positive floor: a ≤ 0 score
earns ~no reward, and a gap after it is heavily penalised, which is the formula's intent for
weak evidence); `code` uses s' = max(s, 1) as the authors' C++ does.

Which tracks an online tracker reports (`is_reported`) is decided here too: the confirmed
ones, on the frames they are detected (or on every frame with report_coasting).

These rules are the single specification: the numpy tracker calls them on arrays, and
robmot/_fast/ compiles the same functions (numba) for one track at a time, so they are
written with operations that mean the same on a scalar and on an array.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from typing import TypeVar

    from robmot._typing import BoolArray, FloatArray

    # each rule takes scalars (robmot/_fast/, one track) or arrays (robmot/tracker.py);
    # numpy types a ufunc of Python floats as Any (it is a np.float64, a float): the
    # `no-any-return` ignores below are that case
    _F = TypeVar("_F", float, FloatArray)
    _B = TypeVar("_B", bool, BoolArray)


def effective_score(s: _F, code: bool, score_floor: float) -> _F:
    """s' = max(s, 1) with the code's rule, else max(s, score_floor) (scalar or array)."""
    return np.maximum(s, 1.0 if code else score_floor)  # type: ignore[no-any-return]


def certainty_increment(s: _F, d: _F, code: bool = False, score_floor: float = 0.01) -> _F:
    """f_t − f_k = s'·e^(−d) − d/s' for a score s after d frames of absence."""
    s = np.maximum(s, 1.0 if code else score_floor)     # s' = effective_score(s, ...)
    return s * np.exp(-d) - d / s  # type: ignore[no-any-return]


def is_reported(confirmed: _B, matched: _B, report_coasting: bool) -> _B:
    """What an online tracker outputs this frame: a confirmed track when it was detected
    (or also when coasting, with report_coasting)."""
    return confirmed & (matched | report_coasting)
