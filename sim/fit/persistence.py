"""Persistence (sim.sensor.fitted.Persistence: a slow and a fast AR(1) mixed) of per-box normal
scores along label tracks, fitted to their autocorrelation at LAGS."""
from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from sim.sensor.fitted import STILL, Persistence

LAGS = (1, 2, 3, 5, 10, 20)   # [frames] lags the persistence fits look at


def consecutive(seq, frame, ident, mask, lag: int = 1):
    """Index pairs (i, j) of boxes of the same (sequence, id) in frames t and t + lag."""
    idx = np.flatnonzero(mask)
    key = (seq[idx].astype(np.int64) * (1 << 40) + ident[idx].astype(np.int64) * (1 << 20)
           + frame[idx].astype(np.int64))
    order = np.argsort(key, kind="stable")
    k = key[order]
    nxt = np.searchsorted(k, k + lag)
    ok = (nxt < k.size) & (k[np.minimum(nxt, k.size - 1)] == k + lag)
    return idx[order[ok]], idx[order[nxt[ok]]]


def persistence_from(params) -> Persistence:
    w, rs, rf = (float(x) for x in params)
    rs, rf = max(rs, rf), min(rs, rf)
    return Persistence(weight_slow=round(min(max(w, 0.0), 1.0), 6),
                       rho_slow=round(min(max(rs, 0.0), 0.999), 6),
                       rho_fast=round(min(max(rf, 0.0), 0.999), 6))


def _acf_fit(acf: np.ndarray, n: np.ndarray, lags=LAGS) -> Persistence:
    """Persistence whose correlation at `lags` is nearest the empirical `acf` (least squares
    weighted by the pairs behind each lag)."""
    lags = np.asarray(lags, float)
    ok = n >= 10
    if not ok.any():
        return STILL

    def loss(th):
        p = Persistence(*th)
        return float(np.sum(n[ok] * (p.acf(lags[ok]) - acf[ok]) ** 2))

    best = None
    for start in ((0.5, 0.95, 0.5), (0.2, 0.99, 0.7), (0.8, 0.9, 0.3)):
        r = minimize(loss, start, method="L-BFGS-B",
                     bounds=[(0.0, 1.0), (0.0, 0.999), (0.0, 0.999)])
        if best is None or r.fun < best.fun:
            best = r
    return persistence_from(best.x)


def fit_persistence(values: list, seq, frame, ident, lags=LAGS) -> Persistence:
    """Persistence of per-box normal scores (one array per channel, pooled) of label tracks."""
    acf, n = [], []
    for lag in lags:
        a, b = [], []
        for x in values:
            i, j = consecutive(seq, frame, ident, np.isfinite(x), lag)
            a.append(x[i])
            b.append(x[j])
        a, b = np.concatenate(a), np.concatenate(b)
        n.append(a.size)
        acf.append(np.corrcoef(a, b)[0, 1] if a.size >= 10 and a.std() > 0 and b.std() > 0
                   else 0.0)
    return _acf_fit(np.clip(np.nan_to_num(np.asarray(acf)), 0, 1), np.asarray(n, float), lags)
