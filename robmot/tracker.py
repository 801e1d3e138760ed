"""The RobMOT tracker: one `step` per frame, in the order of the paper's pipeline figure.

    A  gate        drop / pass / pass-if-near-a-confirmed-track        (Algorithm 1)
       project     LiDAR → world with the ego pose
    B  associate   detections ↔ predicted track positions, BEV distance ≤ σ
    C  update      Kalman update of matched tracks, S = H P Hᵀ + R + D_t
    D  validity    certainty score f_t = s·e^(−d) − d/s + f_k; confirm once f_t > α_legit
       birth       unmatched detections start tracks
       report      snapshot of the cache for this frame
    C  predict     every track to the next frame
    E  cache       drop tracks whose P_xx or P_yy exceeds σ_est_certainty

Two backends behind one interface, `Tracker`: `NumpyTracker` (this file, the readable
reference: the track state is a struct of arrays, robmot.params.State, and the filter runs
over all tracks at once) and `NumbaTracker` (robmot/_fast/, the same Tracks, compiled).
`Tracker(config, backend=...)` makes the one `backend` names.
"""
from __future__ import annotations

import warnings
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from robmot._typing import BoolArray, FloatArray, IndexArray, IntArray, Pose
from robmot.association import associate
from robmot.components import parts
from robmot.config import TrackerConfig
from robmot.kalman import CAFilterBank, detection_noise
from robmot.params import State
from robmot.projection import to_world, to_world_unwrapped
from robmot.types import Detections, Tracks
from robmot.validity import is_reported

if TYPE_CHECKING:
    from robmot._kernels import FastBackend

_STATE_FIELDS = State._fields


class Tracker:
    """RobMOT on one sequence. `step` once per frame, in order; `reset` for a new sequence.

    `Tracker(config, backend)` makes a `NumpyTracker` or a `NumbaTracker` (`tracker_class`);
    both have this interface: `step`, `reset`, `len()`, `config`, `kf`, `backend`, `frame`
    (the frame `step` takes next) and the live tracks' state, `state` (robmot.params.State)
    and its fields as attributes (`ids`, `x`, `P`, `z`, `lwh`, `yaw`, `certainty`,
    `confirmed`, `last`, `score`; `f` is a deprecated alias of `certainty`)."""

    backend: str            # "numpy" or "numba"
    config: TrackerConfig
    kf: CAFilterBank

    def __new__(cls, config: TrackerConfig | None = None, backend: str = "auto") -> Tracker:
        klass = tracker_class(backend) if cls is Tracker else cls
        instance: Tracker = super().__new__(klass)
        return instance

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

    # the interface -----------------------------------------------------------------------
    def reset(self) -> None:
        raise NotImplementedError

    def step(self, detections: Detections, ego_pose: Pose | None = None) -> Tracks:
        raise NotImplementedError

    @property
    def frame(self) -> int:
        """The frame `step` takes next."""
        raise NotImplementedError

    @property
    def state(self) -> State:
        """The live tracks' state (T tracks)."""
        raise NotImplementedError

    def __len__(self) -> int:
        return int(self.state.ids.shape[0])

    # the state's fields, read-only: ids (T,), x (T,2,3) per axis [p v a] predicted for
    # `frame`, P (T,2,3,3), z (T,), lwh (T,3), yaw (T,), certainty (T,) the certainty score f_t,
    # confirmed (T,), last (T,) k: the frame of the last associated detection, score (T,)
    @property
    def ids(self) -> IntArray:
        return self.state.ids

    @property
    def x(self) -> FloatArray:
        return self.state.x

    @property
    def P(self) -> FloatArray:
        return self.state.P

    @property
    def z(self) -> FloatArray:
        return self.state.z

    @property
    def lwh(self) -> FloatArray:
        return self.state.lwh

    @property
    def yaw(self) -> FloatArray:
        return self.state.yaw

    @property
    def certainty(self) -> FloatArray:
        """The certainty score f_t of each track (the trajectory validity mechanism, D)."""
        return self.state.certainty

    @property
    def f(self) -> FloatArray:
        """Deprecated alias of `certainty` (the certainty score f_t), kept for old code."""
        warnings.warn("Tracker.f is deprecated; use Tracker.certainty (the certainty score "
                      "f_t)", DeprecationWarning, stacklevel=2)
        return self.state.certainty

    @property
    def confirmed(self) -> BoolArray:
        return self.state.confirmed

    @property
    def last(self) -> IntArray:
        return self.state.last

    @property
    def score(self) -> FloatArray:
        return self.state.score


def tracker_class(backend: str = "auto") -> type[Tracker]:
    """The Tracker class of `backend`: "numpy", "numba", or "auto" (numba when its kernels
    are available, else numpy)."""
    if backend not in ("auto", "numba", "numpy"):
        raise ValueError(f"Tracker backend: expected 'auto', 'numba' or 'numpy', got {backend!r}")
    if backend == "auto":
        from robmot import _kernels

        backend = "numba" if _kernels.available() else "numpy"
    return NumbaTracker if backend == "numba" else NumpyTracker


class NumpyTracker(Tracker):
    """The readable reference: numpy over the struct of arrays, its `step` composed of the
    gate, confirmation rule and deleter chosen once from the config (robmot/components.py)."""

    backend = "numpy"

    def __init__(self, config: TrackerConfig | None = None, backend: str = "numpy") -> None:
        """`backend` is the class's own (Tracker's factory passes it on)."""
        super().__init__(config, backend)
        c = self.config
        self.gate, self.confirmation, self.deleter = parts(c)
        self._range_noise = c.dt_model == "range"
        self.reset()

    def reset(self) -> None:
        self._frame = 0
        self._next_id = 0
        self._state = State(ids=np.zeros(0, dtype=np.int64), x=np.zeros((0, 2, 3)),
                            P=np.zeros((0, 2, 3, 3)), z=np.zeros(0), lwh=np.zeros((0, 3)),
                            yaw=np.zeros(0), certainty=np.zeros(0),
                            confirmed=np.zeros(0, dtype=bool),
                            last=np.zeros(0, dtype=np.int64), score=np.zeros(0))

    @property
    def frame(self) -> int:
        return self._frame

    @property
    def state(self) -> State:
        return self._state

    def step(self, detections: Detections, ego_pose: Pose | None = None) -> Tracks:
        """Track one frame: the detections in the LiDAR frame, `ego_pose` the 4×4 LiDAR→world
        transform (None: identity). Returns every live track of the cache, in the world frame.

        Step 1 (A, multi-stage observational gate): the gate chosen at construction keeps the
               detections that enter: Algorithm 1 (drop score ≤ α_conf, pass ≥ α_nconf, in
               between only within σ of a confirmed trajectory's prior) or, without the
               validity mechanism, a score threshold. The detections are projected from the
               LiDAR to the world frame.
        Step 2 (B, trajectory association): the gated detections are associated with the
               trajectories of the cache by the BEV Euclidean distance to their prior
               x_{t|t-1}, at most σ (Hungarian, or the authors' greedy nearest neighbour).
        Step 3 (C, state estimation, update): each associated trajectory's Kalman update,
               with the innovation covariance S = H P Hᵀ + R + D_t.
        Step 4 (D, trajectory validity mechanism): each associated trajectory's certainty
               score f_t = s·e^(−d) − d/s + f_k after d frames of absence; confirmed once
               f_t > α_legit (the confirmation rule chosen at construction).
        Step 5 (birth): every gated detection left unassociated starts a trajectory
               (x = its position, P = P0, f = its score), in detection order.
        Step 6 (report): the frame's Tracks, a snapshot of the cache after update and birth.
        Step 7 (C, state estimation, predict): every trajectory to t+1, P_{t+1|t}.
        Step 8 (E, cache): the deleter chosen at construction drops the trajectories whose
               estimation uncertainty P_xx or P_yy exceeds σ_est_certainty (or, without the
               validity mechanism, those unmatched for baseline_max_age frames).
        """
        c, t, s = self.config, self._frame, self._state
        xyz, yaw = to_world(detections.xyz, detections.yaw, ego_pose)
        score = detections.score
        x_prior = s.x[:, :, 0].copy()          # x_{t|t-1} of every cached track

        # Step 1. gate
        det_idx = np.flatnonzero(self.gate(score, xyz[:, :2], x_prior, s.confirmed))

        # Step 2. associate
        di, ti = associate(xyz[det_idx, :2], x_prior, c.sigma, c.association, c.hungarian_cost,
                           c.bounds)
        di = det_idx[di]

        if ti.size:
            # Step 3. update the associated tracks
            noise = None
            if self._range_noise:      # R + D_t(r) of each detection, world axes
                noise = detection_noise(c, detections.xyz[di], _heading(ego_pose))
            s.x[ti], s.P[ti] = self.kf.update(s.x[ti], s.P[ti], xyz[di, :2], noise)
            # Step 4. validity: the certainty score and confirmation
            self.confirmation.update(s.certainty, s.confirmed, s.last, ti, score[di], t)
            s.last[ti] = t
            s.z[ti] = xyz[di, 2]
            s.lwh[ti] = detections.lwh[di]
            s.yaw[ti] = yaw[di]
            s.score[ti] = score[di]

        # Step 5. birth: unmatched gated detections start tracks
        unmatched = np.ones(score.shape[0], dtype=bool)
        unmatched[di] = False
        born = det_idx[unmatched[det_idx]]
        n_old = s.ids.shape[0]
        if born.size:
            self._birth(born, xyz, yaw, score, detections.lwh, t)

        # Step 6. report
        tracks = self._snapshot(t, n_old, ti, di, born, x_prior, xyz)

        # Step 7. predict every track to t+1
        s = self._state
        x, P = self.kf.predict(s.x, s.P)
        self._state = s = s._replace(x=x, P=P)
        # Step 8. cache
        drop = self.deleter(s.P, s.last, t)
        if drop.any():
            self._keep(~drop)
        self._frame = t + 1
        return tracks

    # ------------------------------------------------------------------------------------
    def _birth(self, born: IndexArray, xyz: FloatArray, yaw: FloatArray, score: FloatArray,
               lwh: FloatArray, t: int) -> None:
        s = self._state
        n = born.size
        x0, P0 = self.kf.init(xyz[born, :2])
        f0, conf0 = self.confirmation.birth(score[born])
        self._state = State(
            ids=np.concatenate([s.ids, np.arange(self._next_id, self._next_id + n)]),
            x=np.concatenate([s.x, x0]), P=np.concatenate([s.P, P0]),
            z=np.concatenate([s.z, xyz[born, 2]]), lwh=np.concatenate([s.lwh, lwh[born]]),
            yaw=np.concatenate([s.yaw, yaw[born]]),
            certainty=np.concatenate([s.certainty, f0]),
            confirmed=np.concatenate([s.confirmed, conf0]),
            last=np.concatenate([s.last, np.full(n, t, dtype=np.int64)]),
            score=np.concatenate([s.score, score[born]]))
        self._next_id += n

    def _keep(self, mask: BoolArray) -> None:
        self._state = _rows(self._state, mask)

    def _snapshot(self, t: int, n_old: int, ti: IndexArray, di: IndexArray, born: IndexArray,
                  x_prior: FloatArray, det_xyz: FloatArray) -> Tracks:
        c, s = self.config, self._state
        T = s.ids.shape[0]
        matched = np.zeros(T, dtype=bool)
        matched[ti] = True
        matched[n_old:] = True
        det_index = np.full(T, -1, dtype=np.int64)
        det_index[ti] = di
        det_index[n_old:] = born
        xy = s.x[:, :, 0]
        xyz = np.empty((T, 3))
        xyz[:, :2] = xy
        xyz[:, 2] = s.z
        if c.report_box == "detection" and ti.size:
            xyz[ti] = det_xyz[di]
        xyz_pred = xyz.copy()
        xyz_pred[:n_old, :2] = x_prior          # new tracks have no prior: their detection
        P = s.P
        P_diag = np.stack([P[:, 0, 0, 0], P[:, 1, 0, 0], P[:, 0, 1, 1], P[:, 1, 1, 1],
                           P[:, 0, 2, 2], P[:, 1, 2, 2]], axis=1)
        score = np.where(matched, s.score, np.nan)
        reported = is_reported(s.confirmed, matched, c.report_coasting)
        return Tracks(ids=s.ids.copy(), xyz=xyz, xyz_pred=xyz_pred, lwh=s.lwh.copy(),
                      yaw=s.yaw.copy(), velocity=s.x[:, :, 1].copy(), P_diag=P_diag,
                      confirmed=s.confirmed.copy(), certainty=s.certainty.copy(),
                      matched=matched, det_index=det_index, score=score, reported=reported,
                      frame=t)


class NumbaTracker(Tracker):
    """The compiled backend (robmot/_fast/): the same Tracks as NumpyTracker, each frame one
    call into `step_kernel` on capacity arrays (robmot/_kernels.py FastBackend)."""

    backend = "numba"

    def __init__(self, config: TrackerConfig | None = None, backend: str = "numba") -> None:
        super().__init__(config, backend)
        from robmot._kernels import FastBackend

        self._fast: FastBackend = FastBackend(self.config, self.kf)
        self._range_noise = self.config.dt_model == "range"

    def reset(self) -> None:
        self._fast.reset()

    @property
    def frame(self) -> int:
        return self._fast.frame

    @property
    def _next_id(self) -> int:
        return self._fast.next_id

    @property
    def state(self) -> State:
        """Views of the live tracks' rows of the capacity arrays."""
        return _rows(self._fast.state, slice(0, self._fast.live))

    def __len__(self) -> int:
        return self._fast.live

    def step(self, detections: Detections, ego_pose: Pose | None = None) -> Tracks:
        """NumpyTracker.step's Steps 1–8 in one compiled call (robmot/_fast/frame.py, which
        also wraps the headings as to_world does)."""
        xyz, yaw = detections.xyz, detections.yaw
        if ego_pose is not None:
            xyz, yaw = to_world_unwrapped(xyz, yaw, ego_pose)
        noise = (detection_noise(self.config, detections.xyz, _heading(ego_pose))
                 if self._range_noise else _NO_NOISE)
        return self._fast.step(xyz, detections.lwh, yaw, detections.score, noise)


def _rows(s: State, rows: slice | BoolArray) -> State:
    """These rows of every array of `s`."""
    return State(**{name: getattr(s, name)[rows] for name in _STATE_FIELDS})


_NO_NOISE = np.zeros((0, 2))          # dt_model="constant": the kernels read the constant pair


def _heading(ego_pose: Pose | None) -> float:
    """The heading an ego pose adds, as to_world applies it: atan2(R10, R00) [rad]."""
    if ego_pose is None:
        return 0.0
    return float(np.arctan2(ego_pose[1, 0], ego_pose[0, 0]))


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

