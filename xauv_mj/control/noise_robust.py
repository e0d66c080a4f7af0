"""The noise-robust variant of the proposed controller: the policy ``robust``, ``auto``'s where the sensors are not exact.

Under the realistic sensors and fin servos (xauv_mj/sensors/presets.py) the paper's laws break:
the difference quotients alpha', u_d', q_d' of eqs. (14)-(15) turn held, noisy samples into
spikes, and the high-gain pitch law (mu_q = sigma_q = 10 of Section 4.1) asks for fin motions a
30 deg/s servo cannot follow, so the pitch loop falls into a limit cycle (docs/sensors.md gives the numbers). Measured there: the command's rate is 140-300 deg/s RMS against the
servo's 30, the fins sit at the rate limit half the time, and theta swings 12-18 deg at 0.1 Hz;
eq. (13)'s term z_e f of the printed eq. (14), f = sin(v_e)/(v_e - v_LOS), has a pole that noise
and the oscillation cross (f: 6.8 RMS, q_d: 3.1 rad/s RMS). The variant

- filters the three difference quotients (ControlOptions.derivative_filter, 0.3 s);
- smooths eq. (14)'s pole over 0.4 rad (ControlOptions.f_los = "regularized");
- slews its fin commands at the servo's 30 deg/s (ControlOptions.fin_slew_limit), so the commands
  are motions the servo makes and the pitch DOB sees the fins' real angles;
- lowers the pitch law's reaching gains mu_q = sigma_q to 0.3 and the heading gain k3 to 0.5;
- lowers the ESO gain k1 of eqs. (10)-(11) to 1.25: the ESO's output u_hat = p_u + k1 x_e carries
  k1 times the position estimates' noise into alpha and q_d, and with 1.75 the noise keeps the
  fins at the servo's rate limit 16-29 % of the time, which costs depth (docs/sensors.md);
- on the 6-DOF plant, lowers the lateral hold's roll damping ratio zeta_phi to 0.3 (its design:
  0.7): the roll-rate term k_p p, the fastest loop (4.9 rad/s), turns the gyro's noise into fin
  motion that kept the fins at the rate limit 56 % of the time (docs/sensors.md);

values picked by a sweep on the planar MuJoCo plant with the realistic preset (docs/sensors.md): each
alone leaves the limit cycle, together they remove it.
"""

from __future__ import annotations

import dataclasses
import math

from xauv_mj.control.paper.controllers import ControlOptions
from xauv_mj.control.paper.gains import KinematicGains, ProposedGains
from xauv_mj.control.six_dof.lateral import LateralGains, design_gains

DERIVATIVE_FILTER = 0.3  # s, time constant of the filtered difference quotients
F_SMOOTHING = 0.4  # rad, width over which eq. (14)'s pole is smoothed (guidance.f_regularized)
FIN_SLEW_LIMIT = 30.0 * math.pi / 180.0  # rad/s, the realistic preset's servo (sensors/presets.py)
PITCH_REACHING_GAIN = 0.3  # 1/s, mu_q and sigma_q (Section 4.1: 10)
HEADING_GAIN = 0.5  # 1/s, k3 (Section 4.1: 2)
ESO_GAIN = 1.25  # 1/s, k1 (Section 4.1: 1.75)
ROLL_DAMPING = 0.3  # zeta_phi of the 6-DOF lateral hold (control/six_dof/lateral.py designs 0.7)


def noise_robust_gains() -> ProposedGains:
    """Section 4.1's gains with the pitch reaching gains, k3 and the ESO gain k1 lowered."""
    base = ProposedGains()
    pitch = dataclasses.replace(base.pitch, mu=PITCH_REACHING_GAIN, sigma=PITCH_REACHING_GAIN)
    kinematic = dataclasses.replace(KinematicGains(), k1=ESO_GAIN, k3=HEADING_GAIN)
    return dataclasses.replace(base, pitch=pitch, kinematic=kinematic)


def noise_robust_options(
    options: ControlOptions = ControlOptions(), fin_slew_limit: float = FIN_SLEW_LIMIT
) -> ControlOptions:
    """``options`` with the filtered difference quotients, the smoothed f and the slewed fins."""
    return dataclasses.replace(
        options,
        derivative_filter=DERIVATIVE_FILTER,
        f_los="regularized",
        f_reg=F_SMOOTHING,
        fin_slew_limit=fin_slew_limit,
    )


def noise_robust_lateral_gains() -> LateralGains:
    """The 6-DOF hold's gains of :func:`xauv_mj.control.six_dof.lateral.design_gains` with less roll damping."""
    return LateralGains(**design_gains(zeta_phi=ROLL_DAMPING))
