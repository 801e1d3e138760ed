"""Testbed frames: ground truth and simulated detections, as structs of arrays.

World frame: metres, z up, yaw counter-clockwise from +x. `ego_pose` is the 4x4
LiDAR->world transform of the ego's sensor at that step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robmot.types import Detections

# object kinds (TruthFrame.kind): vehicles, then road users that only occlude (a vehicle
# detector never reports them and they are never evaluated: KITTI's Pedestrian, Cyclist, Misc)
KINDS = ("car", "van", "truck", "bus", "parked", "motorcycle", "pedestrian", "cyclist", "other")
KIND_CODE = {k: i for i, k in enumerate(KINDS)}
N_VEHICLE_KINDS = 6   # KINDS[:6] are vehicles: detected and evaluated

# detection origins (SensorFrame.origin)
ORIGIN_TRUE, ORIGIN_GHOST, ORIGIN_CLUTTER, ORIGIN_DUPLICATE = 0, 1, 2, 3
ORIGINS = ("true", "ghost", "clutter", "duplicate")


@dataclass(frozen=True, eq=False)
class TruthFrame:
    """N vehicles at one step, world frame.

    ids      (N,)  int64, stable for a vehicle's whole life
    xyz      (N,3) box centre [m]
    lwh      (N,3) length, width, height [m]
    yaw      (N,)  heading [rad]
    velocity (N,2) [m/s]
    kind     (N,)  int8 code into KINDS (codes >= N_VEHICLE_KINDS only occlude)
    ego_pose (4,4) LiDAR->world transform
    t        simulated time [s];  frame  step index
    """

    frame: int
    t: float
    ids: np.ndarray
    xyz: np.ndarray
    lwh: np.ndarray
    yaw: np.ndarray
    velocity: np.ndarray
    kind: np.ndarray
    ego_pose: np.ndarray

    def __len__(self) -> int:
        n: int = self.ids.shape[0]
        return n


@dataclass(frozen=True, eq=False)
class SensorFrame:
    """What the simulated detector reports at one step, plus the bookkeeping metrics need.

    detections  robmot.Detections in the ego's LiDAR frame (x forward, y left, z up), as a
                real detector reports them; the tracker is stepped with
                ego_pose=TruthFrame.ego_pose
    truth_id    (M,) the vehicle a detection came from, -1 for ghosts and clutter
    origin      (M,) int8 code into ORIGINS
    ghost_id    (M,) id of the ghost sequence a ghost detection belongs to, -1 otherwise
    visible     (N,) visible fraction in [0,1] of each truth vehicle (TruthFrame order)
    evaluable   (N,) bool: vehicle is to be evaluated (in range, in view, not fully hidden);
                the others are written as DontCare
    frame       the frame number (TruthFrame.frame)
    bbox2d      (M,4) image boxes x1 y1 x2 y2 of the detections where a camera is modelled,
                else None (the tracker protocol's frame: sim.trackers.protocol)
    """

    detections: Detections
    truth_id: np.ndarray
    origin: np.ndarray
    ghost_id: np.ndarray
    visible: np.ndarray
    evaluable: np.ndarray
    frame: int = 0
    bbox2d: np.ndarray | None = None
