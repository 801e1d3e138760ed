"""Moved to `sim.run.scenario`; this name stays importable (the same module object)."""
import sys

from sim.run import scenario as _moved

sys.modules[__name__] = _moved
