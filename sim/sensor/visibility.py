"""Bird's-eye-view visibility of vehicle boxes from the sensor: occlusion and FOV truncation.

Method: a 1-D depth buffer over the sensor's full circle. The circle is cut into `n_bins`
equal angular bins; the ray through each bin centre is cast against every static occluder edge
and every vehicle box (slab test in the box's own frame), and the bin keeps the nearest hit.
A box's visible fraction is the share of the bins its outline spans in which the box itself is
the nearest hit *and* the bin lies inside the field of view; its in-FOV fraction (truncation) is
the share of its bins inside the field of view. A car straight behind a truck therefore scores 0,
one half behind it about 0.5, and a box cut by the FOV edge keeps the part inside.

Cost is O(E·b + N·b) for E occluder edges and N boxes spanning b bins each (a car at 20 m spans
~20 bins at the default 0.25° resolution), not O(N²·rays): boxes only meet through the buffer.
The kernel is compiled with numba (cached on disk after the first run). In BEV (`_kernel`)
heights are ignored, so a tall truck and a low car occlude alike.

With heights (`_kernel_height`, the sensor's `occlusion: height`), each bin keeps every box its
ray meets, sorted by depth; a box's share in that bin is the part of its vertical extent, seen
from the sensor as elevations z / depth, that the boxes in front do not cover. A LiDAR 1.73 m up
sees the roof of a car behind a car, and a pedestrian hides only part of the car behind it, as
on KITTI, where the BEV buffer called 1,100 of the 5,800 label boxes it judged hidden visible
to the labeller (KITTI `occluded` 0 or 1); static occluders are walls to the sky. Cost is the
same entries sorted once per frame: O(N·b log(N·b)).
"""
from __future__ import annotations

import functools
import math

import numba
import numpy as np

_EPS = 1e-7


# sim.base.geometry.wrap_angle ((-pi, pi]), compiled. Kept in this file on purpose: numba's
# on-disk cache of the kernels below does not notice an edit to a jitted callee in another file
@numba.njit(cache=True)
def _wrap(a):
    w = (a + math.pi) % (2.0 * math.pi) - math.pi
    return math.pi if w == -math.pi else w


@numba.njit(cache=True)
def _bin_span(lo, hi, n_bins):
    """First and last bin index (unwrapped) whose centre angle lies in [lo, hi]."""
    step = 2.0 * math.pi / n_bins
    k0 = math.ceil((lo + math.pi) / step - 0.5)
    k1 = math.floor((hi + math.pi) / step - 0.5)
    return k0, k1


@numba.njit(cache=True)
def _box_interval(cx, cy, hl, hw, c, s):
    """Angular interval [lo, hi] of a box's outline seen from the origin (lo may be < -π)."""
    th = math.atan2(cy, cx)
    dmin, dmax = 1e9, -1e9
    for sx, sy in ((1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)):
        px = cx + sx * hl * c - sy * hw * s
        py = cy + sx * hl * s + sy * hw * c
        d = _wrap(math.atan2(py, px) - th)
        dmin = min(dmin, d)
        dmax = max(dmax, d)
    return th + dmin, th + dmax


@numba.njit(cache=True)
def _slab_depth(ox, oy, hl, hw, c, s, rc, rs):
    """Distance along the ray (rc, rs) from the origin to a box, inf if it misses.

    (ox, oy) is the origin in the box's frame; the ray direction is rotated into it."""
    dx = rc * c + rs * s
    dy = -rc * s + rs * c
    tnear, tfar, hit = _slab(ox, hl, dx, -1e18, 1e18)
    if hit:
        tnear, tfar, hit = _slab(oy, hw, dy, tnear, tfar)
    if not hit or tnear > tfar + 1e-9 or tfar <= 0:
        return np.inf
    return max(tnear, 0.0)


@numba.njit(cache=True)
def _slab(o, h, d, tnear, tfar):
    """[tnear, tfar] clipped to the ray's stretch inside the slab |o + t·d| ≤ h of one box
    axis, and False when a ray parallel to the slab lies outside it."""
    if abs(d) < 1e-12:
        return tnear, tfar, abs(o) <= h
    t1, t2 = (-h - o) / d, (h - o) / d
    return max(tnear, min(t1, t2)), min(tfar, max(t1, t2)), True


@numba.njit(cache=True)
def _static_depth(segs, cb, sb):
    """(n_bins,) distance to the nearest static occluder edge along each bin's ray."""
    n_bins = cb.shape[0]
    depth = np.full(n_bins, np.inf)
    for e in range(segs.shape[0]):
        x0, y0, x1, y1 = segs[e, 0], segs[e, 1], segs[e, 2], segs[e, 3]
        a0 = math.atan2(y0, x0)
        da = _wrap(math.atan2(y1, x1) - a0)
        ex, ey = x1 - x0, y1 - y0
        k0, k1 = _bin_span(min(a0, a0 + da), max(a0, a0 + da), n_bins)
        for k in range(k0, k1 + 1):
            b = k % n_bins
            den = cb[b] * ey - sb[b] * ex          # cross(d, e)
            if abs(den) < 1e-12:
                continue
            t = (x0 * ey - y0 * ex) / den          # cross(P0, e) / cross(d, e)
            if 0.0 < t < depth[b]:
                depth[b] = t
    return depth


@numba.njit(cache=True)
def _box_spans(boxes, cb, sb, depth):
    """Each box's bin span (k0, k1; unwrapped indices), the sensor origin in the box's frame
    (ox, oy) and whether the box surrounds the sensor; writes the boxes' near faces into
    `depth` (boxes around the sensor are skipped)."""
    n_bins = cb.shape[0]
    n = boxes.shape[0]
    k0s = np.zeros(n, np.int64)
    k1s = np.full(n, -1, np.int64)
    oxs, oys = np.zeros(n), np.zeros(n)
    inside = np.zeros(n, np.bool_)
    for i in range(n):
        cx, cy, hl, hw = boxes[i, 0], boxes[i, 1], 0.5 * boxes[i, 2], 0.5 * boxes[i, 3]
        c, s = math.cos(boxes[i, 4]), math.sin(boxes[i, 4])
        oxs[i] = -(cx * c + cy * s)
        oys[i] = cx * s - cy * c
        if abs(oxs[i]) <= hl and abs(oys[i]) <= hw:
            inside[i] = True
            continue
        lo, hi = _box_interval(cx, cy, hl, hw, c, s)
        k0s[i], k1s[i] = _bin_span(lo, hi, n_bins)
        for k in range(k0s[i], k1s[i] + 1):
            b = k % n_bins
            t = _slab_depth(oxs[i], oys[i], hl, hw, c, s, cb[b], sb[b])
            if t < depth[b]:
                depth[b] = t
    return k0s, k1s, oxs, oys, inside


@numba.njit(cache=True)
def _narrow_or_inside(boxes, i, inside, depth, in_fov, vis_out, fov_out):
    """A box around the sensor (visible), or narrower than one bin (judged by the bin of its
    centre)."""
    n_bins = depth.shape[0]
    step = 2.0 * math.pi / n_bins
    cx, cy = boxes[i, 0], boxes[i, 1]
    b = int(math.floor((math.atan2(cy, cx) + math.pi) / step)) % n_bins
    fov_out[i] = 1.0 if in_fov[b] else 0.0
    if inside:
        vis_out[i] = 1.0
    else:
        r = math.hypot(cx, cy) - 0.5 * max(boxes[i, 2], boxes[i, 3])
        vis_out[i] = fov_out[i] if depth[b] >= r else 0.0


@numba.njit(cache=True)
def _kernel(boxes, segs, cb, sb, in_fov, vis_out, fov_out):
    """BEV: a box is seen in a bin where it is the nearest hit (heights ignored)."""
    n_bins = cb.shape[0]
    depth = _static_depth(segs, cb, sb)
    k0s, k1s, oxs, oys, inside = _box_spans(boxes, cb, sb, depth)
    for i in range(boxes.shape[0]):
        hl, hw = 0.5 * boxes[i, 2], 0.5 * boxes[i, 3]
        c, s = math.cos(boxes[i, 4]), math.sin(boxes[i, 4])
        if inside[i]:
            _narrow_or_inside(boxes, i, True, depth, in_fov, vis_out, fov_out)
            continue
        total, seen, infov = 0, 0, 0
        for k in range(k0s[i], k1s[i] + 1):
            b = k % n_bins
            t = _slab_depth(oxs[i], oys[i], hl, hw, c, s, cb[b], sb[b])
            if t == np.inf:
                continue
            total += 1
            if in_fov[b]:
                infov += 1
                if t <= depth[b] * (1.0 + _EPS) + _EPS:
                    seen += 1
        if total == 0:
            _narrow_or_inside(boxes, i, False, depth, in_fov, vis_out, fov_out)
        else:
            vis_out[i] = seen / total
            fov_out[i] = infov / total


@numba.njit(cache=True)
def _kernel_height(boxes, zlo, zhi, segs, cb, sb, in_fov, vis_out, fov_out):
    """With heights: in each bin, the part of a box's vertical extent not covered by the
    boxes in front of it, as seen from the sensor (z in the sensor frame). Elevations are
    compared as z / depth (the tangent of the elevation angle), so a nearer box hides the
    elevations between its own bottom and top; static occluders hide everything behind them.
    A box's visible fraction is the mean over its bins of that uncovered share (0 outside the
    field of view)."""
    n_bins = cb.shape[0]
    depth = _static_depth(segs, cb, sb)
    static = depth.copy()
    k0s, k1s, oxs, oys, inside = _box_spans(boxes, cb, sb, depth)
    n = boxes.shape[0]
    # one entry per (box, bin) the box's outline hits: bin, depth, box
    cap = 0
    for i in range(n):
        cap += max(k1s[i] - k0s[i] + 1, 0)
    eb = np.empty(cap, np.int64)
    ed = np.empty(cap)
    ei = np.empty(cap, np.int64)
    m = 0
    for i in range(n):
        hl, hw = 0.5 * boxes[i, 2], 0.5 * boxes[i, 3]
        c, s = math.cos(boxes[i, 4]), math.sin(boxes[i, 4])
        for k in range(k0s[i], k1s[i] + 1):
            b = k % n_bins
            t = _slab_depth(oxs[i], oys[i], hl, hw, c, s, cb[b], sb[b])
            if t == np.inf:
                continue
            eb[m], ed[m], ei[m] = b, t, i
            m += 1
    key = eb[:m] * 1.0e5 + np.minimum(ed[:m], 9.0e4)
    order = np.argsort(key)
    total, seen, infov = np.zeros(n), np.zeros(n), np.zeros(n)
    lo_q = np.empty(64)
    hi_q = np.empty(64)
    d_q = np.empty(64)
    j = 0
    while j < m:
        b = eb[order[j]]
        nq = 0                                   # boxes met so far along this bin's ray
        while j < m and eb[order[j]] == b:
            e = order[j]
            i = ei[e]
            d = max(ed[e], 0.05)
            a0, a1 = zlo[i] / d, zhi[i] / d      # the box's elevations (tangents) here
            total[i] += 1
            if in_fov[b]:
                infov[i] += 1
                if ed[e] <= static[b] * (1.0 + _EPS) + _EPS:
                    seen[i] += 1.0 - _covered(a0, a1, lo_q, hi_q, d_q, nq, ed[e])
            if nq < 64:
                lo_q[nq], hi_q[nq], d_q[nq] = a0, a1, ed[e]
                nq += 1
            j += 1
    for i in range(n):
        if inside[i] or total[i] == 0:
            _narrow_or_inside(boxes, i, inside[i], depth, in_fov, vis_out, fov_out)
        else:
            vis_out[i] = seen[i] / total[i]
            fov_out[i] = infov[i] / total[i]


@numba.njit(cache=True)
def _covered(a0, a1, lo_q, hi_q, d_q, nq, d):
    """Share of [a0, a1] covered by the union of the intervals of the boxes strictly in
    front (depth below d, beyond the tie tolerance)."""
    if a1 <= a0:
        return 0.0
    # clip, then merge by increasing low end (few intervals: insertion order is fine)
    idx = np.argsort(lo_q[:nq])
    cov, cur_lo, cur_hi = 0.0, 0.0, 0.0
    open_ = False
    for q in idx:
        if d_q[q] * (1.0 + _EPS) + _EPS >= d:    # not in front (or the box's own depth)
            continue
        lo, hi = max(lo_q[q], a0), min(hi_q[q], a1)
        if hi <= lo:
            continue
        if not open_ or lo > cur_hi:
            if open_:
                cov += cur_hi - cur_lo
            cur_lo, cur_hi, open_ = lo, hi, True
        elif hi > cur_hi:
            cur_hi = hi
    if open_:
        cov += cur_hi - cur_lo
    return min(cov / (a1 - a0), 1.0)


@numba.njit(cache=True)
def _sensor_frame_kernel(xyz, lwh, yaw, pose, segs_world, cb, sb, in_fov, heights):
    """World-frame truth boxes and occluder edges into the sensor frame, then visibility
    (with the boxes' heights, `_kernel_height`, or in BEV, `_kernel`).

    Returns (xyz_s (N,3), yaw_s (N,), range (N,) BEV [m], visible (N,), in_fov (N,))."""
    n = xyz.shape[0]
    ego_yaw = math.atan2(pose[1, 0], pose[0, 0])
    xyz_s = np.empty((n, 3))
    yaw_s = np.empty(n)
    r = np.empty(n)
    boxes = np.empty((n, 5))
    for i in range(n):
        d0, d1, d2 = xyz[i, 0] - pose[0, 3], xyz[i, 1] - pose[1, 3], xyz[i, 2] - pose[2, 3]
        for j in range(3):  # Rᵀ (p − t)
            xyz_s[i, j] = pose[0, j] * d0 + pose[1, j] * d1 + pose[2, j] * d2
        yaw_s[i] = _wrap(yaw[i] - ego_yaw)
        r[i] = math.hypot(xyz_s[i, 0], xyz_s[i, 1])
        boxes[i, 0], boxes[i, 1] = xyz_s[i, 0], xyz_s[i, 1]
        boxes[i, 2], boxes[i, 3], boxes[i, 4] = lwh[i, 0], lwh[i, 1], yaw_s[i]
    segs = np.empty_like(segs_world)
    for e in range(segs_world.shape[0]):
        for k in (0, 2):
            d0, d1 = segs_world[e, k] - pose[0, 3], segs_world[e, k + 1] - pose[1, 3]
            segs[e, k] = pose[0, 0] * d0 + pose[1, 0] * d1
            segs[e, k + 1] = pose[0, 1] * d0 + pose[1, 1] * d1
    vis = np.empty(n)
    fov = np.empty(n)
    if heights:
        zlo = np.empty(n)
        zhi = np.empty(n)
        for i in range(n):
            zlo[i] = xyz_s[i, 2] - 0.5 * lwh[i, 2]
            zhi[i] = xyz_s[i, 2] + 0.5 * lwh[i, 2]
        _kernel_height(boxes, zlo, zhi, segs, cb, sb, in_fov, vis, fov)
    else:
        _kernel(boxes, segs, cb, sb, in_fov, vis, fov)
    return xyz_s, yaw_s, r, vis, fov


def sensor_frame_visibility(xyz, lwh, yaw, ego_pose, segments_world, n_bins: int = 1440,
                            fov_deg: float = 360.0, fov_centre_deg: float = 0.0,
                            heights: bool = False):
    """Truth boxes (world) seen from the ego's LiDAR (4x4 LiDAR->world pose): returns
    (xyz (N,3) and yaw (N,) in the LiDAR frame, BEV range (N,) [m], visible, in_fov).
    heights: the LiDAR sees over lower boxes (else BEV: every box occludes to the sky)."""
    f = np.float64
    return _sensor_frame_kernel(
        np.ascontiguousarray(xyz, f).reshape(-1, 3), np.ascontiguousarray(lwh, f).reshape(-1, 3),
        np.ascontiguousarray(yaw, f).reshape(-1), np.ascontiguousarray(ego_pose, f),
        np.ascontiguousarray(segments_world, f).reshape(-1, 4),
        *_bins(int(n_bins), float(fov_deg), float(fov_centre_deg)), bool(heights))


@functools.lru_cache(maxsize=16)
def _bins(n_bins: int, fov_deg: float, fov_centre_deg: float = 0.0):
    """cos, sin of the bin-centre angles and their in-FOV mask (cached: trig per bin); the
    field of view is fov_deg wide around the bearing fov_centre_deg (CCW from +x)."""
    ang = -math.pi + (np.arange(n_bins) + 0.5) * (2.0 * math.pi / n_bins)
    off = (ang - math.radians(fov_centre_deg) + math.pi) % (2.0 * math.pi) - math.pi
    return np.cos(ang), np.sin(ang), np.abs(off) <= math.radians(fov_deg) / 2.0 + 1e-12


def polygon_segments(polygons) -> np.ndarray:
    """(E,4) edges x0, y0, x1, y1 of closed BEV polygons (each (K,2), either orientation)."""
    segs = []
    for p in polygons:
        p = np.asarray(p, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
            raise ValueError(f"occluder polygon: expected (K,2) vertices, got shape {p.shape}")
        segs.append(np.hstack([p, np.roll(p, -1, axis=0)]))
    return np.vstack(segs) if segs else np.zeros((0, 4))


def visibility(boxes: np.ndarray, segments: np.ndarray, n_bins: int = 1440,
               fov_deg: float = 360.0) -> tuple[np.ndarray, np.ndarray]:
    """(visible, in_fov) fractions of boxes seen from the origin looking along +x.

    boxes (N,5) x, y, length, width, yaw in the sensor frame [m, rad]; segments (E,4) occluder
    edges in the same frame. visible counts only the part inside the FOV."""
    boxes = np.ascontiguousarray(boxes, dtype=np.float64).reshape(-1, 5)
    segments = np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)
    vis = np.empty(boxes.shape[0])
    fov = np.empty(boxes.shape[0])
    _kernel(boxes, segments, *_bins(int(n_bins), float(fov_deg)), vis, fov)
    return vis, fov


def visible_fraction(ego_xy, boxes: np.ndarray, occluder_polygons=(), n_bins: int = 1440,
                     fov_deg: float = 360.0, ego_yaw: float = 0.0) -> np.ndarray:
    """(N,) visible fraction of world-frame boxes (N,5: x, y, l, w, yaw) seen from ego_xy.

    The FOV is centred on the heading ego_yaw [rad]; occluder_polygons are (K,2) world BEV
    polygons."""
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 5)
    c, s = math.cos(ego_yaw), math.sin(ego_yaw)
    rot = np.array([[c, s], [-s, c]])  # world -> sensor: Rᵀ (p - t)
    local = boxes.copy()
    local[:, :2] = (boxes[:, :2] - np.asarray(ego_xy, dtype=np.float64)) @ rot.T
    local[:, 4] = boxes[:, 4] - ego_yaw
    segs = polygon_segments(occluder_polygons)
    if segs.size:
        e = np.asarray(ego_xy, dtype=np.float64)
        segs = np.hstack([(segs[:, :2] - e) @ rot.T, (segs[:, 2:] - e) @ rot.T])
    return visibility(local, segs, n_bins, fov_deg)[0]
