"""The compiled backend: the same pipeline as robmot/tracker.py, as numba kernels.

robmot/tracker.py (numpy) is the readable reference; this module computes the same Tracks
(tests/test_fast.py checks it to 1e-9) without per-call numpy overhead:

- track state lives in preallocated capacity arrays that grow by doubling, in the same
  order as the numpy backend (survivors in order, births appended in detection order);
- candidate pairs come from a uniform grid over the predicted positions with cell ≥ σ, so a
  detection looks at the tracks of its 3×3 neighbouring cells only (near-linear cost);
- Hungarian assignment runs per connected component of the candidate-pair graph (the global
  problem decomposes by component, with either `hungarian_cost`); 1×n and n×1 components take
  the nearest pair and larger ones a port of scipy's shortest-augmenting-path solver (`lsap`,
  Crouse 2016);
- greedy takes candidate pairs by distance, ties in detection-major order, exactly as the
  numpy greedy scans its matrix (the same pairs as the authors' track-major minCoeff loop).

Two entry points: `step_kernel` (one frame, for Tracker.step) and `sequence_kernel` (a whole
sequence from a fresh tracker, for robmot.track_sequence); both run the frame as
`_observe` (A–D and birth) then `_predict_cache` (C predict, E cache).

Everything is @njit(cache=True): the first process compiles (a few seconds) and writes the
machine code to __pycache__; later processes load it, which costs ~0.5 s of numba start-up
(its import and registries). robmot/_aot.py builds the two entry points ahead of time into
an extension module that loads in a millisecond without numba; robmot/_kernels.py picks it
when it was built from this very source, and this JIT otherwise.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from robmot import assignment, cache, validity

if TYPE_CHECKING:
    from typing import Any, TypeAlias, TypeVar

    from numpy.typing import NDArray

    from robmot._typing import AnyIntArray, BoolArray, FloatArray, IndexArray, IntArray, Packed

    _S = TypeVar("_S", bound=np.generic)
    # a count or an index: numba makes both an int64; to numpy's typing an element of an
    # index array is a numpy integer
    Int: TypeAlias = int | np.integer[Any]
    # the uniform grid (`_build_grid`): cell keys sorted, the finite tracks in that order,
    # cx0, cx1, cy0, cy1, width (cells along y), and the cell size
    Grid: TypeAlias = tuple[IntArray, IntArray, int, int, int, int, int, float]
    # `_observe`: n_old, ti, di, det_idx, det_matched, px, py
    Observed: TypeAlias = tuple[int, IntArray, IntArray, IndexArray, BoolArray, FloatArray,
                                FloatArray]

# the stage modules' rules, compiled for one track at a time (their sources are part of the
# ahead-of-time module's key, robmot/_kernels.py)
_effective_score = njit(cache=True)(validity.effective_score)
_certainty_increment = njit(cache=True)(validity.certainty_increment)
_is_reported = njit(cache=True)(validity.is_reported)
_uncertain = njit(cache=True)(cache.uncertain)
_infeasible_cost = njit(cache=True)(assignment.infeasible_cost)

# a cell slightly larger than σ: |Δx| ≤ σ then never spans two cell boundaries, even after
# the rounding of x / cell; the same margin keeps the |Δ| ≤ σ pre-filter conservative
_MARGIN = 1.0 + 1e-9
_BRUTE_MAX_PAIRS = 4096   # below this many det × track pairs, scanning beats building a grid
# a pile of boxes (a detector emitting duplicates) must not cost O(n³) a frame; no real scene
# comes near either bound (robmot/assignment.py has the same two, tests/test_fast.py checks):
_MAX_CANDIDATES = 32      # candidate tracks a detection keeps: its nearest within σ
_MAX_HUNGARIAN = 200      # a component with more rows and more columns than this: greedy


# ---- assignment ----------------------------------------------------------------------------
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


# ---- candidate pairs -----------------------------------------------------------------------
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


# ---- association ---------------------------------------------------------------------------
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


# ---- the frame -----------------------------------------------------------------------------
# prm (float64): sigma, alpha_conf, alpha_nconf, alpha_legit, score_floor, certainty limit,
#   baseline score threshold, noise x, noise y, p0 pos, p0 vel, p0 acc, F (9), Q (9)
# flags (int64): use_validity, greedy, code score, report detection box, report coasting,
#   baseline max age, hungarian max_matches, code bounds (score >= α_conf kept, distance < σ),
#   range D_t (dnoise (M,2) holds each detection's R + D_t(r); else prm's noise x, y)
@njit(cache=True)
def step_kernel(ids: IntArray, X: FloatArray, P: FloatArray, z: FloatArray, lwh: FloatArray,
                yaw: FloatArray, f: FloatArray, conf: BoolArray, last: IntArray, score: FloatArray,
                meta: IntArray, dxyz: FloatArray, dlwh: FloatArray, dyaw: FloatArray,
                dscore: FloatArray, dnoise: FloatArray, prm: FloatArray,
                flags: IntArray) -> Packed:
    """One frame: A-D, the frame's Tracks arrays (`_snapshot`), then C. predict and E. cache."""
    n_old, ti, di, det_idx, det_matched, px, py = _observe(
        ids, X, P, z, lwh, yaw, f, conf, last, score, meta, dxyz, dlwh, dyaw, dscore, dnoise,
        prm, flags)
    out = _snapshot(ids, X, P, z, lwh, yaw, f, conf, score, meta[0], n_old, ti, di, det_idx,
                    det_matched, px, py, dxyz, flags[3] != 0, flags[4] != 0)
    _predict_cache(ids, X, P, z, lwh, yaw, f, conf, last, score, meta, prm, flags)
    return out


@njit(cache=True)
def _observe(ids: IntArray, X: FloatArray, P: FloatArray, z: FloatArray, lwh: FloatArray,
             yaw: FloatArray, f: FloatArray, conf: BoolArray, last: IntArray, score: FloatArray,
             meta: IntArray, dxyz: FloatArray, dlwh: FloatArray, dyaw: FloatArray,
             dscore: FloatArray, dnoise: FloatArray, prm: FloatArray,
             flags: IntArray) -> Observed:
    """A. gate, B. associate, C. update, D. validity and birth for frame meta[2]; the state
    arrays need room for meta[0] + len(dscore) tracks. Sets meta[0] to the tracks after birth
    and returns (n_old, ti, di, det_idx, det_matched, px, py): the matched (track, detection)
    pairs, the gated detections, which of them matched, and the priors x_{t|t-1}."""
    n, t = meta[0], meta[2]
    sigma, a_conf, a_nconf, a_legit = prm[0], prm[1], prm[2], prm[3]
    floor_s, base_thr = prm[4], prm[6]
    use_validity, greedy, code_score = flags[0] != 0, flags[1] != 0, flags[2] != 0
    strict = flags[7] != 0
    range_noise = flags[8] != 0
    M = dscore.shape[0]
    j: Int                  # a detection: from range(M), then from det_idx
    dx = dxyz[:, 0].copy()
    dy = dxyz[:, 1].copy()

    # x_{t|t-1} of every cached track
    px = X[:n, 0, 0].copy()
    py = X[:n, 1, 0].copy()
    use_grid = M * n > _BRUTE_MAX_PAIRS
    cell = sigma * _MARGIN
    if use_grid:
        keys, order, cx0, cx1, cy0, cy1, width = _build_grid(px, py, cell)
    else:
        keys, order, cx0, cx1, cy0, cy1, width = (np.zeros(0, np.int64), np.zeros(0, np.int64),
                                                  0, 0, 0, 0, 1)
    grid = (keys, order, cx0, cx1, cy0, cy1, width, cell)

    # A. gate
    keep = np.zeros(M, np.bool_)
    if use_validity:
        _gate(keep, dscore, dx, dy, px, py, conf[:n], a_conf, a_nconf, sigma, grid, use_grid,
              strict)
    else:
        for j in range(M):
            keep[j] = dscore[j] >= base_thr
    det_idx = np.flatnonzero(keep)

    # B. associate
    pd, pt, pr = _pairs(det_idx, dx, dy, px, py, sigma, grid, use_grid, strict)
    if greedy:
        di, ti = _greedy(pd, pt, pr, M, n)
    else:
        di, ti = _hungarian(pd, pt, pr, M, n, sigma, flags[6] != 0)

    # C. update the matched tracks;  D. validity
    for k in range(ti.shape[0]):
        i, j = ti[k], di[k]
        if range_noise:
            _kf_update(X, P, i, dx[j], dy[j], dnoise[j, 0], dnoise[j, 1])
        else:
            _kf_update(X, P, i, dx[j], dy[j], prm[7], prm[8])
        if use_validity:
            d = float(t - last[i] - 1)
            f[i] += _certainty_increment(dscore[j], d, code_score, floor_s)
            conf[i] |= f[i] > a_legit
        _take_box(i, j, t, last, z, lwh, yaw, score, dxyz, dlwh, dyaw, dscore)

    # birth: unmatched gated detections start tracks, in detection order
    det_matched = np.zeros(M, np.bool_)
    det_matched[di] = True
    n_old = n
    for j in det_idx:
        if det_matched[j]:
            continue
        for a in range(2):
            for r in range(3):
                X[n, a, r] = 0.0
                for q in range(3):
                    P[n, a, r, q] = prm[9 + q] if r == q else 0.0
        X[n, 0, 0] = dx[j]
        X[n, 1, 0] = dy[j]
        if use_validity:
            f[n] = _effective_score(dscore[j], code_score, floor_s)
            conf[n] = f[n] > a_legit
        else:
            f[n] = 0.0
            conf[n] = True
        ids[n] = meta[1]
        meta[1] += 1
        _take_box(n, j, t, last, z, lwh, yaw, score, dxyz, dlwh, dyaw, dscore)
        n += 1
    meta[0] = n
    return n_old, ti, di, det_idx, det_matched, px, py


@njit(cache=True)
def _take_box(i: Int, j: Int, t: Int, last: IntArray, z: FloatArray, lwh: FloatArray,
              yaw: FloatArray, score: FloatArray, dxyz: FloatArray, dlwh: FloatArray,
              dyaw: FloatArray, dscore: FloatArray) -> None:
    """Track i was associated with (or born from) detection j at frame t: z, size, yaw and
    score are the detection's (not filtered)."""
    last[i] = t
    z[i] = dxyz[j, 2]
    for q in range(3):
        lwh[i, q] = dlwh[j, q]
    yaw[i] = dyaw[j]
    score[i] = dscore[j]


@njit(cache=True)
def _det_index(n: Int, n_old: Int, ti: IntArray, di: IntArray, det_idx: IndexArray,
               det_matched: BoolArray) -> IntArray:
    """Per track, the detection it was associated with or born from this frame, -1 coasting
    (births are tracks n_old.. in the order of the unmatched gated detections)."""
    det_index = np.full(n, -1, np.int64)
    for k in range(ti.shape[0]):
        det_index[ti[k]] = di[k]
    i = n_old
    for j in det_idx:
        if not det_matched[j]:
            det_index[i] = j
            i += 1
    return det_index


@njit(cache=True)
def _predict_cache(ids: IntArray, X: FloatArray, P: FloatArray, z: FloatArray,
                   lwh: FloatArray, yaw: FloatArray, f: FloatArray, conf: BoolArray,
                   last: IntArray, score: FloatArray, meta: IntArray, prm: FloatArray,
                   flags: IntArray) -> None:
    """C. predict every track to t+1;  E. cache: drop on P_{t+1|t} (or on age, baseline)."""
    n, t = meta[0], meta[2]
    limit = prm[5]
    F = prm[12:21].copy().reshape(3, 3)
    Q = prm[21:30].copy().reshape(3, 3)
    use_validity, max_age = flags[0] != 0, flags[5]
    keep_n = 0
    for i in range(n):
        _kf_predict(X, P, i, F, Q)
        if use_validity:
            drop = _uncertain(P[i, 0, 0, 0], P[i, 1, 0, 0], limit)
        else:
            drop = t - last[i] >= max_age
        if not drop:
            if keep_n != i:
                _move(ids, X, P, z, lwh, yaw, f, conf, last, score, i, keep_n)
            keep_n += 1
    meta[0] = keep_n
    meta[2] = t + 1


@njit(cache=True)
def _gate(keep: BoolArray, dscore: FloatArray, dx: FloatArray, dy: FloatArray, px: FloatArray,
          py: FloatArray, conf: BoolArray, a_conf: float, a_nconf: float, sigma: float,
          grid: Grid, use_grid: bool, strict: bool) -> None:
    """Algorithm 1: drop ≤ α_conf, pass ≥ α_nconf, between: pass within σ of a confirmed
    track (squared distance, as robmot/gate.py); `strict` (the code's bounds): drop < α_conf,
    within < σ."""
    buf = np.empty(px.shape[0], np.int64)
    reach = sigma * _MARGIN
    any_conf = False
    for i in range(conf.shape[0]):
        any_conf |= conf[i]
    for j in range(dscore.shape[0]):
        s = dscore[j]
        if not (s >= a_conf if strict else s > a_conf):
            continue
        if s >= a_nconf:
            keep[j] = True
        elif any_conf:
            cnt = _near(dx[j], dy[j], px, py, reach, grid, use_grid, buf)
            for k in range(cnt):
                i = buf[k]
                if conf[i]:
                    ex, ey = dx[j] - px[i], dy[j] - py[i]
                    d2 = ex * ex + ey * ey
                    if d2 < sigma * sigma or (d2 == sigma * sigma and not strict):
                        keep[j] = True
                        break


@njit(cache=True)
def _kf_update(X: FloatArray, P: FloatArray, i: Int, zx: float, zy: float, noise_x: float,
               noise_y: float) -> None:
    """Track i, both axes: S = P₀₀ + R + D_t, K = P[:,0] / S, x += K ỹ, P −= K (H P)."""
    for a in range(2):
        y = (zx if a == 0 else zy) - X[i, a, 0]
        h0, h1, h2 = P[i, a, 0, 0], P[i, a, 0, 1], P[i, a, 0, 2]
        S = h0 + (noise_x if a == 0 else noise_y)
        for r in range(3):
            k = P[i, a, r, 0] / S
            X[i, a, r] += k * y
            P[i, a, r, 0] -= k * h0
            P[i, a, r, 1] -= k * h1
            P[i, a, r, 2] -= k * h2


@njit(cache=True)
def _kf_predict(X: FloatArray, P: FloatArray, i: Int, F: FloatArray, Q: FloatArray) -> None:
    """x = F x;  P = (F P) Fᵀ + Q, per axis, for track i.

    F = [[1, dt, dt²/2], [0, 1, dt], [0, 0, 1]]: its zero terms are left out and its unit
    terms not multiplied, which gives bit for bit the full 3×3 products (x·1 = x, x + 0 = x)."""
    f01, f02, f12 = F[0, 1], F[0, 2], F[1, 2]
    for a in range(2):
        X[i, a, 0] = X[i, a, 0] + X[i, a, 1] * f01 + X[i, a, 2] * f02
        X[i, a, 1] = X[i, a, 1] + X[i, a, 2] * f12
        p00, p01, p02 = P[i, a, 0, 0], P[i, a, 0, 1], P[i, a, 0, 2]
        p10, p11, p12 = P[i, a, 1, 0], P[i, a, 1, 1], P[i, a, 1, 2]
        p20, p21, p22 = P[i, a, 2, 0], P[i, a, 2, 1], P[i, a, 2, 2]
        # A = F P
        a00 = p00 + f01 * p10 + f02 * p20
        a01 = p01 + f01 * p11 + f02 * p21
        a02 = p02 + f01 * p12 + f02 * p22
        a10 = p10 + f12 * p20
        a11 = p11 + f12 * p21
        a12 = p12 + f12 * p22
        # P = A Fᵀ + Q
        P[i, a, 0, 0] = (a00 + a01 * f01 + a02 * f02) + Q[0, 0]
        P[i, a, 0, 1] = (a01 + a02 * f12) + Q[0, 1]
        P[i, a, 0, 2] = a02 + Q[0, 2]
        P[i, a, 1, 0] = (a10 + a11 * f01 + a12 * f02) + Q[1, 0]
        P[i, a, 1, 1] = (a11 + a12 * f12) + Q[1, 1]
        P[i, a, 1, 2] = a12 + Q[1, 2]
        P[i, a, 2, 0] = (p20 + p21 * f01 + p22 * f02) + Q[2, 0]
        P[i, a, 2, 1] = (p21 + p22 * f12) + Q[2, 1]
        P[i, a, 2, 2] = p22 + Q[2, 2]


@njit(cache=True)
def _move(ids: IntArray, X: FloatArray, P: FloatArray, z: FloatArray, lwh: FloatArray,
          yaw: FloatArray, f: FloatArray, conf: BoolArray, last: IntArray, score: FloatArray,
          src: Int, dst: Int) -> None:
    # element by element: numba's slice assignment costs more than these few copies
    ids[dst] = ids[src]
    for a in range(2):
        for r in range(3):
            X[dst, a, r] = X[src, a, r]
            for c in range(3):
                P[dst, a, r, c] = P[src, a, r, c]
    z[dst] = z[src]
    for q in range(3):
        lwh[dst, q] = lwh[src, q]
    yaw[dst] = yaw[src]
    f[dst] = f[src]
    conf[dst] = conf[src]
    last[dst] = last[src]
    score[dst] = score[src]


@njit(cache=True)
def _snapshot(ids: IntArray, X: FloatArray, P: FloatArray, z: FloatArray, lwh: FloatArray,
              yaw: FloatArray, f: FloatArray, conf: BoolArray, score: FloatArray, n: Int,
              n_old: Int, ti: IntArray, di: IntArray, det_idx: IndexArray,
              det_matched: BoolArray, px: FloatArray, py: FloatArray, dxyz: FloatArray,
              report_det: bool, report_coasting: bool) -> Packed:
    """The Tracks arrays of this frame (after update and birth, before predict), packed in
    three blocks (robmot.types.PACKED_COLUMNS): floats (n, 20) xyz, xyz_pred, lwh, yaw,
    velocity, P_diag, certainty, score; ints (n, 2) ids, det_index; bools (n, 3) confirmed,
    matched, reported. Three arrays to box instead of thirteen: that is most of a light
    frame's cost through the ahead-of-time module."""
    det_index = _det_index(n, n_old, ti, di, det_idx, det_matched)
    F = np.empty((n, 20))
    I = np.empty((n, 2), np.int64)  # noqa: E741 - F, I, B: the float, int and bool blocks
    B = np.empty((n, 3), np.bool_)
    for i in range(n):
        matched = det_index[i] >= 0
        if report_det and matched and i < n_old:
            F[i, 0] = dxyz[det_index[i], 0]
            F[i, 1] = dxyz[det_index[i], 1]
            F[i, 2] = dxyz[det_index[i], 2]
        else:
            F[i, 0] = X[i, 0, 0]
            F[i, 1] = X[i, 1, 0]
            F[i, 2] = z[i]
        if i < n_old:
            F[i, 3] = px[i]
            F[i, 4] = py[i]
        else:
            F[i, 3] = F[i, 0]
            F[i, 4] = F[i, 1]
        F[i, 5] = F[i, 2]
        F[i, 6] = lwh[i, 0]
        F[i, 7] = lwh[i, 1]
        F[i, 8] = lwh[i, 2]
        F[i, 9] = yaw[i]
        F[i, 10] = X[i, 0, 1]
        F[i, 11] = X[i, 1, 1]
        for q in range(3):
            F[i, 12 + 2 * q] = P[i, 0, q, q]
            F[i, 13 + 2 * q] = P[i, 1, q, q]
        F[i, 18] = f[i]
        F[i, 19] = score[i] if matched else np.nan
        I[i, 0] = ids[i]
        I[i, 1] = det_index[i]
        B[i, 0] = conf[i]
        B[i, 1] = matched
        B[i, 2] = _is_reported(conf[i], matched, report_coasting)
    return F, I, B


# ---- the sequence --------------------------------------------------------------------------
@njit(cache=True)
def sequence_kernel(dxyz: FloatArray, dlwh: FloatArray, dyaw: FloatArray, dscore: FloatArray,
                    dnoise: FloatArray, bounds: IntArray, prm: FloatArray,
                    flags: IntArray) -> tuple[IntArray, FloatArray, BoolArray, int]:
    """Every frame of one sequence in one call, from a fresh tracker.

    Frame t's (world-frame) detections are rows bounds[t]:bounds[t+1] (of dnoise too, with
    the range D_t; else dnoise is empty). Each frame runs
    `_observe` and `_predict_cache` exactly as `step_kernel` does, and instead of the frame's
    Tracks arrays it appends one row per track detected this frame (per live track when
    coasting tracks are reported), in the order the Tracks arrays have them:
    rows_i (R,3) frame, track id, detection row (-1 when coasting);
    rows_f (R,8) x y z l w h yaw f (the state, or the detection's xyz with report_box=detection);
    rows_b (R,2) confirmed, matched.  Also returns the number of tracks started."""
    report_det, report_coasting = flags[3] != 0, flags[4] != 0
    range_noise = flags[8] != 0
    cap = 64                              # track capacity, doubled as needed
    ids = np.zeros(cap, np.int64)
    X = np.zeros((cap, 2, 3))
    P = np.zeros((cap, 2, 3, 3))
    z = np.zeros(cap)
    lwh = np.zeros((cap, 3))
    yaw = np.zeros(cap)
    f = np.zeros(cap)
    conf = np.zeros(cap, np.bool_)
    last = np.zeros(cap, np.int64)
    score = np.zeros(cap)
    meta = np.zeros(3, np.int64)
    R = max(64, dscore.shape[0])          # without coasting rows: at most one per detection
    rows_i = np.empty((R, 3), np.int64)
    rows_f = np.empty((R, 8))
    rows_b = np.empty((R, 2), np.bool_)
    r = 0
    for t in range(bounds.shape[0] - 1):
        a, b = bounds[t], bounds[t + 1]
        need = meta[0] + (b - a)
        if need > cap:
            ids, X, P, z = _grow(ids, need), _grow(X, need), _grow(P, need), _grow(z, need)
            lwh, yaw, f = _grow(lwh, need), _grow(yaw, need), _grow(f, need)
            conf, last, score = _grow(conf, need), _grow(last, need), _grow(score, need)
            cap = ids.shape[0]
        fxyz = dxyz[a:b]
        fnoise = dnoise[a:b] if range_noise else dnoise
        n_old, ti, di, det_idx, det_matched, px, py = _observe(
            ids, X, P, z, lwh, yaw, f, conf, last, score, meta,
            fxyz, dlwh[a:b], dyaw[a:b], dscore[a:b], fnoise, prm, flags)
        n = meta[0]
        det_index = _det_index(n, n_old, ti, di, det_idx, det_matched)
        if r + n > rows_i.shape[0]:
            rows_i, rows_f, rows_b = (_grow(rows_i, r + n), _grow(rows_f, r + n),
                                      _grow(rows_b, r + n))
        for i in range(n):
            j = det_index[i]
            if j < 0 and not report_coasting:
                continue
            rows_i[r, 0] = t
            rows_i[r, 1] = ids[i]
            rows_i[r, 2] = a + j if j >= 0 else -1
            if report_det and j >= 0 and i < n_old:
                rows_f[r, 0] = fxyz[j, 0]
                rows_f[r, 1] = fxyz[j, 1]
                rows_f[r, 2] = fxyz[j, 2]
            else:
                rows_f[r, 0] = X[i, 0, 0]
                rows_f[r, 1] = X[i, 1, 0]
                rows_f[r, 2] = z[i]
            for q in range(3):
                rows_f[r, 3 + q] = lwh[i, q]
            rows_f[r, 6] = yaw[i]
            rows_f[r, 7] = f[i]
            rows_b[r, 0] = conf[i]
            rows_b[r, 1] = j >= 0
            r += 1
        _predict_cache(ids, X, P, z, lwh, yaw, f, conf, last, score, meta, prm, flags)
    return rows_i[:r].copy(), rows_f[:r].copy(), rows_b[:r].copy(), meta[1]
