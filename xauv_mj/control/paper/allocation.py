"""Optimal fin allocation of eq. (39): PIQP dense QP, exact one-axis solution, SLSQP reference.

The pitch moment of eq. (4) is linear in the fin angles, tau_q = b^T delta with b = u^2 M_uud
(kg/rad times (m/s)^2 = N m per rad). The cost of (39),

    J = xi (b^T delta - tau_qd)^2 + (1 - xi) delta^T delta,   |delta_i| <= delta_bar,

is therefore the box-constrained QP  min 1/2 delta^T P delta + c^T delta  with
P = 2 (xi b b^T + w I), c = -2 xi tau_qd b and w = 1 - xi. Fin angles are in radians (erratum:
the units of M_uud make degrees wrong by a factor 57 in the torque term).

Choices, each tested in tests/control/test_allocation.py (the solver facts: docs/allocation.md):
- A stuck fin i is the equal bounds delta_l = delta_u = its stuck angle; the problem keeps its size
  and a new fault is one ``update``.
- At xi = 1 the cost is only positive semidefinite; the effort weight is floored at
  ``reg`` (w = max(1 - xi, reg), reg = 1e-3), which returns the minimum-norm minimiser to within
  reg / |b|^2 relative (5e-5 at u = 1 m/s).
- Where no free fin's bound binds, the QP's solution is its stationary point over the free fins,
  in closed form (each allocator's ``_interior``: d_f = kappa b_f for one axis, the eigenvectors of
  the free block for three); PIQP solves the steps where a bound binds.
- After every PIQP solve the status is checked; anything but PIQP_SOLVED, or a non-finite result,
  falls back to the exact one-axis solution (:func:`exact_allocation`). The result is copied out
  of solver memory, clipped to the box, and stuck fins are set exactly.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping

import numpy as np
import piqp
from scipy import optimize

from xauv_mj.errors import N_FINS, check_finite, check_stuck_fins
from xauv_mj.vehicle.params import FinGeometry, VehicleParams


class AllocStatus(enum.IntEnum):
    """Outcome of one allocation."""

    SOLVED = 0  # the QP's solution: in closed form (no bound binds) or PIQP_SOLVED with a finite point
    FALLBACK = 1  # PIQP failed; the exact one-axis solution was returned instead


def check_xi(xi: float) -> float:
    """xi as a float, or ValueError naming it if it is not in [0, 1]."""
    try:
        x = float(xi)
    except (TypeError, ValueError):
        raise ValueError(f"xi must be a number in [0, 1], got {xi!r}") from None
    if not (0.0 <= x <= 1.0):
        raise ValueError(f"xi must be in [0, 1], got {xi!r}")
    return x


def paper_cost(delta: np.ndarray, b: np.ndarray, tau_qd: float, xi: float) -> float:
    """The cost J of eq. (39) (no regularisation)."""
    e = float(b @ delta) - tau_qd
    return xi * e * e + (1.0 - xi) * float(delta @ delta)


def exact_allocation(
    b: np.ndarray,
    tau_qd: float,
    xi: float,
    lower: np.ndarray,
    upper: np.ndarray,
    w: float | None = None,
) -> np.ndarray:
    """Exact minimiser of xi (b^T d - tau)^2 + w |d|^2 over the box [lower, upper].

    Each fin is d_i = clip(kappa b_i, lower_i, upper_i); kappa is the root of the increasing
    piecewise-linear phi(kappa) = kappa w/xi + b^T d(kappa) - tau, found between breakpoints.
    ``w`` defaults to 1 - xi. With w = 0 (xi = 1 unregularised) this is the minimum-norm
    minimiser: the smallest |kappa| that reaches tau, or the box corner if tau is out of reach.
    ValueError names an xi outside [0, 1], a negative w, or a non-finite or inconsistent input.
    """
    xi = check_xi(xi)
    check_finite("tau_qd", tau_qd)
    b, lo, hi = _check_box(b, lower, upper)
    w = 1.0 - xi if w is None else float(w)
    if not (math.isfinite(w) and w >= 0.0):
        raise ValueError(f"effort weight w must be finite and >= 0, got {w!r}")
    zero = np.clip(np.zeros_like(b), lo, hi)
    if xi <= 0.0:
        return zero
    slope0 = w / xi
    free = (hi > lo) & (b != 0.0)
    if not np.any(free):
        return zero
    fixed_torque = float(np.dot(b[~free], zero[~free]))
    bf, lf, hf = b[free], lo[free], hi[free]
    bp = np.concatenate([lf / bf, hf / bf])
    bp.sort()

    def phi(k: float) -> float:
        return k * slope0 + float(np.dot(bf, np.clip(k * bf, lf, hf))) + fixed_torque - tau_qd

    vals = np.array([phi(k) for k in bp])
    if vals[0] >= 0.0:
        # left of every breakpoint all free fins are clipped; phi has slope w/xi there
        kappa = bp[0] - vals[0] / slope0 if slope0 > 0.0 else -math.inf
    elif vals[-1] <= 0.0:
        kappa = bp[-1] - vals[-1] / slope0 if slope0 > 0.0 else math.inf
    else:
        j = int(np.searchsorted(vals, 0.0))  # vals[j-1] < 0 <= vals[j]
        k0, k1, f0, f1 = bp[j - 1], bp[j], vals[j - 1], vals[j]
        kappa = k0 - f0 * (k1 - k0) / (f1 - f0)
    if math.isinf(kappa):
        out = zero.copy()
        out[free] = np.where(kappa * bf > 0, hf, lf)
        return out
    return np.clip(kappa * b, lo, hi)


def _check_box(b, lower, upper) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """b, lower and upper as finite float vectors of one length with lower <= upper, else ValueError."""
    b = np.asarray(b, dtype=float)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    for name, value in (("b", b), ("lower", lo), ("upper", hi)):
        check_finite(name, value)
    if not (b.ndim == 1 and lo.shape == b.shape and hi.shape == b.shape):
        raise ValueError(
            f"b, lower and upper must be vectors of one length, got {b.shape}, {lo.shape}, {hi.shape}"
        )
    if np.any(lo > hi):
        raise ValueError(f"lower must not exceed upper, got lower={lo!r}, upper={hi!r}")
    return b, lo, hi


class _BoxAllocator:
    """What both fin allocators share: the fin box, stuck fins as equal bounds, the effort floor, the
    QP's matrix P = 2 (xi u^4 G + w I) (G per allocator, in solver units) and one PIQP DenseSolver
    set up once. Each allocator solves the interior in closed form; ``_prepare_interior`` readies
    that after the bounds change."""

    def _init_box(self, fin_max: float, reg: float) -> None:
        if not (math.isfinite(fin_max) and fin_max > 0.0):
            raise ValueError(f"fin_max must be positive and finite (rad), got {fin_max!r}")
        if not (math.isfinite(reg) and reg > 0.0):
            raise ValueError(f"reg must be positive, got {reg!r}")
        self.fin_max = fin_max
        self.reg = float(reg)
        self._P = np.zeros((N_FINS, N_FINS), order="F")
        self._c = np.zeros(N_FINS)
        self._lower = np.full(N_FINS, -fin_max)
        self._upper = np.full(N_FINS, fin_max)
        self._stuck: dict[int, float] = {}
        self.last_piqp_status = None
        self.n_fallbacks = 0

    def _setup_solver(self) -> None:
        self._fill_matrix(1.0)
        self._solver = piqp.DenseSolver()
        self._solver.settings.verbose = False
        # Shapes are validated before setup: a solve after a failed setup segfaults (docs/allocation.md).
        if not (
            self._P.shape == (N_FINS, N_FINS) and self._P.flags.f_contiguous and self._c.shape == (N_FINS,)
        ):
            raise RuntimeError("allocation QP matrices have the wrong shape or layout")
        lo, hi = self._solver_bounds()
        self._solver.setup(P=self._P, c=self._c, x_l=lo, x_u=hi)

    def _solver_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The box in the solver's units."""
        return self._lower, self._upper

    def _set_bounds(self, stuck: dict[int, float]) -> None:
        self._lower[:] = -self.fin_max
        self._upper[:] = self.fin_max
        for k, a in stuck.items():
            self._lower[k - 1] = a
            self._upper[k - 1] = a
        self._stuck = dict(stuck)

    def _curvature(self, u: float) -> float:
        """2 xi u^4, G's factor in P = 2 (xi u^4 G + w I)."""
        return 2.0 * self.xi * u**4

    def _fill_matrix(self, u: float) -> None:
        """P = 2 (xi u^4 G + w I)."""
        self._P[:] = self._curvature(u) * self._G
        self._P.flat[:: N_FINS + 1] += 2.0 * self.weight_effort

    def _solve_piqp(self, u: float) -> np.ndarray | None:
        """PIQP's solution in solver units (c filled), or None if it fails (status not PIQP_SOLVED,
        or a non-finite point)."""
        self._fill_matrix(u)
        self._solver.update(P=self._P, c=self._c)
        self.last_piqp_status = self._solver.solve()
        x = self._solver.result.x
        if self.last_piqp_status == piqp.PIQP_SOLVED and np.isfinite(x).all():
            return np.array(x)  # a new array: result.x is a view the next solve overwrites
        self.n_fallbacks += 1
        return None

    # configuration -------------------------------------------------------------------------
    @property
    def weight_effort(self) -> float:
        """Effective effort weight w = max(1 - xi, reg)."""
        return max(1.0 - self.xi, self.reg)

    @property
    def stuck_fins(self) -> dict[int, float]:
        """Stuck fins {fin number 1..4: angle rad} (a copy)."""
        return dict(self._stuck)

    @property
    def lower(self) -> np.ndarray:
        return self._lower.copy()

    @property
    def upper(self) -> np.ndarray:
        return self._upper.copy()

    def set_stuck_fins(self, stuck_fins: Mapping[int, float] | None) -> None:
        """Replace the set of stuck fins (None or {} frees them all)."""
        self._set_bounds(check_stuck_fins(stuck_fins, self.fin_max))
        self._prepare_interior()
        lo, hi = self._solver_bounds()
        self._solver.update(x_l=lo, x_u=hi)


class FinAllocator(_BoxAllocator):
    """Eq. (39): in closed form where no bound binds, else by a PIQP DenseSolver set up once and
    updated every step.

    Parameters
    ----------
    params : VehicleParams
        Supplies M_uud (kg/rad) and the default fin limit.
    xi : float
        Weight of the torque error, in [0, 1] (Section 4.1: 0.5).
    stuck_fins : dict {fin number 1..4: angle rad}, optional
        Fins held at a fixed angle (Table 2).
    fin_max : float, optional
        Symmetric fin limit, rad; defaults to ``params.fin_max`` (30 deg).
    reg : float
        Floor on the effort weight, so that xi = 1 returns the minimum-norm solution.
    units : "rad" or "deg"
        Unit of delta inside the cost J. "rad" is right (M_uud is per radian); "deg" reproduces
        the unit slip in which the effort term dominates (an experiment, docs/errata_control.md).
        Inputs and outputs are radians either way.
    """

    def __init__(
        self,
        params: VehicleParams = VehicleParams(),
        xi: float = 0.5,
        stuck_fins: Mapping[int, float] | None = None,
        fin_max: float | None = None,
        reg: float = 1e-3,
        units: str = "rad",
    ):
        if units not in ("rad", "deg"):
            raise ValueError(f"units must be 'rad' or 'deg', got {units!r}")
        self.units = units
        self._scale = 1.0 if units == "rad" else math.pi / 180.0  # rad per solver unit
        self.params = params
        self._init_box(params.fin_max if fin_max is None else float(fin_max), reg)
        self._M = np.array(params.M_uud, dtype=float)
        if self._M.shape != (N_FINS,) or not np.all(np.isfinite(self._M)):
            raise ValueError(f"params.M_uud must be 4 finite numbers, got {params.M_uud!r}")
        self._Ms = self._M * self._scale  # torque row per solver unit
        self._G = np.outer(self._Ms, self._Ms)  # b b^T per unit u^4
        self._ylo = self._lower / self._scale  # bounds in solver units
        self._yhi = self._upper / self._scale
        self.set_xi(xi)
        self._set_bounds(check_stuck_fins(stuck_fins, self.fin_max))
        self._prepare_interior()
        self._fill_linear(1.0, 0.0)
        self._setup_solver()

    def set_xi(self, xi: float) -> None:
        """Change the weight xi of eq. (39); ValueError if outside [0, 1]."""
        self.xi = check_xi(xi)

    def _solver_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self._ylo, self._yhi

    def _set_bounds(self, stuck: dict[int, float]) -> None:
        super()._set_bounds(stuck)
        self._ylo[:] = self._lower / self._scale
        self._yhi[:] = self._upper / self._scale

    # solving -------------------------------------------------------------------------------
    def _fill_linear(self, tau_qd: float, u: float) -> None:
        """c = -2 xi tau_qd b in solver units, b = u^2 M_uud (P: :meth:`_fill_matrix`, G = b b^T / u^4)."""
        self._c[:] = (-2.0 * self.xi * tau_qd * u * u) * self._Ms

    def b(self, u: float) -> np.ndarray:
        """Torque row b = u^2 M_uud (N m/rad) at surge speed u."""
        return (u * u) * self._M

    def _prepare_interior(self) -> None:
        """The free fins' row of M_uud and the stuck fins' angles for :meth:`_interior` (after the
        bounds change)."""
        free = self._upper > self._lower
        self._M_free = np.where(free, self._M, 0.0)
        self._M_free_norm2 = float(self._M_free @ self._M_free)
        self._M_free_largest = float(np.abs(self._M_free).max())
        self._held = np.where(free, 0.0, self._lower)  # the stuck angles, 0 on the free fins
        self._held_moment = float(self._M @ self._held)  # per unit u^2, N m s^2/m^2

    def _interior(self, tau_qd: float, u: float) -> np.ndarray | None:
        """Eq. (39)'s minimiser (rad) if no free fin's bound binds, else None.

        With the stuck fins s held, the free fins' stationary point is d_f = kappa b_f with
        kappa = xi (tau_qd - b_s d_s) / (w' + xi |b_f|^2), b = u^2 M_uud and w' the effort weight
        per rad^2 (w, or w (180/pi)^2 with units="deg"). Inside the box it meets the KKT
        conditions with zero multipliers, so by convexity it is the minimiser: PIQP is needed only
        where a bound binds (docs/allocation.md). The stuck fins come out exactly at their angles.
        """
        u2 = u * u
        w_rad = self.weight_effort / (self._scale * self._scale)
        denominator = w_rad + self.xi * u2 * u2 * self._M_free_norm2
        kappa = self.xi * (tau_qd - u2 * self._held_moment) / denominator
        gain = kappa * u2  # d_f = gain M_f
        # Every free fin has the bounds +-fin_max, so the largest |M_i| decides the box. An
        # overflowing u^4 (|u| > 1e77 m/s) would give kappa = 0: not an interior point.
        if not (math.isfinite(denominator) and abs(gain) * self._M_free_largest <= self.fin_max):
            return None
        return self._held + gain * self._M_free

    def allocate(self, tau_qd: float, u: float) -> tuple[np.ndarray, AllocStatus]:
        """Fin angles (4,) rad for the desired pitch moment tau_qd (N m) at surge speed u (m/s)."""
        if not (math.isfinite(tau_qd) and math.isfinite(u)):
            raise ValueError(f"tau_qd and u must be finite, got tau_qd={tau_qd!r}, u={u!r}")
        self.last_piqp_status = None  # None: the closed form, PIQP not called
        fins = self._interior(tau_qd, u)
        if fins is not None:
            return fins, AllocStatus.SOLVED
        self._fill_linear(tau_qd, u)
        y = self._solve_piqp(u)
        if y is None:
            return self.allocate_exact(tau_qd, u), AllocStatus.FALLBACK
        # clipped to the box so that the bounds and stuck fins (lower = upper) are exact
        return np.clip(y * self._scale, self._lower, self._upper), AllocStatus.SOLVED

    def allocate_exact(self, tau_qd: float, u: float, regularised: bool = True) -> np.ndarray:
        """The exact one-axis solution of the same problem (:func:`exact_allocation`).

        ``regularised=False`` uses w = 1 - xi exactly (at xi = 1: the true minimum-norm minimiser).
        """
        w = self.weight_effort if regularised else 1.0 - self.xi
        sc = self._scale
        y = exact_allocation(self.b(u) * sc, tau_qd, self.xi, self._ylo, self._yhi, w=w)
        return np.clip(y * sc, self._lower, self._upper)

    def allocate_slsqp(
        self, tau_qd: float, u: float, x0: np.ndarray | None = None, ftol: float = 1e-14
    ) -> np.ndarray:
        """Reference for the paper's SQP: scipy SLSQP on the printed cost J of eq. (39).

        Only the free fins are optimisation variables; stuck fins are fixed. ``ftol`` is tight
        by default so that the objective matches PIQP's to 1e-6 (scipy's default is 1e-6).
        """
        sc = self._scale
        b = self.b(u) * sc
        xi = self.xi
        free = self._upper > self._lower
        out = self._lower.copy()
        if not np.any(free):
            return out
        bf = b[free]
        t_fixed = float(b[~free] @ (out[~free] / sc))
        bounds = list(zip(self._ylo[free], self._yhi[free]))

        def fun(d):
            e = float(bf @ d) + t_fixed - tau_qd
            return xi * e * e + (1.0 - xi) * float(d @ d), 2.0 * xi * e * bf + 2.0 * (1.0 - xi) * d

        start = np.zeros(int(free.sum())) if x0 is None else np.asarray(x0, dtype=float)[free] / sc
        res = optimize.minimize(
            fun, start, jac=True, method="SLSQP", bounds=bounds, options={"ftol": ftol, "maxiter": 200}
        )
        out[free] = np.clip(res.x * sc, self._lower[free], self._upper[free])
        return out

    def cost(self, delta: np.ndarray, tau_qd: float, u: float) -> float:
        """The printed cost J of eq. (39) at delta (rad), with delta in ``units`` inside J."""
        sc = self._scale
        return paper_cost(np.asarray(delta, dtype=float) / sc, self.b(u) * sc, tau_qd, self.xi)


# ----------------------------------------------------------------------------------------------
# Beyond the paper: three-axis (roll, pitch, yaw) allocation for the 6-DOF plant.


def fin_moment_matrix(geometry: FinGeometry = FinGeometry()) -> np.ndarray:
    """(K, M, N) moments per unit u^2 delta_i of each fin, shape (3, 4), N m s^2/(m^2 rad).

    Not in the paper (its eq. (4) keeps only the M row). Fin i's normal force
    k_lift sigma_i t_i acts at r_i = (x_hinge, r_cp e_r,i); the moment is r_i x F_i, so
    K_i = -r_cp k sigma_i, M_i = x_hinge k sigma_i cos(phi_i), N_i = x_hinge k sigma_i sin(phi_i)
    (docs/vehicle.md, X-fin table). The M row equals Table 1's M_uud to its four printed digits.
    """
    k = float(geometry.k_lift)
    if not (math.isfinite(k) and k > 0.0):
        raise ValueError(f"FinGeometry.k_lift must be positive and finite, got {geometry.k_lift!r}")
    B = np.zeros((3, N_FINS))
    for i in range(N_FINS):
        force = k * geometry.tangent(i)
        arm = np.array([geometry.x_hinge, 0.0, 0.0]) + geometry.r_cp * geometry.radial(i)
        B[:, i] = np.cross(arm, force)
    if not np.all(np.isfinite(B)):
        raise ValueError(f"fin geometry gives a non-finite moment matrix: {geometry!r}")
    return B


def check_axis_weights(weights) -> tuple[float, float, float]:
    """Per-axis weights (w_K, w_M, w_N) as floats, or ValueError naming them."""
    try:
        w = tuple(float(v) for v in weights)
    except (TypeError, ValueError):
        raise ValueError(f"axis weights must be 3 numbers (w_K, w_M, w_N), got {weights!r}") from None
    if len(w) != 3 or not all(math.isfinite(v) and v >= 0.0 for v in w):
        raise ValueError(f"axis weights must be 3 finite numbers >= 0 (w_K, w_M, w_N), got {weights!r}")
    return w


# Default priorities (w_K, w_M, w_N), dimensionless, on moment errors in N m (not in the paper).
# The columns of B split into three orthogonal fin modes (docs/vehicle.md) of norms |b_M| = |b_N| =
# 4.35 and |b_K| = 0.83 N m/rad at u = 1 m/s. Unsaturated, axis a receives the fraction
# xi w_a^2 |b_a|^2 u^4 / (xi w_a^2 |b_a|^2 u^4 + 1 - xi) of its demand: 98 % yaw, 95 % pitch,
# 73 % roll at u = 1, xi = 0.5 (the laws' integrators trim the rest). When fins saturate or
# stick, one fin combination serves two axes and the larger w_a |b_a| wins: yaw 8.7, pitch 4.35,
# roll 1.66. Yaw first: heading has no restoring moment, so unmet yaw demand integrates into a
# heading error that also spoils the vertical plane the paper's controller assumes (measured on
# the 6-DOF plant with demand limiting: case 8 holds 6.5 mm AVE with w_N = 2, 0.65 m with
# w_N = 1, and the nominal start's yaw excursion halves). Pitch second: the paper's task, with
# w_M = 1 keeping eq. (39)'s balance against effort. Roll last: the CG 0.0196 m below the CB
# restores roll with W z_g = 5.9 N m/rad, so unmet roll demand leaves only a bounded roll;
# w_K = 2 lets the weak roll column (arm r_cp = 0.086 m against 0.638 m) still deliver most of
# an unsaturated demand.
DEFAULT_AXIS_WEIGHTS = (2.0, 1.0, 2.0)


class ThreeAxisFinAllocator(_BoxAllocator):
    """Weighted roll-pitch-yaw fin allocation, a 6-DOF extension of eq. (39) (not in the paper).

    Solves  min_delta  xi |W (u^2 B delta - tau_d)|^2 + w |delta|^2,  |delta_i| <= fin_max,
    with B = :func:`fin_moment_matrix` (3 x 4, rows K, M, N), W = diag(w_K, w_M, w_N) and
    w = max(1 - xi, reg), as the box QP  P = 2 (xi u^4 B^T W^2 B + w I),
    c = -2 xi u^2 B^T W^2 tau_d: in closed form where no bound binds (:meth:`_interior`),
    else on a PIQP DenseSolver set up once and updated every step.
    With W = diag(0, 1, 0) and Table 1's M row this is exactly :class:`FinAllocator`.

    Stuck fins are equal bounds; the status is checked every solve and a failed or non-finite
    solve falls back to :meth:`allocate_unconstrained` clipped to the box (never NaN). The result
    is copied out of solver memory, clipped to the box, and stuck fins are set exactly.

    Parameters
    ----------
    geometry : FinGeometry
        Gives B (k_lift, x_hinge, r_cp, phi, sigma).
    xi : float
        Weight of the moment error, in [0, 1].
    weights : (w_K, w_M, w_N)
        Per-axis priority weights, >= 0 (:data:`DEFAULT_AXIS_WEIGHTS`).
    stuck_fins : {fin number 1..4: angle rad}, optional
    fin_max : float, optional
        Symmetric fin limit, rad; defaults to ``VehicleParams().fin_max``.
    reg : float
        Floor on the effort weight (as in :class:`FinAllocator`).
    B : array (3, 4), optional
        Replaces the geometry's matrix (tests: Table 1's M row).
    demand_limit : float, optional
        If given, each demand is first clipped to ``demand_limit`` times its attainable range
        about the stuck fins' moment, u^2 (B_s delta_s +- fin_max sum_free |B_a,i|). Without it a
        wound-up demand far beyond reach (the paper's pitch law integrates unmet moment through
        its observer) outweighs every priority weight. None (default): the plain QP above.
    """

    def __init__(
        self,
        geometry: FinGeometry = FinGeometry(),
        xi: float = 0.5,
        weights=DEFAULT_AXIS_WEIGHTS,
        stuck_fins: Mapping[int, float] | None = None,
        fin_max: float | None = None,
        reg: float = 1e-3,
        B: np.ndarray | None = None,
        demand_limit: float | None = None,
    ):
        if demand_limit is not None and not (math.isfinite(demand_limit) and demand_limit > 0.0):
            raise ValueError(f"demand_limit must be None or positive and finite, got {demand_limit!r}")
        self.demand_limit = None if demand_limit is None else float(demand_limit)
        self._init_box(VehicleParams().fin_max if fin_max is None else float(fin_max), reg)
        Bm = fin_moment_matrix(geometry) if B is None else np.array(B, dtype=float)
        if Bm.shape != (3, N_FINS) or not np.all(np.isfinite(Bm)):
            raise ValueError(f"B must be a finite (3, 4) matrix, got shape {Bm.shape}: {B!r}")
        self.geometry = geometry
        self.B = Bm
        self.B.flags.writeable = False
        self.xi = check_xi(xi)
        self._set_weights(check_axis_weights(weights))
        self._set_bounds(check_stuck_fins(stuck_fins, self.fin_max))
        self._prepare_interior()
        self._fill_linear(np.array([0.0, 1.0, 0.0]), 1.0)
        self._setup_solver()

    # configuration -------------------------------------------------------------------------
    @property
    def weights(self) -> tuple[float, float, float]:
        return self._weights

    def _set_weights(self, w: tuple[float, float, float]) -> None:
        self._weights = w
        W2 = np.diag([v * v for v in w])
        self._BtW2 = self.B.T @ W2  # (4, 3)
        self._G = self._BtW2 @ self.B  # B^T W^2 B, (4, 4)

    def _set_bounds(self, stuck: dict[int, float]) -> None:
        super()._set_bounds(stuck)
        # attainable moments per unit u^2: centre (stuck fins) and half-width (free fins)
        free = self._upper > self._lower
        self._reach_centre = self.B[:, ~free] @ self._lower[~free]
        self._reach_half = np.abs(self.B[:, free]).sum(axis=1) * self.fin_max

    def limit_demand(self, tau_d, u: float) -> np.ndarray:
        """tau_d clipped per axis to ``demand_limit`` times the attainable range at u (unchanged if None)."""
        tau = np.array(tau_d, dtype=float)
        c = self.demand_limit
        if c is None:
            return tau
        u2 = u * u
        lower = u2 * (self._reach_centre - c * self._reach_half)
        upper = u2 * (self._reach_centre + c * self._reach_half)
        return np.clip(tau, lower, upper)

    # solving -------------------------------------------------------------------------------
    def _fill_linear(self, tau_d: np.ndarray, u: float) -> None:
        """c = -2 xi u^2 B^T W^2 tau_d (P: :meth:`_fill_matrix` with G = B^T W^2 B)."""
        self._c[:] = (-2.0 * self.xi * u * u) * (self._BtW2 @ tau_d)

    def _prepare_interior(self) -> None:
        """Factor the free fins' block of G for :meth:`_interior` (after the bounds change)."""
        lo, hi = self._solver_bounds()
        free = self._upper > self._lower
        self._y_stuck = np.where(free, 0.0, lo)
        self._G_stuck = np.where(free, self._G @ self._y_stuck, 0.0)  # G_fs y_s on the free rows
        # G with the stuck rows and columns zeroed: V diag(1 / (xi u^4 lam + w)) V^T is then block
        # diagonal, (xi u^4 G_ff + w I)^-1 on the free fins; V^T's stuck columns are zeroed so that
        # the stuck entries of c drop out.
        self._lam, V = np.linalg.eigh(self._G * np.outer(free, free))
        self._V, self._Vt_free = V, np.ascontiguousarray(V.T * free)
        # The box of the free fins; the stuck fins are set, not checked.
        self._box_lower, self._box_upper = np.where(free, lo, -np.inf), np.where(free, hi, np.inf)

    def _stationary(self, u: float) -> np.ndarray:
        """The QP's stationary point over the free fins, stuck fins held (solver units; c filled).

        It solves 2 (xi u^4 G_ff + w I) y_f = -(c_f + 2 xi u^4 G_fs y_s), here through the
        eigenvectors of G_ff (:meth:`_prepare_interior`). Not clipped to the box.
        """
        k = self._curvature(u)
        modes = (self._Vt_free @ (self._c + k * self._G_stuck)) / (k * self._lam + 2.0 * self.weight_effort)
        return self._y_stuck - self._V @ modes

    def _interior(self, u: float) -> np.ndarray | None:
        """The QP's solution (solver units) if no free fin's bound binds, else None; c filled.

        Inside the box the stationary point meets the KKT conditions with zero multipliers, so by
        convexity it is the minimiser: PIQP is needed only where a bound binds (docs/allocation.md).
        """
        y = self._stationary(u)
        if np.all((self._box_lower <= y) & (y <= self._box_upper)):
            return y
        return None

    def _solve(self, u: float) -> np.ndarray | None:
        """The QP's solution in solver units (c filled): closed form if interior, else PIQP's; None
        if PIQP fails (status not PIQP_SOLVED, or a non-finite point). Not clipped to the box."""
        y = self._interior(u)
        self.last_piqp_status = None  # None: the closed form, PIQP not called
        return y if y is not None else self._solve_piqp(u)

    def allocate(self, tau_d, u: float) -> tuple[np.ndarray, AllocStatus]:
        """Fin angles (4,) rad for the desired moments tau_d = (K_d, M_d, N_d) (N m) at surge u (m/s)."""
        tau = np.array(tau_d, dtype=float)
        if tau.shape != (3,) or not (np.all(np.isfinite(tau)) and math.isfinite(u)):
            raise ValueError(f"tau_d must be 3 finite numbers and u finite, got tau_d={tau_d!r}, u={u!r}")
        tau = self.limit_demand(tau, u)
        self._fill_linear(tau, u)
        y = self._solve(u)
        if y is None:
            fins = np.clip(self.allocate_unconstrained(tau, u), self._lower, self._upper)
            return fins, AllocStatus.FALLBACK
        return np.clip(y, self._lower, self._upper), AllocStatus.SOLVED  # box and stuck fins exact

    def allocate_unconstrained(self, tau_d, u: float) -> np.ndarray:
        """Closed-form minimiser without the box (regularised least squares); stuck fins held.

        Free fins f: (xi u^4 B_f^T W^2 B_f + w I) d_f = xi u^2 B_f^T W^2 (tau_d - u^2 B_s d_s), the
        stationary point of :meth:`_interior` (tau_d as given: no demand limit). A subclass's
        linear term counts too: TrimCentredAllocator adds w delta_trim on the right.
        """
        tau = np.asarray(tau_d, dtype=float).reshape(3)
        self._fill_linear(tau, u)
        fins = self._stationary(u)
        stuck = self._upper == self._lower
        fins[stuck] = self._lower[stuck]  # exactly, not to rounding
        return fins
