"""Localisation.volatility: the errors' shared per-object scale (κ) and its persistence,
fitted by simulated moments of the normal scores' magnitudes (fit_volatility)."""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize
from scipy.special import ndtri

from sim.fit.persistence import consecutive
from sim.sensor.fitted import STILL, Persistence, volatile_cdf

VOL_LAGS = (1, 2, 5, 10, 20)     # [frames] lags of the magnitudes' autocorrelation
VOL_DRAWS = 10000


def _magnitude_moments(ns, pairs_of) -> np.ndarray:
    """The moments `fit_volatility` matches: corr(|n_t|, |n_t+lag|) per channel and lag
    (pairs_of(channel, lag) -> index pairs), then the lag-0 correlations of the channels'
    magnitudes (upper triangle)."""
    k = ns.shape[1]
    out = []
    for lag in VOL_LAGS:
        for c in range(k):
            i, j = pairs_of(c, lag)
            out.append(np.corrcoef(np.abs(ns[i, c]), np.abs(ns[j, c]))[0, 1] if i.size >= 10
                       else np.nan)
    ok = np.all(np.isfinite(ns), axis=1)
    m = np.corrcoef(np.abs(ns[ok]).T)
    out += list(m[np.triu_indices(k, 1)])
    return np.asarray(out)


def fit_volatility(ns, seq, frame, ident, persistence, corr):
    """(κ, persistence of v, summary) of Localisation.volatility: the real errors' normal
    scores (within their class tables) are more alike in size from frame to frame, and across
    channels, than the signed copula gives (CasA: |x| lag-1 correlation 0.58 where a Gaussian
    of its signed 0.74 gives about 0.50; |yaw| 0.52 for a signed 0.52). The model's moments —
    corr(|n_t|, |n_t+lag|) per channel at VOL_LAGS and the lag-0 correlations of the channels'
    magnitudes, n the normal score Φ⁻¹(volatile_cdf(exp(κ v) e, κ)) clipped as the data's —
    are drawn (common random numbers, the channels' own persistence and copula) and matched to
    the data's by least squares over κ and v's AR(1) ρ."""


    def pairs_of(c, lag):
        return consecutive(seq, frame, ident, np.isfinite(ns[:, c]), lag)

    real = _magnitude_moments(ns, pairs_of)
    ok = np.isfinite(real)
    k = ns.shape[1]
    rng = np.random.default_rng(0)
    chol = np.linalg.cholesky(np.asarray(corr, float))
    z0 = rng.standard_normal((VOL_DRAWS, k)) @ chol.T
    zn = rng.standard_normal((VOL_DRAWS, k)) @ chol.T
    v0, vn = rng.standard_normal(VOL_DRAWS), rng.standard_normal(VOL_DRAWS)
    acf = np.array([[p.acf(lag) for p in persistence] for lag in VOL_LAGS])   # (lags, k)
    clip = float(ndtri(0.995))

    def model(th) -> np.ndarray:
        kappa, rho = float(th[0]), float(th[1])

        def score(z, v):
            return np.clip(ndtri(np.clip(volatile_cdf(np.exp(kappa * v)[:, None] * z, kappa),
                                         1e-12, 1 - 1e-12)), -clip, clip)
        n0 = score(z0, v0)
        out = []
        for li, lag in enumerate(VOL_LAGS):
            a = acf[li][None, :]
            z1 = a * z0 + np.sqrt(1 - a * a) * zn
            r = rho ** lag
            n1 = score(z1, r * v0 + math.sqrt(1 - r * r) * vn)
            for c in range(k):
                out.append(np.corrcoef(np.abs(n0[:, c]), np.abs(n1[:, c]))[0, 1])
        m = np.corrcoef(np.abs(n0).T)
        return np.asarray(out + list(m[np.triu_indices(k, 1)]))

    def loss(th) -> float:
        if not (0.0 <= th[0] <= 1.5 and 0.0 <= th[1] <= 0.999):
            return 1e9
        return float(np.sum((model(th) - real)[ok] ** 2))

    grid = [(kk, rr) for kk in (0.05, 0.25, 0.5) for rr in (0.9, 0.99)]
    start = min(grid, key=loss)
    best = minimize(loss, np.asarray(start, float), method="Nelder-Mead",
                    options={"xatol": 5e-3, "fatol": 1e-6, "maxiter": 40})
    kappa, rho = (round(float(x), 4) for x in best.x)
    if kappa < 0.02:
        kappa = 0.0
    fitted = model((kappa, rho))
    nl = len(VOL_LAGS) * k
    summary = {"magnitude_lag1_real": [round(float(x), 3) for x in real[:k]],
               "magnitude_lag1_drawn": [round(float(x), 3) for x in fitted[:k]],
               "magnitude_cross_mean_real": round(float(np.nanmean(real[nl:])), 3),
               "magnitude_cross_mean_drawn": round(float(np.mean(fitted[nl:])), 3)}
    return kappa, Persistence(weight_slow=1.0, rho_slow=rho, rho_fast=0.0) if kappa else STILL, \
        summary
