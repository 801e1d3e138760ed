"""The peers reproduction's older home: sim/experiments/peers.py; its names are re-exported
here."""
from __future__ import annotations

from sim.experiments.peers import (
    BINS,
    COMPARABLE,
    NAMES,
    NONE,
    OCC_METRICS,
    PEER_TRACKERS,
    PROFILE,
    REAL_EXTRA,
    REFERENCES,
    REPLAY_KEEP,
    REPLAY_SEEDS,
    STRESS,
    STUDIES,
    TRACKERS,
    WAIT,
    rank_flips,
    ranking,
    real,
    real_job,
    reference_job,
    replay_diff,
    replay_job,
    replay_scores,
    run,
    study_results,
    summarize_occlusion,
    summarize_stress,
    track,
    write_report,
)

__all__ = ["BINS", "NAMES", "NONE", "OCC_METRICS", "PEER_TRACKERS", "PROFILE", "REAL_EXTRA",
           "REFERENCES", "REPLAY_KEEP", "REPLAY_SEEDS", "STRESS", "STUDIES", "TRACKERS", "WAIT",
           "COMPARABLE", "rank_flips", "ranking", "real", "real_job", "reference_job",
           "replay_diff", "replay_job", "replay_scores", "run", "study_results",
           "summarize_occlusion", "summarize_stress", "track", "write_report"]
