"""CasTrack, online, as a built-in tracker of the testbed (`--tracker castrack`).

Written here from its authors' public code, github.com/hailanyi/3D-Multi-Object-Tracker
(snapshot 10b7696: kitti_3DMOT.py, tracker/tracker.py, tracker/trajectory.py, tracker/box_op.py,
dataset/kitti_data_base.py), the "re-produced and simplified version" of Wu et al., *3D
Multi-Object Tracking in Point Clouds Based on Prediction Confidence-Guided Data Association*
(IEEE T-ITS 2021), in its online form (latency 0). Per frame t:

1. **Prediction** of every live track with a constant-acceleration Kalman filter on the box
   centre, its size and its yaw as random walks: x = [p, v, a, l, w, h, θ] (13), F with dt,
   P ← F P Fᵀ + q I. Its *prediction confidence* c decays: c ← c (1 − 15 d) when the track was
   detected at t−1, c ← c (1 − d) when it was not. A track dies (before association) after
   `max_prediction_num` frames without a detection, or, detected only at its birth, when it
   is `max_prediction_num_for_new_object` frames old.
2. **Association**, greedy in the detections' order: cost_ij = ‖p_i − p̂_j‖ · c_j (3D centre
   distance weighted by the track's confidence); detection i takes the cheapest free track if
   that cost is < `association_gate` (2, hard-coded upstream), else it is unmatched.
3. **Update** of a matched track (score > `update_score`) by the Kalman update with R = r I on
   z = [p, l, w, h, θ] (no angle wrapping); on the frame after its birth the state is reset to
   the detection with v = dt · (p_t − p_{t−1}), a = 0, as the code does. Its confidence becomes
   1 after a gap of two or more frames, else c + 10 d σ(s). **Birth** of a track from an
   unmatched detection with score > `init_score`: x = [p, 0, 0, l, w, h, θ], P = 0.01 I, c = 1.
4. **Output** (online): a track's row at t is written when it was updated or born at t with a
   detection score ≥ `post_score`; the row is its filtered box, the score column the detection
   score. There is no confirmation: a track is written from its first detection.

Detections with score ≤ `input_score` are dropped first (kitti_3DMOT.py). The numbers of each
detector are CasTrack's shipped online configs (`config/online/<det>_mot.yaml`, CONFIGS);
`--tracker castrack --preset casa` means its casa_mot.yaml, not RobMOT's preset.

The covariance is kept as it evolves in the code's 13×13 filter, which is block diagonal:
one 3×3 block (p, v, a) shared by the three axes and one scalar shared by l, w, h, θ (every
axis starts at 0.01 I and sees the same F, q, r and updates) — the same numbers with 10 instead
of 169 multiply-adds.

**Coordinates: one algorithm, two adapters.** On KITTI files (`robmot track`, frame.kitti and
frame.calib given) the detection rows are turned into CasTrack's LiDAR boxes as its code does
(camera location through (R_rect Tr_velo_cam)⁻¹ in float32, z + h/2, θ = π − ry + π/2 in
float32: dataset/kitti_data_base.py, tracker/box_op.py), and its written row back (z − h/2,
through R_rect Tr_velo_cam in float32, ry = −θ − π/2), with its 2D box: the filtered 3D box's
8 corners through P2, min/max, clipped to [0, 1241] × [0, 374], not rounded (box_op.py,
bb3d_2_bb2d). Tracks.xyz is that box's centre as the testbed defines it (sim.io.kitti), so the
file written is CasTrack's row. In simulation (`robmot run`: no frame.kitti) it tracks
frame.detections (LiDAR frame, box centre) directly. Either way the boxes are registered to
the world with `ego_pose` as its register_bbs does (position by the pose, yaw plus the pose's
heading); `robmot track` gives no pose (identity, as the reference was run: no oxts here)
unless --poses, and a simulated run gives the ego pose of the testbed. Its ids are its labels
(a label is spent on every unmatched detection, born or not).

The code's reader never tracks a sequence's last frame (KittiTrackingDataset.__len__ is the
frame count − 1); that is a writing default of `robmot track` (`make_tracker.writing`), not a
tracker property: the tracker steps every frame it is given.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from robmot.types import Tracks
from sim.base.errors import UserError
from sim.base.geometry import wrap_angle
from sim.io.kitti import Calib, lidar_to_world
from sim.trackers.protocol import make_tracks

__all__ = ["CONFIGS", "CasTrack", "CasTrackConfig", "make_tracker"]


@dataclass(frozen=True)
class CasTrackConfig:
    """CasTrack's online configuration (the keys of its config/online/<det>_mot.yaml)."""

    state_func_covariance: float            # q: Q = q I [state units²]
    measure_func_covariance: float          # r: R = r I
    prediction_score_decay: float           # d: the confidence's decay and gain
    max_prediction_num: int                 # frames a track coasts before it dies
    max_prediction_num_for_new_object: int  # age at which a never-updated track dies
    input_score: float                      # detections with score <= this are dropped
    init_score: float                       # birth needs score > this
    update_score: float                     # an update needs score > this
    post_score: float                       # a row is written when its score >= this
    association_gate: float = 2.0           # cost < gate to match (tracker.py, hard-coded)

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type == "int":
                if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                    raise ValueError(f"castrack {f.name}: expected an integer >= 1, got {v!r}")
            elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"castrack {f.name}: expected a finite number, got {v!r}")
        for name in ("state_func_covariance", "measure_func_covariance", "association_gate"):
            if getattr(self, name) <= 0:
                raise ValueError(f"castrack {name}: expected a number > 0, "
                                 f"got {getattr(self, name)!r}")
        if not 0 <= self.prediction_score_decay < 1 / 15:
            raise ValueError("castrack prediction_score_decay: expected 0 <= d < 1/15 (the "
                             "confidence decays by 1 - 15 d), got "
                             f"{self.prediction_score_decay!r}")


# config/online/<file>_mot.yaml at 10b7696; LiDAR_scanning_frequency 10 (dt = 0.1) and
# latency 0 (online) in all four
CONFIGS: dict[str, CasTrackConfig] = {
    "casa": CasTrackConfig(100.0, 0.001, 0.02, 12, 4, input_score=0.0, init_score=0.0,
                           update_score=0.0, post_score=1.0),
    "pointrcnn": CasTrackConfig(100.0, 0.001, 0.03, 12, 2, input_score=0.0, init_score=4.0,
                                update_score=0.0, post_score=0.5),      # point_rcnn_mot.yaml
    "pvrcnn": CasTrackConfig(100.0, 0.001, 0.03, 12, 2, input_score=0.0, init_score=2.0,
                             update_score=0.0, post_score=0.0),
    "second": CasTrackConfig(100.0, 0.001, 0.03, 5, 3, input_score=-1.5, init_score=0.0,
                             update_score=-1.5, post_score=-1.0),       # second_iou_mot.yaml
}

IMAGE_CLIP = (1241.0, 374.0)    # its 2D box is clipped to [0, 1242 - 1] x [0, 375 - 1] [px]


def config_for(preset: str, **changes) -> CasTrackConfig:
    """CONFIGS[preset] with `changes`; one UserError line for an unknown preset or a bad
    value."""
    if preset not in CONFIGS:
        raise UserError(f"castrack: unknown preset {preset!r}; CasTrack ships online configs "
                        f"for: {', '.join(CONFIGS)}")
    try:
        return replace(CONFIGS[preset], **changes)
    except (TypeError, ValueError) as exc:
        raise UserError(str(exc)) from None


# --------------------------------------------------------------------------------------------
# the coordinate adapters: frame -> CasTrack's world boxes, CasTrack's boxes -> the testbed's
# --------------------------------------------------------------------------------------------
def _registration(pose: np.ndarray) -> tuple[np.ndarray, float]:
    """(pose, the heading it adds), as register_bbs / get_registration_angle: the angle of
    arccos(R00) with the sign of R10, in [0, 2π)."""
    c = min(max(float(pose[0, 0]), -1.0), 1.0)
    a = math.acos(c)
    return pose, (a if pose[1, 0] >= 0 else 2 * math.pi - a)


def _register(box: np.ndarray, pose) -> np.ndarray:
    if pose is None:
        return box
    pose, ang = _registration(np.asarray(pose, np.float64))
    out = box.copy()
    out[:, 0:3] = box[:, 0:3] @ pose[:3, :3].T + pose[:3, 3]
    out[:, 6] += ang
    return out


@dataclass(frozen=True, eq=False)
class KittiCamera:
    """A sequence's calibration as CasTrack's KITTI adapter uses it (built once a sequence).

    cam_to_velo, velo_to_cam (3,4): (R_rect Tr_velo_cam)⁻¹ and R_rect Tr_velo_cam; centre
    (3,): the testbed's box centre (sim.io.kitti.cam_to_lidar) minus CasTrack's, per metre of
    box height — CasTrack's centre is the bottom centre plus h/2 along the LiDAR's z, the
    testbed's h/2 above it along the camera's −y, about a degree apart; heading (2,2): camera
    (cos ry, sin ry) -> the LiDAR heading vector, as cam_to_lidar; P2 (3,4) read as float32
    (its reader), or None."""

    cam_to_velo: np.ndarray
    velo_to_cam: np.ndarray
    centre: np.ndarray
    heading: np.ndarray
    P2: np.ndarray | None

    @staticmethod
    def of(calib) -> KittiCamera:
        calib = calib or Calib.default()
        tinv = np.linalg.inv(calib.velo_to_cam)
        centre = -(np.array([0.0, 0.0, 1.0]) + tinv[:3, 1]) / 2
        heading = np.array([[tinv[0, 0], -tinv[0, 2]], [tinv[1, 0], -tinv[1, 2]]])
        p2 = None if calib.P2 is None else np.asarray(calib.P2, np.float32).astype(np.float64)
        return KittiCamera(tinv[:3].copy(), calib.velo_to_cam[:3].copy(), centre, heading, p2)

    def boxes(self, xyz_cam, hwl, rotation_y) -> np.ndarray:
        """(M,7) x y z l w h θ in CasTrack's LiDAR frame from KITTI camera rows (bottom
        centre, hwl, rotation_y), as its reader and convert_bbs_type compute them: read as
        float32, the location through (R_rect Tr_velo_cam)⁻¹ rounded to float32, z + h/2,
        θ = π − ry + π/2 in float32."""
        loc = np.asarray(xyz_cam, np.float32).astype(np.float64)
        hwl = np.asarray(hwl, np.float32)
        ry = np.asarray(rotation_y, np.float32)
        m = self.cam_to_velo
        box = np.empty((loc.shape[0], 7))
        box[:, 0:3] = (loc @ m[:, :3].T + m[:, 3]).astype(np.float32)
        box[:, 2] += hwl[:, 0] / 2
        box[:, 3:6] = hwl[:, ::-1]
        box[:, 6] = (np.pi - ry) + np.pi / 2          # float32, as the code computes it
        return box

    def testbed(self, box: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(xyz, yaw) of CasTrack's LiDAR boxes in the testbed's convention: the box centre
        and heading sim.io.kitti.cam_to_lidar gives for the camera row CasTrack writes."""
        ry = -box[:, 6] - np.pi / 2
        v = np.column_stack([np.cos(ry), np.sin(ry)]) @ self.heading.T
        return box[:, 0:3] + box[:, 5:6] * self.centre, wrap_angle(np.arctan2(v[:, 1], v[:, 0]))

    def rows(self, box: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CasTrack's written camera row of LiDAR boxes (M,7): (location (M,3) bottom centre,
        hwl (M,3), rotation_y (M,)), as kitti_3DMOT.py save_one_seq computes it: z − h/2, in
        float32 through R_rect Tr_velo_cam, ry = −θ − π/2."""
        bottom = box[:, 0:3].copy()
        bottom[:, 2] -= box[:, 5] / 2
        bottom = bottom.astype(np.float32).astype(np.float64)
        m = self.velo_to_cam
        loc = (bottom @ m[:, :3].T + m[:, 3]).astype(np.float32).astype(np.float64)
        return loc, box[:, [5, 4, 3]], -box[:, 6] - np.pi / 2

    def box2d(self, box: np.ndarray) -> np.ndarray:
        """(M,4) CasTrack's 2D box of LiDAR boxes: its written row's 8 corners (upright in the
        camera, bottom face at the location, as sim.io.camera.box_corners_cam) through P2,
        min/max, clipped to [0, 1241] x [0, 374], not rounded (box_op.py bb3d_2_bb2d,
        corners3d_to_img_boxes)."""
        loc, hwl, ry = self.rows(box)
        c, s = np.cos(ry)[:, None], np.sin(ry)[:, None]
        dx, dz = hwl[:, 2:3] * _SX, hwl[:, 1:2] * _SZ                     # (M,8)
        pts = np.stack([c * dx + s * dz + loc[:, 0:1], -hwl[:, 0:1] * _TOP + loc[:, 1:2],
                        -s * dx + c * dz + loc[:, 2:3]], axis=-1)         # (M,8,3)
        uvw = pts @ self.P2[:, :3].T + self.P2[:, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = uvw[..., :2] / uvw[..., 2:3]
        out = np.concatenate([uv.min(axis=1), uv.max(axis=1)], axis=1)
        return np.clip(out, 0.0, _CLIP)


_P0 = (0.01 * np.eye(3)).ravel()                                 # a birth's P block
_SX = np.array([1, 1, -1, -1, 1, 1, -1, -1], np.float64) / 2      # corners: ±l/2, ±w/2, 0|h
_SZ = np.array([1, -1, -1, 1, 1, -1, -1, 1], np.float64) / 2
_TOP = np.array([0, 0, 0, 0, 1, 1, 1, 1], np.float64)
_CLIP = np.array([IMAGE_CLIP[0], IMAGE_CLIP[1], IMAGE_CLIP[0], IMAGE_CLIP[1]])


# --------------------------------------------------------------------------------------------
class CasTrack:
    """CasTrack online on the testbed's frames (the module docstring). Struct of arrays, one
    row a live track, in creation order (the order the code's dict of trajectories keeps, which
    its greedy association scans). The arrays are views into two blocks, one of floats and one
    of integers, so that a birth or a death is one copy of each:

        x (T,13) p v a l w h θ; P (T,3,3) the (p, v, a) covariance block, the same for x, y, z;
        Ps (T,) the l, w, h, θ variance; c (T,) prediction confidence; s (T,) last detection
        score; ids, born (frame of birth), last (frame of the last update or birth), shown
        (a row written at least once: 0/1)
    """

    _FLOATS = 25        # x 0:13, P 13:22, Ps 22, c 23, s 24
    _INTS = 4           # ids, born, last, shown

    provides = ("reported", "confirmed", "matched", "det_index", "xyz_pred", "velocity",
                "certainty", "score")

    def __init__(self, config: CasTrackConfig, dt: float = 0.1):
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise UserError(f"castrack dt: expected a frame interval > 0 s, got {dt!r}")
        self.config, self.dt = config, float(dt)
        # F of one axis (p, v, a): A[0:3,3:6] = dt, A[3:6,6:9] = dt, A[0:3,6:9] = dt²/2
        self.F = np.array([[1.0, self.dt, 0.5 * self.dt ** 2], [0.0, 1.0, self.dt],
                           [0.0, 0.0, 1.0]])
        self._bind(np.zeros((0, self._FLOATS)), np.zeros((0, self._INTS), np.int64))
        self.t = 0
        self.next_label = 0
        self._camera: KittiCamera | None = None     # the KITTI adapter's, per calibration
        self._calib = None

    def _bind(self, f: np.ndarray, n: np.ndarray) -> None:
        """Take the blocks f (T,25) and n (T,4) as the track arrays (views, class docstring)."""
        self._f, self._n = f, n
        self.x, self.P = f[:, 0:13], f[:, 13:22].reshape(-1, 3, 3)
        self.Ps, self.c, self.s = f[:, 22], f[:, 23], f[:, 24]
        self.ids, self.born, self.last, self.shown = n[:, 0], n[:, 1], n[:, 2], n[:, 3]

    # ---------------------------------------------------------------------------------------
    def step(self, frame, ego_pose=None) -> Tracks:
        kitti = getattr(frame, "kitti", None)
        calib = getattr(frame, "calib", None)
        if kitti is not None:
            if self._camera is None or calib is not self._calib:
                self._camera, self._calib = KittiCamera.of(calib), calib
            car = np.asarray(kitti["type"]) == "Car"                     # tracking_type Car
            keep = np.arange(car.size) if car.all() else np.flatnonzero(car)
            box = self._camera.boxes(kitti["xyz_cam"][keep], kitti["hwl"][keep],
                                     kitti["rotation_y"][keep])
            score = np.asarray(kitti["score"], np.float32)[keep]
        else:
            d = frame.detections
            keep = np.arange(len(d))
            box = np.column_stack([d.xyz, d.lwh, d.yaw]).astype(np.float64).reshape(-1, 7)
            score = np.asarray(d.score, np.float64)
        use = score > self.config.input_score
        box, score, det_of = _register(box[use], ego_pose), score[use], keep[use]
        prior = self._predict()
        track_of = self._associate(box) if len(score) else np.zeros(0, np.int64)
        n_old = len(self.ids)
        det_index = self._update(box, score, track_of)
        det_index = np.where(det_index >= 0, det_of[np.maximum(det_index, 0)]
                             if det_of.size else -1, -1)
        prior = np.concatenate([prior, self.x[n_old:, 0:3]])
        out = self._tracks(det_index, prior, kitti is not None, ego_pose)
        self.t += 1
        return out

    # ---------------------------------------------------------------------------------------
    def _predict(self) -> np.ndarray:
        """Kill, then predict every live track to frame t; its prior centres (T,3)."""
        cfg, t = self.config, self.t
        missed = (t - 1) - self.last
        new = self.last == self.born
        alive = ~((missed >= cfg.max_prediction_num)
                  | (new & (t - self.born >= cfg.max_prediction_num_for_new_object)))
        if not alive.all():
            self._bind(self._f[alive], self._n[alive])
        if not len(self.ids):
            return np.zeros((0, 3))
        x, dt = self.x, self.dt
        x[:, 0:6] += dt * x[:, 3:9]                 # p + dt v, v + dt a (the old v, a)
        x[:, 0:3] += (0.5 * dt ** 2) * x[:, 6:9]    # + dt²/2 a
        q = self.config.state_func_covariance
        self.P[...] = self.F @ self.P @ self.F.T + q * np.eye(3)
        self.Ps += q
        d = self.config.prediction_score_decay
        self.c *= np.where(self.last == t - 1, 1 - d * 15, 1 - d)
        return x[:, 0:3].copy()

    def _associate(self, box: np.ndarray) -> np.ndarray:
        """Greedy in detection order: (M,) the track row each detection takes, -1 for none."""
        m, n = box.shape[0], len(self.ids)
        track_of = np.full(m, -1, np.int64)
        if n == 0:
            return track_of
        diff = box[:, None, 0:3] - self.x[None, :, 0:3]
        cost = np.sqrt((diff ** 2).sum(-1)) * self.c[None, :]
        gate = self.config.association_gate
        # a row whose cheapest track is beyond the gate stays unmatched (taken tracks only
        # get dearer), so only the others are scanned, in order; when their cheapest tracks
        # are all different, no row's choice is taken by an earlier row: each gets its own
        rows = np.flatnonzero(cost.min(axis=1) < gate)
        best = cost[rows].argmin(axis=1)
        if np.unique(best).size == best.size:
            track_of[rows] = best
            return track_of
        for i in rows:
            j = int(np.argmin(cost[i]))
            if cost[i, j] < gate:
                track_of[i] = j
                cost[:, j] = 1e5
        return track_of

    def _update(self, box, score, track_of) -> np.ndarray:
        """Update matched tracks, give every unmatched detection a label and a track when its
        score allows; (T_after,) the detection each track used this frame, -1 for none."""
        cfg, t, dt = self.config, self.t, self.dt
        det_index = np.full(len(self.ids), -1, np.int64)
        upd = np.flatnonzero((track_of >= 0) & (score > cfg.update_score))
        if upd.size:
            j = track_of[upd]
            z = box[upd]
            x, P = self.x[j], self.P[j]
            S = P[:, 0, 0] + cfg.measure_func_covariance
            K = P[:, :, 0] * (1.0 / S)[:, None]                   # (U,3) gain of one axis
            innov = z[:, 0:3] - x[:, 0:3]                          # (U,3) per axis
            x[:, 0:9] += (K[:, :, None] * innov[:, None, :]).reshape(-1, 9)
            P0 = P[:, 0, :].copy()
            P = P - K[:, :, None] * P0[:, None, :]                 # (I - K H) P, row by row
            P[:, 0, :] = (1.0 - K[:, 0:1]) * P0
            Ks = self.Ps[j] * (1.0 / (self.Ps[j] + cfg.measure_func_covariance))
            x[:, 9:13] += Ks[:, None] * (z[:, 3:7] - x[:, 9:13])
            self.Ps[j] = (1 - Ks) * self.Ps[j]
            # the frame after its birth: the detection itself, v = dt (p_t - p_{t-1}), a = 0
            second = self.born[j] == t - 1
            if second.any():
                zs = z[second]
                x[second, 0:3] = zs[:, 0:3]
                x[second, 3:6] = dt * innov[second]      # the prior is the birth box here
                x[second, 6:9] = 0.0
                x[second, 9:13] = zs[:, 3:7]
            self.x[j], self.P[j] = x, P
            gap = t - self.last[j]
            sig = 1.0 / (1.0 + np.exp(-score[upd].astype(np.float64)))
            self.c[j] = np.where(gap > 1, 1.0, self.c[j] + cfg.prediction_score_decay * 10 * sig)
            self.last[j] = t
            self.s[j] = score[upd]
            det_index[j] = upd
        free = np.flatnonzero(track_of < 0)
        labels = self.next_label + np.arange(free.size)
        self.next_label += free.size
        born = score[free] > cfg.init_score
        nb, bi = int(born.sum()), free[born]
        if nb:
            fb = np.zeros((nb, self._FLOATS))
            fb[:, 0:3], fb[:, 9:13] = box[bi, 0:3], box[bi, 3:7]    # x = [p, 0, 0, l w h θ]
            fb[:, 13:22] = _P0                                         # P = 0.01 I
            fb[:, 22], fb[:, 23], fb[:, 24] = 0.01, 1.0, score[bi]     # Ps, c = 1, s
            nb_ = np.zeros((nb, self._INTS), np.int64)
            nb_[:, 0], nb_[:, 1], nb_[:, 2] = labels[born], t, t
            self._bind(np.concatenate([self._f, fb]), np.concatenate([self._n, nb_]))
            det_index = np.concatenate([det_index, bi])
        return det_index

    def _tracks(self, det_index, prior, on_kitti: bool, pose) -> Tracks:
        cfg, t = self.config, self.t
        reported = (self.last == t) & (self.s >= cfg.post_score)
        self.shown[reported] = 1
        box = self.x[:, [0, 1, 2, 9, 10, 11, 12]]
        lwh, bbox2d = box[:, 3:6], None
        if on_kitti:
            cam = self._camera
            if pose is not None:        # its writer: the world box back to the LiDAR frame
                box = _register(box, np.linalg.inv(np.asarray(pose, np.float64)))
            xyz, yaw = cam.testbed(box)
            if pose is not None:
                xyz, yaw = lidar_to_world(xyz, yaw, np.broadcast_to(
                    np.asarray(pose, np.float64), (len(xyz), 4, 4)))
            prior = prior + (xyz - self.x[:, 0:3])       # the same box point as xyz
            if cam.P2 is not None:
                bbox2d = np.full((len(box), 4), np.nan)
                r = np.flatnonzero(reported)
                bbox2d[r] = cam.box2d(box[r])
        else:
            xyz, yaw = box[:, 0:3], wrap_angle(box[:, 6])
        return make_tracks(self.ids.copy(), xyz, lwh, yaw, frame=t, reported=reported,
                           confirmed=self.shown > 0, det_index=det_index, xyz_pred=prior,
                           velocity=self.x[:, 3:5].copy(), certainty=self.s.copy(),
                           score=self.s.copy(), bbox2d=bbox2d)


# --------------------------------------------------------------------------------------------
def make_tracker(preset: str = "casa", dt: float = 0.1, state_func_covariance: float | None = None,
                 measure_func_covariance: float | None = None,
                 prediction_score_decay: float | None = None,
                 max_prediction_num: int | None = None,
                 max_prediction_num_for_new_object: int | None = None,
                 input_score: float | None = None, init_score: float | None = None,
                 update_score: float | None = None, post_score: float | None = None,
                 association_gate: float | None = None) -> CasTrack:
    """CasTrack with the shipped online config of detector `preset` (casa, pointrcnn, pvrcnn,
    second: CONFIGS); a setting given replaces that config's value."""
    given = {k: v for k, v in dict(
        state_func_covariance=state_func_covariance,
        measure_func_covariance=measure_func_covariance,
        prediction_score_decay=prediction_score_decay, max_prediction_num=max_prediction_num,
        max_prediction_num_for_new_object=max_prediction_num_for_new_object,
        input_score=input_score, init_score=init_score, update_score=update_score,
        post_score=post_score, association_gate=association_gate).items() if v is not None}
    return CasTrack(config_for(preset, **given), dt=dt)


# what `robmot track` writes for it by default (sim/cli/track.py, Writing): the code's reader
# never tracks a sequence's last frame
make_tracker.writing = {"last_frame": "skip"}
