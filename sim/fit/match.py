"""Boxes matched to the truth frame by frame, as `robmot calibrate` and `robmot fit-profile`
match them: Hungarian assignment on BEV centre distance, pairs within a gate (match_frame), and
one sequence's matched pairs (matched_pairs)."""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment


def match_frame(truth_xy: np.ndarray, det_xy: np.ndarray, gate: float):
    """Hungarian assignment on BEV distance; (truth_idx, det_idx) of pairs within the gate."""
    if truth_xy.shape[0] == 0 or det_xy.shape[0] == 0:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    d = np.linalg.norm(truth_xy[:, None, :] - det_xy[None, :, :], axis=2)
    # pairs beyond the gate cost more than any feasible set, so they are taken only when
    # nothing else is left, and then dropped
    cost = np.where(d <= gate, d, gate * (1 + d.shape[0] + d.shape[1]) + d)
    ti, di = linear_sum_assignment(cost)
    ok = d[ti, di] <= gate
    return ti[ok], di[ok]


def matched_pairs(truth, dets, gate: float) -> tuple[np.ndarray, np.ndarray]:
    """((N,2) truth - detection in x/y, (N,2) truth x/y) over the matched pairs of one
    sequence (LidarBoxes, LiDAR frame)."""
    out, where = [], []
    t_order = np.argsort(truth.frame, kind="stable")
    d_order = np.argsort(dets.frame, kind="stable")
    t_fr, d_fr = truth.frame[t_order], dets.frame[d_order]
    t_xy, d_xy = truth.xyz[t_order, :2], dets.xyz[d_order, :2]
    for f in np.intersect1d(t_fr, d_fr):
        ta, tb = np.searchsorted(t_fr, [f, f + 1])
        da, db = np.searchsorted(d_fr, [f, f + 1])
        ti, di = match_frame(t_xy[ta:tb], d_xy[da:db], gate)
        out.append(t_xy[ta:tb][ti] - d_xy[da:db][di])
        where.append(t_xy[ta:tb][ti])
    if not out:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return np.concatenate(out), np.concatenate(where)
