"""The range_dt reproduction's older home: sim/experiments/range_dt.py; its names are
re-exported here."""
from __future__ import annotations

from sim.experiments.range_dt import (
    BINS,
    DT_MODELS,
    FIT_SPLIT,
    SIM_METRICS,
    SIM_STUDY,
    TRACKERS,
    dt_changes,
    fit_job,
    run,
    simulate,
    track_and_score,
    write_report,
)

__all__ = ["BINS", "DT_MODELS", "FIT_SPLIT", "SIM_METRICS", "SIM_STUDY", "TRACKERS",
           "dt_changes", "fit_job", "run", "simulate", "track_and_score", "write_report"]
