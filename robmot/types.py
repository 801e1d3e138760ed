"""Frames exchanged with the tracker, as structs of arrays.

A frame is a handful of numpy arrays, never a list of objects. All coordinates are
metres in a right-handed frame with z up (LiDAR or world), yaw in radians counter-clockwise
from +x.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robmot._typing import BoolArray, FloatArray, IntArray, Packed, Rows

# |value| beyond this is no box of this world (the filter's arithmetic stays finite under it)
MAX_ABS = 1e7   # [m] for positions and sizes, native units for scores


def _f64(a: ArrayLike, name: str, rows: int | None, cols: int | None = None) -> FloatArray:
    """`a` as a C-contiguous float64 array of shape (rows, cols) ((rows,) without cols; None
    rows: any), every value finite with |value| <= MAX_ABS; ValueError naming the field."""
    try:
        arr = np.ascontiguousarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"Detections.{name}: expected numbers of shape "
                         f"{_shape(rows, cols)}") from None
    if (arr.ndim != (1 if cols is None else 2) or (rows is not None and arr.shape[0] != rows)
            or (cols is not None and arr.shape[1] != cols)):
        raise ValueError(f"Detections.{name}: expected shape {_shape(rows, cols)}, got "
                         f"{arr.shape}")
    # one pass for the common case (nan fails the comparison too), the index only when bad
    if arr.size and not np.abs(arr).max() <= MAX_ABS:
        bad = ~(np.abs(arr) <= MAX_ABS)
        i = np.argwhere(bad)[0]
        raise ValueError(f"Detections.{name}: expected finite values with |value| <= "
                         f"{MAX_ABS:g}, got {arr[tuple(i)]!r} at index {tuple(int(j) for j in i)}")
    return arr


def _shape(rows: int | None, cols: int | None) -> tuple[int | None, ...]:
    return (rows,) if cols is None else (rows, cols)


@dataclass(frozen=True, eq=False)
class Detections:
    """M detections of one frame.

    xyz   (M,3) box centre [m]
    lwh   (M,3) length (along heading), width, height [m]
    yaw   (M,)  heading, counter-clockwise from +x [rad]
    score (M,)  the detector's native score (may be negative)
    """

    xyz: FloatArray
    lwh: FloatArray
    yaw: FloatArray
    score: FloatArray

    if TYPE_CHECKING:
        # what the generated __init__ takes: anything numpy reads as numbers of the shapes
        # above; __post_init__ checks and stores them as C-contiguous float64 arrays
        def __init__(self, xyz: ArrayLike, lwh: ArrayLike, yaw: ArrayLike,
                     score: ArrayLike) -> None: ...

    def __post_init__(self) -> None:
        d = self.__dict__        # frozen: set through __dict__, not setattr
        d["xyz"] = xyz = _f64(self.xyz, "xyz", None, 3)
        m = xyz.shape[0]
        d["lwh"] = _f64(self.lwh, "lwh", m, 3)
        d["yaw"] = _f64(self.yaw, "yaw", m)
        d["score"] = _f64(self.score, "score", m)

    def __len__(self) -> int:
        return int(self.xyz.shape[0])

    @staticmethod
    def empty() -> Detections:
        return Detections(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0))

    def take(self, idx: Rows) -> Detections:
        return Detections(self.xyz[idx], self.lwh[idx], self.yaw[idx], self.score[idx])


@dataclass(frozen=True, eq=False)
class Tracks:
    """The tracker's cache after one step: every live track, reported or not.

    ids        (T,)   track id, unique within a tracker's life
    xyz        (T,3)  reported box centre, world frame [m]: the filtered (or, with
                      ``report_box="detection"``, the detection's) position when matched,
                      the predicted position x_{t|t-1} when coasting
    xyz_pred   (T,3)  the prior x_{t|t-1} of this frame, before any update (drift is
                      measured with it)
    lwh        (T,3)  size of the last associated detection [m]
    yaw        (T,)   heading of the last associated detection [rad]
    velocity   (T,2)  filtered (vx, vy) [m/s]
    P_diag     (T,6)  diagonal of the state covariance (x, y, vx, vy, ax, ay)
    confirmed  (T,)   validity mechanism has confirmed the track (never reverts)
    certainty  (T,)   certainty score f_t (the trajectory validity mechanism, D)
    matched    (T,)   associated with a detection this frame (False = coasting)
    det_index  (T,)   index into this frame's input detections, -1 when coasting
    score      (T,)   score of the associated detection this frame (nan when coasting)
    reported   (T,)   what an online tracker outputs this frame
    """

    ids: IntArray
    xyz: FloatArray
    xyz_pred: FloatArray
    lwh: FloatArray
    yaw: FloatArray
    velocity: FloatArray
    P_diag: FloatArray
    confirmed: BoolArray
    certainty: FloatArray
    matched: BoolArray
    det_index: IntArray
    score: FloatArray
    reported: BoolArray
    frame: int = field(default=0)

    def __len__(self) -> int:
        return int(self.ids.shape[0])

    @classmethod
    def packed(cls, F: FloatArray, I: IntArray,  # noqa: E741 - floats, ints, bools
               B: BoolArray, frame: int, rows: slice | None = None) -> Tracks:
        """Tracks over rows `rows` (None: all) of three packed blocks (what the compiled
        backend writes, see PACKED_COLUMNS): each field is a view of its block's columns,
        made on first access, so a frame whose Tracks nobody reads costs no view at all."""
        t = object.__new__(cls)
        d = t.__dict__           # a frozen dataclass: set through __dict__, not setattr
        d["_blocks"] = (F, I, B)
        d["_rows"] = slice(None) if rows is None else rows
        d["frame"] = frame
        return t

    def __getattr__(self, name: str) -> NDArray[Any]:
        # only for fields not yet made: a packed Tracks makes each view on first access
        d = self.__dict__
        blocks: Packed | None = d.get("_blocks")
        if blocks is None or name not in PACKED_COLUMNS:
            raise AttributeError(name)
        block, cols = PACKED_COLUMNS[name]
        view: NDArray[Any] = blocks[block][d["_rows"], cols]
        d[name] = view
        return view

    def __getstate__(self) -> dict[str, Any]:
        # a packed Tracks pickles (and copies) its own rows, not the blocks it shares
        return {**{k: getattr(self, k) for k in _TRACK_ARRAYS}, "frame": self.frame}

    def take(self, mask: Rows) -> Tracks:
        kw = {k: getattr(self, k)[mask] for k in _TRACK_ARRAYS}
        return Tracks(frame=self.frame, **kw)

    @property
    def coasting(self) -> BoolArray:
        return ~self.matched


_TRACK_ARRAYS = ("ids", "xyz", "xyz_pred", "lwh", "yaw", "velocity", "P_diag", "confirmed",
                 "certainty", "matched", "det_index", "score", "reported")

# the compiled backend's packed Tracks: field -> (block, columns); blocks are floats (T,20),
# ints (T,2), bools (T,3) (robmot/_fast/frame.py `_snapshot` writes them in this layout)
PACKED_COLUMNS: dict[str, tuple[int, slice | int]] = {
    "xyz": (0, slice(0, 3)), "xyz_pred": (0, slice(3, 6)), "lwh": (0, slice(6, 9)),
    "yaw": (0, 9), "velocity": (0, slice(10, 12)), "P_diag": (0, slice(12, 18)),
    "certainty": (0, 18), "score": (0, 19),
    "ids": (1, 0), "det_index": (1, 1),
    "confirmed": (2, 0), "matched": (2, 1), "reported": (2, 2),
}
