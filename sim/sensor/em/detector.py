"""RETIRED model (sim/sensor/em): the simulated detector of an "-em" profile, stages 2-7 of
sim.sensor.SensorModel.observe:

  2. detect     Bernoulli(p_det(range, visible) · (1 − miss_rate)), the sensor's logistic
  3. score      native score of each true detection from the profile's true-score table
  4. jitter     Gaussian position (D_t), size and yaw noise
  5. duplicate  occasional second box near a detected vehicle
  6. ghosts     persistent intermittent false sequences (stateful across frames)
  7. clutter    single-frame false boxes
Stages 2–4 draw numbers for every truth vehicle, detected or not, so the noise a vehicle gets
does not depend on the settings of other stages.
"""
from __future__ import annotations

import numpy as np

from sim.base.frames import N_VEHICLE_KINDS, ORIGIN_TRUE
from sim.sensor.boxes import GHOST_ID, ORIGIN, SCORE, TRUTH_ID, YAW, Boxes, L, X
from sim.sensor.config import NoiseConfig, SensorConfig
from sim.sensor.em.noise import Clutter, Duplicates, Ghosts, Jitter
from sim.sensor.em.profiles import DetectorProfile
from sim.sensor.em.scores import detection_probability, true_scores


class EmDetector:
    """Stages 2-7 of SensorModel.observe for an "-em" profile; its noise config is `noise`
    with the fixed values of sim.sensor.config.LEGACY_DEFAULTS where a field is null."""

    def __init__(self, sensor: SensorConfig, noise: NoiseConfig, profile: DetectorProfile, rngs):
        noise = noise.legacy()      # a score-histogram profile's fixed values
        self.sensor, self.noise, self.profile = sensor, noise, profile
        self._rng_detect, self._rng_score = rngs["detect"], rngs["score"]
        self.jitter = Jitter(noise, profile, rngs["jitter"])
        self.duplicates = Duplicates(noise, profile, rngs["duplicate"])
        self.ghosts = Ghosts(sensor, noise, profile, rngs["ghost"])
        self.clutter = Clutter(sensor, noise, profile, rngs["clutter"])

    def __call__(self, truth, xyz, lwh, yaw, r, vis, in_fov) -> list[Boxes]:
        s, nz, n = self.sensor, self.noise, xyz.shape[0]
        vehicle = np.asarray(truth.kind) < N_VEHICLE_KINDS    # the others only occlude
        # 2.-4. draws for every vehicle, then keep the detected ones
        p = detection_probability(r, vis, s) * (1.0 - nz.miss_rate) * vehicle
        hit = self._rng_detect.random(n) < p
        f = np.empty((n, 8))
        f[:, X:L], f[:, L:YAW], f[:, YAW] = xyz, lwh, yaw
        f[:, SCORE], level = true_scores(self._rng_score.random(n), r, vis, self.profile, nz)
        f = self.jitter(f, r)
        k = np.flatnonzero(hit)
        ids = np.empty((k.size, 3), np.int64)
        ids[:, TRUTH_ID], ids[:, ORIGIN], ids[:, GHOST_ID] = truth.ids[k], ORIGIN_TRUE, -1
        true = Boxes(f[k], ids)
        # 5.-7. duplicates, ghosts, clutter
        dup = self.duplicates(true, level[k])
        pose = np.asarray(truth.ego_pose, np.float64)
        ghosts = self.ghosts(float(truth.t), pose, np.asarray(truth.xyz, np.float64)[:, :2])
        return [true, dup, ghosts, self.clutter()]
