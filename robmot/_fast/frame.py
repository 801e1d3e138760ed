"""The frame kernel of the compiled backend: A–E for one frame, on the capacity arrays.

Two entry points: `step_kernel` (one frame, for Tracker.step) and `sequence_kernel` (a whole
sequence from a fresh tracker, for robmot.track_sequence); both run the frame as `_observe`
(A gate, B associate, C update, D validity, and birth) then `_predict_cache` (C predict,
E cache). Track state lives in preallocated capacity arrays that grow by doubling, in the
same order as the numpy backend (survivors in order, births appended in detection order).

Inside, the kernels pass two named records (robmot/params.py): the track state `State` (ten
arrays) with its counters `meta` (indexed by LIVE, NEXT_ID, FRAME), and the parameters
`Params`. The entry points take them flattened to positional arguments, the state's ten
arrays and `prm`, `flags` (robmot.params.flatten; `unflatten` here), which is what
robmot/_aot.py compiles ahead of time with explicit signatures.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from robmot import cache, validity
from robmot._fast.assignment import _greedy, _hungarian
from robmot._fast.gate import _gate
from robmot._fast.kalman import _kf_predict, _kf_update
from robmot._fast.pairs import _BRUTE_MAX_PAIRS, _MARGIN, _build_grid, _grow, _pairs
from robmot.params import FRAME, LIVE, NEXT_ID, OUT, Params, State

if TYPE_CHECKING:
    from typing import Any, TypeAlias

    from robmot._typing import BoolArray, FloatArray, IndexArray, IntArray

    # a count or an index: numba makes both an int64; to numpy's typing an element of an
    # index array is a numpy integer
    Int: TypeAlias = int | np.integer[Any]
    # `_observe`: n_old, ti, di, det_idx, det_matched, px, py
    Observed: TypeAlias = tuple[int, IntArray, IntArray, IndexArray, BoolArray, FloatArray,
                                FloatArray]

# the stage modules' rules, compiled for one track at a time (their sources are part of the
# ahead-of-time module's key, robmot/_kernels.py)
_effective_score = njit(cache=True)(validity.effective_score)
_certainty_increment = njit(cache=True)(validity.certainty_increment)
_is_reported = njit(cache=True)(validity.is_reported)
_uncertain = njit(cache=True)(cache.uncertain)


# ---- the entry points' flat arguments --------------------------------------------------------
@njit(cache=True)
def unflatten(prm: FloatArray, flags: IntArray) -> Params:
    """The Params record of robmot.params.flatten's (prm, flags), field by field."""
    return Params(prm[0], prm[1], prm[2], prm[3], prm[4], prm[5], prm[6], prm[7], prm[8],
                  prm[9], prm[10], prm[11], prm[12:21].reshape(3, 3),
                  prm[21:30].reshape(3, 3), flags[0] != 0, flags[1] != 0,
                  flags[2] != 0, flags[3] != 0, flags[4] != 0, flags[5], flags[6] != 0,
                  flags[7] != 0, flags[8] != 0)


# ---- the frame -----------------------------------------------------------------------------
@njit(cache=True)
def step_kernel(ids: IntArray, X: FloatArray, P: FloatArray, z: FloatArray, lwh: FloatArray,
                yaw: FloatArray, f: FloatArray, conf: BoolArray, last: IntArray, score: FloatArray,
                meta: IntArray, dxyz: FloatArray, dlwh: FloatArray, dyaw: FloatArray,
                dscore: FloatArray, dnoise: FloatArray, prm: FloatArray, flags: IntArray,
                outF: FloatArray, outI: IntArray, outB: BoolArray) -> int:
    """One frame: A-D, the frame's Tracks arrays (`_snapshot`), then C. predict and E. cache.

    The state's ten arrays (robmot.params.State, in its order) with room for meta[LIVE] +
    len(dscore) tracks, its counters meta, the frame's world-frame detections (dyaw in any
    range: wrapped here as robmot.projection.wrap_angle does; dnoise (M,2): each one's
    R + D_t(r) with range_noise, else empty), robmot.params.flatten's prm, flags, and the
    three blocks the frame's Tracks arrays are written to (robmot.types.PACKED_COLUMNS): rows
    meta[OUT] onwards, with room for meta[LIVE] + len(dscore) of them. Returns the number of
    rows written (the tracks after update and birth) and advances meta[OUT] past them.

    The blocks come in from the caller, who hands the same ones to successive frames, and
    only a count goes out: an array made here and returned costs ~4 µs to box through the
    ahead-of-time module (numba.pycc), most of a light frame's time, and one allocated per
    frame by the caller ~0.3 µs; unboxing one passed in costs ~0.1 µs."""
    s = State(ids, X, P, z, lwh, yaw, f, conf, last, score)
    p = unflatten(prm, flags)
    n_old, ti, di, det_idx, det_matched, px, py = _observe(
        s, meta, dxyz, dlwh, _wrapped(dyaw), dscore, dnoise, p)
    n, r0 = meta[LIVE], meta[OUT]
    _snapshot(s, n, n_old, ti, di, det_idx, det_matched, px, py, dxyz,
              p.report_detection, p.report_coasting, outF[r0:], outI[r0:], outB[r0:])
    meta[OUT] = r0 + n
    _predict_cache(s, meta, p)
    return int(n)


@njit(cache=True)
def _wrapped(yaw: FloatArray) -> FloatArray:
    """robmot.projection.wrap_angle, compiled: the headings themselves when every one is in
    (−π, π] already, else all of them wrapped (the same operations in the same order, so the
    same bits)."""
    inside = True
    for j in range(yaw.shape[0]):
        if not (yaw[j] > -np.pi and yaw[j] <= np.pi):
            inside = False
            break
    if inside:
        return yaw
    out = np.empty_like(yaw)
    for j in range(yaw.shape[0]):
        w = yaw[j] - 2.0 * np.pi * np.floor((yaw[j] + np.pi) / (2.0 * np.pi))
        out[j] = np.pi if w == -np.pi else w
    return out


@njit(cache=True)
def _observe(s: State, meta: IntArray, dxyz: FloatArray, dlwh: FloatArray, dyaw: FloatArray,
             dscore: FloatArray, dnoise: FloatArray, p: Params) -> Observed:
    """A. gate, B. associate, C. update, D. validity and birth for frame meta[FRAME]; the state
    arrays need room for meta[LIVE] + len(dscore) tracks. Sets meta[LIVE] to the tracks after
    birth and returns (n_old, ti, di, det_idx, det_matched, px, py): the matched (track,
    detection) pairs, the gated detections, which of them matched, and the priors x_{t|t-1}."""
    ids, X, P, z, lwh, yaw, f, conf, last, score = s
    n, t = meta[LIVE], meta[FRAME]
    sigma, a_legit, code_score, floor_s = p.sigma, p.alpha_legit, p.code_score, p.score_floor
    strict = p.code_bounds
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
    if p.use_validity:
        _gate(keep, dscore, dx, dy, px, py, conf[:n], p.alpha_conf, p.alpha_nconf, sigma, grid,
              use_grid, strict)
    else:
        for j in range(M):
            keep[j] = dscore[j] >= p.baseline_score_threshold
    det_idx = np.flatnonzero(keep)

    # B. associate
    pd, pt, pr = _pairs(det_idx, dx, dy, px, py, sigma, grid, use_grid, strict)
    if p.greedy:
        di, ti = _greedy(pd, pt, pr, M, n)
    else:
        di, ti = _hungarian(pd, pt, pr, M, n, sigma, p.max_matches)

    # C. update the matched tracks;  D. validity
    for k in range(ti.shape[0]):
        i, j = ti[k], di[k]
        if p.range_noise:
            _kf_update(X, P, i, dx[j], dy[j], dnoise[j, 0], dnoise[j, 1])
        else:
            _kf_update(X, P, i, dx[j], dy[j], p.noise_x, p.noise_y)
        if p.use_validity:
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
                    P[n, a, r, q] = 0.0
            P[n, a, 0, 0] = p.p0_pos
            P[n, a, 1, 1] = p.p0_vel
            P[n, a, 2, 2] = p.p0_acc
        X[n, 0, 0] = dx[j]
        X[n, 1, 0] = dy[j]
        if p.use_validity:
            f[n] = _effective_score(dscore[j], code_score, floor_s)
            conf[n] = f[n] > a_legit
        else:
            f[n] = 0.0
            conf[n] = True
        ids[n] = meta[NEXT_ID]
        meta[NEXT_ID] += 1
        _take_box(n, j, t, last, z, lwh, yaw, score, dxyz, dlwh, dyaw, dscore)
        n += 1
    meta[LIVE] = n
    return n_old, ti, di, det_idx, det_matched, px, py


@njit(cache=True)
def _take_box(i: Int, j: Int, t: Int, last: IntArray, z: FloatArray, lwh: FloatArray,
              yaw: FloatArray, score: FloatArray, dxyz: FloatArray, dlwh: FloatArray,
              dyaw: FloatArray, dscore: FloatArray) -> None:
    """Track i was associated with (or born from) detection j at frame t: z, size, yaw and
    score are the detection's (not filtered). (The per-track helpers take the arrays they
    write, not the State: a record's arrays taken out of it in a call per track cost their
    reference counts each time.)"""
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
def _predict_cache(s: State, meta: IntArray, p: Params) -> None:
    """C. predict every track to t+1;  E. cache: drop on P_{t+1|t} (or on age, baseline)."""
    ids, X, P, z, lwh, yaw, f, conf, last, score = s
    n, t = meta[LIVE], meta[FRAME]
    F, Q = p.F, p.Q
    use_validity, limit, max_age = p.use_validity, p.certainty_limit, p.baseline_max_age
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
    meta[LIVE] = keep_n
    meta[FRAME] = t + 1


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
def _snapshot(s: State, n: Int, n_old: Int, ti: IntArray, di: IntArray, det_idx: IndexArray,
              det_matched: BoolArray, px: FloatArray, py: FloatArray, dxyz: FloatArray,
              report_det: bool, report_coasting: bool, F: FloatArray, I: IntArray,  # noqa: E741
              B: BoolArray) -> None:
    """The Tracks arrays of this frame (after update and birth, before predict), packed in
    the first n rows of three blocks (robmot.types.PACKED_COLUMNS): floats (·, 20) xyz,
    xyz_pred, lwh, yaw, velocity, P_diag, certainty, score; ints (·, 2) ids, det_index; bools
    (·, 3) confirmed, matched, reported."""
    ids, X, P, z, lwh, yaw, f, conf, score = s.ids, s.x, s.P, s.z, s.lwh, s.yaw, \
        s.certainty, s.confirmed, s.score
    det_index = _det_index(n, n_old, ti, di, det_idx, det_matched)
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
    rows_f (R,8) x y z l w h yaw certainty (the state, or the detection's xyz with
    report_box=detection);
    rows_b (R,2) confirmed, matched.  Also returns the number of tracks started. prm, flags:
    robmot.params.flatten's."""
    p = unflatten(prm, flags)
    cap = 64                              # track capacity, doubled as needed
    s = State(np.zeros(cap, np.int64), np.zeros((cap, 2, 3)), np.zeros((cap, 2, 3, 3)),
              np.zeros(cap), np.zeros((cap, 3)), np.zeros(cap), np.zeros(cap),
              np.zeros(cap, np.bool_), np.zeros(cap, np.int64), np.zeros(cap))
    meta = np.zeros(3, np.int64)
    R = max(64, dscore.shape[0])          # without coasting rows: at most one per detection
    rows_i = np.empty((R, 3), np.int64)
    rows_f = np.empty((R, 8))
    rows_b = np.empty((R, 2), np.bool_)
    r = 0
    for t in range(bounds.shape[0] - 1):
        a, b = bounds[t], bounds[t + 1]
        need = meta[LIVE] + (b - a)
        if need > cap:
            s = State(_grow(s.ids, need), _grow(s.x, need), _grow(s.P, need), _grow(s.z, need),
                      _grow(s.lwh, need), _grow(s.yaw, need), _grow(s.certainty, need),
                      _grow(s.confirmed, need), _grow(s.last, need), _grow(s.score, need))
            cap = s.ids.shape[0]
        fxyz = dxyz[a:b]
        fnoise = dnoise[a:b] if p.range_noise else dnoise
        n_old, ti, di, det_idx, det_matched, px, py = _observe(
            s, meta, fxyz, dlwh[a:b], dyaw[a:b], dscore[a:b], fnoise, p)
        n = meta[LIVE]
        det_index = _det_index(n, n_old, ti, di, det_idx, det_matched)
        if r + n > rows_i.shape[0]:
            rows_i, rows_f, rows_b = (_grow(rows_i, r + n), _grow(rows_f, r + n),
                                      _grow(rows_b, r + n))
        ids, X, z, lwh, yaw, f, conf = s.ids, s.x, s.z, s.lwh, s.yaw, s.certainty, s.confirmed
        for i in range(n):
            j = det_index[i]
            if j < 0 and not p.report_coasting:
                continue
            rows_i[r, 0] = t
            rows_i[r, 1] = ids[i]
            rows_i[r, 2] = a + j if j >= 0 else -1
            if p.report_detection and j >= 0 and i < n_old:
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
        _predict_cache(s, meta, p)
    return rows_i[:r].copy(), rows_f[:r].copy(), rows_b[:r].copy(), meta[NEXT_ID]
