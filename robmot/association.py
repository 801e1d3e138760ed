"""B. Association of detections to the tracks' predicted positions on BEV Euclidean distance.

Pairs farther than σ are never matched (with bounds="code", as the authors' C++, a pair at
exactly σ is not matched either); unmatched detections start new tracks.
- `hungarian` (the paper): an optimal assignment on BEV distance. What a pair beyond σ costs
  is `hungarian_cost`: `clipped` (default) — σ, so leaving a detection or a track unmatched
  costs σ and an extra match is taken only when it pays for its distance (the authors' code
  clips its distance matrix at σ the same way); `max_matches` — more than any set of feasible
  pairs, so the solution first matches as many gated pairs as possible (which lets a
  tentative clutter track take a confirmed car's detection to make room for one more pair).
  Either way the problem decomposes by connected group of candidate pairs.
- `greedy` (the authors' code): repeatedly take the closest remaining pair. Ties are taken in
  detection-major order. The C++ (ObjectAssociation::matchingByMatrix) takes Eigen 3.4's
  minCoeff of its column-major detection × track matrix, the first minimum track by track,
  i.e. track-major; on ties both lexicographic orders end in the same set of pairs
  (tests/test_tracker.py checks ours against a port of the C++ loop on tie-heavy frames).

Bounded cost for a pile of boxes (a detector bug emitting duplicates, thousands within a
square metre), which made a frame cost O(n³) — seconds to minutes: a detection keeps only
its MAX_CANDIDATES nearest tracks within σ as candidates, and a connected group with more
than MAX_HUNGARIAN detections and tracks is matched greedily. No real scene comes near
either bound (robmot/_fast.py has the same two; tests/test_fast.py checks both backends).
"""
from __future__ import annotations

import numpy as np

_EMPTY = np.zeros(0, dtype=np.intp)
# above this many detection × track pairs, candidate pairs come from a k-d tree and the
# assignment runs per connected component (robmot/spatial.py): the same matches, near-linear
_SPARSE_MIN_PAIRS = 40_000
MAX_CANDIDATES = 32      # candidate tracks a detection keeps: its nearest within σ
MAX_HUNGARIAN = 200      # a component with more rows and more columns than this: greedy


def pairwise_distance(det_xy: np.ndarray, trk_xy: np.ndarray) -> np.ndarray:
    return np.hypot(det_xy[:, 0:1] - trk_xy[:, 0], det_xy[:, 1:2] - trk_xy[:, 1])


def within(dist: np.ndarray, sigma: float, bounds: str = "paper") -> np.ndarray:
    """Pairs that may match: distance <= σ (paper), < σ (bounds="code", the authors' C++)."""
    return dist < sigma if bounds == "code" else dist <= sigma


def associate(det_xy: np.ndarray, trk_xy: np.ndarray, sigma: float, method: str = "hungarian",
              cost: str = "clipped", bounds: str = "paper"):
    """Matched (det_idx, trk_idx) index arrays, each pair within σ."""
    if det_xy.shape[0] == 0 or trk_xy.shape[0] == 0:
        return _EMPTY, _EMPTY
    if det_xy.shape[0] * trk_xy.shape[0] > _SPARSE_MIN_PAIRS:
        from robmot.spatial import associate_sparse

        return associate_sparse(det_xy, trk_xy, sigma, method, cost, bounds)
    D = pairwise_distance(det_xy, trk_xy)
    feasible = keep_nearest(D, within(D, sigma, bounds))
    rows = np.flatnonzero(feasible.any(axis=1))
    if rows.size == 0:
        return _EMPTY, _EMPTY
    cols = np.flatnonzero(feasible[rows].any(axis=0))
    if method != "greedy" and min(rows.size, cols.size) > MAX_HUNGARIAN:
        from robmot.spatial import associate_sparse   # per component, as the bound is

        return associate_sparse(det_xy, trk_xy, sigma, method, cost, bounds)
    sub = D[np.ix_(rows, cols)]
    ok = feasible[np.ix_(rows, cols)]
    r, c = _greedy(sub, ok) if method == "greedy" else _solve_block(sub, ok, sigma, cost)
    return rows[r], cols[c]


def keep_nearest(D: np.ndarray, feasible: np.ndarray) -> np.ndarray:
    """`feasible` with each detection (row) left with at most MAX_CANDIDATES tracks: its
    nearest (ties: the lower track index)."""
    heavy = np.flatnonzero(feasible.sum(axis=1) > MAX_CANDIDATES)
    if heavy.size:
        feasible = feasible.copy()
        for i in heavy:
            near = np.argsort(np.where(feasible[i], D[i], np.inf), kind="stable")
            feasible[i] = False
            feasible[i, near[:MAX_CANDIDATES]] = True
    return feasible


def infeasible_cost(sigma: float, n_rows: int, n_cols: int, cost: str) -> float:
    """What a pair beyond σ costs in the assignment (see the module docstring)."""
    return sigma if cost == "clipped" else (sigma + 1.0) * (min(n_rows, n_cols) + 1)


def _solve_block(sub, ok, sigma, cost="clipped"):
    """Optimal assignment of one block of candidate rows × columns; only feasible pairs."""
    if sub.shape[0] == 1 or sub.shape[1] == 1:   # one candidate row/col: the nearest feasible
        return _single(sub, ok)
    if min(sub.shape) > MAX_HUNGARIAN:           # a pile of boxes: greedy, not O(n³)
        return _greedy(sub, ok)
    cost = np.where(ok, sub, infeasible_cost(sigma, *sub.shape, cost))
    from scipy.optimize import linear_sum_assignment  # lazy: scipy.optimize is slow to import

    r, c = linear_sum_assignment(cost)
    keep = ok[r, c]
    return r[keep], c[keep]


def _single(sub, ok):
    masked = np.where(ok, sub, np.inf)
    i = int(np.argmin(masked))
    r, c = divmod(i, sub.shape[1])
    return np.array([r], dtype=np.intp), np.array([c], dtype=np.intp)


def _greedy(sub, ok):
    """Greedy on a block: its feasible pairs in row-major (detection-major) order."""
    r, c = np.nonzero(ok)
    return _greedy_pairs(r, c, sub[r, c])


def _greedy_pairs(d, t, dist):
    """`_greedy` on a list of candidate pairs in detection-major order."""
    used_d, used_t = set(), set()
    rr, cc = [], []
    dl, tl = d.tolist(), t.tolist()
    for k in np.argsort(dist, kind="stable").tolist():
        if dl[k] in used_d or tl[k] in used_t:
            continue
        used_d.add(dl[k])
        used_t.add(tl[k])
        rr.append(dl[k])
        cc.append(tl[k])
    return np.array(rr, dtype=np.intp), np.array(cc, dtype=np.intp)
