"""Detections LiDAR → world with the ego pose (a 4×4 LiDAR→world transform)."""
from __future__ import annotations

import math

import numpy as np


def to_world(xyz: np.ndarray, yaw: np.ndarray, ego_pose: np.ndarray | None):
    """Box centres and headings in the world frame. `ego_pose` None means identity."""
    if ego_pose is None:
        return xyz, yaw
    R = ego_pose[:3, :3]
    xyz_w = xyz @ R.T + ego_pose[:3, 3]
    yaw_w = yaw + math.atan2(R[1, 0], R[0, 0])
    # wrap to (−π, π]
    yaw_w = yaw_w - 2.0 * np.pi * np.floor((yaw_w + np.pi) / (2.0 * np.pi))
    return xyz_w, yaw_w
