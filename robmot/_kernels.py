"""Where the compiled tracker kernels come from, and the Python side of the compiled backend.

The kernels are robmot/_fast/frame.py's `step_kernel` (one frame) and `sequence_kernel` (a
whole sequence). They come from one of two places, with the same machine code semantics:

  aot  robmot/_fast_aot.*.so, built ahead of time by `python -m robmot._aot` (`make setup`
       runs it): it loads in about a millisecond and needs no numba at run time. Taken only
       when it was built from the current kernel sources (robmot/_sources.py: robmot/_fast/*.py,
       robmot/_aot.py and the stage rules they compile; their hash is compiled into it), so
       an edited kernel never runs stale machine code.
  jit  numba's cached JIT of robmot/_fast/: about 0.5 s of numba start-up per process
       (numba's import and its registries, which import scipy.linalg), then the same speed.

ROBMOT_KERNELS=auto (default: aot when fresh, else jit) | aot | jit forces one.
"""
from __future__ import annotations

import importlib
import os
from dataclasses import dataclass
from functools import cache
from types import ModuleType
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from robmot._sources import source_key
from robmot._typing import BoolArray, FloatArray, IntArray
from robmot.params import FRAME, LIVE, NEXT_ID, OUT, State, flatten, kernel_params
from robmot.types import Tracks

if TYPE_CHECKING:
    from robmot.config import TrackerConfig
    from robmot.kalman import CAFilterBank


class StepKernel(Protocol):
    """robmot/_fast/frame.py `step_kernel`: one frame (state, meta, the detections, prm, flags,
    the three Tracks blocks it writes) -> the rows written."""

    def __call__(self, ids: IntArray, X: FloatArray, P: FloatArray, z: FloatArray,
                 lwh: FloatArray, yaw: FloatArray, f: FloatArray, conf: BoolArray,
                 last: IntArray, score: FloatArray, meta: IntArray, dxyz: FloatArray,
                 dlwh: FloatArray, dyaw: FloatArray, dscore: FloatArray, dnoise: FloatArray,
                 prm: FloatArray, flags: IntArray, outF: FloatArray, outI: IntArray,
                 outB: BoolArray, /) -> int: ...


class SequenceKernel(Protocol):
    """robmot/_fast/frame.py `sequence_kernel`: a whole sequence -> (rows_i, rows_f, rows_b,
    ids)."""

    def __call__(self, dxyz: FloatArray, dlwh: FloatArray, dyaw: FloatArray,
                 dscore: FloatArray, dnoise: FloatArray, bounds: IntArray, prm: FloatArray,
                 flags: IntArray, /) -> tuple[IntArray, FloatArray, BoolArray, int]: ...


@dataclass(frozen=True)
class Kernels:
    step: StepKernel
    sequence: SequenceKernel
    origin: str          # "aot" or "jit"
    note: str = ""       # why the ahead-of-time module was not taken, when it was not


def ahead_of_time() -> tuple[ModuleType | None, str]:
    """(the ahead-of-time module, "") when it is built from the current sources, else
    (None, why not)."""
    try:
        aot = importlib.import_module("robmot._fast_aot")
    except ModuleNotFoundError:
        return None, "robmot/_fast_aot is not built"
    except ImportError as exc:           # built, but does not load here (another numpy ABI…)
        return None, f"robmot/_fast_aot does not load ({exc})"
    if aot.source_key() != source_key():
        return None, "robmot/_fast_aot was built from other kernel sources (robmot/_fast/...)"
    return aot, ""


@cache
def kernels() -> Kernels:
    """The kernels this process uses (ImportError when neither source is available)."""
    mode = os.environ.get("ROBMOT_KERNELS", "auto")
    if mode not in ("auto", "aot", "jit"):
        raise ValueError(f"ROBMOT_KERNELS: expected auto, aot or jit, got {mode!r}")
    note = ""
    if mode != "jit":
        aot, note = ahead_of_time()
        if aot is not None:
            return Kernels(aot.step_kernel, aot.sequence_kernel, "aot")
        if mode == "aot":
            raise ImportError(f"ROBMOT_KERNELS=aot: {note}; build it with `python -m robmot._aot`")
    from robmot import _fast  # needs numba
    return Kernels(_fast.step_kernel, _fast.sequence_kernel, "jit", note)


def available() -> bool:
    try:
        kernels()
    except ImportError:
        return False
    return True


def parameters(config: TrackerConfig, kf: CAFilterBank) -> tuple[FloatArray, IntArray]:
    """(prm float64, flags int64): the configuration's robmot.params.Params record, flattened
    as the kernels' entry points take it."""
    return flatten(kernel_params(config, kf))


# the rows of each State array, and their dtype
_STATE: dict[str, tuple[tuple[int, ...], type[np.generic]]] = {
    "ids": ((), np.int64), "x": ((2, 3), np.float64), "P": ((2, 3, 3), np.float64),
    "z": ((), np.float64), "lwh": ((3,), np.float64), "yaw": ((), np.float64),
    "certainty": ((), np.float64), "confirmed": ((), np.bool_), "last": ((), np.int64),
    "score": ((), np.float64)}


# rows of the output blocks successive frames' Tracks are written to (a new set once full)
BLOCK_ROWS = 512


class FastBackend:
    """Capacity arrays for the track state (robmot.params.State, its counters `meta`) and the
    per-frame call into `step_kernel`.

    Each frame's Tracks are rows of three output blocks (floats, ints, bools; robmot.types
    PACKED_COLUMNS) that successive frames share, BLOCK_ROWS rows at a time: a call allocates
    nothing and boxes no array (the kernel writes from row meta[OUT] on and returns the
    count). The rows a Tracks covers are never written again; its views are made when read.

    The ahead-of-time kernels do not check their arguments' dtype or layout: every array
    passed here is C-contiguous with the kernel's dtype (Detections and to_world make
    theirs so; the state arrays and the output blocks are allocated here)."""

    state: State
    meta: IntArray    # meta[LIVE] live tracks, [NEXT_ID] next id, [FRAME] frame, [OUT] out row

    def __init__(self, config: TrackerConfig, kf: CAFilterBank) -> None:
        self.prm, self.flags = parameters(config, kf)
        self._step = kernels().step
        self.reset()

    def reset(self, capacity: int = 64) -> None:
        self.state = State(**{name: np.zeros((capacity,) + shape, dtype)
                              for name, (shape, dtype) in _STATE.items()})
        self.meta = np.zeros(4, dtype=np.int64)
        self._cap = capacity
        # per call, kept as Python values so that a frame reads no numpy scalar: the kernel's
        # first eleven arguments, the frame the next step is (= meta[FRAME], which only the
        # kernel advances, once a call) and a bound on the live tracks (the rows the last
        # frame wrote: its live tracks before E. cache dropped any)
        self._args = (*self.state, self.meta)
        self._t = 0
        self._bound = 0
        self._new_blocks(0)

    def _new_blocks(self, rows: int) -> None:
        """Fresh output blocks with room for `rows` rows at least (the old ones stay with the
        Tracks that view them)."""
        size = max(BLOCK_ROWS, rows)
        self._blocks = (np.empty((size, 20)), np.empty((size, 2), np.int64),
                        np.empty((size, 3), np.bool_))
        self._block_rows = size
        self._pos = 0                  # = meta[OUT]
        self.meta[OUT] = 0
        self._tail = (self.prm, self.flags, *self._blocks)    # the kernel's last five arguments

    def _grow(self, need: int) -> None:
        size = self.state.ids.shape[0]
        while size < need:
            size *= 2
        n = self.live
        grown = {}
        for name, (shape, dtype) in _STATE.items():
            a = np.zeros((size,) + shape, dtype)
            a[:n] = getattr(self.state, name)[:n]
            grown[name] = a
        self.state = State(**grown)
        self._cap = size
        self._args = (*self.state, self.meta)

    @property
    def live(self) -> int:
        return int(self.meta[LIVE])

    @property
    def frame(self) -> int:
        return int(self.meta[FRAME])

    @property
    def next_id(self) -> int:
        return int(self.meta[NEXT_ID])

    def view(self, name: str) -> NDArray[Any]:
        """The live tracks' rows of State field `name`."""
        a: NDArray[Any] = getattr(self.state, name)
        return a[:self.live]

    def step(self, xyz: FloatArray, lwh: FloatArray, yaw: FloatArray, score: FloatArray,
             noise: FloatArray) -> Tracks:
        """World-frame detections (headings in any range: the kernel wraps them) and their
        R + D_t (M,2) (an empty (0,2) with the constant D_t) → the frame's Tracks."""
        m = score.shape[0]
        rows = self._bound + m          # at most: the live tracks and a birth per detection
        if rows > self._cap:
            self._grow(rows)            # to the bound, not the live count: once, not each frame
        pos = self._pos
        if pos + rows > self._block_rows:
            self._new_blocks(rows)
            pos = 0
        n = self._step(*self._args, xyz, lwh, yaw, score, noise, *self._tail)
        t = self._t
        self._t = t + 1
        self._bound = n
        self._pos = pos + n
        return Tracks.packed(*self._blocks, t, slice(pos, pos + n))
