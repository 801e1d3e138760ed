"""One pass over a run's frames: DontCare removal, range bins, and flat tables for the metrics.

Per frame, as TrackEval's KITTI preprocessing does: the reported tracks are matched to *all*
truth boxes (evaluable and DontCare) by Hungarian assignment on the similarity, with pairs
below the 0.5 threshold forbidden; tracks matched to a DontCare box are removed (neither TP nor
FP), then the DontCare boxes are dropped. The same match assigns each kept track to the range
bin of its truth box; an unmatched track goes to the bin of its own distance to the ego.

Similarities are computed for all frames at once, only for the pairs that can be non-zero
(the centre's in one compiled loop, the IoU's after one KD-tree query with the frames set
apart on a third axis) and kept as that list of pairs;
the Hungarian match of each frame is one compiled loop (sim.metrics.kernels.dontcare_match).
Everything else the metrics need is kept as flat, frame-ordered tables (struct of arrays)
over truth rows ("g_*") and over all live track rows ("k_*", reported or not).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.metrics import kernels
from sim.metrics.similarity import CENTER_SCALE_M, pair_similarity
from sim.metrics.standard import THRESHOLD

RANGE_EDGES_M = (30.0, 50.0)               # bin edges of [0,30), [30,50), [50,inf)  [m]
RANGE_BINS = ("0-30", "30-50", "50-inf")
_EPS = np.finfo(float).eps


@dataclass(frozen=True, eq=False)
class EvalTables:
    n_frames: int
    has_sensor: bool
    # truth rows, frame-ordered
    g_frame: np.ndarray      # (G,) frame index
    g_id: np.ndarray         # (G,) vehicle id
    g_xy: np.ndarray         # (G,2) world BEV centre [m]
    g_bin: np.ndarray        # (G,) range bin 0..2 of the vehicle's distance to the ego
    g_eval: np.ndarray       # (G,) evaluable (False = DontCare)
    g_detected: np.ndarray   # (G,) some detection of this frame came from the vehicle
    # track rows (every live track), frame-ordered
    k_frame: np.ndarray
    k_id: np.ndarray
    k_pred: np.ndarray       # (K,2) prior x_{t|t-1} [m]
    k_bin: np.ndarray        # (K,) bin of the matched truth box, else of its own distance
    k_matched: np.ndarray    # associated with a detection this frame
    k_reported: np.ndarray
    k_confirmed: np.ndarray
    k_vid: np.ndarray        # (K,) truth id of the associated detection, -1 if none/ghost
    k_origin: np.ndarray     # (K,) origin code of the associated detection, -1 if none
    k_gt: np.ndarray         # (K,) truth row (global) a reported track matched spatially, -1
    k_keep: np.ndarray       # (K,) reported and not removed by DontCare: evaluated
    # the non-zero similarities of evaluable truth rows x kept track rows (what TrackEval's
    # metrics see), sorted by truth row: truth row, track row, similarity
    pair_g: np.ndarray
    pair_k: np.ndarray
    pair_v: np.ndarray

    def frame_similarities(self) -> list[np.ndarray]:
        """Per frame, the dense (evaluable truth x kept tracks) similarity matrix, as TrackEval
        receives it (sim.metrics.core.trackeval_raw)."""
        g_rows, k_rows = np.nonzero(self.g_eval)[0], np.nonzero(self.k_keep)[0]
        g_pos = np.cumsum(self.g_eval) - 1                 # row among the evaluable ones
        k_pos = np.cumsum(self.k_keep) - 1
        g_off = np.searchsorted(self.g_frame[g_rows], np.arange(self.n_frames + 1))
        k_off = np.searchsorted(self.k_frame[k_rows], np.arange(self.n_frames + 1))
        out = [np.zeros((g_off[t + 1] - g_off[t], k_off[t + 1] - k_off[t]))
               for t in range(self.n_frames)]
        for g, k, v in zip(self.pair_g, self.pair_k, self.pair_v, strict=False):
            t = self.g_frame[g]
            out[t][g_pos[g] - g_off[t], k_pos[k] - k_off[t]] = v
        return out


def _bins(dist: np.ndarray) -> np.ndarray:
    return np.searchsorted(np.asarray(RANGE_EDGES_M), dist, side="right").astype(np.int8)


def _match(sim: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """TrackEval's KITTI preprocessing match: Hungarian on similarity, pairs < 0.5 forbidden."""
    if sim.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    from scipy.optimize import linear_sum_assignment  # start-up: scipy.optimize is slow to import

    s = np.where(sim < THRESHOLD - _EPS, 0.0, sim)
    rows, cols = linear_sum_assignment(-s)
    ok = s[rows, cols] > _EPS
    return rows[ok], cols[ok]


def build_tables(truth, sensor, tracks, similarity: str) -> EvalTables:
    n = len(truth)
    if len(tracks) != n or (sensor is not None and len(sensor) != n):
        raise ValueError(f"evaluate: need one truth, sensor and tracks frame per step, got "
                         f"{n} truth, {None if sensor is None else len(sensor)} sensor, "
                         f"{len(tracks)} tracks frames")
    g_n = np.array([len(f) for f in truth], np.int64)
    k_n = np.array([len(f) for f in tracks], np.int64)
    g_off, k_off = _offsets(g_n), _offsets(k_n)
    g_frame, k_frame = np.repeat(np.arange(n), g_n), np.repeat(np.arange(n), k_n)
    g_xyz = _cat([f.xyz for f in truth], float, (0, 3))
    g_lwh = _cat([f.lwh for f in truth], float, (0, 3))
    g_yaw = _cat([f.yaw for f in truth], float, (0,))
    ego_xy = np.array([np.asarray(f.ego_pose, float)[:2, 3] for f in truth]).reshape(n, 2)
    g_eval = np.ones(g_n.sum(), bool) if sensor is None else \
        _cat([s.evaluable for s in sensor], bool, (0,))
    k_xyz = _cat([f.xyz for f in tracks], float, (0, 3))
    k_lwh = _cat([f.lwh for f in tracks], float, (0, 3))
    k_yaw = _cat([f.yaw for f in tracks], float, (0,))
    k_rep = _cat([f.reported for f in tracks], bool, (0,))
    k_matched = _cat([f.matched for f in tracks], bool, (0,))
    if g_eval.size != g_xyz.shape[0]:
        raise ValueError("evaluate: SensorFrame.evaluable must have one entry per truth vehicle")

    # the DontCare-aware match, frame by frame (the only per-frame work)
    rep_rows = np.nonzero(k_rep)[0]
    r_n = np.bincount(k_frame[rep_rows], minlength=n).astype(np.int64)
    r_off = _offsets(r_n)
    pg, pk, pv = _all_frame_similarities(similarity, g_frame, k_frame[rep_rows],
                                         (g_xyz, g_lwh, g_yaw),
                                         (k_xyz[rep_rows], k_lwh[rep_rows], k_yaw[rep_rows]))
    order = np.argsort(pg, kind="stable")               # truth rows are frame-ordered
    pg, pk, pv = pg[order], pk[order], pv[order]
    k_gt = np.full(k_n.sum(), -1, np.int64)
    k_gt[rep_rows] = kernels.dontcare_match(n, g_off, r_off, pg, pk, pv, THRESHOLD)
    k_keep = k_rep.copy()
    on_truth = k_gt >= 0
    k_keep[on_truth] = g_eval[k_gt[on_truth]]      # matched to DontCare: removed
    pk = rep_rows[pk]                              # reported index -> track row
    evaluated = g_eval[pg] & k_keep[pk]

    g_dist = np.linalg.norm(g_xyz[:, :2] - ego_xy[g_frame], axis=1)
    k_dist = np.linalg.norm(k_xyz[:, :2] - ego_xy[k_frame], axis=1)
    hit = k_gt >= 0
    k_dist[hit] = g_dist[k_gt[hit]]                # a matched track is binned with its truth box
    g_id = _cat([f.ids for f in truth], np.int64, (0,))
    k_vid, k_origin, g_det = _provenance(sensor, tracks, k_off, k_matched, g_id, g_frame)
    return EvalTables(
        n_frames=n, has_sensor=sensor is not None,
        g_frame=g_frame, g_id=g_id, g_xy=g_xyz[:, :2].copy(), g_bin=_bins(g_dist), g_eval=g_eval,
        g_detected=g_det,
        k_frame=k_frame, k_id=_cat([f.ids for f in tracks], np.int64, (0,)),
        k_pred=_cat([f.xyz_pred for f in tracks], float, (0, 3))[:, :2].copy(),
        k_bin=_bins(k_dist), k_matched=k_matched, k_reported=k_rep,
        k_confirmed=_cat([f.confirmed for f in tracks], bool, (0,)), k_vid=k_vid,
        k_origin=k_origin, k_gt=k_gt, k_keep=k_keep,
        pair_g=pg[evaluated], pair_k=pk[evaluated], pair_v=pv[evaluated])


_PAIR_CHUNK = 500_000       # candidate pairs per vectorised IoU call (bounds memory)


def _all_frame_similarities(kind, g_frame, rep_frame, g_box, k_box):
    """Non-zero truth x reported-track similarities of every frame at once.

    Centre: one compiled loop over each frame's pairs (kernels.center_pairs). IoU: only pairs
    that can have a non-zero similarity are computed: one KD-tree query finds all pairs closer
    than the similarity's reach, with frames placed apart on a third axis so that no pair
    crosses frames. Returns (truth row, reported index, similarity) arrays."""
    (gx, gl, gy), (kx, kl, ky) = g_box, k_box
    if kind == "center":
        n = int(max(g_frame.max(initial=-1), rep_frame.max(initial=-1))) + 1
        return kernels.center_pairs(
            _offsets(np.bincount(g_frame, minlength=n)),
            _offsets(np.bincount(rep_frame, minlength=n)), gx[:, 0].copy(), gx[:, 1].copy(),
            kx[:, 0].copy(), kx[:, 1].copy(), CENTER_SCALE_M)
    # boxes whose circumscribed circles do not overlap cannot intersect
    ra = 0.5 * np.hypot(gl[:, 0], gl[:, 1]).max(initial=0.0)
    rb = 0.5 * np.hypot(kl[:, 0], kl[:, 1]).max(initial=0.0)
    reach = ra + rb
    empty = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0))
    if gx.shape[0] == 0 or kx.shape[0] == 0:
        return empty
    sep = 2.0 * reach + 1.0
    from scipy.spatial import cKDTree  # start-up: loads scipy.spatial and scipy.sparse

    a = cKDTree(np.column_stack([gx[:, :2], g_frame * sep]))
    b = cKDTree(np.column_stack([kx[:, :2], rep_frame * sep]))
    pairs = a.sparse_distance_matrix(b, reach, output_type="ndarray")
    gi, ki = pairs["i"].astype(np.int64), pairs["j"].astype(np.int64)
    val = np.concatenate([np.zeros(0)] + [
        pair_similarity(kind, gx[gi[c:c + _PAIR_CHUNK]], gl[gi[c:c + _PAIR_CHUNK]],
                        gy[gi[c:c + _PAIR_CHUNK]], kx[ki[c:c + _PAIR_CHUNK]],
                        kl[ki[c:c + _PAIR_CHUNK]], ky[ki[c:c + _PAIR_CHUNK]])
        for c in range(0, gi.size, _PAIR_CHUNK)])
    nz = val > 0
    return gi[nz], ki[nz], val[nz]


def _offsets(counts: np.ndarray) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)


def _cat(arrays, dtype, empty_shape) -> np.ndarray:
    """One field of every frame in one array of `dtype` and shape (-1,) + empty_shape[1:]."""
    if not arrays:
        return np.zeros(empty_shape, dtype)
    try:                # the frames' arrays already have the field's shape: one call
        out = np.concatenate(arrays, dtype=dtype, casting="unsafe")
        if out.shape[1:] == empty_shape[1:]:
            return out
    except ValueError:  # a frame's array has another shape (a flat list, a 1-D row)
        pass
    return np.concatenate([np.asarray(a, dtype).reshape((-1,) + empty_shape[1:])
                           for a in arrays])


def _provenance(sensor, tracks, k_off, k_matched, g_id, g_frame):
    """Which vehicle (and origin) each track's detection came from; which vehicles were
    detected."""
    if sensor is None:
        k = k_matched.size
        return np.full(k, -1, np.int64), np.full(k, -1, np.int64), np.zeros(g_id.size, bool)
    d_n = np.array([len(s.truth_id) for s in sensor], np.int64)
    d_off = _offsets(d_n)
    d_tid = _cat([s.truth_id for s in sensor], np.int64, (0,))
    d_origin = _cat([s.origin for s in sensor], np.int64, (0,))
    di = _cat([f.det_index for f in tracks], np.int64, (0,))
    k_frame = np.repeat(np.arange(len(tracks)), np.diff(k_off))
    use = k_matched & (di >= 0)
    bad = use & (di >= d_n[k_frame])
    if bad.any():
        r = int(np.nonzero(bad)[0][0])
        raise ValueError(f"frame {int(k_frame[r])}: Tracks.det_index {int(di[r])} is past the "
                         f"{int(d_n[k_frame[r]])} detections of that frame")
    gdi = np.where(use, di + d_off[k_frame], 0)
    k_vid = np.where(use, d_tid[gdi] if d_tid.size else -1, -1)
    k_origin = np.where(use, d_origin[gdi] if d_origin.size else -1, -1)
    # a vehicle is detected in a frame when some detection of that frame carries its id
    d_frame = np.repeat(np.arange(len(sensor)), d_n)
    real = d_tid >= 0
    span = int(max(g_id.max(initial=0), d_tid.max(initial=0))) + 1
    det_keys = np.unique(d_frame[real] * span + d_tid[real])
    g_keys = g_frame * span + g_id
    i = np.clip(np.searchsorted(det_keys, g_keys), 0, max(det_keys.size - 1, 0))
    g_det = (det_keys[i] == g_keys) if det_keys.size else np.zeros(g_id.size, bool)
    return k_vid, k_origin, g_det
