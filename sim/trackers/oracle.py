"""The oracle: the ceiling any tracker on these detections could reach.

It cheats twice, and only twice:
- association is the truth: a detection belongs to the track of its ``truth_id`` (ghost and
  clutter detections, truth_id -1, are ignored; of several detections of one vehicle it keeps
  one, the true-origin one first, then the highest score);
- its Kalman filter is told the true measurement noise: R = the sensor's jitter covariance,
  diag(σx², σy²) in the LiDAR frame (the runner sets config.dt_var_x/y to the scenario's true
  jitter), rotated into the world frame with the ego pose, R_w = C R Cᵀ.

Everything else is an honest filter: the same constant-acceleration model as RobMOT
(robmot.kalman's F and Q, config.dt, q_v, q_a, P0), zero initial velocity, no knowledge of the
true state. Tracks are reported from their first detection (no confirmation delay); a track
whose vehicle is not detected coasts on its prediction for up to ``horizon_frames`` frames
(the vehicle keeps its id if it reappears in that time, and after it too: the oracle knows the
identity) and is reported on coasting frames only when ``config.report_coasting`` is set,
as RobMOT is.

``motion="cv"`` (factory ``make_cv_tracker``) pins the acceleration to zero (P0 and q_a of the
acceleration block set to 0), which makes the same filter exactly constant-velocity: on
straight-line traffic it coasts with far less drift than the CA model.

State per track (x, y, vx, vy, ax, ay) with a full 6×6 covariance: the world-frame R couples
the axes when the ego is turned, so the per-axis split of robmot.kalman does not apply.
"""
from __future__ import annotations

import numpy as np

from robmot.config import TrackerConfig
from robmot.kalman import full_matrices
from robmot.projection import to_world
from robmot.types import Tracks
from sim.base.frames import ORIGIN_DUPLICATE, ORIGIN_TRUE

HORIZON_FRAMES = 300       # coast this long without a detection before dropping  [frames]
_MIN_VAR = 1e-9            # keeps S invertible when the jitter is zero  [m²]


class OracleTracker:
    def __init__(self, config: TrackerConfig, horizon_frames: int = HORIZON_FRAMES,
                 motion: str = "ca"):
        if motion not in ("ca", "cv"):
            raise ValueError(f"OracleTracker.motion: expected 'ca' or 'cv', got {motion!r}")
        self.config = config
        self.name = "oracle" if motion == "ca" else "oracle-cv"
        self.horizon = int(horizon_frames)
        q_a, p0_acc = (config.q_a, config.p0_acc) if motion == "ca" else (0.0, 0.0)
        self.F, self.Q, _ = full_matrices(config.dt, config.q_v, q_a)
        self.P0 = np.diag([config.p0_pos] * 2 + [config.p0_vel] * 2 + [p0_acc] * 2)
        self.R_lidar = np.diag([max(config.dt_var_x, _MIN_VAR), max(config.dt_var_y, _MIN_VAR)])
        self.frame = 0
        self._track_of_truth: dict[int, int] = {}     # vehicle -> its (persistent) track id
        self.ids = np.zeros(0, np.int64)
        self.truth = np.zeros(0, np.int64)
        self.x = np.zeros((0, 6))                      # predicted for `frame`
        self.P = np.zeros((0, 6, 6))
        self.z = np.zeros(0)
        self.lwh = np.zeros((0, 3))
        self.yaw = np.zeros(0)
        self.last = np.zeros(0, np.int64)              # frame of the last detection
        self.n_det = np.zeros(0)

    # ------------------------------------------------------------------------------------
    def step(self, frame, ego_pose: np.ndarray | None = None) -> Tracks:
        t = self.frame
        dets = frame.detections
        xyz, yaw = to_world(dets.xyz, dets.yaw, ego_pose)
        pick = _one_per_vehicle(np.asarray(frame.truth_id), np.asarray(frame.origin), dets.score)
        vid = np.asarray(frame.truth_id)[pick]
        row = self._rows_of(vid)
        x_prior = self.x[:, :2].copy()

        old = row >= 0
        ti, di = row[old], pick[old]
        if ti.size:
            R = self._world_R(ego_pose)
            self.x[ti], self.P[ti] = self._update(self.x[ti], self.P[ti], xyz[di, :2], R)
            self._remember(ti, di, xyz, yaw, dets.lwh, t)
        n_old = self.ids.size
        born = pick[~old]
        if born.size:
            self._birth(np.asarray(frame.truth_id)[born], born, xyz, yaw, dets.lwh, t)
        tracks = self._snapshot(t, n_old, ti, di, born, x_prior, dets.score)

        # predict every track to t+1;  drop the ones unseen for the whole horizon
        self.x = self.x @ self.F.T
        self.P = self.F @ self.P @ self.F.T + self.Q
        keep = (t - self.last) < self.horizon
        if not keep.all():
            for name in ("ids", "truth", "x", "P", "z", "lwh", "yaw", "last", "n_det"):
                setattr(self, name, getattr(self, name)[keep])
        self.frame = t + 1
        return tracks

    def finalize(self, history: list[Tracks]) -> list[Tracks]:
        return history                                  # online: nothing to revise

    # ------------------------------------------------------------------------------------
    def _rows_of(self, vid: np.ndarray) -> np.ndarray:
        """Row of each vehicle's live track, -1 for vehicles without one."""
        if self.truth.size == 0 or vid.size == 0:
            return np.full(vid.shape, -1, np.int64)
        order = np.argsort(self.truth)
        s = self.truth[order]
        i = np.clip(np.searchsorted(s, vid), 0, s.size - 1)
        return np.where(s[i] == vid, order[i], -1)

    def _world_R(self, ego_pose) -> np.ndarray:
        # the jitter is drawn in the LiDAR frame: R_w = C R Cᵀ with C the pose's BEV rotation
        if ego_pose is None:
            return self.R_lidar
        C = np.asarray(ego_pose, float)[:2, :2]
        return C @ self.R_lidar @ C.T

    def _update(self, x, P, z, R):
        # H = [I₂ 0 0], so H x and H P are slices
        # ỹ = z − H x
        y = z - x[:, :2]
        # S = H P Hᵀ + R
        HP = P[:, :2, :]
        S = HP[:, :, :2] + R
        # K = P Hᵀ S⁻¹   (Kᵀ = S⁻¹ H P, S symmetric)
        K = np.linalg.solve(S, HP).transpose(0, 2, 1)
        # x = x + K ỹ ;  P = (I − K H) P = P − K H P
        x = x + (K @ y[:, :, None])[:, :, 0]
        P = P - K @ HP
        return x, 0.5 * (P + P.transpose(0, 2, 1))

    def _remember(self, ti, di, xyz, yaw, lwh, t):
        self.z[ti] = xyz[di, 2]
        self.lwh[ti] = lwh[di]
        self.yaw[ti] = yaw[di]
        self.last[ti] = t
        self.n_det[ti] += 1

    def _birth(self, vids, born, xyz, yaw, lwh, t):
        n = born.size
        ids = np.empty(n, np.int64)
        for j, v in enumerate(vids.tolist()):
            ids[j] = self._track_of_truth.setdefault(v, len(self._track_of_truth))
        x0 = np.zeros((n, 6))
        x0[:, :2] = xyz[born, :2]
        self.ids = np.concatenate([self.ids, ids])
        self.truth = np.concatenate([self.truth, vids.astype(np.int64)])
        self.x = np.concatenate([self.x, x0])
        self.P = np.concatenate([self.P, np.broadcast_to(self.P0, (n, 6, 6))])
        self.z = np.concatenate([self.z, xyz[born, 2]])
        self.lwh = np.concatenate([self.lwh, lwh[born]])
        self.yaw = np.concatenate([self.yaw, yaw[born]])
        self.last = np.concatenate([self.last, np.full(n, t, np.int64)])
        self.n_det = np.concatenate([self.n_det, np.ones(n)])

    def _snapshot(self, t, n_old, ti, di, born, x_prior, det_score) -> Tracks:
        T = self.ids.size
        matched = np.zeros(T, bool)
        matched[ti] = True
        matched[n_old:] = True
        det_index = np.full(T, -1, np.int64)
        det_index[ti] = di
        det_index[n_old:] = born
        xyz = np.column_stack([self.x[:, :2], self.z])
        xyz_pred = xyz.copy()
        xyz_pred[:n_old, :2] = x_prior                  # a new track's prior is its detection
        score = np.full(T, np.nan)
        score[matched] = np.asarray(det_score, float)[det_index[matched]]
        reported = matched | self.config.report_coasting
        return Tracks(ids=self.ids.copy(), xyz=xyz, xyz_pred=xyz_pred, lwh=self.lwh.copy(),
                      yaw=self.yaw.copy(), velocity=self.x[:, 2:4].copy(),
                      P_diag=np.diagonal(self.P, axis1=1, axis2=2).copy(),
                      confirmed=np.ones(T, bool), certainty=self.n_det.copy(),
                      matched=matched, det_index=det_index, score=score, reported=reported,
                      frame=t)


def _one_per_vehicle(truth_id: np.ndarray, origin: np.ndarray, score: np.ndarray) -> np.ndarray:
    """Detection index kept for each detected vehicle: true origin first, then highest score."""
    cand = np.nonzero((truth_id >= 0) & ((origin == ORIGIN_TRUE) | (origin == ORIGIN_DUPLICATE)))[
        0
    ]
    if cand.size == 0:
        return cand
    order = np.lexsort((-score[cand], origin[cand] != ORIGIN_TRUE, truth_id[cand]))
    c = cand[order]
    first = np.ones(c.size, bool)
    first[1:] = truth_id[c][1:] != truth_id[c][:-1]
    return c[first]


def make_tracker(config: TrackerConfig) -> OracleTracker:
    return OracleTracker(config)


def make_cv_tracker(config: TrackerConfig) -> OracleTracker:
    return OracleTracker(config, motion="cv")
