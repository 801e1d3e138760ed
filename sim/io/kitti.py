"""KITTI tracking / detection text files, read and written as structs of arrays.

One file per sequence, ``NNNN.txt``, one box a line, space separated. Two layouts are read:

  tracking   ``frame track_id type truncated occluded alpha x1 y1 x2 y2 h w l x y z rotation_y [score]``
             (17 columns for labels, 18 with a score; detections carry track_id -1)
  detection  ``frame type truncated occluded alpha x1 y1 x2 y2 h w l x y z rotation_y [score]``
             (16 / 17 columns: the object-label layout led by the frame number, as the real
             detector outputs in data/kitti/detections/ are)

A file may be gzip-compressed, ``NNNN.txt.gz`` (as the vendored data in ``data/kitti/`` is);
every reader here accepts both, and a folder holding both forms of one sequence is an error.

They differ in whether column 2 is an integer. A whole file is parsed at once with
pyarrow.csv (fast path); when that fails or a value is invalid, the file is re-read line by
line to name the first bad line (or to accept oddly spaced but valid files).

Coordinates. KITTI boxes are in (rectified) camera coordinates, x right, y down, z forward,
and ``x y z`` is the BOTTOM centre of the box. The tracker works in the LiDAR frame (x
forward, y left, z up) with box CENTRES, and in the world frame through the ego pose:

  cam_rect = T_velo_to_cam · velo,   T_velo_to_cam = R_rect · Tr_velo_cam    (with calib)
  T_velo_to_cam = [[0,-1,0],[0,0,-1],[1,0,0]]                               (without calib)
  world    = pose[frame] · velo       (pose/NNNN.txt read as the LiDAR->world transform)

so without calib: LiDAR x = cam z, y = -cam x, z = -cam y + h/2, lwh = (l, w, h) and
yaw = -rotation_y - pi/2. Headings are mapped exactly both ways: camera -> LiDAR yaw is the
direction of the transformed heading vector projected on the LiDAR ground plane, and the
inverse solves for the angle whose image has that direction (so write -> read is exact, also
with a slightly tilted real calibration); a pose adds atan2(R10, R00) to the heading, as the
tracker's own LiDAR -> world projection does.

KITTI's own odometry poses are camera->world and AB3DMOT-style oxts poses IMU->world; convert
them to LiDAR->world (pose · inverse(T_velo_to_cam) for camera poses) before passing them here.

Files are written atomically (a temporary file in the same folder, then os.replace), so a
reader never sees half a result.
"""
from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robmot.projection import pose_problem
from sim.errors import InputFormatError, UserError
from sim.io.files import write_atomic  # noqa: F401  (re-exported for the runner)

# ----------------------------------------------------------------------------------------
# layouts

_BOX_COLS = ["truncated", "occluded", "alpha", "x1", "y1", "x2", "y2", "h", "w", "l",
             "x", "y", "z", "rotation_y"]
_FLOAT_COLS = _BOX_COLS + ["score"]
_INT_RE = re.compile(r"^[+-]?\d+$")

# Bounds every file read or written here keeps (what the writer writes, the reader reads):
# frame numbers (a day at 10 Hz is 864,000 frames; the pose table is built per frame),
# |value| of a box number, and of a score (a track's validity score f_t sums its detections'
# scores over its frames, so it may grow past a detection's bound).
MAX_FRAME = 999_999
MAX_ABS = 1e7          # [m] positions and sizes, [px] 2D boxes, [rad] angles
MAX_ABS_SCORE = 1e15


def _limit(col: str) -> float:
    return MAX_ABS_SCORE if col == "score" else MAX_ABS

# velo -> camera axes when no calibration is given (camera at the sensor origin)
DEFAULT_VELO_TO_CAM = np.array([[0.0, -1.0, 0.0, 0.0],
                                [0.0, 0.0, -1.0, 0.0],
                                [1.0, 0.0, 0.0, 0.0],
                                [0.0, 0.0, 0.0, 1.0]])


def _layout_columns(tracking: bool, has_score: bool) -> list[str]:
    head = ["frame", "track_id", "type"] if tracking else ["frame", "type"]
    return head + _BOX_COLS + (["score"] if has_score else [])


def _layout_of(tokens: list[str], path, line: int) -> tuple[bool, bool]:
    """(tracking layout?, has score?) from the first box line's tokens."""
    n = len(tokens)
    tracking = n >= 2 and bool(_INT_RE.match(tokens[1]))
    if tracking and n in (17, 18):
        return True, n == 18
    if not tracking and n in (16, 17):
        return False, n == 17
    want = "17 or 18 (tracking layout)" if tracking else "16 or 17 (detection layout)"
    raise InputFormatError(path, line, f"expected {want} columns, got {n}")


# ----------------------------------------------------------------------------------------
# one sequence, as parsed (camera coordinates)

@dataclass(frozen=True, eq=False)
class KittiSequence:
    """All K boxes of one ``NNNN.txt``, struct of arrays, KITTI camera coordinates.

    frame (K,) int64; track_id (K,) int64 (-1 in the detection layout); type (K,) str;
    truncated, occluded, alpha (K,); bbox2d (K,4) x1 y1 x2 y2 [px]; hwl (K,3) [m];
    xyz_cam (K,3) bottom centre [m]; rotation_y (K,) [rad]; score (K,) (nan when absent).
    layout: "tracking" | "detection"; has_score: whether the file had a score column.
    """

    path: str
    frame: np.ndarray
    track_id: np.ndarray
    type: np.ndarray
    truncated: np.ndarray
    occluded: np.ndarray
    alpha: np.ndarray
    bbox2d: np.ndarray
    hwl: np.ndarray
    xyz_cam: np.ndarray
    rotation_y: np.ndarray
    score: np.ndarray
    layout: str = "detection"
    has_score: bool = True

    def __len__(self) -> int:
        return self.frame.shape[0]

    @property
    def n_frames(self) -> int:
        """Frames 0..max(frame): a frame without boxes is still a frame."""
        return int(self.frame.max()) + 1 if len(self) else 0

    @staticmethod
    def empty(path) -> "KittiSequence":
        z = np.zeros(0)
        return KittiSequence(str(path), np.zeros(0, np.int64), np.zeros(0, np.int64),
                             np.zeros(0, "<U8"), z, z, z, np.zeros((0, 4)), np.zeros((0, 3)),
                             np.zeros((0, 3)), z, z)


def read_bytes(path, what: str = "") -> bytes:
    """A file's bytes, gunzipped when its name ends in ``.gz``; one UserError when it cannot
    be read or is not valid gzip."""
    import gzip
    import zlib

    path = Path(path)
    what = f" {what}" if what else ""
    try:
        data = path.read_bytes()
        return gzip.decompress(data) if path.name.endswith(".gz") else data
    except OSError as exc:     # gzip.BadGzipFile is an OSError
        raise UserError(f"{path}: cannot read{what}: {exc.strerror or exc}") from None
    except (EOFError, zlib.error) as exc:
        raise UserError(f"{path}: cannot read{what}: truncated or corrupt gzip ({exc})") from None


def sequence_name(path) -> str:
    """'0001' for 0001.txt or 0001.txt.gz."""
    m = _SEQ_FILE_RE.fullmatch(Path(path).name)
    return m.group(1) if m else Path(path).stem


def read_sequence(path, check_sizes: bool = True) -> KittiSequence:
    """Parse one KITTI sequence file (either layout, .txt or .txt.gz). Empty file: empty
    sequence.

    check_sizes: reject a negative h, w or l outside ``DontCare`` rows (labels and detections).
    Tracker results need not carry a 3D size (2D trackers write -1, the authors' C++ writes its
    world x, y and -1 there): read them with ``check_sizes=False``."""
    path = Path(path)
    data = read_bytes(path)
    first = _first_box_line(data)
    if first is None:
        return KittiSequence.empty(path)
    lineno, tokens = first
    tracking, has_score = _layout_of(tokens, path, lineno)
    cols = _layout_columns(tracking, has_score)
    arrays = _parse_fast(data, cols)
    if arrays is None or _first_invalid_row(arrays, check_sizes) is not None:
        arrays = _parse_slow(data, cols, path, check_sizes)   # names the first bad line, or accepts
    return _to_sequence(path, arrays, tracking, has_score)


def _first_box_line(data: bytes):
    """(line number, tokens) of the first non-blank line, without splitting the whole file."""
    start, lineno = 0, 1
    while start < len(data):
        end = data.find(b"\n", start)
        end = len(data) if end < 0 else end
        tokens = data[start:end].split()
        if tokens:
            return lineno, [t.decode("utf-8", "replace") for t in tokens]
        start, lineno = end + 1, lineno + 1
    return None


def _parse_fast(data: bytes, cols: list[str]):
    """Whole file through pyarrow.csv; None when pyarrow rejects it."""
    import pyarrow as pa
    import pyarrow.csv as pcsv

    types = {c: pa.float64() for c in cols}
    types["frame"] = pa.int64()
    types["type"] = pa.dictionary(pa.int32(), pa.string())
    if "track_id" in cols:
        types["track_id"] = pa.int64()
    # use_threads=False: a process that exits soon after a threaded read aborts now and
    # then (SIGABRT, 'terminate called without an active exception', exit 134 instead of
    # the error's 2; 5 of 60 tries at load 5, cf. apache/arrow#34314); single-threaded,
    # parsing all 57 MB of the vendored detections takes 0.30 s instead of 0.23 s
    try:
        table = pcsv.read_csv(
            pa.BufferReader(data),
            read_options=pcsv.ReadOptions(column_names=cols, use_threads=False),
            parse_options=pcsv.ParseOptions(delimiter=" ", quote_char=False, double_quote=False,
                                            escape_char=False, newlines_in_values=False,
                                            ignore_empty_lines=True),
            convert_options=pcsv.ConvertOptions(column_types=types, null_values=[],
                                                 strings_can_be_null=False,
                                                 quoted_strings_can_be_null=False,
                                                 check_utf8=False))
    except (pa.ArrowInvalid, pa.ArrowTypeError, pa.ArrowNotImplementedError):
        return None
    out = {c: _column_numpy(table.column(c), np.int64 if c in ("frame", "track_id") else np.float64)
           for c in cols if c != "type"}
    out["type"] = _dictionary_strings(table.column("type"))
    return out


# pyarrow's to_numpy / pa.array / Python scalars import pandas (~0.5 s): read and build
# arrays through their buffers instead


def _column_numpy(col, dtype) -> np.ndarray:
    """A null-free numeric ChunkedArray as one numpy array, chunk buffers viewed in place."""
    parts = [_column_numpy_array(ch, dtype) for ch in col.chunks]
    return np.concatenate(parts) if parts else np.zeros(0, dtype)


def _dictionary_strings(col) -> np.ndarray:
    col = col.unify_dictionaries()
    if not col.num_chunks or not len(col.chunk(0).dictionary):
        return np.zeros(0, "<U8")
    names = np.asarray(col.chunk(0).dictionary.to_pylist(), dtype=str)
    codes = np.concatenate([_column_numpy_array(ch.indices, np.int32) for ch in col.chunks])
    return names[codes]


def _column_numpy_array(arr, dtype) -> np.ndarray:
    dtype = np.dtype(dtype)
    return np.frombuffer(arr.buffers()[1], dtype=dtype, count=len(arr),
                         offset=arr.offset * dtype.itemsize)


def _first_invalid_row(a: dict, check_sizes: bool = True):
    """Row index of the first value the format forbids, else None (vectorised check)."""
    bad = (a["frame"] < 0) | (a["frame"] > MAX_FRAME)
    for c in _FLOAT_COLS:
        if c in a:
            bad |= ~(np.abs(a[c]) <= _limit(c))      # nan/inf too
    if check_sizes:
        care = a["type"] != "DontCare"       # KITTI writes DontCare boxes with size -1
        bad |= care & ((a["h"] < 0) | (a["w"] < 0) | (a["l"] < 0))
    idx = np.flatnonzero(bad)
    return int(idx[0]) if idx.size else None


def _parse_slow(data: bytes, cols: list[str], path, check_sizes: bool = True) -> dict:
    """Line by line: raise InputFormatError at the first bad line, else return the arrays."""
    ncol = len(cols)
    rows, types = [], []
    for lineno, raw in enumerate(data.splitlines(), 1):
        tokens = raw.decode("utf-8", "replace").split()
        if not tokens:
            continue
        if len(tokens) != ncol:
            raise InputFormatError(path, lineno, f"expected {ncol} columns like the first box "
                                   f"line, got {len(tokens)}")
        rows.append(_check_line(tokens, cols, path, lineno, check_sizes))
        types.append(tokens[cols.index("type")])
    num = [c for c in cols if c != "type"]
    mat = np.array(rows, dtype=np.float64).reshape(len(rows), len(num))
    out = {c: mat[:, i] for i, c in enumerate(num)}
    out["frame"] = out["frame"].astype(np.int64)
    if "track_id" in out:
        out["track_id"] = out["track_id"].astype(np.int64)
    out["type"] = np.asarray(types, dtype=str)
    return out


def _check_line(tokens, cols, path, lineno, check_sizes: bool = True) -> list[float]:
    vals = []
    for name, tok in zip(cols, tokens):
        if name == "type":
            continue
        if name in ("frame", "track_id"):
            if not _INT_RE.match(tok):
                raise InputFormatError(path, lineno, f"column '{name}': expected an integer, got {tok!r}")
            v = int(tok)
            if name == "frame" and not 0 <= v <= MAX_FRAME:
                raise InputFormatError(path, lineno, f"column 'frame': expected 0 to "
                                       f"{MAX_FRAME:,}, got {tok}")
            if name == "track_id" and abs(v) >= 2**63:
                raise InputFormatError(path, lineno, f"column 'track_id': expected a 64-bit "
                                       f"integer, got {tok}")
        else:
            try:
                v = float(tok)
            except ValueError:
                raise InputFormatError(path, lineno, f"column '{name}': expected a number, "
                                       f"got {tok!r}") from None
            if not math.isfinite(v):
                raise InputFormatError(path, lineno, f"column '{name}': expected a finite "
                                       f"number, got {tok!r}")
            if abs(v) > _limit(name):
                raise InputFormatError(path, lineno, f"column '{name}': expected |value| <= "
                                       f"{_limit(name):g}, got {tok}")
            if (check_sizes and name in ("h", "w", "l") and v < 0
                    and tokens[cols.index("type")] != "DontCare"):
                raise InputFormatError(path, lineno, f"column '{name}': expected a size >= 0, got {v}")
        vals.append(v)
    return vals


def _to_sequence(path, a: dict, tracking: bool, has_score: bool) -> KittiSequence:
    k = a["frame"].shape[0]
    score = a["score"] if has_score else np.full(k, np.nan)
    return KittiSequence(
        path=str(path),
        frame=np.ascontiguousarray(a["frame"], dtype=np.int64),
        track_id=(np.ascontiguousarray(a["track_id"], dtype=np.int64) if tracking
                  else np.full(k, -1, np.int64)),
        type=a["type"],
        truncated=a["truncated"], occluded=a["occluded"], alpha=a["alpha"],
        bbox2d=np.column_stack([a["x1"], a["y1"], a["x2"], a["y2"]]).reshape(k, 4),
        hwl=np.column_stack([a["h"], a["w"], a["l"]]).reshape(k, 3),
        xyz_cam=np.column_stack([a["x"], a["y"], a["z"]]).reshape(k, 3),
        rotation_y=a["rotation_y"], score=score,
        layout="tracking" if tracking else "detection", has_score=has_score)


# ----------------------------------------------------------------------------------------
# calibration and poses

@dataclass(frozen=True, eq=False)
class Calib:
    """velo_to_cam (4,4): LiDAR -> rectified camera, R_rect · Tr_velo_cam; P2 (3,4): the left
    colour camera's projection matrix (rectified camera -> image, KITTI's ``P2:``), or None
    when the calibration file has none."""

    velo_to_cam: np.ndarray
    P2: np.ndarray | None = None

    @property
    def cam_to_velo(self) -> np.ndarray:
        return np.linalg.inv(self.velo_to_cam)

    @staticmethod
    def default() -> "Calib":
        return Calib(DEFAULT_VELO_TO_CAM.copy())


_CALIB_KEYS = {"R_rect": ("R_rect", 9), "R0_rect": ("R_rect", 9),
               "Tr_velo_cam": ("Tr_velo_cam", 12), "Tr_velo_to_cam": ("Tr_velo_cam", 12),
               "P2": ("P2", 12), "P_rect_02": ("P2", 12)}


def read_calib(path) -> Calib:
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
            raise InputFormatError(path, lineno, f"'{tokens[0]}': expected {n} numbers, got {len(vals)}")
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
    return Calib(r @ tr, p2)


def read_poses(path) -> np.ndarray:
    """``pose/NNNN.txt``: one line per frame, 12 numbers of a 3x4 LiDAR->world pose, optionally
    led by the frame number (13). Returns (F,4,4); frames never given hold NaN. Each pose
    must be rigid (robmot.projection.pose_problem), each frame given once, frames <=
    MAX_FRAME."""
    path = Path(path)
    lines = read_bytes(path, "poses").decode("utf-8", "replace").splitlines()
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


def _numbers(tokens, path, lineno) -> np.ndarray:
    try:
        vals = np.array([float(t) for t in tokens])
    except ValueError:
        bad = next(t for t in tokens if not _is_float(t))
        raise InputFormatError(path, lineno, f"expected a number, got {bad!r}") from None
    if not np.all(np.isfinite(vals)):
        raise InputFormatError(path, lineno, "expected finite numbers, got nan/inf")
    return vals


def _is_float(tok) -> bool:
    try:
        float(tok)
        return True
    except ValueError:
        return False


def poses_for(poses: np.ndarray, frames: np.ndarray, path) -> np.ndarray:
    """(len(frames),4,4) poses of the given frames; UserError when a frame has none."""
    frames = np.asarray(frames, dtype=np.int64)
    missing = frames >= poses.shape[0]
    missing[~missing] = np.isnan(poses[frames[~missing], 0, 0])
    if missing.any():
        raise InputFormatError(path, None, f"no pose for frame {int(frames[missing][0])}")
    return poses[frames]


# ----------------------------------------------------------------------------------------
# camera <-> LiDAR <-> world

def wrap_angle(a):
    """Angles wrapped to (-pi, pi]."""
    w = np.remainder(np.asarray(a, dtype=np.float64) + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def _rows_times(v: np.ndarray, m: np.ndarray) -> np.ndarray:
    """v (K,n) -> (m @ v_k) per row. einsum, not v @ m.T: a BLAS call for K x 3 x 3 spins up
    threads and is ~5x slower on a busy machine."""
    return np.einsum("kj,ij->ki", v, m)


POINTS = ("centre", "bottom")


def _check_point(point: str) -> None:
    if point not in POINTS:
        raise ValueError(f"box point: expected one of {list(POINTS)}, got {point!r}")


def cam_to_lidar(xyz_cam, hwl, rotation_y, calib: Calib | None = None, point: str = "centre"):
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


def lidar_to_cam(xyz, lwh, yaw, calib: Calib | None = None, point: str = "centre"):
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
    return np.arctan2(poses_k[:, 1, 0], poses_k[:, 0, 0])


def lidar_to_world(xyz, yaw, poses_k: np.ndarray):
    """Per-box pose (K,4,4): LiDAR -> world position and heading (as the tracker does it)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    out = np.einsum("kij,kj->ki", poses_k[:, :3, :3], xyz) + poses_k[:, :3, 3]
    return out, wrap_angle(np.asarray(yaw, dtype=np.float64) + _pose_heading(poses_k))


def world_to_lidar(xyz, yaw, poses_k: np.ndarray):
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
        return self.frame.shape[0]


def to_lidar(seq: KittiSequence, calib: Calib | None = None, point: str = "centre") -> LidarBoxes:
    xyz, lwh, yaw = cam_to_lidar(seq.xyz_cam, seq.hwl, seq.rotation_y, calib, point)
    return LidarBoxes(seq.frame, seq.track_id, seq.type, xyz, lwh, yaw, seq.score, seq.bbox2d)


def to_world(boxes: LidarBoxes, poses: np.ndarray, path) -> LidarBoxes:
    """Apply the per-frame LiDAR->world pose to every box."""
    pk = poses_for(poses, boxes.frame, path)
    xyz, yaw = lidar_to_world(boxes.xyz, boxes.yaw, pk)
    return LidarBoxes(boxes.frame, boxes.track_id, boxes.type, xyz, boxes.lwh, yaw,
                      boxes.score, boxes.bbox2d, poses)


# ----------------------------------------------------------------------------------------
# folders

_SEQ_FILE_RE = re.compile(r"(\d{4,})\.txt(?:\.gz)?")


def sequence_files(folder, what: str = "detections") -> list[Path]:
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


def companion(folder, seq_file: Path, what: str) -> Path:
    """calib/NNNN.txt(.gz) or pose/NNNN.txt(.gz) for a sequence; UserError when missing."""
    name = sequence_name(seq_file)
    for p in (Path(folder) / f"{name}.txt", Path(folder) / f"{name}.txt.gz"):
        if p.is_file():
            return p
    raise UserError(f"{Path(folder) / (name + '.txt')}: {what} file for sequence {name} not found")


def load_sequence(path, calib_dir=None, pose_dir=None, point: str = "centre"):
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


# ----------------------------------------------------------------------------------------
# writing

def write_tracking(path, frame, track_id, type_names, xyz, lwh, yaw, score=None, bbox2d=None,
                   calib: Calib | None = None, poses: np.ndarray | None = None,
                   truncated=0, occluded=0, decimals: int = 6, point: str = "centre") -> None:
    """Write boxes in the KITTI tracking layout (17 columns, 18 with score), atomically.

    xyz (K,3) box centres (or the box `point`, see cam_to_lidar) and yaw (K,) in the LiDAR
    frame, or in the world frame when `poses` (F,4,4 LiDAR->world, indexed by frame) is given;
    lwh (K,3). type_names: one str or (K,). bbox2d (K,4) or None (written -1 -1 -1 -1).
    alpha = ry - atan2(x, z)."""
    frame = np.asarray(frame, dtype=np.int64)
    k = frame.shape[0]
    if k and not (0 <= frame.min() and frame.max() <= MAX_FRAME):
        raise ValueError(f"KITTI writer: frame numbers must be 0 to {MAX_FRAME:,}")
    xyz = np.asarray(xyz, dtype=np.float64).reshape(k, 3)
    yaw = np.asarray(yaw, dtype=np.float64).reshape(k)
    lwh = np.asarray(lwh, dtype=np.float64).reshape(k, 3)
    if poses is not None:
        xyz, yaw = world_to_lidar(xyz, yaw, poses_for(poses, frame, path))
    loc, hwl, ry = lidar_to_cam(xyz, lwh, yaw, calib, point)
    alpha = wrap_angle(ry - np.arctan2(loc[:, 0], loc[:, 2]))
    bb = (np.full((k, 4), -1.0) if bbox2d is None
          else np.asarray(bbox2d, dtype=np.float64).reshape(k, 4))
    cols = [_ints(frame), _ints(np.broadcast_to(np.asarray(track_id, dtype=np.int64), (k,))),
            _strs(type_names, k), _nums(truncated, k, decimals), _ints_or_nums(occluded, k),
            _nums(alpha, k, decimals)]
    cols += [_nums(bb[:, i], k, decimals) for i in range(4)]
    cols += [_nums(hwl[:, i], k, decimals) for i in range(3)]
    cols += [_nums(loc[:, i], k, decimals) for i in range(3)]
    cols.append(_nums(ry, k, decimals))
    if score is not None:
        cols.append(_nums(score, k, decimals, MAX_ABS_SCORE))
    write_atomic(path, _join_lines(cols, k))


def write_detections(path, frame, xyz, lwh, yaw, score, bbox2d=None, calib=None, poses=None,
                     type_names="Car", **kw) -> None:
    """Detections in the 18-column tracking layout, track id -1 and a score."""
    write_tracking(path, frame, -1, type_names, xyz, lwh, yaw, score=score, bbox2d=bbox2d,
                   calib=calib, poses=poses, truncated=kw.pop("truncated", -1),
                   occluded=kw.pop("occluded", -1), **kw)


def write_labels(path, frame, track_id, type_names, xyz, lwh, yaw, bbox2d=None, calib=None,
                 poses=None, **kw) -> None:
    """Truth labels in the 17-column tracking layout (type may be 'DontCare')."""
    write_tracking(path, frame, track_id, type_names, xyz, lwh, yaw, score=None, bbox2d=bbox2d,
                   calib=calib, poses=poses, **kw)


# vectorised formatting: every column becomes an arrow string array, joined row-wise in C++
# (arrays are built from numpy buffers: pa.array and Python scalars would import pandas)

def _f64_array(x):
    import pyarrow as pa

    x = np.ascontiguousarray(x, dtype=np.float64)
    return pa.Array.from_buffers(pa.float64(), x.shape[0], [None, pa.py_buffer(x)])


def _const_str(text: str, k: int):
    import pyarrow as pa

    b = text.encode()
    offsets = np.arange(k + 1, dtype=np.int32) * len(b)
    return pa.Array.from_buffers(pa.string(), k, [None, pa.py_buffer(offsets), pa.py_buffer(b * k)])


def _str_array(names: list[str]):
    import pyarrow as pa

    enc = [n.encode() for n in names]
    offsets = np.cumsum([0] + [len(e) for e in enc]).astype(np.int32)
    return pa.Array.from_buffers(pa.string(), len(enc), [None, pa.py_buffer(offsets),
                                                         pa.py_buffer(b"".join(enc))])


def _ints(a):
    import pyarrow as pa
    import pyarrow.compute as pc

    x = np.ascontiguousarray(a, dtype=np.int64)
    return pc.cast(pa.Array.from_buffers(pa.int64(), x.shape[0], [None, pa.py_buffer(x)]),
                   pa.string())


def _nums(a, k, decimals, limit=MAX_ABS):
    import pyarrow as pa
    import pyarrow.compute as pc

    arr = np.broadcast_to(np.asarray(a, dtype=np.float64), (k,))
    # checked before rounding, which overflows to inf for |x| >~ 1.8e302; the bound is the
    # reader's, so whatever is written here reads back
    bad = ~(np.abs(arr) <= limit)
    if bad.any():
        raise ValueError(f"KITTI writer: refusing to write {arr[bad][0]!r} (nan, inf or "
                         f"|value| > {limit:g})")
    # round in numpy (the nearest double to a 6-decimal number prints as that number);
    # + 0.0 turns the -0.0 rounding leaves into 0
    return pc.cast(_f64_array(np.round(arr, decimals) + 0.0), pa.string())


def _ints_or_nums(a, k):
    arr = np.broadcast_to(np.asarray(a), (k,))
    if np.issubdtype(arr.dtype, np.integer) or np.all(arr == np.round(arr)):
        return _ints(arr.astype(np.int64))
    return _nums(arr, k, 6)


def _strs(a, k):
    import pyarrow as pa
    import pyarrow.compute as pc

    if isinstance(a, str):
        a = np.full(k, a)
    arr = np.asarray(a, dtype=str).reshape(k)
    uniq, codes = np.unique(arr, return_inverse=True)
    if any(" " in s or not s for s in uniq):
        raise ValueError("KITTI writer: type names must be non-empty and without spaces")
    codes = codes.astype(np.int32)
    idx = pa.Array.from_buffers(pa.int32(), k, [None, pa.py_buffer(codes)])
    return pc.cast(pa.DictionaryArray.from_arrays(idx, _str_array(list(uniq))), pa.string())


def _join_lines(cols, k) -> bytes:
    import pyarrow.compute as pc

    if k == 0:
        return b""
    lines = pc.binary_join_element_wise(*cols, _const_str(" ", k))
    lines = pc.binary_join_element_wise(lines, _const_str("", k), _const_str("\n", k))
    offsets = np.frombuffer(lines.buffers()[1], dtype=np.int32)[lines.offset:lines.offset + k + 1]
    return bytes(lines.buffers()[2])[offsets[0]:offsets[-1]]
