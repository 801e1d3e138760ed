"""Detections LiDAR → world with the ego pose (a 4×4 LiDAR→world transform)."""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from robmot._typing import FloatArray

RIGID_TOL = 1e-3      # max |RᵀR − I| of a pose read from a file with a few decimals
MAX_TRANSLATION = 1e7  # [m]


def pose_problem(pose: ArrayLike) -> str | None:
    """Why a 4x4 LiDAR->world pose is not usable (shape, non-finite, not a rotation plus a
    translation within RIGID_TOL, translation beyond MAX_TRANSLATION), else None."""
    pose = np.asarray(pose)
    if pose.shape != (4, 4):
        return f"expected a 4x4 matrix, got shape {pose.shape}"
    if not np.all(np.isfinite(pose)):
        return "expected finite numbers, got nan/inf"
    R = pose[:3, :3]
    # RᵀR = I and det R = +1: a rotation (no scale, shear or mirror)
    err = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if err > RIGID_TOL or np.linalg.det(R) <= 0:
        return (f"expected a rotation (RᵀR = I within {RIGID_TOL:g}, det R = +1), got "
                f"max |RᵀR − I| = {err:.3g}, det R = {np.linalg.det(R):.3g}")
    if np.any(np.abs(pose[:3, 3]) > MAX_TRANSLATION):
        return f"expected a translation within {MAX_TRANSLATION:g} m, got {pose[:3, 3].tolist()}"
    if np.any(np.abs(pose[3] - (0.0, 0.0, 0.0, 1.0)) > RIGID_TOL):
        return f"expected the last row 0 0 0 1, got {pose[3].tolist()}"
    return None


def _surely_usable(p: list[list[float]]) -> bool:
    """True only for a 4x4 pose (nested lists of floats) that `pose_problem` accepts: its
    checks in plain Python floats, a few µs where numpy spends ~40 on a 4x4 (once a frame).
    The rigidity test keeps a margin (numpy sums RᵀR in another order): a pose near a bound,
    or anything unusual, is left to `pose_problem`, which decides and says why."""
    (a, b, c, tx), (d, e, f, ty), (g, h, i, tz), (l0, l1, l2, l3) = p
    if not math.isfinite(a + b + c + tx + d + e + f + ty + g + h + i + tz + l0 + l1 + l2 + l3):
        return False          # a nan or an inf among them (or finite ones that overflow)
    err = max(abs(a * a + d * d + g * g - 1.0), abs(b * b + e * e + h * h - 1.0),
              abs(c * c + f * f + i * i - 1.0), abs(a * b + d * e + g * h),
              abs(a * c + d * f + g * i), abs(b * c + e * f + h * i))
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    tol = RIGID_TOL
    return (err <= tol - 1e-9 and det > 0.5       # RᵀR = I within tol: det is ±1 ± 0.003
            and max(abs(tx), abs(ty), abs(tz)) <= MAX_TRANSLATION
            and abs(l0) <= tol and abs(l1) <= tol and abs(l2) <= tol and abs(l3 - 1.0) <= tol)


def check_pose(pose: ArrayLike, where: str = "ego_pose") -> FloatArray:
    """The pose as a float64 4x4 array; ValueError naming `where` when it is not usable."""
    if (type(pose) is np.ndarray and pose.dtype == np.float64 and pose.shape == (4, 4)
            and _surely_usable(pose.tolist())):
        return pose           # what np.asarray(pose, dtype=np.float64) returns for it
    try:
        arr = np.asarray(pose, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: expected a 4x4 matrix of numbers") from None
    problem = pose_problem(arr)
    if problem:
        raise ValueError(f"{where}: {problem}")
    return arr


def wrap_angle(yaw: FloatArray) -> FloatArray:
    """Angles wrapped to (−π, π], the testbed's convention; the array itself when every angle
    is in it already (the common case, two reductions)."""
    if yaw.size == 0 or (yaw.min() > -np.pi and yaw.max() <= np.pi):
        return yaw
    # the floor form gives [−π, π), so −π -> π
    out: FloatArray = yaw - 2.0 * np.pi * np.floor((yaw + np.pi) / (2.0 * np.pi))
    return np.where(out == -np.pi, np.pi, out)


def to_world(xyz: FloatArray, yaw: FloatArray,
             ego_pose: ArrayLike | None) -> tuple[FloatArray, FloatArray]:
    """Box centres and headings in the world frame, headings wrapped to (−π, π]. `ego_pose`
    None is exactly the identity: the same values as np.eye(4) (headings wrapped too)."""
    xyz_w, yaw_w = to_world_unwrapped(xyz, yaw, ego_pose)
    return xyz_w, wrap_angle(yaw_w)


def to_world_unwrapped(xyz: FloatArray, yaw: FloatArray,
                       ego_pose: ArrayLike | None) -> tuple[FloatArray, FloatArray]:
    """`to_world` before the headings are wrapped (the compiled step wraps them itself)."""
    if ego_pose is None:
        return xyz, yaw
    ego_pose = check_pose(ego_pose)
    R = ego_pose[:3, :3]
    xyz_w = xyz @ R.T + ego_pose[:3, 3]
    return xyz_w, yaw + math.atan2(R[1, 0], R[0, 0])
