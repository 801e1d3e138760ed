"""The compiled backend: the same pipeline as robmot/tracker.py, as numba kernels.

robmot/tracker.py (numpy) is the readable reference; this package computes the same Tracks
(tests/robmot/test_fast.py checks it to 1e-9) without per-call numpy overhead. Its files
mirror the stages:

  frame.py       the frame kernel: `step_kernel` (one frame, for Tracker.step) and
                 `sequence_kernel` (a whole sequence from a fresh tracker, for
                 robmot.track_sequence), both `_observe` (A–D and birth) then
                 `_predict_cache` (C predict, E cache), on capacity arrays that grow by
                 doubling, in the numpy backend's order
  gate.py        A. the observational gate (Algorithm 1)
  pairs.py       B. candidate pairs from a uniform grid over the predicted positions with
                 cell ≥ σ: a detection looks at its 3×3 neighbouring cells only
  assignment.py  B. the assignment: Hungarian per connected component of the candidate
                 graph (`lsap`, scipy's shortest-augmenting-path solver, Crouse 2016), or
                 greedy by distance with ties in detection-major order
  kalman.py      C. the Kalman update and predict of one track

Everything is @njit(cache=True): the first process compiles (a few seconds) and writes the
machine code to __pycache__; later processes load it, which costs ~0.5 s of numba start-up
(its import and registries). robmot/_aot.py builds the two entry points ahead of time into
an extension module that loads in a millisecond without numba; robmot/_kernels.py picks it
when it was built from these very sources, and this JIT otherwise.

numba checks a cached kernel against its own file only, not against the files of the
kernels it calls: importing this package first drops the cached machine code of
__pycache__ when any of the kernels' sources (robmot/_sources.py `_SOURCES`) changed.
"""
from __future__ import annotations

from pathlib import Path

from robmot._fast.frame import sequence_kernel, step_kernel

__all__ = ["step_kernel", "sequence_kernel"]


def _drop_stale_cache() -> None:
    """Delete __pycache__/*.nbi, *.nbc unless they were compiled from the current sources."""
    from robmot._sources import source_key

    folder = Path(__file__).resolve().parent / "__pycache__"
    stamp = folder / "kernels.key"
    key = f"{source_key():x}\n"
    try:
        if stamp.is_file() and stamp.read_text() == key:
            return
        for p in (*folder.glob("*.nbi"), *folder.glob("*.nbc")):
            p.unlink(missing_ok=True)
        folder.mkdir(exist_ok=True)
        stamp.write_text(key)
    except OSError:     # a read-only install: numba's own check is all there is
        pass


_drop_stale_cache()
