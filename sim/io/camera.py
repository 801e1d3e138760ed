"""3D boxes into the camera image: the 2D box and the output rule of the authors' C++.

The authors' C++ (github.com/MohamedNagyMostafa/RobMOT, snapshot c30744c) writes a KITTI row
for a track detected this frame only when (src/util.cpp, Helper::saveTrackingData, 426-443)

  - the track's LiDAR-frame location has 0 < x < 120 and -120 < y < 120
    (Helper::insideFOVCam, util.cpp:75-78; `in_lidar_range` here), and
  - the 2D box of its detected 3D box touches the image: one of the 2D box's four corners lies
    strictly inside (0, 1242) × (0, 375) (Helper::checkPointInsideImage, util.cpp:301-307;
    `ImageBoxes.touches`). A box that covers the whole image with every corner outside it
    does not count;

and the 2D box it writes is that projection (PointCloudCalibration::boundingBoxProjection,
src/calibration_module/PointCloudCalibration.cpp:152-225): the 8 corners of the KITTI box
(upright in the rectified camera frame, location = bottom centre) through P2, u = p₀/p₂ and
v = p₁/p₂ each rounded with C's round() (half away from zero, not numpy's half to even), their
min and max, then clamped to [0, 1242] × [0, 375] (Helper::pointModifier, util.cpp:309-316).
Corners behind the camera are divided by their negative depth, as the C++ does (no clipping
at the image plane), so a box reaching behind the camera projects to a meaningless 2D box.

The C++ parses a detection's x y z h w l rotation_y into floats (util.cpp:229) and takes cos
and sin of the float angle (util.cpp:237-239, float overloads); the rest is double. With
`float32=True` the box is built the same way, which reproduces its rounding at a .5 boundary
(one box in 113,602 of the vendored reference rows differs by a pixel without it).

The image size is hard-coded in the C++ (util.cpp:303-304 and 311-312), KITTI's nominal
1242 × 375 for every sequence, although KITTI tracking images are 1224-1242 × 370-376 px; it
reads no image. `IMAGE_SIZE` is that size; pass a sequence's own size to project into it.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from sim.io.kitti import Calib, lidar_to_cam

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

IMAGE_SIZE: tuple[int, int] = (1242, 375)    # (width, height) [px], as the C++ hard-codes it
LIDAR_RANGE: tuple[float, float] = (120.0, 120.0)  # 0 < x < 120, |y| < 120 [m] (insideFOVCam)
NEAR_PLANE = 0.1   # [m] kitti_image_boxes projects corners nearer the camera plane from here


@dataclass(frozen=True, eq=False)
class ImageBoxes:
    """box (K,4) x1 y1 x2 y2 [px]: the projected 3D box, rounded and clamped to the image;
    touches (K,): a corner of the unclamped 2D box lies strictly inside the image."""

    box: np.ndarray
    touches: np.ndarray


def box_corners_cam(xyz_cam: ArrayLike, hwl: ArrayLike, rotation_y: ArrayLike,
                    float32: bool = False) -> np.ndarray:
    """(K,8,3) corners of KITTI camera boxes: location = bottom centre, x right, y down, z
    forward, heading rotation_y about the camera y axis; the corner order of the C++
    (util.cpp:241-244): bottom face first (y = 0), then the top face (y = -h).

    float32: the box parameters rounded to float32 and cos/sin rounded to float32 first, as
    the C++ computes them (glibc's cosf/sinf are correctly rounded: cos of the float in
    double, rounded to float, is the same number)."""
    f: Callable[[ArrayLike], np.ndarray]
    f = (lambda a: np.asarray(a, dtype=np.float32).astype(np.float64)) if float32 else (
        lambda a: np.asarray(a, dtype=np.float64))
    xyz = f(xyz_cam).reshape(-1, 3)
    hwl = f(hwl).reshape(-1, 3)
    ry = f(rotation_y).reshape(-1)
    h, w, ln = hwl[:, 0:1], hwl[:, 1:2], hwl[:, 2:3]
    sx = np.array([1, 1, -1, -1, 1, 1, -1, -1], dtype=np.float64) / 2.0
    sz = np.array([1, -1, -1, 1, 1, -1, -1, 1], dtype=np.float64) / 2.0
    top = np.array([0, 0, 0, 0, 1, 1, 1, 1], dtype=np.float64)
    cx, cy, cz = ln * sx, -h * top, w * sz                  # (K,8) each, before the rotation
    c, s = f(np.cos(ry))[:, None], f(np.sin(ry))[:, None]
    # R_y(ry) = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    return np.stack([c * cx + s * cz + xyz[:, 0:1],
                     cy + xyz[:, 1:2],
                     -s * cx + c * cz + xyz[:, 2:3]], axis=-1)


def project(points_cam: ArrayLike, P: ArrayLike) -> np.ndarray:
    """(...,2) pixel (u, v) of rectified-camera points (...,3) through a 3x4 projection."""
    p = np.asarray(points_cam, dtype=np.float64)
    P = np.asarray(P, dtype=np.float64)
    uvw = p @ P[:, :3].T + P[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        out: np.ndarray = uvw[..., :2] / uvw[..., 2:3]
        return out


def round_half_away(x: ArrayLike) -> np.ndarray:
    """C's round(): to the nearest integer, halves away from zero (exact: x − trunc(x) is)."""
    x = np.asarray(x, dtype=np.float64)
    t = np.trunc(x)
    with np.errstate(invalid="ignore"):
        out: np.ndarray = t + np.where(np.abs(x - t) >= 0.5, np.sign(x), 0.0)
        return out


def image_boxes_cam(xyz_cam: ArrayLike, hwl: ArrayLike, rotation_y: ArrayLike, P2: ArrayLike,
                    image_size: Sequence[float] = IMAGE_SIZE,
                    float32: bool = False) -> ImageBoxes:
    """KITTI camera boxes -> their 2D boxes and whether they touch the image, as the C++
    (`float32`: the box built in its precision, see box_corners_cam)."""
    corners = box_corners_cam(xyz_cam, hwl, rotation_y, float32)
    uv = round_half_away(project(corners, P2))                                     # (K,8,2)
    lo, hi = uv.min(axis=1), uv.max(axis=1)                                        # (K,2)
    w, h = float(image_size[0]), float(image_size[1])

    def inside(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return (x > 0) & (x < w) & (y > 0) & (y < h)

    with np.errstate(invalid="ignore"):
        touches = (inside(lo[:, 0], lo[:, 1]) | inside(hi[:, 0], hi[:, 1])
                   | inside(hi[:, 0], lo[:, 1]) | inside(lo[:, 0], hi[:, 1]))
    box = np.concatenate([lo, hi], axis=1)
    # a corner exactly in the camera plane has no pixel (0/0): such a box touches nothing
    finite = np.isfinite(box).all(axis=1)
    box = np.where(finite[:, None], box, 0.0)
    box[:, 0::2] = np.clip(box[:, 0::2], 0.0, w)
    box[:, 1::2] = np.clip(box[:, 1::2], 0.0, h)
    return ImageBoxes(box, touches & finite)


def image_boxes(xyz: ArrayLike, lwh: ArrayLike, yaw: ArrayLike, calib: Calib,
                image_size: Sequence[float] = IMAGE_SIZE,
                point: str = "centre") -> ImageBoxes:
    """LiDAR-frame boxes (xyz the box `point`, see sim.io.kitti.cam_to_lidar; lwh; yaw) ->
    their 2D boxes in the left colour camera (needs calib.P2)."""
    if calib.P2 is None:
        raise ValueError("image_boxes: the calibration has no P2")
    problem = calib.p2_problem()
    if problem:
        raise ValueError(f"image_boxes: P2: {problem}")
    loc, hwl, ry = lidar_to_cam(xyz, lwh, yaw, calib, point=point)
    return image_boxes_cam(loc, hwl, ry, calib.P2, image_size)


def kitti_image_boxes(xyz: ArrayLike, lwh: ArrayLike, yaw: ArrayLike, calib: Calib,
                      image_size: Sequence[float]) -> np.ndarray:
    """(K,4) 2D boxes of LiDAR-frame boxes (centres) as KITTI's labels and the 3D detectors'
    files carry them (a KITTI replay writes these, sim/run/replay.py): corners through P2, those
    nearer than NEAR_PLANE to the camera plane moved onto it, min / max, not rounded, clipped
    to [0, width - 1] × [0, height - 1]. (`image_boxes` is the authors' C++ rule instead.)"""
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    if xyz.shape[0] == 0:
        return np.zeros((0, 4))
    loc, hwl, ry = lidar_to_cam(xyz, lwh, yaw, calib)
    corners = box_corners_cam(loc, hwl, ry)
    corners[..., 2] = np.maximum(corners[..., 2], NEAR_PLANE)
    uv = project(corners, calib.P2)  # type: ignore[arg-type]  # P2 None: numpy raises, as before
    lo, hi = uv.min(axis=1), uv.max(axis=1)
    w, h = image_size[0] - 1.0, image_size[1] - 1.0
    return np.column_stack([np.clip(lo[:, 0], 0, w), np.clip(lo[:, 1], 0, h),
                            np.clip(hi[:, 0], 0, w), np.clip(hi[:, 1], 0, h)])


def in_lidar_range(xyz: ArrayLike, limits: Sequence[float] = LIDAR_RANGE) -> np.ndarray:
    """(K,) 0 < x < limits[0] and |y| < limits[1] for LiDAR-frame points (insideFOVCam)."""
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    out: np.ndarray = (xyz[:, 0] > 0) & (xyz[:, 0] < limits[0]) & (np.abs(xyz[:, 1]) < limits[1])
    return out
