"""KITTI 3D MOT evaluation (Car): AB3DMOT's sAMOTA, AMOTA, AMOTP and CLEAR on 3D IoU, and HOTA
on 3D IoU.

**AB3DMOT's evaluation**, written here after its ``scripts/KITTI/evaluate.py`` (github
xinshuoweng/AB3DMOT, 61f3bd7; the KITTI devkit's CLEAR evaluation with 3D IoU and a recall
sweep), reproducing its numbers to 0.01 (tests/sim/kitti/test_eval3d.py against figures its
own code printed, tests/sim/data/ab3dmot_eval3d.json):

- **similarity**: the 3D IoU of two KITTI camera boxes (``iou3d``): the rotated bird's-eye
  footprints' intersection (x-z plane, convex polygon clipping) times the overlap of their
  vertical extents [y - h, y] (y is the bottom, pointing down), over the union of the volumes.
  A label box and a track box match when 1 - IoU <= 1 - threshold (0.25, 0.5 or 0.7).
- **per frame**: Hungarian assignment minimising the summed 1 - IoU over the pairs that pass
  the threshold (the others cost 1e9). Label rows Car and Van (type containing "car" or "van"),
  DontCare rows as regions; track rows of those types. A label box is *ignored* when it is a
  Van, occluded > 2 or truncated > 0 (its match, if any, is neither TP nor FP; a miss is no
  FN); an unmatched track box is *ignored* when it is a Van, its 2D box is <= 25 px tall, or
  more than half of its 2D box's area lies in one DontCare region (2D, KITTI has no 3D DontCare
  boxes) — and it was never matched before in this evaluation (AB3DMOT's ``valid`` flag lives
  on the loaded box and is never reset between the passes below; kept, it changes FP counts
  of later passes).
- **counts**: TP counts every match (ignored label boxes too), FN the unmatched non-ignored
  label boxes, FP the unmatched non-ignored track boxes; MOTA = 1 - (FN + FP + IDSW) / GT over
  the non-ignored label boxes, MOTP = mean IoU of the TPs; IDSW, Frag and MT/PT/ML per label
  trajectory as the KITTI devkit counts them.
- **recall sweep**: a track's score is the mean of its rows' scores (column 18; -1 without);
  a pass at score threshold s keeps the tracks whose mean is >= s. A first pass keeps all and
  collects the scores of its TPs; ``_thresholds`` picks, from them sorted high to low, the
  score at which the recall TP / (TP + FN) reaches each of 1/40 ... 40/40 (AB3DMOT's
  getThresholds, 41 sample points with the 0 dropped). A pass per threshold gives MOTA, MOTP
  and sMOTA_r = clip(1 - (FN + FP + IDSW - (1 - r) GT) / (r GT), 0, 1) at its recall r;
  **sAMOTA, AMOTA, AMOTP** are their sums over the passes / 40 (recall points a tracker never
  reaches count 0). **MOTA, MOTP, IDSW, Frag, FP, FN** are those of a last pass at the sweep's
  threshold with the highest MOTA (all tracks when none is above 0), as AB3DMOT prints them.

**HOTA on 3D IoU**: TrackEval's HOTA (the pinned dependency the 2D evaluation uses) on TrackEval's
own Kitti2DBox preprocessing with the 3D IoU as similarity: Van and occluded > 2 / truncated
label boxes are distractors whose track boxes matched at IoU >= 0.5 are removed, unmatched
track boxes under 25 px or > 50 % in a DontCare region are removed. HOTA, DetA, AssA, LocA are
averaged over its 19 thresholds alpha = 0.05 ... 0.95; HOTA(alpha) at 0.25, 0.5, 0.7 is the curve
at those thresholds. AB3DMOT's repository has no HOTA (no TrackEval copy on any branch), so
this part is checked against TrackEval itself: on 2D box IoU the same path gives `robmot
eval`'s HOTA exactly.

Results files need a 3D box per scored row (h, w, l > 0, a location other than KITTI's
-1000 placeholder, rotation_y other than -10): a file without them (the authors' C++ writes its
LiDAR centre and -1 in the size columns) is refused naming file and line.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numba
import numpy as np

from sim.base.errors import InputFormatError, UserError
from sim.io import vendored
from sim.io.kitti import read_sequence, sequence_files, sequence_name
from sim.kitti.splits import label_sequences, resolve_split

if TYPE_CHECKING:
    from pathlib import Path

    from numpy.typing import ArrayLike

    from sim.io.kitti import KittiSequence

THRESHOLDS = (0.25, 0.5, 0.7)
RECALL_POINTS = 40              # AB3DMOT's num_sample_pts = 41, the recall 0 dropped
MAX_OCCLUSION = 2
MAX_TRUNCATION = 0
MIN_HEIGHT_PX = 25
DONTCARE_SHARE = 0.5
HOTA_ALPHAS = (0.25, 0.5, 0.7)
_FIRST_PASS_THRESHOLD = -10000.0    # AB3DMOT's compute3rdPartyMetrics default: keep all
_GATED = 1e9
_ON_EDGE = 1e-9
RATES = ("sAMOTA", "AMOTA", "AMOTP", "MOTA", "MOTP", "MT", "PT", "ML", "recall", "precision",
         "HOTA", "DetA", "AssA", "LocA") + tuple(f"HOTA({a})" for a in HOTA_ALPHAS)
SIMILARITY = ("3D IoU of KITTI camera boxes (rotated bird's-eye footprint intersection x "
              "height overlap)")


# ----------------------------------------------------------------------------------------
# 3D IoU

@numba.njit(cache=True)
def _footprint(h: float, w: float, ln: float, x: float, z: float, ry: float,
               out: np.ndarray) -> None:
    """The bottom face's corners (x, z), counter-clockwise in AB3DMOT's order (its corners
    3, 2, 1, 0 of Box3D.box2corners3d_camcoord)."""
    c, s = np.cos(ry), np.sin(ry)
    xs = (-ln / 2, -ln / 2, ln / 2, ln / 2)
    zs = (w / 2, -w / 2, -w / 2, w / 2)
    for i in range(4):
        out[i, 0] = c * xs[i] + s * zs[i] + x
        out[i, 1] = -s * xs[i] + c * zs[i] + z


@numba.njit(cache=True)
def _intersection_area(p: np.ndarray, q: np.ndarray, buf_a: np.ndarray,
                       buf_b: np.ndarray) -> float:
    """Area of convex polygon p (4 x 2) clipped by convex polygon q (4 x 2), both
    counter-clockwise: Sutherland-Hodgman, then the shoelace formula. A point within _ON_EDGE
    (m^2 of cross product, ~1e-9 m) of a clip edge counts as inside: coincident edges (a box
    against itself) would otherwise be cut at nearly parallel lines by rounding noise
    (AB3DMOT's strict test returns garbage there; elsewhere the two agree to 1e-9)."""
    n = 4
    for i in range(4):
        buf_a[i, 0] = p[i, 0]
        buf_a[i, 1] = p[i, 1]
    src, dst = buf_a, buf_b
    c1x, c1y = q[3, 0], q[3, 1]
    for j in range(4):
        c2x, c2y = q[j, 0], q[j, 1]
        m = 0
        sx, sy = src[n - 1, 0], src[n - 1, 1]
        s_in = (c2x - c1x) * (sy - c1y) - (c2y - c1y) * (sx - c1x) > -_ON_EDGE
        for k in range(n):
            ex, ey = src[k, 0], src[k, 1]
            e_in = (c2x - c1x) * (ey - c1y) - (c2y - c1y) * (ex - c1x) > -_ON_EDGE
            if e_in != s_in:
                dcx, dcy = c1x - c2x, c1y - c2y
                dpx, dpy = sx - ex, sy - ey
                n1 = c1x * c2y - c1y * c2x
                n2 = sx * ey - sy * ex
                den = dcx * dpy - dcy * dpx
                if den != 0.0:
                    dst[m, 0] = (n1 * dpx - n2 * dcx) / den
                    dst[m, 1] = (n1 * dpy - n2 * dcy) / den
                elif e_in:          # parallel (coincident edges, rounding): s is on the line
                    dst[m, 0], dst[m, 1] = sx, sy
                else:               # e is on the line
                    dst[m, 0], dst[m, 1] = ex, ey
                m += 1
            if e_in:
                dst[m, 0] = ex
                dst[m, 1] = ey
                m += 1
            sx, sy, s_in = ex, ey, e_in
        if m == 0:
            return 0.0
        src, dst = dst, src
        n = m
        c1x, c1y = c2x, c2y
    area = 0.0
    for k in range(n):
        k2 = (k + 1) % n
        area += src[k, 0] * src[k2, 1] - src[k, 1] * src[k2, 0]
    return abs(area) * 0.5


@numba.njit(cache=True)
def _iou3d(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    n, m = a.shape[0], b.shape[0]
    out = np.zeros((n, m))
    fa = np.empty((n, 4, 2))
    fb = np.empty((m, 4, 2))
    for i in range(n):
        _footprint(a[i, 0], a[i, 1], a[i, 2], a[i, 3], a[i, 5], a[i, 6], fa[i])
    for j in range(m):
        _footprint(b[j, 0], b[j, 1], b[j, 2], b[j, 3], b[j, 5], b[j, 6], fb[j])
    buf_a = np.empty((16, 2))
    buf_b = np.empty((16, 2))
    for i in range(n):
        ra = 0.5 * np.hypot(a[i, 1], a[i, 2])
        for j in range(m):
            rb = 0.5 * np.hypot(b[j, 1], b[j, 2])
            if np.hypot(a[i, 3] - b[j, 3], a[i, 5] - b[j, 5]) > ra + rb + 1e-9:
                continue                      # footprints' circumcircles apart
            height = min(a[i, 4], b[j, 4]) - max(a[i, 4] - a[i, 0], b[j, 4] - b[j, 0])
            if height <= 0.0:
                continue
            inter = _intersection_area(fa[i], fb[j], buf_a, buf_b) * height
            union = a[i, 1] * a[i, 2] * a[i, 0] + b[j, 1] * b[j, 2] * b[j, 0] - inter
            if union > 0.0:
                out[i, j] = inter / union
    return out


def iou3d(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """3D IoU of KITTI camera boxes: a (n, 7) and b (m, 7) rows of h, w, l, x, y, z,
    rotation_y (x y z the bottom centre, y down) -> (n, m)."""
    a = np.ascontiguousarray(a, dtype=np.float64).reshape(-1, 7)
    b = np.ascontiguousarray(b, dtype=np.float64).reshape(-1, 7)
    return _iou3d(a, b)


def _boxes7(seq: KittiSequence, rows: np.ndarray) -> np.ndarray:
    return np.column_stack([seq.hwl[rows], seq.xyz_cam[rows], seq.rotation_y[rows]])


def _overlap_share(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection of 2D boxes a (n, 4) and b (k, 4) over a's area (AB3DMOT's boxoverlap
    criterion "a"; 0 where they do not overlap) -> (n, k)."""
    w = np.minimum(a[:, None, 2], b[None, :, 2]) - np.maximum(a[:, None, 0], b[None, :, 0])
    h = np.minimum(a[:, None, 3], b[None, :, 3]) - np.maximum(a[:, None, 1], b[None, :, 1])
    area = ((a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1]))[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        share = (w * h) / area
    return np.where((w > 0) & (h > 0), share, 0.0)


# ----------------------------------------------------------------------------------------
# one sequence, prepared

@dataclass
class _Frame:
    g: np.ndarray          # label rows (indices into the sequence's label arrays)
    t: np.ndarray          # track rows
    iou: np.ndarray        # (len(g), len(t)) 3D IoU


@dataclass
class _Sequence:
    name: str
    frames: list[Any]           # _Frame per frame 0..n-1
    g_id: np.ndarray
    g_frame: np.ndarray
    g_ignored: np.ndarray  # Van, occluded > 2 or truncated > 0
    t_id: np.ndarray
    t_ignorable: np.ndarray    # Van, <= 25 px tall, or > 50 % in a DontCare region
    t_track: np.ndarray    # per row, the index of its track
    t_sum: np.ndarray      # per track, the sum of its rows' scores (frame by frame)
    t_count: np.ndarray    # per track, its rows
    raw: dict[str, Any]              # TrackEval raw data for the HOTA


def _is_car_or_van(types: np.ndarray) -> np.ndarray:
    low = np.char.lower(types.astype(str))
    return (np.char.find(low, "car") >= 0) | (np.char.find(low, "van") >= 0)


def _line(path: str | Path, row: int) -> int:
    # imported here, not at the top: start-up (loads charset_normalizer)
    from sim.kitti.evaluate import _line_of_row

    return _line_of_row(path, row)


def prepare_sequence(name: str, labels: KittiSequence,
                     tracks: Any,   # KittiSequence, or None: no file
                     n_frames: int) -> _Sequence:
    """One sequence's label and track rows (KittiSequence, tracks may be None = no file)
    prepared for the evaluation: per-frame 3D IoU, ignore flags, track scores."""
    lab = labels
    dc = np.char.lower(lab.type.astype(str)) == "dontcare"
    g_rows = np.flatnonzero(_is_car_or_van(lab.type) & ~dc & (lab.track_id >= 0))
    g_van = np.char.lower(lab.type[g_rows].astype(str)) == "van"
    g_ignored = (g_van | (lab.occluded[g_rows] > MAX_OCCLUSION)
                 | (lab.truncated[g_rows] > MAX_TRUNCATION))
    g_box = _boxes7(lab, g_rows)
    g_frame = lab.frame[g_rows]
    dc_rows = np.flatnonzero(dc)
    if tracks is None or not len(tracks):
        t_rows = np.zeros(0, np.int64)
    else:
        t_type = np.char.lower(tracks.type.astype(str))
        t_rows = np.flatnonzero(_is_car_or_van(tracks.type) & (t_type != "dontcare"))
        _check_3d(tracks, t_rows)
    if len(t_rows):
        t_frame = tracks.frame[t_rows]
        t_id = tracks.track_id[t_rows]
        t_box = _boxes7(tracks, t_rows)
        t_2d = tracks.bbox2d[t_rows]
        t_van = np.char.lower(tracks.type[t_rows].astype(str)) == "van"
        score = tracks.score[t_rows] if tracks.has_score else np.full(len(t_rows), -1.0)
        t_track = np.unique(t_id, return_inverse=True)[1].reshape(-1)
        # AB3DMOT sums a track's scores frame by frame (file order within a frame)
        by_frame = np.argsort(t_frame, kind="stable")
        t_sum = _ordered_sums(t_track[by_frame], score[by_frame], int(t_track.max()) + 1)
        t_count = np.bincount(t_track).astype(np.int64)
    else:
        t_frame = t_id = np.zeros(0, np.int64)
        t_box, t_2d = np.zeros((0, 7)), np.zeros((0, 4))
        t_van = np.zeros(0, bool)
        t_track, t_sum, t_count = np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
    t_small = np.abs(t_2d[:, 1] - t_2d[:, 3]) <= MIN_HEIGHT_PX
    t_in_dc = np.zeros(len(t_rows), bool)
    frames = []
    g_by_f = _group(g_frame, n_frames)
    t_by_f = _group(t_frame, n_frames)
    dc_by_f = _group(lab.frame[dc_rows], n_frames)
    for f in range(n_frames):
        gi, ti = g_by_f[f], t_by_f[f]
        if len(ti) and len(dc_by_f[f]):
            share = _overlap_share(t_2d[ti], lab.bbox2d[dc_rows[dc_by_f[f]]])
            t_in_dc[ti] = (share > DONTCARE_SHARE).any(axis=1)
        iou = iou3d(g_box[gi], t_box[ti]) if len(gi) and len(ti) else np.zeros((len(gi), len(ti)))
        frames.append(_Frame(gi, ti, iou))
    raw = _hota_raw(n_frames, g_by_f, lab.track_id[g_rows], g_van, lab.truncated[g_rows],
                    lab.occluded[g_rows], lab.bbox2d[g_rows], dc_by_f, lab.bbox2d[dc_rows],
                    t_by_f, t_id, t_van, t_2d, frames)
    return _Sequence(name, frames, lab.track_id[g_rows], g_frame, g_ignored, t_id,
                     t_van | t_small | t_in_dc, t_track, t_sum, t_count, raw)


@numba.njit(cache=True)
def _ordered_sums(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """Per index, the left-to-right float sum of its values (Python's sum, in order)."""
    out = np.zeros(n)
    for k in range(index.shape[0]):
        out[index[k]] += values[k]
    return out


@numba.njit(cache=True)
def _repeated_sums(v: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Per track, v added to itself count times from 0, one by one (AB3DMOT's sum over a
    track's rows once every row holds the track's mean)."""
    out = np.zeros(v.shape[0])
    for i in range(v.shape[0]):
        acc = 0.0
        for _ in range(count[i]):
            acc += v[i]
        out[i] = acc
    return out


def _group(frame: np.ndarray, n_frames: int) -> list[Any]:
    order = np.argsort(frame, kind="stable")
    bounds = np.searchsorted(frame[order], np.arange(n_frames + 1))
    return [order[bounds[f]:bounds[f + 1]] for f in range(n_frames)]


def _check_3d(tracks: KittiSequence, rows: np.ndarray) -> None:
    """A row scored in 3D needs a 3D box: h, w, l > 0, a location, a rotation."""
    hwl, xyz, ry = tracks.hwl[rows], tracks.xyz_cam[rows], tracks.rotation_y[rows]
    bad = ((hwl <= 0).any(axis=1) | (xyz == -1000).any(axis=1) | (ry == -10)
           | ~np.isfinite(hwl).all(axis=1) | ~np.isfinite(xyz).all(axis=1) | ~np.isfinite(ry))
    if bad.any():
        r = int(rows[np.flatnonzero(bad)[0]])
        h, w, ln = tracks.hwl[r]
        raise InputFormatError(
            tracks.path, _line(tracks.path, r),
            f"no 3D box for the 3D evaluation (h w l = {h:g} {w:g} {ln:g}, rotation_y = "
            f"{tracks.rotation_y[r]:g}): columns 11-17 must hold the box's size > 0, its "
            "camera-frame bottom centre and rotation_y (--similarity 2d scores 2D boxes only)")


# ----------------------------------------------------------------------------------------
# AB3DMOT's passes

@dataclass
class _All:
    """The prepared sequences end to end: rows and frames numbered globally."""
    frames: list[Any]               # _Frame per (sequence, frame), global row indices
    g_ignored: np.ndarray
    g_traj_order: np.ndarray   # label rows by (sequence, label id, frame)
    g_traj_start: np.ndarray   # where each label trajectory starts in g_traj_order (+ end)
    t_frame: np.ndarray        # per track row, its global frame
    t_track: np.ndarray        # per track row, its global track
    t_ignorable: np.ndarray
    t_sum: np.ndarray          # per track
    t_count: np.ndarray


def _combine(seqs: Sequence[_Sequence]) -> _All:
    frames, g_ign, g_key, g_fr, t_fr, t_tr, t_ign, t_sum, t_cnt = ([] for _ in range(9))
    g_off = t_off = k_off = f_off = 0
    for si, s in enumerate(seqs):
        for f, fr in enumerate(s.frames):
            frames.append(_Frame(fr.g + g_off, fr.t + t_off, fr.iou))
            t_fr.append(np.full(len(fr.t), f_off + f, np.int64))
            g_fr.append(np.full(len(fr.g), f_off + f, np.int64))
        tr = np.empty(len(s.t_track), np.int64)
        tr[:] = s.t_track + k_off
        t_tr.append(tr)
        t_ign.append(s.t_ignorable)
        t_sum.append(s.t_sum)
        t_cnt.append(s.t_count)
        g_ign.append(s.g_ignored)
        g_key.append(np.stack([np.full(len(s.g_id), si), s.g_id], axis=1))
        g_off += len(s.g_id)
        t_off += len(s.t_track)
        k_off += len(s.t_count)
        f_off += len(s.frames)
    cat: Callable[[list[Any], Any], np.ndarray] = (  # noqa: E731
        lambda xs, dt: np.concatenate(xs).astype(dt) if xs else np.zeros(0, dt))
    key = np.concatenate(g_key) if g_key else np.zeros((0, 2), np.int64)
    g_frame = np.zeros(g_off, np.int64)
    for fr, gf in zip(frames, g_fr, strict=False):
        g_frame[fr.g] = gf
    t_frame = np.zeros(t_off, np.int64)
    for fr, tf in zip(frames, t_fr, strict=False):
        t_frame[fr.t] = tf
    order = np.lexsort((g_frame, key[:, 1], key[:, 0]))
    k = key[order]
    starts = np.flatnonzero(np.r_[True, (k[1:] != k[:-1]).any(axis=1)]) if len(k) else \
        np.zeros(0, np.int64)
    t_track = np.zeros(t_off, np.int64)
    t_ignorable = np.zeros(t_off, bool)
    off = 0
    for tr, ig in zip(t_tr, t_ign, strict=False):
        t_track[off:off + len(tr)] = tr
        t_ignorable[off:off + len(tr)] = ig
        off += len(tr)
    return _All(frames, cat(g_ign, bool), order.astype(np.int64),
                np.r_[starts, len(k)].astype(np.int64), t_frame, t_track, t_ignorable,
                cat(t_sum, float), cat(t_cnt, np.int64))


@numba.njit(cache=True)
def _trajectory_counts(order: np.ndarray, starts: np.ndarray, assign: np.ndarray,
                       ignored: np.ndarray) -> tuple[int, int, int, int, int, int]:
    """IDSW, Frag, MT, PT, ML and the label trajectories not ignored throughout, as the KITTI
    devkit (and AB3DMOT's evaluate.py) count them over each label trajectory's frames."""
    idsw = frag = mt = pt = ml = n_traj = 0
    for k in range(starts.shape[0] - 1):
        a, b = starts[k], starts[k + 1]
        n = b - a
        all_ign = True
        all_none = True
        for i in range(a, b):
            if not ignored[order[i]]:
                all_ign = False
            if assign[order[i]] != -1:
                all_none = False
        if all_ign:
            continue
        n_traj += 1
        if all_none:
            ml += 1
            continue
        g0 = assign[order[a]]
        last_id = g0
        tracked = 1 if g0 >= 0 else 0
        n_ign = 0
        for i in range(a, b):
            if ignored[order[i]]:
                n_ign += 1
        f = 0
        for f in range(1, n):
            gf = assign[order[a + f]]
            gp = assign[order[a + f - 1]]
            if ignored[order[a + f]]:
                last_id = -1
                continue
            if last_id != gf and last_id != -1 and gf != -1 and gp != -1:
                idsw += 1
            if f < n - 1:
                gn = assign[order[a + f + 1]]
                if gp != gf and last_id != -1 and gf != -1 and gn != -1:
                    frag += 1
            if gf != -1:
                tracked += 1
                last_id = gf
        if n > 1:
            gf = assign[order[a + f]]
            gp = assign[order[a + f - 1]]
            if gp != gf and last_id != -1 and gf != -1 and not ignored[order[a + f]]:
                frag += 1
        ratio = tracked / float(n - n_ign)
        if ratio > 0.8:
            mt += 1
        elif ratio < 0.2:
            ml += 1
        else:
            pt += 1
    return idsw, frag, mt, pt, ml, n_traj


class _Passes:
    """AB3DMOT's compute3rdPartyMetrics passes over the same data, in its order, carrying what
    its objects carry from pass to pass: each track row's score (replaced at every pass by its
    track's mean, so the next pass averages the means again: the few ulps this drifts decide
    whether the track whose mean is a sweep threshold passes it) and each track box's
    ``valid`` flag (set when matched, never reset: a box matched once is never ignored
    again). A frame's assignment is recomputed only when its set of kept boxes changes."""

    def __init__(self, data: _All, tau: float):
        self.d, self.gate = data, 1 - tau
        n_g = len(data.g_ignored)
        n_t = len(data.t_track)
        self.track_score: np.ndarray | None = None
        self.alive = np.zeros(n_t, bool)
        self.ever = np.zeros(n_t, bool)
        self.g_match = np.full(n_g, -1, np.int64)      # matched track row
        self.g_sim = np.zeros(n_g)
        self.t_matched = np.zeros(n_t, bool)
        self.first = True

    def run(self, threshold: float,
            recall_thres: float = 1.0) -> tuple[dict[str, Any], np.ndarray]:
        from scipy.optimize import linear_sum_assignment  # start-up: loads scipy.optimize

        d = self.d
        if self.track_score is None:
            sums = d.t_sum
        else:
            sums = _repeated_sums(self.track_score, d.t_count)
        self.track_score = sums / d.t_count.astype(float)
        row_score = self.track_score[d.t_track]
        alive = ~(row_score < threshold)
        if self.first:
            dirty = range(len(d.frames))
            self.first = False
        else:
            dirty = np.unique(d.t_frame[alive != self.alive]).tolist()
        self.alive = alive
        for f in dirty:
            fr = d.frames[f]
            if not len(fr.g) or not len(fr.t):
                continue
            self.g_match[fr.g] = -1
            self.t_matched[fr.t] = False
            keep = alive[fr.t]
            if not keep.any():
                continue
            cost = 1 - fr.iou[:, keep]
            ok = cost <= self.gate
            r, c = linear_sum_assignment(np.where(ok, cost, _GATED))
            good = ok[r, c]
            r, c = r[good], c[good]
            rows = fr.t[np.flatnonzero(keep)[c]]
            self.g_match[fr.g[r]] = rows
            self.g_sim[fr.g[r]] = 1 - cost[r, c]
            self.t_matched[rows] = True
        self.ever |= self.t_matched
        hit = self.g_match >= 0
        tp = int(hit.sum())
        fn = int(np.count_nonzero(~hit & ~d.g_ignored))
        n_gt = int(np.count_nonzero(~d.g_ignored))
        fp = int(np.count_nonzero(alive & ~self.t_matched & ~(d.t_ignorable & ~self.ever)))
        assign = np.where(hit, d.t_track[np.maximum(self.g_match, 0)], -1)
        idsw, frag, mt, pt, ml, traj = _trajectory_counts(d.g_traj_order, d.g_traj_start,
                                                          assign, d.g_ignored)
        total = float(np.sum(self.g_sim[hit]))
        return (_clear(tp, fp, fn, n_gt, total, idsw, frag, mt, pt, ml, traj, recall_thres),
                row_score[self.g_match[hit]])


def _thresholds(scores: ArrayLike, num_gt: int,
                num_sample_pts: float = RECALL_POINTS + 1.0) -> tuple[list[Any], list[float]]:
    """AB3DMOT's getThresholds: the score thresholds of the recall points (sorted TP scores,
    high to low), and their recalls."""
    scores = np.array(scores)
    scores.sort()
    scores = scores[::-1]
    current_recall: float = 0
    thresholds: list[Any]
    recalls: list[float]
    thresholds, recalls = [], []
    for i, score in enumerate(scores):
        l_recall = (i + 1) / float(num_gt)
        if i < (len(scores) - 1):
            r_recall = (i + 2) / float(num_gt)
        else:
            r_recall = l_recall
        if ((r_recall - current_recall) < (current_recall - l_recall)) and (i < (len(scores) - 1)):
            continue
        thresholds.append(score)
        recalls.append(current_recall)
        current_recall += 1 / (num_sample_pts - 1.0)
    return thresholds[1:], recalls[1:]


def _clear(tp: int, fp: int, fn: int, n_gt: int, total_cost: float, idsw: int, frag: int, mt: int,
           pt: int, ml: int, traj: int, recall_thres: float) -> dict[str, Any]:
    """AB3DMOT's figures of a pass (its compute3rdPartyMetrics' end)."""
    if n_gt == 0:
        mota = smota = -float("inf")
    else:
        mota = 1 - (fn + fp + idsw) / float(n_gt)
        smota = min(1, max(0, 1 - (fn + fp + idsw - (1 - recall_thres) * n_gt)
                           / float(recall_thres * n_gt)))
    motp = total_cost / float(tp) if tp else 0.0
    both = (fp + tp) and (tp + fn)
    return {"MOTA": mota, "MOTP": motp, "sMOTA": smota, "IDSW": idsw, "Frag": frag,
            "FP": fp, "FN": fn, "TP": tp, "GT": n_gt,
            "recall": tp / float(tp + fn) if both else 0.0,
            "precision": tp / float(fp + tp) if both else 0.0,
            "MT": mt / traj if traj else 0.0, "PT": pt / traj if traj else 0.0,
            "ML": ml / traj if traj else 0.0}


def ab3dmot_scores(seqs: Sequence[_Sequence], tau: float,
                   data: _All | None = None) -> dict[str, Any]:
    """AB3DMOT's evaluation of the prepared sequences at IoU threshold tau (its evaluate()
    for class Car): sAMOTA, AMOTA, AMOTP and the CLEAR figures at the best threshold."""
    passes = _Passes(data if data is not None else _combine(seqs), tau)
    first, scores = passes.run(_FIRST_PASS_THRESHOLD)
    num_gt = first["TP"] + first["FN"]
    thresholds, recalls = _thresholds(scores.tolist(), num_gt) if num_gt else ([], [])
    s_sum = m_sum = p_sum = 0.0
    best_mota, best_threshold = 0, _FIRST_PASS_THRESHOLD
    for thr, rec in zip(thresholds, recalls, strict=False):
        c = passes.run(thr, rec)[0]
        s_sum += c["sMOTA"]
        m_sum += c["MOTA"]
        p_sum += c["MOTP"]
        if c["MOTA"] > best_mota:
            best_threshold, best_mota = thr, c["MOTA"]
    best = passes.run(best_threshold)[0]
    del best["sMOTA"]
    return {"sAMOTA": s_sum / RECALL_POINTS, "AMOTA": m_sum / RECALL_POINTS,
            "AMOTP": p_sum / RECALL_POINTS, **best,
            "best_score_threshold": float(best_threshold), "recall_points": len(thresholds)}


# ----------------------------------------------------------------------------------------
# HOTA on 3D IoU (TrackEval)

def _hota_raw(n_frames: int, g_by_f: Any, g_id: np.ndarray, g_van: np.ndarray,
              g_trunc: np.ndarray, g_occ: np.ndarray, g_2d: np.ndarray, dc_by_f: Any,
              dc_2d: np.ndarray, t_by_f: Any, t_id: np.ndarray, t_van: np.ndarray,
              t_2d: np.ndarray, frames: Any) -> dict[str, Any]:
    """TrackEval's raw data of Kitti2DBox for class Car: label Car (1) and Van (2) rows,
    DontCare regions, track Car rows (a track Van row is not scored), 3D IoU similarity."""
    gid = np.unique(g_id, return_inverse=True)[1].reshape(-1) if len(g_id) else g_id
    tid = np.unique(t_id, return_inverse=True)[1].reshape(-1) if len(t_id) else t_id
    raw: dict[str, Any] = {k: [] for k in ("gt_ids", "gt_classes", "gt_dets", "gt_extras",
                                 "gt_crowd_ignore_regions", "tracker_ids", "tracker_classes",
                                 "tracker_dets", "tracker_confidences", "similarity_scores")}
    for f in range(n_frames):
        g, t = g_by_f[f], t_by_f[f]
        car_t = ~t_van[t]
        raw["gt_ids"].append(gid[g].astype(int))
        raw["gt_classes"].append(np.where(g_van[g], 2, 1))
        raw["gt_dets"].append(np.atleast_2d(g_2d[g]).reshape(-1, 4))
        raw["gt_extras"].append({"truncation": g_trunc[g].astype(int),
                                 "occlusion": g_occ[g].astype(int)})
        raw["gt_crowd_ignore_regions"].append(dc_2d[dc_by_f[f]].reshape(-1, 4))
        raw["tracker_ids"].append(tid[t][car_t].astype(int))
        raw["tracker_classes"].append(np.ones(int(car_t.sum()), int))
        raw["tracker_dets"].append(t_2d[t][car_t].reshape(-1, 4))
        raw["tracker_confidences"].append(np.ones(int(car_t.sum())))   # unused by HOTA
        raw["similarity_scores"].append(frames[f].iou[:, car_t])
    raw["num_timesteps"] = n_frames
    raw["seq"] = ""
    return raw


def _kitti_preprocessing() -> Any:
    from trackeval.datasets import Kitti2DBox  # optional: trackeval (the testbed extra)

    ds = Kitti2DBox.__new__(Kitti2DBox)      # its preprocessing only, no folders
    ds.class_name_to_class_id = {"car": 1, "van": 2, "truck": 3, "pedestrian": 4, "person": 5,
                                 "cyclist": 6, "tram": 7, "misc": 8, "dontcare": 9, "car_2": 1}
    ds.max_occlusion, ds.max_truncation, ds.min_height = (MAX_OCCLUSION, MAX_TRUNCATION,
                                                          MIN_HEIGHT_PX)
    return ds


def hota_scores(seqs: Sequence[_Sequence]) -> dict[str, Any]:
    """TrackEval's HOTA over the prepared sequences, combined (3D IoU similarity)."""
    from trackeval.metrics import HOTA  # optional: trackeval (the testbed extra)

    ds = _kitti_preprocessing()
    hota = HOTA()
    per = {s.name: hota.eval_sequence(ds.get_preprocessed_seq_data(s.raw, "car")) for s in seqs}
    res = hota.combine_sequences(per)
    alphas = np.asarray(hota.array_labels)
    out = {k: float(np.mean(res[k])) for k in ("HOTA", "DetA", "AssA", "LocA")}
    for a in HOTA_ALPHAS:
        out[f"HOTA({a})"] = float(res["HOTA"][int(np.argmin(np.abs(alphas - a)))])
    return out


# ----------------------------------------------------------------------------------------
# a folder

@dataclass(frozen=True)
class Eval3DResult:
    tracks: str
    labels: str
    sequences: tuple[Any, ...]
    missing: tuple[Any, ...]
    by_threshold: dict[str, Any]         # "0.25" -> AB3DMOT's figures
    hota: dict[str, Any]
    missing_rule: str = "empty"    # how `missing` was counted: skip = not scored

    def to_dict(self) -> dict[str, Any]:
        return {"similarity": SIMILARITY,
                "evaluation": "AB3DMOT scripts/KITTI/evaluate.py (Car), reimplemented; HOTA: "
                              "TrackEval HOTA on Kitti2DBox's preprocessing",
                "sequences": list(self.sequences), "missing": list(self.missing),
                "thresholds": self.by_threshold, **self.hota}

    def table(self) -> str:
        cols = ("sAMOTA", "AMOTA", "AMOTP", "MOTA", "MOTP", "IDSW", "Frag", "FP", "FN")
        head = ["3D IoU"] + list(cols)
        rows = [[k] + [_cell(v, c) for c in cols] for k, v in self.by_threshold.items()]
        widths = [max(len(r[i]) for r in [head] + rows) for i in range(len(head))]
        fmt: Callable[[list[str]], str] = (  # noqa: E731
            lambda r: "  ".join(v.rjust(w) for v, w in zip(r, widths, strict=False)))
        lines = [fmt(head), fmt(["-" * w for w in widths])] + [fmt(r) for r in rows]
        h = self.hota
        lines.append("")
        lines.append(f"HOTA on 3D IoU {_cell(h, 'HOTA')} (DetA {_cell(h, 'DetA')}, AssA "
                     f"{_cell(h, 'AssA')}, LocA {_cell(h, 'LocA')}); at alpha "
                     + ", ".join(f"{a}: {_cell(h, f'HOTA({a})')}" for a in HOTA_ALPHAS))
        return "\n".join(lines)


def _cell(d: dict[str, Any], col: str) -> str:
    from sim.metrics.units import cell  # start-up: loads numpy, scipy

    return cell(d, col, RATES)


def evaluate_3d(files: dict[str, Any], labels: dict[str, Any], n_frames: dict[str, Any],
                sequences: Sequence[str], thresholds: Sequence[float] = THRESHOLDS,
                tracks: str = "", labels_dir: str = "") -> Eval3DResult:
    """Score tracks files {sequence: path, or None = no file, scored as empty} on label files
    {sequence: path}, the sequences in order; n_frames: each sequence's frames (its labels')."""
    seqs = []
    for s in sequences:
        lab = read_sequence(labels[s])
        trk = None
        if files.get(s) is not None:
            trk = read_sequence(files[s], check_sizes=False)
            _check_tracks(trk, s, n_frames[s])
        seqs.append(prepare_sequence(s, lab, trk, n_frames[s]))
    if not seqs:
        raise UserError(f"{tracks}: no sequence to score")
    data = _combine(seqs)
    by = {f"{t:g}": ab3dmot_scores(seqs, t, data) for t in thresholds}
    missing = tuple(s for s in sequences if files.get(s) is None)
    return Eval3DResult(tracks, labels_dir, tuple(sequences), missing, by, hota_scores(seqs))


def _check_tracks(seq: KittiSequence, name: str, n_frames: int) -> None:
    """What AB3DMOT's evaluation would stop on or misread, as one error naming file and line:
    not the tracking layout, frames past the sequence's end, negative or repeated ids."""
    path = seq.path
    if not len(seq):
        return
    if seq.layout != "tracking":
        raise InputFormatError(path, _line(path, 0), "expected KITTI tracking results (frame, "
                               "track id, type, ..., 17 or 18 columns), got the detection "
                               "layout without a track id")
    bad = np.flatnonzero(seq.frame >= n_frames)
    if bad.size:
        raise InputFormatError(path, _line(path, int(bad[0])),
                               f"frame {int(seq.frame[bad[0]])} is past the end of sequence "
                               f"{name} ({n_frames} frames, 0-{n_frames - 1})")
    scored = _is_car_or_van(seq.type) & (np.char.lower(seq.type.astype(str)) != "dontcare")
    bad = np.flatnonzero(scored & (seq.track_id < 0))
    if bad.size:
        raise InputFormatError(path, _line(path, int(bad[0])),
                               f"track id {int(seq.track_id[bad[0]])}: expected an id >= 0 "
                               "(detections, not tracks?)")
    rows = np.flatnonzero(scored)
    order = np.lexsort((seq.track_id[rows], seq.frame[rows]))
    f, i = seq.frame[rows][order], seq.track_id[rows][order]
    dup = np.flatnonzero((f[1:] == f[:-1]) & (i[1:] == i[:-1]))
    if dup.size:
        r = int(rows[order[dup[0] + 1]])
        raise InputFormatError(path, _line(path, r), f"track id {int(seq.track_id[r])} appears "
                               f"twice in frame {int(seq.frame[r])}")


def evaluate_folder_3d(tracks_dir: str | Path, labels: str | Path | None = None,
                       split: str = "val", sequences: Sequence[str] | None = None,
                       missing: str = "skip",
                       thresholds: Sequence[float] = THRESHOLDS) -> Eval3DResult:
    """The 3D evaluation of TRACKS_DIR/NNNN.txt(.gz) on the KITTI labels (default: the vendored
    ones) of a split, as `robmot eval --similarity 3d`: a split sequence without a file is not
    scored (missing="skip") or scored as empty ("empty")."""

    labels_dir = Path(labels) if labels is not None else vendored.LABELS
    label_files = label_sequences(labels_dir)
    seqs = tuple(sequences) if sequences is not None else \
        resolve_split(split, list(label_files), str(labels_dir))
    tracks_dir = Path(tracks_dir)
    if not tracks_dir.is_dir():
        raise UserError(f"{tracks_dir}: tracks folder not found")
    present = {sequence_name(p): p for p in sequence_files(tracks_dir, "tracks")}
    unknown = sorted(set(present) - set(label_files))
    if unknown:
        raise UserError(f"{present[unknown[0]]}: sequence {unknown[0]} has no labels in "
                        f"{labels_dir}")
    if missing not in ("skip", "empty"):
        raise ValueError(f"missing: expected skip or empty, got {missing!r}")
    absent = tuple(s for s in seqs if s not in present)
    if missing == "skip":
        seqs = tuple(s for s in seqs if s in present)
        if not seqs:
            raise UserError(f"{tracks_dir}: no tracks file for any sequence to score "
                            f"({', '.join(absent)})")
    n_frames = {s: read_sequence(label_files[s]).n_frames for s in seqs}
    res = evaluate_3d({s: present.get(s) for s in seqs}, label_files, n_frames, seqs,
                      thresholds, str(tracks_dir), str(labels_dir))
    return replace(res, missing=absent, missing_rule=missing)
