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

Q is the authors' constant-acceleration noise with two white-noise intensities: q_v on the
(position, velocity) block of a constant-velocity model and q_a on the white-jerk
constant-acceleration blocks (dt⁵/20, dt⁴/8, dt³/6, dt³/3, dt²/2, dt).
"""
from __future__ import annotations

import numpy as np


def transition(dt: float) -> np.ndarray:
    """F for one axis, (p, v, a)."""
    return np.array([[1.0, dt, dt * dt / 2.0],
                     [0.0, 1.0, dt],
                     [0.0, 0.0, 1.0]])


def process_noise(dt: float, q_v: float, q_a: float) -> np.ndarray:
    """Q for one axis, (p, v, a)."""
    return np.array([
        [dt**5 / 20 * q_a + dt**3 / 3 * q_v, dt**4 / 8 * q_a + dt**2 / 2 * q_v, dt**3 / 6 * q_a],
        [dt**4 / 8 * q_a + dt**2 / 2 * q_v,  dt**3 / 3 * q_a + dt * q_v,        dt**2 / 2 * q_a],
        [dt**3 / 6 * q_a,                     dt**2 / 2 * q_a,                   dt * q_a],
    ])


def full_matrices(dt: float, q_v: float, q_a: float):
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
                 noise_var: tuple[float, float]):
        self.F = transition(dt)
        self.Ft = self.F.T.copy()
        self.Q = process_noise(dt, q_v, q_a)
        self.P0 = np.diag(np.asarray(p0, dtype=np.float64))
        # R + D_t per axis (x, y): the innovation covariance's measurement part
        self.noise = np.asarray(noise_var, dtype=np.float64)

    def init(self, z: np.ndarray):
        """New tracks at observed positions z (n,2): zero velocity and acceleration."""
        n = z.shape[0]
        x = np.zeros((n, 2, 3))
        x[:, :, 0] = z
        P = np.broadcast_to(self.P0, (n, 2, 3, 3)).copy()
        return x, P

    def predict(self, x: np.ndarray, P: np.ndarray):
        # x = F x ;  P = F P Fᵀ + Q
        return x @ self.Ft, self.F @ P @ self.Ft + self.Q

    def update(self, x: np.ndarray, P: np.ndarray, z: np.ndarray):
        """Update tracks x (n,2,3), P (n,2,3,3) with observations z (n,2)."""
        # ỹ = z − H x
        y = z - x[:, :, 0]
        # S = H P Hᵀ + R + D_t   (a scalar per axis)
        S = P[:, :, 0, 0] + self.noise
        # K = P Hᵀ S⁻¹
        K = P[:, :, :, 0] / S[:, :, None]
        # x = x + K ỹ
        x = x + K * y[:, :, None]
        # P = (I − K H) P = P − K (H P)
        P = P - K[:, :, :, None] * P[:, :, None, 0, :]
        return x, P
