"""Folders of KITTI sequence files, a sequence's calibration and pose companions, and one
sequence loaded into the tracker's frame (sim.io.kitti)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.base.errors import UserError
from sim.io.kitti.calib import Calib, poses_for, read_calib, read_poses
from sim.io.kitti.frames import LidarBoxes, _check_point, to_lidar
from sim.io.kitti.layout import _SEQ_FILE_RE, sequence_name
from sim.io.kitti.parse import KittiSequence, read_sequence


def sequence_files(folder: str | Path, what: str = "detections") -> list[Path]:
    """NNNN.txt / NNNN.txt.gz files of a folder, sorted by sequence name; UserError when the
    folder or the files are missing, or a sequence is there in both forms."""
    folder = Path(folder)
    if not folder.is_dir():
        raise UserError(f"{folder}: {what} folder not found")
    by_name: dict[str, Path] = {}
    try:
        entries = sorted(folder.iterdir())
    except OSError as exc:
        raise UserError(f"{folder}: cannot list the {what} folder ({exc.strerror})") from None
    for p in entries:
        m = _SEQ_FILE_RE.fullmatch(p.name)
        if not m:
            continue
        if not p.is_file():     # a folder, FIFO or broken link named like a sequence
            kind = ("a broken symbolic link" if p.is_symlink() and not p.exists() else
                    "a folder" if p.is_dir() else "not a regular file")
            raise UserError(f"{p}: named like a sequence file but is {kind}; remove or "
                            "rename it")
        if m.group(1) in by_name:
            raise UserError(f"{folder}: sequence {m.group(1)} is there twice "
                            f"({by_name[m.group(1)].name} and {p.name}); keep one")
        by_name[m.group(1)] = p
    if not by_name:
        raise UserError(f"{folder}: no sequence files NNNN.txt in the {what} folder")
    return [by_name[k] for k in sorted(by_name)]


def companion(folder: str | Path, seq_file: Path, what: str) -> Path:
    """calib/NNNN.txt(.gz) or pose/NNNN.txt(.gz) for a sequence; UserError when missing."""
    name = sequence_name(seq_file)
    for p in (Path(folder) / f"{name}.txt", Path(folder) / f"{name}.txt.gz"):
        if p.is_file():
            return p
    raise UserError(f"{Path(folder) / (name + '.txt')}: {what} file for sequence {name} not found")


def load_sequence(path: str | Path, calib_dir: str | Path | None = None,
                  pose_dir: str | Path | None = None,
                  point: str = "centre") -> tuple[KittiSequence, LidarBoxes, Calib | None]:
    """Read one sequence to the tracker's frame: (KittiSequence, LidarBoxes, Calib|None).

    LidarBoxes.xyz/yaw are in the LiDAR frame, xyz the box `point` (see cam_to_lidar);
    LidarBoxes.ego_pose holds the per-frame LiDAR->world poses when pose_dir is given (the
    tracker applies them)."""
    _check_point(point)
    path = Path(path)
    seq = read_sequence(path)
    if len(seq) == 0:          # nothing to transform: an empty sequence needs no calib or pose
        return seq, to_lidar(seq), None
    calib = read_calib(companion(calib_dir, path, "calibration")) if calib_dir else None
    boxes = to_lidar(seq, calib, point)
    if pose_dir:
        pose_path = companion(pose_dir, path, "pose")
        poses = read_poses(pose_path)
        poses_for(poses, np.arange(seq.n_frames), pose_path)   # the tracker steps every frame
        # a pose file may go on past the last detection (the last frames often have none)
        poses = poses[:seq.n_frames]
        boxes = LidarBoxes(boxes.frame, boxes.track_id, boxes.type, boxes.xyz, boxes.lwh,
                           boxes.yaw, boxes.score, boxes.bbox2d, poses)
    return seq, boxes, calib

