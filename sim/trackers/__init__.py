"""Trackers the testbed can run, by name (a small registry of factories).

A testbed tracker follows the step protocol:

    tracker = make_tracker(name, config)          # config: robmot.TrackerConfig (preset + overrides)
    tracks  = tracker.step(sensor_frame, ego_pose)  # -> robmot.Tracks, world frame
    history = tracker.finalize(history)           # list[Tracks] -> list[Tracks] (reported masks final)

`sensor_frame` is a sim.frames.SensorFrame (detections in the LiDAR frame, plus truth_id and
origin, which only an oracle may look at). Plug in your own tracker with `register_tracker`,
or name it as `package.module:factory` wherever a tracker name is taken (`robmot run
--tracker`, study files' `trackers:`, a scenario's `tracker.name`, `robmot regress --tracker`):
the factory is imported and registered under that name on first use.
"""
from __future__ import annotations

import importlib
from typing import Callable, Protocol

import numpy as np

from robmot.config import VARIANTS, TrackerConfig
from robmot.types import Tracks


class TestbedTracker(Protocol):
    name: str

    def step(self, frame, ego_pose: np.ndarray | None) -> Tracks: ...

    def finalize(self, history: list[Tracks]) -> list[Tracks]: ...


TrackerFactory = Callable[[TrackerConfig], TestbedTracker]
TRACKERS: dict[str, TrackerFactory | str] = {
    "oracle": "sim.trackers.oracle:make_tracker",
    "oracle-cv": "sim.trackers.oracle:make_cv_tracker",
    "nearest": "sim.trackers.nearest:make_tracker",     # the naive floor (and a worked example)
}


class RobmotAdapter:
    """RobMOT on simulated detections: sees only boxes and scores, never truth ids."""

    def __init__(self, name: str, config: TrackerConfig):
        from robmot.tracker import Tracker

        self.name = name
        self.config = config
        self._tracker = Tracker(config)

    def step(self, frame, ego_pose=None) -> Tracks:
        return self._tracker.step(frame.detections, ego_pose)

    def finalize(self, history: list[Tracks]) -> list[Tracks]:
        from robmot.tracker import finalize_output

        return finalize_output(history, self.config)


def _robmot_factory(variant: str) -> TrackerFactory:
    overrides = VARIANTS[variant]
    return lambda config: RobmotAdapter(variant, config.replace(**overrides) if overrides else config)


for _v in VARIANTS:
    TRACKERS[_v] = _robmot_factory(_v)


def register_tracker(name: str, factory: TrackerFactory | str) -> None:
    """Register your own tracker: factory(config: TrackerConfig) -> object with step/finalize."""
    TRACKERS[name] = factory


def is_known(name) -> bool:
    """A registered name, or a `module:factory` spec that imports (then registered)."""
    if not isinstance(name, str):
        return False
    if name in TRACKERS:
        return True
    mod, sep, fn = name.partition(":")
    if not (sep and mod and fn):
        return False
    try:
        factory = getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError):
        return False
    if not callable(factory):
        return False
    TRACKERS[name] = factory
    return True


def make_tracker(name: str, config: TrackerConfig) -> TestbedTracker:
    if not is_known(name):
        raise KeyError(f"unknown tracker {name!r}; known: {sorted(TRACKERS)} "
                       "(or a 'package.module:factory' that imports)")
    f = TRACKERS[name]
    if isinstance(f, str):
        mod, fn = f.split(":")
        f = getattr(importlib.import_module(mod), fn)
        TRACKERS[name] = f
    return f(config)
