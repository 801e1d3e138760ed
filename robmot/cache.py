"""E. The cache: which tracks to drop after a frame.

RobMOT drops a track when its estimation uncertainty is high: diag(P) in x or y above
σ_est_certainty (the authors' code compares the variance P_xx, P_yy with 4 m²; reading the
paper's "4 meters" as a standard deviation is the `certainty_as="std"` switch). The baseline
(validity off) drops a track after a fixed number of frames without an observation.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from typing import overload

    from robmot._typing import AnyIntArray, BoolArray, FloatArray


def certainty_limit(sigma_est: float, as_std: bool) -> float:
    """The variance above which a track is dropped: σ_est_certainty (read as a variance, the
    code's 4 m²), or its square (read as a standard deviation, 4 m)."""
    return sigma_est * sigma_est if as_std else sigma_est


if TYPE_CHECKING:       # one track's P_xx, P_yy (robmot/_fast/), every track's (tracker.py)
    @overload
    def uncertain(P_xx: float, P_yy: float, limit: float) -> bool: ...
    @overload
    def uncertain(P_xx: FloatArray, P_yy: FloatArray, limit: float) -> BoolArray: ...


def uncertain(P_xx: float | FloatArray, P_yy: float | FloatArray,
              limit: float) -> bool | BoolArray:
    """Drop when P_xx or P_yy exceeds the limit (scalar or array)."""
    return (P_xx > limit) | (P_yy > limit)


def too_old(frames_unmatched: AnyIntArray, max_age: int) -> BoolArray:
    return frames_unmatched >= max_age
