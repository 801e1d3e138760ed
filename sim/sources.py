"""Moved to `sim.run.sources`; this name stays importable (the same module object)."""
import sys

from sim.run import sources as _moved

sys.modules[__name__] = _moved
