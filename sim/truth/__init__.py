"""Truth sources: where the ground-truth vehicles come from (scripted, SUMO, highway-env)."""
from sim.truth.base import SOURCES, TruthSource, register_source

__all__ = ["SOURCES", "TruthSource", "register_source"]
