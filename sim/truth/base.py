"""The truth-source interface and its registry.

A truth source yields one `TruthFrame` per step (dt seconds apart, KITTI's 0.1 s by
default), in the world frame, with the ego's LiDAR->world pose. Vehicle ids are stable
for a vehicle's whole life. Static occluders (building / wall polygons) the source knows
of (e.g. SUMO buildings) are exposed as `occluders`, each an (K,2) array of BEV vertices
in world metres, counter-clockwise or clockwise.

A source factory is registered by name and called as
    factory(settings: dict, *, where: str, seed: int, dt: float, n_frames: int) -> TruthSource
where `settings` is the scenario's `source:` mapping minus `name`, and `where` is the
scenario file's path for error messages (raise
sim.base.errors.ConfigError(where, "source.<field>", ...)).
A source named in OWN_LENGTH (a recorded sequence) also takes n_frames=None: its whole length.
"""
from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator
from typing import Protocol, runtime_checkable

import numpy as np

from sim.base.frames import TruthFrame


@runtime_checkable
class TruthSource(Protocol):
    name: str
    version: str  # bump whenever the same settings+seed would give other truth (cache key)
    occluders: list[np.ndarray]

    def frames(self) -> Iterator[TruthFrame]:
        """Yield n_frames TruthFrames, frame 0..n_frames-1; must release resources at the end
        (and on GeneratorExit)."""
        ...


SourceFactory = Callable[..., TruthSource]
SOURCES: dict[str, SourceFactory | str] = {
    # name -> factory, or "module:function" imported on first use (keeps heavy imports lazy)
    "scripted": "sim.truth.scripted:make_source",
    "sumo": "sim.truth.sumo:make_source",
    "highway": "sim.truth.highway:make_source",
    "kitti": "sim.truth.kitti:make_source",
}
# sources with a length of their own: a scenario's `duration: null` calls their factory with
# n_frames=None, and the source's `native_frames` is the run's frame count
OWN_LENGTH = {"kitti"}


def register_source(name: str, factory: SourceFactory | str) -> None:
    SOURCES[name] = factory


def get_source_factory(name: str) -> SourceFactory:
    f = SOURCES[name]
    if isinstance(f, str):
        mod, fn = f.split(":")
        f = getattr(importlib.import_module(mod), fn)
        SOURCES[name] = f
    return f
