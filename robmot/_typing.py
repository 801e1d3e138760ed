"""The array types of the tracker's annotations (numpy.typing).

The tracker's arrays have fixed dtypes: float64 values, int64 ids and frame numbers, numpy's
intp for the index arrays its own functions return (np.flatnonzero, np.argsort, ...), bool
masks. Shapes are in each function's docstring; numpy's typing does not carry them.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import NDArray

FloatArray: TypeAlias = NDArray[np.float64]
IntArray: TypeAlias = NDArray[np.int64]
IndexArray: TypeAlias = NDArray[np.intp]
BoolArray: TypeAlias = NDArray[np.bool_]
# a 2-D block (numpy's typing carries its number of dimensions: `*m.shape` is two ints)
FloatMatrix: TypeAlias = np.ndarray[tuple[int, int], np.dtype[np.float64]]
BoolMatrix: TypeAlias = np.ndarray[tuple[int, int], np.dtype[np.bool_]]
# any integer dtype: an index array from numpy (intp) or one of the tracker's (int64)
AnyIntArray: TypeAlias = NDArray[np.integer[Any]]
# a frame's Tracks as the compiled backend returns them (robmot.types.PACKED_COLUMNS): floats
# (T,20), ints (T,2), bools (T,3)
Packed: TypeAlias = tuple[FloatArray, IntArray, BoolArray]
# a 4x4 LiDAR->world pose: numbers of any dtype, checked by robmot.projection.check_pose
Pose: TypeAlias = NDArray[Any]
# what selects rows of a frame's arrays (Detections.take, Tracks.take, TrackRows.take)
Rows: TypeAlias = slice | Sequence[int] | NDArray[np.integer[Any]] | NDArray[np.bool_]
