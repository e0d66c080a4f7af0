"""Fin allocation (39): PIQP against the exact one-axis solution and SLSQP; faults; bad input."""

import math

import numpy as np
import piqp
import pytest

from xauv_mj.control.paper.allocation import AllocStatus, FinAllocator, exact_allocation
from xauv_mj.vehicle.params import VehicleParams

FIN_MAX = math.radians(30.0)
XIS = (0.25, 0.5, 0.9, 1.0)


def _instances(n=1200, seed=7):
    """Random (xi, stuck, u, tau): stuck sets of 0, 1 or 2 fins; |tau| up to 10 N m (saturates)."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        xi = XIS[i % 4]
        n_stuck = (i // 4) % 3
        stuck = {
            int(f) + 1: float(rng.uniform(-FIN_MAX, FIN_MAX)) for f in rng.choice(4, n_stuck, replace=False)
        }
        yield xi, stuck, float(rng.uniform(0.1, 2.0)), float(rng.uniform(-10.0, 10.0))


@pytest.fixture(scope="module")
def random_solutions():
    allocs = {}
    rows = []
    for xi, stuck, u, tau in _instances():
        a = allocs.get(xi)
        if a is None:
            a = allocs[xi] = FinAllocator(xi=xi)
        a.set_stuck_fins(stuck)  # one solver per xi, set up once, updated for every fault
        d, status = a.allocate(tau, u)
        rows.append((xi, stuck, u, tau, d, status, a.allocate_exact(tau, u), a.lower, a.upper))
    return rows


def test_piqp_matches_exact_one_axis_solution(random_solutions):
    n_sat = 0
    for _xi, _stuck, _u, _tau, d, status, exact, lo, hi in random_solutions:
        assert status == AllocStatus.SOLVED
        # interior-point tolerance 1e-8 on a problem with curvature >= 2 reg: 1e-5 rad is ample
        np.testing.assert_allclose(d, exact, atol=1e-5, rtol=0)
        n_sat += bool(np.any(np.isclose(np.abs(exact), FIN_MAX, atol=1e-9) & (hi > lo)))
    assert len(random_solutions) >= 1000
    assert n_sat > 200  # the set really covers saturated free fins
    kinds = {(xi, len(s)) for xi, s, *_ in random_solutions}
    assert kinds == {(xi, k) for xi in XIS for k in (0, 1, 2)}


def test_bounds_and_stuck_fins_are_exact(random_solutions):
    for _xi, stuck, _u, _tau, d, _status, _exact, lo, hi in random_solutions:
        assert np.all(np.abs(d) <= FIN_MAX)
        assert np.all(d >= lo) and np.all(d <= hi)
        for fin, angle in stuck.items():
            assert d[fin - 1] == angle  # exactly, not to solver tolerance


def test_piqp_and_slsqp_reach_the_same_objective():
    allocs = {xi: FinAllocator(xi=xi) for xi in XIS}
    for _i, (xi, stuck, u, tau) in enumerate(_instances(n=160, seed=11)):
        a = allocs[xi]
        a.set_stuck_fins(stuck)
        d, _ = a.allocate(tau, u)
        s = a.allocate_slsqp(tau, u)
        assert a.cost(d, tau, u) == pytest.approx(a.cost(s, tau, u), abs=1e-6)


def test_xi_one_returns_the_minimum_norm_solution():
    a = FinAllocator(xi=1.0)
    rng = np.random.default_rng(3)
    for _ in range(200):
        u, tau = rng.uniform(0.3, 2.0), rng.uniform(-6.0, 6.0)
        d, _ = a.allocate(tau, u)
        mn = a.allocate_exact(tau, u, regularised=False)
        b = a.b(u)
        # regularisation reg |d|^2 shrinks the solution by about reg/|b|^2 (relative)
        tol = 3.0 * a.reg / float(b @ b) * np.abs(mn).max() + 1e-6
        np.testing.assert_allclose(d, mn, atol=tol, rtol=0)
        # all four fins equal in magnitude with the signs of M (minimum norm spreads the work)
        if np.abs(mn).max() < FIN_MAX - 1e-6:
            np.testing.assert_allclose(np.abs(mn), np.abs(mn[0]), rtol=1e-12)
            # delivered fraction |b|^2 / (|b|^2 + reg): 6.5e-3 short at u = 0.3, 5e-5 at u = 1
            assert float(b @ d) == pytest.approx(tau, rel=1.5 * a.reg / float(b @ b))


def test_delivered_torque_fraction_in_radians():
    """Unsaturated optimum delivers xi|b|^2/(xi|b|^2 + 1 - xi) of tau_qd; |b|^2 = 18.91 u^4 (rad)."""
    p = VehicleParams()
    b2 = float(np.sum(np.square(p.M_fins)))
    assert b2 == pytest.approx(18.91, abs=0.01)
    for xi in (0.25, 0.5, 0.9):
        a = FinAllocator(xi=xi)
        d, _ = a.allocate(1.0, 1.0)
        frac = float(a.b(1.0) @ d)
        assert frac == pytest.approx(xi * b2 / (xi * b2 + 1 - xi), rel=1e-6)
    assert FinAllocator(xi=0.5).allocate(1.0, 1.0)[0] @ a.b(1.0) == pytest.approx(0.9498, abs=1e-4)


def test_xi_zero_and_zero_speed_give_zero_fins():
    d, _ = FinAllocator(xi=0.0).allocate(3.0, 1.0)
    np.testing.assert_allclose(d, 0.0, atol=1e-7)
    d, _ = FinAllocator(xi=0.5).allocate(3.0, 0.0)
    np.testing.assert_allclose(d, 0.0, atol=1e-7)
    d, _ = FinAllocator(xi=0.5, stuck_fins={2: 0.1}).allocate(3.0, 0.0)
    np.testing.assert_allclose(d, [0.0, 0.1, 0.0, 0.0], atol=1e-7)


def test_failed_solve_falls_back_without_nan():
    a = FinAllocator(xi=0.5)
    a._solver.settings.max_iter = 1  # force PIQP_MAX_ITER_REACHED
    d, status = a.allocate(40.0, 1.0)  # saturates (unconstrained 2.0 rad a fin): PIQP solves it
    assert a.last_piqp_status not in (None, piqp.PIQP_SOLVED)
    assert status == AllocStatus.FALLBACK and a.n_fallbacks == 1
    assert np.all(np.isfinite(d))
    np.testing.assert_allclose(d, a.allocate_exact(40.0, 1.0), atol=0)


def test_interior_solutions_are_closed_form_and_saturated_ones_piqps(random_solutions):
    """Where no free fin saturates the closed form is the exact minimiser, to rounding: 1e-10 rad,
    as the two forms round differently on problems whose condition number reaches |b|^2 / reg ~ 1e5
    (xi = 1, u = 2 m/s). Where one does, PIQP solved it (its tolerance, 1e-5 rad as above)."""
    a = FinAllocator(xi=0.5, stuck_fins={3: 0.2})
    d, status = a.allocate(1.0, 1.2)
    assert status == AllocStatus.SOLVED and a.last_piqp_status is None
    np.testing.assert_allclose(d, a.allocate_exact(1.0, 1.2), atol=1e-10, rtol=0)
    assert d[2] == 0.2
    d, status = a.allocate(40.0, 1.2)
    assert status == AllocStatus.SOLVED and a.last_piqp_status == piqp.PIQP_SOLVED
    np.testing.assert_allclose(d, a.allocate_exact(40.0, 1.2), atol=1e-5, rtol=0)
    interior = 0
    for *_, d, _status, exact, lo, hi in random_solutions:
        free = hi > lo
        if np.all(np.abs(exact[free]) < FIN_MAX - 1e-9):
            interior += 1
            np.testing.assert_allclose(d, exact, atol=1e-10, rtol=0)
    assert 200 < interior < len(random_solutions) - 200  # both branches are covered


def test_result_is_not_a_view_into_solver_memory():
    a = FinAllocator(xi=0.5)
    d1, _ = a.allocate(1.0, 1.0)
    kept = d1.copy()
    a.allocate(-3.0, 1.5)
    np.testing.assert_array_equal(d1, kept)


def test_exact_solution_kkt_on_a_hand_case():
    # two free fins b = (1, -1), xi = 0.5, tau = 1, no saturation: d = kappa b, kappa = 1/(|b|^2 + 1) = 1/3
    d = exact_allocation(np.array([1.0, -1.0]), 1.0, 0.5, np.full(2, -1.0), np.full(2, 1.0))
    np.testing.assert_allclose(d, [1 / 3, -1 / 3], atol=1e-15)
    # out of reach with w = 0: the box corner
    d = exact_allocation(np.array([1.0, -1.0]), 5.0, 1.0, np.full(2, -1.0), np.full(2, 1.0), w=0.0)
    np.testing.assert_allclose(d, [1.0, -1.0])


@pytest.mark.parametrize("xi", [-0.1, 1.5, float("nan"), "half"])
def test_bad_xi(xi):
    with pytest.raises(ValueError, match="xi"):
        FinAllocator(xi=xi)
    a = FinAllocator()
    with pytest.raises(ValueError, match="xi"):
        a.set_xi(xi)


@pytest.mark.parametrize(
    "stuck, word",
    [
        ({0: 0.0}, "fin number"),
        ({5: 0.0}, "fin number"),
        ({"1": 0.0}, "fin number"),
        ({1: 0.6}, "limit"),
        ({2: float("nan")}, "limit"),
    ],
)
def test_bad_stuck_fins(stuck, word):
    with pytest.raises(ValueError, match=word):
        FinAllocator(stuck_fins=stuck)
    a = FinAllocator()
    with pytest.raises(ValueError, match=word):
        a.set_stuck_fins(stuck)


@pytest.mark.parametrize("xi", [-1.0, 2.0, float("nan")])
def test_exact_allocation_names_a_bad_xi(xi):
    # before: xi = -1 returned zeros, xi = 2 a wrong value and nan NaN
    with pytest.raises(ValueError, match="xi"):
        exact_allocation(np.array([1.0, -1.0]), 1.0, xi, np.full(2, -1.0), np.full(2, 1.0))


def test_exact_allocation_names_bad_vectors_and_torque():
    b, lo, hi = np.array([1.0, -1.0]), np.full(2, -1.0), np.full(2, 1.0)
    with pytest.raises(ValueError, match="tau_qd"):
        exact_allocation(b, float("nan"), 0.5, lo, hi)
    with pytest.raises(ValueError, match="b must be finite"):
        exact_allocation(np.array([1.0, float("inf")]), 1.0, 0.5, lo, hi)
    with pytest.raises(ValueError, match="one length"):
        exact_allocation(b, 1.0, 0.5, np.full(3, -1.0), hi)
    with pytest.raises(ValueError, match="lower must not exceed upper"):
        exact_allocation(b, 1.0, 0.5, hi, lo)
    with pytest.raises(ValueError, match="effort weight"):
        exact_allocation(b, 1.0, 0.5, lo, hi, w=-1.0)


def test_bad_allocation_inputs():
    a = FinAllocator()
    with pytest.raises(ValueError, match="tau_qd"):
        a.allocate(float("nan"), 1.0)
    with pytest.raises(ValueError, match="fin_max"):
        FinAllocator(fin_max=0.0)


@pytest.mark.parametrize("units", ["rad", "deg"])
def test_interior_closed_form_solves_the_stationarity_equations(units):
    """The one-axis closed form d_f = kappa b_f against numpy's solve of the free fins' normal
    equations (xi b_f b_f^T + w' I) d_f = xi b_f (tau - b_s d_s), w' per rad^2: agreement to
    rounding (1e-12 rad on fins of 0.003-0.4 rad), the stuck fin exactly at its angle."""
    scale = 1.0 if units == "rad" else math.pi / 180.0
    a = FinAllocator(xi=0.7, units=units, stuck_fins={2: -0.15})
    free = np.array([True, False, True, True])
    for tau, u in [(0.8, 1.3), (-2.5, 0.9), (0.05, 2.0)]:
        d, status = a.allocate(tau, u)
        assert status == AllocStatus.SOLVED and a.last_piqp_status is None and d[1] == -0.15
        b = a.b(u)
        w = a.weight_effort / scale**2
        lhs = a.xi * np.outer(b[free], b[free]) + w * np.eye(3)
        rhs = a.xi * b[free] * (tau - b[1] * -0.15)
        np.testing.assert_allclose(d[free], np.linalg.solve(lhs, rhs), atol=1e-12, rtol=0)


def test_interior_closed_form_all_fins_stuck_and_absurd_speed():
    """All four stuck: the closed form returns them exactly. A speed whose u^4 overflows the floats
    is no interior point (the closed form's kappa would be 0): the call raises as PIQP's matrix
    cannot be built, it does not return the stuck-only answer."""
    stuck = {1: 0.1, 2: -0.2, 3: 0.05, 4: 0.0}
    d, status = FinAllocator(xi=0.5, stuck_fins=stuck).allocate(3.0, 1.2)
    assert status == AllocStatus.SOLVED and d.tolist() == [0.1, -0.2, 0.05, 0.0]
    with pytest.raises(OverflowError):
        FinAllocator(xi=0.5, stuck_fins={2: 0.1}).allocate(0.0, 1e100)


def test_degree_units_experiment():
    """units="deg" puts delta in degrees inside J: the effort term then dominates (57.3^2 heavier)."""
    a = FinAllocator(xi=0.5, units="deg", stuck_fins={3: 0.05})
    b2_deg = float(np.sum(np.square(VehicleParams().M_fins))) * (math.pi / 180) ** 2
    for u, tau in [(1.0, 1.0), (1.4, -2.0), (0.5, 30.0)]:
        d, status = a.allocate(tau, u)
        assert status == AllocStatus.SOLVED and d[2] == 0.05
        np.testing.assert_allclose(d, a.allocate_exact(tau, u), atol=1e-7)
        assert a.cost(d, tau, u) == pytest.approx(a.cost(a.allocate_slsqp(tau, u), tau, u), abs=1e-6)
    free = FinAllocator(xi=0.5, units="deg")
    d, _ = free.allocate(1.0, 1.0)
    # unsaturated fraction xi|b|^2/(xi|b|^2 + 1 - xi) with |b|^2 in N^2 m^2/deg^2: 0.57 %
    assert float(free.b(1.0) @ d) == pytest.approx(b2_deg / (b2_deg + 1.0), rel=1e-6)
    with pytest.raises(ValueError, match="units"):
        FinAllocator(units="grad")
