"""Model-aided navigation of x: a Kalman filter that predicts the surge speed from the thrust command.

The constant-velocity filter of :mod:`xauv_mj.sensors.fusion` models the velocity as a random
walk. Without the DVL it has only the 1 Hz acoustic fix, so it cannot follow the surge speed
when the thrust changes, and the controller, fed its lagging x, makes the thrust change more
(docs/sensors.md: 0.59 m rms x error in closed loop after the DVL's failure). This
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
    """Extended Kalman filter of the horizontal position with the surge model.

    State (x m, [free: y m,] u m/s, b m/s^2, eta). On a free (6-DOF) plant the horizontal speed
    u cos(theta) + w sin(theta) is turned by the heading, and the sway speed v is added across
    it (small roll, as the suite's other filters).
    """

    def __init__(
        self,
        params: VehicleParams,
        accel_density: float,
        bias_density: float,
        efficiency_density: float,
        free: bool = False,
    ):
        self.params = params
        # (m/s^2)^2/Hz: white surge acceleration the model misses, the bias' random walk
        # ((m/s^3)^2/Hz) and the thrust efficiency's (1/s)
        self.accel_density = float(accel_density)
        self.bias_density = float(bias_density)
        self.efficiency_density = float(efficiency_density)
        self.n = 2 if free else 1  # horizontal coordinates: x, or x and y
        self.x = np.zeros(self.n + 3)
        self.P = np.eye(self.n + 3)

    def reset(self, position, position_var: float, surge: float, surge_var: float) -> None:
        """Start at ``position`` (x, or (x, y)) and ``surge`` speed with the given variances, no
        bias and a healthy thruster (their variances from their densities over 100 s: priors wide
        enough for the plant's differences)."""
        position = np.atleast_1d(np.asarray(position, dtype=float))
        self.x = np.concatenate((position, [surge, 0.0, 1.0]))
        priors = [100.0 * self.bias_density, 100.0 * self.efficiency_density]
        self.P = np.diag([position_var] * self.n + [surge_var] + priors)

    def acceleration(self, theta: float, u: float, w: float, q: float, thrust: float) -> float:
        """The model's surge acceleration u' = f_u + X_T / m_u (paper eq. (3)), m/s^2, without b."""
        return f_u(self.params, theta, u, w, q) + thrust / self.params.m_u

    def predict(
        self,
        h: float,
        theta: float,
        w: float,
        q: float,
        thrust: float,
        heading: float = 0.0,
        sway: float = 0.0,
    ) -> None:
        """Advance by h seconds with the pitch, heave speed, pitch rate and thrust (and, free, the
        heading and sway speed) held (explicit Euler)."""
        if h <= 0.0:
            return
        n = self.n
        u, b, eta = self.x[n:]
        c, s = math.cos(theta), math.sin(theta)
        a = self.acceleration(theta, u, w, q, eta * thrust)
        slope = (f_u(self.params, theta, u + _DU, w, q) - f_u(self.params, theta, u - _DU, w, q)) / (2 * _DU)
        along = u * c + w * s  # horizontal speed along the heading, paper eq. (1)
        if n == 1:
            rates, gain = [along], [c]  # the position rates and their slopes in u
        else:
            ch, sh = math.cos(heading), math.sin(heading)
            rates = [along * ch - sway * sh, along * sh + sway * ch]
            gain = [c * ch, c * sh]
        g = thrust / self.params.m_u  # m/s^2 per unit of efficiency
        self.x = np.concatenate((self.x[:n] + h * np.array(rates), [u + h * (a + b), b, eta]))
        F = np.eye(n + 3)
        F[:n, n] = [h * gi for gi in gain]
        F[n, n], F[n, n + 1], F[n, n + 2] = 1.0 + h * slope, h, h * g
        self.P = F @ self.P @ F.T + self._process_noise(h, gain)

    def _process_noise(self, h: float, gain) -> np.ndarray:
        """Q of white accelerations on u (the Wiener-process block, through the position rates'
        slopes ``gain``), on b (its walk) and on eta."""
        n, qa, qb = self.n, self.accel_density, self.bias_density
        Q = np.zeros((n + 3, n + 3))
        for i in range(n):
            for j in range(n):
                Q[i, j] = qa * gain[i] * gain[j] * h**3 / 3.0
            Q[i, n] = Q[n, i] = qa * gain[i] * h**2 / 2.0
        Q[n, n] = qa * h + qb * h**3 / 3.0
        Q[n, n + 1] = Q[n + 1, n] = qb * h**2 / 2.0
        Q[n + 1, n + 1] = qb * h
        Q[n + 2, n + 2] = self.efficiency_density * h
        return Q

    def update(self, index: int, value: float, variance: float) -> None:
        """Fuse a measurement of state ``index`` (position coordinates first, then the surge speed
        at :attr:`n`) with noise ``variance``."""
        self.x, self.P = kalman_update(self.x, self.P, index, value, variance)

    @property
    def position(self) -> float:
        """The estimated x, m."""
        return float(self.x[0])

    @property
    def lateral(self) -> float:
        """The estimated y, m (free plants; 0 on planar ones)."""
        return float(self.x[1]) if self.n == 2 else 0.0

    @property
    def surge(self) -> float:
        """The estimated surge speed u, m/s."""
        return float(self.x[self.n])

    @property
    def thrust_efficiency(self) -> float:
        """The estimated fraction of the commanded thrust the thruster delivers."""
        return float(self.x[self.n + 2])
