"""What sim.report.sim_to_real names (an alias of this module: sim/_moved.py), sim-to-real's
older home of the report half: sim/experiments/sim_to_real.py writes the report
(write_report(results, out_dir, command, visibility=...)); its names are re-exported here,
write_report with its older argument order."""
from __future__ import annotations

from pathlib import Path

from sim.base.detectors import DETECTOR_NAMES as NAMES
from sim.experiments import sim_to_real as _experiment
from sim.experiments.sim_to_real import (
    PCT,
    _fit_arms,
    _in_sample_table,
    _missed,
    _why,
    results_json,
)


def write_report(results: dict, visibility: dict | None, out_dir, command: str) -> Path:
    """sim.experiments.sim_to_real.write_report, its arguments in their older order."""
    return _experiment.write_report(results, out_dir, command, visibility=visibility)


__all__ = ["NAMES", "PCT", "_fit_arms", "_in_sample_table", "_missed", "_why", "results_json",
           "write_report"]
