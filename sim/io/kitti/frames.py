"""Boxes between the camera, LiDAR and world frames (sim.io.kitti: the conventions)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from sim.base.geometry import wrap_angle
from sim.io.kitti.calib import Calib, poses_for
from sim.io.kitti.parse import KittiSequence

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


def _rows_times(v: np.ndarray, m: np.ndarray) -> np.ndarray:
    """v (K,n) -> (m @ v_k) per row. einsum, not v @ m.T: a BLAS call for K x 3 x 3 spins up
    threads and is ~5x slower on a busy machine."""
    out: np.ndarray = np.einsum("kj,ij->ki", v, m)
    return out


POINTS = ("centre", "bottom")


def _check_point(point: str) -> None:
    if point not in POINTS:
        raise ValueError(f"box point: expected one of {list(POINTS)}, got {point!r}")


def cam_to_lidar(xyz_cam: ArrayLike, hwl: ArrayLike, rotation_y: ArrayLike,
                 calib: Calib | None = None,
                 point: str = "centre") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """KITTI camera boxes (bottom centre) -> LiDAR boxes: (xyz (K,3), lwh (K,3), yaw (K,)).

    point: which point of the box xyz is. "centre": the box centre (default). "bottom": the
    centre of the box's bottom face, KITTI's camera-frame location, moved to the LiDAR frame,
    which is the point the authors' C++ tracks (src/util.cpp:248-252). A KITTI box is upright
    in the camera frame; the camera and the LiDAR are tilted by about a degree, so in the
    LiDAR's bird's-eye view the two points differ by h/2 times that tilt (about 1 cm)."""
    _check_point(point)
    tinv = (calib or Calib.default()).cam_to_velo
    hwl = np.asarray(hwl, dtype=np.float64)
    centre = np.asarray(xyz_cam, dtype=np.float64).copy()
    if point == "centre":
        centre[:, 1] -= hwl[:, 0] / 2         # camera y points down: the centre is h/2 above
    xyz = _rows_times(centre, tinv[:3, :3]) + tinv[:3, 3]
    # heading in camera = cos(ry)·e_x - sin(ry)·e_z
    b = np.column_stack([tinv[:2, 0], -tinv[:2, 2]])
    ry = np.asarray(rotation_y, dtype=np.float64)
    v = _rows_times(np.column_stack([np.cos(ry), np.sin(ry)]), b)
    yaw = np.arctan2(v[:, 1], v[:, 0])
    return xyz, hwl[:, [2, 1, 0]].copy(), wrap_angle(yaw)


def lidar_to_cam(xyz: ArrayLike, lwh: ArrayLike, yaw: ArrayLike, calib: Calib | None = None,
                 point: str = "centre") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LiDAR boxes (xyz the box `point`, see cam_to_lidar) -> KITTI camera boxes:
    (xyz_cam bottom centre, hwl, rotation_y)."""
    _check_point(point)
    t = (calib or Calib.default()).velo_to_cam
    tinv = np.linalg.inv(t)
    lwh = np.asarray(lwh, dtype=np.float64)
    centre = _rows_times(np.asarray(xyz, dtype=np.float64), t[:3, :3]) + t[:3, 3]
    if point == "centre":
        centre[:, 1] += lwh[:, 2] / 2
    b = np.column_stack([tinv[:2, 0], -tinv[:2, 2]])
    yaw = np.asarray(yaw, dtype=np.float64)
    q = _rows_times(np.column_stack([np.cos(yaw), np.sin(yaw)]), np.linalg.inv(b))
    ry = np.arctan2(q[:, 1], q[:, 0])
    return centre, lwh[:, [2, 1, 0]].copy(), wrap_angle(ry)


def _pose_heading(poses_k: np.ndarray) -> np.ndarray:
    # the heading a pose adds, as robmot.projection.to_world applies it: atan2(R10, R00)
    out: np.ndarray = np.arctan2(poses_k[:, 1, 0], poses_k[:, 0, 0])
    return out


def lidar_to_world(xyz: ArrayLike, yaw: ArrayLike,
                   poses_k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-box pose (K,4,4): LiDAR -> world position and heading (as the tracker does it)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    out = np.einsum("kij,kj->ki", poses_k[:, :3, :3], xyz) + poses_k[:, :3, 3]
    return out, wrap_angle(np.asarray(yaw, dtype=np.float64) + _pose_heading(poses_k))


def world_to_lidar(xyz: ArrayLike, yaw: ArrayLike,
                   poses_k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of lidar_to_world, exactly."""
    xyz = np.asarray(xyz, dtype=np.float64)
    inv = np.linalg.inv(poses_k[:, :3, :3])
    out = np.einsum("kij,kj->ki", inv, xyz - poses_k[:, :3, 3])
    return out, wrap_angle(np.asarray(yaw, dtype=np.float64) - _pose_heading(poses_k))


@dataclass(frozen=True, eq=False)
class LidarBoxes:
    """A sequence's boxes in the LiDAR frame (or world frame when poses were applied).

    frame, track_id, type, score, bbox2d as in KittiSequence; xyz (K,3) box centre (or the
    box point cam_to_lidar was given), lwh (K,3), yaw (K,). ego_pose (F,4,4) LiDAR->world per
    frame, or None."""

    frame: np.ndarray
    track_id: np.ndarray
    type: np.ndarray
    xyz: np.ndarray
    lwh: np.ndarray
    yaw: np.ndarray
    score: np.ndarray
    bbox2d: np.ndarray
    ego_pose: np.ndarray | None = None

    def __len__(self) -> int:
        n: int = self.frame.shape[0]
        return n


def to_lidar(seq: KittiSequence, calib: Calib | None = None, point: str = "centre") -> LidarBoxes:
    xyz, lwh, yaw = cam_to_lidar(seq.xyz_cam, seq.hwl, seq.rotation_y, calib, point)
    return LidarBoxes(seq.frame, seq.track_id, seq.type, xyz, lwh, yaw, seq.score, seq.bbox2d)


def to_world(boxes: LidarBoxes, poses: np.ndarray, path: str | Path) -> LidarBoxes:
    """Apply the per-frame LiDAR->world pose to every box."""
    pk = poses_for(poses, boxes.frame, path)
    xyz, yaw = lidar_to_world(boxes.xyz, boxes.yaw, pk)
    return LidarBoxes(boxes.frame, boxes.track_id, boxes.type, xyz, boxes.lwh, yaw,
                      boxes.score, boxes.bbox2d, poses)

