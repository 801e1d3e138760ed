"""Moved to `sim.run.replay`; this name stays importable (the same module object)."""
import sys

from sim.run import replay as _moved

sys.modules[__name__] = _moved
