"""The profile's true-positive scores: a quantile table per range and visible-fraction cell
(cells with fewer than MIN_CELL true positives pool the range bin, then all), and each box's
normal score within its table."""
from __future__ import annotations

import numpy as np

from sim.fit.tables import normal_scores_in, quantile_table

SCORE_RANGE_EDGES = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0)
SCORE_VISIBLE_EDGES = (0.0, 0.3, 0.6, 0.9)
MIN_CELL = 50      # true positives for a cell of its own; fewer pool the range bin, then all


def fit_scores(s, r, v):
    """(tables (R,V) at LEVELS, counts (R,V), normal scores of each box in its table)."""
    s, r, v = (np.asarray(a, float) for a in (s, r, v))
    ri = np.clip(np.searchsorted(SCORE_RANGE_EDGES, r, side="right") - 1, 0,
                 len(SCORE_RANGE_EDGES) - 1)
    vi = np.clip(np.searchsorted(SCORE_VISIBLE_EDGES, v, side="right") - 1, 0,
                 len(SCORE_VISIBLE_EDGES) - 1)
    everything = quantile_table(s)
    tables, counts = [], []
    z = np.zeros_like(s)
    for i in range(len(SCORE_RANGE_EDGES)):
        row_t, row_n = [], []
        in_row = ri == i
        row_table = quantile_table(s[in_row]) if in_row.sum() >= MIN_CELL else everything
        for j in range(len(SCORE_VISIBLE_EDGES)):
            m = in_row & (vi == j)
            t = quantile_table(s[m]) if m.sum() >= MIN_CELL else row_table
            row_t.append(t)
            row_n.append(int(m.sum()))
            if m.any():
                z[m] = normal_scores_in(t, s[m])
        tables.append(tuple(row_t))
        counts.append(tuple(row_n))
    return tuple(tables), tuple(counts), z
