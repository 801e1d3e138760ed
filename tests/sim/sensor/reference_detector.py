"""The fitted detector's numpy code as it was before its per-object loops went into compiled
kernels (sim/sensor/kernels.py), kept here as the reference the kernels must equal bit for bit
(tests/sim/sensor/test_sensor_kernels.py). Tests only: the product never imports it."""
from __future__ import annotations

import math

import numpy as np
from scipy.special import expit, ndtr, ndtri

from sim.base.frames import ORIGIN_DUPLICATE, ORIGIN_GHOST, ORIGIN_TRUE
from sim.base.geometry import wrap_angle
from sim.sensor.boxes import GHOST_ID, ORIGIN, SCORE, TRUTH_ID, YAW, Boxes, L, X, Y, Z
from sim.sensor.config import NoiseConfig, SensorConfig
from sim.sensor.detector import (
    FittedClutter,
    _arrays,
    _bin,
    _fov_scale,
    _place_arrays,
    _range_bearing,
    xy_sigma,
)
from sim.sensor.fitted import ERROR_CHANNELS, FittedProfile, volatile_cdf
from sim.sensor.model import join_numpy
from sim.sensor.tables import quantile


class Latents:
    """sim.sensor.detector.Latents, numpy only."""

    def __init__(self, persistence, corr=None):
        self.k = len(persistence)
        self.w = np.array([p.weight_slow for p in persistence])
        self.rho = np.array([[p.rho_slow for p in persistence], [p.rho_fast for p in persistence]])
        self.chol = None if corr is None else np.linalg.cholesky(np.asarray(corr, np.float64))
        self.ids = np.zeros(0, np.int64)
        self.state = np.zeros((0, 2, self.k))
        self.last = np.zeros(0, np.int64)

    def step(self, ids: np.ndarray, frame: int, eps: np.ndarray) -> np.ndarray:
        ids = np.asarray(ids, np.int64)
        n, k = ids.size, self.k
        eps = eps.reshape(n, 2, k)
        if self.chol is not None:
            eps = eps @ self.chol.T
        new = eps.copy()
        keep = np.ones(self.ids.size, bool)
        if self.ids.size and n:
            i = np.minimum(np.searchsorted(self.ids, ids), self.ids.size - 1)
            known = self.ids[i] == ids
            g = np.maximum(frame - self.last[i[known]], 1)[:, None, None]
            # The one change from the pre-kernel code: pow element by element. numpy's power
            # squares (x*x) when the exponent is one value broadcast (here: one known id) and
            # it is 2, instead of calling pow, so the old code gave rho*rho (<= 1 ulp off
            # pow(rho, 2)) when one known id came back after a gap of 2 frames; the kernel
            # computes pow(rho, g) always (no committed output was affected: .ci/same-outputs).
            r = np.vectorize(math.pow, otypes=[float])(self.rho[None], g)
            new[known] = r * self.state[i[known]] + np.sqrt(1.0 - r * r) * eps[known]
            keep[i[known]] = False
        self.ids = np.concatenate([self.ids[keep], ids])
        self.state = np.concatenate([self.state[keep], new])
        self.last = np.concatenate([self.last[keep], np.full(n, frame, np.int64)])
        order = np.argsort(self.ids, kind="stable")
        self.ids, self.state, self.last = self.ids[order], self.state[order], self.last[order]
        return np.sqrt(self.w) * new[:, 0] + np.sqrt(1.0 - self.w) * new[:, 1]


def _cells(ri: np.ndarray, vi: np.ndarray, n_v: int):
    cell = ri * n_v + vi
    if cell.size and (cell == cell[0]).all():
        return [(int(ri[0]), int(vi[0]), slice(None))]
    return [(int(c) // n_v, int(c) % n_v, np.flatnonzero(cell == c)) for c in np.unique(cell)]


def true_scores(prof, r, vis, level) -> np.ndarray:
    a = _arrays(prof)
    out = np.empty(len(level))
    for i, j, rows in _cells(_bin(a.ts_range, r), _bin(a.ts_visible, vis), a.ts_visible.size):
        out[rows] = quantile(a.ts_q[i, j], level[rows])
    return out


def loc_errors(prof, level, vis, u) -> np.ndarray:
    """The (n, 7) table errors of the old jitter's cell loop."""
    a = _arrays(prof)
    n = u.shape[0]
    err = np.empty((n, 7))
    for i, j, rows in _cells(_bin(a.loc_level, level), _bin(a.loc_visible, vis),
                             a.loc_visible.size):
        tables, ur = a.loc_q[i, j], u[rows]
        for k in range(len(ERROR_CHANNELS)):
            err[rows, k] = quantile(tables[k], ur[:, k])
    return err


def jitter(self, f, r, vis, level, ids, frame):
    """FittedDetector.jitter as it was."""
    cfg, loc, n = self.noise, self.profile.localisation, f.shape[0]
    rng = self.rng["jitter"]
    e = self.jitter_latent.step(ids, frame, rng.standard_normal((n, 14)))
    flip = rng.random(n) < (loc.yaw_flip_prob if cfg.yaw_flip_prob is None
                            else cfg.yaw_flip_prob)
    if loc.volatility > 0:
        v = self.vol_latent.step(ids, frame, self.rng["volatility"].standard_normal((n, 2)))
        u = volatile_cdf(np.exp(loc.volatility * v[:, :1]) * e[:, :7], loc.volatility)
    else:
        u = ndtr(e[:, :7])
    err = loc_errors(self.profile, level, vis, u)
    side = np.where(f[:, Y] >= 0, 1.0, -1.0)
    err *= loc.scale_at(r)[:, None]
    err[:, 1] *= side
    err[:, 6] *= side
    out = f.copy()
    sig = self.xy_sigma(r)
    out[:, X] += sig[:, 0] * err[:, 0]
    out[:, Y] += sig[:, 1] * err[:, 1]
    out[:, Z] += err[:, 2] if cfg.sigma_z is None else cfg.sigma_z * e[:, 2]
    for j in range(3):
        rel = err[:, 3 + j] if cfg.size_sigma_rel is None else cfg.size_sigma_rel * e[:, 3 + j]
        out[:, L + j] = np.maximum(f[:, L + j] * (1.0 + rel), 0.1)
    dyaw = err[:, 6] if cfg.yaw_sigma is None else cfg.yaw_sigma * e[:, 6]
    out[:, YAW] = wrap_angle(f[:, YAW] + dyaw + np.where(flip, math.pi, 0.0))
    return out


def call(self, truth, xyz, lwh, yaw, r, vis, in_fov) -> list[Boxes]:
    """FittedDetector.__call__ as it was: a numpy call (or a kernel) per stage and step."""
    cfg, prof, n = self.noise, self.profile, xyz.shape[0]
    ids, frame = np.asarray(truth.ids, np.int64), int(truth.frame)
    # 2. detect
    p = detection_probability(prof, self.sensor, r, vis, in_fov, xyz, truth.kind) \
        * (1.0 - cfg.miss_rate)
    eps_w = self.rng["detect"].standard_normal((n, 2))
    w = self.det_latent.step(ids, frame, eps_w)[:, 0]
    hit = ndtr(w) < p
    # 3. score (its latent's innovations coupled to the detection latent's: a car near a
    # miss scores low; c = 0 leaves the draws as they were)
    eps_z = self.rng["score"].standard_normal((n, 2))
    c = prof.detection.score_coupling
    if c:
        eps_z = -c * eps_w + math.sqrt(1.0 - c * c) * eps_z
    z = self.score_latent.step(ids, frame, eps_z)[:, 0]
    lam = prof.detection.score_from_margin
    if lam:     # the score from the detection margin: uniform given detected
        u = np.clip(1.0 - ndtr(w) / np.maximum(p, 1e-12), 1e-9, 1.0 - 1e-9)
        z = math.sqrt(lam) * ndtri(u) + math.sqrt(1.0 - lam) * z
    level = ndtr(z + self.score_shift(r, vis))
    f = np.empty((n, 8))
    f[:, X:L], f[:, L:YAW], f[:, YAW] = xyz, lwh, yaw
    f[:, SCORE] = true_scores(prof, r, vis, level)
    # 4. jitter
    f = self.jitter(f, r, vis, level, ids, frame)
    k = np.flatnonzero(hit)
    idc = np.empty((k.size, 3), np.int64)
    idc[:, TRUTH_ID], idc[:, ORIGIN], idc[:, GHOST_ID] = ids[k], ORIGIN_TRUE, -1
    true = Boxes(f[k], idc)
    # 5.-7.
    dup = self.duplicates(true)
    pose = np.asarray(truth.ego_pose, np.float64)
    ghosts = self.ghosts(frame, float(truth.t), pose,
                         np.asarray(truth.xyz, np.float64)[:, :2])
    return [true, dup, ghosts, self.clutter()]


def ghost_scores(score_tables: list, cls: np.ndarray, lv: np.ndarray) -> np.ndarray:
    """The old per-class loop of FittedGhosts.__call__'s scores."""
    out = np.empty(lv.size)
    for c, scores in enumerate(score_tables):
        m = cls == c
        out[m] = quantile(scores, lv[m])
    return out


def detection_probability(prof: FittedProfile, sensor: SensorConfig, r, vis, in_fov, xyz,
                          kind) -> np.ndarray:
    """sim.sensor.detector.detection_probability as it was."""
    d, a = prof.detection, _arrays(prof)
    ri = _bin(a.det_range, r)
    p = a.p[ri, _bin(a.det_visible, vis)]
    hidden = (vis <= 0) & (in_fov > 0) & (r <= sensor.range_max)
    p = np.where(vis > 0, p, np.where(hidden & sensor.detect_hidden, a.p_hidden[ri], 0.0))
    p = p * expit((d.crop_x_m - np.abs(xyz[:, 0])) / d.crop_scale_m) \
        * (np.abs(xyz[:, 1]) <= d.crop_y_m)
    return p * a.kinds[np.asarray(kind, np.int64)]


def duplicates(self, det: Boxes) -> Boxes:
    """FittedDetector.duplicates as it was."""
    cfg, dp, m = self.noise, self.profile.duplicates, det.f.shape[0]
    rng = self.rng["duplicate"]
    u = rng.random((m, 2))
    n = rng.standard_normal((m, 3))
    prob = dp.prob if cfg.duplicate_prob is None else cfg.duplicate_prob
    k = np.flatnonzero(u[:, 0] < prob)
    f = det.f[k]
    off = dp.offset_sigma_m if cfg.duplicate_offset is None else cfg.duplicate_offset
    f[:, X:Z] += off * n[k, :2]
    f[:, YAW] = wrap_angle(f[:, YAW] + 0.1 * n[k, 2])
    f[:, SCORE] = quantile(dp.scores, u[k, 1])
    i = det.i[k]
    i[:, ORIGIN] = ORIGIN_DUPLICATE
    return Boxes(f, i)


class _ClassPlaces:
    """(sim.sensor.detector._ClassPlaces with its numpy `place`.)
    `place` for boxes of several classes at once, each with its class's Place: the first
    draw of every box in one pass (the arithmetic of `_range_bearing`, element by element),
    then each class's redraws in class order from the generator, as one `place` call per
    class draws them."""

    def __init__(self, places: list):
        self.places = places
        arrs = [_place_arrays(pl) for pl in places]
        # each class's rc, redges (and its range_p, padded to their length) at one offset
        self.r_off = np.cumsum([0] + [a.rc.size for a in arrs])[:-1]
        self.rc = np.concatenate([a.rc for a in arrs])
        self.redges = np.concatenate([a.redges for a in arrs])
        self.range_p = np.concatenate([np.append(a.range_p, 0.0) for a in arrs])
        self.n_range = np.array([a.range_p.size for a in arrs])
        self.rc_last = np.array([a.rc[-1] for a in arrs])
        self.b_off = np.cumsum([0] + [a.bc.size for a in arrs])[:-1]
        self.bc = np.concatenate([a.bc for a in arrs])
        self.bearing_p = np.concatenate([np.append(a.bearing_p, 0.0) for a in arrs])
        self.n_bearing = np.array([a.bearing_p.size for a in arrs])
        self.bc_last = np.array([a.bc[-1] for a in arrs])
        self.size_mean = np.array([a.size_mean for a in arrs]).reshape(-1, 3)
        self.size_sd = np.array([a.size_sd for a in arrs]).reshape(-1, 3)
        self.z_mean = np.array([pl.z_mean_m for pl in places], np.float64)
        self.z_sd = np.array([pl.z_sd_m for pl in places], np.float64)
        self.arrs = arrs

    def place(self, u: np.ndarray, cls: np.ndarray, sensor: SensorConfig, r_min: float,
              crop, rng) -> tuple:
        """(xy, z, lwh, keep) as `place(u[cls == c], places[c], ...)` gives them for each
        class c present, in class order (the generator's draws in that order too)."""
        n = u.shape[0]
        present = [(c, np.flatnonzero(cls == c)) for c in range(len(self.places))]
        present = [(c, rows) for c, rows in present if rows.size]
        x = u[:, 0] * self.rc_last[cls]
        y = u[:, 1] * self.bc_last[cls]
        rb = np.empty(n, np.int64)
        bb = np.empty(n, np.int64)
        for c, rows in present:
            a = self.arrs[c]
            rb[rows] = np.searchsorted(a.rc, x[rows], side="right")
            bb[rows] = np.searchsorted(a.bc, y[rows], side="right")
        rb = np.minimum(np.maximum(rb - 1, 0), self.n_range[cls] - 1) + self.r_off[cls]
        frac = (x - self.rc[rb]) / np.maximum(self.range_p[rb], 1e-12)
        lo = self.redges[rb]
        r = lo + np.minimum(np.maximum(frac, 0), 1) * (self.redges[rb + 1] - lo)
        nb = self.n_bearing[cls]
        bi = np.minimum(np.maximum(bb - 1, 0), nb - 1)
        bfrac = (y - self.bc[bi + self.b_off[cls]]) / np.maximum(
            self.bearing_p[bi + self.b_off[cls]], 1e-12)
        share = (bi + np.minimum(np.maximum(bfrac, 0), 1)) / nb
        fov = math.radians(sensor.fov_deg)
        th = math.radians(sensor.fov_centre_deg) - fov / 2 + share * fov
        xy = np.empty((n, 2))
        xy[:, 0] = r * np.cos(th)
        xy[:, 1] = r * np.sin(th)

        def inside(p):
            return (np.abs(p[:, 0]) <= crop.crop_x_m) & (np.abs(p[:, 1]) <= crop.crop_y_m)

        for c, rows in present:            # the redraws, class by class (see `place`)
            out = rows[~inside(xy[rows])]
            for _ in range(20):
                if out.size == 0:
                    break
                xy[out] = again = _range_bearing(rng.random((out.size, 2)), self.places[c],
                                                 sensor)
                out = out[~inside(again)]
        g = ndtri(np.minimum(np.maximum(u[:, 2:6], 1e-12), 1 - 1e-12))
        lwh = np.maximum(self.size_mean[cls] + self.size_sd[cls] * g[:, :3], 0.3)
        z = self.z_mean[cls] + self.z_sd[cls] * g[:, 3]
        rr = np.hypot(xy[:, 0], xy[:, 1])
        keep = (rr <= sensor.range_max) & (rr >= r_min) & inside(xy)
        return xy, z, lwh, keep


class FittedGhosts:
    """(sim.sensor.detector.FittedGhosts in numpy.)
    Ghost runs: born in view (from the fitted place histograms), static or slowly moving in
    the world, a length from the fitted histogram, first and last frames shown, inner ones
    with the appear probability (at most max_gap missing in a row), an AR(1) score level."""

    def __init__(self, sensor, cfg: NoiseConfig, prof: FittedProfile, rng):
        self.sensor, self.cfg, self.prof, self.rng = sensor, cfg, prof, rng
        fb = prof.false_boxes
        self.rate = fb.ghost_births_per_frame * _fov_scale(sensor, prof) \
            if cfg.ghost_birth_rate is None else cfg.ghost_birth_rate
        self.appear = np.array([c.appear_prob if cfg.ghost_appear_prob is None
                                else cfg.ghost_appear_prob for c in fb.ghost_classes])
        self.pers = fb.ghost_persistence
        # state: x, y, z (world), vx, vy, l, w, h, yaw (world), z_score, frames left, misses,
        # length class, slow and fast parts of the score level
        self.state = np.zeros((0, 15))
        self.ids = np.zeros(0, np.int64)
        self.next_id = 0
        self.t_last = None
        self._births = np.zeros(0, np.int64)
        self._half = math.radians(sensor.fov_deg) / 2
        self._centre = math.radians(sensor.fov_centre_deg)
        # the classes' tables as arrays, once (the same numbers as their tuples)
        self._share = np.cumsum([c.share for c in fb.ghost_classes])
        self._lengths = [np.cumsum(gc.lengths) for gc in fb.ghost_classes]
        self._scores = [np.asarray(gc.scores, np.float64) for gc in fb.ghost_classes]
        self._places = _ClassPlaces([gc.place for gc in fb.ghost_classes])

    def _length(self, u: np.ndarray, cls: np.ndarray) -> np.ndarray:
        cfg, fb = self.cfg, self.prof.false_boxes
        if cfg.ghost_lifetime is not None:   # the knob: min + geometric with this mean
            lo = 2 if cfg.ghost_min_lifetime is None else cfg.ghost_min_lifetime
            extra = np.floor(np.log1p(-u[:, 0]) / math.log1p(
                -1.0 / (max(cfg.ghost_lifetime - lo, 0) + 1)))
            return (lo + np.maximum(extra, 0)).astype(np.int64)
        length = np.zeros(u.shape[0], np.int64)
        for ci, gc in enumerate(fb.ghost_classes):
            m = cls == ci
            if not m.any():             # (no ghost of this class: nothing to draw or set)
                continue
            c = self._lengths[ci]
            k = np.minimum(np.searchsorted(c, u[m, 0] * c[-1], side="right"), len(c) - 1)
            ln = 2 + k
            tail = k == len(c) - 1
            mean_extra = gc.tail_mean - (len(c) + 1)
            if tail.any() and mean_extra > 0:
                q = 1.0 / (mean_extra + 1.0)      # geometric on 0, 1, ... with that mean
                ln[tail] += np.floor(np.log1p(-u[m][tail, 1]) / math.log1p(-q)).astype(np.int64)
            length[m] = ln
        return length

    def _born(self, pose, truth_xy):
        cfg, rng = self.cfg, self.rng
        if self._births.size == 0:
            self._births = rng.poisson(self.rate, FittedClutter.BLOCK)
        n = int(self._births[0])
        self._births = self._births[1:]
        if n == 0:
            return
        u = rng.random((n, 12))
        classes = self.prof.false_boxes.ghost_classes
        share = self._share
        cls = np.minimum(np.searchsorted(share, u[:, 9] * share[-1], side="right"),
                         len(classes) - 1)
        xy_s, z_s, lwh, keep = self._places.place(u[:, :8], cls, self.sensor, cfg.false_min_range,
                                                  self.prof.detection, rng)
        xy = xy_s @ pose[:2, :2].T + pose[:2, 3]
        if truth_xy.shape[0]:
            d2 = ((xy[:, None] - truth_xy[None]) ** 2).sum(axis=2)
            keep &= d2.min(axis=1) >= cfg.ghost_min_gap ** 2
        speed, head = cfg.ghost_speed_max * u[:, 8], 2 * np.pi * ((u[:, 8] * 7919.0) % 1.0)
        length = self._length(u[:, 10:12], cls)
        slow, fast = ndtri(np.minimum(np.maximum(u[:, 6:8], 1e-9), 1 - 1e-9)).T
        w = self.pers.weight_slow
        new = np.column_stack([xy, pose[2, 3] + z_s, speed * np.cos(head), speed * np.sin(head),
                               lwh, head, math.sqrt(w) * slow + math.sqrt(1 - w) * fast, length,
                               np.zeros(n), cls, slow, fast])[keep]
        self.state = np.vstack([self.state, new])
        self.ids = np.concatenate([self.ids, self.next_id + np.arange(new.shape[0])])
        self.next_id += new.shape[0]

    def __call__(self, frame: int, t: float, pose: np.ndarray, truth_xy: np.ndarray) -> Boxes:
        cfg, fb = self.cfg, self.prof.false_boxes
        dt = 0.0 if self.t_last is None else t - self.t_last
        self.t_last = t
        if self.state.shape[0]:
            live = self.state[:, 10] > 0
            self.state, self.ids = self.state[live], self.ids[live]
            self.state[:, 0:2] += dt * self.state[:, 3:5]
        n_old = self.state.shape[0]
        self._born(pose, truth_xy)
        s, m = self.state, self.state.shape[0]
        if m == 0:
            return Boxes.false(np.zeros((0, 8)), ORIGIN_GHOST, np.zeros(0, np.int64))
        u = self.rng.random(m)
        g = self.rng.standard_normal((m, 4))
        first = np.arange(m) >= n_old
        last = s[:, 10] <= 1
        if n_old:   # the score level moves on: each part p = ρ p + sqrt(1 − ρ²) ε
            p = self.pers
            for col, rho, k in ((13, p.rho_slow, 0), (14, p.rho_fast, 3)):
                s[:n_old, col] = rho * s[:n_old, col] + math.sqrt(1 - rho ** 2) * g[:n_old, k]
            s[:n_old, 9] = math.sqrt(p.weight_slow) * s[:n_old, 13] + \
                math.sqrt(1 - p.weight_slow) * s[:n_old, 14]
        shown = first | last | (u < self.appear[s[:, 12].astype(np.int64)]) | \
            (s[:, 11] >= fb.max_gap)
        s[:, 11] = np.where(shown, 0, s[:, 11] + 1)
        s[:, 10] -= 1
        # world -> sensor, in view only
        d = s[:, 0:3] - pose[:3, 3]
        loc = d @ pose[:3, :3]
        r = np.hypot(loc[:, 0], loc[:, 1])
        off = wrap_angle(np.arctan2(loc[:, 1], loc[:, 0]) - self._centre)
        k = np.flatnonzero(shown & (r <= self.sensor.range_max) & (np.abs(off) <= self._half))
        sig = xy_sigma(self.prof, cfg, r[k])
        f = np.empty((k.size, 8))
        f[:, X] = loc[k, 0] + sig[:, 0] * g[k, 1]
        f[:, Y] = loc[k, 1] + sig[:, 1] * g[k, 2]
        f[:, Z] = loc[k, 2]
        f[:, L:YAW] = s[k, 5:8]
        f[:, YAW] = wrap_angle(s[k, 8] - math.atan2(pose[1, 0], pose[0, 0]))
        lo, hi = (0.0, 1.0) if cfg.ghost_score_band is None else cfg.ghost_score_band
        lv = lo + (hi - lo) * ndtr(s[k, 9])
        cls = s[k, 12]
        for c, scores in enumerate(self._scores):
            m = cls == c
            f[m, SCORE] = quantile(scores, lv[m])
        return Boxes.false(f, ORIGIN_GHOST, self.ids[k])


__all__ = ["Latents", "detection_probability", "duplicates", "true_scores", "loc_errors",
           "jitter", "ghost_scores", "FittedGhosts"]


# sim.sensor.model._frame as it was, the join in numpy: its numpy path, kept in the product
frame = join_numpy
