"""The key of the compiled kernels' sources: which files the ahead-of-time module (robmot/_aot.py)
and numba's cache of robmot/_fast/ are built from, hashed. robmot/_kernels.py (which backend to
take) and robmot/_fast/ (when to drop a stale cache) both read it; it lives here so neither
imports the other.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

_HERE = Path(__file__).resolve().parent
# what the ahead-of-time module is built from: the kernels (every file of robmot/_fast/), the
# module that builds them and the stage rules they compile; Makefile KERNEL_SOURCES lists the
# same files, so that an edit to any of them rebuilds
_SOURCES = ("_fast/__init__.py", "_fast/assignment.py", "_fast/frame.py", "_fast/gate.py",
            "_fast/kalman.py", "_fast/pairs.py", "_aot.py", "params.py", "validity.py",
            "cache.py", "assignment.py")


def source_key() -> int:
    """63-bit hash of the sources the ahead-of-time module is built from."""
    h = hashlib.sha256()
    for name in _SOURCES:
        h.update(name.encode() + b"\0")
        h.update((_HERE / name).read_bytes())
    return int(h.hexdigest()[:15], 16)
