"""Angle wrapping for the testbed: its two conventions, in one module.

Two forms, which differ only where the result is ±π:

  wrap_angle       (−π, π]   every heading the KITTI files carry (sim.io.kitti: camera <->
                             LiDAR <-> world, rotation_y, alpha) and the scripted source's
                             truth headings
  wrap_angle_mod   [−π, π)   the plain modulo form, (a + π) mod 2π − π: the highway and SUMO
                             sources' truth headings, the sensor's noise layers and ghost
                             boxes, and the visibility kernels' bearings (their compiled twin,
                             sim.sensor.visibility._wrap, stays beside them: numba's cache
                             does not see an edit to a jitted callee in another file)

Both are kept because each is output-relevant where it is used: a heading of exactly π (a
parked car at 180°, a lane pointing along −x) is π under one and −π under the other, and that
sign reaches sin(yaw), the written files and the metrics. The tracker (robmot.projection
.to_world) wraps world headings with its own floor form, also [−π, π); sim imports robmot,
never the reverse, so robmot keeps its own.
"""
from __future__ import annotations

import math

import numpy as np


def wrap_angle(a):
    """Angles wrapped to (-pi, pi], as float64 arrays."""
    w = np.remainder(np.asarray(a, dtype=np.float64) + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def wrap_angle_mod(a):
    """Angles wrapped to [-pi, pi): (a + pi) mod 2pi - pi, for floats and arrays alike."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi
