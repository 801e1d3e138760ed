"""Moved to `sim.run.runner`; this name stays importable (the same module object)."""
import sys

from sim.run import runner as _moved

sys.modules[__name__] = _moved
