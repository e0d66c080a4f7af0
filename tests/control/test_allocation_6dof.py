"""Three-axis (roll, pitch, yaw) fin allocation, an extension beyond the paper: B from the fin
geometry, reduction to eq. (39), closed-form and BVLS references, bounds, stuck fins, fallback."""

import dataclasses
import math

import numpy as np
import pytest
from scipy import optimize

from xauv_mj.control.paper.allocation import (
    DEFAULT_AXIS_WEIGHTS,
    AllocStatus,
    FinAllocator,
    ThreeAxisFinAllocator,
    fin_moment_matrix,
)
from xauv_mj.vehicle.hydrodynamics import fin_wrench_matrix
from xauv_mj.vehicle.params import FinGeometry, VehicleParams

FIN_MAX = math.radians(30.0)
XIS = (0.25, 0.5, 0.9, 1.0)


def _instances(n, seed, tau_scale, n_stuck_max=2):
    """Random (xi, weights, stuck, u, tau); weights include zeros and the defaults."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        xi = XIS[i % 4]
        n_stuck = (i // 4) % (n_stuck_max + 1)
        stuck = {
            int(f) + 1: float(rng.uniform(-FIN_MAX, FIN_MAX)) for f in rng.choice(4, n_stuck, replace=False)
        }
        w = tuple(rng.choice([0.0, 0.5, 1.0, 2.0, 3.0], 3)) if i % 5 else DEFAULT_AXIS_WEIGHTS
        if not any(w):
            w = (1.0, 1.0, 1.0)
        tau = rng.uniform(-1.0, 1.0, 3) * tau_scale
        yield xi, w, stuck, float(rng.uniform(0.2, 2.0)), tau


def test_moment_matrix_matches_the_vehicle_table_and_the_plant():
    B = fin_moment_matrix()
    # docs/vehicle.md, X-fin table (per unit u^2 delta, two printed decimals)
    np.testing.assert_allclose(B[0], [-0.41, -0.41, 0.41, 0.41], atol=0.006)
    np.testing.assert_allclose(B[1], [-2.17, 2.17, -2.17, 2.17], atol=0.006)
    np.testing.assert_allclose(B[2], [-2.17, -2.17, -2.17, -2.17], atol=0.006)
    # Table 1's M_uud is 4.82 x 0.638 x cos 45 rounded to four digits: 3e-5 relative
    np.testing.assert_allclose(B[1], VehicleParams().M_uud, rtol=5e-5)
    # the plant's wrench (from Table 1's Z, M and FinGeometry's directions): same K, M, N to that rounding
    np.testing.assert_allclose(
        B, fin_wrench_matrix(VehicleParams(), FinGeometry())[3:], rtol=5e-5, atol=1e-12
    )


def test_fin_modes_are_pure_axes():
    B = fin_moment_matrix()
    # docs/vehicle.md: (-,+,-,+) pitch, (+,+,+,+) yaw, (+,+,-,-) roll, (+,-,-,+) no moment (exact up to rounding)
    for mode, axis in (((-1, 1, -1, 1), 1), ((1, 1, 1, 1), 2), ((1, 1, -1, -1), 0)):
        m = B @ np.array(mode, dtype=float)
        others = [a for a in range(3) if a != axis]
        assert abs(m[axis]) > 1.0
        np.testing.assert_allclose(m[others], 0.0, atol=1e-12)
    np.testing.assert_allclose(B @ np.array([1.0, -1.0, -1.0, 1.0]), 0.0, atol=1e-12)
    assert np.linalg.matrix_rank(B) == 3


def test_pitch_only_weights_reduce_to_eq_39():
    # W = diag(0, 1, 0) with Table 1's M row is the cost of eq. (39) term by term.
    p = VehicleParams()
    B = fin_moment_matrix().copy()
    B[1] = p.M_uud
    singles = {xi: FinAllocator(p, xi=xi) for xi in XIS}
    triples = {xi: ThreeAxisFinAllocator(xi=xi, weights=(0.0, 1.0, 0.0), B=B) for xi in XIS}
    n_sat = 0
    for xi, _, stuck, u, tau in _instances(400, 5, 10.0):
        a1, a3 = singles[xi], triples[xi]
        a1.set_stuck_fins(stuck)
        a3.set_stuck_fins(stuck)
        d1, s1 = a1.allocate(float(tau[1]), u)
        d3, s3 = a3.allocate(tau, u)  # tau[0], tau[2] carry weight 0
        assert s1 == s3 == AllocStatus.SOLVED
        # the same QP data go to the same solver: agreement far below the 1e-6 asked
        np.testing.assert_allclose(d3, d1, atol=1e-6, rtol=0)
        n_sat += bool(np.any(np.isclose(np.abs(d1), FIN_MAX, atol=1e-9)))
    assert n_sat > 50  # saturated instances are covered


def test_unsaturated_solution_is_the_regularised_least_squares():
    allocs = {}
    n = 0
    for xi, w, stuck, u, tau in _instances(300, 9, 0.3):
        a = allocs.setdefault((xi, w), ThreeAxisFinAllocator(xi=xi, weights=w))
        a.set_stuck_fins(stuck)
        d, status = a.allocate(tau, u)
        # independent closed form: least squares of the stacked system [sqrt(xi) W u^2 B_f; sqrt(w) I]
        free = a.upper > a.lower
        W = np.array(w)
        Bf = u * u * a.B[:, free]
        rhs = tau - u * u * (a.B[:, ~free] @ a.lower[~free])
        A = np.vstack([math.sqrt(xi) * W[:, None] * Bf, math.sqrt(a.weight_effort) * np.eye(int(free.sum()))])
        b = np.concatenate([math.sqrt(xi) * W * rhs, np.zeros(int(free.sum()))])
        ref = a.lower.copy()
        ref[free] = np.linalg.lstsq(A, b, rcond=None)[0]
        if np.any(np.abs(ref) > FIN_MAX - 1e-3):
            continue  # the box is active: not this test's case
        n += 1
        assert status == AllocStatus.SOLVED
        # interior-point tolerance 1e-8 on a problem with curvature >= 2 reg = 2e-3: 1e-6 rad
        np.testing.assert_allclose(d, ref, atol=1e-6, rtol=0)
        np.testing.assert_allclose(a.allocate_unconstrained(tau, u), ref, atol=1e-9, rtol=0)
    assert n > 150


def _regularised_cost(a, d, tau, u):
    e = np.array(a.weights) * ((u * u) * (a.B @ d) - tau)
    return a.xi * float(e @ e) + a.weight_effort * float(d @ d)


def _bvls_reference(a, tau_d, u):
    """The same box problem by scipy's bounded least squares (BVLS): the squared norm of
    [sqrt(xi) W (u^2 B d - tau); sqrt(w) d] over the free fins, stuck fins held."""
    tau = np.asarray(tau_d, dtype=float)
    lower, upper = a.lower, a.upper
    free = upper > lower
    out = lower.copy()
    if not np.any(free):
        return out
    sw = np.sqrt(a.xi) * np.array(a.weights)
    Bf = u * u * a.B[:, free]
    rhs = tau - u * u * (a.B[:, ~free] @ out[~free])
    nf = int(free.sum())
    A = np.vstack([sw[:, None] * Bf, math.sqrt(a.weight_effort) * np.eye(nf)])
    b = np.concatenate([sw * rhs, np.zeros(nf)])
    res = optimize.lsq_linear(A, b, bounds=(lower[free], upper[free]), method="bvls", tol=1e-14)
    out[free] = np.clip(res.x, lower[free], upper[free])
    return out


@pytest.fixture(scope="module")
def saturating_solutions():
    allocs, rows = {}, []
    for xi, w, stuck, u, tau in _instances(400, 13, 6.0):
        a = allocs.setdefault((xi, w), ThreeAxisFinAllocator(xi=xi, weights=w))
        a.set_stuck_fins(stuck)
        d, status = a.allocate(tau, u)
        rows.append((a, stuck, u, tau, d, status, _bvls_reference(a, tau, u)))
    return rows


def test_box_solution_matches_bounded_least_squares(saturating_solutions):
    n_sat = 0
    for a, _stuck, u, tau, d, status, ref in saturating_solutions:
        assert status == AllocStatus.SOLVED
        assert _regularised_cost(a, d, tau, u) == pytest.approx(_regularised_cost(a, ref, tau, u), abs=1e-6)
        if a.xi <= 0.9:
            # curvature >= 2 (1 - xi) >= 0.2: the minimiser is well determined, 1e-5 rad as for (39)'s
            # tests; at xi = 1 only the reg = 1e-3 floor makes it unique, so only the cost is compared
            np.testing.assert_allclose(d, ref, atol=1e-5, rtol=0)
        n_sat += bool(np.any(np.isclose(np.abs(ref), FIN_MAX, atol=1e-9) & (a.upper > a.lower)))
    assert n_sat > 150


def test_bounds_never_violated_and_stuck_fins_exact(saturating_solutions):
    for _a, stuck, _u, _tau, d, _status, _ref in saturating_solutions:
        assert np.all(np.isfinite(d)) and np.all(np.abs(d) <= FIN_MAX)
        for fin, angle in stuck.items():
            assert d[fin - 1] == angle  # exactly, not to solver tolerance


def test_failed_solve_falls_back_to_a_safe_command():
    a = ThreeAxisFinAllocator(stuck_fins={2: 0.1})
    a._solver.settings.max_iter = 1  # force PIQP_MAX_ITER_REACHED
    d, status = a.allocate((0.5, 20.0, -20.0), 1.0)
    assert status == AllocStatus.FALLBACK and a.n_fallbacks == 1
    assert np.all(np.isfinite(d)) and np.all(np.abs(d) <= FIN_MAX) and d[1] == 0.1
    np.testing.assert_allclose(
        d, np.clip(a.allocate_unconstrained((0.5, 20.0, -20.0), 1.0), -FIN_MAX, FIN_MAX)
    )


def test_demand_limit_clips_to_the_attainable_range():
    a = ThreeAxisFinAllocator(stuck_fins={1: math.radians(10.0)}, demand_limit=2.0)
    B, u = a.B, 1.2
    stuck_m = u * u * B[:, 0] * math.radians(10.0)
    half = u * u * np.abs(B[:, 1:]).sum(axis=1) * FIN_MAX
    K, M, N = a.limit_demand((100.0, -100.0, 0.01), u)
    assert pytest.approx(stuck_m[0] + 2.0 * half[0], rel=1e-12) == K
    assert pytest.approx(stuck_m[1] - 2.0 * half[1], rel=1e-12) == M
    assert N == 0.01  # inside the range: unchanged
    # a limit far beyond reach changes nothing; None is the plain QP
    far = ThreeAxisFinAllocator(demand_limit=1e9)
    plain = ThreeAxisFinAllocator()
    np.testing.assert_allclose(
        far.allocate((3.0, 40.0, -9.0), 1.0)[0], plain.allocate((3.0, 40.0, -9.0), 1.0)[0]
    )


def test_weights_and_inputs_are_checked():
    with pytest.raises(ValueError, match="axis weights"):
        ThreeAxisFinAllocator(weights=(1.0, 1.0))
    with pytest.raises(ValueError, match="axis weights"):
        ThreeAxisFinAllocator(weights=(1.0, -1.0, 1.0))
    with pytest.raises(ValueError, match="demand_limit"):
        ThreeAxisFinAllocator(demand_limit=0.0)
    with pytest.raises(ValueError, match="B must be"):
        ThreeAxisFinAllocator(B=np.zeros((1, 4)))
    with pytest.raises(ValueError, match="k_lift"):
        fin_moment_matrix(dataclasses.replace(FinGeometry(), k_lift=-1.0))
    a = ThreeAxisFinAllocator()
    with pytest.raises(ValueError, match="finite"):
        a.allocate((0.0, math.nan, 0.0), 1.0)
    with pytest.raises(ValueError, match="fin number"):
        a.set_stuck_fins({5: 0.0})
