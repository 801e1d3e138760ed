"""Moved to `sim.kitti.evaluate`; this name stays importable (the same module object)."""
import sys

from sim.kitti import evaluate as _moved

sys.modules[__name__] = _moved
