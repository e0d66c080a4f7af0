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


class FreeHydrodynamics(_HydroBase):
    """Placeholder replaced below."""

    def __init__(self, *a, **k):
        raise NotImplementedError("free configuration: in progress")
