"""The life of a track: every labelled vehicle box of a detections folder, matched to a
detection as `robmot fit-profile` matches them (sim.fit.observations.collect), and what the
RobMOT tracker (the detector's appendix preset, variant `robmot`) stepped over the same boxes
frame by frame made of it: missed, dropped by the observational gate, held by an unconfirmed
track, or reported; the track holding it, that track's birth and confirmation, the cause of a
re-birth (`life`, `Life`). The profile fit's head start (sim.fit.head_start) and the diagnostic
sim.eval.assa_gap read it; `tracks_of` splits it into label tracks, `head_starts` gives each
label track's head start.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robmot import Tracker
from robmot.config import VARIANTS, preset
from robmot.types import Detections
from sim.fit.observations import collect, sequence_file
from sim.io import vendored
from sim.io.kitti import load_sequence

REBIRTH_CAUSES = ("deleted", "alive_unconfirmed_gate", "alive_unconfirmed_assoc",
                  "alive_confirmed_gate", "alive_confirmed_assoc")


@dataclass
class Life:
    """One row per labelled vehicle box (struct of arrays), in sequence and frame order."""

    seq: np.ndarray          # sequence number
    frame: np.ndarray
    label: np.ndarray        # KITTI track id of the label
    car: np.ndarray          # KITTI type Car
    r: np.ndarray            # range [m]
    det: np.ndarray          # matched detection (row of the sequence's file) or -1
    score: np.ndarray        # its score (nan when missed)
    err: np.ndarray          # (N,2) detection − label, LiDAR x/y [m] (nan when missed)
    iou: np.ndarray          # 2D box IoU of the detection with the label (nan when missed)
    err_box: np.ndarray      # (N,5) |z error| [m], |relative l, w, h error|, |yaw error| [rad]
                             # (heading flips folded), nan when missed
    track: np.ndarray        # id of the track holding the detection, -1 (missed or gated out)
    born: np.ndarray         # that track was born on this detection
    track_birth: np.ndarray  # the frame that track was born in (-1 without a track)
    confirmed: np.ndarray    # that track is confirmed by this frame
    reported: np.ndarray     # the online tracker outputs it this frame
    cause: np.ndarray        # re-birth cause (index into REBIRTH_CAUSES) or -1
    latency: np.ndarray      # frames from the track's birth to its confirmation, at the
                             # confirming box (else -1)
    track_rows: dict         # (seq, track id) -> reported rows of that track (any label)

    def __len__(self) -> int:
        return int(self.seq.shape[0])


def tracker_config(detector: str, variant: str = "robmot", **overrides):
    return preset(detector, **VARIANTS[variant], **overrides)


def life(det_dir, detector: str, sequences, labels=None, calib=None, config=None) -> Life:
    """Label boxes of `sequences` matched to the detections of `det_dir`, and what the
    tracker (default: the detector's preset, variant robmot) made of each."""
    labels = labels or vendored.LABELS
    calib = calib or vendored.CALIB
    cfg = config or tracker_config(detector)
    obs = collect(labels, det_dir, calib, sequences)
    n = obs.l_seq.shape[0]
    out = dict(track=np.full(n, -1, np.int64), born=np.zeros(n, bool),
               confirmed=np.zeros(n, bool), reported=np.zeros(n, bool),
               cause=np.full(n, -1, np.int64), latency=np.full(n, -1, np.int64),
               det=np.full(n, -1, np.int64), track_birth=np.full(n, -1, np.int64))
    track_rows: dict = {}
    for seq in sequences:
        s = int(seq)
        dsel = np.flatnonzero(obs.d_seq == s)            # this sequence's detections in obs
        lsel = np.flatnonzero(obs.l_seq == s)
        _, boxes, _ = load_sequence(sequence_file(det_dir, seq, "detections"), calib)
        order = np.argsort(boxes.frame, kind="stable")  # obs detection k <-> file row order[k]
        n_frames = int(max(obs.l_frame[lsel].max(initial=-1),
                           boxes.frame.max(initial=-1)) + 1)
        cut = np.searchsorted(boxes.frame[order], np.arange(n_frames + 1))
        lab_cut = np.searchsorted(obs.l_frame[lsel], np.arange(n_frames + 1))
        tracker = Tracker(cfg)
        prev: dict = {}          # label id -> the last track that held its detection
        birth: dict = {}         # track id -> frame of birth
        seen_confirmed: set = set()   # tracks whose confirmation was counted
        for t in range(n_frames):
            rows = order[cut[t]:cut[t + 1]]
            tr = tracker.step(Detections(boxes.xyz[rows], boxes.lwh[rows], boxes.yaw[rows],
                                         boxes.score[rows]))
            ids, det_index = np.asarray(tr.ids), np.asarray(tr.det_index)
            confirmed = np.asarray(tr.confirmed)
            reported = np.asarray(tr.reported)
            prior = np.asarray(tr.xyz_pred)[:, :2]
            holder = np.full(rows.size, -1, np.int64)     # frame-local det -> track position
            holder[det_index[det_index >= 0]] = np.flatnonzero(det_index >= 0)
            new = set(int(i) for i in ids if int(i) not in birth)
            for i in new:
                birth[i] = t
            for i in ids[reported]:
                track_rows[(s, int(i))] = track_rows.get((s, int(i)), 0) + 1
            for li in lsel[lab_cut[t]:lab_cut[t + 1]]:
                g = obs.l_det[li]
                if g < 0:
                    continue
                k = int(np.searchsorted(dsel, g))          # position within the sequence
                local = k - cut[t]                         # its index in this frame
                out["det"][li] = order[k]
                p = holder[local]
                if p < 0:
                    continue                               # dropped by the gate
                tid = int(ids[p])
                out["track"][li] = tid
                out["confirmed"][li] = confirmed[p]
                out["reported"][li] = reported[p]
                is_new = birth[tid] == t
                out["track_birth"][li] = birth[tid]
                out["born"][li] = is_new
                lid = int(obs.l_id[li])
                old = prev.get(lid)
                if is_new and old is not None and old != tid:
                    q = np.flatnonzero(ids == old)
                    if q.size == 0:
                        cause = "deleted"
                    else:
                        q = int(q[0])
                        state = "confirmed" if confirmed[q] else "unconfirmed"
                        dist = float(np.hypot(*(boxes.xyz[order[k], :2] - prior[q])))
                        how = "gate" if dist > cfg.sigma else "assoc"
                        cause = f"alive_{state}_{how}"
                    out["cause"][li] = REBIRTH_CAUSES.index(cause)
                if confirmed[p] and tid not in seen_confirmed:
                    seen_confirmed.add(tid)
                    out["latency"][li] = t - birth[tid]
                prev[lid] = tid
    d = obs.l_det
    has = d >= 0
    score = np.full(n, np.nan)
    score[has] = obs.d_score[d[has]]
    err = np.full((n, 2), np.nan)
    err[has] = obs.d_xyz[d[has], :2] - obs.l_xyz[has, :2]
    iou = np.full(n, np.nan)
    iou[has] = box_iou(obs.d_box2d[d[has]], obs.l_box2d[has])
    err_box = np.full((n, 5), np.nan)
    err_box[has, 0] = np.abs(obs.d_xyz[d[has], 2] - obs.l_xyz[has, 2])
    err_box[has, 1:4] = np.abs(obs.d_lwh[d[has]] / obs.l_lwh[has] - 1)
    dyaw = np.mod(obs.d_yaw[d[has]] - obs.l_yaw[has] + np.pi / 2, np.pi) - np.pi / 2
    err_box[has, 4] = np.abs(dyaw)
    return Life(seq=obs.l_seq.astype(np.int64), frame=obs.l_frame.astype(np.int64),
                label=obs.l_id.astype(np.int64), car=obs.l_kind == "Car", r=obs.l_r,
                det=out["det"], score=score, err=err, iou=iou, err_box=err_box,
                track=out["track"], born=out["born"], track_birth=out["track_birth"],
                confirmed=out["confirmed"], reported=out["reported"], cause=out["cause"],
                latency=out["latency"], track_rows=track_rows)


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) IoU of 2D boxes a[i] and b[i] (x1, y1, x2, y2)."""
    iw = np.clip(np.minimum(a[:, 2], b[:, 2]) - np.maximum(a[:, 0], b[:, 0]), 0, None)
    ih = np.clip(np.minimum(a[:, 3], b[:, 3]) - np.maximum(a[:, 1], b[:, 1]), 0, None)
    inter = iw * ih

    def area(x):
        return np.clip(x[:, 2] - x[:, 0], 0, None) * np.clip(x[:, 3] - x[:, 1], 0, None)

    return inter / np.maximum(area(a) + area(b) - inter, 1e-9)


def tracks_of(lf: Life, mask) -> list[np.ndarray]:
    """Row indices of each label track (sequence, label id) among `mask`, in frame order."""
    idx = np.flatnonzero(mask)
    key = lf.seq[idx] * (1 << 32) + lf.label[idx]
    o = np.lexsort((lf.frame[idx], key))
    idx, key = idx[o], key[o]
    cuts = np.flatnonzero(np.diff(key)) + 1
    return np.split(idx, cuts) if idx.size else []


def head_starts(lf: Life) -> np.ndarray:
    """Per Car label track: frames by which the first track holding its detection was born
    before the label track's first frame (0: none)."""
    out = []
    for rows in tracks_of(lf, lf.car):
        h = np.flatnonzero(lf.track[rows] >= 0)
        out.append(int(lf.frame[rows[0]] - lf.track_birth[rows[h[0]]]) if h.size else 0)
    return np.maximum(np.asarray(out, np.int64), 0)
