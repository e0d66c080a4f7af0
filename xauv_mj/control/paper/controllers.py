"""The paper's trajectory-tracking controller (Section 3) and the PID and SMC baselines (Section 4.1).

All three share the kinematic loop (ESOs (10)-(11), LOS (12), kinematic law (13)-(15)), the
disturbance observers (24)-(26) and the fin allocation (39); they differ in the dynamics laws:

- ``ProposedController``: modified integral terminal sliding mode (27)-(31), (34)-(38), thrust
  saturation (32) and anti-windup (33);
- ``PIDController``: PID on the surge and pitch-rate errors, gains of Section 4.1;
- ``SMCController``: Section 4.1's sign-function sliding-mode laws, exactly as printed.

The controller reads only a :class:`Measurement` (Assumption 3: x, z, theta, q, fin angles;
never u or w) and returns a :class:`Command`. Gains live in :mod:`xauv_mj.control.paper.gains`, the readings
of ambiguous equations in :class:`ControlOptions`, and everything that is integrated in a
:class:`ControllerState`.

Discretisation: a controller is stepped at the measurement times t_k. Observer, integral and
anti-windup states are advanced by explicit Euler over h = t_k - t_(k-1), with the rates
computed at the previous step from that step's inputs (zero-order hold). alpha', u_d' and q_d'
are backward difference quotients over h (eq. (15) prints a forward one, which is not causal).
"""

from __future__ import annotations

import abc
import dataclasses
import math
import typing
from collections.abc import Mapping

import numpy as np

from xauv_mj.control.paper import guidance, laws, observers
from xauv_mj.control.paper.allocation import FinAllocator, check_xi
from xauv_mj.control.paper.gains import PIDGains, ProposedGains, SMCGains
from xauv_mj.control.paper.trajectory import Sinusoid, Trajectory
from xauv_mj.errors import N_FINS, check_finite
from xauv_mj.vehicle.paper_model import f_q, f_u, f_w, fin_force_moment
from xauv_mj.vehicle.params import VehicleParams


@dataclasses.dataclass(frozen=True)
class Measurement:
    """What the controller may read (Assumption 3).

    t (s), x (m), z (m, depth, positive down), theta (rad, nose-up), q (rad/s), and fins: the
    four measured fin angles (rad, fins 1..4 at indices 0..3). Beyond the paper, ``velocity`` is
    the DVL's (u, w), m/s, while it is valid (None: no velocity sensor, Assumption 3).
    """

    t: float
    x: float
    z: float
    theta: float
    q: float
    fins: np.ndarray
    velocity: tuple[float, float] | None = None

    def __post_init__(self):
        try:
            finite = all(map(math.isfinite, (self.t, self.x, self.z, self.theta, self.q)))
        except TypeError:
            finite = False
        if not finite:  # name the first bad entry
            for name in ("t", "x", "z", "theta", "q"):
                value = getattr(self, name)
                if not isinstance(value, (int, float)):
                    raise ValueError(f"measurement {name} must be a finite number, got {value!r}")
                check_finite(f"measurement {name}", value)
        fins = np.array(self.fins, dtype=float)
        if fins.shape != (N_FINS,):
            raise ValueError(f"measurement fins must have shape (4,), got {fins.shape}")
        check_finite("measurement fins", fins)
        fins.flags.writeable = False
        object.__setattr__(self, "fins", fins)
        if self.velocity is not None:
            velocity = tuple(float(v) for v in self.velocity)
            if len(velocity) != 2:
                raise ValueError(f"measurement velocity must be (u, w), got {self.velocity!r}")
            check_finite("measurement velocity", velocity)
            object.__setattr__(self, "velocity", velocity)


@dataclasses.dataclass(frozen=True)
class Command:
    """The controller's output: thrust X_T (N) and fin angles (4,) rad."""

    thrust: float
    fins: np.ndarray

    def as_action(self) -> np.ndarray:
        """``[thrust, fin1, fin2, fin3, fin4]``, the actuator order of the MJCF."""
        return np.concatenate(([self.thrust], self.fins))


class Demand(typing.NamedTuple):
    """What the laws ask of the actuators in one step: thrust X_T (N, saturated, eq. (32)), the
    pitch moment tau_qd (N m, eq. (34)-(38)) and the surge estimate u_hat (m/s) that scales the
    fins' moment in the allocation (39)."""

    thrust: float
    tau_qd: float
    u_hat: float


@dataclasses.dataclass(frozen=True)
class ControlOptions:
    """Readings of the printed equations that are wrong or ambiguous (docs/errata_control.md).

    Defaults are the paper's reading where one exists.
    """

    # eq. (14): "printed" sin(v_e)/(v_e - v_LOS) | "corrected" [erratum 5] | "regularized" (the
    # printed quotient with its pole smoothed over f_reg rad: guidance.f_regularized)
    f_los: str = "printed"
    f_tol: float = 1e-3  # rad: |v_e - v_LOS| below this takes the printed 0 branch of (14)
    f_reg: float = 0.1  # rad, the smoothing width of f_los = "regularized"
    varsigma_coupling: str = "control"  # "control": X_T = (31) + varsigma, as (42) implies | "none" [E7]
    awc_inner: str = "printed"  # (33) inside |varsigma| < vartheta: "printed" 0 | "leaky" [E7]
    s0: str = "initial_error"  # s(0) of (28),(35): "initial_error" z(0) [E8] | "zero"
    dob_fins: str = "commanded"  # fin angles fed to the DOBs: "commanded" | "measured"
    # surge-surface integral while the thrust saturates: "always" (as printed) | "conditional"
    # (frozen while sat(X_T) != X_T; an extension, not in the paper)
    surge_integral: str = "always"
    # unit of delta inside the cost (39): "rad" (right: M_uud is per radian) | "deg" (unit-slip experiment)
    allocation_units: str = "rad"
    u_hat0: float = 0.0  # m/s, initial ESO surge estimate (no sensor, so no better prior)
    w_hat0: float = 0.0  # m/s, initial ESO heave estimate
    # 1/s, beyond the paper: while a DVL velocity is measured the ESOs (10)-(11) get the correction
    # dvl_gain (measured - estimate); they keep running, so losing the DVL switches without a jump.
    # 0.2: with 1 the noise-robust variant chatters (0.16 m mean error with exact sensors, 0.017
    # m with 0.2; the paper's gains are indifferent) - docs/sensors.md.
    dvl_gain: float = 0.2
    # s, beyond the paper (the noise-robust option): time constant of a first-order filter on the
    # difference quotients alpha', u_d', q_d' (a "dirty" derivative); 0 is the printed law.
    derivative_filter: float = 0.0
    # rad/s, beyond the paper (the noise-robust option): natural frequency of a critically damped
    # second-order command filter on u_d and q_d, which gives their derivatives without a
    # difference quotient (command-filtered backstepping); 0 is the printed law. q_d is limited
    # to +-q_d_limit (rad/s) before the filter.
    command_filter: float = 0.0
    q_d_limit: float = math.inf
    # rad/s, beyond the paper (the noise-robust option): the controller slews its own fin commands
    # at most this fast (the servo's rated speed), so it never asks for a motion the servo cannot
    # make and its DOBs see fin angles the servo follows; inf is the printed law.
    fin_slew_limit: float = math.inf

    def __post_init__(self):
        choices = {
            "f_los": ("printed", "corrected", "regularized"),
            "varsigma_coupling": ("control", "none"),
            "awc_inner": ("printed", "leaky"),
            "s0": ("initial_error", "zero"),
            "dob_fins": ("commanded", "measured"),
            "surge_integral": ("always", "conditional"),
            "allocation_units": ("rad", "deg"),
        }
        for name, allowed in choices.items():
            v = getattr(self, name)
            if v not in allowed:
                raise ValueError(f"ControlOptions.{name} must be one of {allowed}, got {v!r}")
        if not self.fin_slew_limit > 0.0:
            raise ValueError(
                f"ControlOptions.fin_slew_limit must be > 0 (rad/s), got {self.fin_slew_limit!r}"
            )
        if not (math.isfinite(self.f_reg) and self.f_reg > 0.0):
            raise ValueError(f"ControlOptions.f_reg must be > 0 (rad), got {self.f_reg!r}")
        for name in ("f_tol", "dvl_gain", "derivative_filter", "command_filter"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"ControlOptions.{name} must be >= 0, got {v!r}")
        if not self.q_d_limit > 0.0:
            raise ValueError(f"ControlOptions.q_d_limit must be > 0 rad/s, got {self.q_d_limit!r}")


@dataclasses.dataclass(slots=True)
class ControllerState:
    """Everything a controller integrates or remembers between steps."""

    initialised: bool = False
    first: bool = True  # the next step is the first after reset: record s(0)
    t0: float = 0.0  # s, time of reset
    t_prev: float = 0.0  # s, time of the previous step
    # ESO states p_u, p_w of (10)-(11), m/s, and the DOBs' auxiliary states m_u, m_w, m_q of
    # (24)-(26) (named aux_ here: m_u is also the surge mass in VehicleParams)
    p_u: float = 0.0
    p_w: float = 0.0
    aux_u: float = 0.0
    aux_w: float = 0.0
    aux_q: float = 0.0
    # surface / PID integrals and initial surface offsets
    I_u: float = 0.0
    I_q: float = 0.0
    s_u0: float = 0.0
    s_q0: float = 0.0
    varsigma: float = 0.0  # N, anti-windup state of (33)
    # previous values for difference quotients
    alpha_prev: float = 0.0
    u_d_prev: float = 0.0
    q_d_prev: float = 0.0
    z_u_prev: float = 0.0
    z_q_prev: float = 0.0
    # rates computed at the previous step, applied over the next interval (Euler, ZOH)
    dp_u: float = 0.0
    dp_w: float = 0.0
    daux_u: float = 0.0
    daux_w: float = 0.0
    daux_q: float = 0.0
    dI_u: float = 0.0
    dI_q: float = 0.0
    dX: float = 0.0  # sat(X_T) - X_T
    # last outputs, for diagnostics()
    u_hat: float = 0.0
    w_hat: float = 0.0
    d_u_hat: float = 0.0
    d_w_hat: float = 0.0
    d_q_hat: float = 0.0
    u_d: float = 0.0
    q_d: float = 0.0
    u_d_dot: float = 0.0
    q_d_dot: float = 0.0
    # command filter states (ControlOptions.command_filter): filtered u_d, q_d and their rates
    u_f: float = 0.0
    q_f: float = 0.0
    u_f_dot: float = 0.0
    q_f_dot: float = 0.0
    tau_qd: float = 0.0
    tau_q: float = 0.0
    x_e: float = 0.0
    z_e: float = 0.0
    v_e: float = 0.0
    v_los: float = 0.0
    alpha: float = 0.0
    alpha_dot: float = 0.0
    f: float = 0.0
    s_u: float = 0.0
    s_q: float = 0.0
    thrust_unsat: float = 0.0
    thrust: float = 0.0
    alloc_status: float = 0.0
    fins_prev: tuple = ()  # rad, last fin commands (ControlOptions.fin_slew_limit)


DIAGNOSTIC_KEYS = (
    "u_hat", "w_hat", "d_u_hat", "d_w_hat", "d_q_hat", "u_d", "q_d", "u_d_dot", "q_d_dot",
    "tau_qd", "tau_q", "x_e", "z_e", "v_e", "v_los", "alpha", "alpha_dot", "f", "s_u", "s_q",
    "varsigma", "thrust_unsat", "thrust", "alloc_status",
)  # fmt: skip


class _TrackingController(abc.ABC):
    """Shared kinematic loop, observers and allocation; subclasses supply the dynamics laws."""

    name = "base"

    def __init__(
        self,
        gains,
        params: VehicleParams = VehicleParams(),
        trajectory: Trajectory | None = None,
        xi: float = 0.5,
        stuck_fins: Mapping[int, float] | None = None,
        options: ControlOptions = ControlOptions(),
    ):
        self.gains = gains
        self.params = params
        self.trajectory = Sinusoid() if trajectory is None else trajectory
        self.options = _control_options(options)
        self.allocator = FinAllocator(
            params, xi=check_xi(xi), stuck_fins=stuck_fins, units=self.options.allocation_units
        )
        self._pending = None  # (measurement, drifts, thrust, h) between demand() and apply()
        # input gains g_u = 1/m_u, g_w = 1/m_w, g_q = 1/I_q of eq. (23)
        self.g_u = 1.0 / params.m_u
        self.g_w = 1.0 / params.m_w
        self.g_q = 1.0 / params.I_q
        self.state = ControllerState()

    # public API ----------------------------------------------------------------------------
    @property
    def xi(self) -> float:
        return self.allocator.xi

    def set_stuck_fins(self, stuck_fins: Mapping[int, float] | None) -> None:
        """Tell the allocator which fins are stuck, {fin number 1..4: angle rad}."""
        self.allocator.set_stuck_fins(stuck_fins)

    def reset(self, measurement: Measurement) -> None:
        """Start a run at ``measurement``: observers from the initial estimates, integrals zero.

        The sliding-surface offsets s(0) are set to the initial tracking errors at the first
        step (erratum 8), so s(t0) = 0.
        """
        meas = _check(measurement)
        kin = self.gains.kinematic
        obs = self.gains.observer
        st = ControllerState()
        path = self.trajectory.evaluate(meas.t)
        x_e, z_e = guidance.frenet_errors(meas.x, meas.z, path.x_d, path.z_d, path.v_d)
        u0, w0 = self.options.u_hat0, self.options.w_hat0
        st.p_u, st.p_w = observers.eso_init(x_e, z_e, u0, w0, kin.k1)
        st.aux_u = observers.dob_init(u0, 0.0, obs.k4)  # d_hat(0) = 0
        st.aux_w = observers.dob_init(w0, 0.0, obs.k5)
        st.aux_q = observers.dob_init(meas.q, 0.0, obs.k6)
        st.alpha_prev = math.atan2(w0, u0)
        st.t0 = st.t_prev = meas.t
        st.initialised = True
        self.state = st

    def diagnostics(self) -> dict[str, float]:
        """The last step's internal signals, as floats (keys: :data:`DIAGNOSTIC_KEYS`)."""
        return {key: getattr(self.state, key) for key in DIAGNOSTIC_KEYS}

    def demand(self, measurement: Measurement) -> Demand:
        """The first half of a control step: the thrust and the pitch moment tau_qd the laws ask for.

        The fins that are to deliver tau_qd come from an allocation, eq. (39) (:meth:`step`) or
        another (the 6-DOF policy allocates it with roll and yaw demands); :meth:`apply` hands them
        back, which completes the step.
        """
        meas = _check(measurement)
        if not self.state.initialised:
            self.reset(meas)
        st = self.state
        h = meas.t - st.t_prev
        if h < 0.0:
            raise ValueError(f"measurement t = {meas.t!r} is earlier than the previous step's {st.t_prev!r}")
        if h > 0.0:
            self._advance(st, h)
        self._kinematics(st, meas, h)
        drift = self._observe(st, meas)
        thrust = self._laws(st, meas, drift, h)
        self._pending = (meas, drift, thrust, h)
        return Demand(thrust, st.tau_qd, st.u_hat)

    def apply(self, fins, status) -> np.ndarray:
        """The second half of a control step: the allocated ``fins`` (rad) and the allocation's
        ``status``; returns the fin commands (slewed where ControlOptions.fin_slew_limit says),
        whose force and moment, eq. (4), the disturbance observers (24)-(26) take."""
        if self._pending is None:
            raise RuntimeError("apply() needs the demand() of the same step first")
        meas, drift, thrust, h = self._pending
        self._pending = None
        st = self.state
        fins = self._slewed(st, meas, fins, h)
        self._dob_rates(st, meas, drift, thrust, fins)
        st.alloc_status = float(status)
        st.first = False
        st.t_prev = meas.t
        return fins

    def step(self, measurement: Measurement) -> Command:
        """One control step of the paper's controller: the demands, eq. (39)'s fins, the command."""
        demand = self.demand(measurement)
        fins, status = self.allocator.allocate(demand.tau_qd, demand.u_hat)
        return Command(demand.thrust, self.apply(fins, status))

    # stages of a step ----------------------------------------------------------------------
    def _advance(self, st: ControllerState, h: float) -> None:
        """Integrate the observer and integral states over h with the rates held (explicit Euler)."""
        st.p_u += h * st.dp_u
        st.p_w += h * st.dp_w
        st.aux_u += h * st.daux_u
        st.aux_w += h * st.daux_w
        st.aux_q += h * st.daux_q
        st.I_u += h * st.dI_u
        st.I_q += h * st.dI_q

    def _kinematics(self, st: ControllerState, meas: Measurement, h: float) -> None:
        """Errors (5)-(8), ESO (10)-(11), LOS (12) and the kinematic law (13)-(15): u_d, q_d."""
        kin = self.gains.kinematic
        path = self.trajectory.evaluate(meas.t)
        x_e, z_e = guidance.frenet_errors(meas.x, meas.z, path.x_d, path.z_d, path.v_d)
        u_hat, w_hat = observers.eso_output(st.p_u, st.p_w, x_e, z_e, kin.k1)
        alpha = math.atan2(w_hat, u_hat)  # erratum 4: from the estimates
        v_e = guidance.wrap_angle(meas.theta - alpha - path.v_d)
        v_los = guidance.los_angle(z_e, kin.lookahead)
        x_e_dot, z_e_dot = guidance.error_rates(
            u_hat, w_hat, meas.theta, path.v_d, path.U_d, path.kappa, x_e, z_e
        )
        v_los_dot = guidance.los_rate(z_e, z_e_dot, kin.lookahead)
        alpha_dot = guidance.wrap_angle(alpha - st.alpha_prev) / h if h > 0.0 else 0.0
        alpha_dot = self._filtered(st.alpha_dot, alpha_dot, h)
        if self.options.f_los == "corrected":
            f = guidance.f_corrected(v_e, v_los, u_hat)
        elif self.options.f_los == "regularized":
            f = guidance.f_regularized(v_e, v_los, self.options.f_reg)
        else:
            f = guidance.f_printed(v_e, v_los, self.options.f_tol)
        u_d = guidance.desired_surge(x_e, path.U_d, alpha, v_e, kin.k2)
        q_d = guidance.desired_pitch_rate(
            alpha_dot, path.kappa, path.U_d, v_los_dot, v_e, v_los, z_e, f, alpha, kin.k3
        )
        if self.options.command_filter > 0.0:
            u_d, q_d = self._command_filter(
                st, u_d, max(-self.options.q_d_limit, min(q_d, self.options.q_d_limit)), h
            )
        elif st.first:
            st.u_d_dot = st.q_d_dot = 0.0
        elif h > 0.0:  # backward differences; at h = 0 the previous step's values stand
            st.u_d_dot = self._filtered(st.u_d_dot, (u_d - st.u_d_prev) / h, h)
            st.q_d_dot = self._filtered(st.q_d_dot, (q_d - st.q_d_prev) / h, h)
        st.dp_u, st.dp_w = observers.eso_rates(x_e_dot, z_e_dot, kin.k1)
        if meas.velocity is not None:  # DVL correction (ControlOptions.dvl_gain)
            st.dp_u += self.options.dvl_gain * (meas.velocity[0] - u_hat)
            st.dp_w += self.options.dvl_gain * (meas.velocity[1] - w_hat)
        st.x_e, st.z_e, st.u_hat, st.w_hat = x_e, z_e, u_hat, w_hat
        st.alpha, st.alpha_dot, st.v_e, st.v_los, st.f = alpha, alpha_dot, v_e, v_los, f
        st.u_d, st.q_d = u_d, q_d
        st.alpha_prev, st.u_d_prev, st.q_d_prev = alpha, u_d, q_d

    def _command_filter(self, st: ControllerState, u_d: float, q_d: float, h: float) -> tuple[float, float]:
        """(u_d, q_d) through the command filter x'' = w^2 (cmd - x) - 2 w x' (semi-implicit Euler);
        sets u_d_dot, q_d_dot to the filter's rates."""
        w = self.options.command_filter
        if st.first:
            st.u_f, st.q_f, st.u_f_dot, st.q_f_dot = u_d, q_d, 0.0, 0.0
        elif h > 0.0:
            st.u_f_dot += h * (w * w * (u_d - st.u_f) - 2.0 * w * st.u_f_dot)
            st.q_f_dot += h * (w * w * (q_d - st.q_f) - 2.0 * w * st.q_f_dot)
            st.u_f += h * st.u_f_dot
            st.q_f += h * st.q_f_dot
        st.u_d_dot, st.q_d_dot = st.u_f_dot, st.q_f_dot
        return st.u_f, st.q_f

    def _slewed(self, st: ControllerState, meas: Measurement, fins, h: float):
        """The allocated ``fins``, moved at most fin_slew_limit * h from the last commands (from the
        measured angles at the first step); the allocation itself without a limit."""
        rate = self.options.fin_slew_limit
        if math.isinf(rate):
            return fins
        previous = np.asarray(meas.fins if st.first else st.fins_prev, dtype=float)
        out = np.clip(np.asarray(fins, dtype=float), previous - rate * h, previous + rate * h)
        st.fins_prev = tuple(out.tolist())
        return out

    def _filtered(self, previous: float, quotient: float, h: float) -> float:
        """A difference quotient as printed, or through the first-order filter T y' = x - y of
        ControlOptions.derivative_filter (backward Euler over h)."""
        T = self.options.derivative_filter
        if T == 0.0 or h <= 0.0:
            return quotient
        return previous + h / (T + h) * (quotient - previous)

    def _observe(self, st: ControllerState, meas: Measurement) -> tuple[float, float, float]:
        """The DOB estimates (24)-(26), stored in ``st``; returns the drifts (f_u, f_w, f_q) of (3)."""
        obs = self.gains.observer
        st.d_u_hat = observers.dob_output(st.aux_u, st.u_hat, obs.k4)
        st.d_w_hat = observers.dob_output(st.aux_w, st.w_hat, obs.k5)
        st.d_q_hat = observers.dob_output(st.aux_q, meas.q, obs.k6)
        state = (self.params, meas.theta, st.u_hat, st.w_hat, meas.q)  # at the estimated velocities
        return f_u(*state), f_w(*state), f_q(*state)

    def _laws(self, st: ControllerState, meas: Measurement, drift, h: float) -> float:
        """The dynamics laws (subclass), saturation (32) and the integral rates; returns sat(X_T)."""
        fu, _, fq = drift
        z_u = st.u_hat - st.u_d
        z_q = meas.q - st.q_d
        if st.first:
            initial = self.options.s0 == "initial_error"
            st.s_u0, st.s_q0 = (z_u, z_q) if initial else (0.0, 0.0)
            st.z_u_prev, st.z_q_prev = z_u, z_q
        t = meas.t - st.t0
        X_law, dI_u, st.s_u = self._surge(st, z_u, fu, st.u_d_dot, st.d_u_hat, t, h)
        st.tau_qd, st.dI_q, st.s_q = self._pitch(st, z_q, fq, st.q_d_dot, st.d_q_hat, t, h)
        X_unsat = X_law + st.varsigma if self.options.varsigma_coupling == "control" else X_law
        X_sat = laws.saturate(X_unsat, self.params.thrust_max)
        if self.options.surge_integral == "conditional" and X_sat != X_unsat:
            dI_u = 0.0
        st.dI_u = dI_u
        st.dX = X_sat - X_unsat
        st.thrust_unsat, st.thrust = X_unsat, X_sat
        st.z_u_prev, st.z_q_prev = z_u, z_q
        return X_sat

    def _dob_rates(self, st: ControllerState, meas: Measurement, drift, thrust: float, fins) -> None:
        """The DOB rates (24)-(26) for the next interval, with the fin force and moment of eq. (4)."""
        obs = self.gains.observer
        fu, fw, fq = drift
        dob_fins = meas.fins if self.options.dob_fins == "measured" else fins
        # as floats: the state holds Python floats, not numpy scalars
        tau_w, st.tau_q = fin_force_moment(self.params, st.u_hat, np.asarray(dob_fins).tolist())
        st.daux_u = observers.dob_rate(fu, self.g_u * thrust, st.d_u_hat, obs.k4)
        st.daux_w = observers.dob_rate(fw, self.g_w * tau_w, st.d_w_hat, obs.k5)
        st.daux_q = observers.dob_rate(fq, self.g_q * st.tau_q, st.d_q_hat, obs.k6)

    @abc.abstractmethod
    def _surge(self, st, z_u, fu, u_d_dot, d_hat, t, h) -> tuple[float, float, float]:
        """(X_T (N), the surge integrand, s_u) of the surge law."""

    @abc.abstractmethod
    def _pitch(self, st, z_q, fq, q_d_dot, d_hat, t, h) -> tuple[float, float, float]:
        """(tau_qd (N m), the pitch integrand, s_q) of the pitch law."""


def _control_options(options) -> ControlOptions:
    """``options`` as a ControlOptions (from itself or a mapping of its fields), else ValueError."""
    if isinstance(options, Mapping):
        known = {f.name for f in dataclasses.fields(ControlOptions)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f"unknown control options {unknown}; expected some of {sorted(known)}")
        options = ControlOptions(**options)
    if not isinstance(options, ControlOptions):
        raise ValueError(f"options must be a ControlOptions, got {options!r}")
    return options


def _check(meas: Measurement) -> Measurement:
    """The measurement, or ValueError if it is none (a Measurement has checked its entries)."""
    if not isinstance(meas, Measurement):
        raise ValueError(f"expected a Measurement, got {type(meas).__name__}")
    return meas


class ProposedController(_TrackingController):
    """Section 3's controller: ESO-LOS kinematics, DOB-based terminal sliding modes (27)-(38), (39)."""

    name = "proposed"

    def __init__(self, gains: ProposedGains = ProposedGains(), **kwargs):
        super().__init__(gains, **kwargs)
        aw = gains.anti_windup
        if not (aw.k > 0.0 and aw.dead_zone > 0.0):
            raise ValueError(
                f"anti-windup k and dead_zone must be positive, got k={aw.k!r}, dead_zone={aw.dead_zone!r}"
            )

    def _advance(self, st, h):
        # varsigma first, with the previous step's dX and s_u (eq. (33), held over h)
        aw = self.gains.anti_windup
        st.varsigma = laws.anti_windup_step(
            st.varsigma, h, st.dX, st.s_u, self.g_u, aw.k, aw.dead_zone, self.options.awc_inner
        )
        super()._advance(st, h)

    def _surge(self, st, z_u, fu, u_d_dot, d_hat, t, h):
        g = self.gains.surge
        s = laws.sliding_surface(z_u, st.I_u, g.c, st.s_u0, g.lam, t)
        X = laws.terminal_sliding_law(
            s, z_u, fu, u_d_dot, d_hat, st.s_u0, t, self.g_u, g.c, g.lam, g.mu, g.sigma, g.r
        )
        return X, math.tanh(z_u), s

    def _pitch(self, st, z_q, fq, q_d_dot, d_hat, t, h):
        g = self.gains.pitch
        s = laws.sliding_surface(z_q, st.I_q, g.c, st.s_q0, g.lam, t)
        tau = laws.terminal_sliding_law(
            s, z_q, fq, q_d_dot, d_hat, st.s_q0, t, self.g_q, g.c, g.lam, g.mu, g.sigma, g.r
        )
        return tau, math.tanh(z_q), s


class PIDController(_TrackingController):
    """Section 4.1's PID baseline on the surge and pitch-rate errors, same kinematics and allocation.

    There is no sliding surface: the diagnostics ``s_u`` and ``s_q`` hold the errors z_u and z_q.
    The disturbance observers run for the diagnostics only.
    """

    name = "pid"

    def __init__(self, gains: PIDGains = PIDGains(), **kwargs):
        super().__init__(gains, **kwargs)

    def _surge(self, st, z_u, fu, u_d_dot, d_hat, t, h):
        g = self.gains.surge
        z_dot = (z_u - st.z_u_prev) / h if h > 0.0 else 0.0
        return laws.pid_law(z_u, st.I_u, z_dot, g.kp, g.ki, g.kd), z_u, z_u

    def _pitch(self, st, z_q, fq, q_d_dot, d_hat, t, h):
        g = self.gains.pitch
        z_dot = (z_q - st.z_q_prev) / h if h > 0.0 else 0.0
        return laws.pid_law(z_q, st.I_q, z_dot, g.kp, g.ki, g.kd), z_q, z_q


class SMCController(_TrackingController):
    """Section 4.1's SMC baseline: linear-integral surfaces and sign-function laws as printed."""

    name = "smc"

    def __init__(self, gains: SMCGains = SMCGains(), **kwargs):
        super().__init__(gains, **kwargs)

    def _surge(self, st, z_u, fu, u_d_dot, d_hat, t, h):
        g = self.gains.surge
        s = laws.sliding_surface(z_u, st.I_u, g.c, st.s_u0, g.lam, t)
        X = laws.smc_law(s, z_u, fu, u_d_dot, d_hat, st.s_u0, t, self.g_u, g.c, g.lam, g.mu, g.sigma)
        return X, z_u, s

    def _pitch(self, st, z_q, fq, q_d_dot, d_hat, t, h):
        g = self.gains.pitch
        s = laws.sliding_surface(z_q, st.I_q, g.c, st.s_q0, g.lam, t)
        tau = laws.smc_law(s, z_q, fq, q_d_dot, d_hat, st.s_q0, t, self.g_q, g.c, g.lam, g.mu, g.sigma)
        return tau, z_q, s


CONTROLLERS = {"proposed": ProposedController, "pid": PIDController, "smc": SMCController}


def make_controller(
    name: str,
    *,
    params: VehicleParams = VehicleParams(),
    trajectory: Trajectory | None = None,
    xi: float = 0.5,
    stuck_fins: Mapping[int, float] | None = None,
    options: ControlOptions = ControlOptions(),
    gains=None,
):
    """Build the controller ``name`` (a key of :data:`CONTROLLERS`) with Section 4.1's gains (or ``gains``).

    ``trajectory`` defaults to the paper's sinusoid; ``xi`` is the allocation weight of (39);
    ``stuck_fins`` is {fin number 1..4: angle rad}; ``options`` a :class:`ControlOptions` or a
    mapping of its fields. The controller steps at the measurements' times, so it takes no period.
    """
    try:
        cls = CONTROLLERS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown controller {name!r}; expected one of {sorted(CONTROLLERS)}") from None
    kwargs = dict(params=params, trajectory=trajectory, xi=xi, stuck_fins=stuck_fins, options=options)
    if gains is not None:
        return cls(gains, **kwargs)
    return cls(**kwargs)
