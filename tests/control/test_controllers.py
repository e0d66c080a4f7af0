"""Controllers: API, gains, dynamics laws (27)-(38), anti-windup (33), bad input."""

import dataclasses
import math

import numpy as np
import pytest

from xauv_mj.control.paper import guidance, laws, observers
from xauv_mj.control.paper.controllers import (
    DIAGNOSTIC_KEYS,
    Command,
    ControlOptions,
    Measurement,
    PIDController,
    ProposedController,
    SMCController,
    make_controller,
)
from xauv_mj.control.paper.gains import PIDGains, ProposedGains, SMCGains
from xauv_mj.control.paper.trajectory import StraightLine

REQUIRED_DIAGNOSTICS = (
    "u_hat", "w_hat", "d_u_hat", "d_w_hat", "d_q_hat", "u_d", "q_d", "tau_qd", "x_e", "z_e",
    "v_e", "v_los", "s_u", "s_q", "thrust_unsat", "alloc_status",
)  # fmt: skip


def _meas(t=0.0, x=0.0, z=7.0, theta=0.0, q=0.0, fins=(0.0, 0.0, 0.0, 0.0)):
    return Measurement(t, x, z, theta, q, np.array(fins))


def test_measurement_holds_only_what_assumption_3_allows():
    names = {f.name for f in dataclasses.fields(Measurement)}
    # u and w only from a DVL beyond the paper (optional, None by default: Assumption 3)
    assert names == {"t", "x", "z", "theta", "q", "fins", "velocity"}
    assert _meas().velocity is None


@pytest.mark.parametrize("field", ["t", "x", "z", "theta", "q"])
def test_nan_measurement_is_rejected_by_name(field):
    kw = dict(t=0.0, x=0.0, z=7.0, theta=0.0, q=0.0)
    kw[field] = float("nan")
    with pytest.raises(ValueError, match=f"measurement {field}"):
        _meas(**kw)


def test_bad_fins_measurement():
    with pytest.raises(ValueError, match="fins"):
        _meas(fins=(0.0, float("nan"), 0.0, 0.0))
    with pytest.raises(ValueError, match="fins"):
        _meas(fins=(0.0, 0.0, 0.0))


def test_step_rejects_non_measurements_and_time_going_back():
    c = make_controller("proposed")
    with pytest.raises(ValueError, match="Measurement"):
        c.step((0.0, 0.0, 7.0, 0.0, 0.0))
    c.step(_meas(t=1.0))
    with pytest.raises(ValueError, match="earlier"):
        c.step(_meas(t=0.5))


def test_make_controller():
    assert isinstance(make_controller("proposed"), ProposedController)
    assert isinstance(make_controller("pid"), PIDController)
    assert isinstance(make_controller("smc"), SMCController)
    with pytest.raises(ValueError, match="'lqr'"):
        make_controller("lqr")
    with pytest.raises(ValueError, match="xi"):
        make_controller("proposed", xi=2.0)
    with pytest.raises(ValueError, match="fin number"):
        make_controller("pid", stuck_fins={7: 0.0})
    with pytest.raises(ValueError, match="f_los"):
        ControlOptions(f_los="other")
    assert make_controller("pid", options={"f_los": "corrected"}).options.f_los == "corrected"
    with pytest.raises(ValueError, match="no_such_option"):
        make_controller("pid", options={"no_such_option": 1})
    c = make_controller("smc", xi=1.0, stuck_fins={1: 0.1}, trajectory=StraightLine())
    assert c.xi == 1.0 and c.allocator.stuck_fins == {1: 0.1}


def test_gains_are_section_4_1():
    g = ProposedGains()
    k = g.kinematic
    assert (k.k1, k.lookahead, k.k2, k.k3) == (1.75, 2.772, 0.5, 2.0)
    assert (g.observer.k4, g.observer.k5, g.observer.k6) == (2.5, 2.5, 2.5)
    assert dataclasses.astuple(g.surge) == (1.5, 1.0, 0.0001, 0.0001, 0.9)
    assert dataclasses.astuple(g.pitch) == (0.15, 0.5, 10.0, 10.0, 0.9)
    p = PIDGains()
    assert dataclasses.astuple(p.surge) == (25.0, 0.01, 0.0) and dataclasses.astuple(p.pitch) == (
        250.0,
        0.01,
        0.0,
    )
    s = SMCGains()
    assert dataclasses.astuple(s.surge) == (1.5, 1.0, 0.0001, 0.0001)
    assert dataclasses.astuple(s.pitch) == (0.15, 0.5, 8.0, 1.0)
    # overridable, frozen
    g2 = dataclasses.replace(g, pitch=dataclasses.replace(g.pitch, mu=5.0))
    assert make_controller("proposed", gains=g2).gains.pitch.mu == 5.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.pitch.mu = 1.0  # type: ignore[misc]


def test_step_returns_a_bounded_command_and_diagnostics():
    c = make_controller("proposed")
    m = _meas()
    c.reset(m)
    cmd = c.step(m)
    assert isinstance(cmd, Command) and cmd.fins.shape == (4,)
    assert abs(cmd.thrust) <= 6.48 and np.all(np.abs(cmd.fins) <= math.radians(30))
    d = c.diagnostics()
    assert set(REQUIRED_DIAGNOSTICS) <= set(d) and set(d) == set(DIAGNOSTIC_KEYS)
    assert all(isinstance(v, float) and math.isfinite(v) for v in d.values())
    # erratum 8: s(0) = z(0) makes both surfaces start at zero
    assert d["s_u"] == pytest.approx(0.0, abs=1e-15) and d["s_q"] == pytest.approx(0.0, abs=1e-15)
    # the ESO starts from the prior u_hat0 = w_hat0 = 0 and the sinusoid's initial errors
    assert d["u_hat"] == 0.0 and d["w_hat"] == 0.0
    assert d["z_e"] == pytest.approx(-3.0 * math.cos(math.atan(0.1)), rel=1e-12)
    assert cmd.as_action().shape == (5,)


def test_reset_restarts_from_scratch():
    c = make_controller("proposed")
    m0 = _meas()
    c.reset(m0)
    first = c.step(m0)
    for k in range(1, 50):
        c.step(_meas(t=0.02 * k, x=0.002 * k))
    c.reset(m0)
    again = c.step(m0)
    assert again.thrust == first.thrust
    np.testing.assert_array_equal(again.fins, first.fins)


def test_terminal_sliding_law_enforces_the_reaching_law():
    """With the model exact, (31) makes s' = -mu s - sigma |s|^r tanh(s), eq. (30)."""
    s, z, f, yd, dh, s0, t, g = 0.3, -0.2, 0.05, 0.01, 0.02, 0.4, 1.3, 1 / 31.41
    c, lam, mu, sig, r = 1.5, 1.0, 0.7, 0.2, 0.9
    X = laws.terminal_sliding_law(s, z, f, yd, dh, s0, t, g, c, lam, mu, sig, r)
    s_dot = f + g * X + dh - yd + c * math.tanh(z) + lam * s0 * math.exp(-lam * t)  # eq. (29)
    assert s_dot == pytest.approx(-mu * s - sig * abs(s) ** r * math.tanh(s), abs=1e-14)


def test_smc_and_pid_laws_as_printed():
    X = laws.smc_law(0.2, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 1.5, 1.0, 8.0, 1.0)
    assert pytest.approx((-8 * 0.2 - 1.0 - 1.5 * 0.1) / 0.5) == X
    assert laws.smc_law(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1, 1, 1, 5.0) == 0.0  # sign(0) = 0
    assert laws.pid_law(0.1, 2.0, -0.3, 25.0, 0.01, 1.0) == pytest.approx(-(2.5 + 0.02 - 0.3))
    assert (
        laws.saturate(7.0, 6.48) == 6.48
        and laws.saturate(-9.0, 6.48) == -6.48
        and laws.saturate(1.0, 6.48) == 1.0
    )


def test_anti_windup_compensator():
    k, th, g_u = 1.0, 0.01, 1 / 31.41
    # printed dead zone: from varsigma = 0 the state never moves, whatever dX is
    assert laws.anti_windup_step(0.0, 0.02, -3.0, -0.5, g_u, k, th) == 0.0
    # without saturation it decays at rate k until the dead zone, then stays
    v, t = 1.0, 0.0
    while t < 2.0 - 1e-12:
        v = laws.anti_windup_step(v, 0.02, 0.0, 0.0, g_u, k, th)
        t += 0.02
    assert v == pytest.approx(math.exp(-2.0), rel=2e-3)  # Euler in 20 substeps of 1 ms
    for _ in range(1000):
        v = laws.anti_windup_step(v, 0.02, 0.0, 0.0, g_u, k, th)
    assert th * math.exp(-0.001 * k) <= v < th  # parked just inside the dead zone
    # leaky inner branch: leaves zero, and the singular term keeps it near the dead zone (k > 1/2)
    v, seen = 0.0, []
    for _ in range(500):
        v = laws.anti_windup_step(v, 0.02, -3.0, -0.5, g_u, k, th, inner="leaky")
        seen.append(v)
    # inside the dead zone it moves against the saturation (dX < 0) ...
    assert laws.anti_windup_rate(0.0, -3.0, -0.5, g_u, k, th, inner="leaky") == -3.0
    # ... but on leaving it the singular term a/|varsigma| >> |dX| throws it back: trapped at O(theta)
    assert max(abs(x) for x in seen) <= 2 * th
    # far outside the dead zone the rate is the printed expression
    r = laws.anti_windup_rate(-2.0, -1.0, 0.5, g_u, k, th)
    a = abs(g_u * 0.5 * -1.0) + 0.5
    assert r == pytest.approx(2.0 + a / 2.0 - 1.0)


def test_step_feeds_the_observers_the_right_signals():
    """The rates a step leaves for the next interval are (10)-(11) at the estimates and (24)-(26)
    with sat(X_T) and the commanded fins: the stages are wired to the right arguments."""
    from xauv_mj.vehicle.paper_model import f_q, f_u, f_w

    c = make_controller("proposed")
    m0 = _meas(z=9.5, theta=0.05, q=0.01)
    c.reset(m0)
    c.step(m0)
    m1 = _meas(t=0.02, x=0.02, z=9.49, theta=0.052, q=0.012, fins=(0.01, -0.01, 0.01, -0.01))
    cmd = c.step(m1)
    st, d, p = c.state, c.diagnostics(), c.params
    pp = c.trajectory.evaluate(0.02)
    rates = guidance.error_rates(
        d["u_hat"], d["w_hat"], m1.theta, pp.v_d, pp.U_d, pp.kappa, d["x_e"], d["z_e"]
    )
    # the same floating-point operations on the same inputs: exact
    assert (st.dp_u, st.dp_w) == observers.eso_rates(*rates, 1.75)
    uh, wh = d["u_hat"], d["w_hat"]
    u2 = uh * uh
    tau_w = u2 * float(np.dot(p.Z_fins, cmd.fins))  # eq. (4) written independently
    tau_q = u2 * float(np.dot(p.M_fins, cmd.fins))
    args = (p, m1.theta, uh, wh, m1.q)
    # rel 1e-12: the dot products above sum in another order than eq. (4)'s code
    assert st.daux_u == pytest.approx(
        observers.dob_rate(f_u(*args), cmd.thrust / p.m_u, d["d_u_hat"], 2.5), rel=1e-12
    )
    assert st.daux_w == pytest.approx(
        observers.dob_rate(f_w(*args), tau_w / p.m_w, d["d_w_hat"], 2.5), rel=1e-12
    )
    assert st.daux_q == pytest.approx(
        observers.dob_rate(f_q(*args), tau_q / p.I_q, d["d_q_hat"], 2.5), rel=1e-12
    )
    assert d["tau_q"] == pytest.approx(tau_q, rel=1e-12)


def test_controllers_take_no_control_period():
    # The controller steps at the measurements' times; a period of its own would be a second
    # definition of the environment's control timestep.
    with pytest.raises(TypeError, match="dt"):
        make_controller("proposed", dt=0.02)


def test_anti_windup_gains_are_checked_by_name():
    from xauv_mj.control.paper.gains import AntiWindupGains

    gains = dataclasses.replace(ProposedGains(), anti_windup=AntiWindupGains(dead_zone=0.0))
    with pytest.raises(ValueError, match="dead_zone"):
        ProposedController(gains)
