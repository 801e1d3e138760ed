"""Moved to `sim.base.geometry`; this name stays importable (the same module object)."""
import sys

from sim.base import geometry as _moved

sys.modules[__name__] = _moved
