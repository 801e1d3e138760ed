"""The online-tuning report's older home (step 3): sim/experiments/online_tuning.py writes it
(write_report); its names are re-exported here."""
from __future__ import annotations

from sim.experiments.online_tuning import SHOWN, TARGET, write_report

__all__ = ["SHOWN", "TARGET", "write_report"]
