"""RobMOT: robust 3D multi-object tracking of vehicles under observational noise.

    from robmot import Tracker, Detections, preset
    tracker = Tracker(preset("casa"))
    tracks = tracker.step(Detections(xyz=..., lwh=..., yaw=..., score=...), ego_pose=None)

    from robmot import track_sequence          # a whole sequence in one call, as rows
    rows = track_sequence(frame, xyz, lwh, yaw, score, preset("casa"))

numpy/scipy only; no simulator imports.
"""
from typing import TYPE_CHECKING, Any

from robmot.config import PRESETS, VARIANTS, TrackerConfig, preset
from robmot.types import Detections, Tracks

if TYPE_CHECKING:     # what __getattr__ imports on first use, as type checkers see it
    from robmot.sequence import TrackRows, track_sequence
    from robmot.tracker import Tracker

__all__ = ["Tracker", "Detections", "Tracks", "TrackerConfig", "preset", "PRESETS", "VARIANTS",
           "track_sequence", "TrackRows"]


def __getattr__(name: str) -> Any:  # imported lazily so config-only users stay light
    if name == "Tracker":
        from robmot.tracker import Tracker
        return Tracker
    if name in ("track_sequence", "TrackRows"):
        from robmot import sequence
        return getattr(sequence, name)
    raise AttributeError(name)
