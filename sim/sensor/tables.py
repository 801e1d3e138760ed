"""Quantile tables: how every detector profile stores a distribution of scores, errors or
lengths. A table holds the values at the probability levels `LEVELS`; drawing a value is
interpolating the table at a uniform level (so the simulated values keep the real shapes: a
score floor, a long tail), `cdf` is the inverse."""
from __future__ import annotations

import numpy as np

# probability levels of the quantile tables
LEVELS = (0.0, 0.005, 0.01, 0.025, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5,
          0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 0.975, 0.99, 0.995, 1.0)

_LEV = np.asarray(LEVELS)


def quantile(table, u: np.ndarray) -> np.ndarray:
    """Score at probability level(s) u in [0,1] of a quantile table (piecewise linear)."""
    return np.interp(u, _LEV, table)


def cdf(table, s: np.ndarray) -> np.ndarray:
    """Inverse of `quantile`: probability level of score(s) s."""
    t = np.asarray(table, dtype=float)
    # strictly increasing x for interp (flat stretches, e.g. the logit(0.1) floor)
    t = t + np.arange(t.size) * 1e-9
    return np.interp(s, t, _LEV)
