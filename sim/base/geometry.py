"""Angle wrapping for the testbed: one function, one convention, (−π, π].

Every heading and bearing the testbed wraps goes through `wrap_angle`: the KITTI files'
headings (sim.io.kitti: camera <-> LiDAR <-> world, rotation_y, alpha), every truth source's
headings (scripted, SUMO, highway-env), the sensor's noise layers and ghost boxes, and the
visibility kernels' bearings and sensor-frame headings (their compiled twin,
sim.sensor.visibility._wrap, stays beside them: numba's cache does not see an edit to a jitted
callee in another file). A heading of exactly ±π (a parked car at 180°, a lane along −x) is
π. The tracker wraps world headings the same way (robmot.projection.to_world); sim imports
robmot, never the reverse, so robmot keeps its own copy.
"""
from __future__ import annotations

import math
from typing import Any, overload

import numpy as np
from numpy.typing import NDArray


@overload
def wrap_angle(a: float) -> float: ...
@overload
def wrap_angle(a: NDArray[Any]) -> NDArray[np.float64]: ...
def wrap_angle(a: Any) -> Any:
    """Angles wrapped to (-pi, pi]: float64 arrays for arrays, floats for scalars."""
    if np.isscalar(a):
        # np.isscalar narrows `a` to numpy's scalar union, which float() does not name
        w: Any = (float(a) + math.pi) % (2.0 * math.pi) - math.pi  # type: ignore[arg-type]
        return math.pi if w == -math.pi else w
    w = np.remainder(np.asarray(a, dtype=np.float64) + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)
