"""Moved to `sim.kitti.rows`; this name stays importable (the same module object), and
``python -m sim.eval.rows OURS REF`` still runs it."""
import sys

from sim.kitti import rows as _moved

if __name__ == "__main__":
    raise SystemExit(_moved.main())
sys.modules[__name__] = _moved
