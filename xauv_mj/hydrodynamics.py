"""Hydrodynamic loads of eq. (2) and their 6-DOF extension, applied to MuJoCo every physics step.

MuJoCo supplies the rigid body: inertia (mass 30.48 kg with CG 0.0196 m below the CB, I about the
CB), Coriolis and centripetal terms and the weight W. This module adds everything else of eq. (2):

* buoyancy B at the CB (x_b, z_b);
* the damping and lift terms X_u|u|, X_wq, X_qq, Z_w|w|, Z_q|q|, Z_uq, Z_uw, M_w|w|, M_q|q|,
  M_uq, M_uw (and in the free configuration the REMUS-100 sway, roll and yaw terms);
* the fin forces of eq. (4), from each fin's *measured* hinge angle, along the fin's normal at its
  centre of pressure, so servo lag and stuck fins act physically;
* the disturbance forces D = d (m - X_udot), d (m - Z_wdot), d (I_yy - M_qdot);
* the added mass M_A, exactly within each step (mujoco.md): with y the total smooth generalized
  force (MuJoCo's qfrc_smooth including the loads above and the velocity part b of the added-mass
  force), solve (M + J^T M_A J) x = y for the accelerations x and put b - J^T M_A J x into
  qfrc_applied, so MuJoCo's own solve in mj_step2 returns qacc = x.

The solve is structure-aware. Fins are siblings on one hinge each with their centre of mass on the
hinge axis, so the mass matrix's fin block is diagonal and fins couple to the hull only through
its rotation: eliminating them (Schur complement) leaves a 3x3 (planar) or 6x6 (free) hull system,
which in body axes has a diagonal translational block and is solved in closed form with floats.
A *locked* fin (ideal or stuck) is held at its angle: its row gets the constraint torque that
keeps its acceleration at zero, and it is left out of the elimination.

Sign conventions: paper body frame (x forward, y starboard, z down) for every coefficient; the
planar joints are (x, depth, pitch) with pitch positive nose-up, see :mod:`xauv_mj.frames`.
"""

from __future__ import annotations

import math
from typing import Sequence

import mujoco
import numpy as np

from xauv_mj.disturbances import Disturbance, no_disturbance
from xauv_mj.params import FinGeometry, LateralParams, VehicleParams


def vertical_plane_loads(
    p: VehicleParams, theta: float, u: float, w: float, q: float, fins: Sequence[float]
) -> tuple[float, float, float]:
    """Body-frame (X, Z, M) of eq. (2) that MuJoCo's rigid body does not supply: buoyancy,
    hydrodynamic terms and the fin forces of eq. (4) (no thrust, no disturbance, no added mass).

    Reference implementation for tests; :class:`PlanarHydrodynamics` evaluates the same sums
    inline in its hot path.
    """
    c, s = math.cos(theta), math.sin(theta)
    u2 = u * u
    tau_w = u2 * sum(zi * di for zi, di in zip(p.Z_uud, fins))
    tau_q = u2 * sum(mi * di for mi, di in zip(p.M_uud, fins))
    hm = p.I_q if p.fq_as_printed else 1.0
    X = p.X_uu * u * abs(u) + p.X_wq * w * q + p.X_qq * q * q + p.B * s
    Z = p.Z_ww * w * abs(w) + p.Z_qq * q * abs(q) + p.Z_uq * u * q + p.Z_uw * u * w - p.B * c + tau_w
    M = (
        hm * (p.M_ww * w * abs(w) + p.M_qq * q * abs(q) + p.M_uq * u * q + p.M_uw * u * w)
        + p.B * (p.z_b * s + p.x_b * c)
        + tau_q
    )
    return X, Z, M


def fin_wrench_matrix(p: VehicleParams, fins: FinGeometry) -> np.ndarray:
    """Paper body-frame wrench (X, Y, Z, K, M, N) per unit u^2 delta_i of each fin, shape (6, 4).

    Fin i pushes along sigma_i t_i at (x_cp_i, r_cp e_r). The magnitude and the lever arm are taken
    from Table 1 (Z_uud_i, M_uud_i), so the Z and M rows are eq. (4) exactly; FinGeometry gives the
    direction and the roll arm r_cp.
    """
    G = np.zeros((6, 4))
    for i in range(4):
        t = fins.tangent(i)
        e_r = fins.radial(i)
        if abs(t[2]) < 1e-12:
            raise ValueError(f"fin {i + 1} at phi = {fins.phi[i]!r} rad gives no heave force")
        k = p.Z_uud[i] / t[2]  # normal-force coefficient, kg/(m rad), 4.82 for REMUS-100
        if k <= 0.0:
            raise ValueError(f"fin {i + 1}: Z_uud = {p.Z_uud[i]!r} has the wrong sign for sigma = {fins.sigma[i]!r}")
        x_cp = -p.M_uud[i] / p.Z_uud[i]  # m, -0.638: M = -x_cp Z for a force normal to x
        force = k * t
        arm = np.array([x_cp, fins.r_cp * e_r[1], fins.r_cp * e_r[2]])
        G[:3, i] = force
        G[3:, i] = np.cross(arm, force)
    return G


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


class _HydroBase:
    """State shared by both configurations: coefficients as floats, fins, disturbance."""

    def __init__(
        self,
        model: mujoco.MjModel,
        params: VehicleParams,
        fins: FinGeometry,
        disturbance: Disturbance,
        paper_coupling: bool,
        n_hull: int,
    ):
        p = params
        self.params = p
        self.n_hull = n_hull
        self.fin_dof = [n_hull + i for i in range(4)]
        self.fin_qpos = [int(model.jnt_qposadr[model.joint(f"fin{i + 1}").id]) for i in range(4)]
        self.paper_coupling = bool(paper_coupling)
        self.set_disturbance(disturbance)
        self.last_disturbance = (0.0, 0.0, 0.0)
        self.locked = [False, False, False, False]
        # Fin addresses in the sparse mass matrix: diagonal entries.
        self.adr_fin_diag = [_csr_address(model, d, d) for d in self.fin_dof]
        # Composite rigid-body properties the paper-coupling option cancels, from the model.
        hull = model.body("hull").id
        self.mass = float(model.body_subtreemass[hull])
        self.p = p
        self.B = float(p.B)
        self.m_u, self.m_w, self.I_q = float(p.m_u), float(p.m_w), float(p.I_q)
        self.hm = float(p.I_q) if p.fq_as_printed else 1.0
        self.G = fin_wrench_matrix(p, fins)

    def set_disturbance(self, disturbance: Disturbance | None) -> None:
        """Use ``disturbance(t, u, w, q) -> (d_u, d_w, d_q)``; None or no_disturbance switch it off."""
        if disturbance is not None and not callable(disturbance):
            raise ValueError(f"disturbance must be callable d(t, u, w, q), got {disturbance!r}")
        self.disturbance = None if disturbance is None or disturbance is no_disturbance else disturbance
        self.last_disturbance = (0.0, 0.0, 0.0)

    def set_locked(self, locked: Sequence[bool]) -> None:
        """Which fins (0..3) are held at a fixed angle this step (ideal or stuck fins)."""
        self.locked = [bool(x) for x in locked]
        self.free_fins = tuple(i for i in range(4) if not self.locked[i])
        self.locked_fins = tuple(i for i in range(4) if self.locked[i])


class PlanarHydrodynamics(_HydroBase):
    """Eq. (2) on MuJoCo's planar joints (x, depth, pitch) with exact added mass."""

    def __init__(self, model, params, fins, disturbance=no_disturbance, paper_coupling=False):
        super().__init__(model, params, fins, disturbance, paper_coupling, n_hull=3)
        p = params
        self.adr_xth = _csr_address(model, 2, 0)
        self.adr_zth = _csr_address(model, 2, 1)
        self.adr_thth = _csr_address(model, 2, 2)
        self.adr_fin_th = [_csr_address(model, d, 2) for d in self.fin_dof]
        # Added mass in body axes (u, w, q).
        self.a_u, self.a_w, self.a_q = -p.X_udot, -p.Z_wdot, -p.M_qdot
        self.a_uq = self.a_wq = 0.0
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        Mv = data.M
        m = float(Mv[_csr_address(model, 0, 0)])
        for d in self.fin_dof:
            for j in (0, 1):
                a = _csr_address(model, d, j)
                if a >= 0 and abs(Mv[a]) > 1e-12 * m:
                    raise ValueError(f"fin dof {d} couples to hull translation ({Mv[a]!r}): its mass is off the hinge axis")
        self.mass = m
        if paper_coupling:
            # Eq. (2) has no m z_g qdot in surge, no m z_g udot in pitch (erratum 9), no x_g terms:
            # cancel MuJoCo's rigid couplings M_uq = m z_g, M_wq = -m x_g (paper frame) exactly.
            c_uq = float(Mv[self.adr_xth])  # at theta = 0 body and generalized axes coincide
            c_wq = float(Mv[self.adr_zth])
            self.a_uq, self.a_wq = -c_uq, -c_wq
        self.set_locked([False] * 4)
        zs, ms = p.Z_uud, p.M_uud
        self.Z1, self.Z2, self.Z3, self.Z4 = (float(v) for v in zs)
        self.M1, self.M2, self.M3, self.M4 = (float(v) for v in ms)

    def apply(self, d: mujoco.MjData, m: mujoco.MjModel) -> None:
        """Write this step's hydrodynamic generalized forces into d.qfrc_applied.

        Call after mj_step1 and mj_fwdActuation, before mj_step2.
        """
        p = self.p
        _, _, th, d1, d2, d3, d4 = d.qpos.tolist()
        xd, zd, q, _, _, _, _ = d.qvel.tolist()
        c = math.cos(th)
        s = math.sin(th)
        u = c * xd - s * zd
        w = s * xd + c * zd
        u2 = u * u
        B = self.B
        au, aw, aq, auq, awq = self.a_u, self.a_w, self.a_q, self.a_uq, self.a_wq
        # Eq. (2) loads MuJoCo does not make, plus b = -M_A Jdot qvel (body axes).
        X = p.X_uu * u * abs(u) + p.X_wq * w * q + p.X_qq * q * q + B * s + au * q * w
        Z = (
            p.Z_ww * w * abs(w) + p.Z_qq * q * abs(q) + p.Z_uq * u * q + p.Z_uw * u * w - B * c
            + u2 * (self.Z1 * d1 + self.Z2 * d2 + self.Z3 * d3 + self.Z4 * d4)
            - aw * q * u
        )
        M = (
            self.hm * (p.M_ww * w * abs(w) + p.M_qq * q * abs(q) + p.M_uq * u * q + p.M_uw * u * w)
            + B * (p.z_b * s + p.x_b * c)
            + u2 * (self.M1 * d1 + self.M2 * d2 + self.M3 * d3 + self.M4 * d4)
            + (auq * w - awq * u) * q
        )
        if self.disturbance is not None:
            du, dw, dq = self.disturbance(d.time, u, w, q)
            self.last_disturbance = (du, dw, dq)
            X += du * self.m_u
            Z += dw * self.m_w
            M += dq * self.I_q
        gx = c * X + s * Z
        gz = c * Z - s * X
        qfa = d.qfrc_applied
        qfa[0] = gx
        qfa[1] = gz
        qfa[2] = M
        for i in self.locked_fins:
            qfa[3 + i] = 0.0
        mujoco.mj_fwdAcceleration(m, d)
        y = d.qfrc_smooth.tolist()
        Mv = d.M.tolist()
        mass = self.mass
        S = Mv[self.adr_thth]
        r = y[2]
        for i in self.free_fins:
            k = Mv[self.adr_fin_th[i]]
            mi = Mv[self.adr_fin_diag[i]]
            S -= k * k / mi
            r -= k * y[3 + i] / mi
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
            qfa[3 + i] = Mv[self.adr_fin_th[i]] * nq - y[3 + i]
        if not (abs(nq) < 1e8 and abs(nu) < 1e8 and abs(nw) < 1e8):
            raise FloatingPointError(f"hydrodynamic accelerations diverged: {nu!r}, {nw!r}, {nq!r}")



_P6 = (1.0, -1.0, -1.0, 1.0, -1.0, -1.0)  # paper <-> MuJoCo body axes for (force, moment)


def added_mass_matrix(p: VehicleParams, lateral: LateralParams) -> np.ndarray:
    """6x6 added-mass matrix M_A of the free vehicle, paper body frame (u, v, w, p, q, r).

    The vertical plane keeps eq. (2)'s diagonal X_udot, Z_wdot, M_qdot (without Z_qdot, M_wdot,
    erratum 9); the lateral plane uses REMUS-100's Y_vdot, Y_rdot, N_vdot, N_rdot and K_pdot.
    """
    MA = np.zeros((6, 6))
    MA[0, 0] = -p.X_udot
    MA[1, 1] = -lateral.Y_vdot
    MA[2, 2] = -p.Z_wdot
    MA[3, 3] = -lateral.K_pdot
    MA[4, 4] = -p.M_qdot
    MA[5, 5] = -lateral.N_rdot
    MA[1, 5] = -lateral.Y_rdot
    MA[5, 1] = -lateral.N_vdot
    return MA


class FreeHydrodynamics(_HydroBase):
    """The 6-DOF loads (eq. (2) plus REMUS-100 sway, roll and yaw) on MuJoCo's free joint."""

    def __init__(self, model, params, lateral, fins, disturbance=no_disturbance, paper_coupling=False):
        super().__init__(model, params, fins, disturbance, paper_coupling, n_hull=6)
        p, lat = params, lateral
        self.lat = lat
        hull = model.body("hull").id
        self.hull = hull
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        Mv = data.M
        m = float(Mv[_csr_address(model, 0, 0)])
        self.mass = m
        # Composite centre of mass in hull axes (constant: fins turn about axes through their CoM).
        r_c = data.subtree_com[hull] - data.xpos[hull]
        r_c = data.xmat[hull].reshape(3, 3).T @ r_c
        self.r_c = r_c
        for d in self.fin_dof:
            for j in (0, 1, 2):
                a = _csr_address(model, d, j)
                if a >= 0 and abs(Mv[a]) > 1e-12 * m:
                    raise ValueError(f"fin dof {d} couples to hull translation ({Mv[a]!r}): its mass is off the hinge axis")
        MA = added_mass_matrix(p, lat)
        if paper_coupling:
            # Cancel the rigid couplings eq. (2) omits: m z_g (u, q) and -m x_g (w, q), paper axes.
            x_g, _, z_g = (float(v) for v in (r_c[0], -r_c[1], -r_c[2]))
            MA[0, 4] = MA[4, 0] = -m * z_g
            MA[2, 4] = MA[4, 2] = m * x_g
        self.MA_paper = MA
        MAm = np.array([[MA[i, j] * _P6[i] * _P6[j] for j in range(6)] for i in range(6)])
        self.MA = MAm
        if np.any(np.abs(MAm[:3, :3] - np.diag(np.diag(MAm[:3, :3]))) > 0):
            raise ValueError("translational added mass must be diagonal in body axes")
        # Rigid translational-rotational coupling in body axes: linear momentum m (v + w x r_c).
        Sx = np.array([[0.0, -r_c[2], r_c[1]], [r_c[2], 0.0, -r_c[0]], [-r_c[1], r_c[0], 0.0]])
        C = -m * Sx + MAm[:3, 3:]
        D = np.array([m + MAm[0, 0], m + MAm[1, 1], m + MAm[2, 2]])
        self.C = C.tolist()
        self.Dinv = (1.0 / D).tolist()
        self.CtDC = (C.T @ np.diag(1.0 / D) @ C).tolist()
        self.MA_l = np.diag(MAm[:3, :3]).tolist()
        self.MA_lr = MAm[:3, 3:].tolist()
        self.MA_rr = MAm[3:, 3:].tolist()
        self.adr_rr = [[_csr_address(model, 3 + i, 3 + j) for j in range(3)] for i in range(3)]
        self.adr_fin_rot = [[_csr_address(model, d, 3 + j) for j in range(3)] for d in self.fin_dof]
        self.Gm = [[float(self.G[i, k]) for k in range(4)] for i in range(6)]
        self.thrust_max = float(p.thrust_max)
        self.set_locked([False] * 4)

    def apply(self, d: mujoco.MjData, m: mujoco.MjModel) -> None:
        """Write this step's hydrodynamic generalized forces into d.qfrc_applied (after
        mj_step1 and mj_fwdActuation, before mj_step2)."""
        p, lat = self.p, self.lat
        qp = d.qpos.tolist()
        qv = d.qvel.tolist()
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = d.xmat[self.hull].tolist()
        vx, vy, vz, wx, wy, wz = qv[0], qv[1], qv[2], qv[3], qv[4], qv[5]
        vbx = r00 * vx + r10 * vy + r20 * vz
        vby = r01 * vx + r11 * vy + r21 * vz
        vbz = r02 * vx + r12 * vy + r22 * vz
        # Paper body velocities.
        u, v, w, pp, q, r = vbx, -vby, -vbz, wx, -wy, -wz
        d1, d2, d3, d4 = qp[7], qp[8], qp[9], qp[10]
        u2 = u * u
        G = self.Gm
        fY = u2 * (G[1][0] * d1 + G[1][1] * d2 + G[1][2] * d3 + G[1][3] * d4)
        fZ = u2 * (G[2][0] * d1 + G[2][1] * d2 + G[2][2] * d3 + G[2][3] * d4)
        fK = u2 * (G[3][0] * d1 + G[3][1] * d2 + G[3][2] * d3 + G[3][3] * d4)
        fM = u2 * (G[4][0] * d1 + G[4][1] * d2 + G[4][2] * d3 + G[4][3] * d4)
        fN = u2 * (G[5][0] * d1 + G[5][1] * d2 + G[5][2] * d3 + G[5][3] * d4)
        B = self.B
        bx, by, bz = B * r20, -B * r21, -B * r22  # buoyancy, paper body axes
        X = p.X_uu * u * abs(u) + p.X_wq * w * q + p.X_qq * q * q + lat.X_vr * v * r + lat.X_rr * r * r + bx
        Y = lat.Y_vv * v * abs(v) + lat.Y_rr * r * abs(r) + lat.Y_uv * u * v + lat.Y_ur * u * r + fY + by
        Z = p.Z_ww * w * abs(w) + p.Z_qq * q * abs(q) + p.Z_uq * u * q + p.Z_uw * u * w + fZ + bz
        K = lat.K_pp * pp * abs(pp) + lat.prop_roll_torque * d.actuator_force[0] / self.thrust_max + fK - p.z_b * by
        M = (
            self.hm * (p.M_ww * w * abs(w) + p.M_qq * q * abs(q) + p.M_uq * u * q + p.M_uw * u * w)
            + fM + p.z_b * bx - p.x_b * bz
        )
        N = lat.N_vv * v * abs(v) + lat.N_rr * r * abs(r) + lat.N_uv * u * v + lat.N_ur * u * r + fN + p.x_b * by
        if self.disturbance is not None:
            du, dw, dq = self.disturbance(d.time, u, w, q)
            self.last_disturbance = (du, dw, dq)
            X += du * self.m_u
            Z += dw * self.m_w
            M += dq * self.I_q
        # To MuJoCo body axes, plus b = -M_A c with c = (-omega x v_b, 0) (body-frame derivative).
        cx = -(wy * vbz - wz * vby)
        cy = -(wz * vbx - wx * vbz)
        cz = -(wx * vby - wy * vbx)
        ml = self.MA_l
        lr = self.MA_lr
        Fx = X - ml[0] * cx
        Fy = -Y - ml[1] * cy
        Fz = -Z - ml[2] * cz
        Tx = K - (lr[0][0] * cx + lr[1][0] * cy + lr[2][0] * cz)
        Ty = -M - (lr[0][1] * cx + lr[1][1] * cy + lr[2][1] * cz)
        Tz = -N - (lr[0][2] * cx + lr[1][2] * cy + lr[2][2] * cz)
        gx = r00 * Fx + r01 * Fy + r02 * Fz
        gy = r10 * Fx + r11 * Fy + r12 * Fz
        gz = r20 * Fx + r21 * Fy + r22 * Fz
        qfa = d.qfrc_applied
        qfa[0] = gx
        qfa[1] = gy
        qfa[2] = gz
        qfa[3] = Tx
        qfa[4] = Ty
        qfa[5] = Tz
        for i in self.locked_fins:
            qfa[6 + i] = 0.0
        mujoco.mj_fwdAcceleration(m, d)
        y = d.qfrc_smooth.tolist()
        Mv = d.M.tolist()
        a = self.adr_rr
        h11, h22, h33 = Mv[a[0][0]], Mv[a[1][1]], Mv[a[2][2]]
        h12, h13, h23 = Mv[a[1][0]], Mv[a[2][0]], Mv[a[2][1]]
        s1, s2, s3 = y[3], y[4], y[5]
        for i in self.free_fins:
            af = self.adr_fin_rot[i]
            k1, k2, k3 = Mv[af[0]], Mv[af[1]], Mv[af[2]]
            inv = 1.0 / Mv[self.adr_fin_diag[i]]
            yi = y[6 + i] * inv
            h11 -= k1 * k1 * inv
            h22 -= k2 * k2 * inv
            h33 -= k3 * k3 * inv
            h12 -= k1 * k2 * inv
            h13 -= k1 * k3 * inv
            h23 -= k2 * k3 * inv
            s1 -= k1 * yi
            s2 -= k2 * yi
            s3 -= k3 * yi
        # Body-frame translational right-hand side.
        y0, y1, y2 = y[0], y[1], y[2]
        l1 = r00 * y0 + r10 * y1 + r20 * y2
        l2 = r01 * y0 + r11 * y1 + r21 * y2
        l3 = r02 * y0 + r12 * y1 + r22 * y2
        # Rotational Schur system (K_rr - C^T D^-1 C) nu_rot = s - C^T D^-1 l.
        C, Di, X3, R3 = self.C, self.Dinv, self.CtDC, self.MA_rr
        e1, e2, e3 = l1 * Di[0], l2 * Di[1], l3 * Di[2]
        s1 -= C[0][0] * e1 + C[1][0] * e2 + C[2][0] * e3
        s2 -= C[0][1] * e1 + C[1][1] * e2 + C[2][1] * e3
        s3 -= C[0][2] * e1 + C[1][2] * e2 + C[2][2] * e3
        a11 = h11 + R3[0][0] - X3[0][0]
        a22 = h22 + R3[1][1] - X3[1][1]
        a33 = h33 + R3[2][2] - X3[2][2]
        a12 = h12 + R3[0][1] - X3[0][1]
        a13 = h13 + R3[0][2] - X3[0][2]
        a23 = h23 + R3[1][2] - X3[1][2]
        c11 = a22 * a33 - a23 * a23
        c12 = a13 * a23 - a12 * a33
        c13 = a12 * a23 - a13 * a22
        c22 = a11 * a33 - a13 * a13
        c23 = a12 * a13 - a11 * a23
        c33 = a11 * a22 - a12 * a12
        det = a11 * c11 + a12 * c12 + a13 * c13
        o1 = (c11 * s1 + c12 * s2 + c13 * s3) / det
        o2 = (c12 * s1 + c22 * s2 + c23 * s3) / det
        o3 = (c13 * s1 + c23 * s2 + c33 * s3) / det
        n1 = (l1 - (C[0][0] * o1 + C[0][1] * o2 + C[0][2] * o3)) * Di[0]
        n2 = (l2 - (C[1][0] * o1 + C[1][1] * o2 + C[1][2] * o3)) * Di[1]
        n3 = (l3 - (C[2][0] * o1 + C[2][1] * o2 + C[2][2] * o3)) * Di[2]
        # Added-mass force M_A nu in body axes, then to generalized coordinates.
        A1 = ml[0] * n1 + lr[0][0] * o1 + lr[0][1] * o2 + lr[0][2] * o3
        A2 = ml[1] * n2 + lr[1][0] * o1 + lr[1][1] * o2 + lr[1][2] * o3
        A3 = ml[2] * n3 + lr[2][0] * o1 + lr[2][1] * o2 + lr[2][2] * o3
        A4 = lr[0][0] * n1 + lr[1][0] * n2 + lr[2][0] * n3 + R3[0][0] * o1 + R3[0][1] * o2 + R3[0][2] * o3
        A5 = lr[0][1] * n1 + lr[1][1] * n2 + lr[2][1] * n3 + R3[1][0] * o1 + R3[1][1] * o2 + R3[1][2] * o3
        A6 = lr[0][2] * n1 + lr[1][2] * n2 + lr[2][2] * n3 + R3[2][0] * o1 + R3[2][1] * o2 + R3[2][2] * o3
        qfa[0] = gx - (r00 * A1 + r01 * A2 + r02 * A3)
        qfa[1] = gy - (r10 * A1 + r11 * A2 + r12 * A3)
        qfa[2] = gz - (r20 * A1 + r21 * A2 + r22 * A3)
        qfa[3] = Tx - A4
        qfa[4] = Ty - A5
        qfa[5] = Tz - A6
        for i in self.locked_fins:
            af = self.adr_fin_rot[i]
            qfa[6 + i] = Mv[af[0]] * o1 + Mv[af[1]] * o2 + Mv[af[2]] * o3 - y[6 + i]
        if not (abs(o1) + abs(o2) + abs(o3) + abs(n1) + abs(n2) + abs(n3) < 1e8):
            raise FloatingPointError(f"hydrodynamic accelerations diverged: {(n1, n2, n3, o1, o2, o3)!r}")
