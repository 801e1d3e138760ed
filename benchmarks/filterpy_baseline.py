"""A plain per-track RobMOT, the way one writes it first: one filterpy KalmanFilter per track.

Same model as robmot (F, Q, H from robmot.kalman.full_matrices; R + D_t on the diagonal;
initial P from the config), same gate (Algorithm 1), greedy nearest-neighbour association
gated at σ, the validity score f += s·e^(−d) − d/s, and termination when P_xx or P_yy exceeds
σ_est_certainty. It exists only to be timed against the batched tracker in the same process
on the same inputs (benchmarks/bench_tracker.py); it is not a reference for behaviour.
"""
from __future__ import annotations

import math

import numpy as np
from filterpy.kalman import KalmanFilter

from robmot.kalman import full_matrices


class _Track:
    __slots__ = ("id", "kf", "f", "confirmed", "last")

    def __init__(self, tid, kf, f, t):
        self.id, self.kf, self.f, self.confirmed, self.last = tid, kf, f, False, t


class FilterpyTracker:
    def __init__(self, config):
        c = self.c = config
        self.F, self.Q, self.H = full_matrices(c.dt, c.q_v, c.q_a)
        dx = c.dt_var_x if c.use_dt_noise else 0.0
        dy = c.dt_var_y if c.use_dt_noise else 0.0
        self.R = np.diag([c.r_var + dx, c.r_var + dy])
        self.P0 = np.diag([c.p0_pos, c.p0_pos, c.p0_vel, c.p0_vel, c.p0_acc, c.p0_acc])
        self.tracks: list[_Track] = []
        self.t = 0
        self.next_id = 0

    def _new_kf(self, xy):
        kf = KalmanFilter(dim_x=6, dim_z=2)
        kf.F, kf.Q, kf.H, kf.R = self.F, self.Q, self.H, self.R
        kf.P = self.P0.copy()
        kf.x = np.array([xy[0], xy[1], 0.0, 0.0, 0.0, 0.0])
        return kf

    def _s(self, s):
        return max(s, 1.0) if self.c.validity_score == "code" else max(s, self.c.score_floor)

    def step(self, xyz: np.ndarray, score: np.ndarray) -> list[tuple[int, float, float]]:
        c, t = self.c, self.t
        preds = [tr.kf.x[:2].copy() for tr in self.tracks]
        conf = [p for p, tr in zip(preds, self.tracks, strict=False) if tr.confirmed]
        # A. gate (Algorithm 1)
        keep = []
        for i in range(len(score)):
            s = score[i]
            if s <= c.alpha_conf:
                continue
            if s >= c.alpha_nconf or any(math.hypot(xyz[i, 0] - p[0], xyz[i, 1] - p[1]) <= c.sigma
                                         for p in conf):
                keep.append(i)
        # B. greedy nearest neighbour within σ
        pairs = []
        for i in keep:
            for j, p in enumerate(preds):
                d = math.hypot(xyz[i, 0] - p[0], xyz[i, 1] - p[1])
                if d <= c.sigma:
                    pairs.append((d, i, j))
        pairs.sort()
        used_d, used_t, matched = set(), set(), []
        for _d, i, j in pairs:
            if i not in used_d and j not in used_t:
                used_d.add(i), used_t.add(j), matched.append((i, j))
        # C. update;  D. validity
        for i, j in matched:
            tr = self.tracks[j]
            tr.kf.update(xyz[i, :2])
            gap = t - tr.last - 1
            s = self._s(score[i])
            tr.f += s * math.exp(-gap) - gap / s
            tr.confirmed |= tr.f > c.alpha_legit
            tr.last = t
        for i in keep:
            if i not in used_d:
                tr = _Track(self.next_id, self._new_kf(xyz[i]), self._s(score[i]), t)
                tr.confirmed = tr.f > c.alpha_legit
                self.next_id += 1
                self.tracks.append(tr)
        out = [(tr.id, tr.kf.x[0], tr.kf.x[1]) for tr in self.tracks if tr.confirmed]
        # C. predict;  E. cache
        for tr in self.tracks:
            tr.kf.predict()
        lim = c.sigma_est_certainty
        self.tracks = [tr for tr in self.tracks if tr.kf.P[0, 0] <= lim and tr.kf.P[1, 1] <= lim]
        self.t = t + 1
        return out
