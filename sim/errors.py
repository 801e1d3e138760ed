"""Moved to `sim.base.errors`; this name stays importable (the same module object)."""
import sys

from sim.base import errors as _moved

sys.modules[__name__] = _moved
