"""KITTI calibration and pose files: LiDAR -> camera (Calib) and per-frame LiDAR -> world
poses (sim.io.kitti)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robmot.projection import pose_problem
from sim.base.errors import InputFormatError, UserError
from sim.io.kitti.layout import _INT_RE, MAX_FRAME, read_bytes

# velo -> camera axes when no calibration is given (camera at the sensor origin)
DEFAULT_VELO_TO_CAM = np.array([[0.0, -1.0, 0.0, 0.0],
                                [0.0, 0.0, -1.0, 0.0],
                                [1.0, 0.0, 0.0, 0.0],
                                [0.0, 0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)
class Calib:
    """velo_to_cam (4,4): LiDAR -> rectified camera, R_rect · Tr_velo_cam; P2 (3,4): the left
    colour camera's projection matrix (rectified camera -> image, KITTI's ``P2:``), or None
    when the calibration file has none."""

    velo_to_cam: np.ndarray
    P2: np.ndarray | None = None
    path: Path | None = None      # the file it was read from (read_calib), for messages

    def p2_problem(self) -> str | None:
        """Why P2 cannot project (None when it can, or when there is no P2): non-finite, or
        its left 3x3 block K·R is singular (an all-zero P2 maps every point nowhere)."""
        if self.P2 is None:
            return None
        P = np.asarray(self.P2, dtype=np.float64)
        if not np.all(np.isfinite(P)):
            return "expected finite numbers, got nan/inf"
        if np.linalg.matrix_rank(P[:, :3]) < 3:
            return (f"a degenerate projection (its left 3x3 block has rank "
                    f"{np.linalg.matrix_rank(P[:, :3])}, expected 3)")
        return None

    def require_p2(self, what: str) -> np.ndarray:
        """P2, or one UserError naming the file when it is missing or cannot project; `what`
        says what needs it."""
        where = self.path if self.path is not None else "calibration"
        if self.P2 is None:
            raise UserError(f"{where}: {what} needs the camera matrix P2 (a 'P2:' line)")
        problem = self.p2_problem()
        if problem:
            raise UserError(f"{where}: 'P2': {problem}, and {what} needs it to project boxes "
                            "into the image")
        return self.P2

    @property
    def cam_to_velo(self) -> np.ndarray:
        return np.linalg.inv(self.velo_to_cam)

    @staticmethod
    def default() -> Calib:
        return Calib(DEFAULT_VELO_TO_CAM.copy())


_CALIB_KEYS = {"R_rect": ("R_rect", 9), "R0_rect": ("R_rect", 9),
               "Tr_velo_cam": ("Tr_velo_cam", 12), "Tr_velo_to_cam": ("Tr_velo_cam", 12),
               "P2": ("P2", 12), "P_rect_02": ("P2", 12)}


def read_calib(path: str | Path) -> Calib:
    """KITTI calib file: tracking keys ``R_rect`` / ``Tr_velo_cam`` or object-style
    ``R0_rect:`` / ``Tr_velo_to_cam:`` (with or without the colon); ``P2:`` (or KITTI raw's
    ``P_rect_02:``) when present."""
    path = Path(path)
    lines = read_bytes(path, "calibration").decode("utf-8", "replace").splitlines()
    found: dict[str, np.ndarray] = {}
    for lineno, line in enumerate(lines, 1):
        tokens = line.replace(":", " ", 1).split()
        if not tokens or tokens[0] not in _CALIB_KEYS:
            continue
        key, n = _CALIB_KEYS[tokens[0]]
        vals = _numbers(tokens[1:], path, lineno)
        if len(vals) != n:
            raise InputFormatError(
                path, lineno, f"'{tokens[0]}': expected {n} numbers, got {len(vals)}"
            )
        found[key] = vals
    for key in ("R_rect", "Tr_velo_cam"):
        if key not in found:
            raise InputFormatError(path, None, f"missing '{key}' (or its object-style name)")
    r = np.eye(4)
    r[:3, :3] = found["R_rect"].reshape(3, 3)
    tr = np.eye(4)
    tr[:3, :] = found["Tr_velo_cam"].reshape(3, 4)
    for key, m in (("R_rect", r), ("Tr_velo_cam", tr)):
        problem = pose_problem(m)     # both are rigid: a rotation (and a translation)
        if problem:
            raise InputFormatError(path, None, f"'{key}': {problem}")
    p2 = found["P2"].reshape(3, 4) if "P2" in found else None
    return Calib(r @ tr, p2, path)


def read_poses(path: str | Path) -> np.ndarray:
    """``pose/NNNN.txt``: one line per frame, 12 numbers of a 3x4 LiDAR->world pose, optionally
    led by the frame number (13). Returns (F,4,4); frames never given hold NaN. Each pose
    must be rigid (robmot.projection.pose_problem), each frame given once, frames <=
    MAX_FRAME."""
    path = Path(path)
    lines = read_bytes(path, "poses").decode("utf-8", "replace").splitlines()
    frames: list[int]
    mats: list[np.ndarray]
    seen: dict[int, int]
    frames, mats, seen = [], [], {}
    for lineno, line in enumerate(lines, 1):
        tokens = line.split()
        if not tokens:
            continue
        if len(tokens) not in (12, 13):
            raise InputFormatError(path, lineno, f"expected 12 numbers (3x4 pose) or 13 "
                                   f"(frame + pose), got {len(tokens)}")
        if len(tokens) == 13:
            if not _INT_RE.match(tokens[0]) or not 0 <= int(tokens[0]) <= MAX_FRAME:
                raise InputFormatError(path, lineno, f"expected a frame number 0 to "
                                       f"{MAX_FRAME:,}, got {tokens[0]!r}")
            frames.append(int(tokens[0]))
            tokens = tokens[1:]
        else:
            frames.append(len(frames))
        if frames[-1] > MAX_FRAME:
            raise InputFormatError(path, lineno, f"more than {MAX_FRAME + 1:,} poses")
        if frames[-1] in seen:
            raise InputFormatError(path, lineno, f"frame {frames[-1]} has a pose already "
                                   f"(line {seen[frames[-1]]})")
        seen[frames[-1]] = lineno
        m = np.vstack([_numbers(tokens, path, lineno).reshape(3, 4), [0.0, 0.0, 0.0, 1.0]])
        problem = pose_problem(m)
        if problem:
            raise InputFormatError(path, lineno, f"pose of frame {frames[-1]}: {problem}")
        mats.append(m[:3].ravel())
    n = max(frames) + 1 if frames else 0
    poses = np.full((n, 4, 4), np.nan)
    poses[:, 3, :] = (0.0, 0.0, 0.0, 1.0)
    if frames:
        poses[np.asarray(frames), :3, :] = np.asarray(mats).reshape(-1, 3, 4)
    return poses


def _numbers(tokens: list[str], path: str | Path, lineno: int) -> np.ndarray:
    try:
        vals = np.array([float(t) for t in tokens])
    except ValueError:
        bad = next(t for t in tokens if not _is_float(t))
        raise InputFormatError(path, lineno, f"expected a number, got {bad!r}") from None
    if not np.all(np.isfinite(vals)):
        raise InputFormatError(path, lineno, "expected finite numbers, got nan/inf")
    return vals


def _is_float(tok: str) -> bool:
    try:
        float(tok)
        return True
    except ValueError:
        return False


def poses_for(poses: np.ndarray, frames: np.ndarray, path: str | Path) -> np.ndarray:
    """(len(frames),4,4) poses of the given frames; UserError when a frame has none."""
    frames = np.asarray(frames, dtype=np.int64)
    missing = frames >= poses.shape[0]
    missing[~missing] = np.isnan(poses[frames[~missing], 0, 0])
    if missing.any():
        raise InputFormatError(path, None, f"no pose for frame {int(frames[missing][0])}")
    out: np.ndarray = poses[frames]
    return out

