"""RETIRED model (sim/sensor/em): the noise layers of an "-em" profile over the perfect sensor.
Each is a small stage with its own Generator, passing boxes as sim.sensor.boxes.Boxes.

Every layer draws its numbers from its own generator, so changing one layer's settings (say,
the clutter rate) leaves the draws of the others (the jitter of real vehicles) untouched:
sweeps over one noise knob compare like with like.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from sim.base.frames import ORIGIN_CLUTTER, ORIGIN_DUPLICATE, ORIGIN_GHOST
from sim.base.geometry import wrap_angle
from sim.sensor.boxes import ORIGIN, SCORE, YAW, Boxes, H, L, W, X, Y, Z
from sim.sensor.config import NoiseConfig, SensorConfig
from sim.sensor.em.profiles import DetectorProfile
from sim.sensor.tables import LEVELS, quantile

SENSOR_HEIGHT = 1.73  # KITTI Velodyne mount height above the road; places false boxes  [m]
_CAR_LWH = np.array([4.0, 1.7, 1.55])  # mean false-box size (KITTI car)  [m]
_CAR_LWH_SD = np.array([0.35, 0.1, 0.1])  # [m]


def sigma0(profile: DetectorProfile, cfg: NoiseConfig) -> tuple[float, float]:
    """Per-axis σ of the position jitter at range 0, before sigma_scale [m]."""
    sx = math.sqrt(profile.dt_var_x) if cfg.sigma_x is None else cfg.sigma_x
    sy = math.sqrt(profile.dt_var_y) if cfg.sigma_y is None else cfg.sigma_y
    return sx, sy


def position_sigma(profile: DetectorProfile, cfg: NoiseConfig, r: np.ndarray) -> np.ndarray:
    """(M,2) per-axis σ of the position jitter at range r [m]: σ0·scale·(1 + k·r)."""
    sx, sy = sigma0(profile, cfg)
    grow = cfg.sigma_scale * (1.0 + cfg.sigma_range_k * r)
    return grow[:, None] * np.array([sx, sy])


class Jitter:
    """Gaussian box jitter: per-axis position σ (D_t), size, yaw, optional heading flips."""

    def __init__(self, cfg: NoiseConfig, profile: DetectorProfile, rng: np.random.Generator):
        cfg = cfg.legacy()
        self.cfg, self.profile, self.rng = cfg, profile, rng
        self._z_size_yaw = np.array([cfg.sigma_z, cfg.size_sigma_rel, cfg.size_sigma_rel,
                                     cfg.size_sigma_rel, cfg.yaw_sigma])

    def __call__(self, f: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Jittered copy of a float block f (M,8) of boxes at ranges r [m]."""
        cfg, m = self.cfg, f.shape[0]
        n = self.rng.standard_normal((m, 7))
        flip = self.rng.random(m) < cfg.yaw_flip_prob
        sx, sy = sigma0(self.profile, cfg)
        return _jitter_kernel(f, r, n, flip, sx * cfg.sigma_scale, sy * cfg.sigma_scale,
                              cfg.sigma_range_k, self._z_size_yaw)


@numba.njit(cache=True)
def _jitter_kernel(f, r, n, flip, sx, sy, k, z_size_yaw):
    """out = f + noise: x, y ~ N(0, (σ·(1 + k·r))²); z additive; l, w, h relative; yaw."""
    out = f.copy()
    for i in range(f.shape[0]):
        g = 1.0 + k * r[i]                       # σ(r) = σ0·(1 + k·r)
        out[i, X] += n[i, 0] * sx * g
        out[i, Y] += n[i, 1] * sy * g
        out[i, Z] += n[i, 2] * z_size_yaw[0]
        for j in range(3):
            out[i, L + j] = max(f[i, L + j] * (1.0 + z_size_yaw[1 + j] * n[i, 3 + j]), 0.1)
        a = f[i, YAW] + z_size_yaw[4] * n[i, 6] + (math.pi if flip[i] else 0.0)
        out[i, YAW] = (a + math.pi) % (2.0 * math.pi) - math.pi
    return out


class Duplicates:
    """A second, lower-score box near a detected vehicle (keeps the vehicle's truth_id)."""

    def __init__(self, cfg: NoiseConfig, profile: DetectorProfile, rng: np.random.Generator):
        self.cfg, self.profile, self.rng = cfg.legacy(), profile, rng

    def __call__(self, det: Boxes, level: np.ndarray) -> Boxes:
        cfg, m = self.cfg, det.f.shape[0]
        k = np.flatnonzero(self.rng.random(m) < cfg.duplicate_prob)
        if k.size == 0:
            return _EMPTY
        f = det.f[k]                                  # fancy index: a copy
        n = self.rng.standard_normal((k.size, 3))
        f[:, X:Z] += cfg.duplicate_offset * n[:, :2]
        f[:, YAW] = wrap_angle(f[:, YAW] + 0.1 * n[:, 2])
        f[:, SCORE] = quantile(self.profile.true_q, level[k] * cfg.duplicate_score_factor)
        i = det.i[k]
        i[:, ORIGIN] = ORIGIN_DUPLICATE
        return Boxes(f, i)


def _empty() -> Boxes:
    return Boxes(np.zeros((0, 8)), np.zeros((0, 3), np.int64))


_EMPTY = _empty()
_LEVELS = np.asarray(LEVELS, dtype=np.float64)


def _place_in_view(u: np.ndarray, sensor: SensorConfig, r_min: float) -> np.ndarray:
    """(n,2) points uniform in area over the sensor's view between r_min and range_max, from
    uniforms u (n,2)."""
    half = math.radians(sensor.fov_deg) / 2
    r = np.sqrt(r_min ** 2 + u[:, 0] * (sensor.range_max ** 2 - r_min ** 2))
    th = (2 * u[:, 1] - 1) * half + math.radians(sensor.fov_centre_deg)
    return np.column_stack([r * np.cos(th), r * np.sin(th)])


class Clutter:
    """Single-frame false boxes: a Poisson number per frame, uniform over the view, scores from
    clutter_score_band of the profile's false-score table.

    Clutter does not depend on the truth, so it is drawn BLOCK frames at a time (one set of
    vectorised draws) and handed out frame by frame; the stream is still a pure function of
    the seed."""

    BLOCK = 256  # frames per batch of draws

    def __init__(self, sensor: SensorConfig, cfg: NoiseConfig, profile: DetectorProfile,
                 rng: np.random.Generator):
        cfg = cfg.legacy()
        self.sensor, self.cfg, self.profile, self.rng = sensor, cfg, profile, rng
        self.rate = profile.false_per_frame if cfg.clutter_rate is None else cfg.clutter_rate
        self._f = np.zeros((0, 8))
        self._off = np.zeros(1, np.int64)
        self._next = 0

    def _refill(self) -> None:
        rng, cfg = self.rng, self.cfg
        counts = rng.poisson(self.rate, self.BLOCK)
        n = int(counts.sum())
        u = rng.random((n, 4))
        f = np.empty((n, 8))
        f[:, L:YAW] = np.maximum(_CAR_LWH + _CAR_LWH_SD * rng.standard_normal((n, 3)), 0.5)
        f[:, X:Z] = _place_in_view(u[:, :2], self.sensor, cfg.false_min_range)
        f[:, Z] = f[:, H] / 2 - SENSOR_HEIGHT
        f[:, YAW] = (2 * u[:, 2] - 1) * np.pi
        lo, hi = cfg.clutter_score_band
        f[:, SCORE] = quantile(self.profile.false_q, lo + (hi - lo) * u[:, 3])
        self._f, self._off, self._next = f, np.concatenate([[0], np.cumsum(counts)]), 0

    def __call__(self) -> Boxes:
        if self._next >= self._off.size - 1:
            self._refill()
        a, b = self._off[self._next], self._off[self._next + 1]
        self._next += 1
        return Boxes.false(self._f[a:b], ORIGIN_CLUTTER)


class Ghosts:
    """Ghost sequences: false boxes that persist at a place with no vehicle (static or slowly
    moving, world frame), reported intermittently with low-to-moderate scores for several
    frames: the paper's ghost-track characteristics.

    Births: Poisson(ghost_birth_rate) per frame, placed in view, dropped if within
    ghost_min_gap of a vehicle. Lifetime: ghost_min_lifetime + a geometric extra, mean
    ghost_lifetime frames in all. The birth frame is always reported, later ones with
    probability ghost_appear_prob. Each ghost keeps a score level in ghost_score_band of the
    profile's true-score table (wobbling by σ 0.05 per frame), and its reported centre jitters
    with the detector's D_t like any detection.
    """

    # state columns: x, y, z (world), vx, vy [m/s], l, w, h, yaw (world), level, frames left
    _COLS = 11

    def __init__(self, sensor: SensorConfig, cfg: NoiseConfig, profile: DetectorProfile,
                 rng: np.random.Generator):
        cfg = cfg.legacy()
        self.sensor, self.cfg, self.profile, self.rng = sensor, cfg, profile, rng
        self.state = np.zeros((0, self._COLS))
        self.ids = np.zeros(0, np.int64)
        self.next_id = 0
        self.t_last: float | None = None
        self._half_fov = math.radians(sensor.fov_deg) / 2
        self._fov_centre = math.radians(sensor.fov_centre_deg)
        self._true_q = np.asarray(profile.true_q, dtype=np.float64)
        self._births_left = np.zeros(0, np.int64)  # pre-drawn birth counts of the next frames

    def _births(self, pose: np.ndarray, truth_xy_world: np.ndarray) -> None:
        cfg, rng = self.cfg, self.rng
        if self._births_left.size == 0:
            self._births_left = rng.poisson(cfg.ghost_birth_rate, Clutter.BLOCK)
        n = int(self._births_left[0])
        self._births_left = self._births_left[1:]
        if n == 0:
            return
        u = rng.random((n, 5))
        lwh = np.maximum(_CAR_LWH + _CAR_LWH_SD * rng.standard_normal((n, 3)), 0.5)
        extra = rng.geometric(1.0 / (max(cfg.ghost_lifetime - cfg.ghost_min_lifetime, 0) + 1), n)
        xy = _place_in_view(u[:, :2], self.sensor, cfg.false_min_range) @ pose[:2, :2].T \
            + pose[:2, 3]
        keep = np.ones(n, bool)
        if truth_xy_world.shape[0]:
            d2 = ((xy[:, None] - truth_xy_world[None]) ** 2).sum(axis=2)
            keep = d2.min(axis=1) >= cfg.ghost_min_gap ** 2
        speed, head = cfg.ghost_speed_max * u[:, 2], 2 * np.pi * u[:, 3]
        lo, hi = cfg.ghost_score_band
        new = np.column_stack([
            xy, pose[2, 3] - SENSOR_HEIGHT + lwh[:, 2] / 2,
            speed * np.cos(head), speed * np.sin(head), lwh, head,
            lo + (hi - lo) * u[:, 4], cfg.ghost_min_lifetime + extra - 1])[keep]
        self.state = np.vstack([self.state, new])
        self.ids = np.concatenate([self.ids, self.next_id + np.arange(new.shape[0])])
        self.next_id += new.shape[0]

    def __call__(self, t: float, pose: np.ndarray, truth_xy_world: np.ndarray) -> Boxes:
        cfg = self.cfg
        dt = 0.0 if self.t_last is None else t - self.t_last
        self.t_last = t
        if self.state.shape[0]:
            live = self.state[:, 10] > 0
            self.state, self.ids = self.state[live], self.ids[live]
            self.state[:, 0:2] += dt * self.state[:, 3:5]   # slow drift of the ghost's place
        n_old = self.state.shape[0]
        self._births(pose, truth_xy_world)
        s = self.state
        m = s.shape[0]
        if m == 0:
            return _EMPTY
        shown = self.rng.random(m) < cfg.ghost_appear_prob
        n = self.rng.standard_normal((m, 3))  # score wobble, x/y jitter
        s[:, 10] -= 1
        shown[n_old:] = True                                # a new ghost is always reported
        sx, sy = sigma0(self.profile, cfg)
        lo, hi = cfg.ghost_score_band
        f, k = _ghost_boxes(
            s,
            np.ascontiguousarray(pose),
            n,
            shown,
            self.sensor.range_max,
            self._half_fov,
            self._fov_centre,
            sx * cfg.sigma_scale,
            sy * cfg.sigma_scale,
            cfg.sigma_range_k,
            lo,
            hi,
            self._true_q,
            _LEVELS,
        )
        return Boxes.false(f, ORIGIN_GHOST, self.ids[k])


@numba.njit(cache=True)
def _ghost_boxes(s, pose, n, shown, range_max, half_fov, fov_centre, sx, sy, k, lo, hi, true_q,
                 levels):
    """Sensor-frame boxes of the ghosts reported this frame (shown and in view), with the
    detector's position jitter and a wobbling score level; returns (f (M,8), ghost rows)."""
    ego_yaw = math.atan2(pose[1, 0], pose[0, 0])
    m = s.shape[0]
    f = np.empty((m, 8))
    rows = np.empty(m, np.int64)
    c = 0
    for g in range(m):
        d0, d1, d2 = s[g, 0] - pose[0, 3], s[g, 1] - pose[1, 3], s[g, 2] - pose[2, 3]
        x = pose[0, 0] * d0 + pose[1, 0] * d1 + pose[2, 0] * d2   # Rᵀ (p − t)
        y = pose[0, 1] * d0 + pose[1, 1] * d1 + pose[2, 1] * d2
        z = pose[0, 2] * d0 + pose[1, 2] * d1 + pose[2, 2] * d2
        r = math.hypot(x, y)
        off = (math.atan2(y, x) - fov_centre + math.pi) % (2.0 * math.pi) - math.pi
        if not shown[g] or r > range_max or abs(off) > half_fov:
            continue
        grow = 1.0 + k * r
        f[c, X], f[c, Y], f[c, Z] = x + n[g, 1] * sx * grow, y + n[g, 2] * sy * grow, z
        f[c, L], f[c, W], f[c, H] = s[g, 5], s[g, 6], s[g, 7]
        f[c, YAW] = (s[g, 8] - ego_yaw + math.pi) % (2.0 * math.pi) - math.pi
        level = min(max(s[g, 9] + 0.05 * n[g, 0], lo), hi)
        f[c, SCORE] = np.interp(level, levels, true_q)
        rows[c] = g
        c += 1
    return f[:c], rows[:c]
