"""RobMOT: robust 3D multi-object tracking of vehicles under observational noise.

    from robmot import Tracker, Detections, preset
    tracker = Tracker(preset("casa"))
    tracks = tracker.step(Detections(xyz=..., lwh=..., yaw=..., score=...), ego_pose=None)

numpy/scipy only; no simulator imports.
"""
from robmot.config import PRESETS, VARIANTS, TrackerConfig, preset
from robmot.types import Detections, Tracks

__all__ = ["Tracker", "Detections", "Tracks", "TrackerConfig", "preset", "PRESETS", "VARIANTS"]


def __getattr__(name):  # Tracker is imported lazily so config-only users stay light
    if name == "Tracker":
        from robmot.tracker import Tracker
        return Tracker
    raise AttributeError(name)
