"""Model-aided navigation of x: a Kalman filter that predicts the surge speed from the thrust command.

The constant-velocity filter of :mod:`xauv_mj.sensors.fusion` models the velocity as a random
walk. Without the DVL it has only the 1 Hz acoustic fix, so it cannot follow the surge speed
when the thrust changes, and the controller, fed its lagging x, makes the thrust change more
(README "Sensors and faults": 0.59 m rms x error in closed loop after the DVL's failure). This
filter integrates the vehicle's own surge equation instead, paper eq. (3)'s
u' = f_u(theta, u, w, q) + eta X_T / m_u (:func:`xauv_mj.vehicle.paper_model.f_u`, the model's one
definition), with the thrust the vehicle commanded, plus a slowly walking acceleration bias b
that takes up what the model misses (the plant's differences, currents, a weak thruster).
The kinematics are paper eq. (1): x' = u cos(theta) + w sin(theta). The acoustic fix measures x,
the DVL (while valid) measures u.

A thrust efficiency eta multiplies the commanded thrust: a weak thruster (task ``thrust_loss``)
makes an error proportional to a thrust that changes every step, which no slow bias follows.
State (x m, u m/s, b m/s^2, eta); the discrete model is the explicit Euler step of those equations,
linearised in u for the covariance (an extended Kalman filter; Bar-Shalom, Li and Kirubarajan,
"Estimation with Applications to Tracking and Navigation", 2001, sec. 10.3).
"""

from __future__ import annotations

import math

import numpy as np

from xauv_mj.sensors.fusion import kalman_update
from xauv_mj.vehicle.paper_model import f_u
from xauv_mj.vehicle.params import VehicleParams

_DU = 1e-4  # m/s, step of the central difference of f_u in u (f_u is smooth: quadratic drag)


class SurgeFilter:
    """Extended Kalman filter of x with the surge model: state (x m, u m/s, b m/s^2)."""

    def __init__(
        self, params: VehicleParams, accel_density: float, bias_density: float, efficiency_density: float
    ):
        self.params = params
        # (m/s^2)^2/Hz: white surge acceleration the model misses, the bias' random walk
        # ((m/s^3)^2/Hz) and the thrust efficiency's (1/s)
        self.accel_density = float(accel_density)
        self.bias_density = float(bias_density)
        self.efficiency_density = float(efficiency_density)
        self.x = np.zeros(4)
        self.P = np.eye(4)

    def reset(self, position: float, position_var: float, surge: float, surge_var: float) -> None:
        """Start at ``position`` and ``surge`` speed with the given variances, no bias and a healthy
        thruster (their variances from their densities over 100 s: priors wide enough for the
        plant's differences)."""
        self.x = np.array([position, surge, 0.0, 1.0])
        self.P = np.diag(
            [position_var, surge_var, 100.0 * self.bias_density, 100.0 * self.efficiency_density]
        )

    def acceleration(self, theta: float, u: float, w: float, q: float, thrust: float) -> float:
        """The model's surge acceleration u' = f_u + X_T / m_u (paper eq. (3)), m/s^2, without b."""
        return f_u(self.params, theta, u, w, q) + thrust / self.params.m_u

    def predict(self, h: float, theta: float, w: float, q: float, thrust: float) -> None:
        """Advance by h seconds with the pitch, heave speed, pitch rate and thrust held (Euler)."""
        if h <= 0.0:
            return
        x, u, b, eta = self.x
        c, s = math.cos(theta), math.sin(theta)
        a = self.acceleration(theta, u, w, q, eta * thrust)
        slope = (f_u(self.params, theta, u + _DU, w, q) - f_u(self.params, theta, u - _DU, w, q)) / (2 * _DU)
        g = thrust / self.params.m_u  # m/s^2 per unit of efficiency
        self.x = np.array([x + h * (u * c + w * s), u + h * (a + b), b, eta])
        F = np.eye(4)
        F[0, 1], F[1, 1], F[1, 2], F[1, 3] = h * c, 1.0 + h * slope, h, h * g
        qa, qb = self.accel_density, self.bias_density
        # white acceleration on u (the Wiener-process block, through x' = u cos(theta)), on b, on eta
        Q = np.zeros((4, 4))
        Q[:3, :3] = [
            [qa * c * c * h**3 / 3.0, qa * c * h**2 / 2.0, 0.0],
            [qa * c * h**2 / 2.0, qa * h + qb * h**3 / 3.0, qb * h**2 / 2.0],
            [0.0, qb * h**2 / 2.0, qb * h],
        ]
        Q[3, 3] = self.efficiency_density * h
        self.P = F @ self.P @ F.T + Q

    def update(self, index: int, value: float, variance: float) -> None:
        """Fuse a measurement of state ``index`` (0 position, 1 surge speed) with noise ``variance``."""
        self.x, self.P = kalman_update(self.x, self.P, index, value, variance)

    @property
    def position(self) -> float:
        return float(self.x[0])

    @property
    def surge(self) -> float:
        """The estimated surge speed u, m/s."""
        return float(self.x[1])

    @property
    def thrust_efficiency(self) -> float:
        """The estimated fraction of the commanded thrust the thruster delivers."""
        return float(self.x[3])
