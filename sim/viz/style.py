"""Colours and BEV geometry shared by the Rerun recorder and the BEV picture (numpy only)."""
from __future__ import annotations

import numpy as np

from sim.base.frames import ORIGINS

# detection origin -> RGBA, in sim.base.frames.ORIGINS order: true, ghost, clutter, duplicate
ORIGIN_RGBA = np.array([[46, 160, 67, 255],     # true: green
                        [214, 39, 190, 255],    # ghost: magenta
                        [255, 140, 0, 255],     # clutter: orange
                        [23, 190, 207, 255]],   # duplicate: cyan
                       dtype=np.uint8)
assert len(ORIGIN_RGBA) == len(ORIGINS)

TRUTH_RGBA = np.array([235, 235, 235, 255], dtype=np.uint8)   # evaluable vehicle
HIDDEN_RGBA = np.array([128, 128, 128, 150], dtype=np.uint8)  # not evaluable (DontCare)
EGO_RGBA = np.array([66, 133, 244, 255], dtype=np.uint8)
OCCLUDER_RGBA = np.array([140, 110, 80, 255], dtype=np.uint8)

OCCLUDER_HEIGHT = 4.0     # [m] occluders are BEV polygons; drawn extruded to this height
EGO_LWH = (4.5, 1.9, 1.6)  # [m] drawn ego box (the truth sources do not report the ego's size)
LIDAR_HEIGHT = 1.73       # [m] LiDAR above the ground (KITTI), to put the ego box on the ground


def track_rgba(ids: np.ndarray, alpha: int = 255) -> np.ndarray:
    """A stable, well-spread colour per track id (golden-ratio hues), (T,4) uint8."""
    out = _PALETTE[np.asarray(ids, dtype=np.int64) % len(_PALETTE)]
    out[:, 3] = alpha
    return out


def hsv_rgba(h: np.ndarray, s: float, v: float, alpha: int) -> np.ndarray:
    i = np.floor(h * 6.0).astype(np.int64) % 6
    f = h * 6.0 - np.floor(h * 6.0)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    vv = np.full_like(h, v)
    pp = np.full_like(h, p)
    r = np.choose(i, [vv, q, pp, pp, t, vv])
    g = np.choose(i, [t, vv, vv, q, pp, pp])
    b = np.choose(i, [pp, pp, t, vv, vv, q])
    out = np.empty((h.shape[0], 4), dtype=np.uint8)
    out[:, 0], out[:, 1], out[:, 2] = r * 255, g * 255, b * 255
    out[:, 3] = alpha
    return out


def yaw_quaternions(yaw: np.ndarray) -> np.ndarray:
    """Rotation about z as (x, y, z, w) quaternions, (N,4)."""
    q = np.zeros((yaw.shape[0], 4), dtype=np.float32)
    q[:, 2] = np.sin(0.5 * yaw)
    q[:, 3] = np.cos(0.5 * yaw)
    return q


def bev_corners(xy: np.ndarray, lw: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Footprint corners of N boxes, (N,4,2), counter-clockwise from front-left."""
    c, s = np.cos(yaw), np.sin(yaw)
    half = 0.5 * lw
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=np.float64)   # (4,2)
    dx = local[None, :, 0] * half[:, None, 0]
    dy = local[None, :, 1] * half[:, None, 1]
    x = xy[:, None, 0] + c[:, None] * dx - s[:, None] * dy
    y = xy[:, None, 1] + s[:, None] * dx + c[:, None] * dy
    return np.stack([x, y], axis=-1)


def ellipses(xy: np.ndarray, P_xx: np.ndarray, P_yy: np.ndarray, z: np.ndarray,
             n_sigma: float = 2.0, n_points: int = 17) -> np.ndarray:
    """Axis-aligned n_sigma ellipses of the (x, y) covariance diagonal, (T, n_points, 3),
    closed."""
    a = np.linspace(0.0, 2.0 * np.pi, n_points)
    out = np.empty((xy.shape[0], n_points, 3), dtype=np.float32)
    out[:, :, 0] = xy[:, None, 0] + n_sigma * np.sqrt(np.maximum(P_xx, 0))[:, None] * np.cos(a)
    out[:, :, 1] = xy[:, None, 1] + n_sigma * np.sqrt(np.maximum(P_yy, 0))[:, None] * np.sin(a)
    out[:, :, 2] = z[:, None]
    return out


def fov_outline(
    sensor_range: float, fov_deg: float, n_points: int = 73
) -> tuple[np.ndarray, np.ndarray]:
    """Range circle (n,2) and FOV wedge (m,2) in the sensor frame (x forward); wedge empty at
    360°."""
    a = np.linspace(0.0, 2.0 * np.pi, n_points)
    circle = sensor_range * np.stack([np.cos(a), np.sin(a)], axis=1)
    if fov_deg >= 360.0:
        return circle, np.zeros((0, 2))
    half = np.radians(fov_deg) / 2.0
    arc = np.linspace(-half, half, max(3, int(n_points * fov_deg / 360.0)))
    wedge = np.vstack([[0.0, 0.0], sensor_range * np.stack([np.cos(arc), np.sin(arc)], axis=1),
                       [0.0, 0.0]])
    return circle, wedge


def pose_yaw(pose: np.ndarray) -> float:
    return float(np.arctan2(pose[1, 0], pose[0, 0]))


# 256 golden-ratio hues: neighbouring ids get distant colours; lookup instead of HSV per frame
_PALETTE = hsv_rgba(np.mod(np.arange(256) * 0.618033988749895, 1.0), 0.75, 0.95, 255)
