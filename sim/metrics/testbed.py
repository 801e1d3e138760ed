"""Metrics only a simulator can compute, because they need the truth behind every detection.

Definitions (all on the flat tables of sim.metrics.tables):

- Association. A track row is associated with vehicle v when it was updated this frame with a
  detection whose ``truth_id`` is v (true or duplicate origin). This is provenance, not
  geometry: it says which vehicle the tracker was actually following.
- Hidden. Vehicle v is hidden at frame t when it is in the truth but no detection of that frame
  came from it (occluded, out of view or missed), after it had been detected at least once.
  A maximal run of hidden frames is an episode; it ends with a reappearance if v is detected
  again.
- Drift. The track following v is the one associated with v at its latest associated frame
  at or before the last frame v was seen (ties: a reported track, then the one associated with v
  most often). For each hidden frame where that track is alive and coasting (``matched`` False,
  reported or not, since a coasting confirmed track is what a planner would use), drift is the
  BEV distance between its prior ``xyz_pred`` and v's true centre. Drift at reappearance is the
  same distance at the reappearance frame (the prior, before the update). Frames where the
  track was updated by some other detection (hijacked) are not drift samples. Drift is
  conditional on the track being alive: a tracker that drops coasting tracks early has fewer,
  smaller samples; ``drift_coverage`` (samples / hidden frames) says how many frames it covers.
- Re-identification. For episodes of at least ``REID_MIN_FRAMES`` frames that end with a
  reappearance and before which v had been reported: same id if the first reported track
  associated with v at or after the reappearance has the id of the last reported track
  associated with v before the episode.
- Ghosts. A ghost track is a track whose associated detections were mostly (> 1/2) ghost or
  clutter; ghost tracks confirmed counts those that were ever confirmed. Ghost frames reported
  counts reported rows matched (spatially) to no truth box, not even DontCare, whose latest
  associated detection was ghost or clutter.
- Legitimate vehicles never confirmed: vehicles with at least one detection that were never
  associated with a confirmed track. Confirmation latency: frames from a vehicle's first
  detection to the first frame a reported track is associated with it; mean over vehicles
  ever reported.
- Range bins: drift by v's distance at the hidden frame, re-id at the reappearance frame,
  ghosts by the track's own distance (at its first confirmed row for ghost tracks), never-
  confirmed and latency by v's distance at its first detection.

``raw_counts`` returns sums and counts per group (all, and each bin) so that sequences can
be combined by adding counts first; ``summary`` derives the reported values.
"""
from __future__ import annotations

import numpy as np

from sim.base.frames import ORIGIN_CLUTTER, ORIGIN_GHOST
from sim.metrics.tables import RANGE_BINS, EvalTables

REID_MIN_FRAMES = 10       # an occlusion episode counts for re-id from this length  [frames]
GHOST_MAJORITY = 0.5       # a track is a ghost track above this share of ghost/clutter dets
GROUPS = ("all",) + RANGE_BINS
_SUM_KEYS = ("drift_sum_m", "drift_n", "reappear_sum_m", "reappear_n", "hidden_frames",
             "reid_episodes", "reid_same", "n_occlusion_episodes", "ghost_tracks_confirmed",
             "ghost_frames_reported", "legit_vehicles", "legit_never_confirmed",
             "latency_sum_frames", "latency_n")
_MAX_KEYS = ("drift_max_m",)
_FLOAT_SUMS = ("drift_sum_m", "reappear_sum_m")       # every other sum is an integer count


def raw_counts(tb: EvalTables) -> dict[str, dict]:
    """{group: {count key: value}} for group in ("all", "0-30", "30-50", "50-inf")."""
    acc = _Acc()
    _hidden_episodes(tb, acc)
    _ghosts(tb, acc)
    _confirmation(tb, acc)
    return acc.out


class _Acc:
    """Adds per-sample values into the "all" group and the sample's range bin."""

    def __init__(self):
        self.out = {g: {k: 0 for k in _SUM_KEYS} | {k: None for k in _MAX_KEYS} for g in GROUPS}

    def add(self, key, values, bins):
        values, bins = np.asarray(values, float), np.asarray(bins)
        self._put("all", key, values)
        for b, name in enumerate(RANGE_BINS):
            self._put(name, key, values[bins == b])

    def _put(self, group, key, v):
        d = self.out[group]
        if key in _MAX_KEYS:
            if v.size:
                d[key] = max(float(v.max()), d[key] if d[key] is not None else -np.inf)
        elif key in _FLOAT_SUMS:
            d[key] += float(v.sum())
        else:
            d[key] += int(round(v.sum()))


def _dense(values: np.ndarray, universe: np.ndarray) -> np.ndarray:
    """Index of each value in the sorted unique `universe`, -1 when absent."""
    if universe.size == 0:
        return np.full(values.shape, -1, np.int64)
    i = np.clip(np.searchsorted(universe, values), 0, universe.size - 1)
    return np.where(universe[i] == values, i, -1)


def _lookup(keys_sorted: np.ndarray, order: np.ndarray, query: np.ndarray) -> np.ndarray:
    """Row index for each query key in a table sorted by key, -1 when absent."""
    if keys_sorted.size == 0:
        return np.full(query.shape, -1, np.int64)
    i = np.clip(np.searchsorted(keys_sorted, query), 0, keys_sorted.size - 1)
    return np.where(keys_sorted[i] == query, order[i], -1)


def _best_assoc(tb: EvalTables, vids: np.ndarray, reported_only: bool):
    """One track per (vehicle, frame) among the associated rows, sorted by (vehicle, frame).

    Returns (vehicle index, frame, track row) arrays. Ties: reported first, then the track
    associated with that vehicle most often, then the lower id."""
    v = _dense(tb.k_vid, vids)
    rows = np.nonzero((v >= 0) & (tb.k_reported if reported_only else True))[0]
    if rows.size == 0:
        z = np.zeros(0, np.int64)
        return z, z, z
    pair = tb.k_id[rows] * (vids.size + 1) + v[rows]
    _, inv, cnt = np.unique(pair, return_inverse=True, return_counts=True)
    order = np.lexsort((tb.k_id[rows], -cnt[inv], ~tb.k_reported[rows], tb.k_frame[rows], v[rows]))
    rows = rows[order]
    vv, ff = v[rows], tb.k_frame[rows]
    first = np.ones(rows.size, bool)
    first[1:] = (vv[1:] != vv[:-1]) | (ff[1:] != ff[:-1])
    return vv[first], ff[first], rows[first]


def _hidden_episodes(tb: EvalTables, acc: _Acc) -> None:
    vids = np.unique(tb.g_id)
    o = np.lexsort((tb.g_frame, tb.g_id))                 # truth rows by (vehicle, frame)
    gid, det, fr = tb.g_id[o], tb.g_detected[o], tb.g_frame[o]
    n = o.size
    if n == 0:
        return
    new_v = np.ones(n, bool)
    new_v[1:] = gid[1:] != gid[:-1]
    grp = np.cumsum(new_v) - 1
    cs = np.cumsum(det)
    seen = (cs - (cs - det)[np.nonzero(new_v)[0]][grp]) > 0   # detected at or before this row
    hidden = ~det & seen
    start = hidden & (new_v | ~np.concatenate([[False], hidden[:-1]]))
    s_idx = np.nonzero(start)[0]
    if s_idx.size == 0:
        return
    ep = np.cumsum(start) - 1                              # episode index of each hidden row
    h_idx = np.nonzero(hidden)[0]
    e_idx = s_idx + np.bincount(ep[h_idx], minlength=s_idx.size) - 1
    length = e_idx - s_idx + 1
    nxt = np.minimum(e_idx + 1, n - 1)
    reappears = (e_idx + 1 < n) & (gid[nxt] == gid[e_idx]) & det[nxt]
    v_ep = _dense(gid[s_idx], vids)
    t0 = fr[s_idx - 1]                                     # last frame seen (same vehicle: seen)
    t1 = fr[nxt]

    follow = _following_track(tb, vids, v_ep, t0)
    _drift(tb, acc, o, h_idx, ep, follow, s_idx, e_idx, nxt, reappears)
    _reid(tb, acc, vids, o, v_ep, t0, t1, nxt, length, reappears)


def _following_track(tb, vids, v_ep, t0) -> np.ndarray:
    """Track id following each episode's vehicle at or before t0, -1 when none."""
    bv, bf, brow = _best_assoc(tb, vids, reported_only=False)
    return _last_at_or_before(bv, bf, tb.k_id[brow], v_ep, t0)


def _last_at_or_before(bv, bf, bval, v, t) -> np.ndarray:
    if bv.size == 0:
        return np.full(v.shape, -1, np.int64)
    F = int(max(bf.max(), t.max())) + 2
    key = bv * F + bf
    i = np.searchsorted(key, v * F + t, side="right") - 1
    ok = (i >= 0) & (bv[np.maximum(i, 0)] == v)
    return np.where(ok, bval[np.maximum(i, 0)], -1)


def _first_at_or_after(bv, bf, bval, v, t) -> np.ndarray:
    if bv.size == 0:
        return np.full(v.shape, -1, np.int64)
    F = int(max(bf.max(), t.max())) + 2
    key = bv * F + bf
    i = np.searchsorted(key, v * F + t, side="left")
    ic = np.minimum(i, key.size - 1)
    ok = (i < key.size) & (bv[ic] == v)
    return np.where(ok, bval[ic], -1)


def _track_rows(tb, frames, tids) -> np.ndarray:
    """Row of track `tid` at `frame`, -1 when the track is not alive then."""
    ids = np.unique(tb.k_id)
    W = ids.size + 1
    key = tb.k_frame * W + _dense(tb.k_id, ids)
    order = np.argsort(key, kind="stable")
    q = np.where(tids >= 0, frames * W + _dense(tids, ids), -1)
    r = _lookup(key[order], order, q)
    return np.where(tids >= 0, r, -1)


def _drift(tb, acc, o, h_idx, ep, follow, s_idx, e_idx, nxt, reappears) -> None:
    tid_h = follow[ep[h_idx]]
    g_rows = o[h_idx]
    acc.add("hidden_frames", np.ones(h_idx.size), tb.g_bin[g_rows])
    rows = _track_rows(tb, tb.g_frame[g_rows], tid_h)
    ok = rows >= 0
    ok[ok] = ~tb.k_matched[rows[ok]]
    err = np.linalg.norm(tb.k_pred[rows[ok]] - tb.g_xy[g_rows[ok]], axis=1)
    bins = tb.g_bin[g_rows[ok]]
    acc.add("drift_sum_m", err, bins)
    acc.add("drift_n", np.ones(err.size), bins)
    acc.add("drift_max_m", err, bins)

    g1 = o[nxt]
    r1 = _track_rows(tb, tb.g_frame[g1], np.where(reappears, follow, -1))
    ok1 = r1 >= 0
    err1 = np.linalg.norm(tb.k_pred[r1[ok1]] - tb.g_xy[g1[ok1]], axis=1)
    acc.add("reappear_sum_m", err1, tb.g_bin[g1[ok1]])
    acc.add("reappear_n", np.ones(err1.size), tb.g_bin[g1[ok1]])


def _reid(tb, acc, vids, o, v_ep, t0, t1, nxt, length, reappears) -> None:
    long_ep = reappears & (length >= REID_MIN_FRAMES)
    bv, bf, brow = _best_assoc(tb, vids, reported_only=True)
    before = _last_at_or_before(bv, bf, tb.k_id[brow], v_ep, t0)
    after = _first_at_or_after(bv, bf, tb.k_id[brow], v_ep, t1)
    bins = tb.g_bin[o[nxt]]
    acc.add("n_occlusion_episodes", long_ep, bins)
    eligible = long_ep & (before >= 0)
    acc.add("reid_episodes", eligible, bins)
    acc.add("reid_same", eligible & (after == before), bins)


def _ghosts(tb: EvalTables, acc: _Acc) -> None:
    if tb.k_id.size == 0:
        return
    ids, tix = np.unique(tb.k_id, return_inverse=True)
    ghostly = (tb.k_origin == ORIGIN_GHOST) | (tb.k_origin == ORIGIN_CLUTTER)
    n_m = np.bincount(tix, weights=tb.k_matched, minlength=ids.size)
    n_g = np.bincount(tix, weights=tb.k_matched & ghostly, minlength=ids.size)
    conf_rows = np.nonzero(tb.k_confirmed)[0]
    t_conf, first_conf = np.unique(tix[conf_rows], return_index=True)
    is_ghost = n_g[t_conf] > GHOST_MAJORITY * np.maximum(n_m[t_conf], 1)
    acc.add("ghost_tracks_confirmed", is_ghost, tb.k_bin[conf_rows[first_conf]])

    # latest associated detection's origin, carried forward along each track
    o = np.lexsort((tb.k_frame, tix))
    start = np.ones(o.size, bool)
    start[1:] = tix[o][1:] != tix[o][:-1]
    m = tb.k_matched[o]
    src = np.maximum.accumulate(np.where(m | start, np.arange(o.size), 0))
    last_ghostly = np.zeros(tb.k_id.size, bool)
    last_ghostly[o] = ghostly[o][src] & m[src]
    frames = tb.k_reported & (tb.k_gt < 0) & last_ghostly
    acc.add("ghost_frames_reported", frames, tb.k_bin)


def _confirmation(tb: EvalTables, acc: _Acc) -> None:
    det_rows = np.nonzero(tb.g_detected)[0]
    vids, first = np.unique(tb.g_id[det_rows], return_index=True)   # rows are frame-ordered
    if vids.size == 0:
        return
    first_rows = det_rows[first]
    bins = tb.g_bin[first_rows]
    v = _dense(tb.k_vid, vids)
    confirmed = np.zeros(vids.size, bool)
    confirmed[v[(v >= 0) & tb.k_confirmed]] = True
    acc.add("legit_vehicles", np.ones(vids.size), bins)
    acc.add("legit_never_confirmed", ~confirmed, bins)

    rep = np.nonzero((v >= 0) & tb.k_reported)[0]
    first_report = np.full(vids.size, np.iinfo(np.int64).max)
    np.minimum.at(first_report, v[rep], tb.k_frame[rep])
    ok = first_report < np.iinfo(np.int64).max
    lat = first_report[ok] - tb.g_frame[first_rows[ok]]
    acc.add("latency_sum_frames", lat, bins[ok])
    acc.add("latency_n", np.ones(lat.size), bins[ok])


def combine_counts(raws: list[dict]) -> dict:
    """Add counts of several sequences (one group's dicts); max of maxima. A count that is
    None in one sequence (its metric unavailable, sim.metrics.needs) is None in the sum; the
    metric itself stays null through combine's "unavailable"."""
    out = {k: 0 for k in _SUM_KEYS} | {k: None for k in _MAX_KEYS}
    for r in raws:
        for k in _SUM_KEYS:
            out[k] = None if out[k] is None or r[k] is None else out[k] + r[k]
        for k in _MAX_KEYS:
            if r[k] is not None:
                out[k] = r[k] if out[k] is None else max(out[k], r[k])
    return out


def summary(c: dict | None) -> dict:
    """Reported testbed values from one group's counts; None where undefined or no sensor."""
    keys = ("drift_mean_m", "drift_max_m", "drift_at_reappearance_m", "drift_coverage",
            "reid_rate",
            "ghost_tracks_confirmed", "ghost_frames_reported", "confirm_latency_frames",
            "legit_never_confirmed", "n_occlusion_episodes", "hidden_frames")
    if c is None:
        return dict.fromkeys(keys)

    def ratio(a, b):
        return float(c[a]) / c[b] if c[a] is not None and c[b] else None

    def count(a):
        return None if c[a] is None else int(c[a])

    return {
        "drift_mean_m": ratio("drift_sum_m", "drift_n"),
        "drift_max_m": c["drift_max_m"],
        "drift_at_reappearance_m": ratio("reappear_sum_m", "reappear_n"),
        # share of hidden frames with a live coasting track: drift is conditional on it
        "drift_coverage": ratio("drift_n", "hidden_frames"),
        "reid_rate": ratio("reid_same", "reid_episodes"),
        "ghost_tracks_confirmed": count("ghost_tracks_confirmed"),
        "ghost_frames_reported": count("ghost_frames_reported"),
        "confirm_latency_frames": ratio("latency_sum_frames", "latency_n"),
        "legit_never_confirmed": count("legit_never_confirmed"),
        "n_occlusion_episodes": count("n_occlusion_episodes"),
        "hidden_frames": count("hidden_frames"),
    }
