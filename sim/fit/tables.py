"""Quantile tables at the profile's probability levels (sim.sensor.profiles.LEVELS), and the
normal scores of values within one."""
from __future__ import annotations

import numpy as np
from scipy.special import ndtri

from sim.sensor.tables import LEVELS, cdf

LEV = np.asarray(LEVELS)


def quantile_table(s) -> tuple:
    s = np.asarray(s, float)
    if s.size == 0:
        return tuple([0.0] * len(LEVELS))
    return tuple(float(x) for x in np.maximum.accumulate(np.quantile(s, LEV)))


def normal_scores_in(table, x) -> np.ndarray:
    return ndtri(np.clip(cdf(table, x), 0.005, 0.995))
