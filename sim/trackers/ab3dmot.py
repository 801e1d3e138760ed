"""AB3DMOT (Weng, Wang, Held, Kitani: *3D Multi-Object Tracking: A Baseline and New Evaluation
Metrics*, IROS 2020), as a built-in tracker of the testbed: `--tracker ab3dmot`.

Written here from the paper and its authors' public code (github xinshuoweng/AB3DMOT, snapshot
61f3bd7: AB3DMOT_libs/model.py, kalman_filter.py, matching.py, dist_metrics.py), with the
defaults of its shipped KITTI configuration (`KITTI`). The algorithm, per frame t:

1. Detections D_t with score > `score_min` (the vendored reference's input: score > 0).
2. Prediction of every track's state T = (x, y, z, θ, l, w, h, v_x, v_y, v_z), constant
   velocity per frame: x_{t|t-1} = F x_{t-1}, P_{t|t-1} = F P F^T + Q; θ wrapped to [-π, π).
3. Affinity A (D x T): 3D GIoU of each detection box with each predicted box (the code's
   metric; the paper's is 3D IoU), in float32 as the code stores it; association by the
   Hungarian algorithm on -A over the whole matrix (or greedy), then pairs with A < threshold
   dropped (the threshold is GIoU -0.2; the paper's IoU_min is 0.01).
4. Update of matched tracks with the box (orientation correction first: the predicted θ is
   turned by π when it is more than 90° from the detection's), Joseph-form Kalman update.
5. Birth of a track from every unmatched detection (P_0 = 10 I, velocity variances 10^4).
6. Output: a track is reported while fewer than `max_age` frames have passed since its last
   detection and it has at least `min_hits` detections, or in the first `min_hits` frames
   of the sequence (the code's warm-up); it is dropped after `max_age` frames without one.
   A coasting track's row is its predicted box, with its last detection's 2D box and score.

The state lives in AB3DMOT's own coordinates, KITTI's rectified camera frame (x right, y
down, z forward; (x, y, z) the bottom centre; θ = rotation_y about y). A coordinate adapter in
front gives the one algorithm its boxes:

- on KITTI files without poses (`robmot track`, `frame.kitti` present): the detection rows as
  read, camera coordinates, and the sequence's calibration maps the tracks back to the LiDAR
  frame — so the tracker sees exactly the numbers the authors' code read;
- everywhere else (`robmot run`, or `robmot track --poses`): the LiDAR detections moved to the
  world frame with `ego_pose`, in the camera axes at the world origin (x_cam = -y, y_cam = -z,
  z_cam = x; sim.io.kitti's default calibration), and back. Tracking in the world frame is what
  the code's ego-motion compensation approximates (it moves the tracks' positions into the
  current frame, but neither their velocities nor their headings).

Switches (settings, `--tracker-set KEY=VALUE`): `algorithm` hungarian | greedy, `metric`
giou_3d | iou_3d | giou_2d | iou_2d, `threshold`, `min_hits`, `max_age`, `score_min`. What the
paper says against what the code does: docs/trackers.md#ab3dmot.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np
from scipy.optimize import linear_sum_assignment

from robmot.projection import to_world
from sim.base.errors import ConfigError
from sim.base.geometry import wrap_angle
from sim.io.kitti.calib import Calib
from sim.io.kitti.frames import lidar_to_cam
from sim.trackers.protocol import make_tracks

NAME = "ab3dmot"
ALGORITHMS = ("hungarian", "greedy")
METRICS = ("giou_3d", "iou_3d", "giou_2d", "iou_2d")


@dataclass(frozen=True)
class AB3DMOTConfig:
    """AB3DMOT's parameters for one category (model.py get_param) and its input condition."""

    algorithm: str = "hungarian"    # 'hungar' in the code
    metric: str = "giou_3d"
    threshold: float = -0.2         # a pair is matched when its affinity >= threshold
    min_hits: int = 3               # the paper's F_min
    max_age: int = 2                # the paper's Age_max
    score_min: float = 0.0          # detections used: score > score_min

    def __post_init__(self):
        where = f"tracker {NAME}"
        if self.algorithm not in ALGORITHMS:
            raise ConfigError(where, "algorithm", f"one of {', '.join(ALGORITHMS)}",
                              self.algorithm)
        if self.metric not in METRICS:
            raise ConfigError(where, "metric", f"one of {', '.join(METRICS)}", self.metric)
        for name in ("threshold", "score_min"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                raise ConfigError(where, name, "a finite number", v)
        for name in ("min_hits", "max_age"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ConfigError(where, name, "an integer >= 1", v)


# AB3DMOT's shipped KITTI configuration for Car (model.py: the 'pointrcnn' and 'pvrcnn' entries
# are the same values), the one the vendored reference ran for CasA and PointRCNN alike.
KITTI = AB3DMOTConfig()

# --preset: the detector names of the testbed, each mapped to AB3DMOT's KITTI configuration
# (AB3DMOT ships no other); RobMOT's tuned presets (casa-online, ...) and others are refused.
PRESETS: dict[str, AB3DMOTConfig] = {name: KITTI for name in
                                     ("pointrcnn", "pvrcnn", "casa", "second", "virconv")}

# the Kalman filter (kalman_filter.py on filterpy's defaults): P_0 = 10 I with velocity
# variances 10 * 1000, Q = I with velocity variances 0.01, R = I
P0_BOX, P0_VEL = 10.0, 10000.0
Q_BOX, Q_VEL = 1.0, 0.01
R_BOX = 1.0


def preset_config(preset: str | None) -> AB3DMOTConfig:
    if preset is None:
        return KITTI
    if preset not in PRESETS:
        raise ConfigError(f"tracker {NAME}", "preset", "a detector AB3DMOT's KITTI configuration "
                          f"is used for: {', '.join(PRESETS)}", preset)
    return PRESETS[preset]


# --------------------------------------------------------------------------------------------
# geometry: boxes in KITTI camera coordinates, (x, y, z) the bottom centre, y down
# --------------------------------------------------------------------------------------------
def within_range(theta: np.ndarray) -> np.ndarray:
    """The code's wrap (one turn at most): θ >= π -> θ - 2π, then θ < -π -> θ + 2π."""
    theta = np.where(theta >= np.pi, theta - 2 * np.pi, theta)
    return np.where(theta < -np.pi, theta + 2 * np.pi, theta)


def footprint(x, z, theta, ln, w) -> np.ndarray:
    """(N, 4, 2) bottom corners (x, z) of boxes, counter-clockwise as the code orders them
    (corners 3, 2, 1, 0 of its box: local (±l/2, ±w/2) turned by roty(θ))."""
    c, s = np.cos(theta), np.sin(theta)
    xc = np.stack([-ln / 2, -ln / 2, ln / 2, ln / 2], axis=1)
    zc = np.stack([w / 2, -w / 2, -w / 2, w / 2], axis=1)
    return np.stack([c[:, None] * xc + s[:, None] * zc + x[:, None],
                     -s[:, None] * xc + c[:, None] * zc + z[:, None]], axis=2)


def _cross(o, a, b):
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - \
        (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def intersection_area(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """(P,) area of subject ∩ clip, (P, 4, 2) convex quadrilaterals counter-clockwise:
    Sutherland-Hodgman clipping of `subject` by each edge of `clip` (a vertex exactly on an
    edge counts as outside, as in the code), vectorised over the pairs. The code then takes
    the clipped polygon's ConvexHull volume; it is convex and ordered, so the shoelace."""
    P = subject.shape[0]
    cap = 9                                # <= 8 vertices after four clips, plus a spill slot
    poly = np.zeros((P, cap, 2))
    poly[:, :4] = subject
    n = np.full(P, 4)
    rows = np.arange(P)[:, None]
    k = np.arange(cap - 1)[None, :]
    for j in range(4):
        cp1, cp2 = clip[:, j - 1, None, :], clip[:, j, None, :]
        e = poly[:, :cap - 1]
        s = poly[rows, np.where(k == 0, n[:, None] - 1, k - 1).clip(0)]
        valid = k < n[:, None]

        def side(p, cp1=cp1, cp2=cp2):     # > 0: strictly left of cp1 -> cp2, inside
            return (cp2[..., 0] - cp1[..., 0]) * (p[..., 1] - cp1[..., 1]) - \
                (cp2[..., 1] - cp1[..., 1]) * (p[..., 0] - cp1[..., 0])

        ce, cs = side(e), side(s)
        ie, is_ = (ce > 0) & valid, (cs > 0) & valid
        cross = ie != is_                  # the edge s -> e crosses the clip line
        # the crossing as a point of the segment (the code intersects the two lines, which
        # comes out anywhere, or divides by zero, for an edge nearly along the clip line)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(cross, cs / (cs - ce), 0.0)[..., None]
        at = s + u * (e - s)
        count = cross.astype(np.int64) + ie
        start = np.cumsum(count, axis=1) - count
        out = np.zeros_like(poly)
        r, c = np.nonzero(cross)
        out[r, start[r, c]] = at[r, c]
        r, c = np.nonzero(ie)
        out[r, start[r, c] + cross[r, c]] = e[r, c]
        poly, n = out, count.sum(axis=1)
    first = poly[:, :1]
    pad = np.where(np.arange(cap)[None, :, None] < n[:, None, None], poly, first)
    nxt = np.roll(pad, -1, axis=1)
    area = 0.5 * np.abs((pad[..., 0] * nxt[..., 1] - pad[..., 1] * nxt[..., 0]).sum(axis=1))
    return np.where(n >= 3, area, 0.0)


def _hull_candidates():
    """The directed edges that can bound the hull of two convex quadrilaterals A (points 0-3)
    and B (4-7), each with the points that decide it: an edge of A with B's four points, an
    edge of B with A's, a bridge between a vertex of each with the two neighbours of either
    end (by convexity, a line through a vertex with both neighbours on its left has the
    whole polygon there)."""
    nb = lambda v: [(v // 4) * 4 + (v + 3) % 4, (v // 4) * 4 + (v + 1) % 4]   # noqa: E731
    cand = [(i, (i + 1) % 4, [4, 5, 6, 7]) for i in range(4)]
    cand += [(4 + i, 4 + (i + 1) % 4, [0, 1, 2, 3]) for i in range(4)]
    cand += [(u, v, nb(u) + nb(v)) for a in range(4) for b in range(4, 8)
             for u, v in ((a, b), (b, a))]
    return (np.array([c[0] for c in cand]), np.array([c[1] for c in cand]),
            np.array([c[2] for c in cand]))


_HULL_I, _HULL_J, _HULL_R = _hull_candidates()


def hull_area(points: np.ndarray) -> np.ndarray:
    """(P,) area of the convex hull of two convex quadrilaterals, (P, 8, 2): A counter-
    clockwise in points 0-3, B in 4-7. The hull's edges are the candidate edges with their
    deciding points strictly on the left (_hull_candidates); the area is the sum of
    p_i x p_j / 2 over them. A pair where a deciding point lies exactly on a candidate's line
    (equal or aligned boxes) goes through hull_area_exact."""
    px, pz = np.ascontiguousarray(points[..., 0]), np.ascontiguousarray(points[..., 1])
    ix, iz = np.take(px, _HULL_I, axis=1), np.take(pz, _HULL_I, axis=1)       # (P, 40)
    jx, jz = np.take(px, _HULL_J, axis=1), np.take(pz, _HULL_J, axis=1)
    dx, dz = jx - ix, jz - iz
    rx, rz = np.take(px, _HULL_R.T, axis=1), np.take(pz, _HULL_R.T, axis=1)   # (P, 4, 40)
    cr = dx[:, None] * (rz - iz[:, None]) - dz[:, None] * (rx - ix[:, None])
    edge = (cr > 0).all(axis=1)
    term = ix * jz - iz * jx
    area = 0.5 * np.abs(np.where(edge, term, 0.0).sum(axis=1))
    zero = cr == 0
    if zero.any():
        tie = zero.any(axis=1).any(axis=1)
        area[tie] = hull_area_exact(points[tie])
    return area


def hull_area_exact(points: np.ndarray) -> np.ndarray:
    """(P,) area of the convex hull of (P, K, 2) points: the sum over hull edges i -> j (every
    point on their left, none strictly between i and j; exact duplicates counted once) of
    p_i x p_j / 2."""
    P, K, _ = points.shape
    same = (points[:, :, None, :] == points[:, None, :, :]).all(axis=3)
    lower = np.tril(np.ones((K, K), bool), -1)
    canon = ~(same & lower[None]).any(axis=2)          # no equal point at a lower index
    pi, pj = points[:, :, None, None, :], points[:, None, :, None, :]
    pr = points[:, None, None, :, :]
    cr = _cross(pi, pj, pr)                            # (P, i, j, r)
    d = pj - pi
    t = ((pr - pi) * d).sum(axis=4)
    between = (cr == 0) & (t > 0) & (t < (d * d).sum(axis=4))
    ok_r = ((cr >= 0) & ~between) | ~canon[:, None, None, :]
    edge = ok_r.all(axis=3) & canon[:, :, None] & canon[:, None, :] & \
        ~np.eye(K, dtype=bool)[None]
    term = points[:, :, None, 0] * points[:, None, :, 1] - \
        points[:, :, None, 1] * points[:, None, :, 0]
    return 0.5 * np.abs(np.where(edge, term, 0.0).sum(axis=(1, 2)))


def affinity(det: np.ndarray, trk: np.ndarray, metric: str = "giou_3d") -> np.ndarray:
    """(D, T) float32 affinity of boxes (D, 7) and (T, 7) as (x, y, z, θ, l, w, h), KITTI
    camera coordinates: 3D/BEV IoU or GIoU (dist_metrics.iou)."""
    D, T = det.shape[0], trk.shape[0]
    if D == 0 or T == 0:
        return np.zeros((D, T), np.float32)
    a = np.repeat(det, T, axis=0)                      # pair p = d * T + t
    b = np.tile(trk, (D, 1))
    fa = footprint(a[:, 0], a[:, 2], a[:, 3], a[:, 4], a[:, 5])
    fb = footprint(b[:, 0], b[:, 2], b[:, 3], b[:, 4], b[:, 5])
    # only footprints whose circumscribed circles meet can overlap (the others: 0, as the
    # code's clipping gives them)
    reach = (np.hypot(a[:, 4], a[:, 5]) + np.hypot(b[:, 4], b[:, 5])) / 2
    near = np.flatnonzero(np.hypot(a[:, 0] - b[:, 0], a[:, 2] - b[:, 2]) <= reach * 1.001)
    inter = np.zeros(a.shape[0])
    if near.size:
        inter[near] = intersection_area(fa[near], fb[near])
    if metric.startswith("giou"):
        hull = hull_area(np.concatenate([fa, fb], axis=1))
    if metric.endswith("2d"):
        union = a[:, 5] * a[:, 4] + b[:, 5] * b[:, 4] - inter
        v = inter / union
        if metric == "giou_2d":
            v = v - (hull - union) / hull
    else:
        # y points down: a box spans [y - h, y]
        top_a, top_b = a[:, 1] - a[:, 6], b[:, 1] - b[:, 6]
        overlap = np.maximum(0.0, np.minimum(a[:, 1], b[:, 1]) - np.maximum(top_a, top_b))
        inter = inter * overlap
        union = a[:, 5] * a[:, 4] * a[:, 6] + b[:, 5] * b[:, 4] * b[:, 6] - inter
        v = inter / union
        if metric == "giou_3d":
            height = np.maximum(0.0, np.maximum(a[:, 1], b[:, 1]) - np.minimum(top_a, top_b))
            hull = hull * height
            v = v - (hull - union) / hull
    return v.reshape(D, T).astype(np.float32)


def greedy_pairs(cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """matching.greedy_matching: pairs in order of increasing cost, first come first served."""
    D, T = cost.shape
    used_d, used_t = np.zeros(D, bool), np.zeros(T, bool)
    rows, cols = [], []
    for k in np.argsort(cost.reshape(-1)):
        d, t = divmod(int(k), T)
        if not used_d[d] and not used_t[t]:
            used_d[d] = used_t[t] = True
            rows.append(d)
            cols.append(t)
    return np.array(rows, np.int64), np.array(cols, np.int64)


def associate(aff: np.ndarray, threshold: float, algorithm: str):
    """(matched det, matched trk, unmatched det) as in matching.data_association: the whole
    matrix assigned, then pairs with affinity < threshold dropped; unmatched detections in the
    code's order (never assigned, ascending; then the dropped ones) — the order of births."""
    D, T = aff.shape
    if T == 0 or D == 0:
        e = np.zeros(0, np.int64)
        return e, e, np.arange(D)
    if algorithm == "hungarian":
        r, c = linear_sum_assignment(-aff)
    else:
        r, c = greedy_pairs(-aff)
    r, c = np.asarray(r, np.int64), np.asarray(c, np.int64)
    ok = aff[r, c].astype(np.float64) >= threshold
    never = np.setdiff1d(np.arange(D), r)
    return r[ok], c[ok], np.concatenate([never, r[~ok]])


def orientation_correction(theta_pre: np.ndarray, theta_obs: np.ndarray):
    """model.orientation_correction: the predicted heading turned by π when more than 90°
    from the observed one, then brought within 2π of it."""
    p, o = within_range(theta_pre), within_range(theta_obs)
    d = np.abs(o - p)
    p = np.where((d > np.pi / 2) & (d < 3 * np.pi / 2), within_range(p + np.pi), p)
    far = np.abs(o - p) >= 3 * np.pi / 2
    p = np.where(far, p + np.where(o > 0, 2 * np.pi, -2 * np.pi), p)
    return p, o


# --------------------------------------------------------------------------------------------
# the tracker
# --------------------------------------------------------------------------------------------
class AB3DMOT:
    """AB3DMOT on the tracker protocol (docs/trackers.md): step(frame, ego_pose) -> Tracks."""

    name = NAME
    provides = ("reported", "confirmed", "matched", "det_index", "xyz_pred", "velocity",
                "certainty", "score")

    def __init__(self, config: AB3DMOTConfig = KITTI, dt: float = 0.1):
        self.config, self.dt = config, float(dt)
        self.x = np.zeros((0, 10))         # x, y, z, θ, l, w, h, v_x, v_y, v_z (camera frame)
        self.P_box = np.zeros((0, 7))      # variances of the seven box components
        self.P_pv = np.zeros((0, 3))       # covariances position / velocity
        self.P_vel = np.zeros((0, 3))      # velocity variances
        self.ids = np.zeros(0, np.int64)
        self.hits = np.zeros(0, np.int64)
        self.since = np.zeros(0, np.int64)     # frames since the last detection
        self.info_score = np.zeros(0)
        self.info_box2d = np.zeros((0, 4))
        self.frame_count = 0
        self._next_id = 1
        self._mode: str | None = None          # "kitti" or "world", fixed on the first frame
        self._back = None                      # (calib, its camera -> testbed transforms)

        self._axes = Calib.default()           # the camera axes at the origin: x=-y, y=-z, z=x

    # ---------------------------------------------------------------------------------------
    def _boxes(self, frame, ego_pose):
        """The adapter: (boxes (M, 7) x y z θ l w h in camera coordinates, score (M,), calib
        that maps camera coordinates back to the testbed's frame)."""
        kitti = getattr(frame, "kitti", None)
        mode = "kitti" if kitti is not None and ego_pose is None else "world"
        if self._mode is None:
            self._mode = mode
        elif mode != self._mode:
            raise ValueError("frames with and without an ego pose in one sequence")
        if mode == "kitti":
            xyz, hwl, ry = kitti["xyz_cam"], kitti["hwl"], kitti["rotation_y"]
            score = np.asarray(kitti["score"], np.float64)
            calib = getattr(frame, "calib", None) or self._axes
        else:
            d = frame.detections
            xyz_w, yaw_w = to_world(np.asarray(d.xyz, np.float64),
                                    np.asarray(d.yaw, np.float64), ego_pose)
            calib = self._axes
            xyz, hwl, ry = lidar_to_cam(xyz_w, d.lwh, yaw_w, calib, "centre")
            score = np.asarray(d.score, np.float64)
        xyz, hwl = np.asarray(xyz, np.float64).reshape(-1, 3), np.asarray(hwl, np.float64)
        boxes = np.column_stack([xyz, np.asarray(ry, np.float64), hwl.reshape(-1, 3)[:, ::-1]])
        return boxes, score, calib

    def step(self, frame, ego_pose=None):
        cfg = self.config
        boxes_all, score_all, calib = self._boxes(frame, ego_pose)
        keep = np.flatnonzero(score_all > cfg.score_min)
        z = boxes_all[keep]
        b2d = getattr(frame, "bbox2d", None)
        box2d = (np.full((len(keep), 4), np.nan) if b2d is None
                 else np.asarray(b2d, np.float64).reshape(-1, 4)[keep])
        self.frame_count += 1

        # prediction
        x, n_old = self.x, len(self.ids)
        x[:, :3] += x[:, 7:]
        self.P_box[:, :3] += 2 * self.P_pv + self.P_vel
        self.P_box += Q_BOX
        self.P_pv += self.P_vel
        self.P_vel += Q_VEL
        x[:, 3] = within_range(x[:, 3])
        self.since += 1
        prior = x[:, :7].copy()

        # association
        aff = affinity(z, prior, cfg.metric)
        di, ti, unmatched = associate(aff, cfg.threshold, cfg.algorithm)

        # update (Joseph form, as filterpy: P = (I - KH) P (I - KH)^T + K R K^T)
        if ti.size:
            obs = z[di].copy()
            x[ti, 3], obs[:, 3] = orientation_correction(x[ti, 3], obs[:, 3])
            Pb, Pc, Pv = self.P_box[ti], self.P_pv[ti], self.P_vel[ti]
            S = Pb + R_BOX
            K = Pb / S                     # gain of the box components
            Kv = Pc / S[:, :3]             # gain of the velocities
            y = obs - x[ti, :7]
            x[ti, :7] += K * y
            x[ti, 7:] += Kv * y[:, :3]
            a, b = 1.0 - K[:, :3], -Kv
            bP = b * Pb[:, :3] + Pc
            self.P_vel[ti] = bP * b + b * Pc + Pv + Kv * Kv * R_BOX
            self.P_pv[ti] = a * bP + K[:, :3] * Kv * R_BOX
            self.P_box[ti] = (1.0 - K) ** 2 * Pb + K * K * R_BOX
            x[ti, 3] = within_range(x[ti, 3])
            self.since[ti] = 0
            self.hits[ti] += 1
            self.info_score[ti] = score_all[keep[di]]
            self.info_box2d[ti] = box2d[di]
        det_index = np.full(n_old, -1, np.int64)
        det_index[ti] = keep[di]

        # birth
        nb = unmatched.size
        born = z[unmatched]
        self.x = np.concatenate([x, np.column_stack([born, np.zeros((nb, 3))])])
        self.P_box = np.concatenate([self.P_box, np.full((nb, 7), P0_BOX)])
        self.P_pv = np.concatenate([self.P_pv, np.zeros((nb, 3))])
        self.P_vel = np.concatenate([self.P_vel, np.full((nb, 3), P0_VEL)])
        self.ids = np.concatenate([self.ids, np.arange(self._next_id, self._next_id + nb)])
        self._next_id += nb
        self.hits = np.concatenate([self.hits, np.ones(nb, np.int64)])
        self.since = np.concatenate([self.since, np.zeros(nb, np.int64)])
        self.info_score = np.concatenate([self.info_score, score_all[keep[unmatched]]])
        self.info_box2d = np.concatenate([self.info_box2d, box2d[unmatched]])
        det_index = np.concatenate([det_index, keep[unmatched]])
        prior = np.concatenate([prior, born])

        # output, then death
        alive = self.since < cfg.max_age
        confirmed = self.hits >= cfg.min_hits
        reported = alive & (confirmed | (self.frame_count <= cfg.min_hits))
        out = self._tracks(frame, calib, prior, det_index, confirmed, reported, alive,
                           b2d is not None)
        for k in ("x", "P_box", "P_pv", "P_vel", "ids", "hits", "since", "info_score",
                  "info_box2d"):
            setattr(self, k, getattr(self, k)[alive])
        return out

    def _tracks(self, frame, calib, prior, det_index, confirmed, reported, alive, has_box2d):
        if self._back is None or self._back[0] is not calib:
            tinv = calib.cam_to_velo
            # a heading in the camera frame, cos(θ) e_x - sin(θ) e_z, in the testbed's frame
            self._back = (calib, tinv, np.column_stack([tinv[:2, 0], -tinv[:2, 2]]))
        _, tinv, head = self._back
        s = alive
        st = self.x[s]

        def back(b):                       # camera box (bottom centre) -> box centre
            c = b[:, :3].copy()
            c[:, 1] -= b[:, 6] / 2
            return c @ tinv[:3, :3].T + tinv[:3, 3]

        v = np.column_stack([np.cos(st[:, 3]), np.sin(st[:, 3])]) @ head.T
        yaw = wrap_angle(np.arctan2(v[:, 1], v[:, 0]))
        velocity = (st[:, 7:] @ tinv[:3, :3].T)[:, :2] / self.dt
        matched = self.since[s] == 0
        return make_tracks(self.ids[s].copy(), back(st), st[:, [4, 5, 6]], yaw,
                           frame=int(frame.frame), reported=reported[s],
                           confirmed=confirmed[s], matched=matched, det_index=det_index[s],
                           xyz_pred=back(prior[s]), velocity=velocity,
                           certainty=self.info_score[s].copy(),
                           score=np.where(matched, self.info_score[s], np.nan),
                           bbox2d=self.info_box2d[s].copy() if has_box2d else None)


def make_tracker(preset: str | None = "pointrcnn", dt: float = 0.1, algorithm: str | None = None,
                 metric: str | None = None, threshold: float | None = None,
                 min_hits: int | None = None, max_age: int | None = None,
                 score_min: float | None = None) -> AB3DMOT:
    """The built-in `ab3dmot`: AB3DMOT with its shipped KITTI configuration (`preset`: the
    detector, one of PRESETS, all mapped to it), any parameter overridden by a setting."""
    values = dict(algorithm=algorithm, metric=metric, threshold=threshold, min_hits=min_hits,
                  max_age=max_age, score_min=score_min)
    given = {f.name: values[f.name] for f in fields(AB3DMOTConfig)
             if values[f.name] is not None}
    base = preset_config(preset)
    return AB3DMOT(replace(base, **given), dt=dt)
