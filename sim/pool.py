"""Moved to `sim.base.pool`; this name stays importable (the same module object)."""
import sys

from sim.base import pool as _moved

sys.modules[__name__] = _moved
