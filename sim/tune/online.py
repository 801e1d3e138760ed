"""The online-tuning experiment's older home (steps 1 and 2): sim/experiments/online_tuning.py
holds it whole (run, write_report, online_tuning); its names are re-exported here."""
from __future__ import annotations

from sim.experiments.online_tuning import (
    BUDGET,
    FIXED,
    KEEP,
    RUNS,
    SEED,
    SIM_BUDGET,
    SIM_SCENARIOS,
    SIM_SEEDS,
    SPLITS,
    check_budget,
    check_path,
    cpp_hota,
    online_tuning,
    preset_path,
    request,
    run,
    run_config,
    score_all,
    sim_path,
    sim_request,
    tune_all,
)

__all__ = ["BUDGET", "FIXED", "KEEP", "RUNS", "SEED", "SIM_BUDGET", "SIM_SCENARIOS", "SIM_SEEDS",
           "SPLITS", "check_budget", "check_path", "cpp_hota", "online_tuning", "preset_path",
           "request", "run", "run_config", "score_all", "sim_path", "sim_request", "tune_all"]
