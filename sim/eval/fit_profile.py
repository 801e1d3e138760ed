"""Fit a detector profile (sim/sensor/fitted.py) from KITTI labels and a real detector's files.

    profile = fit_profile(labels_dir, det_dir, calib_dir, split="train-minus-val", name="casa")

What is matched (per frame, as `robmot calibrate` matches): label boxes of the vehicle classes
(Car, Van, Truck, Tram) and detections, Hungarian on BEV centre distance in the LiDAR frame,
pairs within `gate` metres. Then every detection is one of

    true        matched to a Car label          → detection, scores, localisation
    other       matched to a Van, Truck or Tram → the detection factor of that kind
    duplicate   unmatched, within `gate` of a label box that has its own match
    dontcare    unmatched, its 2D box more than half inside a DontCare region (TrackEval's
                crowd-ignore rule: such boxes are neither true nor false for KITTI's
                evaluation; counted, not simulated)
    false       the rest: linked frame to frame into runs (Hungarian on BEV distance from the
                run's last box, within `link_gate` metres, up to `max_gap` frames missing);
                one-box runs are clutter, longer runs ghosts; when the profile has a
                head_start section, runs that lead into a Car label track's first box
                (`head_start_runs`) are left out: the head start draws them

and every label box of those classes is detected (it has a match) or not. The label boxes'
range, visible fraction and crop position come from the testbed's own geometry — the truth as
a `kitti` source gives it, seen by a sensor with `view: source` and `occlusion: height` — so the
fitted numbers mean in simulation what they meant on the real data.

Fits, each by maximum likelihood unless stated:
- P(detected | range bin, visible bin) per cell with the crop factor σ((X − |x|)/s) fitted
  jointly (alternating), a Beta(2) pull towards the range bin's pooled rate for sparse cells and
  non-decreasing in the visible fraction (pooled adjacent violators); the v = 0 column apart;
  a factor per other vehicle kind; the detection latent's persistence ρ from consecutive
  frames of the same label track (bivariate normal, Owen's T).
- True-positive scores: a reference quantile table and probit shifts in range and visible
  fraction, alternating the shifts (least squares of the normal scores) with the table that
  makes the shifted mixture match the scores' distribution exactly; ρ = the lag-1 correlation
  of the residual normal scores of a label track.
- Localisation: bias and variance a + b r² of detection − truth per LiDAR axis
  (sim.cli.calibrate's maximum-likelihood fit), the paper's pooled D_t, lag-1 correlations.
- False boxes: rates, run-length histogram, appear probability (boxes over frames inside runs),
  score tables and lag-1 correlation, range / bearing histograms, sizes.
- Head start (`head_start_of`, `fit_head_start`), linked as sim.eval.assa_gap links it: the
  RobMOT tracker (the detector's preset, variant robmot) is stepped over the real detections,
  and a Car label track has a head start of h frames when the track holding its first held
  detection was born h > 0 frames before the label's first frame (on unlabelled boxes of the
  car before KITTI's label begins). Per range bin of the label's first box (HEAD_START_EDGES):
  the share of label tracks with one and the lengths' quantile table (a bin with fewer than
  HEAD_START_MIN head starts takes the pooled table), capped at the longest seen. Label tracks
  that begin in frame 0 cannot show one and are left out. Only for a profile named after a
  tracker preset (casa, pointrcnn, pvrcnn, second); others get no head_start section.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.special import expit, ndtr, ndtri, owens_t

from sim.errors import UserError
from sim.sensor.fitted import (ERROR_CHANNELS, STILL, Detection, Duplicates, FalseBoxes,
                               FittedProfile, GhostClass, Localisation, Persistence, Place,
                               TrueScores)
from sim.sensor.profiles import LEVELS, cdf

VEHICLE_TYPES = ("Car", "Van", "Truck", "Tram")
RANGE_EDGES = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0)
VISIBLE_EDGES = (0.0, 0.05, 0.15, 0.25, 0.4, 0.55, 0.7, 0.85, 0.95)
PLACE_EDGES = (0.0, 5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0)
BEARING_BINS = 10
GHOST_LENGTH_BINS = 20          # P(length = 2 .. 20), then the tail 21+
TRUE, OTHER, DUPLICATE, DONTCARE, FALSE = range(5)
_LEV = np.asarray(LEVELS)


@dataclass
class Observations:
    """Everything the fits need, pooled over the sequences (struct of arrays)."""

    frames: int = 0
    fov_deg: list = field(default_factory=list)       # per sequence, with its frame count
    # label vehicle boxes
    l_seq: list = field(default_factory=list)
    l_frame: list = field(default_factory=list)
    l_id: list = field(default_factory=list)
    l_kind: list = field(default_factory=list)         # KITTI type
    l_r: list = field(default_factory=list)
    l_v: list = field(default_factory=list)
    l_xy: list = field(default_factory=list)
    l_xyz: list = field(default_factory=list)
    l_lwh: list = field(default_factory=list)
    l_yaw: list = field(default_factory=list)
    l_det: list = field(default_factory=list)          # matched detection (global index) or -1
    l_occ: list = field(default_factory=list)          # KITTI occluded / truncated of the label
    l_trunc: list = field(default_factory=list)
    l_box2d: list = field(default_factory=list)        # the label's own 2D box [px]
    # detections
    d_seq: list = field(default_factory=list)
    d_frame: list = field(default_factory=list)
    d_xyz: list = field(default_factory=list)
    d_lwh: list = field(default_factory=list)
    d_yaw: list = field(default_factory=list)
    d_score: list = field(default_factory=list)
    d_box2d: list = field(default_factory=list)        # the detection's 2D box [px]
    d_class: list = field(default_factory=list)
    d_label: list = field(default_factory=list)        # matched / nearest matched label or -1
    d_bearing_share: list = field(default_factory=list)  # 0 right edge .. 1 left edge of FOV

    def finish(self) -> "Observations":
        for k, v in list(vars(self).items()):
            if isinstance(v, list) and k != "fov_deg":
                setattr(self, k, np.concatenate(v) if v else np.zeros(0))
        return self


# ----------------------------------------------------------------------------------------
# collecting matched pairs

def collect(labels_dir, det_dir, calib_dir, sequences, gate: float = 2.0) -> Observations:
    from sim.kitti.calibrate import match_frame
    from sim.io.kitti import read_sequence, to_lidar
    from sim.sensor.visibility import sensor_frame_visibility
    from sim.truth.kitti import KittiSource

    obs = Observations()
    n_lab = n_det = 0
    for seq in sequences:
        src = KittiSource(seq, Path(labels_dir), Path(calib_dir), None)
        view = src.sensor_view()
        width, centre = view["fov_deg"], view["fov_centre_deg"]
        obs.fov_deg.append((width, src.native_frames))
        det_file = _file_of(det_dir, seq, "detections")
        dseq = read_sequence(det_file)
        dets = to_lidar(dseq, src.camera.calib)
        if len(dseq) and not dseq.has_score:
            raise UserError(f"{det_file}: detections need a score column")
        lab = src.labels
        dc_rows = np.flatnonzero(lab.type == "DontCare")
        d_order = np.argsort(dets.frame, kind="stable")
        d_cut = np.searchsorted(dets.frame[d_order], np.arange(src.native_frames + 1))
        dc_frame = lab.frame[dc_rows]
        key = lab.frame.astype(np.int64) * (1 << 32) + lab.track_id
        korder = np.argsort(key, kind="stable")
        for tf in src.frames():
            f = tf.frame
            veh = np.flatnonzero(np.isin(tf.kind, _VEHICLE_CODES))
            _, _, r, vis, _ = sensor_frame_visibility(
                tf.xyz, tf.lwh, tf.yaw, tf.ego_pose, np.zeros((0, 4)), 1440, width, centre, True)
            di = d_order[d_cut[f]:d_cut[f + 1]]
            ti, dj = match_frame(tf.xyz[veh, :2], dets.xyz[di, :2], gate)
            l_det = np.full(veh.size, -1, np.int64)
            l_det[ti] = n_det + np.arange(di.size)[dj]
            types = np.array([_KITTI_OF[int(k)] for k in tf.kind[veh]], dtype="<U8")
            # detections of this frame
            cls = np.full(di.size, FALSE, np.int64)
            lbl = np.full(di.size, -1, np.int64)
            cls[dj] = np.where(types[ti] == "Car", TRUE, OTHER)
            lbl[dj] = n_lab + ti
            un = np.setdiff1d(np.arange(di.size), dj)
            if un.size and ti.size:
                dd = np.linalg.norm(dets.xyz[di[un], None, :2] - tf.xyz[veh[ti]][None, :, :2],
                                    axis=2)
                near = dd.min(axis=1) <= gate
                cls[un[near]] = DUPLICATE
                lbl[un[near]] = n_lab + ti[np.argmin(dd[near], axis=1)]
            rest = un[cls[un] == FALSE]
            if rest.size:
                dc = dc_rows[dc_frame == f]
                if dc.size:
                    inside = _ioa(dseq.bbox2d[di[rest]], lab.bbox2d[dc]).max(axis=1) > 0.5
                    cls[rest[inside]] = DONTCARE
            xy = dets.xyz[di, :2]
            bearing = np.degrees(np.arctan2(xy[:, 1], xy[:, 0]))
            obs.d_bearing_share.append(np.clip((bearing - (centre - width / 2)) / width, 0, 1))
            obs.d_seq.append(np.full(di.size, int(seq)))
            obs.d_frame.append(np.full(di.size, f))
            obs.d_xyz.append(dets.xyz[di])
            obs.d_lwh.append(dets.lwh[di])
            obs.d_yaw.append(dets.yaw[di])
            obs.d_score.append(dets.score[di])
            obs.d_class.append(cls)
            obs.d_label.append(lbl)
            obs.l_seq.append(np.full(veh.size, int(seq)))
            obs.l_frame.append(np.full(veh.size, f))
            obs.l_id.append(tf.ids[veh])
            obs.l_kind.append(types)
            obs.l_r.append(r[veh])
            obs.l_v.append(vis[veh])
            obs.l_xy.append(tf.xyz[veh, :2])
            obs.l_xyz.append(tf.xyz[veh])
            obs.l_lwh.append(tf.lwh[veh])
            obs.l_yaw.append(tf.yaw[veh])
            obs.l_det.append(l_det)
            rows = korder[np.searchsorted(key[korder], f * (1 << 32) + tf.ids[veh])]
            obs.l_occ.append(lab.occluded[rows])
            obs.l_trunc.append(lab.truncated[rows])
            obs.l_box2d.append(lab.bbox2d[rows])
            obs.d_box2d.append(dseq.bbox2d[di])
            n_lab += veh.size
            n_det += di.size
        obs.frames += src.native_frames
    return obs.finish()


def _ioa(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(A,B) intersection of 2D boxes a with b over the area of a (TrackEval's box_ioa)."""
    iw = np.minimum(a[:, None, 2], b[None, :, 2]) - np.maximum(a[:, None, 0], b[None, :, 0])
    ih = np.minimum(a[:, None, 3], b[None, :, 3]) - np.maximum(a[:, None, 1], b[None, :, 1])
    area = np.maximum((a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1]), 1e-9)[:, None]
    return np.clip(iw, 0, None) * np.clip(ih, 0, None) / area


def _file_of(folder, seq: str, what: str) -> Path:
    for p in (Path(folder) / f"{seq}.txt", Path(folder) / f"{seq}.txt.gz"):
        if p.is_file():
            return p
    raise UserError(f"{Path(folder) / (seq + '.txt')}: no {what} file for sequence {seq}")


def _codes():
    from sim.frames import KIND_CODE
    from sim.truth.kitti import KITTI_KINDS

    of = {KIND_CODE[KITTI_KINDS[t]]: t for t in VEHICLE_TYPES}
    return np.array(sorted(of)), of


_VEHICLE_CODES, _KITTI_OF = _codes()


# ----------------------------------------------------------------------------------------
# detection

def _cells(r, v, redges=RANGE_EDGES, vedges=VISIBLE_EDGES):
    ri = np.clip(np.searchsorted(redges, r, side="right") - 1, 0, len(redges) - 1)
    vi = np.clip(np.searchsorted(vedges, v, side="right") - 1, 0, len(vedges) - 1)
    return ri, vi


def _cell_mle(hit, c, prior, strength=2.0) -> float:
    """argmax_p of sum hit·log(p c) + (1 − hit) log(1 − p c) + a Beta pull towards `prior`."""
    from scipy.optimize import minimize_scalar

    a, b = strength * prior, strength * (1 - prior)

    def nll(p):
        q = np.clip(p * c, 1e-12, 1 - 1e-12)
        return -(np.sum(hit * np.log(q) + (1 - hit) * np.log1p(-q))
                 + a * math.log(max(p, 1e-12)) + b * math.log(max(1 - p, 1e-12)))

    return float(minimize_scalar(nll, bounds=(1e-6, 1 - 1e-6), method="bounded",
                                 options={"xatol": 1e-6}).x)


def _pava(y, w):
    """Weighted isotonic (non-decreasing) regression."""
    y, w = list(map(float, y)), list(map(float, w))
    blocks = [[y[i], max(w[i], 1e-9), 1] for i in range(len(y))]
    out = []
    for b in blocks:
        out.append(b)
        while len(out) > 1 and out[-2][0] > out[-1][0]:
            v2, w2, n2 = out.pop()
            v1, w1, n1 = out.pop()
            out.append([(v1 * w1 + v2 * w2) / (w1 + w2), w1 + w2, n1 + n2])
    return np.concatenate([[v] * n for v, _, n in out])


def fit_detection(obs: Observations, crop_y: float):
    """Detection table (Car), hidden column, crop, per-kind factors, persistence."""
    from scipy.optimize import minimize

    car = obs.l_kind == "Car"
    if not car.any():
        raise UserError("no labelled Car in the sequences: nothing to fit")
    hit = (obs.l_det >= 0).astype(float)
    x, y = np.abs(obs.l_xy[:, 0]), np.abs(obs.l_xy[:, 1])
    ri, vi = _cells(obs.l_r, obs.l_v)
    hidden = obs.l_v <= 0
    R, V = len(RANGE_EDGES), len(VISIBLE_EDGES)
    tp = obs.d_class == TRUE           # start the crop at the true positives' reach
    X, S = float(np.quantile(np.abs(obs.d_xyz[tp, 0]), 0.999)) if tp.any() else 70.0, 0.5
    ycut = (y <= crop_y).astype(float)
    P, PH = np.zeros((R, V)), np.zeros(R)
    N, NH = np.zeros((R, V)), np.zeros(R)
    for _ in range(3):
        c = expit((X - x) / S) * ycut
        for i in range(R):
            row = car & (ri == i)
            pooled = (hit[row].sum() + 1) / (row.sum() + 2)
            for j in range(V):
                m = row & ~hidden & (vi == j)
                N[i, j] = m.sum()
                P[i, j] = _cell_mle(hit[m], c[m], pooled) if m.any() else pooled
            m = row & hidden
            NH[i] = m.sum()
            PH[i] = _cell_mle(hit[m], c[m], pooled) if m.any() else pooled
            P[i] = _pava(P[i], N[i] + 1)
        base = np.where(hidden, PH[ri], P[ri, vi])

        def nll(th, base=base):
            q = np.clip(base * expit((th[0] - x) / math.exp(th[1])) * ycut, 1e-12, 1 - 1e-12)
            return -np.sum((hit * np.log(q) + (1 - hit) * np.log1p(-q))[car])

        res = minimize(nll, [X, math.log(S)], method="Nelder-Mead",
                       options={"xatol": 1e-4, "fatol": 1e-4})
        X, S = float(res.x[0]), float(math.exp(res.x[1]))
    c = expit((X - x) / S) * ycut
    p_model = np.where(hidden, PH[ri], P[ri, vi]) * c
    kinds, kind_n = {}, {}
    for kind, name in (("Van", "van"), ("Truck", "truck"), ("Tram", "bus")):
        m = obs.l_kind == kind
        kind_n[name] = int(m.sum())
        kinds[name] = _factor(hit[m], p_model[m]) if m.any() else 1.0
    rho = _detection_persistence(obs, car, hit, p_model)
    return Detection(range_edges_m=RANGE_EDGES, visible_edges=VISIBLE_EDGES,
                     p=tuple(tuple(r) for r in P), n=tuple(tuple(r) for r in N),
                     p_hidden=tuple(PH), n_hidden=tuple(NH), crop_x_m=X, crop_scale_m=S,
                     crop_y_m=crop_y, kinds=kinds, persistence=rho), kind_n


def _factor(hit, p) -> float:
    from scipy.optimize import minimize_scalar

    def nll(k):
        q = np.clip(k * p, 1e-12, 1 - 1e-12)
        return -np.sum(hit * np.log(q) + (1 - hit) * np.log1p(-q))

    return float(minimize_scalar(nll, bounds=(1e-4, 1.0), method="bounded").x)


LAGS = (1, 2, 3, 5, 10, 20)   # [frames] lags the persistence fits look at


def _consecutive(seq, frame, ident, mask, lag: int = 1):
    """Index pairs (i, j) of boxes of the same (sequence, id) in frames t and t + lag."""
    idx = np.flatnonzero(mask)
    key = (seq[idx].astype(np.int64) * (1 << 40) + ident[idx].astype(np.int64) * (1 << 20)
           + frame[idx].astype(np.int64))
    order = np.argsort(key, kind="stable")
    k = key[order]
    nxt = np.searchsorted(k, k + lag)
    ok = (nxt < k.size) & (k[np.minimum(nxt, k.size - 1)] == k + lag)
    return idx[order[ok]], idx[order[nxt[ok]]]


def _persistence_from(params) -> Persistence:
    w, rs, rf = (float(x) for x in params)
    rs, rf = max(rs, rf), min(rs, rf)
    return Persistence(weight_slow=round(min(max(w, 0.0), 1.0), 6),
                       rho_slow=round(min(max(rs, 0.0), 0.999), 6),
                       rho_fast=round(min(max(rf, 0.0), 0.999), 6))


def _acf_fit(acf: np.ndarray, n: np.ndarray, lags=LAGS) -> Persistence:
    """Persistence whose correlation at `lags` is nearest the empirical `acf` (least squares
    weighted by the pairs behind each lag)."""
    from scipy.optimize import minimize

    lags = np.asarray(lags, float)
    ok = n >= 10
    if not ok.any():
        return STILL

    def loss(th):
        p = Persistence(*th)
        return float(np.sum(n[ok] * (p.acf(lags[ok]) - acf[ok]) ** 2))

    best = None
    for start in ((0.5, 0.95, 0.5), (0.2, 0.99, 0.7), (0.8, 0.9, 0.3)):
        r = minimize(loss, start, method="L-BFGS-B",
                     bounds=[(0.0, 1.0), (0.0, 0.999), (0.0, 0.999)])
        if best is None or r.fun < best.fun:
            best = r
    return _persistence_from(best.x)


def fit_persistence(values: list, seq, frame, ident, lags=LAGS) -> Persistence:
    """Persistence of per-box normal scores (one array per channel, pooled) of label tracks."""
    acf, n = [], []
    for lag in lags:
        a, b = [], []
        for x in values:
            i, j = _consecutive(seq, frame, ident, np.isfinite(x), lag)
            a.append(x[i])
            b.append(x[j])
        a, b = np.concatenate(a), np.concatenate(b)
        n.append(a.size)
        acf.append(np.corrcoef(a, b)[0, 1] if a.size >= 10 and a.std() > 0 and b.std() > 0
                   else 0.0)
    return _acf_fit(np.clip(np.nan_to_num(np.asarray(acf)), 0, 1), np.asarray(n, float), lags)


def bvn_cdf(h, k, rho):
    """Φ2(h, k; ρ), the bivariate standard normal CDF, by Owen's T function."""
    h, k = np.asarray(h, float), np.asarray(k, float)
    h = np.where(np.abs(h) < 1e-10, 1e-10, h)
    k = np.where(np.abs(k) < 1e-10, 1e-10, k)
    s = math.sqrt(max(1 - rho * rho, 1e-12))
    th = owens_t(h, (k - rho * h) / (h * s))
    tk = owens_t(k, (h - rho * k) / (k * s))
    beta = np.where(h * k > 0, 0.0, 0.5)
    return np.clip(0.5 * ndtr(h) + 0.5 * ndtr(k) - th - tk - beta, 0.0, 1.0)


def _pair_nll(p1, p2, h1, h2, rho) -> float:
    """−log-likelihood of detection outcomes at two frames whose latents correlate by rho
    (detected when Φ(w) < p)."""
    a, b = ndtri(np.clip(p1, 1e-6, 1 - 1e-6)), ndtri(np.clip(p2, 1e-6, 1 - 1e-6))
    pa, pb = ndtr(a), ndtr(b)
    p11 = bvn_cdf(a, b, min(max(rho, 0.0), 0.999))
    p10, p01 = pa - p11, pb - p11
    p00 = 1 - pa - pb + p11
    q = np.where(h1 & h2, p11, np.where(h1, p10, np.where(h2, p01, p00)))
    return float(-np.sum(np.log(np.clip(q, 1e-12, None))))


def _detection_persistence(obs, car, hit, p_model, lags=LAGS) -> Persistence:
    """Persistence of the detection latent: composite likelihood of the outcomes of label-track
    frame pairs `lags` apart (informative pairs only: both p below 1)."""
    from scipy.optimize import minimize

    pairs = []
    for lag in lags:
        i, j = _consecutive(obs.l_seq, obs.l_frame, obs.l_id, car, lag)
        keep = (p_model[i] < 0.9999) | (p_model[j] < 0.9999)
        pairs.append((lag, p_model[i[keep]], p_model[j[keep]], hit[i[keep]] > 0, hit[j[keep]] > 0))
    if sum(p[1].size for p in pairs) < 20:
        return STILL

    def nll(th):
        p = Persistence(*th)
        return sum(_pair_nll(p1, p2, h1, h2, float(p.acf(lag))) for lag, p1, p2, h1, h2 in pairs)

    best = None
    for start in ((0.5, 0.95, 0.5), (0.3, 0.99, 0.7)):
        r = minimize(nll, start, method="L-BFGS-B",
                     bounds=[(0.0, 1.0), (0.0, 0.999), (0.0, 0.999)])
        if best is None or r.fun < best.fun:
            best = r
    return _persistence_from(best.x)


# ----------------------------------------------------------------------------------------
# scores

SCORE_RANGE_EDGES = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0)
SCORE_VISIBLE_EDGES = (0.0, 0.3, 0.6, 0.9)
MIN_CELL = 50      # true positives for a cell of its own; fewer pool the range bin, then all


def fit_scores(s, r, v):
    """(tables (R,V) at LEVELS, counts (R,V), normal scores of each box in its table)."""
    s, r, v = (np.asarray(a, float) for a in (s, r, v))
    ri = np.clip(np.searchsorted(SCORE_RANGE_EDGES, r, side="right") - 1, 0,
                 len(SCORE_RANGE_EDGES) - 1)
    vi = np.clip(np.searchsorted(SCORE_VISIBLE_EDGES, v, side="right") - 1, 0,
                 len(SCORE_VISIBLE_EDGES) - 1)
    everything = _quantile_table(s)
    tables, counts = [], []
    z = np.zeros_like(s)
    for i in range(len(SCORE_RANGE_EDGES)):
        row_t, row_n = [], []
        in_row = ri == i
        row_table = _quantile_table(s[in_row]) if in_row.sum() >= MIN_CELL else everything
        for j in range(len(SCORE_VISIBLE_EDGES)):
            m = in_row & (vi == j)
            t = _quantile_table(s[m]) if m.sum() >= MIN_CELL else row_table
            row_t.append(t)
            row_n.append(int(m.sum()))
            if m.any():
                z[m] = _normal_scores(t, s[m])
        tables.append(tuple(row_t))
        counts.append(tuple(row_n))
    return tuple(tables), tuple(counts), z


def _quantile_table(s) -> tuple:
    s = np.asarray(s, float)
    if s.size == 0:
        return tuple([0.0] * len(LEVELS))
    return tuple(float(x) for x in np.maximum.accumulate(np.quantile(s, _LEV)))


# ----------------------------------------------------------------------------------------
# localisation

ERROR_LEVEL_EDGES = (0.0, 0.05, 0.15, 0.3, 0.5, 0.7, 0.85)
ERROR_VISIBLE_EDGES = (0.0, 0.6)
MIN_ERROR_CLASS = 100   # true positives for a class table of its own (else the pooled one)


def fit_localisation(obs: Observations, level: np.ndarray) -> Localisation:
    """Quantile tables of the errors per class (score level `level` of each true positive in
    its score table, visible fraction), the copula's correlation and the errors' persistence
    (see the module docstring)."""
    from sim.kitti.calibrate import _fit_variance
    from sim.geometry import wrap_angle

    d = np.flatnonzero(obs.d_class == TRUE)
    lab = obs.d_label[d]
    res_xy = obs.d_xyz[d, :2] - obs.l_xyz[lab, :2]
    r = obs.l_r[lab]
    bias = res_xy.mean(axis=0)
    sq = (res_xy - bias) ** 2
    res = res_xy
    (ax, bx), (ay, by) = (_fit_variance(r, sq[:, k]) for k in (0, 1))
    dz = obs.d_xyz[d, 2] - obs.l_xyz[lab, 2]
    rel = np.clip(obs.d_lwh[d] / obs.l_lwh[lab] - 1.0, -0.9, 2.0)
    dyaw = wrap_angle(obs.d_yaw[d] - obs.l_yaw[lab])
    flip = np.abs(dyaw) > math.pi / 2
    dy = np.clip(wrap_angle(np.where(flip, dyaw - math.pi, dyaw)), -math.pi / 2, math.pi / 2)
    # lateral and heading errors as seen from the sensor: positive away from the x axis (a
    # car on the left and one on the right show the LiDAR opposite sides)
    side = np.where(obs.l_xyz[lab, 1] >= 0, 1.0, -1.0)
    raw = np.column_stack([res[:, 0] / np.sqrt(ax + bx * r * r),
                           side * res[:, 1] / np.sqrt(ay + by * r * r), dz, rel,
                           side * dy])   # (n, 7)
    si = np.clip(np.searchsorted(ERROR_LEVEL_EDGES, level, side="right") - 1, 0,
                 len(ERROR_LEVEL_EDGES) - 1)
    vi = np.clip(np.searchsorted(ERROR_VISIBLE_EDGES, obs.l_v[lab], side="right") - 1, 0,
                 len(ERROR_VISIBLE_EDGES) - 1)
    tables, ns = {}, np.empty_like(raw)
    counts = tuple(tuple(int(np.sum((si == i) & (vi == j))) for j in range(len(ERROR_VISIBLE_EDGES)))
                   for i in range(len(ERROR_LEVEL_EDGES)))
    for k, ch in enumerate(ERROR_CHANNELS):
        ok = ~flip if ch == "yaw" else np.ones(d.size, bool)
        pooled = _quantile_table(raw[ok, k])
        rows = []
        for i in range(len(ERROR_LEVEL_EDGES)):
            row = []
            for j in range(len(ERROR_VISIBLE_EDGES)):
                m = (si == i) & (vi == j)
                t = _quantile_table(raw[m & ok, k]) if (m & ok).sum() >= MIN_ERROR_CLASS else pooled
                row.append(t)
                ns[m, k] = _normal_scores(t, raw[m, k])
            rows.append(tuple(row))
        tables[ch] = tuple(rows)
    ns[flip, 6] = np.nan
    corr = np.corrcoef(ns[~flip].T)
    seq, frame, ident = obs.l_seq[lab], obs.l_frame[lab], obs.l_id[lab]
    pers = {name: fit_persistence([ns[:, k] for k in ks], seq, frame, ident)
            for name, ks in (("xy", (0, 1)), ("z", (2,)), ("size", (3, 4, 5)), ("yaw", (6,)))}
    kappa, pers_v, vol_fit = fit_volatility(ns, seq, frame, ident,
                                            [pers[g] for g in CHANNEL_GROUPS], corr)
    scale = _error_scale(obs, d, lab, tables, corr, si, vi, (ax, bx, ay, by), flip,
                         kappa=kappa)
    summary = {"bias_x_m": float(bias[0]), "bias_y_m": float(bias[1]),
               "bias_z_m": float(dz.mean()), "sigma_z_m": float(dz.std()),
               "size_bias": [float(x) for x in rel.mean(axis=0)],
               "size_sigma": [float(x) for x in rel.std(axis=0)],
               "yaw_sigma_rad": float(np.sqrt(np.mean(dy[~flip] ** 2))),
               "robust_sigma_x_m": float(_robust_sd(res_xy[:, 0])),
               "robust_sigma_y_m": float(_robust_sd(res_xy[:, 1])),
               "error_scale_boxes": list(scale["n"]),
               "mean_iou_real_by_range": list(scale["real_iou"]),
               "mean_iou_drawn_by_range": list(scale["drawn_iou"]),
               **vol_fit}
    return Localisation(
        var_x_m2=ax, var_x_r2=bx, var_y_m2=ay, var_y_r2=by,
        dt_var_x=float(sq[:, 0].mean()), dt_var_y=float(sq[:, 1].mean()),
        level_edges=ERROR_LEVEL_EDGES, visible_edges=ERROR_VISIBLE_EDGES, tables=tables,
        n=counts, yaw_flip_prob=float(flip.mean()), error_scale=scale["pooled"],
        error_scale_range_edges_m=scale["edges"] if scale["by_range"] else (),
        error_scale_by_range=scale["by_range"],
        correlation=tuple(tuple(round(float(x), 4) for x in row) for row in corr),
        persistence_xy=pers["xy"], persistence_z=pers["z"], persistence_size=pers["size"],
        persistence_yaw=pers["yaw"], summary=summary, volatility=kappa,
        persistence_volatility=pers_v)


CHANNEL_GROUPS = ("xy", "xy", "z", "size", "size", "size", "yaw")   # persistence per channel
VOL_LAGS = (1, 2, 5, 10, 20)     # [frames] lags of the magnitudes' autocorrelation
VOL_DRAWS = 10000


def _magnitude_moments(ns, pairs_of) -> np.ndarray:
    """The moments `fit_volatility` matches: corr(|n_t|, |n_t+lag|) per channel and lag
    (pairs_of(channel, lag) -> index pairs), then the lag-0 correlations of the channels'
    magnitudes (upper triangle)."""
    k = ns.shape[1]
    out = []
    for lag in VOL_LAGS:
        for c in range(k):
            i, j = pairs_of(c, lag)
            out.append(np.corrcoef(np.abs(ns[i, c]), np.abs(ns[j, c]))[0, 1] if i.size >= 10
                       else np.nan)
    ok = np.all(np.isfinite(ns), axis=1)
    m = np.corrcoef(np.abs(ns[ok]).T)
    out += list(m[np.triu_indices(k, 1)])
    return np.asarray(out)


def fit_volatility(ns, seq, frame, ident, persistence, corr):
    """(κ, persistence of v, summary) of Localisation.volatility: the real errors' normal
    scores (within their class tables) are more alike in size from frame to frame, and across
    channels, than the signed copula gives (CasA: |x| lag-1 correlation 0.58 where a Gaussian
    of its signed 0.74 gives about 0.50; |yaw| 0.52 for a signed 0.52). The model's moments —
    corr(|n_t|, |n_t+lag|) per channel at VOL_LAGS and the lag-0 correlations of the channels'
    magnitudes, n the normal score Φ⁻¹(volatile_cdf(exp(κ v) e, κ)) clipped as the data's —
    are drawn (common random numbers, the channels' own persistence and copula) and matched to
    the data's by least squares over κ and v's AR(1) ρ."""
    from scipy.optimize import minimize

    from sim.sensor.fitted import volatile_cdf

    def pairs_of(c, lag):
        return _consecutive(seq, frame, ident, np.isfinite(ns[:, c]), lag)

    real = _magnitude_moments(ns, pairs_of)
    ok = np.isfinite(real)
    k = ns.shape[1]
    rng = np.random.default_rng(0)
    chol = np.linalg.cholesky(np.asarray(corr, float))
    z0 = rng.standard_normal((VOL_DRAWS, k)) @ chol.T
    zn = rng.standard_normal((VOL_DRAWS, k)) @ chol.T
    v0, vn = rng.standard_normal(VOL_DRAWS), rng.standard_normal(VOL_DRAWS)
    acf = np.array([[p.acf(lag) for p in persistence] for lag in VOL_LAGS])   # (lags, k)
    clip = float(ndtri(0.995))

    def model(th) -> np.ndarray:
        kappa, rho = float(th[0]), float(th[1])

        def score(z, v):
            return np.clip(ndtri(np.clip(volatile_cdf(np.exp(kappa * v)[:, None] * z, kappa),
                                         1e-12, 1 - 1e-12)), -clip, clip)
        n0 = score(z0, v0)
        out = []
        for li, lag in enumerate(VOL_LAGS):
            a = acf[li][None, :]
            z1 = a * z0 + np.sqrt(1 - a * a) * zn
            r = rho ** lag
            n1 = score(z1, r * v0 + math.sqrt(1 - r * r) * vn)
            for c in range(k):
                out.append(np.corrcoef(np.abs(n0[:, c]), np.abs(n1[:, c]))[0, 1])
        m = np.corrcoef(np.abs(n0).T)
        return np.asarray(out + list(m[np.triu_indices(k, 1)]))

    def loss(th) -> float:
        if not (0.0 <= th[0] <= 1.5 and 0.0 <= th[1] <= 0.999):
            return 1e9
        return float(np.sum((model(th) - real)[ok] ** 2))

    grid = [(kk, rr) for kk in (0.05, 0.25, 0.5) for rr in (0.9, 0.99)]
    start = min(grid, key=loss)
    best = minimize(loss, np.asarray(start, float), method="Nelder-Mead",
                    options={"xatol": 5e-3, "fatol": 1e-6, "maxiter": 40})
    kappa, rho = (round(float(x), 4) for x in best.x)
    if kappa < 0.02:
        kappa = 0.0
    fitted = model((kappa, rho))
    nl = len(VOL_LAGS) * k
    summary = {"magnitude_lag1_real": [round(float(x), 3) for x in real[:k]],
               "magnitude_lag1_drawn": [round(float(x), 3) for x in fitted[:k]],
               "magnitude_cross_mean_real": round(float(np.nanmean(real[nl:])), 3),
               "magnitude_cross_mean_drawn": round(float(np.mean(fitted[nl:])), 3)}
    return kappa, Persistence(weight_slow=1.0, rho_slow=rho, rho_fast=0.0) if kappa else STILL, \
        summary


def _iou_at(obs, ll, err, var, calib, size, scale) -> np.ndarray:
    """(n_draws, len(ll)) 2D IoU with the labels' own boxes of the label boxes `ll` moved by
    the drawn errors `err` (n_draws, len(ll), 7) times `scale` (a number or one per box)."""
    from sim.replay import image_boxes

    scale = np.broadcast_to(np.asarray(scale, float), (ll.size,))
    r = obs.l_r[ll]
    ax, bx, ay, by = var
    side = np.where(obs.l_xyz[ll, 1] >= 0, 1.0, -1.0)
    out = np.empty(err.shape[:2])
    for n in range(err.shape[0]):
        e = err[n] * scale[:, None]
        xyz = obs.l_xyz[ll].copy()
        xyz[:, 0] += np.sqrt(ax + bx * r * r) * e[:, 0]
        xyz[:, 1] += side * np.sqrt(ay + by * r * r) * e[:, 1]
        xyz[:, 2] += e[:, 2]
        lwh = obs.l_lwh[ll] * np.maximum(1 + e[:, 3:6], 0.05)
        yaw = obs.l_yaw[ll] + side * e[:, 6]
        box = np.zeros((ll.size, 4))
        for s in calib:
            m = obs.l_seq[ll] == s
            box[m] = image_boxes(xyz[m], lwh[m], yaw[m], calib[s], size[s])
        out[n] = _iou_rows(box, obs.l_box2d[ll])
    return out


ERROR_SCALE_RANGE_EDGES = (0.0, 20.0, 40.0, 60.0)   # [m] lower edges: error_scale by range
ERROR_SCALE_MIN = 100                               # boxes for a bin's own scale
ERROR_SCALE_BOUNDS = (0.2, 3.0)


def _error_scale(obs, d, lab, tables, corr, si, vi, var, flip, n_draws: int = 2,
                 edges=ERROR_SCALE_RANGE_EDGES, kappa: float = 0.0) -> dict:
    """The factor on the tables' errors at which boxes drawn from them meet the labels' 2D
    boxes as the real detections do (mean IoU over the true positives KITTI's evaluation
    counts; the mean IoU is the integral of the share of boxes above each IoU threshold):
    `pooled` over all of them, and `by_range` per range bin of `edges` (of the label box; a bin
    with fewer than ERROR_SCALE_MIN boxes takes the pooled one), with each bin's box count `n`,
    real mean IoU and drawn mean IoU at its scale.

    The residuals are detection − label: they hold the label's own error too, which a replay
    (truth = the labels) would count twice — once in its truth, once in the drawn error —
    while the label's 2D box, drawn in the image, is nearer the car than its 3D box's
    projection. Matching the real IoU against it takes the second count out. Per range bin,
    because a real detector's box sits better on a near car's image and worse on a far one's
    than the tables' range model (σ(r) for x and y, none for the rest) gives."""
    from scipy.optimize import brentq

    from sim.io.kitti import read_calib
    from sim.truth.kitti import image_size

    ok = (obs.l_trunc[lab] == 0) & (obs.l_occ[lab] <= 2) & (obs.d_score[d] > 0) & ~flip
    nb = len(edges)
    if ok.sum() < 50:
        return {"pooled": 1.0, "by_range": (), "edges": tuple(edges), "n": (),
                "real_iou": (), "drawn_iou": ()}
    dd, ll = d[ok], lab[ok]
    calib, size = {}, {}
    for s in np.unique(obs.l_seq[ll]):
        c = read_calib(_calib_file(int(s)))
        calib[s], size[s] = c, image_size(c, np.zeros((0, 4)))
    real = _iou_rows(obs.d_box2d[dd], obs.l_box2d[ll])
    chol = np.linalg.cholesky(corr)
    rng = np.random.default_rng(0)
    e = rng.standard_normal((n_draws, ok.sum(), 7)) @ chol.T
    if kappa > 0:       # the latents' shared per-object scale (Localisation.volatility)
        from sim.sensor.fitted import volatile_cdf

        v = rng.standard_normal((n_draws, ok.sum(), 1))
        u = volatile_cdf(np.exp(kappa * v) * e, kappa)
    else:
        u = ndtr(e)
    err = np.empty_like(u)
    for i in range(len(ERROR_LEVEL_EDGES)):
        for j in range(len(ERROR_VISIBLE_EDGES)):
            m = (si[ok] == i) & (vi[ok] == j)
            for k, ch in enumerate(ERROR_CHANNELS):
                err[:, m, k] = np.interp(u[:, m, k], _LEV, tables[ch][i][j])
    b = np.clip(np.searchsorted(np.asarray(edges), obs.l_r[ll], side="right") - 1, 0, nb - 1)
    lo, hi = ERROR_SCALE_BOUNDS

    def solve(m) -> float:
        target = float(real[m].mean())

        def gap(x):
            return float(_iou_at(obs, ll[m], err[:, m], var, calib, size, x).mean()) - target
        if gap(lo) <= 0:
            return lo
        if gap(hi) >= 0:
            return hi
        return round(float(brentq(gap, lo, hi, xtol=1e-3)), 4)

    pooled = solve(np.ones(ll.size, bool))
    scales, n = [], []
    for k in range(nb):
        m = b == k
        n.append(int(m.sum()))
        scales.append(solve(m) if m.sum() >= ERROR_SCALE_MIN else pooled)
    drawn = _iou_at(obs, ll, err, var, calib, size, np.asarray(scales)[b]).mean(axis=0)
    return {"pooled": pooled, "by_range": tuple(scales), "edges": tuple(float(e) for e in edges),
            "n": tuple(n),
            "real_iou": tuple(round(float(real[b == k].mean()), 4) if n[k] else 0.0
                              for k in range(nb)),
            "drawn_iou": tuple(round(float(drawn[b == k].mean()), 4) if n[k] else 0.0
                               for k in range(nb))}


def _calib_file(seq: int) -> Path:
    from sim.io import vendored

    return vendored.CALIB / f"{seq:04d}.txt"


def _iou_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of 2D boxes a[i] and b[i]."""
    iw = np.clip(np.minimum(a[:, 2], b[:, 2]) - np.maximum(a[:, 0], b[:, 0]), 0, None)
    ih = np.clip(np.minimum(a[:, 3], b[:, 3]) - np.maximum(a[:, 1], b[:, 1]), 0, None)
    inter = iw * ih
    union = (a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1]) + (b[:, 2] - b[:, 0]) * \
        (b[:, 3] - b[:, 1]) - inter
    return inter / np.maximum(union, 1e-9)


def _robust_sd(x) -> float:
    x = np.asarray(x, float)
    return float(1.4826 * np.median(np.abs(x - np.median(x)))) if x.size else 0.0


def _normal_scores(table, x) -> np.ndarray:
    return ndtri(np.clip(cdf(table, x), 0.005, 0.995))


# ----------------------------------------------------------------------------------------
# false boxes

def link_runs(seq, frame, xy, gate: float, max_gap: int) -> np.ndarray:
    """Run id of each false box: linked frame to frame by Hungarian assignment on the BEV
    distance to where each run is predicted (its last box moved on by its last displacement
    per frame: without ego poses a static object drifts through the sensor frame at the ego's
    speed), within `gate` [m], runs last seen at most max_gap + 1 frames before."""
    from scipy.optimize import linear_sum_assignment

    run = np.full(seq.size, -1, np.int64)
    order = np.lexsort((frame, seq))
    nxt = 0
    s_o, f_o = seq[order], frame[order]
    bounds = np.flatnonzero(np.r_[True, (np.diff(s_o) != 0) | (np.diff(f_o) != 0), True])
    act = {"run": [], "xy": [], "vel": [], "last": []}
    act_seq = None
    for a, b in zip(bounds[:-1], bounds[1:]):
        idx = order[a:b]
        sq, fr = int(s_o[a]), int(f_o[a])
        if sq != act_seq:
            act, act_seq = {"run": [], "xy": [], "vel": [], "last": []}, sq
        keep = [i for i, t in enumerate(act["last"]) if fr - t <= max_gap + 1]
        act = {k: [v[i] for i in keep] for k, v in act.items()}
        taken = np.full(idx.size, -1)
        if act["run"]:
            gap = fr - np.asarray(act["last"], float)
            pred = np.asarray(act["xy"]) + np.asarray(act["vel"]) * gap[:, None]
            dist = np.linalg.norm(pred[:, None] - xy[idx][None], axis=2)
            ri, ci = linear_sum_assignment(np.where(dist <= gate, dist, 1e6))
            ok = dist[ri, ci] <= gate
            taken[ci[ok]] = ri[ok]
        for c, i in enumerate(idx):
            if taken[c] >= 0:
                k = taken[c]
                run[i] = act["run"][k]
                act["vel"][k] = (xy[i] - act["xy"][k]) / (fr - act["last"][k])
                act["xy"][k], act["last"][k] = xy[i], fr
            else:
                run[i] = nxt
                for key, v in (("run", nxt), ("xy", xy[i]), ("vel", np.zeros(2)), ("last", fr)):
                    act[key].append(v)
                nxt += 1
    return run


HEAD_START_EDGES = (0.0, 20.0, 40.0, 60.0)   # [m] lower edges, range of the label's first box
HEAD_START_MIN = 20                           # head starts for a bin's own length table


def head_start_of(det_dir, sequences, labels_dir, calib_dir, preset: str,
                  return_where: bool = False):
    """Per Car label track that does not begin in frame 0: (range of its first box [m], head
    start [frames], 0 for none). Linked as sim.eval.assa_gap links them: the tracker (the
    preset, variant robmot) is stepped over the detections, and the head start is the number
    of frames by which the track holding the label's first held detection was born before
    the label's first frame."""
    from sim.eval import assa_gap as ag

    lf = ag.life(det_dir, preset, sequences, labels=Path(labels_dir), calib=Path(calib_dir),
                 config=ag.tracker_config(preset))
    r0, head, where = [], [], []
    for rows in ag._tracks_of(lf, lf.car):
        f0 = int(lf.frame[rows[0]])
        if f0 == 0:
            continue                      # a label track from frame 0 cannot show one
        held = np.flatnonzero(lf.track[rows] >= 0)
        h = f0 - int(lf.track_birth[rows[held[0]]]) if held.size else 0
        r0.append(float(lf.r[rows[0]]))
        head.append(max(h, 0))
        where.append((int(lf.seq[rows[0]]), int(lf.label[rows[0]]), f0))
    if return_where:
        return np.asarray(r0, float), np.asarray(head, np.int64), where
    return np.asarray(r0, float), np.asarray(head, np.int64)


HEAD_START_DC_FRAMES = 3      # pre-label frames whose nearest box says if DontCare covers it


def head_start_dontcare(obs: Observations, head, where, frames: int = HEAD_START_DC_FRAMES,
                        gate: float = 2.0) -> tuple[float, int]:
    """(share, head starts behind it): per head start (head > 0; `where` = (sequence, label
    id, first frame f0) as head_start_of gives them), the share of its first `frames`
    pre-label frames whose detection nearest the label's first box (within gate + 0.5 m per
    frame back) lies in a DontCare region; averaged over the head starts with such a box."""
    shares = []
    for h, (s, ident, f0) in zip(head, where, strict=True):
        if h <= 0:
            continue
        li = np.flatnonzero((obs.l_seq == s) & (obs.l_id == ident) & (obs.l_frame == f0))
        if not li.size:
            continue
        cls = []
        for k in range(1, min(int(h), frames) + 1):
            idx = np.flatnonzero((obs.d_seq == s) & (obs.d_frame == f0 - k))
            if not idx.size:
                continue
            d = np.linalg.norm(obs.d_xyz[idx, :2] - obs.l_xy[li[0]], axis=1)
            j = int(np.argmin(d))
            if d[j] <= gate + 0.5 * k:
                cls.append(obs.d_class[idx[j]] == DONTCARE)
        if cls:
            shares.append(float(np.mean(cls)))
    return (float(np.mean(shares)) if shares else 0.0), len(shares)


def fit_head_start(r0, head, preset: str, edges=HEAD_START_EDGES,
                   min_heads: int = HEAD_START_MIN, dontcare_share: float = 0.0):
    """The profile's head_start section (see the module docstring) from `head_start_of`."""
    from sim.sensor.fitted import HeadStart

    r0, head = np.asarray(r0, float), np.asarray(head, np.int64)
    k = np.clip(np.searchsorted(np.asarray(edges), r0, side="right") - 1, 0, len(edges) - 1)
    has = head > 0
    pooled = tuple(float(x) for x in np.quantile(head[has], _LEV)) if has.any() \
        else tuple([1.0] * len(_LEV))
    share, n, n_heads, tables = [], [], [], []
    for b in range(len(edges)):
        m = k == b
        hb = head[m & has]
        n.append(int(m.sum()))
        n_heads.append(int(hb.size))
        share.append(float(hb.size / m.sum()) if m.any() else 0.0)
        tables.append(tuple(float(x) for x in np.quantile(hb, _LEV)) if hb.size >= min_heads
                      else pooled)
    return HeadStart(
        range_edges_m=tuple(float(e) for e in edges), share=tuple(share), n=tuple(n),
        lengths=tuple(tables), n_heads=tuple(n_heads),
        max_frames=int(head.max()) if has.any() else 1, min_heads=int(min_heads),
        method=f"fitted by robmot fit-profile on the profile's own sequences (source.sequences), "
               f"Car label tracks not beginning in frame 0: the RobMOT tracker (preset "
               f"{preset}, variant robmot) stepped over the detections; a head start is the "
               f"frames by which the track holding the label's first held detection was born "
               f"before the label's first frame (sim.eval.assa_gap.head_starts); "
               f"dontcare_share: head_start_dontcare, the share of a head start's first "
               f"{HEAD_START_DC_FRAMES} pre-label frames whose nearest detection lies in a "
               f"DontCare region, averaged", dontcare_share=round(float(dontcare_share), 4))


GHOST_LENGTH_BANDS = (2, 4, 11, 31)     # [frames] lower edges of run-length bands
GHOST_SCORE_BANDS = (0.0, 0.5, 0.9)      # bands of a run's mean-score rank in its length band


def _place(idx, obs: Observations) -> Place:
    if idx.size == 0:
        return Place(PLACE_EDGES, tuple([1.0 / (len(PLACE_EDGES) - 1)] * (len(PLACE_EDGES) - 1)),
                     tuple([1.0 / BEARING_BINS] * BEARING_BINS), (4.0, 1.7, 1.5), (0.3, 0.1, 0.1),
                     -0.8, 0.3)
    r = np.hypot(obs.d_xyz[idx, 0], obs.d_xyz[idx, 1])
    top = max(PLACE_EDGES[-1], math.ceil(r.max()))
    edges = PLACE_EDGES[:-1] + (float(top),)
    h = np.histogram(np.clip(r, 0, top), bins=edges)[0].astype(float)
    b = np.histogram(obs.d_bearing_share[idx], bins=BEARING_BINS, range=(0, 1))[0].astype(float)
    return Place(range_edges_m=edges, range_p=tuple(h / h.sum()), bearing_p=tuple(b / b.sum()),
                 size_mean_m=tuple(map(float, obs.d_lwh[idx].mean(axis=0))),
                 size_sd_m=tuple(map(float, obs.d_lwh[idx].std(axis=0))),
                 z_mean_m=float(obs.d_xyz[idx, 2].mean()), z_sd_m=float(obs.d_xyz[idx, 2].std()))


def head_start_runs(obs: Observations, fb: np.ndarray, run: np.ndarray, link_gate: float,
                    max_gap: int) -> np.ndarray:
    """Per false run (ids of `run`, the runs of the false boxes `fb`): it is the head start of
    a Car label track — its last box at most max_gap + 1 frames before the first frame f0 > 0
    of the track's label, and, moved on at the run's last displacement per frame, within
    `link_gate` [m] of the label's first box. Such boxes are the real car seen before KITTI
    labels it: a replay draws them from the car itself (the profile's head_start), so they are
    no false boxes of the profile. Each label start takes its nearest candidate run."""
    n_runs = int(run.max()) + 1 if run.size else 0
    out = np.zeros(n_runs, bool)
    if not n_runs:
        return out
    car = np.flatnonzero(obs.l_kind == "Car")
    key = obs.l_seq[car].astype(np.int64) * (1 << 32) + obs.l_id[car].astype(np.int64)
    order = np.lexsort((obs.l_frame[car], key))
    k_o = key[order]
    first = car[order[np.r_[True, k_o[1:] != k_o[:-1]]]]
    first = first[obs.l_frame[first] > 0]
    # each run's last box and its last displacement per frame
    o = np.lexsort((obs.d_frame[fb], run))
    r_o, i_o = run[o], fb[o]
    end = np.flatnonzero(np.r_[r_o[1:] != r_o[:-1], True])
    last = i_o[end]
    prev_ok = (end > 0) & (np.r_[-1, r_o][end] == r_o[end])
    prev = np.where(prev_ok, i_o[np.maximum(end - 1, 0)], last)
    dt = np.maximum(obs.d_frame[last] - obs.d_frame[prev], 1)
    vel = (obs.d_xyz[last, :2] - obs.d_xyz[prev, :2]) / dt[:, None]
    rid = r_o[end]
    by_seq: dict = {}
    for j, i in enumerate(last):
        by_seq.setdefault(int(obs.d_seq[i]), []).append(j)
    for li in first:
        cand = by_seq.get(int(obs.l_seq[li]))
        if not cand:
            continue
        cand = np.asarray(cand)
        gap = obs.l_frame[li] - obs.d_frame[last[cand]]
        ok = (gap >= 1) & (gap <= max_gap + 1) & ~out[rid[cand]]
        if not ok.any():
            continue
        c = cand[ok]
        pred = obs.d_xyz[last[c], :2] + vel[c] * gap[ok][:, None]
        dist = np.linalg.norm(pred - obs.l_xy[li], axis=1)
        if dist.min() <= link_gate:
            out[rid[c[np.argmin(dist)]]] = True
    return out


def fit_false_boxes(obs: Observations, link_gate: float, max_gap: int,
                    exclude_head_start: bool = False):
    """The false_boxes section; with `exclude_head_start`, the runs `head_start_runs` finds
    are left out of every statistic (the profile's head_start draws them)."""
    fb = np.flatnonzero(obs.d_class == FALSE)
    nf = max(obs.frames, 1)
    run = link_runs(obs.d_seq[fb], obs.d_frame[fb], obs.d_xyz[fb, :2], link_gate, max_gap)
    n_head_runs = n_head_boxes = 0
    if exclude_head_start and run.size:
        head = head_start_runs(obs, fb, run, link_gate, max_gap)
        keep = ~head[run]
        n_head_runs, n_head_boxes = int(head.sum()), int((~keep).sum())
        fb, run = fb[keep], run[keep]
        run = np.unique(run, return_inverse=True)[1].astype(np.int64)
    n_runs = int(run.max()) + 1 if run.size else 0
    first = np.full(n_runs, np.iinfo(np.int64).max)
    last = np.full(n_runs, -1)
    np.minimum.at(first, run, obs.d_frame[fb])
    np.maximum.at(last, run, obs.d_frame[fb])
    count = np.bincount(run, minlength=n_runs)
    length = last - first + 1
    single = length[run] == 1
    clutter, ghost = fb[single], fb[~single]
    g_runs = np.flatnonzero(length >= 2)
    g_run = run[~single]                      # the run of each ghost box
    start_mask = obs.d_frame[ghost] == first[g_run]
    starts, start_run = ghost[start_mask], g_run[start_mask]
    g_scores = obs.d_score[ghost]
    # runs by their mean score level (rank among the ghost runs of the boxes' pooled table)
    pooled = _quantile_table(g_scores)
    level = cdf(pooled, g_scores)
    run_mean = np.bincount(g_run, weights=level, minlength=n_runs) / np.maximum(count, 1)
    # classes: run-length band x band of the run's mean-score rank within its length band
    lband = np.clip(np.searchsorted(GHOST_LENGTH_BANDS, length, side="right") - 1, 0,
                    len(GHOST_LENGTH_BANDS) - 1)
    run_class = np.zeros(n_runs, np.int64)
    for b in range(len(GHOST_LENGTH_BANDS)):
        rb = g_runs[lband[g_runs] == b]
        rank = (np.argsort(np.argsort(run_mean[rb], kind="stable"), kind="stable") + 0.5) / \
            max(rb.size, 1)
        sband = np.clip(np.searchsorted(GHOST_SCORE_BANDS, rank, side="right") - 1, 0,
                        len(GHOST_SCORE_BANDS) - 1)
        run_class[rb] = b * len(GHOST_SCORE_BANDS) + sband
    classes, gz = [], np.zeros(ghost.size)
    for c in range(len(GHOST_LENGTH_BANDS) * len(GHOST_SCORE_BANDS)):
        rc = g_runs[run_class[g_runs] == c]
        boxes = ghost[run_class[g_run] == c]
        hist = np.bincount(np.minimum(length[rc], GHOST_LENGTH_BINS + 1) - 2,
                           minlength=GHOST_LENGTH_BINS).astype(float)
        tail = length[rc][length[rc] >= GHOST_LENGTH_BINS + 1]
        inner = rc[length[rc] >= 3]
        table = _quantile_table(obs.d_score[boxes]) if boxes.size else pooled
        m = run_class[g_run] == c
        gz[m] = _normal_scores(table, g_scores[m])
        classes.append(GhostClass(
            share=rc.size / max(g_runs.size, 1),
            lengths=tuple(hist / hist.sum()) if hist.sum() else
            tuple([1.0] + [0.0] * (GHOST_LENGTH_BINS - 1)),
            tail_mean=float(tail.mean()) if tail.size else float(GHOST_LENGTH_BINS + 1),
            appear_prob=float((count[inner] - 2).sum() / max((length[inner] - 2).sum(), 1))
            if inner.size else 1.0,
            scores=table,
            place=_place(starts[np.isin(start_run, rc)], obs) if rc.size >= 20
            else _place(starts, obs)))
    rho_g = fit_persistence([gz], obs.d_seq[ghost], obs.d_frame[ghost], g_run) \
        if ghost.size else STILL
    fov = sum(w * n for w, n in obs.fov_deg) / max(sum(n for _, n in obs.fov_deg), 1)
    out = FalseBoxes(
        fov_deg=float(fov), link_gate_m=link_gate, max_gap=max_gap,
        clutter_per_frame=clutter.size / nf, clutter_scores=_quantile_table(obs.d_score[clutter]),
        clutter_place=_place(clutter, obs),
        ghost_births_per_frame=g_runs.size / nf, ghost_classes=tuple(classes),
        ghost_persistence=rho_g,
        dontcare_per_frame=float((obs.d_class == DONTCARE).sum() / nf))
    return out, {"runs": n_runs, "ghost_runs": int(g_runs.size), "false_boxes": int(fb.size),
                 "run_length": length, "run_count": count, "head_start_runs": n_head_runs,
                 "head_start_boxes": n_head_boxes}


def fit_duplicates(obs: Observations) -> Duplicates:
    dup = np.flatnonzero(obs.d_class == DUPLICATE)
    matched = np.flatnonzero(np.isin(obs.d_class, (TRUE, OTHER)))
    if dup.size == 0:
        return Duplicates(prob=0.0, offset_sigma_m=0.0, scores=_quantile_table(obs.d_score[matched]))
    first = obs.l_det[obs.d_label[dup]]
    off = obs.d_xyz[dup, :2] - obs.d_xyz[first, :2]
    return Duplicates(prob=float(dup.size / max(matched.size, 1)),
                      offset_sigma_m=float(np.sqrt(np.mean(off ** 2))),
                      scores=_quantile_table(obs.d_score[dup]))


# ----------------------------------------------------------------------------------------
# the whole fit

def fit_profile(labels_dir, det_dir, calib_dir=None, split: str = "train-minus-val",
                name: str | None = None, gate: float = 2.0, link_gate: float = 1.5,
                max_gap: int = 2, command: str = "", head_start_preset=None
                ) -> tuple[FittedProfile, dict]:
    """(profile, report) fitted on the split's sequences (a split name or a list).
    `head_start_preset`: the tracker preset the head start is linked with (None: the
    profile's name when it names a preset, else no head_start section; False: none)."""
    from sim.eval.splits import label_sequences, resolve_split
    from sim.io import vendored
    from sim.io.kitti import sequence_files, sequence_name

    t0 = time.perf_counter()
    labels_dir = Path(labels_dir)
    calib_dir = Path(calib_dir) if calib_dir is not None else vendored.CALIB
    if not calib_dir.is_dir():
        raise UserError(f"{calib_dir}: calibration folder not found")
    if not gate > 0 or not link_gate > 0 or max_gap < 0:
        raise UserError("--gate and --link-gate: expected distances > 0 m; --max-gap >= 0")
    seqs = resolve_split(split, list(label_sequences(labels_dir)), str(labels_dir))
    have = {sequence_name(p) for p in sequence_files(det_dir, "detections")}
    missing = [s for s in seqs if s not in have]
    if missing:
        raise UserError(f"{det_dir}: no detections for sequence(s) {', '.join(missing)} of split "
                        f"{split} (pass --split with the sequences it has)")
    obs = collect(labels_dir, det_dir, calib_dir, seqs, gate)
    n_true = int((obs.d_class == TRUE).sum())
    if n_true < 10:
        raise UserError(f"{det_dir}: {n_true} detections matched a labelled Car within {gate:g} m "
                        f"on split {split}: nothing to fit (wrong calibration or folders?)")
    crop_y = float(math.ceil(np.abs(obs.d_xyz[:, 1]).max())) if len(obs.d_xyz) else 40.0
    detection, kind_n = fit_detection(obs, crop_y)
    d = np.flatnonzero(obs.d_class == TRUE)
    lab = obs.d_label[d]
    tables, counts_s, zs = fit_scores(obs.d_score[d], obs.l_r[lab], obs.l_v[lab])
    scores = TrueScores(range_edges_m=SCORE_RANGE_EDGES, visible_edges=SCORE_VISIBLE_EDGES,
                        quantiles=tables, n=counts_s,
                        persistence=fit_persistence([zs], obs.l_seq[lab], obs.l_frame[lab],
                                                    obs.l_id[lab]),
                        pairs=n_true)
    head_start = None
    preset = name or Path(det_dir).name
    if head_start_preset is not False:
        preset = head_start_preset or preset
        from robmot.config import PRESETS

        if preset in PRESETS:     # a detector the tracker has a preset for (casa, pointrcnn..)
            r0, head, where = head_start_of(det_dir, seqs, labels_dir, calib_dir, preset,
                                            return_where=True)
            head_start = fit_head_start(r0, head, preset,
                                        dontcare_share=head_start_dontcare(obs, head, where)[0])
    false_boxes, runs = fit_false_boxes(obs, link_gate, max_gap,
                                        exclude_head_start=head_start is not None)
    counts = {c: int((obs.d_class == k).sum()) for c, k in
              (("true", TRUE), ("other_vehicle", OTHER), ("duplicate", DUPLICATE),
               ("dontcare", DONTCARE), ("false", FALSE))}
    source = {
        "summary": f"fitted by robmot fit-profile on {len(seqs)} labelled KITTI sequences "
                   f"({obs.frames} frames, split {split}): {n_true} true positives",
        "command": command, "detections": _shown(det_dir), "labels": _shown(labels_dir),
        "calib": _shown(calib_dir), "split": split, "sequences": list(seqs),
        "frames": obs.frames, "label_boxes": {"Car": int((obs.l_kind == "Car").sum()), **kind_n},
        "detections_by_class": counts, "match_gate_m": gate,
        "truth_classes": list(VEHICLE_TYPES),
        "geometry": "sim.truth.kitti + sensor view: source, occlusion: height, 1440 bins",
        "false_runs": {"runs": runs["runs"], "ghost_runs": runs["ghost_runs"],
                       **({"head_start_runs_left_out": runs["head_start_runs"],
                           "head_start_boxes_left_out": runs["head_start_boxes"]}
                          if head_start is not None else {})}}
    prof = FittedProfile(name=name or Path(det_dir).name, source=source, detection=detection,
                         true_scores=scores, localisation=fit_localisation(obs, ndtr(zs)),
                         false_boxes=false_boxes, duplicates=fit_duplicates(obs),
                         head_start=head_start)
    report = {"seconds": time.perf_counter() - t0, "obs": obs, "runs": runs}
    return prof, report


def _shown(p) -> str:
    from sim.base.paths import REPO_ROOT

    p = Path(p).resolve()
    try:
        return str(p.relative_to(REPO_ROOT.resolve()))
    except ValueError:
        return p.name


# ----------------------------------------------------------------------------------------
# VirConv: no detections in this project, so its profile is derived, not fitted

def derive_virconv(pv: FittedProfile) -> FittedProfile:
    """VirConv's profile from PV-RCNN's (both OpenPCDet, logit scores): the paper's VirConv D_t
    is about half of PV-RCNN's (appendix presets), so the position errors' variances are
    scaled by the presets' ratio per axis; it scores true positives 0.5 higher and emits a
    quarter fewer false boxes. Everything else is PV-RCNN's. Derived, not fitted."""
    from dataclasses import replace

    from robmot.config import PRESETS

    kx = PRESETS["virconv"]["dt_var_x"] / PRESETS["pvrcnn"]["dt_var_x"]
    ky = PRESETS["virconv"]["dt_var_y"] / PRESETS["pvrcnn"]["dt_var_y"]
    loc = replace(pv.localisation, var_x_m2=pv.localisation.var_x_m2 * kx,
                  var_x_r2=pv.localisation.var_x_r2 * kx,
                  var_y_m2=pv.localisation.var_y_m2 * ky, var_y_r2=pv.localisation.var_y_r2 * ky,
                  dt_var_x=pv.localisation.dt_var_x * kx, dt_var_y=pv.localisation.dt_var_y * ky)
    ts = pv.true_scores
    floor = min(t[0] for row in ts.quantiles for t in row)
    shifted = tuple(tuple(tuple(max(floor, q + 0.5) for q in t) for t in row)
                    for row in ts.quantiles)
    fb = pv.false_boxes
    fb = replace(fb, clutter_per_frame=0.75 * fb.clutter_per_frame,
                 ghost_births_per_frame=0.75 * fb.ghost_births_per_frame,
                 dontcare_per_frame=0.75 * fb.dontcare_per_frame)
    source = {"summary": "derived from the PV-RCNN profile (VirConv has no detections in this "
                         "project): position error variances x (preset D_t ratio "
                         f"{kx:.3f} / {ky:.3f}), true-positive scores +0.5, false boxes x 0.75",
              "derived_from": pv.path and Path(pv.path).name or "pvrcnn",
              "pvrcnn_source": pv.source.get("summary", "")}
    return replace(pv, name="virconv", source=source, localisation=loc,
                   true_scores=replace(ts, quantiles=shifted), false_boxes=fb, path="")
