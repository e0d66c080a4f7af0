"""Steady states (trims) of the 6-DOF vehicle with stuck fins: what it can hold, and how.

A trim is a state in which the vehicle flies a straight (or steadily curving) vertical-plane path
at a constant speed U with a constant attitude: the body velocities (u, v, w, p, q, r) are
constant, so the accelerations of MuJoCo's free joint are those of the path, zero on a straight
one. The six equations are the ones the MuJoCo 6-DOF plant integrates, evaluated the same way:
MuJoCo's rigid body (gravity W, Coriolis and centripetal terms, the fins' coupling) through
mj_forward, and the loads of :func:`xauv_mj.vehicle.hydrodynamics.generalized_forces` (damping,
lift, buoyancy B, fin forces, the propeller's roll torque, the exact added mass), evaluated by the
plant's own kernel (:class:`xauv_mj.vehicle.hydro_kernels.FreeKernel`, held equal to that readable
form; ``TrimModel(readable=True)`` runs the readable one). The residual is
the unbalanced wrench (M + J^T M_A J)(qacc - qacc_path) on the free joint, in newtons and newton
metres: it is zero exactly when the plant would stay on the path.

Two branches (:data:`BRANCHES`): upright, roll within ROLL_LIMIT of level, and inverted, within it
of pi (rolled over: the body-frame loads do not depend on roll, only gravity and buoyancy rotate).
Where a fin is stuck at a positive angle the upright branch can run out of fin and the inverted one
not (fin 1 at +30 deg: upright needs 55 deg of fin 3, inverted keeps 12.9 deg of margin), and the
reverse for negative angles. ``solve(branch=...)`` solves one, or "best" both, keeping the one with
more margin. Inverted, the CG is above the CB: roll diverges at sqrt(W z_g / J_x) = 4.9 rad/s
open-loop, so only a roll hold keeps the vehicle there (:mod:`xauv_mj.control.six_dof.inverted_flight`).

Unknowns: roll phi (the hydrostatic stiffness W z_g absorbs a roll moment), pitch theta (with the
path it sets the angle of attack alpha), the heading offset psi from the path (with the path it
sets the sideslip beta: a crab), the free fins and the thrust. Among the trims the solver keeps
the one with the most fin margin, min max_i |delta_i| over the free fins (a small effort term
breaks ties): the busiest fin saturates first when the controller adds its tracking and
disturbance demands, and a saturated fin loses an axis; the minimum of sum delta^2 can leave one
fin near its limit to spare the others. If no trim exists within the limits the solver relaxes
the fin limit, then the equations themselves, and reports which constraint binds and by how much
(:class:`Infeasible`). Every trim returned has been re-evaluated and meets
the equations to :data:`RESIDUAL_TOL`; a solve that does not converge raises
:class:`TrimNotConverged`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import mujoco
import numpy as np
from scipy import optimize

from xauv_mj.errors import N_FINS, check_finite, check_positive, check_stuck_fins
from xauv_mj.vehicle import frames
from xauv_mj.vehicle.hydro_kernels import FreeKernel
from xauv_mj.vehicle.hydrodynamics import (
    added_mass_matrix,
    fin_wrench_matrix,
    generalized_forces,
    hull_jacobian,
)
from xauv_mj.vehicle.params import FinGeometry, LateralParams, VehicleParams
from xauv_mj.vehicle.physics import FIN_NAMES, AUVPhysics, load_physics

_DEG = math.pi / 180.0
# rad: each branch's roll stays within this of its attitude (level, or rolled over). The loads are
# body-frame and do not depend on roll (only gravity and buoyancy rotate with it), so the bound is
# not a validity limit of the model: it keeps the two branches apart and the fin roles distinct.
ROLL_LIMIT = 60.0 * _DEG
# The two families of trims: the roll each one is centred on. Rolled over, the pitch pattern the
# positive buoyancy needs flips its sign in the body frame, so a fin stuck trailing-edge positive
# becomes the trim's own sign (docs/six_dof.md); the CG is then above the CB and roll is
# hydrostatically unstable (the roll hold must hold it).
BRANCHES = {"upright": 0.0, "inverted": math.pi}
PITCH_LIMIT = 30.0 * _DEG  # rad
HEADING_LIMIT = 30.0 * _DEG  # rad, crab angle off the path
RESIDUAL_TOL = 1e-6  # N or N m: a verified trim's largest unbalanced force or moment
_RELAXED_FIN = 90.0 * _DEG  # rad: how far the relaxed problem lets the fin limit go
EQUATIONS = (
    "surge force X",
    "sway force Y",
    "heave force Z",
    "roll moment K",
    "pitch moment M",
    "yaw moment N",
)
_DEPTH = 10.0  # m; no load depends on depth


class TrimNotConverged(RuntimeError):
    """The trim optimisation stopped without meeting its own tolerances."""


@dataclasses.dataclass(frozen=True)
class Trim:
    """A verified steady state: attitude, flow angles, fins and thrust (rad, N)."""

    speed: float  # m/s, along the path
    path_rate: float  # rad/s, the path's pitch rate (0: straight)
    stuck: tuple[tuple[int, float], ...]  # (fin number, rad)
    roll: float  # rad
    pitch: float  # rad, nose-up
    heading: float  # rad, offset from the path heading (the crab angle)
    alpha: float  # rad, angle of attack atan(w / u)
    beta: float  # rad, sideslip asin(v / U)
    fins: tuple[float, float, float, float]  # rad, fins 1..4 (stuck ones at their angles)
    thrust: float  # N
    fin_margin: float  # rad, fin_max - max |free fin| (fin_max with no free fin)
    thrust_margin: float  # N, thrust_max - |thrust|
    residual: tuple[float, ...]  # the six unbalanced N / N m of :data:`EQUATIONS`
    feasible: bool = True
    path_angle: float = 0.0  # rad, the path's descent angle (0: level)
    branch: str = "upright"  # a key of BRANCHES

    def summary(self) -> str:
        """One line in degrees and newtons."""
        fins = ", ".join(f"{math.degrees(d):+.2f}" for d in self.fins)
        return (
            f"{self.branch} trim at U = {self.speed:g} m/s: roll {math.degrees(self.roll):+.2f} deg, pitch "
            f"{math.degrees(self.pitch):+.2f} deg, heading {math.degrees(self.heading):+.2f} deg, "
            f"alpha {math.degrees(self.alpha):+.2f} deg, sideslip {math.degrees(self.beta):+.2f} deg, "
            f"fins [{fins}] deg, thrust {self.thrust:.3f} N, fin margin "
            f"{math.degrees(self.fin_margin):.2f} deg, largest residual {max(map(abs, self.residual)):.1e}"
        )


@dataclasses.dataclass(frozen=True)
class Infeasible:
    """No trim within the limits: the constraint that binds and how far beyond it the best one is."""

    speed: float
    path_rate: float
    stuck: tuple[tuple[int, float], ...]
    binding: str  # "fin limit", "thrust limit", "roll limit", ..., or an equation of EQUATIONS
    excess: float  # how far off, in the unit below
    unit: str  # "deg", "N" or "N m"
    detail: str
    feasible: bool = False
    branch: str = "upright"  # a key of BRANCHES

    def summary(self) -> str:
        """One line naming the binding constraint."""
        return f"no {self.branch} trim at U = {self.speed:g} m/s: {self.binding} binds, {self.detail}"


class TrimModel:
    """The six trim equations of the MuJoCo free plant as a function of attitude, fins and thrust.

    Parameters
    ----------
    params, lateral, fins : the vehicle, as for :func:`xauv_mj.vehicle.physics.load_physics`.
    readable : evaluate the loads with the readable
        :func:`xauv_mj.vehicle.hydrodynamics.generalized_forces` instead of the plant's kernel
        (:class:`xauv_mj.vehicle.hydro_kernels.FreeKernel`, the loads the plant's step applies,
        held equal to the readable form by tests/vehicle/test_hydro_kernels.py). The kernel
        makes a residual several times cheaper, and the trim map's solves spend most of their
        time in residuals (benchmarks/bench_reproduce.py --map; docs/benchmarks.md).
    """

    def __init__(
        self,
        params: VehicleParams = VehicleParams(),
        lateral: LateralParams = LateralParams(),
        fins: FinGeometry = FinGeometry(),
        readable: bool = False,
    ):
        self.params, self.lateral = params, lateral
        # All fins locked: a trimmed fin does not move, whatever holds it (servo or fault).
        self.physics = load_physics(
            "free", params=params, lateral=lateral, fins=fins, ideal_fins=True, scenery=False
        )
        self._model, self._data = self.physics.model.ptr, self.physics.data.ptr
        self._G = fin_wrench_matrix(params, fins)
        self._M_A = added_mass_matrix(params, lateral)
        self._root_dof = int(self._model.joint("root").dofadr[0])
        self._kernel = None if readable else FreeKernel(self._model, params, lateral, fins, disturbance=None)
        if self._kernel is not None:
            self._kernel.bind(self._model, self._data)
            self._kernel.set_locked([True] * N_FINS)

    def _apply_loads(self) -> None:
        """Write the loads of the state in the model's data into qfrc_applied (locked fins)."""
        if self._kernel is not None:
            self._kernel.apply()
            return
        generalized_forces(
            self._model,
            self._data,
            params=self.params,
            lateral=self.lateral,
            G=self._G,
            added_mass=self._M_A,
            disturbance=None,
            locked=[True] * N_FINS,
        )

    def set_state(self, x: np.ndarray, speed: float, path_rate: float, path_angle: float = 0.0) -> np.ndarray:
        """Put the model's plant in trim state x; return the free joint's path acceleration."""
        return set_trim_state(self.physics, x, speed, path_rate, path_angle)

    def residual(self, x, speed: float, path_rate: float = 0.0, path_angle: float = 0.0) -> np.ndarray:
        """The unbalanced (X, Y, Z, K, M, N), N and N m, paper body frame, of trim state x."""
        m, d = self._model, self._data
        expected = self.set_state(np.asarray(x, dtype=float), speed, path_rate, path_angle)
        self._apply_loads()
        mujoco.mj_fwdAcceleration(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        qacc = np.linalg.solve(M, d.qfrc_smooth)  # the locked fins' rows carry their holding torque
        J = hull_jacobian(m, d)
        root = slice(self._root_dof, self._root_dof + 6)
        A = (M + J.T @ frames.flip6_matrix(self._M_A) @ J)[root, root]
        wrench = A @ (qacc[root] - expected)  # world force, body moment (MuJoCo axes)
        R = d.xmat[m.body("hull").id].reshape(3, 3)
        return frames.flip6(np.concatenate([R.T @ wrench[:3], wrench[3:]]))

    def flow_angles(
        self, x, speed: float, path_rate: float = 0.0, path_angle: float = 0.0
    ) -> tuple[float, float]:
        """(alpha, beta), rad, of trim state x: atan(w / u) and asin(v / U) in the body frame."""
        self.set_state(np.asarray(x, dtype=float), speed, path_rate, path_angle)
        nu = self.physics.body_velocity()
        u, v, w = nu[:3]
        return math.atan2(w, u), math.asin(max(-1.0, min(1.0, v / math.sqrt(u * u + v * v + w * w))))


def set_trim_state(
    physics: AUVPhysics, x, speed: float, path_rate: float = 0.0, path_angle: float = 0.0
) -> np.ndarray:
    """Put a free ``physics`` in trim state x = (roll, pitch, heading, delta_1..4, thrust), 10 m deep
    at x = 0, controls set to the fins and thrust, derived quantities computed (mj_forward).

    Returns the path's acceleration of the free joint (MuJoCo axes: world linear, body angular):
    zero on a straight path, the centripetal omega x v on one turning at ``path_rate`` (rad/s).
    ``path_angle`` (rad, positive descending, paper z down) tilts the velocity out of the horizontal:
    the pitch of x is still measured from the horizontal, so the hydrostatics see it.
    """
    if physics.variant != "free":
        raise ValueError(f"a 6-DOF trim needs the free variant, got {physics.variant!r}")
    x = np.asarray(x, dtype=float)
    roll, pitch, heading = x[:3]
    fins, thrust = x[3:7], x[7]
    m, d = physics.model.ptr, physics.data.ptr
    quat = frames.quat_from_paper_euler(roll, pitch, heading)
    root = m.joint("root")
    a, v = int(root.qposadr[0]), int(root.dofadr[0])
    d.qpos[a : a + 3] = frames.paper_to_world_position((0.0, 0.0, _DEPTH))
    d.qpos[a + 3 : a + 7] = quat
    for name, angle in zip(FIN_NAMES, fins):
        d.qpos[m.joint(name).qposadr[0]] = angle
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, quat)
    v_world = np.array(frames.flip((speed * math.cos(path_angle), 0.0, speed * math.sin(path_angle))))
    w_world = np.array(frames.flip((0.0, path_rate, 0.0)))  # the path turns about paper y
    d.qvel[:] = 0.0
    d.qvel[v : v + 6] = np.concatenate([v_world, R.reshape(3, 3).T @ w_world])
    d.ctrl[:] = np.concatenate([[thrust], fins])
    mujoco.mj_forward(m, d)
    return np.concatenate([np.cross(w_world, v_world), np.zeros(3)])


def trim_vector(trim: Trim) -> np.ndarray:
    """(roll, pitch, heading, delta_1..4, thrust) of a trim, the layout of the solver's unknowns."""
    return np.array([trim.roll, trim.pitch, trim.heading, *trim.fins, trim.thrust])


# m/s: far beyond any speed the propeller's full thrust reaches (about 2 m/s, docs/six_dof.md); a
# larger path speed is a mistake that the solver would only turn into overflowing loads.
MAX_SPEED = 10.0


def check_speed(speed) -> float:
    """``speed`` (m/s) as a float if it is a finite number in (0, :data:`MAX_SPEED`]; else
    ValueError naming it."""
    speed = check_positive("speed", speed, "m/s")
    if speed > MAX_SPEED:
        raise ValueError(f"speed must be at most {MAX_SPEED:g} m/s, got {speed!r} m/s")
    return speed


class _Equations:
    """The six trim equations of one solve as SLSQP's equality constraint, scaled to O(1): their
    value at (x, s) and its forward-difference Jacobian over the unknowns that can move.

    scipy differences every column of (x, s) and evaluates the value at the point again for each
    Jacobian; the stuck fins' and s's columns are zero (fixed by their bounds; s is not in the
    equations), and the value at the point is the one SLSQP just asked for. That is 7 residuals
    an iteration for a single stuck fin and 6 for a pair, against 11 (docs/benchmarks.md). The step is scipy's for SLSQP: sqrt(eps) absolute, backwards at an upper bound.
    """

    _STEP = math.sqrt(np.finfo(float).eps)

    def __init__(self, residual, bounds, weight: float):
        self._residual = residual  # x (8,) -> the six unbalanced N / N m
        self._scale = 1.0 / (weight * 0.01)  # N to O(1): 1 % of the weight (N)
        self._lo, self._hi = np.array(bounds, dtype=float).T
        self._moving = np.flatnonzero(self._lo[:8] < self._hi[:8])
        self._x, self._f = None, None

    def value(self, z) -> np.ndarray:
        """The scaled residual of z's x (the last one again without a new evaluation)."""
        x = np.array(z[:8], dtype=float)
        if self._x is None or not np.array_equal(x, self._x):
            self._x, self._f = x, self._scale * self._residual(x)
        return self._f

    def jacobian(self, z) -> np.ndarray:
        """(6, 9) forward differences of :meth:`value` at z (clipped into its bounds, as scipy does)."""
        z = np.clip(np.asarray(z, dtype=float), self._lo, self._hi)
        f0 = self.value(z)
        J = np.zeros((6, z.size))
        for j in self._moving:
            x = z[:8].copy()
            x[j] += self._STEP if z[j] + self._STEP <= self._hi[j] else -self._STEP
            J[:, j] = (self._scale * self._residual(x) - f0) / (x[j] - z[j])
        return J


class TrimSolver:
    """Finds the max-margin trim of a stuck-fin set, or the constraint that rules it out."""

    def __init__(self, model: TrimModel | None = None):
        self.model = TrimModel() if model is None else model
        p = self.model.params
        self.fin_max, self.thrust_max = p.fin_max, p.thrust_max

    def solve(
        self,
        stuck_fins: Mapping[int, float] | None = None,
        speed: float = 1.0,
        path_rate: float = 0.0,
        path_angle: float = 0.0,
        branch: str = "upright",
    ) -> Trim | Infeasible:
        """The trim at ``speed`` (m/s), ``path_rate`` (rad/s, nose-up) and ``path_angle`` (rad,
        descending) with ``stuck_fins`` {fin: rad} on ``branch``: a key of :data:`BRANCHES`, or
        "best", the trim of the two with the most fin margin (where neither has one, the upright
        branch's binding constraint, with the inverted one's in its detail)."""
        stuck = check_stuck_fins(stuck_fins, self.fin_max)
        speed = check_speed(speed)
        check_finite("path_rate (rad/s)", path_rate)
        check_finite("path_angle (rad)", path_angle)
        if branch == "best":
            up, down = (self._solve_branch(stuck, speed, (path_rate, path_angle), b) for b in BRANCHES)
            return best_of(up, down)
        if branch not in BRANCHES:
            raise ValueError(f"branch must be one of {[*BRANCHES, 'best']}, got {branch!r}")
        return self._solve_branch(stuck, speed, (path_rate, path_angle), branch)

    def _solve_branch(self, stuck, speed, path, branch) -> Trim | Infeasible:
        """The max-margin trim of one branch, or its binding constraint."""
        key = tuple(sorted(stuck.items()))
        free = [i for i in range(N_FINS) if (i + 1) not in stuck]
        base = np.zeros(8)
        base[0] = BRANCHES[branch]  # the roll the branch is centred on (its bounds and start)
        for k, a in stuck.items():
            base[2 + k] = a
        x, s, converged = self._min_max_fin(base, free, speed, path)
        if x is None:
            return self._no_balance(base, free, speed, path, key, branch)
        residual = self.model.residual(x, speed, *path)
        if np.max(np.abs(residual)) > RESIDUAL_TOL:
            raise TrimNotConverged(
                f"{branch} trim of {key} at {speed} m/s: the solver stopped with residual {residual.tolist()!r}"
            )
        blocked = self._limit_binding(s, free)
        if blocked is not None and not converged:
            # a balance beyond the fin limit that is not the optimum proves nothing
            raise TrimNotConverged(
                f"{branch} trim of {key} at {speed} m/s: SLSQP did not converge; its balance needs "
                f"{math.degrees(s):.1f} deg of fin, which does not show that no trim exists"
            )
        if blocked is not None:
            binding, excess, unit, detail = blocked
            return Infeasible(speed, path[0], key, binding, excess, unit, detail, branch=branch)
        return self._verified(x, base, free, speed, path, key, branch)

    def _limit_binding(self, s, free) -> tuple[str, float, str, str] | None:
        """The fin limit, if the relaxed optimum's busiest free fin s (rad) exceeds it, else None."""
        if free and s > self.fin_max + 1e-9:
            need = math.degrees(s)
            return "fin limit", need - math.degrees(self.fin_max), "deg", f"a free fin needs {need:.1f} deg"
        return None

    def _bounds(self, base, free, fin_bound: float, thrust_bound: float) -> list[tuple[float, float]]:
        """Bounds of the unknowns: roll within ROLL_LIMIT of the branch's base[0], stuck fins fixed."""
        roll = (base[0] - ROLL_LIMIT, base[0] + ROLL_LIMIT)
        b = [roll, (-PITCH_LIMIT, PITCH_LIMIT), (-HEADING_LIMIT, HEADING_LIMIT)]
        for i in range(N_FINS):
            b.append((-fin_bound, fin_bound) if i in free else (base[3 + i], base[3 + i]))
        b.append((-thrust_bound, thrust_bound))
        return b

    def _min_max_fin(self, base, free, speed, path):
        """SLSQP on (x, s): min s + small effort, six equations, |free fin| <= s.

        Returns (x, s, converged) for the first start that balances the equations, or
        (None, inf, False) if none does.
        """
        idx = [3 + i for i in free]
        # The thrust keeps its limit: MuJoCo clips the actuator to its ctrlrange, so beyond it the
        # equations do not change; a thrust that falls short shows as an unbalanced surge force.
        bounds = self._bounds(base, free, _RELAXED_FIN, self.thrust_max) + [(0.0, _RELAXED_FIN)]
        x0 = base.copy()
        x0[7] = min(-self.model.params.X_uu * speed * speed, self.thrust_max)
        z0 = np.append(x0, _RELAXED_FIN if free else 0.0)
        weights = np.zeros(9)  # the effort term: free fins, roll off the branch's, heading
        weights[[0, 2, *idx]] = 1e-3
        centre = np.zeros(9)
        centre[0] = base[0]

        def objective(z):
            return z[8] + weights @ (z - centre) ** 2

        def gradient(z):
            return 2.0 * weights * (z - centre) + (np.arange(9) == 8)

        equations = _Equations(lambda x: self.model.residual(x, speed, *path), bounds, self.model.params.W)
        constraints = [{"type": "eq", "fun": equations.value, "jac": equations.jacobian}]
        if free:  # s - delta_i >= 0 and s + delta_i >= 0: linear, its Jacobian constant
            ineq = np.zeros((2 * len(idx), 9))
            ineq[:, 8] = 1.0
            ineq[np.arange(len(idx)), idx], ineq[len(idx) + np.arange(len(idx)), idx] = -1.0, 1.0
            constraints.append({"type": "ineq", "fun": lambda z: ineq @ z, "jac": lambda z: ineq})
        for start in self._starts(z0):
            res = optimize.minimize(
                objective,
                start,
                jac=gradient,
                method="SLSQP",
                bounds=bounds,
                constraints=constraints,
                options=dict(
                    maxiter=40, ftol=1e-9
                ),  # 1e-12 gave the same map (every verdict, margins to 1e-3 deg), 10 % slower
            )
            r = np.max(np.abs(self.model.residual(res.x[:8], speed, *path)))
            if r <= RESIDUAL_TOL:
                return res.x[:8], (float(np.max(np.abs(res.x[idx]))) if free else 0.0), bool(res.success)
        return None, math.inf, False

    @staticmethod
    def _starts(z0):
        """Starting points: the branch's attitude, level or rolled over (z0's roll). Over the map's
        202 stuck sets at 1 m/s every upright trim was found from level, and a second start rolled
        20 deg to port never found another; every inverted trim of the map was found from roll pi."""
        yield z0

    def _no_balance(self, base, free, speed, path, key, branch) -> Infeasible:
        """No balance even with the fin limit relaxed: the thrust limit if full thrust falls short in
        surge, else the equation the best state within every limit leaves most unbalanced."""
        bounds = np.array(self._bounds(base, free, self.fin_max, self.thrust_max))
        lo, hi = bounds[:, 0], bounds[:, 1]
        fixed = lo == hi
        x0 = np.clip(base, lo, hi)
        x0[7] = min(-self.model.params.X_uu * speed * speed, self.thrust_max)

        def fun(y):
            x = x0.copy()
            x[~fixed] = y
            return self.model.residual(x, speed, *path)

        res = optimize.least_squares(fun, x0[~fixed], bounds=(lo[~fixed], hi[~fixed]), max_nfev=100)
        r = fun(res.x)
        k = int(np.argmax(np.abs(r)))
        unit = "N" if k < 3 else "N m"
        x = x0.copy()
        x[~fixed] = res.x
        if k == 0 and abs(x[7]) >= self.thrust_max - 1e-6:
            detail = f"full thrust {x[7]:+.2f} N leaves {r[0]:+.3f} N of surge force unbalanced"
            return Infeasible(
                speed, path[0], key, "thrust limit", float(abs(r[0])), "N", detail, branch=branch
            )
        detail = (
            f"the best state within every limit leaves {r[k]:+.3f} {unit} of {EQUATIONS[k]} "
            f"(all residuals {np.round(r, 3).tolist()})"
        )
        return Infeasible(speed, path[0], key, EQUATIONS[k], float(abs(r[k])), unit, detail, branch=branch)

    def _verified(self, x, base, free, speed, path, key, branch) -> Trim:
        """The Trim of x after checking it again: bounds and the six equations; roll in (-pi, pi]."""
        lim = np.array(self._bounds(base, free, self.fin_max, self.thrust_max))
        lim[3:7] = np.array(self._bounds(x, free, self.fin_max, self.thrust_max))[3:7]  # stuck fins: x's
        if np.any(x < lim[:, 0] - 1e-9) or np.any(x > lim[:, 1] + 1e-9):
            raise TrimNotConverged(f"trim of {key} at {speed} m/s left its bounds: {x.tolist()!r}")
        residual = self.model.residual(x, speed, *path)
        if not np.max(np.abs(residual)) <= RESIDUAL_TOL:
            raise TrimNotConverged(f"trim of {key} at {speed} m/s does not verify: {residual.tolist()!r}")
        alpha, beta = self.model.flow_angles(x, speed, *path)
        busiest = max((abs(x[3 + i]) for i in free), default=0.0)
        return Trim(
            speed=speed,
            path_rate=float(path[0]),
            path_angle=float(path[1]),
            stuck=key,
            roll=float(math.remainder(x[0], 2.0 * math.pi)),
            pitch=float(x[1]),
            heading=float(x[2]),
            alpha=alpha,
            beta=beta,
            fins=tuple(float(v) for v in x[3:7]),
            thrust=float(x[7]),
            fin_margin=float(self.fin_max - busiest),
            thrust_margin=float(self.thrust_max - abs(x[7])),
            residual=tuple(float(v) for v in residual),
            branch=branch,
        )


def best_of(upright: Trim | Infeasible, inverted: Trim | Infeasible) -> Trim | Infeasible:
    """The better of two branches' results: the trim with more fin margin; where there is no trim,
    the upright branch's binding constraint, the inverted one's appended to its detail."""
    trims = [r for r in (upright, inverted) if isinstance(r, Trim)]
    if trims:
        return max(trims, key=lambda t: t.fin_margin)
    return dataclasses.replace(
        upright, detail=f"{upright.detail}; inverted: {inverted.binding} binds, {inverted.detail}"
    )


def solve_trim(
    stuck_fins: Mapping[int, float] | None = None,
    speed: float = 1.0,
    path_rate: float = 0.0,
    path_angle: float = 0.0,
) -> Trim | Infeasible:
    """:meth:`TrimSolver.solve` on the default vehicle."""
    return TrimSolver().solve(stuck_fins, speed, path_rate, path_angle)
