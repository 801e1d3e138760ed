"""The compiled kernels of the metrics: TrackEval's HOTA, CLEAR and Identity sequence loops, the
KITTI DontCare match of sim.metrics.tables, and the two pieces of numpy and scipy they depend on
to the last bit.

Each metric kernel is TrackEval 1.3.0's ``eval_sequence`` loop (trackeval/metrics/hota.py,
clear.py, identity.py), with TrackEval's names, over one sequence in flat form (struct of
arrays, sim.metrics.standard builds it):

    g_off, g_id   frame t's label ids (0..G-1) are g_id[g_off[t]:g_off[t+1]], in row order
    k_off, k_id   the same for the track ids (0..T-1)
    p_off, p_i, p_j, p_v, p_pair
                  frame t's non-zero similarities: row p_i, column p_j (frame-local), value
                  p_v, and the index of the (label id, track id) pair in pair_g, pair_t,
                  which are sorted by pair_g * T + pair_t (TrackEval's flat G x T index)

Frame t's similarity matrix is built dense from its pairs, as TrackEval receives it. The
results equal TrackEval's bit for bit, not only to rounding, because every float is computed
in TrackEval's order:
- the one reduction that numpy sums pairwise (``similarity.sum(1)`` over a row, ``np.sum`` of a
  G x T matrix) is summed by ``_pairwise_sum``, numpy's own algorithm (eight accumulators
  over blocks of at most 128, halves above), the other sums sequentially as numpy's loops do;
  a G x T sum reads only its non-zero entries (``_sparse_pairwise_sum``: zeros change no
  partial sum, all values are >= 0), so the metrics never hold a dense G x T matrix;
- every assignment is ``lsap``, a port of scipy's ``linear_sum_assignment``
  (scipy/optimize/rectangular_lsap/rectangular_lsap.cpp, Crouse's shortest augmenting path),
  so that ties are broken as scipy breaks them.
The kernels' own copy of the solver (robmot/_fast/assignment.py has another) is on purpose:
numba caches a kernel with the code of the functions it calls, and a change to a solver in
another file would leave this file's cache stale.

tests/sim/metrics/test_metrics_compiled.py compares every output with TrackEval itself, exactly.
"""
from __future__ import annotations

import numpy as np
from numba import njit

_EPS = np.finfo(float).eps     # TrackEval's np.finfo('float').eps
_PW_BLOCK = 128                # numpy's PW_BLOCKSIZE


# ------------------------------------------------------------------------- numpy's sums
@njit(cache=True)
def _pairwise_sum(a, lo, n):
    """numpy's pairwise sum of a[lo:lo + n] (numpy/_core/src/umath/loops_utils.h.src)."""
    flat = np.arange(lo, lo + n)
    if n <= _PW_BLOCK:
        return _block_sum(flat, a[lo:lo + n], 0, n, lo, n)
    return _sparse_pairwise_sum(flat, a[lo:lo + n], lo, n)


@njit(cache=True)
def _sparse_pairwise_sum(flat, val, lo, n):
    """numpy's pairwise sum of the length-n block at flat index lo of an array that is zero
    except at the sorted flat indices `flat` (values `val`, all >= 0; zeros change no partial
    sum). numpy halves a block of more than 128 (at a multiple of 8) and sums the halves; a
    block of 8 to 128 with eight interleaved accumulators, then its last n % 8 in order; a
    shorter one in order. The halving is walked with a stack, not recursion (numba cannot
    cache a recursive function)."""
    size = 130                          # 2 x the depth of the halving, which is < 64
    s_lo, s_n = np.empty(size, np.int64), np.empty(size, np.int64)
    s_k0, s_k1 = np.empty(size, np.int64), np.empty(size, np.int64)
    s_done = np.zeros(size, np.bool_)
    sums = np.empty(size)
    top, n_sums = 0, 0
    s_lo[0], s_n[0], s_k0[0], s_k1[0], s_done[0] = lo, n, 0, flat.size, False
    top = 1
    while top > 0:
        top -= 1
        b_lo, b_n, k0, k1 = s_lo[top], s_n[top], s_k0[top], s_k1[top]
        if s_done[top]:                                    # both halves summed: add them
            n_sums -= 1
            sums[n_sums - 1] = sums[n_sums - 1] + sums[n_sums]
        elif k0 == k1:
            sums[n_sums] = 0.0
            n_sums += 1
        elif b_n <= _PW_BLOCK:
            sums[n_sums] = _block_sum(flat, val, k0, k1, b_lo, b_n)
            n_sums += 1
        else:
            n2 = b_n // 2
            n2 -= n2 % 8
            km = _first_at_least(flat, k0, k1, b_lo + n2)
            s_done[top] = True                             # revisit after both halves
            top += 1
            s_lo[top], s_n[top], s_k0[top], s_k1[top] = b_lo + n2, b_n - n2, km, k1
            s_done[top] = False
            top += 1
            s_lo[top], s_n[top], s_k0[top], s_k1[top] = b_lo, n2, k0, km
            s_done[top] = False
            top += 1
    return sums[0]


@njit(cache=True)
def _first_at_least(a, lo, hi, x):
    """The first k in lo..hi with a[k] >= x (a sorted), hi if none."""
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def _block_sum(flat, val, k0, k1, lo, n):
    """One block of numpy's pairwise sum (n <= 128), from its non-zero entries k0..k1."""
    if n < 8:
        res = 0.0
        for k in range(k0, k1):
            res += val[k]
        return res
    r = np.zeros(8)
    body = lo + n - n % 8
    k = k0
    while k < k1 and flat[k] < body:
        r[(flat[k] - lo) % 8] += val[k]
        k += 1
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while k < k1:
        res += val[k]
        k += 1
    return res


# --------------------------------------------------------------------- scipy's assignment
@njit(cache=True)
def _augmenting_path(nc, cost, u, v, path, row4col, spc, i, SR, SC, remaining):
    """One shortest augmenting path from free row i (rectangular_lsap.cpp)."""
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
def lsap(cost):
    """scipy.optimize.linear_sum_assignment(cost) of a dense finite (nr, nc) matrix:
    (rows ascending, their columns), min(nr, nc) pairs, the same pairs as scipy's."""
    nr0, nc0 = cost.shape
    if nr0 == 0 or nc0 == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    transpose = nc0 < nr0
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
        u[cur] += min_val                          # update the dual variables
        for i in range(nr):
            if SR[i] and i != cur:
                u[i] += min_val - spc[col4row[i]]
        for j in range(nc):
            if SC[j]:
                v[j] -= min_val - spc[j]
        j = sink                                   # augment the previous solution
        while True:
            i = path[j]
            row4col[j] = i
            col4row[i], j = j, col4row[i]
            if i == cur:
                break
    if not transpose:
        return np.arange(nr), col4row
    col_of = np.full(nc, -1, np.int64)          # rows ascending, as scipy's argsort gives
    for i in range(nr):
        col_of[col4row[i]] = i
    rows, cols = np.empty(nr, np.int64), np.empty(nr, np.int64)
    m = 0
    for r in range(nc):
        if col_of[r] >= 0:
            rows[m], cols[m] = r, col_of[r]
            m += 1
    return rows, cols


# ------------------------------------------------------------- the centre similarity
@njit(cache=True)
def center_pairs(g_off, r_off, gx, gy, kx, ky, scale):
    """The non-zero centre similarities max(0, 1 - d / scale) of every frame's truth x reported
    boxes: (truth row, reported index, similarity), by truth row then reported index. d is
    computed as scipy's cKDTree computes it (the square root of dx² + dy², summed in that
    order), so the values are those of the KD-tree query they replace, to the bit."""
    n = 0
    for t in range(g_off.size - 1):
        for g in range(g_off[t], g_off[t + 1]):
            for k in range(r_off[t], r_off[t + 1]):
                dx, dy = gx[g] - kx[k], gy[g] - ky[k]
                if 1.0 - np.sqrt(dx * dx + dy * dy) / scale > 0:
                    n += 1
    pg, pk, pv = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n)
    n = 0
    for t in range(g_off.size - 1):
        for g in range(g_off[t], g_off[t + 1]):
            for k in range(r_off[t], r_off[t + 1]):
                dx, dy = gx[g] - kx[k], gy[g] - ky[k]
                v = 1.0 - np.sqrt(dx * dx + dy * dy) / scale
                if v > 0:
                    pg[n], pk[n], pv[n] = g, k, v
                    n += 1
    return pg, pk, pv


# -------------------------------------------------------------- the KITTI DontCare match
@njit(cache=True)
def dontcare_match(n_frames, g_off, r_off, pg, pk, pv, threshold):
    """sim.metrics.tables: per frame, the Hungarian match of the reported tracks to all truth
    boxes on the similarity, pairs below the threshold forbidden (TrackEval's KITTI
    preprocessing). pg, pk, pv: the non-zero similarities (global truth row, global reported
    index, value), sorted by truth row. Returns, per reported index, its truth row or -1."""
    gt_of = np.full(r_off[n_frames], -1, np.int64)
    p = 0
    for t in range(n_frames):
        ng, nr = g_off[t + 1] - g_off[t], r_off[t + 1] - r_off[t]
        q = p
        while q < pg.size and pg[q] < g_off[t + 1]:
            q += 1
        if ng == 0 or nr == 0:
            p = q
            continue
        s = np.zeros((ng, nr))
        for k in range(p, q):
            if pv[k] >= threshold - _EPS:          # s = where(sim < 0.5 - eps, 0, sim)
                s[pg[k] - g_off[t], pk[k] - r_off[t]] = pv[k]
        rows, cols = lsap(-s)
        for m in range(rows.size):
            if s[rows[m], cols[m]] > _EPS:
                gt_of[r_off[t] + cols[m]] = g_off[t] + rows[m]
        p = q
    return gt_of


# ------------------------------------------------------------------------- the metrics
@njit(cache=True)
def first_repeat(frame, ids, n_ids):
    """The first row (rows frame-ordered) whose id already appeared in its frame, -1 if none."""
    last = np.full(n_ids, -1, np.int64)
    for r in range(frame.size):
        if last[ids[r]] == frame[r]:
            return r
        last[ids[r]] = frame[r]
    return -1


@njit(cache=True)
def _frame_matrix(t, g_off, k_off, p_off, p_i, p_j, p_v):
    s = np.zeros((g_off[t + 1] - g_off[t], k_off[t + 1] - k_off[t]))
    for p in range(p_off[t], p_off[t + 1]):
        s[p_i[p], p_j[p]] = p_v[p]
    return s


@njit(cache=True)
def hota(g_off, g_id, k_off, k_id, p_off, p_i, p_j, p_v, p_pair, pair_g, pair_t, G, T,
         alpha_lo):
    """TrackEval HOTA.eval_sequence for a sequence with truth and tracks. alpha_lo[a] is
    array_labels[a] - eps. Returns HOTA_TP, HOTA_FN, HOTA_FP, the LocA sums (before dividing
    by HOTA_TP), AssA, AssRe, AssPr: one row per alpha."""
    n_t = g_off.size - 1
    n_pairs = pair_g.size
    A = alpha_lo.size
    potential_matches_count = np.zeros(n_pairs)
    gt_id_count = np.zeros(G)
    tracker_id_count = np.zeros(T)
    # 1. the global alignment score of every (label id, track id) pair
    for t in range(n_t):
        similarity = _frame_matrix(t, g_off, k_off, p_off, p_i, p_j, p_v)
        ng, nk = similarity.shape
        sum1 = np.empty(ng)                                # similarity.sum(1): pairwise
        for i in range(ng):
            sum1[i] = 0.0 + _pairwise_sum(similarity[i], 0, nk)
        sum0 = np.zeros(nk)                                # similarity.sum(0): row by row,
        if nk == 1:                                        # but one column is summed pairwise
            sum0[0] = 0.0 + _pairwise_sum(similarity[:, 0].copy(), 0, ng)
        else:
            for i in range(ng):
                for j in range(nk):
                    sum0[j] += similarity[i, j]
        for p in range(p_off[t], p_off[t + 1]):
            i, j = p_i[p], p_j[p]
            sim_iou_denom = sum0[j] + sum1[i] - similarity[i, j]
            if sim_iou_denom > 0 + _EPS:
                potential_matches_count[p_pair[p]] += similarity[i, j] / sim_iou_denom
        for r in range(g_off[t], g_off[t + 1]):
            gt_id_count[g_id[r]] += 1
        for r in range(k_off[t], k_off[t + 1]):
            tracker_id_count[k_id[r]] += 1
    global_alignment_score = np.empty(n_pairs)
    for q in range(n_pairs):
        global_alignment_score[q] = potential_matches_count[q] / (
            gt_id_count[pair_g[q]] + tracker_id_count[pair_t[q]] - potential_matches_count[q])

    # 2. per frame, the assignment on alignment x similarity, counted at every alpha
    tp, fn, fp, loca = np.zeros(A), np.zeros(A), np.zeros(A), np.zeros(A)
    matches_counts = np.zeros((A, n_pairs))
    for t in range(n_t):
        ng, nk = g_off[t + 1] - g_off[t], k_off[t + 1] - k_off[t]
        if ng == 0:
            fp += nk
            continue
        if nk == 0:
            fn += ng
            continue
        similarity = _frame_matrix(t, g_off, k_off, p_off, p_i, p_j, p_v)
        score_mat = np.zeros((ng, nk))
        pair_of = np.full((ng, nk), -1, np.int64)
        for p in range(p_off[t], p_off[t + 1]):
            score_mat[p_i[p], p_j[p]] = global_alignment_score[p_pair[p]] * p_v[p]
            pair_of[p_i[p], p_j[p]] = p_pair[p]
        match_rows, match_cols = lsap(-score_mat)
        for a in range(A):
            num_matches = 0
            loc = 0.0
            for m in range(match_rows.size):
                s = similarity[match_rows[m], match_cols[m]]
                if s >= alpha_lo[a]:
                    num_matches += 1
                    loc += s
                    matches_counts[a, pair_of[match_rows[m], match_cols[m]]] += 1
            tp[a] += num_matches
            fn[a] += ng - num_matches
            fp[a] += nk - num_matches
            if num_matches > 0:
                loca[a] += loc

    # 3. association scores: sums over the G x T matrix, in numpy's order
    ass_a, ass_re, ass_pr = np.zeros(A), np.zeros(A), np.zeros(A)
    flat = np.empty(n_pairs, np.int64)
    va, vr, vp = np.empty(n_pairs), np.empty(n_pairs), np.empty(n_pairs)
    for a in range(A):
        n = 0                                   # the matched pairs, by flat index
        for q in range(n_pairs):
            mc = matches_counts[a, q]
            if mc == 0:
                continue
            gc, tc = gt_id_count[pair_g[q]], tracker_id_count[pair_t[q]]
            flat[n] = pair_g[q] * T + pair_t[q]
            va[n] = mc * (mc / max(1, gc + tc - mc))
            vr[n] = mc * (mc / max(1, gc))
            vp[n] = mc * (mc / max(1, tc))
            n += 1
        f = flat[:n]
        ass_a[a] = (0.0 + _sparse_pairwise_sum(f, va[:n], 0, G * T)) / max(1, tp[a])
        ass_re[a] = (0.0 + _sparse_pairwise_sum(f, vr[:n], 0, G * T)) / max(1, tp[a])
        ass_pr[a] = (0.0 + _sparse_pairwise_sum(f, vp[:n], 0, G * T)) / max(1, tp[a])
    return tp, fn, fp, loca, ass_a, ass_re, ass_pr


@njit(cache=True)
def clear(g_off, g_id, k_off, k_id, p_off, p_i, p_j, p_v, G, threshold):
    """TrackEval CLEAR.eval_sequence for a sequence with truth and tracks. Returns the counts
    (CLR_TP, CLR_FN, CLR_FP, IDSW, MT, PT, ML, Frag), MOTP_sum and whether any pair matched
    (TrackEval's MOTP_sum stays the integer 0 otherwise)."""
    n_t = g_off.size - 1
    gt_id_count = np.zeros(G)
    gt_matched_count = np.zeros(G)
    gt_frag_count = np.zeros(G)
    prev_tracker_id = np.full(G, -1, np.int64)             # -1: TrackEval's NaN
    prev_timestep_tracker_id = np.full(G, -1, np.int64)
    tp = fn = fp = idsw = 0
    motp_sum = 0.0
    any_match = False
    for t in range(n_t):
        ng, nk = g_off[t + 1] - g_off[t], k_off[t + 1] - k_off[t]
        gt_ids_t = g_id[g_off[t]:g_off[t + 1]]
        tracker_ids_t = k_id[k_off[t]:k_off[t + 1]]
        if ng == 0:
            fp += nk
            continue
        if nk == 0:
            fn += ng
            for g in gt_ids_t:
                gt_id_count[g] += 1
            continue
        similarity = _frame_matrix(t, g_off, k_off, p_off, p_i, p_j, p_v)
        score_mat = np.empty((ng, nk))
        for i in range(ng):
            for j in range(nk):
                if similarity[i, j] < threshold - _EPS:
                    score_mat[i, j] = 0.0
                elif tracker_ids_t[j] == prev_timestep_tracker_id[gt_ids_t[i]]:
                    score_mat[i, j] = 1000 + similarity[i, j]
                else:
                    score_mat[i, j] = 0 + similarity[i, j]
        match_rows, match_cols = lsap(-score_mat)
        for g in gt_ids_t:
            gt_id_count[g] += 1
        num_matches = 0
        motp = 0.0
        matched_gt = np.empty(match_rows.size, np.int64)
        matched_tr = np.empty(match_rows.size, np.int64)
        for m in range(match_rows.size):
            r, c = match_rows[m], match_cols[m]
            if not score_mat[r, c] > 0 + _EPS:
                continue
            g, k = gt_ids_t[r], tracker_ids_t[c]
            if prev_tracker_id[g] != -1 and k != prev_tracker_id[g]:
                idsw += 1
            gt_matched_count[g] += 1
            motp += similarity[r, c]
            matched_gt[num_matches] = g
            matched_tr[num_matches] = k
            num_matches += 1
        for m in range(num_matches):                       # not previously tracked, now is
            if prev_timestep_tracker_id[matched_gt[m]] == -1:
                gt_frag_count[matched_gt[m]] += 1
        prev_timestep_tracker_id[:] = -1
        for m in range(num_matches):
            prev_tracker_id[matched_gt[m]] = matched_tr[m]
            prev_timestep_tracker_id[matched_gt[m]] = matched_tr[m]
        tp += num_matches
        fn += ng - num_matches
        fp += nk - num_matches
        if num_matches > 0:
            motp_sum += motp
            any_match = True
    mt = pt = 0
    for g in range(G):
        if gt_id_count[g] > 0:
            tracked_ratio = gt_matched_count[g] / gt_id_count[g]
            mt += tracked_ratio > 0.8
            pt += tracked_ratio >= 0.2
    pt -= mt
    frag = 0
    for g in range(G):
        if gt_frag_count[g] > 0:
            frag += int(gt_frag_count[g]) - 1
    counts = np.array([tp, fn, fp, idsw, mt, pt, G - mt - pt, frag], np.int64)
    return counts, motp_sum, any_match


@njit(cache=True)
def identity_tp(g_off, g_id, k_off, k_id, p_off, p_v, p_pair, pair_g, pair_t, G, T,
                threshold):
    """IDTP of a sequence: the maximum-weight matching of label ids to track ids, the weight
    of a pair the frames in which it matches (similarity >= threshold), solved one connected
    component at a time (sim.metrics.identity explains why that is TrackEval's optimum)."""
    w = np.zeros(pair_g.size)
    for t in range(g_off.size - 1):
        for p in range(p_off[t], p_off[t + 1]):
            if p_v[p] >= threshold:
                w[p_pair[p]] += 1
    parent = np.arange(G + T)                              # label ids 0..G-1, tracks G..
    for q in range(w.size):
        if w[q] > 0:
            a, b = _find(parent, pair_g[q]), _find(parent, G + pair_t[q])
            if a != b:
                parent[max(a, b)] = min(a, b)
    # the pairs of each component together (a counting sort by the component's root)
    start = np.zeros(G + T + 1, np.int64)
    for q in range(w.size):
        if w[q] > 0:
            start[_find(parent, pair_g[q]) + 1] += 1
    for r in range(G + T):
        start[r + 1] += start[r]
    fill = start[:-1].copy()
    members = np.empty(start[G + T], np.int64)
    for q in range(w.size):
        if w[q] > 0:
            r = _find(parent, pair_g[q])
            members[fill[r]] = q
            fill[r] += 1
    idtp = 0.0
    row = np.full(G, -1, np.int64)
    col = np.full(T, -1, np.int64)
    for r in range(G + T):
        a, b = start[r], start[r + 1]
        if b - a == 1:                                     # one pair: it is the matching
            idtp += w[members[a]]
        elif b - a > 1:
            nr = nc = 0
            for n in range(a, b):
                q = members[n]
                if row[pair_g[q]] < 0:
                    row[pair_g[q]] = nr
                    nr += 1
                if col[pair_t[q]] < 0:
                    col[pair_t[q]] = nc
                    nc += 1
            block = np.zeros((nr, nc))
            for n in range(a, b):
                q = members[n]
                block[row[pair_g[q]], col[pair_t[q]]] = w[q]
            ri, ci = lsap(-block)
            for m in range(ri.size):
                idtp += block[ri[m], ci[m]]
            for n in range(a, b):
                q = members[n]
                row[pair_g[q]] = -1
                col[pair_t[q]] = -1
    return int(round(idtp))


@njit(cache=True)
def _find(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a
