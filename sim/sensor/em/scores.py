"""RETIRED model (sim/sensor/em): detection probability and native-scale scores of an "-em"
profile, conditioned on range and visibility.

p_det(r, v) = p_max · σ((r_half − r) / r_scale) · σ((v − v_half) / v_scale), 0 when v = 0 or
r > range_max: a logistic fall-off in range and in visible fraction (σ the logistic function).

A true detection's score is the profile's true-score quantile at level
u = Φ(Φ⁻¹(v₀) + β_r·(r − r_ref) + β_v·(vis − 1)), v₀ ~ U(0,1): a near, fully visible vehicle
draws from the upper part of the real score distribution, a distant or half-hidden one from
the lower part, where real false boxes also live (the paper's point about fixed thresholds).
"""
from __future__ import annotations

import numpy as np
from scipy.special import expit

from sim.sensor.config import NoiseConfig, SensorConfig
from sim.sensor.em.profiles import DetectorProfile, true_level
from sim.sensor.tables import quantile


def detection_probability(r: np.ndarray, visible: np.ndarray, cfg: SensorConfig) -> np.ndarray:
    """(N,) probability that the perfect-association detector reports each vehicle."""
    p = cfg.p_max * expit((cfg.p_range_half - r) / cfg.p_range_scale) \
        * expit((visible - cfg.p_visible_half) / cfg.p_visible_scale)
    return np.where((visible > 0) & (r <= cfg.range_max), p, 0.0)


def score_shift(r: np.ndarray, visible: np.ndarray, profile: DetectorProfile,
                cfg: NoiseConfig) -> np.ndarray:
    """Probit shift of a true detection's score level for range r [m] and visible fraction."""
    slope = profile.range_slope if cfg.score_range_slope is None else cfg.score_range_slope
    ref = profile.range_ref if cfg.score_range_ref is None else cfg.score_range_ref
    return slope * (r - ref) + cfg.legacy().score_visibility_slope * (visible - 1.0)


def true_scores(u0: np.ndarray, r: np.ndarray, visible: np.ndarray, profile: DetectorProfile,
                cfg: NoiseConfig) -> tuple[np.ndarray, np.ndarray]:
    """(score, level) of true detections from uniforms u0, on the profile's native scale."""
    level = true_level(u0, score_shift(r, visible, profile, cfg))
    return quantile(profile.true_q, level), level

