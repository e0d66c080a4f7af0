"""Depth fusion: a constant-velocity Kalman filter of one coordinate, and the Kalman update.

The pressure sensor measures the depth; the DVL, rotated to the inertial frame, measures its
rate. Between them the filter predicts with a constant velocity driven by white acceleration
noise (the discrete Wiener-process model; Bar-Shalom, Li and Kirubarajan, "Estimation with
Applications to Tracking and Navigation", 2001, sec. 6.3.2). The horizontal position has the
model-aided filter of :mod:`xauv_mj.sensors.model_aided`.
"""

from __future__ import annotations

import numpy as np


def kalman_update(x: np.ndarray, P: np.ndarray, index: int, value: float, variance: float):
    """(x, P) after the Kalman update with a measurement of state ``index`` of noise ``variance``."""
    innovation = value - x[index]
    s = P[index, index] + variance
    gain = P[:, index] / s
    P = P - np.outer(gain, P[index, :])
    return x + gain * innovation, 0.5 * (P + P.T)  # keep P symmetric against round-off


class PositionFilter:
    """Kalman filter of one coordinate: state (position m, velocity m/s)."""

    def __init__(self, accel_density: float):
        # (m/s^2)^2/Hz: the spectral density of the acceleration the filter does not model
        self.accel_density = float(accel_density)
        self.x = np.zeros(2)
        self.P = np.eye(2)

    def reset(self, position: float, position_var: float, velocity: float, velocity_var: float) -> None:
        """Start at ``position`` and ``velocity`` with the given variances (m^2, (m/s)^2)."""
        self.x = np.array([position, velocity], dtype=float)
        self.P = np.diag([position_var, velocity_var]).astype(float)

    def predict(self, h: float) -> None:
        """Advance by h seconds: x <- F x, P <- F P F' + Q of the Wiener-process model."""
        if h <= 0.0:
            return
        F = np.array([[1.0, h], [0.0, 1.0]])
        q = self.accel_density
        Q = q * np.array([[h**3 / 3.0, h**2 / 2.0], [h**2 / 2.0, h]])
        self.x = F @ self.x
        self.P = F @ self.P @ F.T + Q

    def update(self, index: int, value: float, variance: float) -> None:
        """Fuse a measurement of state ``index`` (0 position, 1 velocity) with noise ``variance``."""
        self.x, self.P = kalman_update(self.x, self.P, index, value, variance)

    @property
    def position(self) -> float:
        return float(self.x[0])
