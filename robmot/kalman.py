"""C. Constant-acceleration Kalman filter, batched over all tracks (paper eq. "kf").

State per track x = (x, y, vx, vy, ax, ay), observation z = (x, y), H = [I₂ 0 0].

    predict:  x = F x                 P = F P Fᵀ + Q
    update:   ỹ = z − H x             S = H P Hᵀ + R + D_t
              K = P Hᵀ S⁻¹            x = x + K ỹ          P = (I − K H) P

F, Q, H, R and D_t are block-diagonal per axis and P starts diagonal, so the two axes never
couple: the 6×6 filter is exactly two independent 3×3 filters on (p, v, a) with a scalar
innovation each. We store the state as (T, 2, 3) = (track, axis, [p v a]) and the covariance
as (T, 2, 3, 3); S is then a scalar per axis and S⁻¹ a division — the same numbers as the
6×6 form (tests check this against filterpy's KalmanFilter to 1e-9).

With ``dt_model="range"`` the measurement part R + D_t differs per detection (see
`detection_noise`): the update takes it row by row instead of the constant pair.

Q is the authors' constant-acceleration noise with two white-noise intensities: q_v on the
(position, velocity) block of a constant-velocity model and q_a on the white-jerk
constant-acceleration blocks (dt⁵/20, dt⁴/8, dt³/6, dt³/3, dt²/2, dt).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robmot._typing import FloatArray

if TYPE_CHECKING:
    from robmot.config import TrackerConfig


def transition(dt: float) -> FloatArray:
    """F for one axis, (p, v, a)."""
    return np.array([[1.0, dt, dt * dt / 2.0],
                     [0.0, 1.0, dt],
                     [0.0, 0.0, 1.0]])


def process_noise(dt: float, q_v: float, q_a: float) -> FloatArray:
    """Q for one axis, (p, v, a)."""
    return np.array([
        [dt**5 / 20 * q_a + dt**3 / 3 * q_v, dt**4 / 8 * q_a + dt**2 / 2 * q_v, dt**3 / 6 * q_a],
        [dt**4 / 8 * q_a + dt**2 / 2 * q_v,  dt**3 / 3 * q_a + dt * q_v,        dt**2 / 2 * q_a],
        [dt**3 / 6 * q_a,                     dt**2 / 2 * q_a,                   dt * q_a],
    ])


def detection_noise(config: TrackerConfig, xyz_lidar: ArrayLike,
                    heading: float | FloatArray) -> FloatArray:
    """(M,2) R + D_t(r) of each detection along the world x and y axes (dt_model="range").

    D_t(r) = diag(σx²(r), σy²(r)) lies along the LiDAR's axes, σ²(r) = dt_var + dt_var_r2·r²
    at the detection's BEV range r (LiDAR frame). Turned into the world frame by the ego
    heading θ it is R_θ D Rᵀ_θ, whose diagonal is
        σ_wx² = σx² cos²θ + σy² sin²θ,    σ_wy² = σx² sin²θ + σy² cos²θ,
    the variance each world axis sees. The off-diagonal (σx² − σy²) sinθ cosθ is left out: the
    filter keeps its two axes decoupled (two 3×3 filters, the structure a diagonal D_t gives),
    which is exact whenever θ is a multiple of 90° — always with identity poses, as on the
    KITTI files here — and otherwise drops a correlation of at most (σx² − σy²)/2.
    `heading` is θ per detection (M,) or one θ for all [rad]; without D_t only R is left."""
    c = config
    xyz_lidar = np.asarray(xyz_lidar, dtype=np.float64)
    m = xyz_lidar.shape[0]
    if not c.use_dt_noise:
        return np.full((m, 2), max(c.r_var, 1e-9))
    r2 = xyz_lidar[:, 0] ** 2 + xyz_lidar[:, 1] ** 2
    # σ²(r) = dt_var + dt_var_r2 · r²  (LiDAR axes)
    sx2 = c.dt_var_x + c.dt_var_x_r2 * r2
    sy2 = c.dt_var_y + c.dt_var_y_r2 * r2
    cs = np.cos(heading) ** 2
    sn = np.sin(heading) ** 2
    out = np.empty((m, 2))
    out[:, 0] = c.r_var + sx2 * cs + sy2 * sn
    out[:, 1] = c.r_var + sx2 * sn + sy2 * cs
    return np.maximum(out, 1e-9)


def full_matrices(
        dt: float, q_v: float, q_a: float,
) -> tuple[NDArray[np.floating[Any]], NDArray[np.floating[Any]], FloatArray]:
    """F (6×6), Q (6×6), H (2×6) in the (x, y, vx, vy, ax, ay) order, for reference filters."""
    F3, Q3 = transition(dt), process_noise(dt, q_v, q_a)
    F = np.kron(F3, np.eye(2))
    Q = np.kron(Q3, np.eye(2))
    H = np.zeros((2, 6))
    H[0, 0] = H[1, 1] = 1.0
    return F, Q, H


class CAFilterBank:
    """The constant matrices of the filter; states and covariances live in the tracker."""

    def __init__(self, dt: float, q_v: float, q_a: float, p0: tuple[float, float, float],
                 noise_var: tuple[float, float]) -> None:
        self.F = transition(dt)
        self.Ft = self.F.T.copy()
        self.Q = process_noise(dt, q_v, q_a)
        self.P0 = np.diag(np.asarray(p0, dtype=np.float64))
        # R + D_t per axis (x, y): the innovation covariance's measurement part
        self.noise = np.asarray(noise_var, dtype=np.float64)

    def init(self, z: FloatArray) -> tuple[FloatArray, FloatArray]:
        """New tracks at observed positions z (n,2): zero velocity and acceleration."""
        n = z.shape[0]
        x = np.zeros((n, 2, 3))
        x[:, :, 0] = z
        P = np.broadcast_to(self.P0, (n, 2, 3, 3)).copy()
        return x, P

    def predict(self, x: FloatArray, P: FloatArray) -> tuple[FloatArray, FloatArray]:
        # x = F x ;  P = F P Fᵀ + Q
        return x @ self.Ft, self.F @ P @ self.Ft + self.Q

    def update(self, x: FloatArray, P: FloatArray, z: FloatArray,
               noise: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
        """Update tracks x (n,2,3), P (n,2,3,3) with observations z (n,2); `noise` (n,2) is
        each observation's R + D_t (dt_model="range"), else the constant pair."""
        # ỹ = z − H x
        y = z - x[:, :, 0]
        # S = H P Hᵀ + R + D_t   (a scalar per axis)
        S = P[:, :, 0, 0] + (self.noise if noise is None else noise)
        # K = P Hᵀ S⁻¹
        K = P[:, :, :, 0] / S[:, :, None]
        # x = x + K ỹ
        x = x + K * y[:, :, None]
        # P = (I − K H) P = P − K (H P)
        P = P - K[:, :, :, None] * P[:, :, None, 0, :]
        return x, P
