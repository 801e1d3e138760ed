"""Writing boxes as KITTI tracking / detection / label files, atomically (sim.io.kitti)."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.base.geometry import wrap_angle
from sim.io.files import write_atomic
from sim.io.kitti.calib import Calib, poses_for
from sim.io.kitti.frames import lidar_to_cam, world_to_lidar
from sim.io.kitti.layout import MAX_ABS, MAX_ABS_SCORE, MAX_FRAME

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


def write_tracking(path: str | Path, frame: ArrayLike, track_id: ArrayLike,
                   type_names: str | ArrayLike, xyz: ArrayLike, lwh: ArrayLike, yaw: ArrayLike,
                   score: ArrayLike | None = None, bbox2d: ArrayLike | None = None,
                   calib: Calib | None = None, poses: np.ndarray | None = None,
                   truncated: ArrayLike = 0, occluded: ArrayLike = 0, decimals: int = 6,
                   point: str = "centre", extra: Any = ()) -> None:
    """Write boxes in the KITTI tracking layout (17 columns, 18 with score), atomically.

    extra: (K,) columns written after the score (a run folder's state columns,
    sim.run.folder): an integer array as integers, a float array exactly (the shortest
    decimal that reads back as the same float64; `nan` allowed, meaning "not provided").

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
    elif len(extra):
        raise ValueError("KITTI writer: extra columns need the score column before them")
    for e in extra:
        e = np.asarray(e)
        cols.append(_ints(np.broadcast_to(e, (k,))) if np.issubdtype(e.dtype, np.integer)
                    else _exact(e, k))
    write_atomic(path, _join_lines(cols, k))


def rows_in_bounds(frame: ArrayLike, xyz: ArrayLike, lwh: ArrayLike, yaw: ArrayLike,
                   score: ArrayLike | None = None, bbox2d: ArrayLike | None = None,
                   calib: Calib | None = None, poses: np.ndarray | None = None,
                   point: str = "centre", path: str | Path = "<tracks>") -> np.ndarray:
    """(K,) bool: the rows write_tracking writes as they are (every number it would write
    finite and within MAX_ABS, the score within MAX_ABS_SCORE); the arguments as for it.

    A tracker's output can leave the bounds on legal input: a coasting track's prediction
    runs on with its velocity and acceleration (a box at z 9e6 m rising 3e4 m a frame passes
    1e7 m within a few frames). Writers of tracker output (robmot track) end such a track
    where it leaves them instead of refusing the whole file (sim.cli.track.bounded_rows)."""
    frame = np.asarray(frame, dtype=np.int64)
    k = frame.shape[0]
    xyz = np.asarray(xyz, dtype=np.float64).reshape(k, 3)
    yaw = np.asarray(yaw, dtype=np.float64).reshape(k)
    lwh = np.asarray(lwh, dtype=np.float64).reshape(k, 3)
    with np.errstate(all="ignore"):
        if poses is not None:
            xyz, yaw = world_to_lidar(xyz, yaw, poses_for(poses, frame, path))
        loc, hwl, ry = lidar_to_cam(xyz, lwh, yaw, calib, point)
        alpha = ry - np.arctan2(loc[:, 0], loc[:, 2])
        nums = np.column_stack([loc, hwl, ry, alpha] + ([] if bbox2d is None else
                               [np.asarray(bbox2d, dtype=np.float64).reshape(k, 4)]))
        ok = (np.abs(nums) <= MAX_ABS).all(axis=1)      # nan and inf fail too
        if score is not None:
            ok &= np.abs(np.asarray(score, dtype=np.float64).reshape(k)) <= MAX_ABS_SCORE
    out: np.ndarray = ok
    return out


def write_detections(path: str | Path, frame: ArrayLike, xyz: ArrayLike, lwh: ArrayLike,
                     yaw: ArrayLike, score: ArrayLike, bbox2d: ArrayLike | None = None,
                     calib: Calib | None = None, poses: np.ndarray | None = None,
                     type_names: str | ArrayLike = "Car", **kw: Any) -> None:
    """Detections in the 18-column tracking layout, track id -1 and a score."""
    write_tracking(path, frame, -1, type_names, xyz, lwh, yaw, score=score, bbox2d=bbox2d,
                   calib=calib, poses=poses, truncated=kw.pop("truncated", -1),
                   occluded=kw.pop("occluded", -1), **kw)


def write_labels(path: str | Path, frame: ArrayLike, track_id: ArrayLike,
                 type_names: str | ArrayLike, xyz: ArrayLike, lwh: ArrayLike, yaw: ArrayLike,
                 bbox2d: ArrayLike | None = None, calib: Calib | None = None,
                 poses: np.ndarray | None = None, **kw: Any) -> None:
    """Truth labels in the 17-column tracking layout (type may be 'DontCare')."""
    write_tracking(path, frame, track_id, type_names, xyz, lwh, yaw, score=None, bbox2d=bbox2d,
                   calib=calib, poses=poses, **kw)


# vectorised formatting: every column becomes an arrow string array, joined row-wise in C++
# (arrays are built from numpy buffers: pa.array and Python scalars would import pandas)

def _f64_array(x: ArrayLike) -> Any:
    import pyarrow as pa  # optional: pyarrow (the testbed extra)

    x = np.ascontiguousarray(x, dtype=np.float64)
    return pa.Array.from_buffers(pa.float64(), x.shape[0], [None, pa.py_buffer(x)])


def _const_str(text: str, k: int) -> Any:
    import pyarrow as pa  # optional: pyarrow (the testbed extra)

    b = text.encode()
    offsets = np.arange(k + 1, dtype=np.int32) * len(b)
    return pa.Array.from_buffers(
        pa.string(), k, [None, pa.py_buffer(offsets), pa.py_buffer(b * k)]
    )


def _str_array(names: list[str]) -> Any:
    import pyarrow as pa  # optional: pyarrow (the testbed extra)

    enc = [n.encode() for n in names]
    offsets = np.cumsum([0] + [len(e) for e in enc]).astype(np.int32)
    return pa.Array.from_buffers(pa.string(), len(enc), [None, pa.py_buffer(offsets),
                                                         pa.py_buffer(b"".join(enc))])


def _ints(a: ArrayLike) -> Any:
    # optional: pyarrow (the testbed extra)
    import pyarrow as pa
    import pyarrow.compute as pc

    x = np.ascontiguousarray(a, dtype=np.int64)
    return pc.cast(pa.Array.from_buffers(pa.int64(), x.shape[0], [None, pa.py_buffer(x)]),
                   pa.string())


def _nums(a: ArrayLike, k: int, decimals: int, limit: float = MAX_ABS) -> Any:
    # optional: pyarrow (the testbed extra)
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


def _exact(a: ArrayLike, k: int, limit: float = MAX_ABS) -> Any:
    """Floats as the shortest decimal that reads back as the same float64 (Arrow's cast
    formats so), `nan` kept; refuses inf and |value| > limit, as the reader does."""
    # optional: pyarrow (the testbed extra)
    import pyarrow as pa
    import pyarrow.compute as pc

    arr = np.broadcast_to(np.asarray(a, dtype=np.float64), (k,))
    bad = ~(np.isnan(arr) | (np.abs(arr) <= limit))
    if bad.any():
        raise ValueError(f"KITTI writer: refusing to write {arr[bad][0]!r} (inf or "
                         f"|value| > {limit:g})")
    return pc.cast(_f64_array(arr), pa.string())


def _ints_or_nums(a: ArrayLike, k: int) -> Any:
    arr = np.broadcast_to(np.asarray(a), (k,))
    if np.issubdtype(arr.dtype, np.integer) or np.all(arr == np.round(arr)):
        return _ints(arr.astype(np.int64))
    return _nums(arr, k, 6)


def _strs(a: str | ArrayLike, k: int) -> Any:
    # optional: pyarrow (the testbed extra)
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


def _join_lines(cols: list[Any], k: int) -> bytes:
    import pyarrow.compute as pc  # optional: pyarrow (the testbed extra)

    if k == 0:
        return b""
    lines = pc.binary_join_element_wise(*cols, _const_str(" ", k))
    lines = pc.binary_join_element_wise(lines, _const_str("", k), _const_str("\n", k))
    offsets = np.frombuffer(lines.buffers()[1], dtype=np.int32)[lines.offset:lines.offset + k + 1]
    return bytes(lines.buffers()[2])[offsets[0]:offsets[-1]]
