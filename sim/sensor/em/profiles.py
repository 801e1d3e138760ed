"""RETIRED (sim/sensor/em says why): the "-em" profiles, the native score distributions of
five real LiDAR detectors fitted without labels.

A real detector emits a high-score mode for true objects and a large low (often negative)
score mass for false boxes. The KITTI files in ``data/kitti/detections/`` carry no
labels, so true and false boxes cannot be told apart there; instead a two-component Gaussian
mixture is fitted to each detector's scores by EM (`fit_profile`), and each component is then
described non-parametrically by the responsibility-weighted quantiles of the real scores at
`LEVELS`. Sampling a score is interpolating that quantile table at a probability level u, so the
simulated scores keep the real shapes (the floor at logit(0.1) = -2.197 of PointRCNN, PV-RCNN
and SECOND, CasA's long negative tail), not a Gaussian's.

Range: for the true component, z = Φ⁻¹(F_true(s)) of each box is regressed on its range
(weights = responsibilities); the slope `range_slope` [probit / m] around the weighted mean
range `range_ref` [m] is what makes distant objects score lower, as they do in the files.

The numbers below were produced by ``benchmarks/fit_score_profiles.py`` (it re-derives and
prints them). VirConv has no folder: its profile is derived, see `_virconv`.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.special import ndtr, ndtri

from robmot.config import PRESETS
from sim.sensor.config import FITTED_PROFILES
from sim.sensor.tables import LEVELS, cdf


@dataclass(frozen=True)
class DetectorProfile:
    """One detector's score model and localisation noise.

    true_q, false_q  native scores at LEVELS for the true- and false-detection components
    range_slope      shift of a true detection's probit level per metre of range [1/m] (< 0)
    range_ref        range at which the shift is zero [m] (weighted mean range of true boxes)
    false_per_frame  false-component boxes per KITTI frame (default clutter rate)  [1/frame]
    true_per_frame   true-component boxes per KITTI frame (for reference)  [1/frame]
    dt_var_x/y       paper appendix D_t, σx² and σy² in the LiDAR frame  [m²]
    derived          how the numbers were obtained (a sentence, for reports)
    """

    name: str
    true_q: tuple[float, ...]
    false_q: tuple[float, ...]
    range_slope: float
    range_ref: float
    false_per_frame: float
    true_per_frame: float
    dt_var_x: float
    dt_var_y: float
    derived: str

    def __post_init__(self):
        for q in (self.true_q, self.false_q):
            if len(q) != len(LEVELS) or np.any(np.diff(q) < 0):
                raise ValueError(f"profile {self.name}: quantile table must be {len(LEVELS)} "
                                 "non-decreasing scores")

    @property
    def score_min(self) -> float:
        return min(self.true_q[0], self.false_q[0])

    @property
    def score_max(self) -> float:
        return max(self.true_q[-1], self.false_q[-1])


def true_level(v: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """Probability level of a true detection: a uniform v moved by `shift` probit units."""
    return ndtr(ndtri(np.clip(v, 1e-9, 1 - 1e-9)) + shift)


# ----------------------------------------------------------------------------------------
# fitting (re-derives the constants from real detector outputs)

def _em_two_gaussians(s: np.ndarray, iters: int = 200, w_high: float | None = None):
    """1-D two-component Gaussian mixture by EM; returns (weights, means, sds, resp_high).

    w_high fixes the weight of the high component instead of estimating it."""
    mu = np.quantile(s, [0.25, 0.9]).astype(float)
    sd = np.full(2, s.std() / 2 + 1e-3)
    w = np.array([0.5, 0.5])
    for _ in range(iters):
        # E step: responsibilities of each component for each score
        logp = -0.5 * ((s[:, None] - mu) / sd) ** 2 - np.log(sd) + np.log(w)
        logp -= logp.max(axis=1, keepdims=True)
        r = np.exp(logp)
        r /= r.sum(axis=1, keepdims=True)
        # M step
        n = r.sum(axis=0)
        w = n / n.sum() if w_high is None else np.where(mu == mu.max(), w_high, 1 - w_high)
        mu = (r * s[:, None]).sum(axis=0) / n
        sd = np.sqrt((r * (s[:, None] - mu) ** 2).sum(axis=0) / n) + 1e-6
    hi = int(np.argmax(mu))
    return w[[1 - hi, hi]], mu[[1 - hi, hi]], sd[[1 - hi, hi]], _monotone(s, r[:, hi])


def _monotone(s: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Make P(true | score) non-decreasing in the score.

    With a broad true Gaussian the raw responsibility rises again in the far-left tail of the
    false mass (CasA); a higher score is never less likely to be a true object, so the
    responsibility is zeroed below its minimum and accumulated as a running maximum."""
    order = np.argsort(s, kind="stable")
    ro = r[order]
    ro[: int(np.argmin(ro))] = 0.0
    out = np.empty_like(r)
    out[order] = np.maximum.accumulate(ro)
    return out


def _weighted_quantiles(x: np.ndarray, wts: np.ndarray, levels) -> np.ndarray:
    order = np.argsort(x, kind="stable")
    x, wts = x[order], wts[order]
    c = np.cumsum(wts)
    c = (c - 0.5 * wts) / c[-1]
    q = np.interp(levels, c, x)
    q[0], q[-1] = x[wts > 1e-3].min(), x[wts > 1e-3].max()
    return np.maximum.accumulate(q)


def fit_profile(name: str, scores: np.ndarray, ranges: np.ndarray, n_frames: int,
                derived: str = "", true_per_frame: float | None = None) -> DetectorProfile:
    """Fit a DetectorProfile to one detector's real scores and box ranges [m].

    true_per_frame, when given, fixes the mixture weight of the true component to that many
    boxes per frame (used for CasA, whose long false tail a free fit absorbs into the true
    component)."""
    s = np.asarray(scores, dtype=float)
    rng_m = np.asarray(ranges, dtype=float)
    w_high = None if true_per_frame is None else true_per_frame * n_frames / s.size
    _, _, _, resp = _em_two_gaussians(s, w_high=w_high)
    true_q = _weighted_quantiles(s, resp, LEVELS)
    false_q = _weighted_quantiles(s, 1.0 - resp, LEVELS)
    # range dependence of the true component: regress probit level on range
    z = ndtri(np.clip(cdf(true_q, s), 0.005, 0.995))
    r_ref = float(np.average(rng_m, weights=resp))
    cov = np.average((rng_m - r_ref) * (z - np.average(z, weights=resp)), weights=resp)
    var = np.average((rng_m - r_ref) ** 2, weights=resp)
    d = PRESETS.get(name, PRESETS["casa"])
    return DetectorProfile(
        name=name, true_q=tuple(np.round(true_q, 4)), false_q=tuple(np.round(false_q, 4)),
        range_slope=round(float(cov / var), 5), range_ref=round(r_ref, 2),
        false_per_frame=round(float((1 - resp).sum() / n_frames), 3),
        true_per_frame=round(float(resp.sum() / n_frames), 3),
        dt_var_x=d["dt_var_x"], dt_var_y=d["dt_var_y"], derived=derived)


def load_kitti_scores(folder) -> tuple[np.ndarray, np.ndarray, int]:
    """(scores, ranges [m], n_frames) of every box in a folder of 17-column KITTI files."""
    scores, ranges, frames = [], [], 0
    for f in sorted(Path(folder).glob("*.txt*")):      # .txt or .txt.gz
        if f.stat().st_size == 0:
            continue
        a = np.loadtxt(f, usecols=(0, 12, 14, 16), ndmin=2)
        scores.append(a[:, 3])
        ranges.append(np.hypot(a[:, 1], a[:, 2]))  # camera x (right), z (forward)
        frames += np.unique(a[:, 0]).size
    return np.concatenate(scores), np.concatenate(ranges), frames


# ----------------------------------------------------------------------------------------
# fitted constants: output of benchmarks/fit_score_profiles.py on the KITTI tracking
# training split (21 sequences, Car). Comment lines are the script's own summary.
_FITTED: dict[str, dict] = {
    # pointrcnn: 65809 boxes, 7993 frames, mean 3.29, 38% negative, range -2.20..16.63
    "pointrcnn": dict(
        true_q=[
            -1.3022,
            -0.8535,
            -0.3968,
            0.5992,
            1.389,
            2.1849,
            2.7881,
            3.442,
            4.1398,
            4.8542,
            5.628,
            6.3572,
            7.0328,
            7.724,
            8.3539,
            8.973,
            9.5841,
            10.2125,
            10.815,
            11.4102,
            12.0228,
            12.6641,
            13.4325,
            13.9447,
            14.428,
            14.7112,
            16.6322,
        ],
        false_q=[
            -2.1972,
            -2.1841,
            -2.1715,
            -2.1386,
            -2.0776,
            -1.9521,
            -1.831,
            -1.7027,
            -1.5799,
            -1.4498,
            -1.3137,
            -1.1637,
            -1.0139,
            -0.8543,
            -0.6797,
            -0.4969,
            -0.304,
            -0.0935,
            0.1359,
            0.4028,
            0.6859,
            1.0202,
            1.4745,
            1.8374,
            2.2056,
            2.4337,
            4.037,
        ],
        range_slope=-0.04106,
        range_ref=30.81,
        false_per_frame=4.266,
        true_per_frame=3.967,
    ),
    # pvrcnn: 65043 boxes, 7943 frames, mean 1.59, 44% negative, range -2.20..9.22
    "pvrcnn": dict(
        true_q=[
            -1.6032,
            -1.3088,
            -1.0228,
            -0.4058,
            0.1631,
            0.7325,
            1.1228,
            1.4679,
            1.8311,
            2.2559,
            2.7018,
            3.1713,
            3.6175,
            4.0406,
            4.54,
            4.9954,
            5.4439,
            5.8618,
            6.2391,
            6.5845,
            6.9374,
            7.2631,
            7.6133,
            7.8492,
            8.0847,
            8.2198,
            9.2166,
        ],
        false_q=[
            -2.1972,
            -2.1892,
            -2.1814,
            -2.1579,
            -2.1171,
            -2.0319,
            -1.9441,
            -1.854,
            -1.7628,
            -1.6642,
            -1.56,
            -1.4509,
            -1.3337,
            -1.2118,
            -1.0849,
            -0.9546,
            -0.8212,
            -0.6872,
            -0.5391,
            -0.3778,
            -0.1866,
            0.0481,
            0.3503,
            0.5994,
            0.881,
            1.0596,
            2.1026,
        ],
        range_slope=-0.03823,
        range_ref=31.66,
        false_per_frame=3.875,
        true_per_frame=4.314,
    ),
    # second: 70783 boxes, 7937 frames, mean -0.45, 65% negative, range -2.20..3.21
    "second": dict(
        true_q=[
            -1.9459,
            -1.7924,
            -1.6369,
            -1.339,
            -1.1287,
            -0.9067,
            -0.7003,
            -0.4854,
            -0.2568,
            -0.0113,
            0.2579,
            0.5468,
            0.8319,
            1.0548,
            1.3058,
            1.5249,
            1.7151,
            1.8893,
            2.0469,
            2.1944,
            2.3286,
            2.4677,
            2.6135,
            2.7192,
            2.8339,
            2.897,
            3.2058,
        ],
        false_q=[
            -2.1972,
            -2.1943,
            -2.1921,
            -2.1842,
            -2.1706,
            -2.1423,
            -2.1136,
            -2.0825,
            -2.0488,
            -2.0149,
            -1.9797,
            -1.943,
            -1.903,
            -1.8601,
            -1.8149,
            -1.7634,
            -1.7105,
            -1.6515,
            -1.5864,
            -1.5146,
            -1.431,
            -1.3314,
            -1.1961,
            -1.098,
            -0.9939,
            -0.9307,
            -0.4889,
        ],
        range_slope=-0.03264,
        range_ref=31.92,
        false_per_frame=4.458,
        true_per_frame=4.46,
    ),
    # casa: true-component weight fixed to 4.25 boxes/frame
    # casa: 288132 boxes, 6949 frames, mean -3.68, 90% negative, range -11.56..9.59
    "casa": dict(
        true_q=[
            -6.115,
            -4.933,
            -3.9876,
            -2.6953,
            -1.9336,
            -1.2807,
            -0.839,
            -0.4282,
            0.0232,
            0.5901,
            1.2103,
            1.8082,
            2.4973,
            3.1467,
            3.7377,
            4.3075,
            4.7897,
            5.1721,
            5.5691,
            6.0959,
            6.637,
            7.1011,
            7.5576,
            7.848,
            8.14,
            8.3549,
            9.5897,
        ],
        false_q=[
            -11.5581,
            -7.3144,
            -6.9309,
            -6.4952,
            -6.1983,
            -5.9168,
            -5.8867,
            -5.8867,
            -5.8151,
            -5.686,
            -5.526,
            -5.3454,
            -5.1582,
            -4.9709,
            -4.7843,
            -4.5983,
            -4.4034,
            -4.1889,
            -3.945,
            -3.665,
            -3.3308,
            -2.9091,
            -2.309,
            -1.8399,
            -1.3785,
            -1.1053,
            0.9457,
        ],
        range_slope=-0.03765,
        range_ref=35.81,
        false_per_frame=35.747,
        true_per_frame=5.717,
    ),
}

_DERIVED = {
    "casa": "2-Gaussian EM on 288,132 real CasA scores, true weight fixed to 4.25 boxes/frame "
            "(the other detectors' mean: a free fit absorbs CasA's long false tail)",
    "pointrcnn": "2-Gaussian EM on 65,809 real PointRCNN scores",
    "pvrcnn": "2-Gaussian EM on 65,043 real PV-RCNN scores",
    "second": "2-Gaussian EM on 70,783 real SECOND-IoU scores",
}


def _virconv() -> dict:
    """VirConv has no detections here: derived from PV-RCNN (same OpenPCDet logit scores with
    the logit(0.1) floor) as a stronger detector: the paper's D_t for VirConv is about half of
    PV-RCNN's, so its scores fall off with range half as fast and it emits a quarter fewer
    false boxes. The true quantiles are PV-RCNN's shifted by +0.5 above the floor."""
    pv = _FITTED["pvrcnn"]
    floor = pv["false_q"][0]
    return dict(true_q=[max(floor, q + 0.5) for q in pv["true_q"]], false_q=list(pv["false_q"]),
                range_slope=round(pv["range_slope"] / 2, 5), range_ref=pv["range_ref"],
                false_per_frame=round(0.75 * pv["false_per_frame"], 3),
                true_per_frame=pv["true_per_frame"])


def _build() -> dict[str, DetectorProfile]:
    out = {}
    for name in FITTED_PROFILES:
        f = _virconv() if name == "virconv" else _FITTED[name]
        d = PRESETS[name]
        out[name] = DetectorProfile(
            name=name, true_q=tuple(f["true_q"]), false_q=tuple(f["false_q"]),
            range_slope=f["range_slope"], range_ref=f["range_ref"],
            false_per_frame=f["false_per_frame"], true_per_frame=f["true_per_frame"],
            dt_var_x=d["dt_var_x"], dt_var_y=d["dt_var_y"],
            derived=_DERIVED.get(name, "derived from PV-RCNN (no VirConv outputs available)"))
    return out


# the first testbed's score-histogram profiles (above), selectable as "<name>-em"
LEGACY_PROFILES: dict[str, DetectorProfile] = _build()
