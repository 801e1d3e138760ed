"""The parts a numpy Tracker's `step` is composed of, chosen once from its TrackerConfig.

As Stone Soup composes a tracker from an initiator, a deleter and a hypothesiser, the numpy
reference tracker (robmot/tracker.py) takes one of each of these at construction and its
`step` calls them without asking the configuration again:

  gate          A. which detections enter: `ObservationalGate` (the paper's Algorithm 1) or
                `ScoreThreshold` (the usual baseline, use_validity=False)
  confirmation  D. how a track earns confirmation: `CertaintyScore` (the trajectory
                validity mechanism: the certainty score f_t, confirmed once f_t > α_legit)
                or `ConfirmAll` (the baseline: every gated track is confirmed at birth)
  deleter       E. which tracks the cache drops after predicting: `CovarianceDeleter` (P_xx
                or P_yy above σ_est_certainty) or `MaxAgeDeleter` (the baseline: a fixed
                number of frames unmatched)

`parts(config)` makes the three. Each part only calls the stage's rule (robmot/gate.py,
robmot/validity.py, robmot/cache.py), which robmot/_fast/ compiles for the numba backend.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np

from robmot.cache import certainty_limit, too_old, uncertain
from robmot.gate import observational_gate
from robmot.validity import certainty_increment, effective_score

if TYPE_CHECKING:
    from robmot._typing import BoolArray, FloatArray, IndexArray, IntArray
    from robmot.config import TrackerConfig


class Gate(Protocol):
    def __call__(self, score: FloatArray, det_xy: FloatArray, track_xy: FloatArray,
                 confirmed: BoolArray) -> BoolArray:
        """The mask (M,) of the detections that enter, given the tracks' priors x_{t|t-1}
        (T,2) and which of them are confirmed."""
        ...


class Confirmation(Protocol):
    def birth(self, score: FloatArray) -> tuple[FloatArray, BoolArray]:
        """(certainty, confirmed) of tracks born from detections of these scores."""
        ...

    def update(self, certainty: FloatArray, confirmed: BoolArray, last: IntArray,
               ti: IndexArray, score: FloatArray, t: int) -> None:
        """Tracks ti were associated at frame t with detections of these scores: update
        their certainty score and confirmed in place (`last`: each track's previous frame,
        k)."""
        ...


class Deleter(Protocol):
    def __call__(self, P: FloatArray, last: IntArray, t: int) -> BoolArray:
        """The mask (T,) of the tracks to drop after frame t's prediction."""
        ...


@dataclass(frozen=True)
class ObservationalGate:
    """A. Algorithm 1: drop score ≤ α_conf, pass score ≥ α_nconf, in between pass only
    within σ of a confirmed track (robmot/gate.py)."""

    alpha_conf: float
    alpha_nconf: float
    sigma: float
    bounds: str = "paper"

    def __call__(self, score: FloatArray, det_xy: FloatArray, track_xy: FloatArray,
                 confirmed: BoolArray) -> BoolArray:
        return observational_gate(score, det_xy, track_xy[confirmed], self.alpha_conf,
                                  self.alpha_nconf, self.sigma, self.bounds)


@dataclass(frozen=True)
class ScoreThreshold:
    """The baseline gate: keep detections scored ≥ the threshold."""

    threshold: float

    def __call__(self, score: FloatArray, det_xy: FloatArray, track_xy: FloatArray,
                 confirmed: BoolArray) -> BoolArray:
        keep: BoolArray = score >= self.threshold
        return keep


@dataclass(frozen=True)
class CertaintyScore:
    """D. The trajectory validity mechanism: a track's certainty score starts at s' and
    grows by s'·e^(−d) − d/s' with each associated detection after d frames of absence
    (robmot/validity.py); the track is confirmed once f_t > α_legit, and never reverts."""

    alpha_legit: float
    code: bool = False            # s' = max(s, 1) (the authors' code), else max(s, floor)
    score_floor: float = 0.01

    def birth(self, score: FloatArray) -> tuple[FloatArray, BoolArray]:
        # first observation: d = 0, f = s·e⁰ − 0 + 0 = s
        f0 = effective_score(score, self.code, self.score_floor)
        conf0: BoolArray = f0 > self.alpha_legit
        return f0, conf0

    def update(self, certainty: FloatArray, confirmed: BoolArray, last: IntArray,
               ti: IndexArray, score: FloatArray, t: int) -> None:
        d = (t - last[ti] - 1).astype(np.float64)     # d = t − (k + 1) frames of absence
        certainty[ti] += certainty_increment(score, d, self.code, self.score_floor)
        confirmed[ti] |= certainty[ti] > self.alpha_legit


class ConfirmAll:
    """The baseline: no certainty score (0), every gated track is confirmed (reported)."""

    def birth(self, score: FloatArray) -> tuple[FloatArray, BoolArray]:
        n = score.shape[0]
        return np.zeros(n), np.ones(n, dtype=bool)

    def update(self, certainty: FloatArray, confirmed: BoolArray, last: IntArray,
               ti: IndexArray, score: FloatArray, t: int) -> None:
        pass


@dataclass(frozen=True)
class CovarianceDeleter:
    """E. The cache: drop a track whose P_xx or P_yy exceeds the limit (σ_est_certainty as a
    variance, or squared, robmot/cache.py)."""

    limit: float

    def __call__(self, P: FloatArray, last: IntArray, t: int) -> BoolArray:
        return uncertain(P[:, 0, 0, 0], P[:, 1, 0, 0], self.limit)


@dataclass(frozen=True)
class MaxAgeDeleter:
    """The baseline cache: drop a track after max_age frames without a detection."""

    max_age: int

    def __call__(self, P: FloatArray, last: IntArray, t: int) -> BoolArray:
        return too_old(t - last, self.max_age)


class Parts(NamedTuple):
    gate: Gate
    confirmation: Confirmation
    deleter: Deleter


def parts(config: TrackerConfig) -> Parts:
    """The gate, confirmation rule and deleter of `config` (use_validity picks the paper's
    three or the baseline's)."""
    c = config
    if c.use_validity:
        return Parts(ObservationalGate(c.alpha_conf, c.alpha_nconf, c.sigma, c.bounds),
                     CertaintyScore(c.alpha_legit, c.validity_score == "code", c.score_floor),
                     CovarianceDeleter(certainty_limit(c.sigma_est_certainty,
                                                      c.certainty_as == "std")))
    return Parts(ScoreThreshold(c.baseline_score_threshold), ConfirmAll(),
                 MaxAgeDeleter(c.baseline_max_age))
