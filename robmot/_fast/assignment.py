"""B. The assignment solver of the compiled backend, once the candidate pairs are known.

`_hungarian` is the global optimal assignment solved one connected component of the candidate
graph at a time (`_components`): 1×n and n×1 components take the nearest pair, larger ones
`lsap`, a port of scipy's shortest-augmenting-path solver (Crouse 2016); a component past
_MAX_HUNGARIAN rows and columns is matched greedily. `_greedy` takes the pairs by distance,
ties in detection-major order, exactly as the numpy greedy scans its matrix (the same pairs
as the authors' track-major minCoeff loop). robmot/assignment.py is the numpy side.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from robmot import assignment

if TYPE_CHECKING:
    from typing import Any, TypeAlias

    from robmot._typing import AnyIntArray, BoolArray, FloatArray, IntArray

    # a count or an index: numba makes both an int64; to numpy's typing an element of an
    # index array is a numpy integer
    Int: TypeAlias = int | np.integer[Any]

# the stage rule, compiled (robmot/assignment.py is one of the ahead-of-time module's sources)
_infeasible_cost = njit(cache=True)(assignment.infeasible_cost)

# a pile of boxes must not cost O(n³) a frame (robmot/assignment.py has the same bound)
_MAX_HUNGARIAN = 200      # a component with more rows and more columns than this: greedy


@njit(cache=True)
def _augmenting_path(nc: int, cost: FloatArray, u: FloatArray, v: FloatArray, path: IntArray,
                     row4col: IntArray, spc: FloatArray, i: Int, SR: BoolArray, SC: BoolArray,
                     remaining: IntArray) -> tuple[int, float]:
    """One shortest augmenting path from free row i (scipy's rectangular_lsap.cpp)."""
    min_val = 0.0
    num_remaining = nc
    for it in range(nc):
        remaining[it] = nc - it - 1
    SR[:] = False
    SC[:] = False
    spc[:] = np.inf
    sink = -1
    while sink == -1:
        index = -1
        lowest = np.inf
        SR[i] = True
        for it in range(num_remaining):
            j = remaining[it]
            r = min_val + cost[i, j] - u[i] - v[j]
            if r < spc[j]:
                path[j] = i
                spc[j] = r
            if spc[j] < lowest or (spc[j] == lowest and row4col[j] == -1):
                lowest = spc[j]
                index = it
        min_val = lowest
        if min_val == np.inf:
            return -1, min_val
        j = remaining[index]
        if row4col[j] == -1:
            sink = j
        else:
            i = row4col[j]
        SC[j] = True
        num_remaining -= 1
        remaining[index] = remaining[num_remaining]
    return sink, min_val


@njit(cache=True)
def lsap(cost: FloatArray) -> tuple[AnyIntArray, AnyIntArray]:
    """Minimum-cost assignment of a dense (nr, nc) matrix: (rows, cols), min(nr, nc) pairs,
    rows ascending. The algorithm of scipy.optimize.linear_sum_assignment."""
    transpose = cost.shape[1] < cost.shape[0]
    c = cost.T.copy() if transpose else cost
    nr, nc = c.shape
    u = np.zeros(nr)
    v = np.zeros(nc)
    spc = np.empty(nc)
    path = np.full(nc, -1, np.int64)
    col4row = np.full(nr, -1, np.int64)
    row4col = np.full(nc, -1, np.int64)
    SR = np.zeros(nr, np.bool_)
    SC = np.zeros(nc, np.bool_)
    remaining = np.empty(nc, np.int64)
    for cur in range(nr):
        sink, min_val = _augmenting_path(nc, c, u, v, path, row4col, spc, cur, SR, SC, remaining)
        if sink < 0:
            raise ValueError("cost matrix is infeasible")
        # update the dual variables
        u[cur] += min_val
        for i in range(nr):
            if SR[i] and i != cur:
                u[i] += min_val - spc[col4row[i]]
        for j in range(nc):
            if SC[j]:
                v[j] -= min_val - spc[j]
        # augment the previous solution
        j = sink
        while True:
            i = path[j]
            row4col[j] = i
            col4row[i], j = j, col4row[i]
            if i == cur:
                break
    if transpose:
        order = np.argsort(col4row)
        return col4row[order], order
    return np.arange(nr), col4row



@njit(cache=True)
def _greedy(pd: IntArray, pt: IntArray, pr: FloatArray, M: Int,
            T: Int) -> tuple[IntArray, IntArray]:
    """Closest remaining pair first; a stable sort keeps detection-major order on ties."""
    used_d = np.zeros(M, np.bool_)
    used_t = np.zeros(T, np.bool_)
    md = np.empty(min(M, T), np.int64)
    mt = np.empty(min(M, T), np.int64)
    m = 0
    for p in np.argsort(pr, kind="mergesort"):
        if used_d[pd[p]] or used_t[pt[p]]:
            continue
        used_d[pd[p]] = True
        used_t[pt[p]] = True
        md[m] = pd[p]
        mt[m] = pt[p]
        m += 1
    return md[:m], mt[:m]


@njit(cache=True)
def _find(parent: AnyIntArray, a: Int) -> Int:
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True)
def _components(pd: IntArray, pt: IntArray, M: Int, T: Int) -> tuple[IntArray, IntArray]:
    """Pairs grouped by connected component of the bipartite det/track graph:
    (start offsets, pair indices), pair order kept inside each component."""
    parent = np.arange(M + T)
    for p in range(pd.shape[0]):
        a, b = _find(parent, pd[p]), _find(parent, M + pt[p])
        if a != b:
            parent[max(a, b)] = min(a, b)
    label = np.full(M + T, -1, np.int64)
    comp = np.empty(pd.shape[0], np.int64)
    nc = 0
    for p in range(pd.shape[0]):
        r = _find(parent, pd[p])
        if label[r] < 0:
            label[r] = nc
            nc += 1
        comp[p] = label[r]
    start = np.zeros(nc + 1, np.int64)
    for p in range(pd.shape[0]):
        start[comp[p] + 1] += 1
    for c in range(nc):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    members = np.empty(pd.shape[0], np.int64)
    for p in range(pd.shape[0]):
        members[fill[comp[p]]] = p
        fill[comp[p]] += 1
    return start, members


@njit(cache=True)
def _sorted_unique(a: IntArray) -> IntArray:
    """np.unique for the small index arrays of one component (numba's np.unique is slow)."""
    b = np.sort(a)
    m = 0
    for k in range(b.shape[0]):
        if k == 0 or b[k] != b[m - 1]:
            b[m] = b[k]
            m += 1
    return b[:m]


@njit(cache=True)
def _hungarian(pd: IntArray, pt: IntArray, pr: FloatArray, M: Int, T: Int, sigma: float,
               max_matches: bool) -> tuple[IntArray, IntArray]:
    """The global optimal assignment (infeasible pairs cost σ, or more than any feasible set
    with `max_matches`), solved one connected component at a time."""
    start, members = _components(pd, pt, M, T)
    md = np.empty(min(M, T), np.int64)
    mt = np.empty(min(M, T), np.int64)
    m = 0
    row_of = np.full(M, -1, np.int64)
    col_of = np.full(T, -1, np.int64)
    for c in range(start.shape[0] - 1):
        mem = members[start[c]:start[c + 1]]
        one_row, one_col = True, True
        for p in mem:
            one_row &= pd[p] == pd[mem[0]]
            one_col &= pt[p] == pt[mem[0]]
        if one_row or one_col:
            # one row or one column: the nearest pair (first in row-major order on ties)
            best = mem[0]
            for p in mem:
                if pr[p] < pr[best]:
                    best = p
            md[m] = pd[best]
            mt[m] = pt[best]
            m += 1
            continue
        rows = _sorted_unique(pd[mem])
        cols = _sorted_unique(pt[mem])
        nr, ncol = rows.shape[0], cols.shape[0]
        if nr > _MAX_HUNGARIAN and ncol > _MAX_HUNGARIAN:
            # a pile of boxes, no traffic: greedy, O(pairs log pairs), not O(n³)
            gd, gt = _greedy(pd[mem], pt[mem], pr[mem], M, T)
            for k in range(gd.shape[0]):
                md[m] = gd[k]
                mt[m] = gt[k]
                m += 1
            continue
        for k in range(nr):
            row_of[rows[k]] = k
        for k in range(ncol):
            col_of[cols[k]] = k
        # infeasible pairs: σ (clipped), or more than any set of feasible ones (max_matches)
        big = _infeasible_cost(sigma, nr, ncol, max_matches)
        cost = np.full((nr, ncol), big)
        ok = np.zeros((nr, ncol), np.bool_)
        for p in mem:
            cost[row_of[pd[p]], col_of[pt[p]]] = pr[p]
            ok[row_of[pd[p]], col_of[pt[p]]] = True
        r, q = lsap(cost)
        for k in range(r.shape[0]):
            if ok[r[k], q[k]]:
                md[m] = rows[r[k]]
                mt[m] = cols[q[k]]
                m += 1
    return md[:m], mt[:m]

