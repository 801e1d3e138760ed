"""Moved to `sim.kitti.splits`; this name stays importable (the same module object)."""
import sys

from sim.kitti import splits as _moved

sys.modules[__name__] = _moved
