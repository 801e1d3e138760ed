"""Moved to `sim.base.frames`; this name stays importable (the same module object)."""
import sys

from sim.base import frames as _moved

sys.modules[__name__] = _moved
