"""Where the KITTI data vendored in this repository lives (``data/kitti/``, see its README).

Every default that reads real data points here, inside the checkout: labels and calibration
of the 21 KITTI tracking training sequences, four real detectors' outputs on them, and the
reference outputs of the authors' C++ and two peer trackers on the same detections.
"""
from __future__ import annotations

from pathlib import Path

from sim.base.detectors import DETECTORS  # noqa: F401  (the four with files here)
from sim.base.paths import KITTI_DIR

KITTI = KITTI_DIR
LABELS = KITTI / "label_02"
CALIB = KITTI / "calib"
DETECTIONS = KITTI / "detections"
REFERENCE = KITTI / "reference"


def detections(detector: str) -> Path:
    """data/kitti/detections/<detector>: one NNNN.txt.gz per sequence."""
    return DETECTIONS / detector


def reference(tracker: str, detector: str) -> Path:
    """data/kitti/reference/<tracker>/<detector>: authors-cpp, castrack-online or ab3dmot."""
    return REFERENCE / tracker / detector
