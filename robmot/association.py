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
  (tests/robmot/test_tracker.py checks ours against a port of the C++ loop on tie-heavy
  frames).

Candidates come from the dense distance matrix, or from a k-d tree per connected component
when the frame is large (robmot/spatial.py); the assignment of a block of candidates is
robmot/assignment.py's, with its bounded cost for a pile of boxes (robmot/_fast/ has the
same rules and bounds; tests/robmot/test_fast.py checks both backends).
"""
from __future__ import annotations

import numpy as np

from robmot._typing import BoolArray, FloatArray, IndexArray
from robmot.assignment import MAX_CANDIDATES, MAX_HUNGARIAN, greedy, solve_block, within
from robmot.spatial import associate_sparse

_EMPTY: IndexArray = np.zeros(0, dtype=np.intp)
# above this many detection × track pairs, candidate pairs come from a k-d tree and the
# assignment runs per connected component (robmot/spatial.py): the same matches, near-linear
_SPARSE_MIN_PAIRS = 40_000


def pairwise_distance(det_xy: FloatArray, trk_xy: FloatArray) -> FloatArray:
    return np.hypot(det_xy[:, 0:1] - trk_xy[:, 0], det_xy[:, 1:2] - trk_xy[:, 1])


def associate(det_xy: FloatArray, trk_xy: FloatArray, sigma: float, method: str = "hungarian",
              cost: str = "clipped", bounds: str = "paper") -> tuple[IndexArray, IndexArray]:
    """Matched (det_idx, trk_idx) index arrays, each pair within σ."""
    if det_xy.shape[0] == 0 or trk_xy.shape[0] == 0:
        return _EMPTY, _EMPTY
    if det_xy.shape[0] * trk_xy.shape[0] > _SPARSE_MIN_PAIRS:
        return associate_sparse(det_xy, trk_xy, sigma, method, cost, bounds)
    D = pairwise_distance(det_xy, trk_xy)
    feasible = keep_nearest(D, within(D, sigma, bounds))
    rows = np.flatnonzero(feasible.any(axis=1))
    if rows.size == 0:
        return _EMPTY, _EMPTY
    cols = np.flatnonzero(feasible[rows].any(axis=0))
    if method != "greedy" and min(rows.size, cols.size) > MAX_HUNGARIAN:
        return associate_sparse(det_xy, trk_xy, sigma, method, cost, bounds)
    sub = D[np.ix_(rows, cols)]
    ok = feasible[np.ix_(rows, cols)]
    r, c = greedy(sub, ok) if method == "greedy" else solve_block(sub, ok, sigma, cost)
    return rows[r], cols[c]


def keep_nearest(D: FloatArray, feasible: BoolArray) -> BoolArray:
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
