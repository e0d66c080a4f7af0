"""Unrolled per-step kernels of :mod:`xauv_mj.vehicle.hydrodynamics`: loads and exact added mass.

The physics step calls a kernel's ``apply()`` four times per 0.02 s control step, so the
equations of :func:`xauv_mj.vehicle.hydrodynamics.generalized_forces` are evaluated here on plain
floats (numpy's per-call cost dominates arrays of six: docs/stepping.md); the reference form
would cost several times the whole closed-loop step (benchmarks/bench_physics.py;
docs/benchmarks.md). Each kernel writes the same qfrc_applied
as the reference form; tests/vehicle/test_hydro_kernels.py checks it to 1e-12 at random states
of both variants. :class:`LeapfrogKernel` is the stepping loop, unrolled beside its readable
form AUVPhysics.reference_step.

The solve is structure-aware. Fins are siblings on one hinge each with their centre of mass on the
hinge axis, so the mass matrix's fin block is diagonal and fins couple to the hull only through
its rotation: eliminating them (Schur complement) leaves a 3x3 (planar) or 6x6 (free) hull system,
which in body axes has a diagonal translational block and is solved in closed form. A locked fin
(ideal or stuck) gets the torque that keeps its acceleration at zero and is left out of the
elimination. Coefficients are in the paper's body frame; frames.P_DIAG is applied inline.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from xauv_mj.vehicle import frames
from xauv_mj.vehicle.currents import CurrentField
from xauv_mj.vehicle.disturbances import Disturbance, no_disturbance
from xauv_mj.vehicle.fin_stall import FinStall
from xauv_mj.vehicle.hydrodynamics import added_mass_matrix, fin_drag_matrix, fin_wrench_matrix
from xauv_mj.vehicle.params import FinGeometry, VehicleParams


def _csr_address(model: mujoco.MjModel, i: int, j: int) -> int:
    """Index of M[i, j] (i >= j) in MuJoCo's sparse lower-triangular d.M."""
    if j > i:
        i, j = j, i
    start = int(model.M_rowadr[i])
    cols = model.M_colind[start : start + int(model.M_rownnz[i])]
    hits = np.flatnonzero(cols == j)
    if hits.size == 0:
        return -1
    return start + int(hits[0])


class _Kernel:
    """What both variants' kernels share: fin coupling, locked fins, disturbance, bound data."""

    def __init__(
        self,
        model: mujoco.MjModel,
        params: VehicleParams,
        fins: FinGeometry,
        disturbance: Disturbance,
        n_hull: int,
    ):
        p = params
        self.fin_dof = [n_hull + i for i in range(4)]
        self.fin_qpos = [int(model.jnt_qposadr[model.joint(f"fin{i + 1}").id]) for i in range(4)]
        self.set_disturbance(disturbance)
        self.set_current(None)
        self.m_u, self.m_w, self.I_q = float(p.m_u), float(p.m_w), float(p.I_q)
        self.hm = float(p.I_q) if p.fq_as_printed else 1.0
        self.G = fin_wrench_matrix(p, fins)
        D = fin_drag_matrix(p, fins)
        # Drag wrench rows X, M, N per unit u|u| h_i (the Y, Z and K rows are zero).
        self._drag_rows = tuple(tuple(float(v) for v in D[row]) for row in (0, 4, 5))
        self.set_stall(None)
        self.set_fin_effectiveness(None)

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Cache the model and the data arrays the hot path reads (views stay valid for ``data``)."""
        self._model, self._data = model, data
        self._qpos, self._qvel = data.qpos, data.qvel
        self._qfa, self._qfs, self._M = data.qfrc_applied, data.qfrc_smooth, data.M
        self._act_force = data.actuator_force
        self._xmat = data.xmat[model.body("hull").id]
        # Memoryviews of the same buffers for the hot path: an element read or write through one
        # costs ~30 ns, through the ndarray ~120 ns, a 6-slice assignment ~400 ns (measured).
        self._qpos_mv, self._qvel_mv = memoryview(data.qpos), memoryview(data.qvel)
        self._qfa_mv, self._qfs_mv = memoryview(data.qfrc_applied), memoryview(data.qfrc_smooth)
        self._M_mv, self._act_force_mv = memoryview(data.M), memoryview(data.actuator_force)
        self._xmat_mv = memoryview(self._xmat)

    def set_disturbance(self, disturbance: Disturbance | None) -> None:
        """Use ``disturbance(t, u, w, q) -> (d_u, d_w, d_q)``; None or no_disturbance switch it off."""
        if disturbance is not None and not callable(disturbance):
            raise ValueError(f"disturbance must be callable d(t, u, w, q), got {disturbance!r}")
        self.disturbance = None if disturbance is None or disturbance is no_disturbance else disturbance
        self.last_disturbance = (0.0, 0.0, 0.0)

    def set_current(self, current: CurrentField | None) -> None:
        """Use the water current ``current`` (None: still water); the loads see the relative velocity."""
        self.current = current
        # A uniform current is read as floats (MuJoCo world axes) in the hot path; a profile is
        # evaluated at each step's depth.
        self._current_mj = None if current is None else frames.flip(current.velocity)

    def _current_at(self, depth: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(V_c, dV_c/dz) of the current at ``depth``, MuJoCo world axes (the z row per metre of depth)."""
        if self.current.uniform:
            return self._current_mj, (0.0, 0.0, 0.0)
        v, dv = self.current.at(depth)
        return frames.flip(v), frames.flip(dv)

    def set_stall(self, stall: FinStall | None) -> None:
        """Use the stall and drag model ``stall`` for the fin forces (None: eq. (4)'s linear lift)."""
        self.stall = stall

    def set_fin_effectiveness(self, scale: Sequence[float] | None) -> None:
        """Scale fin i's lift by ``scale[i]`` in [0, 1] (None: every fin whole, eq. (4) unchanged)."""
        self.fin_effectiveness = None if scale is None else tuple(float(e) for e in scale)

    def _stalled(self, fins: Sequence[float], u: float) -> tuple[list[float], tuple[float, float, float]]:
        """(g_i of each fin, the drag's (X, M, N)) for the measured fin angles at surge ``u``."""
        gh = [self.stall.effective(d) for d in fins]
        ua = u * abs(u)
        drag = tuple(ua * sum(c * e[1] for c, e in zip(row, gh)) for row in self._drag_rows)
        return [e[0] for e in gh], drag

    def set_locked(self, locked: Sequence[bool]) -> None:
        """Which fins (0..3) are held at a fixed angle this step (ideal or stuck fins)."""
        self.locked_fins = tuple(i for i in range(4) if locked[i])
        free = np.array([0.0 if x else 1.0 for x in locked])
        k, mi = self.fin_k, self.fin_m
        # Elimination of the free fins: constant because each fin turns about a principal axis
        # through its centre of mass (checked in _init_fin_coupling).
        self._fin_g = tuple(float(v) for v in ((free / mi)[:, None] * k).ravel())
        corr = (k.T * (free / mi)) @ k
        self._fin_corr = tuple(float(corr[i, j]) for i, j in zip(*np.triu_indices(k.shape[1])))
        self._fin_k = [tuple(float(v) for v in row) for row in k]
        if getattr(self, "_qfa", None) is not None:
            for dof in self.fin_dof:
                self._qfa[dof] = 0.0  # a released fin must not keep its holding torque

    def _init_fin_coupling(self, model: mujoco.MjModel, rot_dofs: Sequence[int]) -> None:
        """Fin-hull couplings M[fin, rot] and fin inertias M[fin, fin]; verify they are constant."""
        data = mujoco.MjData(model)
        rng = np.random.default_rng(0)
        found = []
        for trial in range(3):
            if trial:
                for a in self.fin_qpos:
                    data.qpos[a] = rng.uniform(-0.5, 0.5)
            mujoco.mj_forward(model, data)
            Mv = data.M
            k = np.array([[Mv[_csr_address(model, f, r)] for r in rot_dofs] for f in self.fin_dof])
            mi = np.array([Mv[_csr_address(model, f, f)] for f in self.fin_dof])
            found.append((k, mi))
        for k, mi in found[1:]:
            if not (
                np.allclose(k, found[0][0], rtol=1e-9, atol=1e-15)
                and np.allclose(mi, found[0][1], rtol=1e-12)
            ):
                raise ValueError(
                    "fin-hull inertia coupling varies with the fin angle: a fin's hinge "
                    "must be a principal axis through its centre of mass"
                )
        self.fin_k, self.fin_m = found[0]


class PlanarKernel(_Kernel):
    """Eq. (2) on MuJoCo's planar joints (x, depth, pitch) with exact added mass."""

    def __init__(self, model, params, fins, disturbance=no_disturbance, paper_coupling=False):
        super().__init__(model, params, fins, disturbance, n_hull=3)
        p = params
        self.adr_xth = _csr_address(model, 2, 0)
        self.adr_zth = _csr_address(model, 2, 1)
        self.adr_thth = _csr_address(model, 2, 2)
        # Added mass in body axes (u, w, q).
        self.a_u, self.a_w, self.a_q = -p.X_udot, -p.Z_wdot, -p.M_qdot
        self.a_uq = self.a_wq = 0.0
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        Mv = data.M
        mass = float(Mv[_csr_address(model, 0, 0)])
        for d in self.fin_dof:
            for j in (0, 1):
                a = _csr_address(model, d, j)
                if a >= 0 and abs(Mv[a]) > 1e-12 * mass:
                    raise ValueError(
                        f"fin dof {d} couples to hull translation ({Mv[a]!r}): its mass is off the hinge axis"
                    )
        if paper_coupling:
            # Eq. (2) has no m z_g qdot in surge, no m z_g udot in pitch (erratum 9), no x_g terms:
            # cancel MuJoCo's rigid couplings M_uq = m z_g, M_wq = -m x_g (paper frame) exactly.
            c_uq = float(Mv[self.adr_xth])  # at theta = 0 body and generalized axes coincide
            c_wq = float(Mv[self.adr_zth])
            self.a_uq, self.a_wq = -c_uq, -c_wq
        self._init_fin_coupling(model, [2])
        self.set_locked([False] * 4)
        self._coef = tuple(
            float(v)
            for v in (
                p.X_uu,
                p.X_wq,
                p.X_qq,
                p.Z_ww,
                p.Z_qq,
                p.Z_uq,
                p.Z_uw,
                p.M_ww,
                p.M_qq,
                p.M_uq,
                p.M_uw,
                self.hm,
                p.x_b,
                p.z_b,
                p.B,
                *p.Z_uud,
                *p.M_uud,
                self.a_u,
                self.a_w,
                self.a_q,
                self.a_uq,
                self.a_wq,
                mass,
            )
        )

    def apply(self) -> None:
        """Write this step's hydrodynamic generalized forces into qfrc_applied of the bound data.

        Call after mj_step1 (or fwdPosition + fwdVelocity) and mj_fwdActuation, before mj_step2.
        """
        (
            Xuu,
            Xwq,
            Xqq,
            Zww,
            Zqq,
            Zuq,
            Zuw,
            Mww,
            Mqq,
            Muq,
            Muw,
            hm,
            xb,
            zb,
            B,
            Z1,
            Z2,
            Z3,
            Z4,
            M1,
            M2,
            M3,
            M4,
            au,
            aw,
            aq,
            auq,
            awq,
            mass,
        ) = self._coef
        _, depth, th, d1, d2, d3, d4 = self._qpos_mv.tolist()
        xd, zd, q, _, _, _, _ = self._qvel_mv.tolist()
        c = math.cos(th)
        s = math.sin(th)
        xr, zr = xd, zd
        if self.current is not None:
            # Relative to the water; MuJoCo's depth joint is the paper's z, so flip's z sign undone.
            (vcx, _, vcz), (gcx, _, gcz) = self._current_at(depth)
            xr, zr = xd - vcx, zd + vcz
            su = c * gcx * zd + s * gcz * zd  # shear R^T V_c'(z) z_dot, body axes (u, w)
            sw = s * gcx * zd - c * gcz * zd
        u = c * xr - s * zr
        w = s * xr + c * zr
        if self.stall is not None:
            (d1, d2, d3, d4), (drag_x, drag_m, _) = self._stalled((d1, d2, d3, d4), u)
        if self.fin_effectiveness is not None:
            e1, e2, e3, e4 = self.fin_effectiveness  # a damaged fin's lift (vehicle/faults.py)
            d1, d2, d3, d4 = e1 * d1, e2 * d2, e3 * d3, e4 * d4
        u2 = u * u
        # Eq. (2) loads MuJoCo does not make, plus b = -M_A Jdot qvel (body axes).
        X = Xuu * u * abs(u) + Xwq * w * q + Xqq * q * q + B * s + au * q * w
        Z = (
            Zww * w * abs(w)
            + Zqq * q * abs(q)
            + Zuq * u * q
            + Zuw * u * w
            - B * c
            + u2 * (Z1 * d1 + Z2 * d2 + Z3 * d3 + Z4 * d4)
            - aw * q * u
        )
        M = (
            hm * (Mww * w * abs(w) + Mqq * q * abs(q) + Muq * u * q + Muw * u * w)
            + B * (zb * s + xb * c)
            + u2 * (M1 * d1 + M2 * d2 + M3 * d3 + M4 * d4)
            + (auq * w - awq * u) * q
        )
        if self.current is not None:
            X += au * su
            Z += aw * sw
            M += auq * su + awq * sw
        if self.stall is not None:
            X += drag_x
            M += drag_m
        d = self._data
        if self.disturbance is not None:
            du, dw, dq = self.disturbance(d.time, u, w, q)
            self.last_disturbance = (du, dw, dq)
            X += du * self.m_u
            Z += dw * self.m_w
            M += dq * self.I_q
        gx = c * X + s * Z
        gz = c * Z - s * X
        qfa = self._qfa_mv
        qfa[0] = gx
        qfa[1] = gz
        qfa[2] = M
        for i in self.locked_fins:
            qfa[3 + i] = 0.0
        mujoco.mj_fwdAcceleration(self._model, d)
        y = self._qfs_mv.tolist()
        Mv = self._M_mv
        g1, g2, g3, g4 = self._fin_g
        S = Mv[self.adr_thth] - self._fin_corr[0]
        r = y[2] - (g1 * y[3] + g2 * y[4] + g3 * y[5] + g4 * y[6])
        mxth = Mv[self.adr_xth]
        mzth = Mv[self.adr_zth]
        # (S_b + M_A) nu = J r in body axes; translational block diagonal -> arrowhead solve.
        k11 = mass + au
        k22 = mass + aw
        k13 = c * mxth - s * mzth + auq
        k23 = s * mxth + c * mzth + awq
        ru = c * y[0] - s * y[1]
        rw = s * y[0] + c * y[1]
        nq = (r - k13 * ru / k11 - k23 * rw / k22) / (S + aq - k13 * k13 / k11 - k23 * k23 / k22)
        nu = (ru - k13 * nq) / k11
        nw = (rw - k23 * nq) / k22
        Au = au * nu + auq * nq
        Aw = aw * nw + awq * nq
        Aq = auq * nu + awq * nw + aq * nq
        qfa[0] = gx - (c * Au + s * Aw)
        qfa[1] = gz - (c * Aw - s * Au)
        qfa[2] = M - Aq
        for i in self.locked_fins:
            qfa[3 + i] = self._fin_k[i][0] * nq - y[3 + i]
        if not (abs(nq) < 1e8 and abs(nu) < 1e8 and abs(nw) < 1e8):
            raise FloatingPointError(f"hydrodynamic accelerations diverged: {nu!r}, {nw!r}, {nq!r}")


class FreeKernel(_Kernel):
    """The 6-DOF loads (eq. (2) plus REMUS-100 sway, roll and yaw) on MuJoCo's free joint."""

    def __init__(self, model, params, lateral, fins, disturbance=no_disturbance, paper_coupling=False):
        super().__init__(model, params, fins, disturbance, n_hull=6)
        p, lat = params, lateral
        hull = model.body("hull").id
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        Mv = data.M
        mass = float(Mv[_csr_address(model, 0, 0)])
        # Composite centre of mass in hull axes (constant: fins turn about axes through their CoM).
        r_c = data.subtree_com[hull] - data.xpos[hull]
        r_c = data.xmat[hull].reshape(3, 3).T @ r_c
        for d in self.fin_dof:
            for j in (0, 1, 2):
                a = _csr_address(model, d, j)
                if a >= 0 and abs(Mv[a]) > 1e-12 * mass:
                    raise ValueError(
                        f"fin dof {d} couples to hull translation ({Mv[a]!r}): its mass is off the hinge axis"
                    )
        MA = added_mass_matrix(p, lat, paper_coupling=paper_coupling, mass=mass, r_g=frames.flip(r_c))
        MAm = frames.flip6_matrix(MA)
        # The hot path uses M_A's structure: diagonal blocks plus the (u, q), (v, r), (w, q) pairs.
        pattern = np.eye(6, dtype=bool)
        for i, j in ((0, 4), (1, 5), (2, 4)):
            pattern[i, j] = pattern[j, i] = True
        if np.any(MAm[~pattern] != 0.0):
            raise ValueError("added-mass matrix has terms outside the structure the solver assumes")
        # Rigid translational-rotational coupling in body axes: linear momentum m (v + w x r_c).
        Sx = np.array([[0.0, -r_c[2], r_c[1]], [r_c[2], 0.0, -r_c[0]], [-r_c[1], r_c[0], 0.0]])
        C = -mass * Sx + MAm[:3, 3:]
        assert np.all(np.diag(C) == 0.0)  # cross-product matrix plus M_A's off-diagonal pairs
        D = np.array([mass + MAm[0, 0], mass + MAm[1, 1], mass + MAm[2, 2]])
        adr_rr = [[_csr_address(model, 3 + i, 3 + j) for j in range(3)] for i in range(3)]
        prop_k = float(lat.prop_roll_torque / p.thrust_max)  # roll torque per newton of thrust
        self._init_fin_coupling(model, [3, 4, 5])
        self.set_locked([False] * 4)
        # Every constant of the hot path in one flat tuple, unpacked into locals per step.
        CtDC = C.T @ np.diag(1.0 / D) @ C
        self._coef = tuple(
            float(v)
            for v in (
                p.X_uu,
                p.X_wq,
                p.X_qq,
                lat.X_vr,
                lat.X_rr,
                lat.Y_vv,
                lat.Y_rr,
                lat.Y_uv,
                lat.Y_ur,
                p.Z_ww,
                p.Z_qq,
                p.Z_uq,
                p.Z_uw,
                lat.K_pp,
                prop_k,
                self.hm,
                p.M_ww,
                p.M_qq,
                p.M_uq,
                p.M_uw,
                lat.N_vv,
                lat.N_rr,
                lat.N_uv,
                lat.N_ur,
                p.B,
                p.x_b,
                p.z_b,
                *self.G[1:, :].ravel(),  # Y, Z, K, M, N rows per unit u^2 delta (X row is zero)
                *(1.0 / D),
                C[0, 1],
                C[0, 2],
                C[1, 0],
                C[1, 2],
                C[2, 0],
                C[2, 1],  # diagonal is zero: -m S(r_c) + M_A
                *np.diag(MAm[3:, 3:]),
                *CtDC[np.triu_indices(3)],
                *np.diag(MAm[:3, :3]),
                MAm[0, 4],
                MAm[1, 5],
                MAm[2, 4],  # the only translation-rotation terms of M_A
            )
        )
        self._adr = tuple(adr_rr[i][j] for i, j in ((0, 0), (1, 1), (2, 2), (1, 0), (2, 0), (2, 1)))

    def apply(self) -> None:
        """Write this step's hydrodynamic generalized forces into qfrc_applied of the bound data
        (after mj_step1 and mj_fwdActuation, before mj_step2)."""
        (
            Xuu,
            Xwq,
            Xqq,
            Xvr,
            Xrr,
            Yvv,
            Yrr,
            Yuv,
            Yur,
            Zww,
            Zqq,
            Zuq,
            Zuw,
            Kpp,
            Kprop,
            hm,
            Mww,
            Mqq,
            Muq,
            Muw,
            Nvv,
            Nrr,
            Nuv,
            Nur,
            B,
            xb,
            zb,
            gy1,
            gy2,
            gy3,
            gy4,
            gz1,
            gz2,
            gz3,
            gz4,
            gk1,
            gk2,
            gk3,
            gk4,
            gm1,
            gm2,
            gm3,
            gm4,
            gn1,
            gn2,
            gn3,
            gn4,
            Di1,
            Di2,
            Di3,
            C12,
            C13,
            C21,
            C23,
            C31,
            C32,
            R11,
            R22,
            R33,
            X11,
            X12,
            X13,
            X22,
            X23,
            X33,
            ml1,
            ml2,
            ml3,
            L12,
            L23,
            L32,
        ) = self._coef
        d = self._data
        qp = self._qpos_mv
        qv = self._qvel_mv.tolist()
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._xmat_mv.tolist()
        vx, vy, vz, wx, wy, wz, _, _, _, _ = qv  # free joint (6) and four fin hinges
        if self.current is not None:
            (vcx, vcy, vcz), (gcx, gcy, gcz) = self._current_at(-qp[2])
            vx, vy, vz = vx - vcx, vy - vcy, vz - vcz
            dz = qv[2]  # the depth rate is -dz; V_c'(z) in MuJoCo axes times it
            shx = -(r00 * gcx + r10 * gcy + r20 * gcz) * dz
            shy = -(r01 * gcx + r11 * gcy + r21 * gcz) * dz
            shz = -(r02 * gcx + r12 * gcy + r22 * gcz) * dz
        vbx = r00 * vx + r10 * vy + r20 * vz
        vby = r01 * vx + r11 * vy + r21 * vz
        vbz = r02 * vx + r12 * vy + r22 * vz
        # Paper body velocities (frames.P_DIAG inlined).
        u, v, w, pp, q, r = vbx, -vby, -vbz, wx, -wy, -wz
        d1, d2, d3, d4 = qp[7], qp[8], qp[9], qp[10]
        if self.stall is not None:
            (d1, d2, d3, d4), (drag_x, drag_m, drag_n) = self._stalled((d1, d2, d3, d4), u)
        if self.fin_effectiveness is not None:
            e1, e2, e3, e4 = self.fin_effectiveness  # a damaged fin's lift (vehicle/faults.py)
            d1, d2, d3, d4 = e1 * d1, e2 * d2, e3 * d3, e4 * d4
        u2 = u * u
        av, aw, aq, ar = abs(v), abs(w), abs(q), abs(r)  # each used twice below
        bx, by, bz = B * r20, -B * r21, -B * r22  # buoyancy, paper body axes
        X = Xuu * u * abs(u) + Xwq * w * q + Xqq * q * q + Xvr * v * r + Xrr * r * r + bx
        Y = (
            Yvv * v * av
            + Yrr * r * ar
            + Yuv * u * v
            + Yur * u * r
            + by
            + u2 * (gy1 * d1 + gy2 * d2 + gy3 * d3 + gy4 * d4)
        )
        Z = (
            Zww * w * aw
            + Zqq * q * aq
            + Zuq * u * q
            + Zuw * u * w
            + bz
            + u2 * (gz1 * d1 + gz2 * d2 + gz3 * d3 + gz4 * d4)
        )
        K = (
            Kpp * pp * abs(pp)
            + Kprop * self._act_force_mv[0]
            - zb * by
            + u2 * (gk1 * d1 + gk2 * d2 + gk3 * d3 + gk4 * d4)
        )
        M = (
            hm * (Mww * w * aw + Mqq * q * aq + Muq * u * q + Muw * u * w)
            + zb * bx
            - xb * bz
            + u2 * (gm1 * d1 + gm2 * d2 + gm3 * d3 + gm4 * d4)
        )
        N = (
            Nvv * v * av
            + Nrr * r * ar
            + Nuv * u * v
            + Nur * u * r
            + xb * by
            + u2 * (gn1 * d1 + gn2 * d2 + gn3 * d3 + gn4 * d4)
        )
        if self.stall is not None:
            X += drag_x
            M += drag_m
            N += drag_n
        if self.disturbance is not None:
            du, dw, dq = self.disturbance(d.time, u, w, q)
            self.last_disturbance = (du, dw, dq)
            X += du * self.m_u
            Z += dw * self.m_w
            M += dq * self.I_q
        # To MuJoCo body axes, plus b = -M_A c with c = (-omega x v_b, 0) (body-frame derivative).
        cx = wz * vby - wy * vbz
        cy = wx * vbz - wz * vbx
        cz = wy * vbx - wx * vby
        if self.current is not None:
            cx, cy, cz = cx - shx, cy - shy, cz - shz
        Fx = X - ml1 * cx
        Fy = -Y - ml2 * cy
        Fz = -Z - ml3 * cz
        Tx = K
        Ty = -M - (L12 * cx + L32 * cz)
        Tz = -N - L23 * cy
        gx = r00 * Fx + r01 * Fy + r02 * Fz
        gy = r10 * Fx + r11 * Fy + r12 * Fz
        gz = r20 * Fx + r21 * Fy + r22 * Fz
        qfa = self._qfa_mv
        qfa[0], qfa[1], qfa[2], qfa[3], qfa[4], qfa[5] = gx, gy, gz, Tx, Ty, Tz
        for i in self.locked_fins:
            qfa[6 + i] = 0.0
        mujoco.mj_fwdAcceleration(self._model, d)
        y = self._qfs_mv.tolist()
        Mv = self._M_mv
        a11, a22, a33, a12, a13, a23 = self._adr
        f11, f12, f13, f22, f23, f33 = self._fin_corr
        h11, h22, h33 = Mv[a11] - f11, Mv[a22] - f22, Mv[a33] - f33
        h12, h13, h23 = Mv[a12] - f12, Mv[a13] - f13, Mv[a23] - f23
        g11, g12, g13, g21, g22, g23, g31, g32, g33, g41, g42, g43 = self._fin_g
        y0, y1, y2, y3, y4, y5, y6, y7, y8, y9 = y
        s1 = y3 - (g11 * y6 + g21 * y7 + g31 * y8 + g41 * y9)
        s2 = y4 - (g12 * y6 + g22 * y7 + g32 * y8 + g42 * y9)
        s3 = y5 - (g13 * y6 + g23 * y7 + g33 * y8 + g43 * y9)
        # Body-frame translational right-hand side.
        e1 = (r00 * y0 + r10 * y1 + r20 * y2) * Di1
        e2 = (r01 * y0 + r11 * y1 + r21 * y2) * Di2
        e3 = (r02 * y0 + r12 * y1 + r22 * y2) * Di3
        # Rotational Schur system (K_rr - C^T D^-1 C) nu_rot = s - C^T D^-1 l.
        s1 -= C21 * e2 + C31 * e3
        s2 -= C12 * e1 + C32 * e3
        s3 -= C13 * e1 + C23 * e2
        a11 = h11 + R11 - X11
        a22 = h22 + R22 - X22
        a33 = h33 + R33 - X33
        a12 = h12 - X12
        a13 = h13 - X13
        a23 = h23 - X23
        c11 = a22 * a33 - a23 * a23
        c12 = a13 * a23 - a12 * a33
        c13 = a12 * a23 - a13 * a22
        c22 = a11 * a33 - a13 * a13
        c23 = a12 * a13 - a11 * a23
        c33 = a11 * a22 - a12 * a12
        idet = 1.0 / (a11 * c11 + a12 * c12 + a13 * c13)
        o1 = (c11 * s1 + c12 * s2 + c13 * s3) * idet
        o2 = (c12 * s1 + c22 * s2 + c23 * s3) * idet
        o3 = (c13 * s1 + c23 * s2 + c33 * s3) * idet
        n1 = e1 - (C12 * o2 + C13 * o3) * Di1
        n2 = e2 - (C21 * o1 + C23 * o3) * Di2
        n3 = e3 - (C31 * o1 + C32 * o2) * Di3
        # Added-mass force M_A nu in body axes, then to generalized coordinates.
        A1 = ml1 * n1 + L12 * o2
        A2 = ml2 * n2 + L23 * o3
        A3 = ml3 * n3 + L32 * o2
        A4 = R11 * o1
        A5 = L12 * n1 + L32 * n3 + R22 * o2
        A6 = L23 * n2 + R33 * o3
        qfa[0] = gx - (r00 * A1 + r01 * A2 + r02 * A3)
        qfa[1] = gy - (r10 * A1 + r11 * A2 + r12 * A3)
        qfa[2] = gz - (r20 * A1 + r21 * A2 + r22 * A3)
        qfa[3] = Tx - A4
        qfa[4] = Ty - A5
        qfa[5] = Tz - A6
        for i in self.locked_fins:
            k1, k2, k3 = self._fin_k[i]
            qfa[6 + i] = k1 * o1 + k2 * o2 + k3 * o3 - y[6 + i]
        if not (abs(o1) + abs(o2) + abs(o3) + abs(n1) + abs(n2) + abs(n3) < 1e8):
            raise FloatingPointError(f"hydrodynamic accelerations diverged: {(n1, n2, n3, o1, o2, o3)!r}")


class LeapfrogKernel:
    """The stepping loop of AUVPhysics.step unrolled: leapfrog over MuJoCo's split step.

    The same operations, in the same order, as the readable
    :meth:`xauv_mj.vehicle.physics.AUVPhysics.reference_step` (tests/vehicle/test_hydro_kernels.py
    holds their states bit-equal). Byte copies through memoryviews, the arrays and MuJoCo's
    functions held as locals, and one function instead of three are worth at least 5 % of the
    planar closed-loop step (benchmarks/bench_physics.py; docs/stepping.md, docs/benchmarks.md).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, loads: _Kernel, hold_fins):
        self._model, self._data, self._loads, self._hold_fins = model, data, loads, hold_fins
        self._qpos, self._qvel, self._qacc = data.qpos, data.qvel, data.qacc
        self._a0, self._a_prev = np.zeros(model.nv), np.zeros(model.nv)
        self._qvel_bytes = memoryview(data.qvel).cast("B")
        self._qacc_bytes = memoryview(data.qacc).cast("B")
        self._a0_bytes = memoryview(self._a0).cast("B")
        self._a_prev_bytes = memoryview(self._a_prev).cast("B")

    def run(self, nstep: int) -> None:
        """Advance ``nstep`` physics steps (see AUVPhysics.step for the scheme)."""
        model, data = self._model, self._data
        locked = bool(self._loads.locked_fins)
        hold_fins, apply = self._hold_fins, self._loads.apply
        qpos, qvel, qacc = self._qpos, self._qvel, self._qacc
        qvel_bytes, qacc_bytes = self._qvel_bytes, self._qacc_bytes
        fwd_position, fwd_velocity, fwd_actuation = (
            mujoco.mj_fwdPosition,
            mujoco.mj_fwdVelocity,
            mujoco.mj_fwdActuation,
        )
        step2, add_to_scl = mujoco.mj_step2, mujoco.mju_addToScl
        h = model.opt.timestep
        h2 = 0.5 * h
        if locked and hold_fins():
            fwd_position(model, data)
        fwd_velocity(model, data)
        if nstep > 0:
            fwd_actuation(model, data)
            apply()
            step2(model, data)
            add_to_scl(qvel, qacc, -h2)
            mujoco.mj_integratePos(model, qpos, qacc, -h * h2)
            if nstep > 1:
                self._a0_bytes[:] = qacc_bytes
            if locked:
                hold_fins()
            fwd_position(model, data)
        for k in range(1, nstep):
            v_half = bytes(qvel_bytes)
            add_to_scl(qvel, qacc, h2)
            fwd_velocity(model, data)
            fwd_actuation(model, data)
            apply()
            qvel_bytes[:] = v_half
            if k == nstep - 1:
                self._a_prev_bytes[:] = qacc_bytes
            step2(model, data)
            if k == 1:
                add_to_scl(qvel, qacc, 0.25 * h2)
                add_to_scl(qvel, self._a0, -0.25 * h2)
            if locked:
                hold_fins()
            fwd_position(model, data)
        if nstep > 1:
            add_to_scl(qvel, qacc, 1.75 * h2)
            add_to_scl(qvel, self._a_prev, -0.75 * h2)
        else:
            add_to_scl(qvel, qacc, h2)
        if locked:
            hold_fins()
        fwd_velocity(model, data)
        mujoco.mj_sensorPos(model, data)
        mujoco.mj_sensorVel(model, data)
        mujoco.mj_checkPos(model, data)
        mujoco.mj_checkVel(model, data)
