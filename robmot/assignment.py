"""B. The assignment of detections to tracks once the candidate pairs are known: which pairs
may match (`within`: distance ≤ σ, or < σ as the authors' C++), what an infeasible pair costs
(`infeasible_cost`), the optimal assignment of one block of candidates (`solve_block`) and the
greedy one (`greedy`, `greedy_pairs`). `robmot.association` (dense) and `robmot.spatial`
(k-d tree, per connected component) find the candidates and call these; robmot/_fast/
compiles the same rules.

The two bounds keep a pile of boxes (a detector bug emitting duplicates) from costing O(n³)
a frame: a detection keeps its MAX_CANDIDATES nearest tracks, and a block with more than
MAX_HUNGARIAN rows and columns is matched greedily. No real scene comes near either.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from robmot._typing import BoolArray, BoolMatrix, FloatArray, FloatMatrix, IndexArray

MAX_CANDIDATES = 32      # candidate tracks a detection keeps: its nearest within σ
MAX_HUNGARIAN = 200      # a component with more rows and more columns than this: greedy


def within(dist: FloatArray, sigma: float, bounds: str = "paper") -> BoolArray:
    """Pairs that may match: distance <= σ (paper), < σ (bounds="code", the authors' C++)."""
    return dist < sigma if bounds == "code" else dist <= sigma


def infeasible_cost(sigma: float, n_rows: int, n_cols: int, max_matches: bool) -> float:
    """What a pair beyond σ costs in the assignment: σ (`hungarian_cost="clipped"`: leaving a
    detection or track unmatched costs σ), or more than any set of feasible pairs
    (`max_matches`: as many gated pairs as possible first)."""
    return (sigma + 1.0) * (min(n_rows, n_cols) + 1) if max_matches else sigma


def solve_block(sub: FloatMatrix, ok: BoolMatrix, sigma: float,
                cost: str = "clipped") -> tuple[IndexArray, IndexArray]:
    """Optimal assignment of one block of candidate rows × columns; only feasible pairs."""
    if sub.shape[0] == 1 or sub.shape[1] == 1:   # one candidate row/col: the nearest feasible
        return _single(sub, ok)
    if min(sub.shape) > MAX_HUNGARIAN:           # a pile of boxes: greedy, not O(n³)
        return greedy(sub, ok)
    # `cost` turns from the choice into its matrix here, kept as written: this file is one of
    # the compiled kernels' sources (robmot/_kernels.py), whose code the typing left alone
    cost = np.where(ok, sub, infeasible_cost(sigma, *sub.shape,  # type: ignore[assignment]
                                             cost == "max_matches"))
    from scipy.optimize import linear_sum_assignment  # lazy: scipy.optimize is slow to import

    r, c = linear_sum_assignment(cost)
    keep = ok[r, c]
    return r[keep], c[keep]


def _single(sub: FloatMatrix, ok: BoolMatrix) -> tuple[IndexArray, IndexArray]:
    masked = np.where(ok, sub, np.inf)
    i = int(np.argmin(masked))
    r, c = divmod(i, sub.shape[1])
    return np.array([r], dtype=np.intp), np.array([c], dtype=np.intp)


def greedy(sub: FloatMatrix, ok: BoolMatrix) -> tuple[IndexArray, IndexArray]:
    """Greedy on a block: its feasible pairs in row-major (detection-major) order."""
    r, c = np.nonzero(ok)
    return greedy_pairs(r, c, sub[r, c])


def greedy_pairs(d: IndexArray, t: IndexArray, dist: FloatArray) -> tuple[IndexArray, IndexArray]:
    """`greedy` on a list of candidate pairs in detection-major order."""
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
