"""B. Association of detections to the tracks' predicted positions on BEV Euclidean distance.

Pairs farther than σ are never matched; unmatched detections start new tracks.
- `hungarian` (the paper): an optimal assignment. Infeasible pairs cost more than any set of
  feasible ones, so the solution first matches as many gated pairs as possible, then
  minimises their total distance; per connected group of candidate pairs this is the same as
  solving each group alone.
- `greedy` (the authors' code): repeatedly take the closest remaining pair (ties in
  detection-major order, as Eigen's minCoeff scans).
"""
from __future__ import annotations

import numpy as np

_EMPTY = np.zeros(0, dtype=np.intp)


def pairwise_distance(det_xy: np.ndarray, trk_xy: np.ndarray) -> np.ndarray:
    return np.hypot(det_xy[:, 0:1] - trk_xy[:, 0], det_xy[:, 1:2] - trk_xy[:, 1])


def associate(det_xy: np.ndarray, trk_xy: np.ndarray, sigma: float, method: str = "hungarian"):
    """Matched (det_idx, trk_idx) index arrays, each pair within σ."""
    if det_xy.shape[0] == 0 or trk_xy.shape[0] == 0:
        return _EMPTY, _EMPTY
    D = pairwise_distance(det_xy, trk_xy)
    feasible = D <= sigma
    rows = np.flatnonzero(feasible.any(axis=1))
    if rows.size == 0:
        return _EMPTY, _EMPTY
    cols = np.flatnonzero(feasible[rows].any(axis=0))
    sub = D[np.ix_(rows, cols)]
    ok = sub <= sigma
    if method == "greedy":
        r, c = _greedy(sub, ok)
    else:
        if rows.size == 1 or cols.size == 1:   # one candidate row/col: the nearest feasible
            r, c = _single(sub, ok)
        else:
            cost = np.where(ok, sub, (sigma + 1.0) * (min(sub.shape) + 1))
            from scipy.optimize import linear_sum_assignment  # lazy: scipy.optimize is slow to import

            r, c = linear_sum_assignment(cost)
            keep = ok[r, c]
            r, c = r[keep], c[keep]
    return rows[r], cols[c]


def _single(sub, ok):
    masked = np.where(ok, sub, np.inf)
    i = int(np.argmin(masked))
    r, c = divmod(i, sub.shape[1])
    return np.array([r], dtype=np.intp), np.array([c], dtype=np.intp)


def _greedy(sub, ok):
    flat = np.flatnonzero(ok.ravel())
    order = flat[np.argsort(sub.ravel()[flat], kind="stable")]
    n_cols = sub.shape[1]
    used_r, used_c = set(), set()
    rr, cc = [], []
    for k in order.tolist():
        r, c = divmod(k, n_cols)
        if r in used_r or c in used_c:
            continue
        used_r.add(r)
        used_c.add(c)
        rr.append(r)
        cc.append(c)
    return np.array(rr, dtype=np.intp), np.array(cc, dtype=np.intp)
