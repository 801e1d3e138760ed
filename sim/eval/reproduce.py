"""The kitti_real reproduction's older home: sim/experiments/kitti_real.py (run, write_report)
and sim/experiments/kitti_val.py (the shared scoring); its names are re-exported here."""
from __future__ import annotations

from sim.base.detectors import DETECTOR_NAMES, DETECTORS
from sim.experiments.kitti_real import (
    _CODE,
    BY_RANGE,
    PEERS,
    VARIANTS,
    Job,
    calibrate_job,
    jobs,
    reproduce,
    run,
    run_job,
    track_job,
    write_report,
)
from sim.experiments.kitti_val import GATE_M, KEEP, eval_job, val_sequences
from sim.experiments.kitti_val import delta as _delta
from sim.experiments.kitti_val import pct as _pct

__all__ = ["BY_RANGE", "DETECTORS", "DETECTOR_NAMES", "GATE_M", "KEEP", "PEERS", "VARIANTS",
           "Job", "_CODE", "_delta", "_pct", "calibrate_job", "eval_job", "jobs", "reproduce",
           "run", "run_job", "track_job", "val_sequences", "write_report"]
