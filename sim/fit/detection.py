"""The profile's detection section: P(detected | range bin, visible bin) per cell with the crop
factor σ((X − |x|)/s) fitted jointly (alternating), a Beta(2) pull towards the range bin's
pooled rate for sparse cells and non-decreasing in the visible fraction (pooled adjacent
violators); the v = 0 column apart; a factor per other vehicle kind; the detection latent's
persistence from label-track frame pairs (bivariate normal, Owen's T)."""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize, minimize_scalar
from scipy.special import expit, ndtr, ndtri, owens_t

from sim.base.errors import UserError
from sim.fit.observations import TRUE, Observations
from sim.fit.persistence import LAGS, consecutive, persistence_from
from sim.sensor.fitted import STILL, Detection, Persistence

RANGE_EDGES = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0)
VISIBLE_EDGES = (0.0, 0.05, 0.15, 0.25, 0.4, 0.55, 0.7, 0.85, 0.95)


def _cells(r, v, redges=RANGE_EDGES, vedges=VISIBLE_EDGES):
    ri = np.clip(np.searchsorted(redges, r, side="right") - 1, 0, len(redges) - 1)
    vi = np.clip(np.searchsorted(vedges, v, side="right") - 1, 0, len(vedges) - 1)
    return ri, vi


def _cell_mle(hit, c, prior, strength=2.0) -> float:
    """argmax_p of sum hit·log(p c) + (1 − hit) log(1 − p c) + a Beta pull towards `prior`."""
    a, b = strength * prior, strength * (1 - prior)

    def nll(p):
        q = np.clip(p * c, 1e-12, 1 - 1e-12)
        return -(np.sum(hit * np.log(q) + (1 - hit) * np.log1p(-q))
                 + a * math.log(max(p, 1e-12)) + b * math.log(max(1 - p, 1e-12)))

    return float(minimize_scalar(nll, bounds=(1e-6, 1 - 1e-6), method="bounded",
                                 options={"xatol": 1e-6}).x)


def _pava(y, w):
    """Weighted isotonic (non-decreasing) regression."""
    y, w = list(map(float, y)), list(map(float, w))
    blocks = [[y[i], max(w[i], 1e-9), 1] for i in range(len(y))]
    out = []
    for b in blocks:
        out.append(b)
        while len(out) > 1 and out[-2][0] > out[-1][0]:
            v2, w2, n2 = out.pop()
            v1, w1, n1 = out.pop()
            out.append([(v1 * w1 + v2 * w2) / (w1 + w2), w1 + w2, n1 + n2])
    return np.concatenate([[v] * n for v, _, n in out])


def fit_detection(obs: Observations, crop_y: float):
    """Detection table (Car), hidden column, crop, per-kind factors, persistence."""
    car = obs.l_kind == "Car"
    if not car.any():
        raise UserError("no labelled Car in the sequences: nothing to fit")
    hit = (obs.l_det >= 0).astype(float)
    x, y = np.abs(obs.l_xy[:, 0]), np.abs(obs.l_xy[:, 1])
    ri, vi = _cells(obs.l_r, obs.l_v)
    hidden = obs.l_v <= 0
    R, V = len(RANGE_EDGES), len(VISIBLE_EDGES)
    tp = obs.d_class == TRUE           # start the crop at the true positives' reach
    X, S = float(np.quantile(np.abs(obs.d_xyz[tp, 0]), 0.999)) if tp.any() else 70.0, 0.5
    ycut = (y <= crop_y).astype(float)
    P, PH = np.zeros((R, V)), np.zeros(R)
    N, NH = np.zeros((R, V)), np.zeros(R)
    for _ in range(3):
        c = expit((X - x) / S) * ycut
        for i in range(R):
            row = car & (ri == i)
            pooled = (hit[row].sum() + 1) / (row.sum() + 2)
            for j in range(V):
                m = row & ~hidden & (vi == j)
                N[i, j] = m.sum()
                P[i, j] = _cell_mle(hit[m], c[m], pooled) if m.any() else pooled
            m = row & hidden
            NH[i] = m.sum()
            PH[i] = _cell_mle(hit[m], c[m], pooled) if m.any() else pooled
            P[i] = _pava(P[i], N[i] + 1)
        base = np.where(hidden, PH[ri], P[ri, vi])

        def nll(th, base=base):
            q = np.clip(base * expit((th[0] - x) / math.exp(th[1])) * ycut, 1e-12, 1 - 1e-12)
            return -np.sum((hit * np.log(q) + (1 - hit) * np.log1p(-q))[car])

        res = minimize(nll, [X, math.log(S)], method="Nelder-Mead",
                       options={"xatol": 1e-4, "fatol": 1e-4})
        X, S = float(res.x[0]), float(math.exp(res.x[1]))
    c = expit((X - x) / S) * ycut
    p_model = np.where(hidden, PH[ri], P[ri, vi]) * c
    kinds, kind_n = {}, {}
    for kind, name in (("Van", "van"), ("Truck", "truck"), ("Tram", "bus")):
        m = obs.l_kind == kind
        kind_n[name] = int(m.sum())
        kinds[name] = _factor(hit[m], p_model[m]) if m.any() else 1.0
    rho = _detection_persistence(obs, car, hit, p_model)
    return Detection(range_edges_m=RANGE_EDGES, visible_edges=VISIBLE_EDGES,
                     p=tuple(tuple(r) for r in P), n=tuple(tuple(r) for r in N),
                     p_hidden=tuple(PH), n_hidden=tuple(NH), crop_x_m=X, crop_scale_m=S,
                     crop_y_m=crop_y, kinds=kinds, persistence=rho), kind_n


def _factor(hit, p) -> float:
    def nll(k):
        q = np.clip(k * p, 1e-12, 1 - 1e-12)
        return -np.sum(hit * np.log(q) + (1 - hit) * np.log1p(-q))

    return float(minimize_scalar(nll, bounds=(1e-4, 1.0), method="bounded").x)


def bvn_cdf(h, k, rho):
    """Φ2(h, k; ρ), the bivariate standard normal CDF, by Owen's T function."""
    h, k = np.asarray(h, float), np.asarray(k, float)
    h = np.where(np.abs(h) < 1e-10, 1e-10, h)
    k = np.where(np.abs(k) < 1e-10, 1e-10, k)
    s = math.sqrt(max(1 - rho * rho, 1e-12))
    th = owens_t(h, (k - rho * h) / (h * s))
    tk = owens_t(k, (h - rho * k) / (k * s))
    beta = np.where(h * k > 0, 0.0, 0.5)
    return np.clip(0.5 * ndtr(h) + 0.5 * ndtr(k) - th - tk - beta, 0.0, 1.0)


def _pair_nll(p1, p2, h1, h2, rho) -> float:
    """−log-likelihood of detection outcomes at two frames whose latents correlate by rho
    (detected when Φ(w) < p)."""
    a, b = ndtri(np.clip(p1, 1e-6, 1 - 1e-6)), ndtri(np.clip(p2, 1e-6, 1 - 1e-6))
    pa, pb = ndtr(a), ndtr(b)
    p11 = bvn_cdf(a, b, min(max(rho, 0.0), 0.999))
    p10, p01 = pa - p11, pb - p11
    p00 = 1 - pa - pb + p11
    q = np.where(h1 & h2, p11, np.where(h1, p10, np.where(h2, p01, p00)))
    return float(-np.sum(np.log(np.clip(q, 1e-12, None))))


def _detection_persistence(obs, car, hit, p_model, lags=LAGS) -> Persistence:
    """Persistence of the detection latent: composite likelihood of the outcomes of label-track
    frame pairs `lags` apart (informative pairs only: both p below 1)."""
    pairs = []
    for lag in lags:
        i, j = consecutive(obs.l_seq, obs.l_frame, obs.l_id, car, lag)
        keep = (p_model[i] < 0.9999) | (p_model[j] < 0.9999)
        pairs.append((lag, p_model[i[keep]], p_model[j[keep]], hit[i[keep]] > 0, hit[j[keep]] > 0))
    if sum(p[1].size for p in pairs) < 20:
        return STILL

    def nll(th):
        p = Persistence(*th)
        return sum(_pair_nll(p1, p2, h1, h2, float(p.acf(lag))) for lag, p1, p2, h1, h2 in pairs)

    best = None
    for start in ((0.5, 0.95, 0.5), (0.3, 0.99, 0.7)):
        r = minimize(nll, start, method="L-BFGS-B",
                     bounds=[(0.0, 1.0), (0.0, 0.999), (0.0, 0.999)])
        if best is None or r.fun < best.fun:
            best = r
    return persistence_from(best.x)
