"""Moved to `sim.base.fields`; this name stays importable (the same module object)."""
import sys

from sim.base import fields as _moved

sys.modules[__name__] = _moved
