"""A naive tracker, and a worked example of plugging your own tracker into the testbed.

A score threshold (the preset's baseline threshold, its α_nconf), nearest-neighbour
association on BEV distance (greedy, gated), an alpha-beta (constant velocity) smoother per
track, every track reported from its first detection, dropped after `max_misses` frames
without one. No Kalman filter, no validity, no D_t: the naive floor below RobMOT (the oracle
is the ceiling).

Use it as the built-in `nearest` (the preset's threshold), or through the tracker protocol
with its own settings:

    robmot run prolonged_occlusion --seed 0 --out runs/nn \
        --tracker sim.trackers.nearest:make_tracker --tracker-set max_misses=10

A testbed tracker only needs `step(frame, ego_pose) -> robmot.Tracks`; the factory receives its
settings as keyword arguments (docs/trackers.md).
"""
from __future__ import annotations

import numpy as np

from robmot.association import associate
from robmot.projection import to_world
from robmot.types import Tracks


class NearestTracker:
    name = "nearest"

    def __init__(self, dt: float = 0.1, gate: float = 2.0, alpha: float = 0.5, beta: float = 0.1,
                 max_misses: int = 3, score_threshold: float = -np.inf):
        self.dt, self.gate, self.alpha, self.beta, self.max_misses = (
            dt,
            gate,
            alpha,
            beta,
            max_misses,
        )
        self.score_threshold = score_threshold
        self.ids = np.zeros(0, np.int64)
        self.pos = np.zeros((0, 3))
        self.vel = np.zeros((0, 2))
        self.lwh = np.zeros((0, 3))
        self.yaw = np.zeros(0)
        self.misses = np.zeros(0, np.int64)
        self._next = 0
        self.frame = 0

    def step(self, frame, ego_pose=None) -> Tracks:
        d = frame.detections
        xyz, yaw = to_world(d.xyz, d.yaw, ego_pose)
        keep = np.flatnonzero(d.score >= self.score_threshold)   # indices into the input
        pred = self.pos.copy()
        pred[:, :2] += self.vel * self.dt                       # constant-velocity prior
        di, ti = associate(xyz[keep, :2], pred[:, :2], self.gate, "greedy")
        di = keep[di]
        self.pos = pred
        r = xyz[di, :2] - pred[ti, :2]                          # alpha-beta update
        self.pos[ti, :2] += self.alpha * r
        self.pos[ti, 2] = xyz[di, 2]
        self.vel[ti] += self.beta * r / self.dt
        self.lwh[ti], self.yaw[ti], self.misses[ti] = d.lwh[di], yaw[di], 0
        matched = np.zeros(len(self.ids), bool)
        matched[ti] = True
        det_index = np.full(len(self.ids), -1, np.int64)
        det_index[ti] = di
        self.misses[~matched] += 1
        born = np.setdiff1d(keep, di)
        n = born.size
        self.ids = np.r_[self.ids, np.arange(self._next, self._next + n)]
        self._next += n
        self.pos = np.r_[self.pos, xyz[born]]
        self.vel = np.r_[self.vel, np.zeros((n, 2))]
        self.lwh = np.r_[self.lwh, d.lwh[born]]
        self.yaw = np.r_[self.yaw, yaw[born]]
        self.misses = np.r_[self.misses, np.zeros(n, np.int64)]
        matched = np.r_[matched, np.ones(n, bool)]
        det_index = np.r_[det_index, born]
        prior = np.r_[pred, xyz[born]]
        T = len(self.ids)
        out = Tracks(ids=self.ids.copy(), xyz=self.pos.copy(), xyz_pred=prior, lwh=self.lwh.copy(),
                     yaw=self.yaw.copy(), velocity=self.vel.copy(), P_diag=np.ones((T, 6)),
                     confirmed=np.ones(T, bool), certainty=np.zeros(T), matched=matched,
                     det_index=det_index, score=np.where(matched, 0.0, np.nan), reported=matched,
                     frame=self.frame)
        keep = self.misses < self.max_misses
        for k in ("ids", "pos", "vel", "lwh", "yaw", "misses"):
            setattr(self, k, getattr(self, k)[keep])
        self.frame += 1
        return out

    def finalize(self, history):
        return history


def make_tracker(dt: float = 0.1, gate: float = 2.0, alpha: float = 0.5, beta: float = 0.1,
                 max_misses: int = 3, score_threshold: float = float("-inf")) -> NearestTracker:
    """The protocol's factory (docs/trackers.md): its settings as keyword arguments, e.g.
    `--tracker sim.trackers.nearest:make_tracker --tracker-set max_misses=10`."""
    return NearestTracker(dt=dt, gate=gate, alpha=alpha, beta=beta, max_misses=max_misses,
                          score_threshold=score_threshold)


def make_preset_tracker(config) -> NearestTracker:
    """The built-in `nearest`: the preset's baseline score threshold and the scenario's Δt."""
    return NearestTracker(dt=config.dt, score_threshold=config.baseline_score_threshold)
