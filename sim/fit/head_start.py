"""The profile's head_start section: how many frames before KITTI's label begins the real
detector already feeds a track of the car (head_start_of, linked with the life of a track,
sim.fit.life), per range bin of the label's first box (fit_head_start), and how much of it lies
in DontCare regions (head_start_dontcare)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.fit.life import life, tracker_config, tracks_of
from sim.fit.observations import DONTCARE, Observations
from sim.fit.tables import LEV
from sim.sensor.fitted import HeadStart

HEAD_START_EDGES = (0.0, 20.0, 40.0, 60.0)   # [m] lower edges, range of the label's first box
HEAD_START_MIN = 20                           # head starts for a bin's own length table
HEAD_START_DC_FRAMES = 3      # pre-label frames whose nearest box says if DontCare covers it


def head_start_of(det_dir, sequences, labels_dir, calib_dir, preset: str,
                  return_where: bool = False):
    """Per Car label track that does not begin in frame 0: (range of its first box [m], head
    start [frames], 0 for none). Linked by the life of a track (sim.fit.life): the tracker (the
    preset, variant robmot) is stepped over the detections, and the head start is the number
    of frames by which the track holding the label's first held detection was born before
    the label's first frame."""
    lf = life(det_dir, preset, sequences, labels=Path(labels_dir), calib=Path(calib_dir),
                 config=tracker_config(preset))
    r0, head, where = [], [], []
    for rows in tracks_of(lf, lf.car):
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
    r0, head = np.asarray(r0, float), np.asarray(head, np.int64)
    k = np.clip(np.searchsorted(np.asarray(edges), r0, side="right") - 1, 0, len(edges) - 1)
    has = head > 0
    pooled = tuple(float(x) for x in np.quantile(head[has], LEV)) if has.any() \
        else tuple([1.0] * len(LEV))
    share, n, n_heads, tables = [], [], [], []
    for b in range(len(edges)):
        m = k == b
        hb = head[m & has]
        n.append(int(m.sum()))
        n_heads.append(int(hb.size))
        share.append(float(hb.size / m.sum()) if m.any() else 0.0)
        tables.append(tuple(float(x) for x in np.quantile(hb, LEV)) if hb.size >= min_heads
                      else pooled)
    return HeadStart(
        range_edges_m=tuple(float(e) for e in edges), share=tuple(share), n=tuple(n),
        lengths=tuple(tables), n_heads=tuple(n_heads),
        max_frames=int(head.max()) if has.any() else 1, min_heads=int(min_heads),
        method=f"fitted by robmot fit-profile on the profile's own sequences (source.sequences), "
               f"Car label tracks not beginning in frame 0: the RobMOT tracker (preset "
               f"{preset}, variant robmot) stepped over the detections; a head start is the "
               f"frames by which the track holding the label's first held detection was born "
               # the shipped profiles say so (the function is sim.fit.life.head_starts now)
               f"before the label's first frame (sim.eval.assa_gap.head_starts); "
               f"dontcare_share: head_start_dontcare, the share of a head start's first "
               f"{HEAD_START_DC_FRAMES} pre-label frames whose nearest detection lies in a "
               f"DontCare region, averaged", dontcare_share=round(float(dontcare_share), 4))
