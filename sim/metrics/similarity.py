"""BEV similarity between truth boxes and track boxes, the dataset's half of TrackEval.

TrackEval's metrics only see a similarity matrix per frame and match at similarity >= 0.5.
The testbed supplies two similarities in the bird's-eye view (x, y in the world frame):

- ``"center"``: centre distance d mapped to max(0, 1 - d / 4 m), so the 0.5 threshold is a
  2 m gate (the nuScenes convention) and MOTP reads as 1 - mean distance / 4 m.
- ``"iou"``: rotated BEV IoU of the (l, w, yaw) rectangles, computed exactly and vectorised
  over box pairs (no shapely): the intersection of two convex quadrilaterals is the convex
  polygon spanned by the corners of each inside the other plus the edge crossings; its
  vertices are ordered by angle around their centroid and measured with the shoelace formula.
"""
from __future__ import annotations

import numpy as np

CENTER_SCALE_M = 4.0   # similarity 0 at this centre distance; 0.5 at half of it  [m]
SIMILARITIES = ("center", "iou")
_EPS = 1e-9


def center_similarity(xy_a: np.ndarray, xy_b: np.ndarray,
                      scale: float = CENTER_SCALE_M) -> np.ndarray:
    """(N,2), (M,2) BEV centres -> (N,M) max(0, 1 - d / scale)."""
    d = np.linalg.norm(xy_a[:, None, :2] - xy_b[None, :, :2], axis=-1)
    return np.maximum(0.0, 1.0 - d / scale)


def box_corners(xy: np.ndarray, lw: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(K,2) centres, (K,2) length/width, (K,) yaw -> (K,4,2) corners, counter-clockwise."""
    sx = np.array([0.5, -0.5, -0.5, 0.5])
    sy = np.array([0.5, 0.5, -0.5, -0.5])
    lx = sx[None, :] * lw[:, :1]                      # (K,4) corner offsets in the box frame
    ly = sy[None, :] * lw[:, 1:2]
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    return np.stack([xy[:, :1] + c * lx - s * ly, xy[:, 1:2] + s * lx + c * ly], axis=-1)


def _inside(points: np.ndarray, xy: np.ndarray, lw: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(P,K,2) points, one box per row P -> (P,K) point lies in (or on) the box."""
    d = points - xy[:, None, :]
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    lx = c * d[..., 0] + s * d[..., 1]                # rotate into the box frame
    ly = -s * d[..., 0] + c * d[..., 1]
    return (np.abs(lx) <= lw[:, None, 0] / 2 + 1e-7) & (np.abs(ly) <= lw[:, None, 1] / 2 + 1e-7)


def _edge_crossings(ca: np.ndarray, cb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Crossings of every edge of A with every edge of B: (P,16,2) points, (P,16) valid."""
    a0, a1 = ca[:, :, None, :], np.roll(ca, -1, axis=1)[:, :, None, :]   # (P,4,1,2)
    b0, b1 = cb[:, None, :, :], np.roll(cb, -1, axis=1)[:, None, :, :]   # (P,1,4,2)
    r, q = a1 - a0, b1 - b0
    denom = r[..., 0] * q[..., 1] - r[..., 1] * q[..., 0]               # r x q
    w = b0 - a0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[..., 0] * q[..., 1] - w[..., 1] * q[..., 0]) / denom     # along A's edge
        u = (w[..., 0] * r[..., 1] - w[..., 1] * r[..., 0]) / denom     # along B's edge
    ok = (np.abs(denom) > _EPS) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    pts = a0 + np.where(ok, t, 0.0)[..., None] * r
    p = ca.shape[0]
    return pts.reshape(p, 16, 2), ok.reshape(p, 16)


def _polygon_area(points: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Area of the convex hull-ordered valid points of each row: (P,K,2), (P,K) -> (P,)."""
    k = valid.sum(axis=1)
    w = valid[..., None]
    centroid = (points * w).sum(axis=1) / np.maximum(k, 1)[:, None]
    d = points - centroid[:, None, :]
    ang = np.where(valid, np.arctan2(d[..., 1], d[..., 0]), np.inf)    # invalid ones sort last
    order = np.argsort(ang, axis=1)
    # pad the tail with copies of the last valid vertex: zero-length edges add no area
    j = np.minimum(np.arange(points.shape[1])[None, :], np.maximum(k - 1, 0)[:, None])
    idx = np.take_along_axis(order, j, axis=1)
    pts = np.take_along_axis(points, idx[..., None], axis=1)
    nxt = np.roll(pts, -1, axis=1)
    area = 0.5 * np.abs((pts[..., 0] * nxt[..., 1] - nxt[..., 0] * pts[..., 1]).sum(axis=1))
    return np.where(k >= 3, area, 0.0)


def pair_iou(xy_a, lw_a, yaw_a, xy_b, lw_b, yaw_b) -> np.ndarray:
    """Rotated BEV IoU of aligned box pairs: row i of a with row i of b -> (P,)."""
    out = np.zeros(xy_a.shape[0])
    # only pairs whose circumscribed circles overlap can intersect
    reach = 0.5 * (np.hypot(lw_a[:, 0], lw_a[:, 1]) + np.hypot(lw_b[:, 0], lw_b[:, 1]))
    near = np.nonzero(np.linalg.norm(xy_a[:, :2] - xy_b[:, :2], axis=1) < reach)[0]
    if near.size == 0:
        return out
    ca = box_corners(xy_a[near, :2], lw_a[near, :2], yaw_a[near])
    cb = box_corners(xy_b[near, :2], lw_b[near, :2], yaw_b[near])
    # and boxes whose axis-aligned bounds do not overlap do not either (neighbouring lanes)
    lo_a, hi_a, lo_b, hi_b = ca.min(axis=1), ca.max(axis=1), cb.min(axis=1), cb.max(axis=1)
    hit = np.all((lo_a <= hi_b) & (lo_b <= hi_a), axis=1)
    near, ca, cb = near[hit], ca[hit], cb[hit]
    if near.size == 0:
        return out
    pa, la, ya = xy_a[near, :2], lw_a[near, :2], yaw_a[near]
    pb, lb, yb = xy_b[near, :2], lw_b[near, :2], yaw_b[near]
    cross, cross_ok = _edge_crossings(ca, cb)
    pts = np.concatenate([ca, cb, cross], axis=1)                       # (P,24,2)
    ok = np.concatenate([_inside(ca, pb, lb, yb), _inside(cb, pa, la, ya), cross_ok], axis=1)
    inter = _polygon_area(pts, ok)
    union = la[:, 0] * la[:, 1] + lb[:, 0] * lb[:, 1] - inter
    out[near] = np.clip(inter / np.maximum(union, _EPS), 0.0, 1.0)
    return out


def bev_iou(xy_a, lw_a, yaw_a, xy_b, lw_b, yaw_b) -> np.ndarray:
    """Rotated BEV IoU, (N,·) boxes vs (M,·) boxes -> (N,M); exact for rectangles."""
    n, m = xy_a.shape[0], xy_b.shape[0]
    ia, ib = np.repeat(np.arange(n), m), np.tile(np.arange(m), n)
    return pair_iou(xy_a[ia], lw_a[ia], yaw_a[ia], xy_b[ib], lw_b[ib], yaw_b[ib]).reshape(n, m)


def pair_similarity(kind: str, xy_a, lw_a, yaw_a, xy_b, lw_b, yaw_b) -> np.ndarray:
    """The chosen BEV similarity of aligned pairs (row i of a with row i of b) -> (P,)."""
    if kind == "center":
        d = np.linalg.norm(xy_a[:, :2] - xy_b[:, :2], axis=1)
        return np.maximum(0.0, 1.0 - d / CENTER_SCALE_M)
    if kind == "iou":
        return pair_iou(xy_a, lw_a, yaw_a, xy_b, lw_b, yaw_b)
    raise ValueError(f"similarity: expected one of {list(SIMILARITIES)}, got {kind!r}")


def similarity_matrix(kind: str, xy_a, lw_a, yaw_a, xy_b, lw_b, yaw_b) -> np.ndarray:
    """The chosen BEV similarity between truth boxes (a) and track boxes (b), (N,M) in [0,1]."""
    if kind == "center":
        return center_similarity(xy_a, xy_b)
    if kind == "iou":
        return bev_iou(xy_a, lw_a, yaw_a, xy_b, lw_b, yaw_b)
    raise ValueError(f"similarity: expected one of {list(SIMILARITIES)}, got {kind!r}")
