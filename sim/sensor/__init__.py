"""Sensor model (range, FOV, BEV occlusion, detection probability, native scores) and noise
layers (jitter, misses, ghosts, clutter, duplicates) that turn truth into detections.

    model = SensorModel(sensor_from_dict(d["sensor"], where), noise_from_dict(d["noise"], where),
                        occluders, seed=np.random.SeedSequence(...))
    frame = model.observe(truth_frame)     # once per frame, in order
"""
from sim.sensor.config import NoiseConfig, SensorConfig, noise_from_dict, sensor_from_dict
from sim.sensor.model import SensorModel
from sim.sensor.profiles import PROFILES, DetectorProfile
from sim.sensor.scores import detection_probability
from sim.sensor.visibility import polygon_segments, visibility, visible_fraction

__all__ = ["SensorConfig", "NoiseConfig", "sensor_from_dict", "noise_from_dict", "SensorModel",
           "PROFILES", "DetectorProfile", "detection_probability", "visibility",
           "visible_fraction", "polygon_segments"]
