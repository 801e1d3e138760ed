"""The detector's noise D_t from matched pairs (sim.fit.match): the paper's mean and population
variance per LiDAR axis (estimate, NoiseEstimate), per range bin with the fitted
sigma^2(r) = a + b r^2 (estimate_by_range, RangeNoise; fit_variance, which the profile fit's
localisation uses too). `robmot calibrate` (sim.fit.calibrate over whole folders) prints them
as preset fragments.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize, nnls

from sim.base.errors import UserError


@dataclass(frozen=True)
class NoiseEstimate:
    """Per-axis mean and population variance of truth - detection over matched pairs."""

    mu_x: float
    mu_y: float
    var_x: float     # sigma_x^2 [m^2] -> dt_var_x
    var_y: float     # sigma_y^2 [m^2] -> dt_var_y
    pairs: int

    def fragment(self, note: str = "") -> str:
        lines = [f"# D_t per the paper's eq. process_noise_eq over {self.pairs} matched pairs"
                 f"{note}; mu is truth - detection [m]",
                 f"dt_var_x: {self.var_x:.6f}",
                 f"dt_var_y: {self.var_y:.6f}",
                 f"# mu_x: {self.mu_x:.6f}",
                 f"# mu_y: {self.mu_y:.6f}",
                 f"# pairs: {self.pairs}"]
        return "\n".join(lines)


# range bins of --by-range [m]: 10 m wide to 60 m, then 60-80 and beyond
RANGE_EDGES_M = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 80.0)


@dataclass(frozen=True)
class RangeNoise:
    """D_t by range: per-bin population variances along the LiDAR x (forward) and y (lateral)
    axes, and the fitted model sigma^2(r) = a + b * r^2 per axis (r = BEV range of the truth
    box [m]; maximum likelihood of Gaussian residuals, a, b >= 0)."""

    edges: tuple        # lower bin edges [m]; the last bin is open
    pairs: tuple        # matched pairs per bin
    var_x: tuple        # per-bin variance along x [m^2] (None where a bin has < 2 pairs)
    var_y: tuple
    a_x: float          # [m^2]
    b_x: float          # [m^2 / m^2]
    a_y: float
    b_y: float
    total: int

    def model(self, r):
        r2 = np.asarray(r, dtype=float) ** 2
        return self.a_x + self.b_x * r2, self.a_y + self.b_y * r2

    def bin_label(self, i: int) -> str:
        lo = self.edges[i]
        return f"{lo:g}-{self.edges[i + 1]:g}" if i + 1 < len(self.edges) else f"{lo:g}+"

    def table(self) -> str:
        """Per bin: pairs, measured and modelled variances, measured / model."""
        mids = [(self.edges[i] + self.edges[i + 1]) / 2 if i + 1 < len(self.edges)
                else self.edges[i] + 10.0 for i in range(len(self.edges))]
        lines = ["# range [m]   pairs   var_x  model_x  ratio   var_y  model_y  ratio   "
                 "(model at the bin centre)"]
        for i, mid in enumerate(mids):
            mx, my = self.model(mid)
            vx, vy = self.var_x[i], self.var_y[i]
            if vx is None:
                lines.append(f"# {self.bin_label(i):10s} {self.pairs[i]:7d}   (too few pairs)")
                continue
            lines.append(f"# {self.bin_label(i):10s} {self.pairs[i]:7d}  {vx:.4f}  {mx:.4f}  "
                         f"{vx / mx:5.2f}  {vy:.4f}  {my:.4f}  {vy / my:5.2f}")
        return "\n".join(lines)

    def fragment(self, note: str = "") -> str:
        return "\n".join([
            f"# D_t by range over {self.total} matched pairs{note}: sigma^2(r) = a + b r^2 per "
            "LiDAR axis (x forward, y lateral), r = BEV range [m]",
            self.table(),
            "dt_model: range",
            f"dt_var_x: {self.a_x:.6f}",
            f"dt_var_x_r2: {self.b_x:.3e}",
            f"dt_var_y: {self.a_y:.6f}",
            f"dt_var_y_r2: {self.b_y:.3e}"])


def estimate_by_range(res: np.ndarray, xy: np.ndarray, edges=RANGE_EDGES_M) -> RangeNoise:
    """Per-bin variances and the a + b r^2 fit of truth - detection residuals `res` (N,2) of
    truth boxes at LiDAR-frame positions `xy` (N,2)."""
    if res.shape[0] < 2:
        raise UserError("no detection matched a truth box within the gate: nothing to estimate")
    r = np.hypot(xy[:, 0], xy[:, 1])
    b = np.searchsorted(np.asarray(edges), r, side="right") - 1
    pairs, vx, vy = [], [], []
    for i in range(len(edges)):
        e = res[b == i]
        pairs.append(int(e.shape[0]))
        v = ((e - e.mean(axis=0)) ** 2).mean(axis=0) if e.shape[0] >= 2 else (None, None)
        vx.append(None if v[0] is None else float(v[0]))
        vy.append(None if v[1] is None else float(v[1]))
    sq = (res - res.mean(axis=0)) ** 2
    (ax, bx), (ay, by) = (fit_variance(r, sq[:, k]) for k in (0, 1))
    return RangeNoise(tuple(edges), tuple(pairs), tuple(vx), tuple(vy), ax, bx, ay, by,
                      int(res.shape[0]))


def fit_variance(r: np.ndarray, sq: np.ndarray) -> tuple[float, float]:
    """(a, b) of v(r) = a + b r^2 by maximum likelihood of zero-mean Gaussian residuals with
    squared values `sq` (least squares would let the many near boxes' small variances be
    swamped by the far ones'); started from the least-squares fit, a, b >= 0."""
    r2 = r ** 2
    (a0, b0), _ = nnls(np.column_stack([np.ones_like(r), r2]), sq)
    v_floor = 1e-8

    def nll(p):                     # p = log a, log b
        v = np.exp(p[0]) + np.exp(p[1]) * r2 + v_floor
        return 0.5 * np.sum(np.log(v) + sq / v)

    start = np.log([max(a0, 1e-6), max(b0, 1e-9)])
    best = minimize(nll, start, method="Nelder-Mead",
                    options={"xatol": 1e-6, "fatol": 1e-9, "maxiter": 2000})
    a, b = np.exp(best.x)
    return float(a), float(b)


def estimate(res: np.ndarray) -> NoiseEstimate:
    """The paper's mu and population sigma^2 per axis."""
    n = res.shape[0]
    if n == 0:
        raise UserError("no detection matched a truth box within the gate: nothing to estimate")
    mu = res.mean(axis=0)
    var = ((res - mu) ** 2).mean(axis=0)       # 1/N, not 1/(N-1): the paper's equation
    return NoiseEstimate(float(mu[0]), float(mu[1]), float(var[0]), float(var[1]), n)
