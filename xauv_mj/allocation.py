"""Optimal fin allocation of eq. (39): PIQP dense QP, exact one-axis solution, SLSQP reference.

The pitch moment of eq. (4) is linear in the fin angles, tau_q = b^T delta with b = u^2 M_uud
(kg/rad times (m/s)^2 = N m per rad). The cost of (39),

    J = xi (b^T delta - tau_qd)^2 + (1 - xi) delta^T delta,   |delta_i| <= delta_bar,

is therefore the box-constrained QP  min 1/2 delta^T P delta + c^T delta  with
P = 2 (xi b b^T + w I), c = -2 xi tau_qd b and w = 1 - xi. Fin angles are in radians (erratum:
the units of M_uud make degrees wrong by a factor 57 in the torque term).

Choices, each tested in tests/test_allocation.py:
- A stuck fin i is the equal bounds delta_l = delta_u = its stuck angle; the problem keeps its size
  and a new fault is one ``update``.
- At xi = 1 the cost is only positive semidefinite; the effort weight is floored at
  ``reg`` (w = max(1 - xi, reg), reg = 1e-3), which returns the minimum-norm minimiser to within
  reg / |b|^2 relative (5e-5 at u = 1 m/s).
- After every solve the status is checked; anything but PIQP_SOLVED, or a non-finite result,
  falls back to the exact one-axis solution (:func:`exact_allocation`). The result is copied out
  of solver memory, clipped to the box, and stuck fins are set exactly.
"""

from __future__ import annotations

import enum
import math
from typing import Mapping, Optional

import numpy as np
import piqp
from scipy import optimize

from xauv_mj.params import VehicleParams

N_FINS = 4
_SOLVED = piqp.PIQP_SOLVED


class AllocStatus(enum.IntEnum):
    """Outcome of one allocation."""

    SOLVED = 0  # PIQP returned PIQP_SOLVED and a finite point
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


def check_stuck_fins(stuck_fins: Optional[Mapping[int, float]], fin_max: float) -> dict[int, float]:
    """Validated {fin number 1..4: angle (rad)}; ValueError naming a bad index or angle."""
    if stuck_fins is None:
        return {}
    if not isinstance(stuck_fins, Mapping):
        raise ValueError(f"stuck_fins must be a mapping {{fin number 1..4: angle rad}}, got {stuck_fins!r}")
    out: dict[int, float] = {}
    for k, v in stuck_fins.items():
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= int(k) <= N_FINS:
            raise ValueError(f"stuck fin index must be an integer 1..4, got {k!r}")
        try:
            a = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"stuck angle of fin {k} must be a number (rad), got {v!r}") from None
        if not math.isfinite(a) or abs(a) > fin_max + 1e-12:
            raise ValueError(
                f"stuck angle of fin {k} is {v!r} rad, beyond the limit +-{fin_max:.6g} rad"
            )
        out[int(k)] = max(-fin_max, min(fin_max, a))
    return out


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
    w: Optional[float] = None,
) -> np.ndarray:
    """Exact minimiser of xi (b^T d - tau)^2 + w |d|^2 over the box [lower, upper].

    Each fin is d_i = clip(kappa b_i, lower_i, upper_i); kappa is the root of the increasing
    piecewise-linear phi(kappa) = kappa w/xi + b^T d(kappa) - tau, found between breakpoints.
    ``w`` defaults to 1 - xi. With w = 0 (xi = 1 unregularised) this is the minimum-norm
    minimiser: the smallest |kappa| that reaches tau, or the box corner if tau is out of reach.
    """
    b = np.asarray(b, dtype=float)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if w is None:
        w = 1.0 - xi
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


class FinAllocator:
    """Eq. (39) solved by a PIQP DenseSolver that is set up once and updated every step.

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
        stuck_fins: Optional[Mapping[int, float]] = None,
        fin_max: Optional[float] = None,
        reg: float = 1e-3,
        units: str = "rad",
    ):
        if units not in ("rad", "deg"):
            raise ValueError(f"units must be 'rad' or 'deg', got {units!r}")
        self.units = units
        self._scale = 1.0 if units == "rad" else math.pi / 180.0  # rad per solver unit
        self.params = params
        fin_max = params.fin_max if fin_max is None else float(fin_max)
        if not (math.isfinite(fin_max) and fin_max > 0.0):
            raise ValueError(f"fin_max must be positive and finite (rad), got {fin_max!r}")
        if not (math.isfinite(reg) and reg > 0.0):
            raise ValueError(f"reg must be positive, got {reg!r}")
        self.fin_max = fin_max
        self.reg = float(reg)
        self._M = np.array(params.M_uud, dtype=float)
        if self._M.shape != (N_FINS,) or not np.all(np.isfinite(self._M)):
            raise ValueError(f"params.M_uud must be 4 finite numbers, got {params.M_uud!r}")
        self._Ms = self._M * self._scale  # torque row per solver unit
        self._MMt = np.outer(self._Ms, self._Ms)
        self._P = np.zeros((N_FINS, N_FINS), order="F")
        self._c = np.zeros(N_FINS)
        self._lower = np.full(N_FINS, -fin_max)
        self._upper = np.full(N_FINS, fin_max)
        self._ylo = self._lower / self._scale  # bounds in solver units
        self._yhi = self._upper / self._scale
        self.set_xi(xi)
        self._stuck: dict[int, float] = {}
        self._set_bounds(check_stuck_fins(stuck_fins, fin_max))
        self.last_piqp_status = None
        self.n_fallbacks = 0
        self._solver = piqp.DenseSolver()
        self._solver.settings.verbose = False
        self._fill(1.0, 0.0)
        # Shapes are validated before setup: a solve after a failed setup segfaults (allocation.md).
        if not (self._P.shape == (N_FINS, N_FINS) and self._P.flags.f_contiguous and self._c.shape == (N_FINS,)):
            raise RuntimeError("allocation QP matrices have the wrong shape or layout")
        self._solver.setup(P=self._P, c=self._c, x_l=self._ylo, x_u=self._yhi)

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

    def set_xi(self, xi: float) -> None:
        """Change the weight xi of eq. (39); ValueError if outside [0, 1]."""
        self.xi = check_xi(xi)
        self._wI2 = (2.0 * self.weight_effort) * np.eye(N_FINS, order="F")

    def _set_bounds(self, stuck: dict[int, float]) -> None:
        self._lower[:] = -self.fin_max
        self._upper[:] = self.fin_max
        for k, a in stuck.items():
            self._lower[k - 1] = a
            self._upper[k - 1] = a
        np.divide(self._lower, self._scale, out=self._ylo)
        np.divide(self._upper, self._scale, out=self._yhi)
        self._stuck = dict(stuck)

    def set_stuck_fins(self, stuck_fins: Optional[Mapping[int, float]]) -> None:
        """Replace the set of stuck fins (None or {} frees them all)."""
        self._set_bounds(check_stuck_fins(stuck_fins, self.fin_max))
        self._solver.update(x_l=self._ylo, x_u=self._yhi)

    # solving -------------------------------------------------------------------------------
    def _fill(self, tau_qd: float, u: float) -> None:
        u2 = u * u
        xi = self.xi
        np.multiply(self._MMt, 2.0 * xi * u2 * u2, out=self._P)
        np.add(self._P, self._wI2, out=self._P)
        np.multiply(self._Ms, -2.0 * xi * tau_qd * u2, out=self._c)

    def b(self, u: float) -> np.ndarray:
        """Torque row b = u^2 M_uud (N m/rad) at surge speed u."""
        return (u * u) * self._M

    def allocate(self, tau_qd: float, u: float) -> tuple[np.ndarray, AllocStatus]:
        """Fin angles (4,) rad for the desired pitch moment tau_qd (N m) at surge speed u (m/s)."""
        if not (math.isfinite(tau_qd) and math.isfinite(u)):
            raise ValueError(f"tau_qd and u must be finite, got tau_qd={tau_qd!r}, u={u!r}")
        self._fill(tau_qd, u)
        s = self._solver
        s.update(P=self._P, c=self._c)
        status = s.solve()
        self.last_piqp_status = status
        if status == _SOLVED:
            x = np.array(s.result.x)  # copy: result.x is a view the next solve overwrites
            if self._scale != 1.0:
                x *= self._scale
            np.minimum(x, self._upper, out=x)
            np.maximum(x, self._lower, out=x)  # box exact; stuck fins (lower = upper) exact
            if math.isfinite(x[0] + x[1] + x[2] + x[3]):
                return x, AllocStatus.SOLVED
        self.n_fallbacks += 1
        return self.allocate_exact(tau_qd, u), AllocStatus.FALLBACK

    def allocate_exact(self, tau_qd: float, u: float, regularised: bool = True) -> np.ndarray:
        """The exact one-axis solution of the same problem (:func:`exact_allocation`).

        ``regularised=False`` uses w = 1 - xi exactly (at xi = 1: the true minimum-norm minimiser).
        """
        w = self.weight_effort if regularised else 1.0 - self.xi
        sc = self._scale
        y = exact_allocation(self.b(u) * sc, tau_qd, self.xi, self._ylo, self._yhi, w=w)
        return np.clip(y * sc, self._lower, self._upper)

    def allocate_slsqp(
        self, tau_qd: float, u: float, x0: Optional[np.ndarray] = None, ftol: float = 1e-14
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
