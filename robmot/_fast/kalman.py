"""C. The constant-acceleration Kalman filter of the compiled backend, one track at a time
(both axes); robmot/kalman.py is the numpy side."""
from __future__ import annotations

from typing import TYPE_CHECKING

from numba import njit

if TYPE_CHECKING:
    from typing import Any, TypeAlias

    import numpy as np

    from robmot._typing import FloatArray

    Int: TypeAlias = int | np.integer[Any]


@njit(cache=True)
def _kf_update(X: FloatArray, P: FloatArray, i: Int, zx: float, zy: float, noise_x: float,
               noise_y: float) -> None:
    """Track i, both axes: S = P₀₀ + R + D_t, K = P[:,0] / S, x += K ỹ, P −= K (H P)."""
    for a in range(2):
        y = (zx if a == 0 else zy) - X[i, a, 0]
        h0, h1, h2 = P[i, a, 0, 0], P[i, a, 0, 1], P[i, a, 0, 2]
        S = h0 + (noise_x if a == 0 else noise_y)
        for r in range(3):
            k = P[i, a, r, 0] / S
            X[i, a, r] += k * y
            P[i, a, r, 0] -= k * h0
            P[i, a, r, 1] -= k * h1
            P[i, a, r, 2] -= k * h2


@njit(cache=True)
def _kf_predict(X: FloatArray, P: FloatArray, i: Int, F: FloatArray, Q: FloatArray) -> None:
    """x = F x;  P = (F P) Fᵀ + Q, per axis, for track i.

    F = [[1, dt, dt²/2], [0, 1, dt], [0, 0, 1]]: its zero terms are left out and its unit
    terms not multiplied, which gives bit for bit the full 3×3 products (x·1 = x, x + 0 = x)."""
    f01, f02, f12 = F[0, 1], F[0, 2], F[1, 2]
    for a in range(2):
        X[i, a, 0] = X[i, a, 0] + X[i, a, 1] * f01 + X[i, a, 2] * f02
        X[i, a, 1] = X[i, a, 1] + X[i, a, 2] * f12
        p00, p01, p02 = P[i, a, 0, 0], P[i, a, 0, 1], P[i, a, 0, 2]
        p10, p11, p12 = P[i, a, 1, 0], P[i, a, 1, 1], P[i, a, 1, 2]
        p20, p21, p22 = P[i, a, 2, 0], P[i, a, 2, 1], P[i, a, 2, 2]
        # A = F P
        a00 = p00 + f01 * p10 + f02 * p20
        a01 = p01 + f01 * p11 + f02 * p21
        a02 = p02 + f01 * p12 + f02 * p22
        a10 = p10 + f12 * p20
        a11 = p11 + f12 * p21
        a12 = p12 + f12 * p22
        # P = A Fᵀ + Q
        P[i, a, 0, 0] = (a00 + a01 * f01 + a02 * f02) + Q[0, 0]
        P[i, a, 0, 1] = (a01 + a02 * f12) + Q[0, 1]
        P[i, a, 0, 2] = a02 + Q[0, 2]
        P[i, a, 1, 0] = (a10 + a11 * f01 + a12 * f02) + Q[1, 0]
        P[i, a, 1, 1] = (a11 + a12 * f12) + Q[1, 1]
        P[i, a, 1, 2] = a12 + Q[1, 2]
        P[i, a, 2, 0] = (p20 + p21 * f01 + p22 * f02) + Q[2, 0]
        P[i, a, 2, 1] = (p21 + p22 * f12) + Q[2, 1]
        P[i, a, 2, 2] = p22 + Q[2, 2]

