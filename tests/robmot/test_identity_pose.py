"""ego_pose=None is exactly the identity (issue 26, case 26): Tracker.step and track_sequence
give the same outputs as np.eye(4) on both backends, headings wrapped to (−π, π] included."""
from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from robmot import Detections, Tracker, preset, track_sequence
from robmot.projection import to_world, wrap_angle

FIELDS = ("ids", "xyz", "xyz_pred", "lwh", "yaw", "velocity", "P_diag", "confirmed",
          "certainty", "matched", "det_index", "score", "reported")


def _frames(n=6):
    rng = np.random.default_rng(3)
    out = []
    for t in range(n):
        xyz = np.array([[10.0 + t, 2.0, 0.5], [30.0, -4.0 + 0.5 * t, 0.4], [-5.0, 8.0, 0.0]])
        xyz = xyz + rng.normal(0, 0.05, xyz.shape)
        yaw = np.array([7.0, -3.5, np.pi]) + rng.normal(0, 0.01, 3)   # outside (−π, π]
        out.append(Detections(xyz=xyz, lwh=np.tile([4.0, 1.8, 1.5], (3, 1)), yaw=yaw,
                              score=np.array([20.0, 15.0, 12.0])))
    return out


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_step_with_no_pose_equals_the_identity_matrix(backend):
    a = Tracker(preset("casa"), backend=backend)
    b = Tracker(preset("casa"), backend=backend)
    for d in _frames():
        ta, tb = a.step(d, ego_pose=None), b.step(d, ego_pose=np.eye(4))
        for name in FIELDS:
            assert np.array_equal(getattr(ta, name), getattr(tb, name)), name
    assert len(ta.yaw) == 3
    assert np.all((ta.yaw > -np.pi) & (ta.yaw <= np.pi))
    assert ta.yaw[0] == pytest.approx(7.0 - 2 * np.pi, abs=0.05)   # before: 7.0 stayed 7.0


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_track_sequence_with_no_poses_equals_identity_poses(backend):
    frames = _frames()
    frame = np.repeat(np.arange(len(frames)), 3)
    cat = {f: np.concatenate([getattr(d, f) for d in frames]) for f in ("xyz", "lwh", "yaw",
                                                                        "score")}
    args = (frame, cat["xyz"], cat["lwh"], cat["yaw"], cat["score"], preset("casa"))
    a = track_sequence(*args, ego_pose=None, backend=backend)
    b = track_sequence(*args, ego_pose=np.tile(np.eye(4), (len(frames), 1, 1)),
                       backend=backend)
    for f in dataclasses.fields(a):
        assert np.array_equal(getattr(a, f.name), getattr(b, f.name)), f.name
    assert a.yaw.size and np.all((a.yaw > -np.pi) & (a.yaw <= np.pi))


def test_wrap_angle_is_the_pose_wrap():
    yaw = np.array([7.0, -7.0, np.pi, -np.pi, 0.0, 3 * np.pi, 1e6])
    assert np.array_equal(to_world(np.zeros((7, 3)), yaw, None)[1],
                          to_world(np.zeros((7, 3)), yaw, np.eye(4))[1])
    w = wrap_angle(yaw)
    assert np.all((w > -np.pi) & (w <= np.pi)) and w[2] == np.pi and w[3] == np.pi
    inside = np.array([0.1, -3.0, np.pi])
    assert wrap_angle(inside) is inside               # nothing to do: no copy


def _pose(rng, scale_err, last_err=0.0, t_scale=10.0):
    """A random rotation about a random axis, its columns scaled by 1 + scale_err·u, a
    translation, and the last row off by last_err."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    a = rng.uniform(-np.pi, np.pi)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    R = np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K
    pose = np.eye(4)
    pose[:3, :3] = R * (1 + scale_err * rng.uniform(-1, 1, 3))
    pose[:3, 3] = rng.normal(0, t_scale, 3)
    pose[3] += last_err * rng.uniform(-1, 1, 4)
    return pose


def test_the_fast_pose_check_accepts_and_refuses_what_pose_problem_does():
    """check_pose's plain-float path (robmot.projection._surely_usable) passes only poses
    pose_problem accepts; everything else gets pose_problem's verdict and message."""
    from robmot.projection import RIGID_TOL, check_pose, pose_problem

    rng = np.random.default_rng(0)
    cases = [_pose(rng, s, le, ts) for _ in range(300)
             for s, le, ts in ((0.0, 0.0, 10.0), (RIGID_TOL / 2, 0.0, 10.0),
                               (RIGID_TOL / 2, 2 * RIGID_TOL, 10.0), (0.0, 0.0, 1e7))]
    bad = np.eye(4)
    bad[:3, :3] = np.diag([1.0, 1.0, -1.0])                 # a mirror: det -1
    nan = np.eye(4)
    nan[0, 3] = np.nan
    far = np.eye(4)
    far[2, 3] = 1e7 + 1
    cases += [bad, nan, far, np.diag([1.0, 1.0, 1.0, 1.0 + RIGID_TOL]),
              np.diag([1.0 + RIGID_TOL, 1.0, 1.0, 1.0])]
    verdicts = {True: 0, False: 0}
    for pose in cases:
        problem = pose_problem(pose)
        verdicts[problem is None] += 1
        if problem is None:
            assert check_pose(pose) is pose
        else:
            with pytest.raises(ValueError, match=re.escape(f"ego_pose: {problem}")):
                check_pose(pose)
    assert verdicts[True] > 300 and verdicts[False] > 300       # both sides are exercised


@pytest.mark.parametrize("field, value, message", [
    ("xyz", np.zeros((2, 2)), "Detections.xyz: expected shape (None, 3), got (2, 2)"),
    ("lwh", np.ones((1, 3)), "Detections.lwh: expected shape (2, 3), got (1, 3)"),
    ("yaw", np.zeros((2, 1)), "Detections.yaw: expected shape (2,), got (2, 1)"),
    ("yaw", ["a", "b"], "Detections.yaw: expected numbers of shape (2,)"),
    ("score", [1.0, np.nan], "Detections.score: expected finite values with |value| <= 1e+07, "
                             "got np.float64(nan) at index (1,)"),
    ("xyz", [[0, 0, 0], [0, 2e7, 0]], "Detections.xyz: expected finite values with |value| <= "
                                      "1e+07, got np.float64(20000000.0) at index (1, 1)"),
])
def test_a_bad_frame_gets_the_same_clear_error(field, value, message):
    """Detections' checks (one max over |value| in the common case) name the field, the
    shape expected and the first bad value."""
    arrays = dict(xyz=np.zeros((2, 3)), lwh=np.ones((2, 3)), yaw=np.zeros(2), score=np.ones(2))
    arrays[field] = value
    with pytest.raises(ValueError, match=re.escape(message) + "$"):
        Detections(**arrays)
