"""SensorModel: truth frame -> what a LiDAR detector would report, with bookkeeping.

Per frame, in order (each stage has its own Generator from one SeedSequence):
  1. geometry   truth boxes and occluders into the ego's LiDAR frame; range, visible fraction
                (occlusion + FOV truncation, `visibility`), evaluable mask
  2.-7.         the profile's detector (sim/sensor/detector.py; an "-em" profile: the retired
                sim/sensor/em/detector.py): detect, score, jitter, duplicates, ghosts, clutter
The detector draws its numbers for every truth vehicle, detected or not, so the noise a
vehicle gets does not depend on the settings of other stages.
"""
from __future__ import annotations

import numpy as np

from robmot.types import Detections
from sim.base.frames import N_VEHICLE_KINDS, SensorFrame, TruthFrame
from sim.sensor.boxes import GHOST_ID, ORIGIN, SCORE, TRUTH_ID, YAW, Boxes, L, X
from sim.sensor.config import NoiseConfig, SensorConfig
from sim.sensor.kernels import frame_join
from sim.sensor.profiles import make_detector
from sim.sensor.visibility import polygon_segments, sensor_frame_visibility

STAGES = ("detect", "score", "jitter", "duplicate", "ghost", "clutter", "volatility")
# (a new stage goes last: SeedSequence.spawn keeps the earlier stages' streams as they were)


class SensorModel:
    """Stateful per run: call `observe` once per frame, in order (ghosts persist)."""

    def __init__(self, sensor: SensorConfig, noise: NoiseConfig, occluders=(),
                 seed: np.random.SeedSequence | int = 0):
        if not isinstance(seed, np.random.SeedSequence):
            seed = np.random.SeedSequence(seed)
        self.segments = polygon_segments(occluders)  # world frame (E,4)
        rngs = dict(
            zip(STAGES, (np.random.default_rng(s) for s in seed.spawn(len(STAGES))), strict=False)
        )
        self.detector = make_detector(sensor, noise, rngs)
        # the noise config as the detector reads it (an "-em" profile's has its fixed values)
        self.sensor, self.noise = sensor, self.detector.noise
        self.profile = self.detector.profile

    # -- 1. geometry ----------------------------------------------------------------------
    def geometry(self, truth: TruthFrame):
        """(xyz, lwh, yaw, range, visible, in_fov) of the truth boxes in the LiDAR frame;
        visible is 0 beyond range_max."""
        lwh = np.asarray(truth.lwh, dtype=np.float64)
        xyz, yaw, r, vis, in_fov = sensor_frame_visibility(
            truth.xyz, lwh, truth.yaw, truth.ego_pose, self.segments, self.sensor.n_bins,
            self.sensor.fov_deg, self.sensor.fov_centre_deg, self.sensor.occlusion == "height")
        vis[r > self.sensor.range_max] = 0.0
        return xyz, lwh, yaw, r, vis, in_fov

    def observe(self, truth: TruthFrame) -> SensorFrame:
        xyz, lwh, yaw, r, vis, in_fov = self.geometry(truth)
        vehicle = np.asarray(truth.kind) < N_VEHICLE_KINDS    # the others only occlude
        # vis is 0 beyond range_max
        evaluable = (vis >= self.sensor.min_visible) & (vis > 0) & vehicle
        return _frame(self.detector(truth, xyz, lwh, yaw, r, vis, in_fov), vis, evaluable,
                      truth.frame)


def _frame(parts: list[Boxes], vis: np.ndarray, evaluable: np.ndarray,
           frame: int = 0) -> SensorFrame:
    """Join the layers' boxes, ordered by descending score as detectors emit them (four
    stages' float64 / int64 blocks in one kernel, sim.sensor.kernels.frame_join: the same
    arrays)."""
    if len(parts) == 4 and all(b.f.dtype == np.float64 and b.i.dtype == np.int64
                               for b in parts):
        xyz, lwh, yaw, score, tid, origin, gid = frame_join(
            parts[0].f, parts[0].i, parts[1].f, parts[1].i, parts[2].f, parts[2].i,
            parts[3].f, parts[3].i)
        return SensorFrame(detections=Detections(xyz, lwh, yaw, score), truth_id=tid,
                           origin=origin, ghost_id=gid, visible=vis, evaluable=evaluable,
                           frame=int(frame))
    return join_numpy(parts, vis, evaluable, frame)


def join_numpy(parts: list[Boxes], vis: np.ndarray, evaluable: np.ndarray,
               frame: int = 0) -> SensorFrame:
    """`_frame` in numpy, for any number of stages and dtypes (and the join the kernel is
    tested against, tests/sim/sensor/test_sensor_kernels.py)."""
    f = np.concatenate([b.f for b in parts])
    i = np.concatenate([b.i for b in parts])
    order = np.argsort(-f[:, SCORE], kind="stable")
    f, i = f[order], i[order]
    det = Detections(f[:, X:L], f[:, L:YAW], f[:, YAW], f[:, SCORE])
    return SensorFrame(detections=det, truth_id=i[:, TRUTH_ID].copy(),
                       origin=i[:, ORIGIN].astype(np.int8), ghost_id=i[:, GHOST_ID].copy(),
                       visible=vis, evaluable=evaluable, frame=int(frame))
