"""The RobMOT tracker: one `step` per frame, in the order of the paper's pipeline figure.

    A  gate        drop / pass / pass-if-near-a-confirmed-track        (Algorithm 1)
       project     LiDAR → world with the ego pose
    B  associate   detections ↔ predicted track positions, BEV distance ≤ σ
    C  update      Kalman update of matched tracks, S = H P Hᵀ + R + D_t
    D  validity    f_t = s·e^(−d) − d/s + f_k; confirm once f > α_legit
       birth       unmatched detections start tracks
       report      snapshot of the cache for this frame
    C  predict     every track to the next frame
    E  cache       drop tracks whose P_xx or P_yy exceeds σ_est_certainty

All tracks live in a struct of arrays; the filter runs over all of them at once.
"""
from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from robmot._typing import BoolArray, FloatArray, IndexArray, IntArray, Pose
from robmot.association import associate
from robmot.cache import certainty_limit, too_old, uncertain
from robmot.config import TrackerConfig
from robmot.gate import observational_gate
from robmot.kalman import CAFilterBank, detection_noise
from robmot.projection import to_world
from robmot.types import Detections, Tracks
from robmot.validity import certainty_increment, effective_score, is_reported

if TYPE_CHECKING:
    from robmot._kernels import FastBackend

_STATE_FIELDS = ("ids", "x", "P", "z", "lwh", "yaw", "f", "confirmed", "last", "score")


class Tracker:
    """RobMOT on one sequence. `step` once per frame, in order; `reset` for a new sequence."""

    # the track state, a struct of arrays (T tracks), and the frame `step` takes next; with
    # the numba backend these are read from its capacity arrays (`__getattr__`)
    frame: int
    _next_id: int
    ids: IntArray         # (T,)
    x: FloatArray         # (T,2,3)
    P: FloatArray         # (T,2,3,3)
    z: FloatArray         # (T,)
    lwh: FloatArray       # (T,3)
    yaw: FloatArray       # (T,)
    f: FloatArray         # (T,)
    confirmed: BoolArray  # (T,)
    last: IntArray        # (T,)
    score: FloatArray     # (T,)

    def __init__(self, config: TrackerConfig | None = None, backend: str = "auto") -> None:
        """`backend`: "numpy" (this file, the readable reference), "numba" (robmot/_fast/,
        the same Tracks, compiled: ahead of time when robmot/_aot.py built it, else numba's
        JIT; see robmot/_kernels.py), or "auto" (numba when either is available). Not a
        config field: it changes the speed, not the algorithm."""
        self.config = config if config is not None else TrackerConfig()
        c = self.config
        noise = (c.r_var + (c.dt_var_x if c.use_dt_noise else 0.0),
                 c.r_var + (c.dt_var_y if c.use_dt_noise else 0.0))
        if noise[0] <= 0 or noise[1] <= 0:
            # without D_t and R the innovation covariance of a fresh track is still P0 > 0,
            # but after many updates S → 0; keep it strictly positive
            noise = (max(noise[0], 1e-9), max(noise[1], 1e-9))
        self.kf = CAFilterBank(c.dt, c.q_v, c.q_a, (c.p0_pos, c.p0_vel, c.p0_acc), noise)
        self.backend = _resolve_backend(backend)
        self._fast: FastBackend | None = None
        if self.backend == "numba":
            from robmot._kernels import FastBackend

            self._fast = FastBackend(c, self.kf)
        self.reset()

    def __getattr__(self, name: str) -> FloatArray | IntArray | BoolArray | int:
        # numba backend: the state fields are views of its capacity arrays
        fast: FastBackend | None = self.__dict__.get("_fast")
        if fast is not None:
            if name in _STATE_FIELDS:
                return fast.view(name)
            if name == "frame":
                return fast.frame
            if name == "_next_id":
                return fast.next_id
        raise AttributeError(name)

    def reset(self) -> None:
        if self._fast is not None:
            self._fast.reset()
            return
        self.frame = 0
        self._next_id = 0
        self.ids = np.zeros(0, dtype=np.int64)
        self.x = np.zeros((0, 2, 3))           # (track, axis, [p v a]) — predicted for `frame`
        self.P = np.zeros((0, 2, 3, 3))
        self.z = np.zeros(0)                   # z of the last associated detection
        self.lwh = np.zeros((0, 3))
        self.yaw = np.zeros(0)
        self.f = np.zeros(0)                   # validity score f
        self.confirmed = np.zeros(0, dtype=bool)
        self.last = np.zeros(0, dtype=np.int64)  # k: frame of the last associated detection
        self.score = np.zeros(0)

    def __len__(self) -> int:
        return int(self.ids.shape[0])

    # ------------------------------------------------------------------------------------
    def step(self, detections: Detections, ego_pose: Pose | None = None) -> Tracks:
        """Track one frame: the detections in the LiDAR frame, `ego_pose` the 4×4 LiDAR→world
        transform (None: identity). Returns every live track, in the world frame."""
        fast = self._fast
        if fast is not None:
            return self._step_fast(fast, detections, ego_pose)
        c, t = self.config, self.frame
        xyz, yaw = to_world(detections.xyz, detections.yaw, ego_pose)
        score = detections.score
        x_prior = self.x[:, :, 0].copy()       # x_{t|t-1} of every cached track

        # A. gate
        if c.use_validity:
            keep = observational_gate(score, xyz[:, :2], x_prior[self.confirmed],
                                      c.alpha_conf, c.alpha_nconf, c.sigma, c.bounds)
        else:
            keep = score >= c.baseline_score_threshold
        det_idx = np.flatnonzero(keep)

        # B. associate
        di, ti = associate(xyz[det_idx, :2], x_prior, c.sigma, c.association, c.hungarian_cost,
                           c.bounds)
        di = det_idx[di]

        # C. update the matched tracks
        if ti.size:
            noise = None
            if c.dt_model == "range":    # R + D_t(r) of each detection, world axes
                noise = detection_noise(c, detections.xyz[di], _heading(ego_pose))
            self.x[ti], self.P[ti] = self.kf.update(self.x[ti], self.P[ti], xyz[di, :2], noise)
            # D. validity: d = t − (k + 1) frames of absence
            if c.use_validity:
                d = (t - self.last[ti] - 1).astype(np.float64)
                self.f[ti] += certainty_increment(score[di], d, c.validity_score == "code",
                                                  c.score_floor)
                self.confirmed[ti] |= self.f[ti] > c.alpha_legit
            self.last[ti] = t
            self.z[ti] = xyz[di, 2]
            self.lwh[ti] = detections.lwh[di]
            self.yaw[ti] = yaw[di]
            self.score[ti] = score[di]

        # birth: unmatched gated detections start tracks
        unmatched = np.ones(score.shape[0], dtype=bool)
        unmatched[di] = False
        born = det_idx[unmatched[det_idx]]
        n_old = self.ids.shape[0]
        if born.size:
            self._birth(born, xyz, yaw, score, detections.lwh, t)

        tracks = self._snapshot(t, n_old, ti, di, born, x_prior, xyz)

        # C. predict every track to t+1;  E. cache
        self.x, self.P = self.kf.predict(self.x, self.P)
        if c.use_validity:
            drop = uncertain(self.P[:, 0, 0, 0], self.P[:, 1, 0, 0],
                             certainty_limit(c.sigma_est_certainty, c.certainty_as == "std"))
        else:
            drop = too_old(t - self.last, c.baseline_max_age)
        if drop.any():
            self._keep(~drop)
        self.frame = t + 1
        return tracks

    def _step_fast(self, fast: FastBackend, detections: Detections,
                   ego_pose: Pose | None) -> Tracks:
        """The same pipeline in one compiled call (robmot/_fast/)."""
        xyz, yaw = to_world(detections.xyz, detections.yaw, ego_pose)
        noise = (detection_noise(self.config, detections.xyz, _heading(ego_pose))
                 if self.config.dt_model == "range" else _NO_NOISE)
        (F, I, B), t = fast.step(  # noqa: E741 - the float, int and bool blocks
            xyz, detections.lwh, yaw, detections.score, noise)
        return Tracks.packed(F, I, B, t)

    # ------------------------------------------------------------------------------------
    def _birth(self, born: IndexArray, xyz: FloatArray, yaw: FloatArray, score: FloatArray,
               lwh: FloatArray, t: int) -> None:
        c = self.config
        n = born.size
        x0, P0 = self.kf.init(xyz[born, :2])
        if c.use_validity:
            # first observation: d = 0, f = s·e⁰ − 0 + 0 = s
            f0 = effective_score(score[born], c.validity_score == "code", c.score_floor)
            conf0 = f0 > c.alpha_legit
        else:
            f0 = np.zeros(n)
            conf0 = np.ones(n, dtype=bool)     # baseline: every gated track is reported
        self.ids = np.concatenate([self.ids, np.arange(self._next_id, self._next_id + n)])
        self._next_id += n
        self.x = np.concatenate([self.x, x0])
        self.P = np.concatenate([self.P, P0])
        self.z = np.concatenate([self.z, xyz[born, 2]])
        self.lwh = np.concatenate([self.lwh, lwh[born]])
        self.yaw = np.concatenate([self.yaw, yaw[born]])
        self.f = np.concatenate([self.f, f0])
        self.confirmed = np.concatenate([self.confirmed, conf0])
        self.last = np.concatenate([self.last, np.full(n, t, dtype=np.int64)])
        self.score = np.concatenate([self.score, score[born]])

    def _keep(self, mask: BoolArray) -> None:
        for name in _STATE_FIELDS:
            setattr(self, name, getattr(self, name)[mask])

    def _snapshot(self, t: int, n_old: int, ti: IndexArray, di: IndexArray, born: IndexArray,
                  x_prior: FloatArray, det_xyz: FloatArray) -> Tracks:
        c = self.config
        T = self.ids.shape[0]
        matched = np.zeros(T, dtype=bool)
        matched[ti] = True
        matched[n_old:] = True
        det_index = np.full(T, -1, dtype=np.int64)
        det_index[ti] = di
        det_index[n_old:] = born
        xy = self.x[:, :, 0]
        xyz = np.empty((T, 3))
        xyz[:, :2] = xy
        xyz[:, 2] = self.z
        if c.report_box == "detection" and ti.size:
            xyz[ti] = det_xyz[di]
        xyz_pred = xyz.copy()
        xyz_pred[:n_old, :2] = x_prior          # new tracks have no prior: their detection
        P = self.P
        P_diag = np.stack([P[:, 0, 0, 0], P[:, 1, 0, 0], P[:, 0, 1, 1], P[:, 1, 1, 1],
                           P[:, 0, 2, 2], P[:, 1, 2, 2]], axis=1)
        score = np.where(matched, self.score, np.nan)
        reported = is_reported(self.confirmed, matched, c.report_coasting)
        return Tracks(ids=self.ids.copy(), xyz=xyz, xyz_pred=xyz_pred, lwh=self.lwh.copy(),
                      yaw=self.yaw.copy(), velocity=self.x[:, :, 1].copy(), P_diag=P_diag,
                      confirmed=self.confirmed.copy(), certainty=self.f.copy(),
                      matched=matched, det_index=det_index, score=score, reported=reported,
                      frame=t)


_NO_NOISE = np.zeros((0, 2))          # dt_model="constant": the kernels read the constant pair


def _heading(ego_pose: Pose | None) -> float:
    """The heading an ego pose adds, as to_world applies it: atan2(R10, R00) [rad]."""
    if ego_pose is None:
        return 0.0
    return float(np.arctan2(ego_pose[1, 0], ego_pose[0, 0]))


def _resolve_backend(backend: str) -> str:
    if backend not in ("auto", "numba", "numpy"):
        raise ValueError(f"Tracker backend: expected 'auto', 'numba' or 'numpy', got {backend!r}")
    if backend == "auto":
        from robmot import _kernels

        return "numba" if _kernels.available() else "numpy"
    return backend


def finalize_output(history: list[Tracks], config: TrackerConfig) -> list[Tracks]:
    """Apply the output mode to a finished sequence.

    online: unchanged (each frame reports its confirmed tracks).
    retrospective (the authors' code): every frame of every track that was ever confirmed,
    frames before its confirmation included."""
    if config.output == "online" or not history:
        return history
    ever = np.unique(np.concatenate([h.ids[h.confirmed] for h in history] or [np.zeros(0, int)]))
    return [replace(h, reported=is_reported(np.isin(h.ids, ever), h.matched,
                                            config.report_coasting)) for h in history]
