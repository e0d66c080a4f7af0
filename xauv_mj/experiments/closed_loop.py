"""A minimal closed loop on the paper's 3-DOF plant, for tests and benchmarks.

The plant (:class:`xauv_mj.vehicle.paper_model.PaperModel`) is integrated by RK4 with the controller's
command held over each control step (zero-order hold, ``substeps`` RK4 steps per control step).
Fins are ideal (angle = command, clipped to the limit); stuck fins are forced to their angle
whatever the command. The controller sees only a :class:`~xauv_mj.control.controllers.Measurement`.

Position error: the Euclidean distance from (x, z) to the reference point (x_d(t), z_d(t)), m.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from xauv_mj.control.allocation import check_stuck_fins
from xauv_mj.control.controllers import DIAGNOSTIC_KEYS, Measurement
from xauv_mj.errors import DivergenceError
from xauv_mj.vehicle.disturbances import Disturbance, no_disturbance
from xauv_mj.vehicle.paper_model import PaperModel
from xauv_mj.vehicle.params import VehicleParams

PAPER_STATE0 = (
    0.0,
    7.0,
    0.0,
    0.1,
    0.0,
    0.0,
)  # Section 4.2: [x, z, theta] = [0, 7 m, 0], [u, w, q] = [0.1 m/s, 0, 0]


@dataclasses.dataclass(frozen=True)
class ClosedLoopLog:
    """A closed-loop run sampled at the control steps.

    t (N,) s; states (N, 6) [x, z, theta, u, w, q] at t; commands (N, 5) [thrust, fin1..4]
    applied over [t, t + dt]; reference (N, 2) (x_d, z_d) at t; diagnostics: name -> (N,) array.
    """

    t: np.ndarray
    states: np.ndarray
    commands: np.ndarray
    applied_fins: np.ndarray
    reference: np.ndarray
    diagnostics: dict

    @property
    def position_error(self) -> np.ndarray:
        """Euclidean distance from (x, z) to (x_d, z_d), m."""
        return np.hypot(self.states[:, 0] - self.reference[:, 0], self.states[:, 1] - self.reference[:, 1])


@dataclasses.dataclass(frozen=True)
class SteadyStats:
    """AVE, MAX, STDEV of the position error for t >= t_start (Figs. 6, 12), m."""

    ave: float
    max: float
    stdev: float
    t_start: float


def steady_state_stats(log: ClosedLoopLog, t_start: float = 50.0) -> SteadyStats:
    """AVE, MAX and STDEV of the Euclidean position error for t >= t_start (default 50 s), m."""
    sel = log.t >= t_start - 1e-9
    if not np.any(sel):
        raise ValueError(f"no samples at t >= t_start = {t_start!r} (run ends at {log.t[-1]:.3f} s)")
    e = log.position_error[sel]
    return SteadyStats(float(e.mean()), float(e.max()), float(e.std()), float(t_start))


def run_paper_closed_loop(
    controller,
    *,
    state0: Sequence[float] = PAPER_STATE0,
    t_final: float = 150.0,
    disturbance: Disturbance = no_disturbance,
    stuck_fins: Mapping[int, float] | None = None,
    params: VehicleParams = VehicleParams(),
    dt: float = 0.02,
    substeps: int = 1,
) -> ClosedLoopLog:
    """Run ``controller`` on the paper plant from ``state0`` for ``t_final`` s at control period dt.

    ``stuck_fins`` ({fin number 1..4: angle rad}) is the plant's fault: those fins stay at their
    angle whatever is commanded. (Telling the controller is separate: ``make_controller(stuck_fins=...)``.)
    Raises :class:`~xauv_mj.errors.DivergenceError` if the state stops being finite.
    """
    state = np.array(state0, dtype=float)
    if state.shape != (6,) or not np.all(np.isfinite(state)):
        raise ValueError(f"state0 must be 6 finite numbers [x, z, theta, u, w, q], got {state0!r}")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be positive and finite, got {dt!r}")
    if not (math.isfinite(t_final) and t_final >= 0.0):
        raise ValueError(f"t_final must be non-negative and finite, got {t_final!r}")
    if int(substeps) != substeps or substeps < 1:
        raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
    stuck = check_stuck_fins(stuck_fins, params.fin_max)
    model = PaperModel(params, disturbance)
    n = int(round(t_final / dt))
    ts = dt * np.arange(n + 1)
    states = np.empty((n + 1, 6))
    commands = np.empty((n + 1, 5))
    applied = np.empty((n + 1, 4))
    ref = np.empty((n + 1, 2))
    diag = {k: np.empty(n + 1) for k in DIAGNOSTIC_KEYS}
    diag_cols = [diag[k] for k in DIAGNOSTIC_KEYS]
    fin_max, thrust_max = params.fin_max, params.thrust_max
    fins = np.zeros(4)
    for i, a in stuck.items():
        fins[i - 1] = a
    traj = controller.trajectory
    h = dt / substeps
    st = controller.state  # read diagnostics straight from the state (cheaper than the dict)
    for k in range(n + 1):
        t = float(ts[k])
        meas = Measurement(t, state[0], state[1], state[2], state[5], fins)
        if k == 0:
            controller.reset(meas)
            st = controller.state
        cmd = controller.step(meas)
        states[k] = state
        ref[k] = traj.reference(t)
        thrust = min(thrust_max, max(-thrust_max, float(cmd.thrust)))
        fins = np.clip(cmd.fins, -fin_max, fin_max)
        for i, a in stuck.items():
            fins[i - 1] = a
        commands[k, 0] = cmd.thrust
        commands[k, 1:] = cmd.fins
        applied[k] = fins
        for name, col in zip(DIAGNOSTIC_KEYS, diag_cols):
            col[k] = getattr(st, name)
        if k == n:
            break
        for j in range(substeps):
            state = model.step_rk4(t + j * h, state, thrust, fins, h)
        if not np.all(np.isfinite(state)):
            raise DivergenceError(f"closed loop diverged at t = {t + dt:.3f} s: state {state}")
    return ClosedLoopLog(ts, states, commands, applied, ref, diag)
