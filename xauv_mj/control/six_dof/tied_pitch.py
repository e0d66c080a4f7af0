"""Inverted flight on two free fins that tie the pitch to the roll: an LQG inner loop (beyond the paper).

With fins 1, 4 or 2, 3 stuck the two free fins give the pitch and the roll moment in a fixed ratio
(M = +-5.25 K, :func:`xauv_mj.control.six_dof.roll_steering.tie`), and rolled over both are unstable. The
paper's pitch law asks for a pitch moment it expects at once; through the tie it gets it only
with a roll moment the roll loop must then cancel, and every setting of the three-axis allocator
and of a roll-offset steering tried fell back upright within 1.2-8.6 s (docs/six_dof.md). The linearization says why it need not: about the inverted trim of fins 1:+15 4:-15 deg
(:mod:`xauv_mj.vehicle.linearization`) the unstable modes, roll (4.86 1/s), pitch-heave (1.15) and
sway-yaw (0.64), are each reachable from the two free fins alone (PBH rank full, least singular
value 4-10e-3 of [A - z I, B]); what fails is the decoupled design, one axis per law, not the
physics. A state feedback on all of the state at once uses the two fins' two independent
directions for the three modes together.

:class:`TiedPitchPolicy` keeps the paper's surge law as the outer loop (its thrust in the
inverted flight's virtual frame, :func:`~xauv_mj.control.six_dof.inverted_flight.virtual_policy`: eq.
(27)-(33) on the ESO's u, so the along-path error is the paper's) and replaces, for these pairs
only, the pitch law, the lateral hold and the allocator by an LQR on the deviation from the trim
at the path angle of the reference (depth, lateral offset, attitude, velocities, rates), its fins
added to the trim's. The
velocities are not measured (the paper's premise): a steady-state Kalman filter on the same
linear model estimates u, v, w from the measured position, attitude and rates, with the thrust
command and the measured fin angles as its inputs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy import linalg

from xauv_mj.control.paper.trajectory import Sinusoid, path_speed
from xauv_mj.control.six_dof.inverted_flight import (
    ENTRY_DURATION,
    entry_path,
    virtual_observation,
    virtual_policy,
)
from xauv_mj.control.six_dof.path_trims import interpolated, path_angle, schedule_angles
from xauv_mj.control.six_dof.roll_steering import tie
from xauv_mj.errors import N_FINS
from xauv_mj.vehicle import linearization
from xauv_mj.vehicle.params import VehicleParams
from xauv_mj.vehicle.trim import Trim, TrimSolver, trim_vector

DT = 0.02  # s, the control step the plant is linearized over (tasks.CONTROL_TIMESTEP)
# LQR weights on (y, z, phi, theta, psi, u, v, w, p, q, r) (m, rad, m/s, rad/s): attitude first (the
# unstable roll and pitch), position and rates next, velocities least. R: a fin deviation of
# 10 deg costs as much as 1 deg of attitude error at Q's attitude weight of 100.
Q_DIAG = (1.0, 100.0, 100.0, 100.0, 10.0, 1.0, 1.0, 1.0, 10.0, 10.0, 10.0)
R_FIN = 100.0 / math.radians(10.0) ** 2 * math.radians(1.0) ** 2  # 1 / rad^2
# Kalman filter: process noise on the velocities and rates (the model's error), measurement noise
# of the measured entries (ideal sensors: small, the filter then follows the measurement).
MEASURED = (0, 1, 2, 3, 4, 8, 9, 10)  # y, z, phi, theta, psi, p, q, r
PROCESS_NOISE = 1e-6
MEASUREMENT_NOISE = 1e-8


def pitch_tied(stuck_fins: Mapping[int, float]) -> bool:
    """Whether ``stuck_fins`` {fin: rad} leaves two free fins that tie the pitch to the roll
    (fins 1, 4 or 2, 3 stuck)."""
    t = tie(stuck_fins)
    return t is not None and t[0] == "M"


def lqr_gain(A: np.ndarray, B: np.ndarray, q_diag=Q_DIAG) -> np.ndarray:
    """The discrete LQR gain (inputs x 11) of (A, B) with weights ``q_diag`` and :data:`R_FIN`."""
    R = R_FIN * np.eye(B.shape[1])
    P = linalg.solve_discrete_are(A, B, np.diag(q_diag), R)
    return np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)


def kalman_gain(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(C, L): the measured rows of the state and the steady-state Kalman gain (11 x 8) of A."""
    C = np.eye(len(A))[list(MEASURED)]
    P = linalg.solve_discrete_are(
        A.T, C.T, PROCESS_NOISE * np.eye(len(A)), MEASUREMENT_NOISE * np.eye(len(MEASURED))
    )
    return C, P @ C.T @ np.linalg.inv(C @ P @ C.T + MEASUREMENT_NOISE * np.eye(len(MEASURED)))


class TrimTable:
    """The inverted trims of a stuck set at :data:`~xauv_mj.control.six_dof.path_trims.N_ANGLES` path angles
    over the path's range (path_trims.schedule_angles), their (roll, pitch, heading, fins, thrust,
    alpha, beta) interpolated on the path angle of the reference."""

    def __init__(self, stuck: Mapping[int, float], speed: float, trajectory, solver: TrimSolver):
        self.trajectory = trajectory
        angles = schedule_angles(trajectory)
        trims = [solver.solve(stuck, speed, path_angle=float(g), branch="inverted") for g in angles]
        kept = [(g, r) for g, r in zip(angles, trims) if isinstance(r, Trim)]
        if not kept:
            raise ValueError(f"no inverted trim along the path for {dict(stuck)!r}: {trims[0].summary()}")
        self.angles = np.array([g for g, _ in kept])
        self.table = np.array([[*trim_vector(r), r.alpha, r.beta] for _, r in kept])
        # rolled over the trims' rolls straddle +-pi (fins 2:-30 3:+15 deg: +179.95 deg level):
        # interpolated without unwrapping, the reference would swing through 0
        self.table[:, 0] = np.unwrap(self.table[:, 0])
        self.level = min((r for _, r in kept), key=lambda r: abs(r.path_angle))

    def at(self, t: float) -> np.ndarray:
        """(roll, pitch, heading, delta_1..4, thrust, alpha, beta) at time t (s)."""
        return interpolated(self.angles, self.table, path_angle(self.trajectory, t))


class TiedPitchPolicy:
    """Inverted flight of a pitch-tied pair: the paper's surge law, an LQG on the fins.

    Parameters
    ----------
    scenario, trajectory, params : as for :class:`~xauv_mj.control.six_dof.inverted_flight.InvertedFlightPolicy`
        (launched rolled over on the inverted trim, :func:`~xauv_mj.control.six_dof.inverted_flight.inverted_launch`).
    level_entry : as for InvertedFlightPolicy (the path entered level over this time, s).
    """

    def __init__(
        self,
        *,
        scenario: Any,
        trajectory: Any = None,
        params: VehicleParams = VehicleParams(),
        level_entry=None,
        q_diag=Q_DIAG,
    ):
        stuck = dict(scenario.stuck_fin_map)
        if not pitch_tied(stuck):
            raise ValueError(
                f"TiedPitchPolicy flies two stuck fins that tie the pitch to the roll, got {stuck!r}"
            )
        trajectory = Sinusoid() if trajectory is None else trajectory
        self.path = entry_path(trajectory, scenario.initial_state[1], ENTRY_DURATION, level_entry)
        # The paper's surge law in the inverted flight's virtual frame; its thrust does not depend
        # on the fins, so its fin demands (not flown) need no lateral hold or trims.
        self.outer = virtual_policy(
            "proposed", scenario=scenario, trajectory=self.path, params=params, lateral_hold=False
        )
        self.name = "proposed+lqg"
        speed = path_speed(self.path)
        self.trims = TrimTable(stuck, speed, self.path, TrimSolver())
        A, B = linearization.linearize(self.trims.level, stuck)
        self.free = [i for i in range(N_FINS) if i + 1 not in stuck]
        self.A, self.B = A, B
        self.K = lqr_gain(A, B[:, [1 + i for i in self.free]], q_diag)
        self.C, self.L = kalman_gain(A)
        self.fin_max = params.fin_max
        self.estimate = np.zeros(len(A))
        self._last = None  # (reference action, action) of the last step, the filter's input

    @classmethod
    def for_environment(cls, env, **kwargs) -> TiedPitchPolicy:
        """The policy matched to ``env``'s scenario and trajectory (a free task launched rolled
        over, :func:`~xauv_mj.control.six_dof.inverted_flight.inverted_launch`)."""
        if not getattr(env.task, "free", False):
            raise ValueError("the pitch-tied LQG needs a free (6-DOF) task")
        kwargs.setdefault("trajectory", env.task.trajectory)
        return cls(scenario=env.task.scenario, **kwargs)

    def reference_state(self, t: float, row: np.ndarray) -> np.ndarray:
        """The trim state at time t: (y, z, phi, theta, psi, u, v, w, p, q, r) on the path."""
        _, z, xd, zd, _, _ = self.path.derivatives(t)
        U, alpha, beta = math.hypot(xd, zd), row[8], row[9]
        u, v, w = (
            U * math.cos(beta) * math.cos(alpha),
            U * math.sin(beta),
            U * math.cos(beta) * math.sin(alpha),
        )
        return np.array([0.0, z, row[0], row[1], row[2], u, v, w, 0.0, 0.0, 0.0])

    def __call__(self, timestep) -> np.ndarray:
        """The action [thrust, fin1..fin4]: the paper's thrust, the trim's fins plus the LQR's."""
        obs = timestep.observation
        t = float(obs["time"])
        thrust = float(self.outer(timestep._replace(observation=virtual_observation(obs)))[0])
        row = self.trims.at(t)
        measured = np.array(
            [
                obs["lateral"],
                obs["position"][1],
                obs["roll"],
                obs["pitch"],
                obs["heading"],
                0.0,
                0.0,
                0.0,
                obs["roll_rate"],
                obs["pitch_rate"],
                obs["yaw_rate"],
            ],
            dtype=float,
        )
        self._filter(linearization.state_error(measured, self.reference_state(t, row)), obs, timestep.first())
        fins = np.array(row[3:7])
        fins[self.free] -= self.K @ self.estimate
        action = np.concatenate([[thrust], np.clip(fins, -self.fin_max, self.fin_max)])
        self._last = (np.concatenate([[row[7]], row[3:7]]), action)
        return action

    def _filter(self, error: np.ndarray, obs, first: bool) -> None:
        """The Kalman filter's predict (last step's input) and update (this step's measurement)."""
        if first or self._last is None:
            self.estimate = np.zeros(len(self.A))
        else:
            reference, action = self._last
            applied = np.concatenate([action[:1], np.asarray(obs["fin_angles"], dtype=float)])
            self.estimate = self.A @ self.estimate + self.B @ (applied - reference)
        innovation = error[list(MEASURED)] - self.C @ self.estimate
        innovation[2:5] = linearization.wrap_angles(innovation[2:5])  # phi, theta, psi: MEASURED[2:5]
        self.estimate = self.estimate + self.L @ innovation

    def diagnostics(self) -> dict:
        """The outer policy's signals (its surge law's are the thrust's; its fin demands are not
        flown) and the filter's estimate of the surge, sway and heave deviation (m/s)."""
        du, dv, dw = self.estimate[5:8]
        return {**self.outer.diagnostics(), "lqg_du": float(du), "lqg_dv": float(dv), "lqg_dw": float(dw)}
