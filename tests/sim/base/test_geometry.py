"""One angle convention, (−π, π], for the testbed and the tracker."""
from __future__ import annotations

import math

import numpy as np
import pytest

from robmot.projection import to_world
from sim.base.geometry import wrap_angle
from sim.sensor.visibility import _wrap


@pytest.mark.parametrize("a, want", [
    (math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi, math.pi), (0.0, 0.0),
    (-0.5, -0.5), (2 * math.pi + 0.25, 0.25), (-math.pi + 1e-12, -math.pi + 1e-12),
])
def test_every_wrap_gives_the_same_angle_in_minus_pi_pi(a, want):
    assert isinstance(wrap_angle(a), float)
    assert wrap_angle(a) == pytest.approx(want, abs=1e-12)
    assert wrap_angle(np.array([a]))[0] == pytest.approx(want, abs=1e-12)
    assert _wrap(a) == pytest.approx(want, abs=1e-12)
    assert wrap_angle(a) == _wrap(a) == wrap_angle(np.array([a]))[0]   # bit for bit


def test_the_tracker_wraps_world_headings_the_same_way():
    pose = np.eye(4)
    pose[:2, :2] = [[-1.0, 0.0], [0.0, -1.0]]          # the ego turned by π
    _, yaw = to_world(np.zeros((3, 3)), np.array([0.0, math.pi, -0.5]), pose)
    assert yaw[0] == math.pi and yaw[1] == pytest.approx(0.0, abs=1e-12)
    assert yaw[2] == pytest.approx(math.pi - 0.5)
    assert np.all((yaw > -math.pi) & (yaw <= math.pi))
    assert np.array_equal(yaw, wrap_angle(np.array([0.0, math.pi, -0.5]) + math.pi))
