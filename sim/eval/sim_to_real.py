"""Sim-to-real's older home (the computing half): sim/experiments/sim_to_real.py, which holds
the experiment whole (run, write_report); its names are re-exported here."""
from __future__ import annotations

from sim.experiments.sim_to_real import (
    METRICS,
    OCC_EDGES,
    RECALL_BINS,
    RUN_LENGTH_BINS,
    TARGETS,
    VARIANTS,
    Arm,
    _has,
    detector_stats,
    mean_ci,
    replay_folder,
    run,
    track_and_score,
    validate,
    verdicts,
    visibility_table,
)

__all__ = ["METRICS", "OCC_EDGES", "RECALL_BINS", "RUN_LENGTH_BINS", "TARGETS", "VARIANTS",
           "Arm", "_has", "detector_stats", "mean_ci", "replay_folder", "run", "track_and_score",
           "validate", "verdicts", "visibility_table"]
