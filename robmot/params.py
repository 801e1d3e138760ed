"""The compiled backend's two named records: the parameters and the track state.

`Params` is a TrackerConfig as the compiled kernels (robmot/_fast/) read it: the numbers and
switches each stage uses, with the filter's F, Q, P0 and R + D_t (robmot.kalman.CAFilterBank)
folded in. `kernel_params` builds it from a config. `State` bundles the ten arrays of the
track state (capacity rows; the first `meta[LIVE]` are live tracks); `meta` holds the three
counters the kernels update in place, indexed by LIVE, NEXT_ID and FRAME.

Both records are typed namedtuples, which numba passes between kernels as they are. Only at
the entry points (robmot/_fast/frame.py `step_kernel`, `sequence_kernel`, which
robmot/_aot.py compiles ahead of time with explicit signatures) are they flattened to
positional arguments: the state to its ten arrays, the parameters to two arrays, `prm`
(float64) and `flags` (int64), by `flatten` here and `unflatten` there, field by field in the
order below. This file is one of the ahead-of-time module's sources (robmot/_kernels.py).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from robmot._typing import BoolArray, FloatArray, IntArray

if TYPE_CHECKING:
    from robmot.config import TrackerConfig
    from robmot.kalman import CAFilterBank

# meta (int64, 4): the counters of the track state (the sequence kernel uses the first three)
LIVE = 0        # live tracks: rows 0..LIVE-1 of the state arrays
NEXT_ID = 1     # the id the next new track gets
FRAME = 2       # the frame the next step is (t)
OUT = 3         # step_kernel: the row of the output blocks the next frame's Tracks start at


class Params(NamedTuple):
    """What the kernels read of a TrackerConfig; the first 12 fields and F, Q are `prm`, the
    nine switches `flags` (`flatten`)."""

    sigma: float                    # σ: BEV gate of association and the gate [m]
    alpha_conf: float               # α_conf: drop detections scored <= α_conf
    alpha_nconf: float              # α_nconf: pass detections scored >= α_nconf
    alpha_legit: float              # α_legit: confirm once the certainty score f_t > α_legit
    score_floor: float              # the paper's s <= score_floor floor
    certainty_limit: float          # E: drop when P_xx or P_yy exceeds it (a variance)
    baseline_score_threshold: float  # validity off: keep detections scored >= this
    noise_x: float                  # R + D_t along x (the constant D_t) [m²]
    noise_y: float                  # R + D_t along y [m²]
    p0_pos: float                   # P of a new track: position, velocity, acceleration
    p0_vel: float
    p0_acc: float
    F: FloatArray                   # (3,3) transition of one axis
    Q: FloatArray                   # (3,3) process noise of one axis
    use_validity: bool              # D/E: certainty score and covariance cache; off: baseline
    greedy: bool                    # B: greedy nearest neighbour, else Hungarian
    code_score: bool                # D: s' = max(s, 1) (the code), else max(s, score_floor)
    report_detection: bool          # a matched track reports its detection's box
    report_coasting: bool           # confirmed tracks are reported when coasting too
    baseline_max_age: int           # validity off: drop after this many frames unmatched
    max_matches: bool               # B: hungarian_cost="max_matches", else "clipped"
    code_bounds: bool               # the code's bounds: score >= α_conf kept, distance < σ
    range_noise: bool               # C: R + D_t(r) per detection (dnoise), else noise_x, _y


def kernel_params(config: TrackerConfig, kf: CAFilterBank) -> Params:
    """The record of `config` (and of its filter, `kf`)."""
    from robmot.cache import certainty_limit

    c = config
    p0 = np.diag(kf.P0)
    return Params(
        sigma=c.sigma, alpha_conf=c.alpha_conf, alpha_nconf=c.alpha_nconf,
        alpha_legit=c.alpha_legit, score_floor=c.score_floor,
        certainty_limit=certainty_limit(c.sigma_est_certainty, c.certainty_as == "std"),
        baseline_score_threshold=c.baseline_score_threshold,
        noise_x=kf.noise[0], noise_y=kf.noise[1],
        p0_pos=p0[0], p0_vel=p0[1], p0_acc=p0[2], F=kf.F, Q=kf.Q,
        use_validity=c.use_validity, greedy=c.association == "greedy",
        code_score=c.validity_score == "code", report_detection=c.report_box == "detection",
        report_coasting=c.report_coasting, baseline_max_age=c.baseline_max_age,
        max_matches=c.hungarian_cost == "max_matches", code_bounds=c.bounds == "code",
        range_noise=c.dt_model == "range")


def flatten(p: Params) -> tuple[FloatArray, IntArray]:
    """(prm float64 (30,), flags int64 (9,)): `p` as the kernels' entry points take it;
    robmot/_fast/frame.py `unflatten` reads it back."""
    prm = np.concatenate([
        [p.sigma, p.alpha_conf, p.alpha_nconf, p.alpha_legit, p.score_floor, p.certainty_limit,
         p.baseline_score_threshold, p.noise_x, p.noise_y, p.p0_pos, p.p0_vel, p.p0_acc],
        np.ravel(p.F), np.ravel(p.Q)]).astype(np.float64)
    flags = np.array([p.use_validity, p.greedy, p.code_score, p.report_detection,
                      p.report_coasting, p.baseline_max_age, p.max_matches, p.code_bounds,
                      p.range_noise], dtype=np.int64)
    return prm, flags


class State(NamedTuple):
    """The track state, a struct of arrays over capacity rows (the live tracks first)."""

    ids: IntArray           # (cap,) track id
    x: FloatArray           # (cap,2,3) per axis [p v a], predicted for the next frame
    P: FloatArray           # (cap,2,3,3) its covariance
    z: FloatArray           # (cap,) z of the last associated detection
    lwh: FloatArray         # (cap,3) size of the last associated detection
    yaw: FloatArray         # (cap,) heading of the last associated detection
    certainty: FloatArray   # (cap,) certainty score f_t (D, the validity mechanism)
    confirmed: BoolArray    # (cap,) confirmed (never reverts)
    last: IntArray          # (cap,) k: frame of the last associated detection
    score: FloatArray       # (cap,) score of the last associated detection
