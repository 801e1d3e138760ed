"""Boxes as they travel between a detector's stages: a pair of blocks in the sensor (LiDAR)
frame, one float block (x, y, z, l, w, h, yaw, score) and one int block (truth_id, origin,
ghost_id), so joining the stages' outputs is two concatenations."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# columns of Boxes.f and Boxes.i
X, Y, Z, L, W, H, YAW, SCORE = range(8)
TRUTH_ID, ORIGIN, GHOST_ID = range(3)


@dataclass(eq=False)
class Boxes:
    """M boxes in the sensor frame: f (M,8) x y z l w h yaw score [m, rad, native score];
    i (M,3) truth_id (-1 for false boxes), origin (ORIGIN_*), ghost_id (-1 unless a ghost)."""

    f: np.ndarray
    i: np.ndarray

    @staticmethod
    def false(f: np.ndarray, origin: int, ghost_id: np.ndarray | None = None) -> Boxes:
        i = np.full((f.shape[0], 3), -1, np.int64)
        i[:, ORIGIN] = origin
        if ghost_id is not None:
            i[:, GHOST_ID] = ghost_id
        return Boxes(f, i)
