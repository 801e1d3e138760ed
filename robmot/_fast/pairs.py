"""B. Candidate pairs of the compiled backend: which tracks a detection may be matched with.

A uniform grid over the predicted positions with cell ≥ σ (`_build_grid`), so a detection
looks at the tracks of its 3×3 neighbouring cells only (`_near`; near-linear cost); below
_BRUTE_MAX_PAIRS det × track pairs a plain scan is faster than building it. `_pairs` lists
the pairs within σ, detection-major and tracks ascending within a detection (`_by_track`),
the order the numpy backend scans its matrix in; a detection keeps its _MAX_CANDIDATES
nearest (`_keep_nearest`).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from typing import Any, TypeAlias, TypeVar

    from numpy.typing import NDArray

    from robmot._typing import FloatArray, IndexArray, IntArray

    _S = TypeVar("_S", bound=np.generic)
    # a count or an index: numba makes both an int64; to numpy's typing an element of an
    # index array is a numpy integer
    Int: TypeAlias = int | np.integer[Any]
    # the uniform grid (`_build_grid`): cell keys sorted, the finite tracks in that order,
    # cx0, cx1, cy0, cy1, width (cells along y), and the cell size
    Grid: TypeAlias = tuple[IntArray, IntArray, int, int, int, int, int, float]

# a cell slightly larger than σ: |Δx| ≤ σ then never spans two cell boundaries, even after
# the rounding of x / cell; the same margin keeps the |Δ| ≤ σ pre-filter conservative
_MARGIN = 1.0 + 1e-9
_BRUTE_MAX_PAIRS = 4096   # below this many det × track pairs, scanning beats building a grid
# a pile of boxes (a detector emitting duplicates) must not cost O(n³) a frame; no real scene
# comes near either bound (robmot/assignment.py has the same two, tests/robmot/test_fast.py
# checks):
_MAX_CANDIDATES = 32      # candidate tracks a detection keeps: its nearest within σ


@njit(cache=True)
def _build_grid(px: FloatArray, py: FloatArray,
                cell: float) -> tuple[IntArray, IntArray, int, int, int, int, int]:
    """Finite tracks sorted by cell key; NaN/inf positions are never within σ of anything."""
    n = px.shape[0]
    ok = np.empty(n, np.int64)
    m = 0
    for i in range(n):
        if math.isfinite(px[i]) and math.isfinite(py[i]):
            ok[m] = i
            m += 1
    ok = ok[:m]
    cx = np.empty(m, np.int64)
    cy = np.empty(m, np.int64)
    for k in range(m):
        cx[k] = np.int64(math.floor(px[ok[k]] / cell))
        cy[k] = np.int64(math.floor(py[ok[k]] / cell))
    if m == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), 0, 0, 0, 0, 1
    cx0, cx1, cy0, cy1 = cx.min(), cx.max(), cy.min(), cy.max()
    width = cy1 - cy0 + 1
    keys = (cx - cx0) * width + (cy - cy0)
    order = np.argsort(keys)
    return keys[order], ok[order], cx0, cx1, cy0, cy1, width


@njit(cache=True)
def _near(x: float, y: float, px: FloatArray, py: FloatArray, reach: float, grid: Grid,
          use_grid: bool, buf: IntArray) -> int:
    """Tracks within `reach` in |Δx| and |Δy| of (x, y) (a superset of those within σ), in
    buf[:count], in no particular order."""
    count = 0
    if not (math.isfinite(x) and math.isfinite(y)):
        return 0
    if not use_grid:
        for i in range(px.shape[0]):
            if abs(x - px[i]) <= reach and abs(y - py[i]) <= reach:
                buf[count] = i
                count += 1
        return count
    keys, order, cx0, cx1, cy0, cy1, width, cell = grid
    if keys.shape[0] == 0:
        return 0
    cx = np.int64(math.floor(x / cell))
    cy = np.int64(math.floor(y / cell))
    # max/min of a numpy and a Python integer (to numba both an int64) are a union of
    # comparison protocols to typeshed: the three ignores
    lo_y, hi_y = max(cy - 1, cy0), min(cy + 1, cy1)
    if lo_y > hi_y:  # type: ignore[operator]
        return 0
    for gx in range(max(cx - 1, cx0),  # type: ignore[call-overload]
                    min(cx + 1, cx1) + 1):  # type: ignore[operator]
        base = (gx - cx0) * width - cy0
        for k in range(_lower_bound(keys, base + lo_y), _lower_bound(keys, base + hi_y + 1)):
            i = order[k]
            if abs(x - px[i]) <= reach and abs(y - py[i]) <= reach:
                buf[count] = i
                count += 1
    return count


@njit(cache=True)
def _lower_bound(keys: IntArray, v: Int) -> int:
    lo, hi = 0, keys.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if keys[mid] < v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def _grow(a: NDArray[_S], need: Int) -> NDArray[_S]:
    """`a` itself when it has `need` rows, else a copy in at least twice the rows."""
    if need <= a.shape[0]:
        return a
    b = np.empty((max(need, 2 * a.shape[0]),) + a.shape[1:], a.dtype)
    b[:a.shape[0]] = a
    return b


@njit(cache=True)
def _pairs(det_idx: IndexArray, dx: FloatArray, dy: FloatArray, px: FloatArray,
           py: FloatArray, sigma: float, grid: Grid, use_grid: bool,
           strict: bool) -> tuple[IntArray, IntArray, FloatArray]:
    """Candidate pairs (det, track, distance) with hypot ≤ σ (< σ when `strict`, the code's
    bounds), detection-major, tracks ascending within a detection: the order the numpy
    backend scans its matrix in."""
    reach = sigma * _MARGIN
    buf = np.empty(px.shape[0], np.int64)
    cap = 4 * (det_idx.shape[0] + px.shape[0]) + 16
    pd = np.empty(cap, np.int64)
    pt = np.empty(cap, np.int64)
    pr = np.empty(cap)
    m: Int = 0
    for j in det_idx:
        cnt = _near(dx[j], dy[j], px, py, reach, grid, use_grid, buf)
        if m + cnt > pd.shape[0]:
            pd, pt, pr = _grow(pd, m + cnt), _grow(pt, m + cnt), _grow(pr, m + cnt)
        m0 = m
        for k in range(cnt):
            i = buf[k]
            r = math.hypot(dx[j] - px[i], dy[j] - py[i])
            if r < sigma or (r == sigma and not strict):
                pd[m] = j
                pt[m] = i
                pr[m] = r
                m += 1
        if m - m0 > _MAX_CANDIDATES:
            m = _keep_nearest(pt, pr, m0, m)
        if m - m0 > 1:
            _by_track(pt, pr, m0, m)
    return pd[:m], pt[:m], pr[:m]


@njit(cache=True)
def _by_track(pt: IntArray, pr: FloatArray, a: Int, b: Int) -> None:
    """One detection's pairs a..b, tracks ascending: the order the numpy matrix is read in
    (one sort of at most _MAX_CANDIDATES pairs; sorting every candidate with an insertion
    sort was quadratic in a pile of boxes)."""
    o = np.argsort(pt[a:b])
    t = pt[a:b][o].copy()
    r = pr[a:b][o].copy()
    pt[a:b] = t
    pr[a:b] = r


@njit(cache=True)
def _keep_nearest(pt: IntArray, pr: FloatArray, a: Int, b: Int) -> Int:
    """Of one detection's pairs a..b, keep the _MAX_CANDIDATES nearest (ties: the lower
    track index), in a..new end (returned); linear in b - a."""
    k = _MAX_CANDIDATES
    thr = np.partition(pr[a:b].copy(), k - 1)[k - 1]    # the k-th smallest distance
    below = 0
    for q in range(a, b):
        below += pr[q] < thr
    tied = np.sort(pt[a:b][pr[a:b] == thr])
    last = tied[k - below - 1]          # at the k-th distance: the lowest track indices
    n = a
    for q in range(a, b):
        if pr[q] < thr or (pr[q] == thr and pt[q] <= last):
            pt[n] = pt[q]
            pr[n] = pr[q]
            n += 1
    return n

