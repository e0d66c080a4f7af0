"""The paper's trajectory-tracking controller (Section 3) and the PID and SMC baselines (Section 4.1).

All three share the kinematic loop (ESOs (10)-(11), LOS (12), kinematic law (13)-(15)), the
disturbance observers (24)-(26) and the fin allocation (39); they differ in the dynamics laws:

- ``ProposedController``: modified integral terminal sliding mode (27)-(31), (34)-(38), thrust
  saturation (32) and anti-windup (33);
- ``PIDController``: PID on the surge and pitch-rate errors, gains of Section 4.1;
- ``SMCController``: Section 4.1's sign-function sliding-mode laws, exactly as printed.

The controller reads only a :class:`Measurement` (Assumption 3: x, z, theta, q, fin angles;
never u or w) and returns a :class:`Command`. Gains live in :mod:`xauv_mj.control.gains`, the readings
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
import operator
from collections.abc import Mapping

import numpy as np

from xauv_mj.control import guidance
from xauv_mj.control import laws as dc
from xauv_mj.control.allocation import FinAllocator, check_xi
from xauv_mj.control.gains import PIDGains, ProposedGains, SMCGains
from xauv_mj.control.trajectory import Sinusoid, Trajectory
from xauv_mj.vehicle.paper_model import f_q as _f_q
from xauv_mj.vehicle.paper_model import f_u as _f_u
from xauv_mj.vehicle.paper_model import f_w as _f_w
from xauv_mj.vehicle.params import VehicleParams

_MEAS_SCALARS = ("t", "x", "z", "theta", "q")


@dataclasses.dataclass(frozen=True)
class Measurement:
    """What the controller may read (Assumption 3).

    t (s), x (m), z (m, depth, positive down), theta (rad, nose-up), q (rad/s), and fins: the
    four measured fin angles (rad, fins 1..4 at indices 0..3).
    """

    t: float
    x: float
    z: float
    theta: float
    q: float
    fins: np.ndarray

    def __post_init__(self):
        try:  # all five at once (built once per control step); the loop below names a bad one
            ok = (
                math.isfinite(self.t)
                and math.isfinite(self.x)
                and math.isfinite(self.z)
                and math.isfinite(self.theta)
                and math.isfinite(self.q)
            )
        except TypeError:
            ok = False
        if not ok:
            for name in _MEAS_SCALARS:
                v = getattr(self, name)
                try:
                    ok = math.isfinite(v)
                except TypeError:
                    ok = False
                if not ok:
                    raise ValueError(f"measurement {name} must be a finite number, got {v!r}")
        fins = np.array(self.fins, dtype=float)
        if fins.shape != (4,):
            raise ValueError(f"measurement fins must have shape (4,), got {fins.shape}")
        f1, f2, f3, f4 = fins.tolist()
        if not math.isfinite(f1 + f2 + f3 + f4):  # a NaN or inf anywhere makes the sum non-finite
            raise ValueError(f"measurement fins must be finite, got {fins!r}")
        fins.flags.writeable = False
        object.__setattr__(self, "fins", fins)


@dataclasses.dataclass(frozen=True)
class Command:
    """The controller's output: thrust X_T (N) and fin angles (4,) rad."""

    thrust: float
    fins: np.ndarray

    def as_action(self) -> np.ndarray:
        """``[thrust, fin1, fin2, fin3, fin4]``, the actuator order of the MJCF."""
        return np.concatenate(([self.thrust], self.fins))


@dataclasses.dataclass(frozen=True)
class ControlOptions:
    """Readings of the printed equations that are wrong or ambiguous (docs/errata_control.md).

    Defaults are the paper's reading where one exists.
    """

    f_los: str = "printed"  # eq. (14): "printed" sin(v_e)/(v_e - v_LOS) | "corrected" [erratum 5]
    f_tol: float = 1e-3  # rad: |v_e - v_LOS| below this takes the printed 0 branch of (14)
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

    def __post_init__(self):
        choices = {
            "f_los": ("printed", "corrected"),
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
        if not (math.isfinite(self.f_tol) and self.f_tol >= 0.0):
            raise ValueError(f"ControlOptions.f_tol must be >= 0, got {self.f_tol!r}")


@dataclasses.dataclass(slots=True)
class ControllerState:
    """Everything a controller integrates or remembers between steps."""

    initialised: bool = False
    first: bool = True  # the next step is the first after reset: record s(0)
    t0: float = 0.0  # s, time of reset
    t_prev: float = 0.0  # s, time of the previous step
    # ESOs (10)-(11) and DOBs (24)-(26)
    p_u: float = 0.0
    p_w: float = 0.0
    m_u: float = 0.0
    m_w: float = 0.0
    m_q: float = 0.0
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
    dm_u: float = 0.0
    dm_w: float = 0.0
    dm_q: float = 0.0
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


DIAGNOSTIC_KEYS = (
    "u_hat", "w_hat", "d_u_hat", "d_w_hat", "d_q_hat", "u_d", "q_d", "u_d_dot", "q_d_dot",
    "tau_qd", "tau_q", "x_e", "z_e", "v_e", "v_los", "alpha", "alpha_dot", "f", "s_u", "s_q",
    "varsigma", "thrust_unsat", "thrust", "alloc_status",
)  # fmt: skip
_diagnostic_values = operator.attrgetter(*DIAGNOSTIC_KEYS)  # state -> tuple, one C call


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
        dt: float = 0.02,
        options: ControlOptions = ControlOptions(),
    ):
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be positive and finite, got {dt!r}")
        if isinstance(options, Mapping):
            known = {f.name for f in dataclasses.fields(ControlOptions)}
            unknown = sorted(set(options) - known)
            if unknown:
                raise ValueError(f"unknown control options {unknown}; expected some of {sorted(known)}")
            options = ControlOptions(**options)
        if not isinstance(options, ControlOptions):
            raise ValueError(f"options must be a ControlOptions, got {options!r}")
        self.gains = gains
        self.params = params
        self.trajectory = Sinusoid() if trajectory is None else trajectory
        self.dt = float(dt)
        self.options = options
        self.allocator = FinAllocator(
            params, xi=check_xi(xi), stuck_fins=stuck_fins, units=options.allocation_units
        )
        self._fin_allocation = None  # None: eq. (39) by self.allocator; see set_fin_allocation
        self.state = ControllerState()
        # constants of the hot path, as plain floats
        self._g_u = 1.0 / params.m_u
        self._g_w = 1.0 / params.m_w
        self._g_q = 1.0 / params.I_q
        self._Xmax = float(params.thrust_max)
        self._Z = tuple(float(v) for v in params.Z_uud)
        self._M = tuple(float(v) for v in params.M_uud)
        self._corrected = options.f_los == "corrected"
        self._f_tol = float(options.f_tol)
        self._couple = options.varsigma_coupling == "control"
        self._dob_measured = options.dob_fins == "measured"
        self._conditional = options.surge_integral == "conditional"

    # public API ----------------------------------------------------------------------------
    @property
    def xi(self) -> float:
        return self.allocator.xi

    def set_stuck_fins(self, stuck_fins: Mapping[int, float] | None) -> None:
        """Tell the allocator which fins are stuck, {fin number 1..4: angle rad}."""
        self.allocator.set_stuck_fins(stuck_fins)

    def set_fin_allocation(self, allocate=None) -> None:
        """Replace eq. (39) by ``allocate(tau_qd, u_hat) -> (fins, status)``; None restores (39).

        A hook for extensions beyond the paper (the 6-DOF policy allocates tau_qd together with
        roll and yaw demands). The observers are fed the fins it returns, as with (39).
        """
        if allocate is not None and not callable(allocate):
            raise ValueError(f"allocate must be callable or None, got {allocate!r}")
        self._fin_allocation = allocate

    def reset(self, measurement: Measurement) -> None:
        """Start a run at ``measurement``: observers from the initial estimates, integrals zero.

        The sliding-surface offsets s(0) are set to the initial tracking errors at the first
        step (erratum 8), so s(t0) = 0.
        """
        m = _check(measurement)
        kin = self.gains.kinematic
        obs = self.gains.observer
        st = ControllerState()
        pp = self.trajectory.evaluate(m.t)
        x_e, z_e = guidance.frenet_errors(m.x, m.z, pp.x_d, pp.z_d, pp.v_d)
        u0, w0 = self.options.u_hat0, self.options.w_hat0
        st.p_u = u0 - kin.k1 * x_e
        st.p_w = w0 - kin.k1 * z_e
        # d_hat(0) = 0
        st.m_u = -obs.k4 * u0
        st.m_w = -obs.k5 * w0
        st.m_q = -obs.k6 * m.q
        st.alpha_prev = math.atan2(w0, u0)
        st.t0 = st.t_prev = m.t
        st.initialised = True
        st.first = True
        self.state = st

    def diagnostics(self) -> dict[str, float]:
        """The last step's internal signals, as floats (keys: :data:`DIAGNOSTIC_KEYS`)."""
        return dict(zip(DIAGNOSTIC_KEYS, self.diagnostic_values()))

    def diagnostic_values(self) -> list[float]:
        """The values of :meth:`diagnostics` in :data:`DIAGNOSTIC_KEYS` order, without the dict."""
        return list(map(float, _diagnostic_values(self.state)))

    def step(self, measurement: Measurement) -> Command:
        """One control step: the thrust and fin angles for the interval that starts now."""
        m = _check(measurement)
        st = self.state
        if not st.initialised:
            self.reset(m)
            st = self.state
        h = m.t - st.t_prev
        if h < 0.0:
            raise ValueError(f"measurement t = {m.t!r} is earlier than the previous step's {st.t_prev!r}")
        kin = self.gains.kinematic
        obs = self.gains.observer
        first = st.first
        if h > 0.0:
            self._advance(st, h)
        theta, q = m.theta, m.q
        # kinematics: errors (5)-(6), ESO outputs (10)-(11), LOS (12), law (13)-(15)
        pp = self.trajectory.evaluate(m.t)
        v_d, U_d, kappa = pp.v_d, pp.U_d, pp.kappa
        cvd, svd = math.cos(v_d), math.sin(v_d)
        ex, ez = m.x - pp.x_d, m.z - pp.z_d
        x_e = cvd * ex - svd * ez
        z_e = svd * ex + cvd * ez
        k1 = kin.k1
        u_hat = st.p_u + k1 * x_e
        w_hat = st.p_w + k1 * z_e
        alpha = math.atan2(w_hat, u_hat)  # erratum 4: from the estimates
        v_e = guidance.wrap_angle(theta - alpha - v_d)
        delta = kin.delta
        v_los = math.atan(z_e / delta)
        ct, stt = math.cos(theta - v_d), math.sin(theta - v_d)
        x_e_dot = u_hat * ct + w_hat * stt - U_d * (1.0 + kappa * z_e)
        z_e_dot = -u_hat * stt + w_hat * ct + kappa * U_d * x_e
        v_los_dot = delta * z_e_dot / (delta * delta + z_e * z_e)
        alpha_dot = guidance.wrap_angle(alpha - st.alpha_prev) / h if h > 0.0 else 0.0
        if self._corrected:
            f = guidance.f_corrected(v_e, v_los, u_hat)
        else:
            f = guidance.f_printed(v_e, v_los, self._f_tol)
        cos_a = math.cos(alpha)
        u_d = (-kin.k2 * x_e + U_d) * cos_a / math.cos(v_e)
        q_d = alpha_dot + kappa * U_d + v_los_dot - kin.k3 * (v_e - v_los) + z_e * f / cos_a
        if first:
            u_d_dot = q_d_dot = 0.0
        else:
            u_d_dot = (u_d - st.u_d_prev) / h if h > 0.0 else st.u_d_dot
            q_d_dot = (q_d - st.q_d_prev) / h if h > 0.0 else st.q_d_dot
        z_u = u_hat - u_d
        z_q = q - q_d
        if first:
            if self.options.s0 == "initial_error":
                st.s_u0, st.s_q0 = z_u, z_q
            else:
                st.s_u0 = st.s_q0 = 0.0
            st.z_u_prev, st.z_q_prev = z_u, z_q
        # disturbance observers (24)-(26), at the estimated velocities
        d_u_hat = st.m_u + obs.k4 * u_hat
        d_w_hat = st.m_w + obs.k5 * w_hat
        d_q_hat = st.m_q + obs.k6 * q
        p = self.params
        fu = _f_u(p, theta, u_hat, w_hat, q)
        fw = _f_w(p, theta, u_hat, w_hat, q)
        fq = _f_q(p, theta, u_hat, w_hat, q)
        t_rel = m.t - st.t0
        # dynamics laws (subclass)
        X_law, dI_u, s_u = self._surge(st, z_u, fu, u_d_dot, d_u_hat, t_rel, h)
        tau_qd, dI_q, s_q = self._pitch(st, z_q, fq, q_d_dot, d_q_hat, t_rel, h)
        X_unsat = X_law + st.varsigma if self._couple else X_law
        Xmax = self._Xmax
        X_sat = Xmax if X_unsat > Xmax else (-Xmax if X_unsat < -Xmax else X_unsat)
        alloc = self._fin_allocation
        fins, status = self.allocator.allocate(tau_qd, u_hat) if alloc is None else alloc(tau_qd, u_hat)
        # rates for the next interval
        dfins = m.fins if self._dob_measured else fins
        d1, d2, d3, d4 = dfins.tolist() if type(dfins) is np.ndarray else (float(v) for v in dfins)
        u2 = u_hat * u_hat
        Z, M = self._Z, self._M
        tau_w = u2 * (Z[0] * d1 + Z[1] * d2 + Z[2] * d3 + Z[3] * d4)
        tau_q = u2 * (M[0] * d1 + M[1] * d2 + M[2] * d3 + M[3] * d4)
        st.dp_u = -k1 * x_e_dot
        st.dp_w = -k1 * z_e_dot
        st.dm_u = -obs.k4 * (fu + self._g_u * X_sat + d_u_hat)
        st.dm_w = -obs.k5 * (fw + self._g_w * tau_w + d_w_hat)
        st.dm_q = -obs.k6 * (fq + self._g_q * tau_q + d_q_hat)
        if self._conditional and X_sat != X_unsat:
            dI_u = 0.0
        st.dI_u, st.dI_q = dI_u, dI_q
        st.dX = X_sat - X_unsat
        # memory and diagnostics
        st.first = False
        st.t_prev = m.t
        st.alpha_prev = alpha
        st.u_d_prev, st.q_d_prev = u_d, q_d
        st.z_u_prev, st.z_q_prev = z_u, z_q
        st.u_hat, st.w_hat = u_hat, w_hat
        st.d_u_hat, st.d_w_hat, st.d_q_hat = d_u_hat, d_w_hat, d_q_hat
        st.u_d, st.q_d, st.u_d_dot, st.q_d_dot = u_d, q_d, u_d_dot, q_d_dot
        st.tau_qd, st.tau_q = tau_qd, tau_q
        st.x_e, st.z_e, st.v_e, st.v_los = x_e, z_e, v_e, v_los
        st.alpha, st.alpha_dot, st.f = alpha, alpha_dot, f
        st.s_u, st.s_q = s_u, s_q
        st.thrust_unsat, st.thrust = X_unsat, X_sat
        st.alloc_status = float(status)
        return Command(X_sat, fins)

    # internals -----------------------------------------------------------------------------
    def _advance(self, st: ControllerState, h: float) -> None:
        st.p_u += h * st.dp_u
        st.p_w += h * st.dp_w
        st.m_u += h * st.dm_u
        st.m_w += h * st.dm_w
        st.m_q += h * st.dm_q
        st.I_u += h * st.dI_u
        st.I_q += h * st.dI_q

    @abc.abstractmethod
    def _surge(self, st, z_u, fu, u_d_dot, d_hat, t, h):
        """The thrust command X_T (N) of the surge law."""

    @abc.abstractmethod
    def _pitch(self, st, z_q, fq, q_d_dot, d_hat, t, h):
        """The desired pitch moment tau_qd (N m) of the pitch law."""


def _check(m: Measurement) -> Measurement:
    """The measurement, or ValueError if it is none.

    A Measurement is frozen, its fins read-only, and __post_init__ has checked every entry, so
    finiteness is not checked again here.
    """
    if not isinstance(m, Measurement):
        raise ValueError(f"expected a Measurement, got {type(m).__name__}")
    return m


class ProposedController(_TrackingController):
    """Section 3's controller: ESO-LOS kinematics, DOB-based terminal sliding modes (27)-(38), (39)."""

    name = "proposed"

    def __init__(self, gains: ProposedGains = ProposedGains(), **kwargs):
        super().__init__(gains, **kwargs)
        g = gains.anti_windup
        if not (g.k > 0.0 and g.theta > 0.0):
            raise ValueError(f"anti-windup k and theta must be positive, got k={g.k!r}, theta={g.theta!r}")

    def _advance(self, st, h):
        # varsigma first, with the previous step's dX and s_u (eq. (33), held over h)
        aw = self.gains.anti_windup
        if st.dX != 0.0 or abs(st.varsigma) >= aw.theta:
            st.varsigma = dc.anti_windup_step(
                st.varsigma, h, st.dX, st.s_u, self._g_u, aw.k, aw.theta, self.options.awc_inner
            )
        _TrackingController._advance(self, st, h)  # the base integration (explicit: cheaper than super())

    def _surge(self, st, z_u, fu, u_d_dot, d_hat, t, h):
        g = self.gains.surge
        s = z_u + g.c * st.I_u - st.s_u0 * math.exp(-g.lam * t)
        X = dc.terminal_sliding_law(
            s, z_u, fu, u_d_dot, d_hat, st.s_u0, t, self._g_u, g.c, g.lam, g.mu, g.sigma, g.r
        )
        return X, math.tanh(z_u), s

    def _pitch(self, st, z_q, fq, q_d_dot, d_hat, t, h):
        g = self.gains.pitch
        s = z_q + g.c * st.I_q - st.s_q0 * math.exp(-g.lam * t)
        tau = dc.terminal_sliding_law(
            s, z_q, fq, q_d_dot, d_hat, st.s_q0, t, self._g_q, g.c, g.lam, g.mu, g.sigma, g.r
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
        zd = (z_u - st.z_u_prev) / h if h > 0.0 else 0.0
        return dc.pid_law(z_u, st.I_u, zd, g.kp, g.ki, g.kd), z_u, z_u

    def _pitch(self, st, z_q, fq, q_d_dot, d_hat, t, h):
        g = self.gains.pitch
        zd = (z_q - st.z_q_prev) / h if h > 0.0 else 0.0
        return dc.pid_law(z_q, st.I_q, zd, g.kp, g.ki, g.kd), z_q, z_q


class SMCController(_TrackingController):
    """Section 4.1's SMC baseline: linear-integral surfaces and sign-function laws as printed."""

    name = "smc"

    def __init__(self, gains: SMCGains = SMCGains(), **kwargs):
        super().__init__(gains, **kwargs)

    def _surge(self, st, z_u, fu, u_d_dot, d_hat, t, h):
        g = self.gains.surge
        s = dc.sliding_surface(z_u, st.I_u, g.c, st.s_u0, g.lam, t)
        X = dc.smc_law(s, z_u, fu, u_d_dot, d_hat, st.s_u0, t, self._g_u, g.c, g.lam, g.mu, g.sigma)
        return X, z_u, s

    def _pitch(self, st, z_q, fq, q_d_dot, d_hat, t, h):
        g = self.gains.pitch
        s = dc.sliding_surface(z_q, st.I_q, g.c, st.s_q0, g.lam, t)
        tau = dc.smc_law(s, z_q, fq, q_d_dot, d_hat, st.s_q0, t, self._g_q, g.c, g.lam, g.mu, g.sigma)
        return tau, z_q, s


CONTROLLERS = {"proposed": ProposedController, "pid": PIDController, "smc": SMCController}


def make_controller(
    name: str,
    *,
    params: VehicleParams = VehicleParams(),
    trajectory: Trajectory | None = None,
    xi: float = 0.5,
    stuck_fins: Mapping[int, float] | None = None,
    dt: float = 0.02,
    options: ControlOptions = ControlOptions(),
    gains=None,
):
    """Build the "proposed", "pid" or "smc" controller with Section 4.1's gains (or ``gains``).

    ``trajectory`` defaults to the paper's sinusoid; ``xi`` is the allocation weight of (39);
    ``stuck_fins`` is {fin number 1..4: angle rad}; ``dt`` the nominal control period (s);
    ``options`` a :class:`ControlOptions` or a mapping of its fields.
    """
    try:
        cls = CONTROLLERS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown controller {name!r}; expected one of {sorted(CONTROLLERS)}") from None
    kwargs = dict(params=params, trajectory=trajectory, xi=xi, stuck_fins=stuck_fins, dt=dt, options=options)
    if gains is not None:
        return cls(gains, **kwargs)
    return cls(**kwargs)
