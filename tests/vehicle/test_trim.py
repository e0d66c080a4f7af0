"""The 6-DOF trim solver: the known fault-free trim, open-loop hold, infeasibility, bad input."""

import math

import numpy as np
import pytest
from scipy import optimize

from xauv_mj.vehicle.paper_model import PaperModel
from xauv_mj.vehicle.params import LateralParams, VehicleParams
from xauv_mj.vehicle.physics import load_physics
from xauv_mj.vehicle.trim import (
    RESIDUAL_TOL,
    Infeasible,
    Trim,
    TrimModel,
    TrimNotConverged,
    TrimSolver,
    _Equations,
    set_trim_state,
    trim_vector,
)

DEG = math.pi / 180
P = VehicleParams()


@pytest.fixture(scope="module")
def solver():
    return TrimSolver()


def _paper_trim(U: float) -> tuple[float, float, float]:
    """(theta, elevator e, thrust) of eqs. (1)-(4) level at horizontal speed U, fins e (-1, 1, -1, 1)."""
    model = PaperModel()

    def eqs(y):
        theta, e, thrust = y
        u, w = U * math.cos(theta), U * math.sin(theta)  # level: the velocity is horizontal
        return model.derivatives(0.0, [0.0, 0.0, theta, u, w, 0.0], thrust, [-e, e, -e, e])[3:]

    return tuple(optimize.fsolve(eqs, [-0.1, 0.2, 2.0], xtol=1e-13))


def test_fault_free_trim_is_the_paper_models_trim():
    """Without the propeller's roll torque the fault-free 6-DOF trim is the vertical-plane one of
    eqs. (1)-(4): no roll, no crab, the four fins as one elevator. At q = 0 MuJoCo's rigid body and
    eq. (2) agree, so the two models must give the same pitch, fins and thrust (solver tolerance)."""
    model = TrimModel(lateral=LateralParams(prop_roll_torque=0.0))
    for U in (0.75, 1.0, 1.5):
        trim = TrimSolver(model).solve({}, U)
        assert isinstance(trim, Trim)
        theta, e, thrust = _paper_trim(U)
        assert trim.roll == pytest.approx(0.0, abs=1e-6)
        assert trim.heading == pytest.approx(0.0, abs=1e-6)
        assert trim.beta == pytest.approx(0.0, abs=1e-6)
        assert trim.pitch == pytest.approx(theta, abs=1e-6)
        assert trim.alpha == pytest.approx(theta, abs=1e-6)  # level flight: alpha = theta
        np.testing.assert_allclose(trim.fins, [-e, e, -e, e], atol=1e-6)
        assert trim.thrust == pytest.approx(thrust, rel=1e-6)
        assert trim.fin_margin == pytest.approx(P.fin_max - abs(e), abs=1e-6)


def test_fault_free_default_trim_absorbs_the_propeller_torque_in_roll(solver):
    """With the propeller's roll torque the vehicle rolls against it by about asin(K / (W z_g))."""
    trim = solver.solve({}, 1.0)
    K_prop = LateralParams().prop_roll_torque * trim.thrust / P.thrust_max
    # Within 0.2 deg: max-margin lets the fins take a part of the torque (they are below fin_max).
    assert trim.roll == pytest.approx(math.asin(K_prop / (P.W * P.z_g)), abs=0.2 * DEG)


@pytest.mark.parametrize(
    "stuck, speed",
    [({2: 30 * DEG}, 1.0), ({1: 10 * DEG}, 1.5), ({1: 0.0, 2: 0.0}, 1.0), ({3: -20 * DEG}, 0.75)],
)
def test_trim_holds_open_loop_on_the_mujoco_plant(solver, stuck, speed):
    """A trim held open-loop on the 6-DOF plant (servo fins, the hot kernels) stays there for 2 s.

    Bound: the trim's residual is below RESIDUAL_TOL = 1e-6 N / N m; over the smallest inertia
    (roll, 0.25 kg m^2) that is 4e-6 rad/s^2, so 1e-5 bounds every residual acceleration.
    """
    trim = solver.solve(stuck, speed)
    assert isinstance(trim, Trim)
    physics = load_physics("free", stuck_fins=stuck)
    set_trim_state(physics, trim_vector(trim), speed)
    nu0 = physics.body_velocity()
    attitude0 = np.array(physics.attitude())
    for _ in range(100):
        physics.step(4)  # one control step
        assert np.max(np.abs(physics.data.qacc[:6])) < 1e-5
    np.testing.assert_allclose(physics.body_velocity(), nu0, atol=2e-5)  # 2 s x 1e-5
    np.testing.assert_allclose(physics.attitude(), attitude0, atol=2e-5)
    np.testing.assert_allclose(physics.fin_angles(), trim.fins, atol=1e-9)
    x, y, depth = physics.inertial_position()
    assert (x, y, depth) == pytest.approx((2.0 * speed, 0.0, 10.0), abs=1e-4)


def test_a_climbing_trim_holds_open_loop_with_its_flight_path(solver):
    """Climbing 5.71 deg (the sinusoid's steepest, atan 0.1): the body pitch is the angle of attack
    plus the climb (within 0.01 deg: the -1.2 deg roll tilts the geometry by 1 - cos), and held
    open-loop the vehicle climbs along that path with the bound of the level test above."""
    climb = math.atan(0.1)
    trim = solver.solve({}, 1.0, 0.0, -climb)
    assert isinstance(trim, Trim) and trim.path_angle == -climb
    assert trim.pitch - trim.alpha == pytest.approx(climb, abs=0.01 * DEG)
    physics = load_physics("free")
    set_trim_state(physics, trim_vector(trim), 1.0, 0.0, -climb)
    for _ in range(100):
        physics.step(4)
        assert np.max(np.abs(physics.data.qacc[:6])) < 1e-5
    x, y, depth = physics.inertial_position()
    assert (x, depth) == pytest.approx((2.0 * math.cos(climb), 10.0 - 2.0 * math.sin(climb)), abs=1e-4)


def test_case5_has_no_trim_at_the_paper_speed_and_says_why(solver):
    """Fin 1 stuck at +10 deg: fin 3 must take -(2 e + 10 deg), e the elevator trim (12.6 deg at
    1 m/s), 35.2 deg beyond the 30 deg limit; at 1.25 m/s e = 9.1 deg and it fits."""
    result = solver.solve({1: 10 * DEG}, 1.0)
    assert isinstance(result, Infeasible)
    assert result.binding == "fin limit"
    assert result.excess == pytest.approx(5.2, abs=0.1)  # deg beyond 30
    assert isinstance(solver.solve({1: 10 * DEG}, 1.25), Trim)


def test_all_fins_stuck_at_30_deg_is_infeasible_naming_the_yaw_moment(solver):
    """Four fins at +30 deg are a full rudder: no attitude balances its yaw moment."""
    result = solver.solve(dict.fromkeys((1, 2, 3, 4), 30 * DEG), 1.0)
    assert isinstance(result, Infeasible)
    assert result.binding == "yaw moment N"
    assert result.unit == "N m"
    assert result.excess > 1.0  # N m, far from balance
    assert "yaw moment N" in result.summary()


def test_thrust_limit_binds_at_high_speed(solver):
    """At 2.2 m/s the drag X_u|u| U^2 alone (7.8 N) exceeds the 6.48 N of thrust."""
    result = solver.solve({}, 2.2)
    assert isinstance(result, Infeasible)
    assert result.binding == "thrust limit"
    assert result.unit == "N"


@pytest.mark.parametrize(
    "stuck, speed, match",
    [
        ({5: 0.0}, 1.0, "fin number"),
        ({0: 0.0}, 1.0, "fin number"),
        ([(1, 0.0), (1, 0.1)], 1.0, "fin 1 is stuck twice"),
        ({1: 31 * DEG}, 1.0, "beyond the limit"),
        ({}, math.nan, "speed"),
        ({}, math.inf, "speed"),
        ({}, -1.0, "speed"),
    ],
)
def test_bad_input_names_the_value(solver, stuck, speed, match):
    with pytest.raises(ValueError, match=match):
        solver.solve(stuck, speed)


def test_a_trim_that_does_not_verify_raises(solver, monkeypatch):
    """The solver re-evaluates the optimiser's answer before returning it: a residual above the
    bound raises TrimNotConverged instead of returning an unverified trim."""
    trim = solver.solve({}, 1.0)
    real = solver.model.residual
    monkeypatch.setattr(
        solver.model, "residual", lambda x, s, q=0.0, g=0.0: real(x, s, q, g) + 10.0 * RESIDUAL_TOL
    )
    with pytest.raises(TrimNotConverged, match="does not verify"):
        solver._verified(trim_vector(trim), np.zeros(8), [0, 1, 2, 3], 1.0, (0.0, 0.0), (), "upright")


def test_an_unconverged_solve_beyond_the_limit_says_so(solver, monkeypatch):
    """If SLSQP stops unconverged, a balance needing more than the fin limit does not prove that no
    trim exists: the solver raises TrimNotConverged; a balance within the limits is still a
    verified trim."""
    real = optimize.minimize

    def unconverged(*args, **kwargs):
        res = real(*args, **kwargs)
        res.success = False
        return res

    monkeypatch.setattr("xauv_mj.vehicle.trim.optimize.minimize", unconverged)
    with pytest.raises(TrimNotConverged, match="did not converge"):
        solver.solve({1: 10 * DEG}, 1.0)
    assert isinstance(solver.solve({2: 30 * DEG}, 1.0), Trim)


def test_case7_has_an_inverted_trim_that_holds_open_loop_until_roll_diverges(solver):
    """Fin 1 stuck at +30 deg: no upright trim, an inverted one (roll -176 deg). Held open-loop on the
    6-DOF plant it stays for 2 s with the level test's bound 1e-5; it is roll-unstable (CG above the
    CB), and the residual grows at the hydrostatic rate sqrt(W z_g / J_x), J_x = I_xx - K_pdot =
    0.247 kg m^2: 4.87 rad/s, measured from 2 s to 3 s within 5 % (the fins and pitch couple in)."""
    stuck = {1: 30 * DEG}
    assert isinstance(solver.solve(stuck, 1.0), Infeasible)
    trim = solver.solve(stuck, 1.0, branch="inverted")
    assert isinstance(trim, Trim) and trim.branch == "inverted"
    assert abs(trim.roll) > 170 * DEG and trim.fin_margin > 10 * DEG
    assert solver.solve(stuck, 1.0, branch="best") == trim
    physics = load_physics("free", stuck_fins=stuck)
    set_trim_state(physics, trim_vector(trim), 1.0)
    growth = []
    for k in range(150):
        physics.step(4)
        if k < 100:
            assert np.max(np.abs(physics.data.qacc[:6])) < 1e-5
        if k in (99, 149):
            growth.append(np.max(np.abs(physics.data.qacc[:6])))
    lat = LateralParams()
    rate = math.sqrt(P.W * P.z_g / (lat.I_xx - lat.K_pdot))
    assert math.log(growth[1] / growth[0]) == pytest.approx(rate, rel=0.05)


def test_fault_free_best_branch_is_the_unchanged_upright_trim(solver):
    """Fault-free the upright trim keeps the most margin (17.4 deg against 13.4 deg inverted), so
    "best" returns it, equal to the default solve."""
    upright = solver.solve({}, 1.0)
    assert upright.branch == "upright" and solver.solve({}, 1.0, branch="best") == upright
    inverted = solver.solve({}, 1.0, branch="inverted")
    assert inverted.fin_margin < upright.fin_margin
    assert upright.fin_margin == pytest.approx(17.42 * DEG, abs=0.01 * DEG)


def test_no_branch_has_a_trim_names_both_binding_constraints(solver):
    """Four fins at +30 deg: neither branch balances the yaw moment; "best" says so for both."""
    result = solver.solve(dict.fromkeys((1, 2, 3, 4), 30 * DEG), 1.0, branch="best")
    assert isinstance(result, Infeasible) and result.branch == "upright"
    assert "inverted: yaw moment N binds" in result.detail


def test_an_unknown_branch_is_refused(solver):
    with pytest.raises(ValueError, match="'sideways'"):
        solver.solve({}, 1.0, branch="sideways")


def test_the_kernels_residual_is_the_readable_forms():
    """The residual runs the plant's kernel (FreeKernel.apply); with ``readable=True`` it runs
    hydrodynamics.generalized_forces. tests/vehicle/test_hydro_kernels.py holds the two loads equal
    to 1e-12; through the solve for the accelerations the residuals (O(1-10) N) agree to 1e-9."""
    kernel, readable = TrimModel(), TrimModel(readable=True)
    rng = np.random.default_rng(12)
    for _ in range(20):
        x = np.concatenate([rng.uniform(-1.0, 1.0, 3), rng.uniform(-0.5, 0.5, 4), rng.uniform(0.0, 9.0, 1)])
        speed, rate, angle = rng.uniform(0.5, 2.0), rng.uniform(-0.02, 0.02), rng.uniform(-0.1, 0.1)
        a, b = kernel.residual(x, speed, rate, angle), readable.residual(x, speed, rate, angle)
        assert np.max(np.abs(a)) > 0.1  # a state off trim: the comparison is not of zeros
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9)


def test_the_equality_constraints_jacobian_of_a_known_affine_residual():
    """_Equations on r(x) = A x + c: the value is scale * r (scale 1 / (1 % of the weight)), its
    Jacobian scale * A on the unknowns that move and zero on the fixed ones and on s; the value at
    the point is evaluated once for both. Forward differences of an affine map are exact up to
    rounding: 1e-6 relative to entries of O(scale) (the step is 1.5e-8)."""
    rng = np.random.default_rng(3)
    A, c = rng.normal(size=(6, 8)), rng.normal(size=6)
    calls = []

    def residual(x):
        calls.append(x.copy())
        return A @ x + c

    bounds = [(-1.0, 1.0)] * 8 + [(0.0, 2.0)]
    bounds[4] = (0.2, 0.2)  # a stuck fin
    z = np.array([0.1, -0.2, 0.3, 0.0, 0.2, 1.0, -0.5, 0.4, 0.7])  # fin 3 at its upper bound
    eq = _Equations(residual, bounds, weight=P.W)
    scale = 1.0 / (0.01 * P.W)
    np.testing.assert_allclose(eq.value(z), scale * (A @ z[:8] + c), rtol=1e-12)
    J = eq.jacobian(z)
    expected = np.zeros((6, 9))
    moving = [0, 1, 2, 3, 5, 6, 7]
    expected[:, moving] = scale * A[:, moving]
    np.testing.assert_allclose(J, expected, rtol=0.0, atol=1e-6 * scale)
    assert len(calls) == 1 + len(moving)  # the value once, one step per moving unknown
    assert all(x[5] <= 1.0 for x in calls)  # the step at the upper bound went backwards
