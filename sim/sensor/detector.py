"""The simulated detector of a fitted profile (sim/sensor/fitted.py): truth geometry in,
detections out, each stage with its own generator (SensorModel hands them over).

Per frame, for the truth boxes in the LiDAR frame (range r, visible fraction v, x, y, kind):

  detect     p = P[range bin, visible bin] (the hidden column where v = 0, only when the
             sensor detects hidden boxes) · σ((crop_x − |x|) / crop_scale) · [|y| ≤ crop_y]
             · kind factor · (1 − miss_rate); detected when Φ(w) < p, w a per-object latent
             normal that persists (a vehicle missed now is likely missed next)
  score      Q_true(Φ(z + β_r (r − r_ref) + β_v (v − 1))), z a per-object persistent latent
  jitter     x, y += sqrt(a + b r²)·(1 + k r)·Q_x(Φ(e_x)), Q_x the fitted, heavy-tailed
             quantile table of the standardised error of the box's class (how low its score
             level is, how visible it is: low-score boxes are the badly placed ones); z, l, w, h
             (relative), yaw likewise; the seven latents e are per-object, persistent and
             correlated (a Gaussian copula); heading flips
  duplicate  a second box near a detected vehicle, scores from their own table
  ghosts     runs of false boxes: births, a length from the fitted histogram, inner frames
             shown with the appear probability (never more than max_gap missing in a row), a
             per-run AR(1) score level, static or slowly moving in the world
  clutter    single false boxes, placed and scored from their own histograms and table

Every stage draws its numbers for every truth vehicle (or every false box) whatever the
others do, so changing one knob leaves the other stages' draws alone. A per-object latent
follows a vehicle by its truth id across frames (`Latents`).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.special import expit, ndtr, ndtri

from sim.base.frames import (
    KIND_CODE,
    N_VEHICLE_KINDS,
    ORIGIN_CLUTTER,
    ORIGIN_DUPLICATE,
    ORIGIN_GHOST,
    ORIGIN_TRUE,
)
from sim.sensor.boxes import SCORE, YAW, Boxes, L, X, Z
from sim.sensor.config import NoiseConfig, SensorConfig
from sim.sensor.fitted import ERROR_CHANNELS, FittedProfile, Place, volatile_cdf
from sim.sensor.kernels import (
    cell_quantiles,
    class_quantiles,
    detection_finish,
    detection_table,
    generator_words,
    ghost_age,
    ghost_birth_draws,
    ghost_births,
    ghost_boxes,
    ghost_lengths,
    ghost_step,
    latents_step,
    true_frame_boxes,
    true_frame_draws,
)
from sim.sensor.tables import _LEV, quantile


class Latents:
    """Per-object latent standard normals, K channels kept by id across frames: each the sum
    of a slow and a fast AR(1) (sim.sensor.fitted.Persistence), the channels' innovations
    correlated by `corr` (K × K; the stationary correlation of two channels is `corr` exactly
    when they persist alike). A new object draws from the stationary distribution; after a gap
    of g frames each AR(1) moves on by ρ^g."""

    def __init__(self, persistence, corr=None):
        self.k = len(persistence)
        self.w = np.array([p.weight_slow for p in persistence], np.float64)
        self.rho = np.array([[p.rho_slow for p in persistence], [p.rho_fast for p in persistence]],
                            np.float64)
        self.chol = None if corr is None else np.linalg.cholesky(np.asarray(corr, np.float64))
        self.ids = np.zeros(0, np.int64)
        self.state = np.zeros((0, 2, self.k))
        self.last = np.zeros(0, np.int64)

    def step(self, ids: np.ndarray, frame: int, eps: np.ndarray) -> np.ndarray:
        """(N,K) latents of `ids` at `frame` from fresh standard normals eps (N, 2K): a known
        id's s_t = ρ^g s_{t−g} + sqrt(1 − ρ^{2g}) ε (g frames since it was last seen) for the
        slow and the fast part, a new one's ε; w = sqrt(weight)·slow + sqrt(1 − weight)·fast
        (sim.sensor.kernels.latents_step)."""
        ids = np.asarray(ids, np.int64)
        eps = eps.reshape(ids.size, 2, self.k)
        if self.chol is not None:
            eps = eps @ self.chol.T
        out, self.ids, self.state, self.last = latents_step(
            self.ids, self.state, self.last, ids, int(frame), np.ascontiguousarray(eps),
            self.w, self.rho)
        return out


def _bin(edges: np.ndarray, x) -> np.ndarray:
    """Index of the bin of lower `edges` each x falls in (below the first: 0; the last is
    open)."""
    return np.minimum(np.maximum(np.searchsorted(edges, x, side="right") - 1, 0),
                      edges.size - 1)


class _Arrays:
    """A fitted profile's tables as the arrays the detector reads every frame (the profile
    holds tuples; converting them once is the same numbers)."""

    def __init__(self, prof: FittedProfile):
        d, ts, loc = prof.detection, prof.true_scores, prof.localisation
        self.det_range = np.asarray(d.range_edges_m, np.float64)
        self.det_visible = np.asarray(d.visible_edges, np.float64)
        self.p = np.asarray(d.p, np.float64)
        self.p_hidden = np.asarray(d.p_hidden, np.float64)
        self.kinds = kind_factors(prof)
        self.dup_scores = np.asarray(prof.duplicates.scores, np.float64)
        self.ts_range = np.asarray(ts.range_edges_m, np.float64)
        self.ts_visible = np.asarray(ts.visible_edges, np.float64)
        self.ts_q = np.asarray(ts.quantiles, np.float64)           # (R, V, levels)
        self.ts_q4 = np.ascontiguousarray(self.ts_q[:, :, None, :])  # (R, V, 1, levels)
        self.loc_level = np.asarray(loc.level_edges, np.float64)
        self.loc_visible = np.asarray(loc.visible_edges, np.float64)
        # (S, V, channel, levels)
        self.loc_q = np.stack([np.asarray(loc.tables[ch], np.float64) for ch in ERROR_CHANNELS],
                              axis=2)


_ARRAYS: dict = {}


def _built_once(table: dict, obj, build, limit: int):
    """build(obj), kept in table by id(obj) beside obj itself (so the id stays its own) and
    built again only for another object; the table is emptied past `limit` entries."""
    hit = table.get(id(obj))
    if hit is None or hit[0] is not obj:
        if len(table) > limit:
            table.clear()
        hit = table[id(obj)] = (obj, build(obj))
    return hit[1]


def _arrays(prof: FittedProfile) -> _Arrays:
    return _built_once(_ARRAYS, prof, _Arrays, 64)


def detection_probability(prof: FittedProfile, sensor: SensorConfig, r, vis, in_fov, xyz,
                          kind) -> np.ndarray:
    """(N,) P(detected) of truth boxes (sensor frame) under a fitted profile."""
    d, a = prof.detection, _arrays(prof)
    xyz = np.asarray(xyz, np.float64)
    p, arg = detection_table(a.p, a.p_hidden, a.det_range, a.det_visible,
                             np.asarray(r, np.float64), np.asarray(vis, np.float64),
                             np.asarray(in_fov), float(sensor.range_max),
                             bool(sensor.detect_hidden), xyz[:, 0], float(d.crop_x_m),
                             float(d.crop_scale_m))
    return detection_finish(p, expit(arg), xyz[:, 1], float(d.crop_y_m), a.kinds,
                            np.asarray(kind, np.int64))


def true_scores(prof: FittedProfile, r, vis, level) -> np.ndarray:
    """Native scores at probability levels `level` from each box's (range bin, visible class)
    quantile table."""
    a = _arrays(prof)
    level = np.asarray(level, np.float64)
    return cell_quantiles(a.ts_q4, _LEV, a.ts_range, np.asarray(r, np.float64), a.ts_visible,
                          np.asarray(vis, np.float64), level.reshape(-1, 1))[:, 0]


def kind_factors(prof: FittedProfile) -> np.ndarray:
    """Detection factor per kind code: car, parked, motorcycle 1; van, truck, bus fitted;
    the kinds that only occlude 0."""
    f = np.zeros(max(KIND_CODE.values()) + 1)
    f[:N_VEHICLE_KINDS] = 1.0
    for k, v in prof.detection.kinds.items():
        f[KIND_CODE[k]] = v
    return f


class FittedDetector:
    """Stages 2-7 of SensorModel.observe for a fitted profile."""

    def __init__(self, sensor: SensorConfig, noise: NoiseConfig, profile: FittedProfile, rngs):
        self.sensor, self.noise, self.profile = sensor, noise, profile
        self.rng = rngs
        loc = profile.localisation
        self.det_latent = Latents([profile.detection.persistence])
        self.score_latent = Latents([profile.true_scores.persistence])
        self.jitter_latent = Latents([loc.persistence_xy] * 2 + [loc.persistence_z]
                                     + [loc.persistence_size] * 3 + [loc.persistence_yaw],
                                     loc.correlation)
        self.vol_latent = Latents([loc.persistence_volatility])
        self.ghosts = FittedGhosts(sensor, noise, profile, rngs["ghost"])
        self.clutter = FittedClutter(sensor, noise, profile, rngs["clutter"])
        self._words = self._draw_words()
        self._const = _Constants(sensor, noise, profile)

    def _draw_words(self) -> tuple:
        """The generators' addresses the kernels draw from (self.rng keeps them alive)."""
        return tuple(generator_words(self.rng[k]) for k in
                     ("detect", "score", "jitter", "volatility", "duplicate"))

    def __getstate__(self):         # a copy or a pickle draws from its own generators
        return {k: v for k, v in self.__dict__.items() if k != "_words"}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._words = self._draw_words()

    def __call__(self, truth, xyz, lwh, yaw, r, vis, in_fov) -> list[Boxes]:
        """The frame's boxes of each stage: true, duplicates, ghosts, clutter. Two kernels
        (sim.sensor.kernels.true_frame_draws, true_frame_boxes) do the per-object work and
        the draws of stages 2-5, in the order the stages drew them one by one; scipy's ndtr,
        ndtri and the latents' correlation (a BLAS matmul) stay here between them."""
        prof, c = self.profile, self._const
        # C-contiguous, of the kernels' dtypes: one compiled signature whatever the source
        ids, frame = np.ascontiguousarray(truth.ids, np.int64), int(truth.frame)
        r, vis = np.ascontiguousarray(r, np.float64), np.ascontiguousarray(vis, np.float64)
        xyz = np.ascontiguousarray(xyz, np.float64)
        dl, sl = self.det_latent, self.score_latent
        (p, w, z, eps_j, u_j, eps_v, dl.ids, dl.state, dl.last, sl.ids, sl.state,
         sl.last) = true_frame_draws(
            *self._words[:4], c.volatile, ids, frame, c.a.p, c.a.p_hidden, c.a.det_range,
            c.a.det_visible, r, vis, np.ascontiguousarray(in_fov), c.range_max,
            c.detect_hidden, xyz[:, 0], xyz[:, 1], c.crop_x, c.crop_scale, c.crop_y, c.a.kinds,
            np.ascontiguousarray(truth.kind, np.int64), c.keep, dl.ids, dl.state, dl.last, dl.w,
            dl.rho, sl.ids, sl.state, sl.last, sl.w, sl.rho, c.coupling)
        # 2. detect: Φ(w) < p
        nw = ndtr(w)
        hit = nw < p
        # 3. score
        lam = prof.detection.score_from_margin
        if lam:     # the score from the detection margin: uniform given detected
            u = np.clip(1.0 - nw / np.maximum(p, 1e-12), 1e-9, 1.0 - 1e-9)
            z = math.sqrt(lam) * ndtri(u) + math.sqrt(1.0 - lam) * z
        level = ndtr(z + self.score_shift(r, vis))
        # 4. jitter: errors from the fitted quantile tables of each box's class (its score
        # level and visible fraction) at the levels Φ(e) of the per-object latents (x, y, z,
        # l, w, h, yaw), x and y times σ(r); a knob that is set replaces its tables by a
        # Gaussian of that σ (sigma_z, size_sigma_rel, yaw_sigma); a volatile profile's
        # per-object scale is shared by the seven latents (sim.sensor.kernels.jitter_apply)
        e = self.jitter_latent.step(ids, frame, eps_j)
        if c.volatile:
            v = self.vol_latent.step(ids, frame, eps_v)
            kappa = prof.localisation.volatility
            u = volatile_cdf(np.exp(kappa * v[:, :1]) * e[:, :7], kappa)
        else:
            u = ndtr(e[:, :7])
        a = c.a
        tf, ti, df, di = true_frame_boxes(
            xyz, np.ascontiguousarray(lwh, np.float64), np.ascontiguousarray(yaw, np.float64),
            r, vis, level, hit,
            ids, a.ts_q4, _LEV, a.ts_range, a.ts_visible, a.loc_q, a.loc_level, a.loc_visible,
            np.ascontiguousarray(u), e, u_j, *c.jitter, self._words[4], *c.dup,
            ORIGIN_TRUE, ORIGIN_DUPLICATE)
        # 6.-7.
        pose = np.asarray(truth.ego_pose, np.float64)
        ghosts = self.ghosts(frame, float(truth.t), pose,
                             np.asarray(truth.xyz, np.float64)[:, :2])
        return [Boxes(tf, ti), Boxes(df, di), ghosts, self.clutter()]

    def score_shift(self, r, vis):
        """Extra probit shift of the score level the knobs ask for (none by default):
        score_range_slope·(r − score_range_ref) + score_visibility_slope·(v − 1)."""
        cfg = self.noise
        shift = np.zeros_like(r)
        if cfg.score_range_slope is not None:
            shift += cfg.score_range_slope * (r - (cfg.score_range_ref or 0.0))
        if cfg.score_visibility_slope is not None:
            shift += cfg.score_visibility_slope * (vis - 1.0)
        return shift

    def xy_sigma(self, r) -> np.ndarray:
        """(N,2) σ of the position error at range r [m]."""
        return xy_sigma(self.profile, self.noise, r)


class _Constants:
    """A detector's numbers for its kernels, once: the knobs and the profile's, as the
    stages read them every frame."""

    def __init__(self, sensor: SensorConfig, cfg: NoiseConfig, prof: FittedProfile):
        d, loc, dp = prof.detection, prof.localisation, prof.duplicates
        self.a = _arrays(prof)
        self.volatile = bool(loc.volatility > 0)
        self.range_max, self.detect_hidden = float(sensor.range_max), bool(sensor.detect_hidden)
        self.crop_x, self.crop_scale = float(d.crop_x_m), float(d.crop_scale_m)
        self.crop_y, self.coupling = float(d.crop_y_m), float(d.score_coupling)
        self.keep = 1.0 - cfg.miss_rate
        flip = loc.yaw_flip_prob if cfg.yaw_flip_prob is None else cfg.yaw_flip_prob
        if loc.error_scale_by_range:      # Localisation.scale_at's bins, or its one factor
            edges = np.asarray(loc.error_scale_range_edges_m, np.float64)
            scales = np.asarray(loc.error_scale_by_range, np.float64)
        else:
            edges, scales = np.zeros(1), np.full(1, float(loc.error_scale))
        ax = loc.var_x_m2 if cfg.sigma_x is None else cfg.sigma_x ** 2
        ay = loc.var_y_m2 if cfg.sigma_y is None else cfg.sigma_y ** 2
        self.jitter = (float(flip), edges, scales, float(ax), float(loc.var_x_r2), float(ay),
                       float(loc.var_y_r2), float(cfg.sigma_scale), float(cfg.sigma_range_k),
                       _knob(cfg.sigma_z), _knob(cfg.size_sigma_rel), _knob(cfg.yaw_sigma))
        prob = dp.prob if cfg.duplicate_prob is None else cfg.duplicate_prob
        off = dp.offset_sigma_m if cfg.duplicate_offset is None else cfg.duplicate_offset
        self.dup = (float(prob), float(off), self.a.dup_scores)


def _knob(v) -> float:
    """A jitter knob for sim.sensor.kernels.jitter_apply: its σ, or -1 when it is not set."""
    return -1.0 if v is None else float(v)


def xy_sigma(prof: FittedProfile, cfg: NoiseConfig, r) -> np.ndarray:
    """(N,2) σ per LiDAR axis at range r: sqrt(a + b r²) (a from sigma_x / sigma_y when set),
    times sigma_scale·(1 + sigma_range_k·r)."""
    loc = prof.localisation
    r = np.asarray(r, dtype=np.float64)
    ax = loc.var_x_m2 if cfg.sigma_x is None else cfg.sigma_x ** 2
    ay = loc.var_y_m2 if cfg.sigma_y is None else cfg.sigma_y ** 2
    grow = cfg.sigma_scale * (1.0 + cfg.sigma_range_k * r)
    return np.column_stack([np.sqrt(ax + loc.var_x_r2 * r * r),
                            np.sqrt(ay + loc.var_y_r2 * r * r)]) * grow[:, None]


class _PlaceArrays:
    """A Place's histograms as the arrays `_range_bearing` reads (computed once per Place:
    the same numbers as from its tuples)."""

    def __init__(self, pl: Place):
        self.redges = np.asarray(pl.range_edges_m)
        self.rc = np.concatenate([[0.0], np.cumsum(pl.range_p)])
        self.range_p = np.asarray(pl.range_p)
        self.bc = np.concatenate([[0.0], np.cumsum(pl.bearing_p)])
        self.bearing_p = np.asarray(pl.bearing_p)
        self.size_mean = np.asarray(pl.size_mean_m)
        self.size_sd = np.asarray(pl.size_sd_m)


_PLACES: dict = {}


def _place_arrays(pl: Place) -> _PlaceArrays:
    return _built_once(_PLACES, pl, _PlaceArrays, 256)


def _range_bearing(u: np.ndarray, pl: Place, sensor: SensorConfig) -> np.ndarray:
    """(n,2) sensor-frame places from uniforms u (n,2): range bin and position in it, bearing
    bin and position in it over the sensor's field of view (0 = its right edge, 1 = left)."""
    a = _place_arrays(pl)
    rc, bc = a.rc, a.bc
    # (index and fraction clamps as np.clip's: the same numbers, without its call overhead)
    x = u[:, 0] * rc[-1]
    rb = np.minimum(np.maximum(np.searchsorted(rc, x, side="right") - 1, 0), a.range_p.size - 1)
    frac = (x - rc[rb]) / np.maximum(a.range_p[rb], 1e-12)
    lo = a.redges[rb]
    r = lo + np.minimum(np.maximum(frac, 0), 1) * (a.redges[rb + 1] - lo)
    nb = a.bearing_p.size
    y = u[:, 1] * bc[-1]
    bb = np.minimum(np.maximum(np.searchsorted(bc, y, side="right") - 1, 0), nb - 1)
    bfrac = (y - bc[bb]) / np.maximum(a.bearing_p[bb], 1e-12)
    share = (bb + np.minimum(np.maximum(bfrac, 0), 1)) / nb
    fov = math.radians(sensor.fov_deg)
    th = math.radians(sensor.fov_centre_deg) - fov / 2 + share * fov
    out = np.empty((u.shape[0], 2))
    out[:, 0] = r * np.cos(th)
    out[:, 1] = r * np.sin(th)
    return out


def place(u: np.ndarray, pl: Place, sensor: SensorConfig, r_min: float, crop=None,
          rng=None) -> tuple:
    """(xy (n,2) sensor frame, z (n,), lwh (n,3), keep (n,)) of false boxes from uniforms
    u (n,6+): place (`_range_bearing`), then size and height through Φ⁻¹. The detector's
    crop holds for its false boxes too: range and bearing are drawn apart from each other, so
    a place beyond the crop (far, near the axis) is drawn again from `rng` (up to 20 times;
    the real false boxes it was fitted on all lie inside the crop)."""
    xy = _range_bearing(u[:, :2], pl, sensor)

    def inside(p):
        return (np.abs(p[:, 0]) <= crop.crop_x_m) & (np.abs(p[:, 1]) <= crop.crop_y_m)

    if crop is not None and rng is not None:
        out = np.flatnonzero(~inside(xy))
        for _ in range(20):
            if out.size == 0:
                break
            xy[out] = again = _range_bearing(rng.random((out.size, 2)), pl, sensor)
            out = out[~inside(again)]       # only the redrawn can still lie outside
    a = _place_arrays(pl)
    g = ndtri(np.minimum(np.maximum(u[:, 2:6], 1e-12), 1 - 1e-12))
    lwh = np.maximum(a.size_mean + a.size_sd * g[:, :3], 0.3)
    z = pl.z_mean_m + pl.z_sd_m * g[:, 3]
    r = np.hypot(xy[:, 0], xy[:, 1])
    keep = (r <= sensor.range_max) & (r >= r_min)
    if crop is not None:
        keep &= inside(xy)
    return xy, z, lwh, keep


class _ClassPlaces:
    """The Places of several classes as the arrays sim.sensor.kernels.ghost_birth_draws reads
    (each class's histograms at one offset): `place` for boxes of several classes at once, the
    first draw of every box in one pass (the arithmetic of `_range_bearing`, element by
    element), then each class's redraws in class order from the generator, as one `place`
    call per class draws them."""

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
        self.size_mean = np.array([a.size_mean for a in arrs], np.float64).reshape(-1, 3)
        self.size_sd = np.array([a.size_sd for a in arrs], np.float64).reshape(-1, 3)
        self.z_mean = np.array([pl.z_mean_m for pl in places], np.float64)
        self.z_sd = np.array([pl.z_sd_m for pl in places], np.float64)
        self.arrs = arrs


def _fov_scale(sensor: SensorConfig, prof: FittedProfile) -> float:
    return sensor.fov_deg / prof.false_boxes.fov_deg


class FittedClutter:
    """Single-frame false boxes (drawn BLOCK frames at a time, handed out frame by frame)."""

    BLOCK = 256

    def __init__(self, sensor, cfg: NoiseConfig, prof: FittedProfile, rng):
        self.sensor, self.cfg, self.prof, self.rng = sensor, cfg, prof, rng
        fb = prof.false_boxes
        self.rate = fb.clutter_per_frame * _fov_scale(sensor, prof) \
            if cfg.clutter_rate is None else cfg.clutter_rate
        self._boxes, self._off, self._next = np.zeros((0, 8)), np.zeros(1, np.int64), 0

    def _refill(self):
        rng, fb = self.rng, self.prof.false_boxes
        counts = rng.poisson(self.rate, self.BLOCK)
        n = int(counts.sum())
        u = rng.random((n, 8))
        xy, z, lwh, keep = place(u, fb.clutter_place, self.sensor, self.cfg.false_min_range,
                                 self.prof.detection, rng)
        f = np.empty((n, 8))
        f[:, X:Z], f[:, Z], f[:, L:YAW] = xy, z, lwh
        f[:, YAW] = (2 * u[:, 6] - 1) * np.pi
        lo, hi = self.cfg.clutter_score_band
        f[:, SCORE] = quantile(fb.clutter_scores, lo + (hi - lo) * u[:, 7])
        frame_of = np.repeat(np.arange(self.BLOCK), counts)
        f, frame_of = f[keep], frame_of[keep]
        self._boxes = f
        self._off = np.searchsorted(frame_of, np.arange(self.BLOCK + 1))
        self._next = 0

    def __call__(self) -> Boxes:
        if self._next >= self._off.size - 1:
            self._refill()
        a, b = self._off[self._next], self._off[self._next + 1]
        self._next += 1
        return Boxes.false(self._boxes[a:b], ORIGIN_CLUTTER)


class FittedGhosts:
    """Ghost runs: born in view (from the fitted place histograms), static or slowly moving in
    the world, a length from the fitted histogram, first and last frames shown, inner ones
    with the appear probability (at most max_gap missing in a row), an AR(1) score level."""

    def __init__(self, sensor, cfg: NoiseConfig, prof: FittedProfile, rng):
        self.sensor, self.cfg, self.prof, self.rng = sensor, cfg, prof, rng
        fb = prof.false_boxes
        self.rate = fb.ghost_births_per_frame * _fov_scale(sensor, prof) \
            if cfg.ghost_birth_rate is None else cfg.ghost_birth_rate
        self.appear = np.array([c.appear_prob if cfg.ghost_appear_prob is None
                                else cfg.ghost_appear_prob for c in fb.ghost_classes], np.float64)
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
        self._score_tables = np.array([gc.scores for gc in fb.ghost_classes], np.float64)
        self._places = _ClassPlaces([gc.place for gc in fb.ghost_classes])
        # the length histograms, cumulative, at one offset per class, and their tails
        self._cum = np.concatenate(self._lengths).astype(np.float64)
        self._c_size = np.array([c.size for c in self._lengths], np.int64)
        self._c_off = np.concatenate([[0], np.cumsum(self._c_size)[:-1]]).astype(np.int64)
        self._tail_extra = np.array([gc.tail_mean - (len(c) + 1) for gc, c in
                                     zip(fb.ghost_classes, self._lengths, strict=True)],
                                    np.float64)
        self._tail_logq = np.array([math.log1p(-1.0 / (e + 1.0)) if e > 0 else 0.0
                                    for e in self._tail_extra], np.float64)
        # the kernels draw from rng (self.rng keeps it alive), and read these once-made values
        self._words = generator_words(rng)
        fov = math.radians(sensor.fov_deg)
        self._fov, self._th0 = fov, math.radians(sensor.fov_centre_deg) - fov / 2
        p = self.pers
        self._show_args = (float(p.rho_slow), math.sqrt(1 - p.rho_slow ** 2),
                           float(p.rho_fast), math.sqrt(1 - p.rho_fast ** 2),
                           math.sqrt(p.weight_slow), math.sqrt(1 - p.weight_slow), self.appear,
                           float(fb.max_gap))

    def __getstate__(self):         # a copy or a pickle draws from its own generator
        return {k: v for k, v in self.__dict__.items() if k != "_words"}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._words = generator_words(self.rng)

    def _length(self, u: np.ndarray, cls: np.ndarray) -> np.ndarray:
        cfg = self.cfg
        if cfg.ghost_lifetime is not None:   # the knob: min + geometric with this mean
            lo = 2 if cfg.ghost_min_lifetime is None else cfg.ghost_min_lifetime
            extra = np.floor(np.log1p(-u[:, 0]) / math.log1p(
                -1.0 / (max(cfg.ghost_lifetime - lo, 0) + 1)))
            return (lo + np.maximum(extra, 0)).astype(np.int64)
        # from the class's histogram; the tail bin's runs are longer by a geometric number
        # with the fitted tail mean (sim.sensor.kernels.ghost_lengths)
        return ghost_lengths(u[:, 0], u[:, 1], cls, self._cum, self._c_off, self._c_size,
                             self._tail_extra, self._tail_logq)

    def _born(self, pose, truth_xy) -> np.ndarray:
        """The state rows (15 columns) of this frame's births that are kept."""
        cfg, rng = self.cfg, self.rng
        if self._births.size == 0:
            self._births = rng.poisson(self.rate, FittedClutter.BLOCK)
        n = int(self._births[0])
        self._births = self._births[1:]
        if n == 0:
            return np.zeros((0, 15))
        pl, crop = self._places, self.prof.detection
        u, cls, xy_s, q = ghost_birth_draws(
            self._words, n, self._share, pl.rc, pl.r_off, pl.n_range, pl.redges, pl.range_p,
            pl.bc, pl.b_off, pl.n_bearing, pl.bearing_p, self._th0, self._fov,
            float(crop.crop_x_m), float(crop.crop_y_m))
        xy = xy_s @ pose[:2, :2].T + pose[:2, 3]
        length = self._length(u[:, 10:12], cls)
        g = ndtri(q)        # size and height (:4), the score level's slow and fast parts
        w = self.pers.weight_slow
        return ghost_births(xy_s, xy, g, cls, u[:, 8], length, g[:, 4], g[:, 5],
                            np.ascontiguousarray(truth_xy, np.float64),
                            float(cfg.ghost_min_gap) ** 2, float(self.sensor.range_max),
                            float(cfg.false_min_range), float(crop.crop_x_m),
                            float(crop.crop_y_m), pl.size_mean, pl.size_sd, pl.z_mean, pl.z_sd,
                            float(pose[2, 3]), float(cfg.ghost_speed_max), math.sqrt(w),
                            math.sqrt(1 - w))

    def __call__(self, frame: int, t: float, pose: np.ndarray, truth_xy: np.ndarray) -> Boxes:
        """This frame's ghost boxes: the runs age and move, new ones are born, each run shows
        a box or not (sim.sensor.kernels.ghost_show), those in range and view are placed in
        the sensor frame with position noise and scored from their class's table."""
        cfg = self.cfg
        dt = 0.0 if self.t_last is None else t - self.t_last
        self.t_last = t
        if self.state.shape[0]:
            self.state, self.ids = ghost_age(self.state, self.ids, float(dt))
        n_old = self.state.shape[0]
        new = self._born(pose, truth_xy)
        self.state, self.ids, shown, g = ghost_step(
            self._words, self.state, self.ids, new, self.next_id, n_old, *self._show_args)
        self.next_id += new.shape[0]
        s = self.state
        if s.shape[0] == 0:
            return Boxes.false(np.zeros((0, 8)), ORIGIN_GHOST, np.zeros(0, np.int64))
        # world -> sensor, in view only
        loc = (s[:, 0:3] - pose[:3, 3]) @ pose[:3, :3]
        lc = self.prof.localisation
        ax = lc.var_x_m2 if cfg.sigma_x is None else cfg.sigma_x ** 2
        ay = lc.var_y_m2 if cfg.sigma_y is None else cfg.sigma_y ** 2
        f, k, cls = ghost_boxes(loc, s, shown, g, float(self.sensor.range_max), self._centre,
                                self._half, float(ax), float(lc.var_x_r2), float(ay),
                                float(lc.var_y_r2), float(cfg.sigma_scale),
                                float(cfg.sigma_range_k), math.atan2(pose[1, 0], pose[0, 0]))
        lo, hi = (0.0, 1.0) if cfg.ghost_score_band is None else cfg.ghost_score_band
        lv = lo + (hi - lo) * ndtr(s[k, 9])
        f[:, SCORE] = class_quantiles(self._score_tables, _LEV, cls, lv)
        return Boxes.false(f, ORIGIN_GHOST, self.ids[k])
