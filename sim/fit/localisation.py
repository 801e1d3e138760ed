"""The profile's localisation section: bias and variance a + b r² of detection − truth per LiDAR
axis (sim.fit.dt.fit_variance, maximum likelihood), the paper's pooled D_t, quantile tables of
the errors per score level and visible class, their copula's correlation and persistence, the
volatility (sim.fit.volatility) and the error scale at which drawn boxes meet the labels' 2D
boxes as the real detections do."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.optimize import brentq
from scipy.special import ndtr

from sim.base.geometry import wrap_angle
from sim.fit.dt import fit_variance
from sim.fit.observations import TRUE, Observations
from sim.fit.persistence import fit_persistence
from sim.fit.tables import LEV, normal_scores_in, quantile_table
from sim.fit.volatility import fit_volatility
from sim.io import vendored
from sim.io.camera import kitti_image_boxes as image_boxes
from sim.io.kitti import read_calib
from sim.sensor.fitted import ERROR_CHANNELS, Localisation, volatile_cdf
from sim.truth.kitti import image_size

ERROR_LEVEL_EDGES = (0.0, 0.05, 0.15, 0.3, 0.5, 0.7, 0.85)
ERROR_VISIBLE_EDGES = (0.0, 0.6)
MIN_ERROR_CLASS = 100   # true positives for a class table of its own (else the pooled one)
CHANNEL_GROUPS = ("xy", "xy", "z", "size", "size", "size", "yaw")   # persistence per channel


def fit_localisation(obs: Observations, level: np.ndarray) -> Localisation:
    """Quantile tables of the errors per class (score level `level` of each true positive in
    its score table, visible fraction), the copula's correlation and the errors' persistence
    (see the module docstring)."""
    d = np.flatnonzero(obs.d_class == TRUE)
    lab = obs.d_label[d]
    res_xy = obs.d_xyz[d, :2] - obs.l_xyz[lab, :2]
    r = obs.l_r[lab]
    bias = res_xy.mean(axis=0)
    sq = (res_xy - bias) ** 2
    res = res_xy
    (ax, bx), (ay, by) = (fit_variance(r, sq[:, k]) for k in (0, 1))
    dz = obs.d_xyz[d, 2] - obs.l_xyz[lab, 2]
    rel = np.clip(obs.d_lwh[d] / obs.l_lwh[lab] - 1.0, -0.9, 2.0)
    dyaw = wrap_angle(obs.d_yaw[d] - obs.l_yaw[lab])
    flip = np.abs(dyaw) > math.pi / 2
    dy = np.clip(wrap_angle(np.where(flip, dyaw - math.pi, dyaw)), -math.pi / 2, math.pi / 2)
    # lateral and heading errors as seen from the sensor: positive away from the x axis (a
    # car on the left and one on the right show the LiDAR opposite sides)
    side = np.where(obs.l_xyz[lab, 1] >= 0, 1.0, -1.0)
    raw = np.column_stack([res[:, 0] / np.sqrt(ax + bx * r * r),
                           side * res[:, 1] / np.sqrt(ay + by * r * r), dz, rel,
                           side * dy])   # (n, 7)
    si = np.clip(np.searchsorted(ERROR_LEVEL_EDGES, level, side="right") - 1, 0,
                 len(ERROR_LEVEL_EDGES) - 1)
    vi = np.clip(np.searchsorted(ERROR_VISIBLE_EDGES, obs.l_v[lab], side="right") - 1, 0,
                 len(ERROR_VISIBLE_EDGES) - 1)
    tables, ns = {}, np.empty_like(raw)
    counts = tuple(tuple(int(np.sum((si == i) & (vi == j)))
                         for j in range(len(ERROR_VISIBLE_EDGES)))
                   for i in range(len(ERROR_LEVEL_EDGES)))
    for k, ch in enumerate(ERROR_CHANNELS):
        ok = ~flip if ch == "yaw" else np.ones(d.size, bool)
        pooled = quantile_table(raw[ok, k])
        rows = []
        for i in range(len(ERROR_LEVEL_EDGES)):
            row = []
            for j in range(len(ERROR_VISIBLE_EDGES)):
                m = (si == i) & (vi == j)
                t = quantile_table(raw[m & ok, k]) if (m & ok).sum() >= MIN_ERROR_CLASS else pooled
                row.append(t)
                ns[m, k] = normal_scores_in(t, raw[m, k])
            rows.append(tuple(row))
        tables[ch] = tuple(rows)
    ns[flip, 6] = np.nan
    corr = np.corrcoef(ns[~flip].T)
    seq, frame, ident = obs.l_seq[lab], obs.l_frame[lab], obs.l_id[lab]
    pers = {name: fit_persistence([ns[:, k] for k in ks], seq, frame, ident)
            for name, ks in (("xy", (0, 1)), ("z", (2,)), ("size", (3, 4, 5)), ("yaw", (6,)))}
    kappa, pers_v, vol_fit = fit_volatility(ns, seq, frame, ident,
                                            [pers[g] for g in CHANNEL_GROUPS], corr)
    scale = _error_scale(obs, d, lab, tables, corr, si, vi, (ax, bx, ay, by), flip,
                         kappa=kappa)
    summary = {"bias_x_m": float(bias[0]), "bias_y_m": float(bias[1]),
               "bias_z_m": float(dz.mean()), "sigma_z_m": float(dz.std()),
               "size_bias": [float(x) for x in rel.mean(axis=0)],
               "size_sigma": [float(x) for x in rel.std(axis=0)],
               "yaw_sigma_rad": float(np.sqrt(np.mean(dy[~flip] ** 2))),
               "robust_sigma_x_m": float(_robust_sd(res_xy[:, 0])),
               "robust_sigma_y_m": float(_robust_sd(res_xy[:, 1])),
               "error_scale_boxes": list(scale["n"]),
               "mean_iou_real_by_range": list(scale["real_iou"]),
               "mean_iou_drawn_by_range": list(scale["drawn_iou"]),
               **vol_fit}
    return Localisation(
        var_x_m2=ax, var_x_r2=bx, var_y_m2=ay, var_y_r2=by,
        dt_var_x=float(sq[:, 0].mean()), dt_var_y=float(sq[:, 1].mean()),
        level_edges=ERROR_LEVEL_EDGES, visible_edges=ERROR_VISIBLE_EDGES, tables=tables,
        n=counts, yaw_flip_prob=float(flip.mean()), error_scale=scale["pooled"],
        error_scale_range_edges_m=scale["edges"] if scale["by_range"] else (),
        error_scale_by_range=scale["by_range"],
        correlation=tuple(tuple(round(float(x), 4) for x in row) for row in corr),
        persistence_xy=pers["xy"], persistence_z=pers["z"], persistence_size=pers["size"],
        persistence_yaw=pers["yaw"], summary=summary, volatility=kappa,
        persistence_volatility=pers_v)


def _iou_at(obs, ll, err, var, calib, size, scale) -> np.ndarray:
    """(n_draws, len(ll)) 2D IoU with the labels' own boxes of the label boxes `ll` moved by
    the drawn errors `err` (n_draws, len(ll), 7) times `scale` (a number or one per box)."""
    scale = np.broadcast_to(np.asarray(scale, float), (ll.size,))
    r = obs.l_r[ll]
    ax, bx, ay, by = var
    side = np.where(obs.l_xyz[ll, 1] >= 0, 1.0, -1.0)
    out = np.empty(err.shape[:2])
    for n in range(err.shape[0]):
        e = err[n] * scale[:, None]
        xyz = obs.l_xyz[ll].copy()
        xyz[:, 0] += np.sqrt(ax + bx * r * r) * e[:, 0]
        xyz[:, 1] += side * np.sqrt(ay + by * r * r) * e[:, 1]
        xyz[:, 2] += e[:, 2]
        lwh = obs.l_lwh[ll] * np.maximum(1 + e[:, 3:6], 0.05)
        yaw = obs.l_yaw[ll] + side * e[:, 6]
        box = np.zeros((ll.size, 4))
        for s in calib:
            m = obs.l_seq[ll] == s
            box[m] = image_boxes(xyz[m], lwh[m], yaw[m], calib[s], size[s])
        out[n] = _iou_rows(box, obs.l_box2d[ll])
    return out

ERROR_SCALE_RANGE_EDGES = (0.0, 20.0, 40.0, 60.0)   # [m] lower edges: error_scale by range
ERROR_SCALE_MIN = 100                               # boxes for a bin's own scale
ERROR_SCALE_BOUNDS = (0.2, 3.0)


def _error_scale(obs, d, lab, tables, corr, si, vi, var, flip, n_draws: int = 2,
                 edges=ERROR_SCALE_RANGE_EDGES, kappa: float = 0.0) -> dict:
    """The factor on the tables' errors at which boxes drawn from them meet the labels' 2D
    boxes as the real detections do (mean IoU over the true positives KITTI's evaluation
    counts; the mean IoU is the integral of the share of boxes above each IoU threshold):
    `pooled` over all of them, and `by_range` per range bin of `edges` (of the label box; a bin
    with fewer than ERROR_SCALE_MIN boxes takes the pooled one), with each bin's box count `n`,
    real mean IoU and drawn mean IoU at its scale.

    The residuals are detection − label: they hold the label's own error too, which a replay
    (truth = the labels) would count twice — once in its truth, once in the drawn error —
    while the label's 2D box, drawn in the image, is nearer the car than its 3D box's
    projection. Matching the real IoU against it takes the second count out. Per range bin,
    because a real detector's box sits better on a near car's image and worse on a far one's
    than the tables' range model (σ(r) for x and y, none for the rest) gives."""


    ok = (obs.l_trunc[lab] == 0) & (obs.l_occ[lab] <= 2) & (obs.d_score[d] > 0) & ~flip
    nb = len(edges)
    if ok.sum() < 50:
        return {"pooled": 1.0, "by_range": (), "edges": tuple(edges), "n": (),
                "real_iou": (), "drawn_iou": ()}
    dd, ll = d[ok], lab[ok]
    calib, size = {}, {}
    for s in np.unique(obs.l_seq[ll]):
        c = read_calib(_calib_file(int(s)))
        calib[s], size[s] = c, image_size(c, np.zeros((0, 4)))
    real = _iou_rows(obs.d_box2d[dd], obs.l_box2d[ll])
    chol = np.linalg.cholesky(corr)
    rng = np.random.default_rng(0)
    e = rng.standard_normal((n_draws, ok.sum(), 7)) @ chol.T
    if kappa > 0:       # the latents' shared per-object scale (Localisation.volatility)

        v = rng.standard_normal((n_draws, ok.sum(), 1))
        u = volatile_cdf(np.exp(kappa * v) * e, kappa)
    else:
        u = ndtr(e)
    err = np.empty_like(u)
    for i in range(len(ERROR_LEVEL_EDGES)):
        for j in range(len(ERROR_VISIBLE_EDGES)):
            m = (si[ok] == i) & (vi[ok] == j)
            for k, ch in enumerate(ERROR_CHANNELS):
                err[:, m, k] = np.interp(u[:, m, k], LEV, tables[ch][i][j])
    b = np.clip(np.searchsorted(np.asarray(edges), obs.l_r[ll], side="right") - 1, 0, nb - 1)
    lo, hi = ERROR_SCALE_BOUNDS

    def solve(m) -> float:
        target = float(real[m].mean())

        def gap(x):
            return float(_iou_at(obs, ll[m], err[:, m], var, calib, size, x).mean()) - target
        if gap(lo) <= 0:
            return lo
        if gap(hi) >= 0:
            return hi
        return round(float(brentq(gap, lo, hi, xtol=1e-3)), 4)

    pooled = solve(np.ones(ll.size, bool))
    scales, n = [], []
    for k in range(nb):
        m = b == k
        n.append(int(m.sum()))
        scales.append(solve(m) if m.sum() >= ERROR_SCALE_MIN else pooled)
    drawn = _iou_at(obs, ll, err, var, calib, size, np.asarray(scales)[b]).mean(axis=0)
    return {"pooled": pooled, "by_range": tuple(scales), "edges": tuple(float(e) for e in edges),
            "n": tuple(n),
            "real_iou": tuple(round(float(real[b == k].mean()), 4) if n[k] else 0.0
                              for k in range(nb)),
            "drawn_iou": tuple(round(float(drawn[b == k].mean()), 4) if n[k] else 0.0
                               for k in range(nb))}


def _calib_file(seq: int) -> Path:
    return vendored.CALIB / f"{seq:04d}.txt"


def _iou_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of 2D boxes a[i] and b[i]."""
    iw = np.clip(np.minimum(a[:, 2], b[:, 2]) - np.maximum(a[:, 0], b[:, 0]), 0, None)
    ih = np.clip(np.minimum(a[:, 3], b[:, 3]) - np.maximum(a[:, 1], b[:, 1]), 0, None)
    inter = iw * ih
    union = (a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1]) + (b[:, 2] - b[:, 0]) * \
        (b[:, 3] - b[:, 1]) - inter
    return inter / np.maximum(union, 1e-9)


def _robust_sd(x) -> float:
    x = np.asarray(x, float)
    return float(1.4826 * np.median(np.abs(x - np.median(x)))) if x.size else 0.0
