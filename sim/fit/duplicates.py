"""The profile's duplicates section: unmatched detections within the gate of a matched label
box, per matched detection, with their offset and scores."""
from __future__ import annotations

import numpy as np

from sim.fit.observations import DUPLICATE, OTHER, TRUE, Observations
from sim.fit.tables import quantile_table
from sim.sensor.fitted import Duplicates


def fit_duplicates(obs: Observations) -> Duplicates:
    dup = np.flatnonzero(obs.d_class == DUPLICATE)
    matched = np.flatnonzero(np.isin(obs.d_class, (TRUE, OTHER)))
    if dup.size == 0:
        return Duplicates(prob=0.0, offset_sigma_m=0.0,
                          scores=quantile_table(obs.d_score[matched]))
    first = obs.l_det[obs.d_label[dup]]
    off = obs.d_xyz[dup, :2] - obs.d_xyz[first, :2]
    return Duplicates(prob=float(dup.size / max(matched.size, 1)),
                      offset_sigma_m=float(np.sqrt(np.mean(off ** 2))),
                      scores=quantile_table(obs.d_score[dup]))
