"""Sensor model (range, FOV, BEV occlusion) and the detector of a fitted profile (detection,
native scores, localisation errors, ghosts, clutter, duplicates) that turn truth into
detections.

    model = SensorModel(sensor_from_dict(d["sensor"], where), noise_from_dict(d["noise"], where),
                        occluders, seed=np.random.SeedSequence(...))
    frame = model.observe(truth_frame)     # once per frame, in order

Modules, from the bottom up: tables (quantile tables), boxes (the box blocks the stages pass),
config (SensorConfig, NoiseConfig), visibility (geometry), fitted (the profile file format),
detector (the simulated detector of a fitted profile), profiles (profiles by name, the
`noise:` loader), model (SensorModel). sim/sensor/em is the retired "-em" model, loaded only
when such a profile is named.
"""
import importlib

from sim.sensor.config import NoiseConfig, SensorConfig, sensor_from_dict
from sim.sensor.model import SensorModel
from sim.sensor.profiles import PROFILES, noise_from_dict
from sim.sensor.visibility import polygon_segments, visibility, visible_fraction

__all__ = ["SensorConfig", "NoiseConfig", "sensor_from_dict", "noise_from_dict", "SensorModel",
           "PROFILES", "visibility", "visible_fraction", "polygon_segments"]

# the retired model's names this package gave before (sim/sensor/em), resolved on first use
_EM_NAMES = {"DetectorProfile": "profiles", "detection_probability": "scores"}


def __getattr__(name: str):
    if name in _EM_NAMES:
        # the retired model is loaded only when asked for (sim/sensor/em)
        return getattr(importlib.import_module(f"sim.sensor.em.{_EM_NAMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
