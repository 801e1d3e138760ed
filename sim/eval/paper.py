"""Moved to `sim.kitti.paper`; this name stays importable (the same module object)."""
import sys

from sim.kitti import paper as _moved

sys.modules[__name__] = _moved
