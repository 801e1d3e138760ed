"""The detectors by name: the four with real files in this repository (data/kitti/detections,
in the order every report lists them) and how reports write each name."""
from __future__ import annotations

DETECTORS = ("casa", "pointrcnn", "pvrcnn", "second")
DETECTOR_NAMES = {"casa": "CasA", "pointrcnn": "PointRCNN", "pvrcnn": "PV-RCNN",
                  "second": "SECOND", "virconv": "VirConv"}
