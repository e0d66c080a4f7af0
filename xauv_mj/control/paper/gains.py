"""Controller gains of Section 4.1 as frozen dataclasses; override with ``dataclasses.replace``.

Sources: [4.1] Xia et al. (2020), Section 4.1. [C] a choice of this project where the paper
gives no value (docs/errata_control.md says why).
"""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class KinematicGains:
    """Velocity ESO (10)-(11), LOS (12) and kinematic law (13)."""

    k1: float = 1.75  # 1/s, ESO gain [4.1]
    lookahead: float = 2.772  # m, LOS look-ahead distance Delta [4.1]
    k2: float = 0.5  # 1/s, along-track gain [4.1]
    k3: float = 2.0  # 1/s, heading-error gain [4.1]

    def __post_init__(self):
        for name in ("k1", "lookahead", "k2", "k3"):
            v = getattr(self, name)
            if not v > 0.0:
                raise ValueError(f"{name} must be positive, got {v!r}")


@dataclasses.dataclass(frozen=True)
class ObserverGains:
    """Disturbance observers (24)-(26)."""

    k4: float = 2.5  # 1/s, surge [4.1]
    k5: float = 2.5  # 1/s, heave [4.1]
    k6: float = 2.5  # 1/s, pitch [4.1]


@dataclasses.dataclass(frozen=True)
class SlidingGains:
    """One modified integral terminal sliding-mode law, eqs. (28)-(31) or (35)-(38)."""

    c: float  # 1/s, integral gain c_u / c_q
    lam: float  # 1/s, initial-offset decay lambda_u / lambda_q
    mu: float  # 1/s, linear reaching gain mu_u / mu_q
    sigma: float  # terminal reaching gain sigma_u / sigma_q (units of s' per |s|^r)
    r: float  # terminal exponent r_u / r_q, 0 < r < 1


def _surge_default() -> SlidingGains:
    return SlidingGains(c=1.5, lam=1.0, mu=0.0001, sigma=0.0001, r=0.9)  # [4.1]


def _pitch_default() -> SlidingGains:
    return SlidingGains(c=0.15, lam=0.5, mu=10.0, sigma=10.0, r=0.9)  # [4.1]


@dataclasses.dataclass(frozen=True)
class AntiWindupGains:
    """The compensator of eq. (33); the paper prints no values [C, erratum 7]."""

    k: float = 1.0  # 1/s, decay rate of the auxiliary state varsigma [C]
    dead_zone: float = 0.01  # N, dead-zone radius vartheta (varsigma is in newtons) [C]


@dataclasses.dataclass(frozen=True)
class ProposedGains:
    """All gains of the proposed controller, Section 4.1."""

    kinematic: KinematicGains = KinematicGains()
    observer: ObserverGains = ObserverGains()
    surge: SlidingGains = dataclasses.field(default_factory=_surge_default)
    pitch: SlidingGains = dataclasses.field(default_factory=_pitch_default)
    anti_windup: AntiWindupGains = AntiWindupGains()


@dataclasses.dataclass(frozen=True)
class PIDAxisGains:
    """One PID loop on a velocity error."""

    kp: float
    ki: float
    kd: float


@dataclasses.dataclass(frozen=True)
class PIDGains:
    """Section 4.1's PID baseline: surge 25/0.01/0 (N per m/s), pitch 250/0.01/0 (N m per rad/s)."""

    kinematic: KinematicGains = KinematicGains()
    observer: ObserverGains = ObserverGains()
    surge: PIDAxisGains = PIDAxisGains(kp=25.0, ki=0.01, kd=0.0)  # [4.1]
    pitch: PIDAxisGains = PIDAxisGains(kp=250.0, ki=0.01, kd=0.0)  # [4.1]


@dataclasses.dataclass(frozen=True)
class SMCAxisGains:
    """One conventional sliding-mode law of Section 4.1 (sign function, linear integral)."""

    c: float  # 1/s
    lam: float  # 1/s
    mu: float  # 1/s
    sigma: float  # switching gain


@dataclasses.dataclass(frozen=True)
class SMCGains:
    """Section 4.1's SMC baseline."""

    kinematic: KinematicGains = KinematicGains()
    observer: ObserverGains = ObserverGains()
    surge: SMCAxisGains = SMCAxisGains(c=1.5, lam=1.0, mu=0.0001, sigma=0.0001)  # [4.1]
    pitch: SMCAxisGains = SMCAxisGains(c=0.15, lam=0.5, mu=8.0, sigma=1.0)  # [4.1]
