"""Numbers computed from episode logs, and the claims of Section 4 decided from them.

The steady-state statistics are :func:`xauv_mj.experiments.logs.steady_state_statistics`; this
module adds the effort, chattering, transient and estimation measures the claims need.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from xauv_mj.control.paper.controllers import CONTROLLERS
from xauv_mj.experiments.logs import steady_state_statistics
from xauv_mj.experiments.reproduction.scenarios import Run, sweep_angles
from xauv_mj.tasks.scenarios import STEADY_STATE_START, Scenario

Log = Mapping[str, np.ndarray]
_SMALL_ERROR = 0.02  # (Meters) "tracks well": a steady-state mean error below 2 cm
_THRUST_MAX = 6.48  # (Newtons) Remark 1's thrust limit, the claim's own number
_FIN_MAX_DEG = 30.0  # (Degrees) Remark 1's fin limit


def effort(log: Log) -> dict[str, float]:
    """Fin effort (integral of delta^T delta dt, rad^2 s) and thrust energy (integral |X_T u| dt, J)."""
    t = np.asarray(log["t"])
    fins = np.asarray(log["fins"])
    fin_effort = float(np.trapezoid(np.sum(fins * fins, axis=1), t))
    energy = float(np.trapezoid(np.abs(np.asarray(log["thrust"]) * np.asarray(log["u"])), t))
    return {"fin_effort": fin_effort, "thrust_energy": energy}


def total_variation(x: np.ndarray, t: np.ndarray, start: float = STEADY_STATE_START) -> float:
    """Mean absolute rate of change over t >= start: a chattering index (units/s)."""
    sel = np.asarray(t) >= start
    x, t = np.asarray(x)[sel], np.asarray(t)[sel]
    if x.ndim == 1:
        x = x[:, None]
    return float(np.sum(np.abs(np.diff(x, axis=0))) / max(t[-1] - t[0], 1e-9))


def transient_iae(log: Log, end: float = STEADY_STATE_START) -> float:
    """Integral of the absolute position error over the transient t <= end, m s."""
    t = np.asarray(log["t"])
    sel = t <= end
    return float(np.trapezoid(np.asarray(log["error"])[sel], t[sel]))


def rms_after(a: np.ndarray, b: np.ndarray, t: np.ndarray, start: float = STEADY_STATE_START) -> float:
    """RMS of a - b for t >= start."""
    sel = np.asarray(t) >= start
    d = np.asarray(a)[sel] - np.asarray(b)[sel]
    return float(np.sqrt(np.mean(d * d)))


@dataclasses.dataclass(frozen=True)
class Claim:
    """One statement of the paper's Section 4, with the number that decides it."""

    section: str
    text: str
    measure: str
    value: str
    confirmed: bool


def claims(
    results: Mapping[str, Log], scenarios: Mapping[str, Scenario], plant: str = "paper"
) -> list[Claim]:
    """Every claim of Section 4, each decided from the runs on one plant."""

    def log(role: str, controller: str = "proposed") -> Log:
        return results[Run(scenarios[role], controller, plant).key]

    return _claims_nominal(log) + _claims_disturbance(log) + _claims_stuck(log, sweep_angles(scenarios))


def _claims_nominal(log) -> list[Claim]:
    """Section 4.2: the three controllers on the nominal run."""
    nominal = {c: log("nominal", c) for c in CONTROLLERS}
    ss = {c: steady_state_statistics(nominal[c]) for c in CONTROLLERS}
    worst = max(ss[c]["AVE"] for c in CONTROLLERS)
    start = float(nominal["proposed"]["error"][0])
    iae = {c: transient_iae(nominal[c]) for c in CONTROLLERS}
    out = [
        Claim(
            "4.2",
            "All three controllers regulate the AUV to the desired trajectory.",
            "largest steady-state mean error of the three < 10% of the initial offset",
            f"{100 * worst:.2f} cm of {100 * start:.0f} cm",
            worst < 0.1 * start,
        ),
        Claim(
            "4.2",
            "The proposed controller shows the best transient performance.",
            "smallest integral of |error| over t <= 50 s",
            ", ".join(f"{c} {iae[c]:.2f} m s" for c in CONTROLLERS),
            min(iae, key=iae.get) == "proposed",
        ),
    ]
    for stat in ("AVE", "MAX", "STDEV"):
        out.append(
            Claim(
                "4.2",
                f"The proposed controller has the smallest steady-state {stat} error.",
                f"steady-state {stat} of the position error, t >= 50 s",
                ", ".join(f"{c} {100 * ss[c][stat]:.3f} cm" for c in CONTROLLERS),
                min(CONTROLLERS, key=lambda c: ss[c][stat]) == "proposed",
            )
        )
    return out + _claims_proposed(nominal)


def _claims_proposed(nominal: Mapping[str, Log]) -> list[Claim]:
    """Section 4.2: chattering, input limits and velocity estimates of the proposed controller."""
    tv = {c: total_variation(nominal[c]["fins_cmd"], nominal[c]["t"]) for c in ("proposed", "smc")}
    p = nominal["proposed"]
    thr = float(np.max(np.abs(p["thrust"])))
    fin = float(np.max(np.abs(p["fins_cmd"])))
    fin_measured = float(np.max(np.abs(p["fins"])))
    eu = rms_after(p["u_hat"], p["u"], p["t"])
    ew = rms_after(p["w_hat"], p["w"], p["t"])
    return [
        Claim(
            "4.2",
            "Compared with SMC the proposed controller is free of chattering.",
            "mean |d delta_cmd/dt| summed over fins, t >= 50 s (rad/s)",
            f"proposed {tv['proposed']:.4f}, smc {tv['smc']:.4f}",
            tv["proposed"] < tv["smc"],
        ),
        Claim(
            "4.2",
            "The control inputs stay within their valid range.",
            "max |X_T| <= 6.48 N and max |delta command| <= 30 deg",
            f"{thr:.3f} N, {math.degrees(fin):.3f} deg (measured fin angle {math.degrees(fin_measured):.3f} deg)",
            thr <= _THRUST_MAX + 1e-9 and fin <= math.radians(_FIN_MAX_DEG) + 1e-9,
        ),
        Claim(
            "4.2",
            "The ESOs estimate u and w with small errors.",
            "RMS estimate error for t >= 50 s < 0.01 m/s",
            f"u {1000 * eu:.3f} mm/s, w {1000 * ew:.3f} mm/s",
            max(eu, ew) < 0.01,
        ),
    ]


def _claims_disturbance(log) -> list[Claim]:
    """Section 4.3: disturbance cases 1-3."""
    dist = {k: log(f"case{k}") for k in (1, 2, 3)}
    dss = {k: steady_state_statistics(dist[k]) for k in dist}

    def dob_error(k: int) -> float:
        return max(rms_after(dist[k][n + "_hat"], dist[k][n], dist[k]["t"]) for n in ("d_u", "d_q"))

    def disturbance_rms(k: int) -> float:
        return max(rms_after(dist[k][n], 0 * dist[k][n], dist[k]["t"]) for n in ("d_u", "d_q"))

    dob = {k: dob_error(k) for k in dist}
    return [
        Claim(
            "4.3",
            "Under disturbance cases 1-3 the controller still tracks well.",
            "largest steady-state mean error < 0.02 m",
            ", ".join(f"case {k} {100 * dss[k]['AVE']:.3f} cm" for k in dss),
            max(d["AVE"] for d in dss.values()) < _SMALL_ERROR,
        ),
        Claim(
            "4.3",
            "Tracking accuracy degrades as the disturbance becomes more complicated.",
            "steady-state mean error grows from case 1 to 2 to 3",
            " < ".join(f"{100 * dss[k]['AVE']:.3f}" for k in (1, 2, 3)) + " cm",
            dss[1]["AVE"] < dss[2]["AVE"] < dss[3]["AVE"],
        ),
        Claim(
            "4.3",
            "The disturbance observers estimate the disturbances with small errors.",
            "RMS of (d_hat - d) for d_u and d_q, t >= 50 s, < 20% of the disturbance's RMS",
            ", ".join(f"case {k} {dob[k]:.4f}" for k in dob),
            all(dob[k] < 0.2 * disturbance_rms(k) for k in dob),
        ),
    ]


def _claims_stuck(log, angles: list[int]) -> list[Claim]:
    """Section 4.4: one stuck fin (cases 4-7 and the sweep)."""
    cases = {c: log(f"case{c}") for c in (4, 5, 6, 7)}
    css = {c: steady_state_statistics(cases[c])["AVE"] for c in cases}
    sweep_ss = [steady_state_statistics(log(f"sweep{a:+d}"))["AVE"] for a in angles]
    tv_nom = total_variation(log("nominal")["fins"], log("nominal")["t"], start=0.0)
    tv_stuck = min(total_variation(cases[c]["fins"], cases[c]["t"], start=0.0) for c in cases)
    out = [
        Claim(
            "4.4",
            "With one fin stuck (cases 4-7) the controller still tracks well.",
            "largest steady-state mean error < 0.02 m",
            ", ".join(f"case {c} {100 * v:.3f} cm" for c, v in css.items()),
            max(css.values()) < _SMALL_ERROR,
        ),
        Claim(
            "4.4",
            "Over stuck angles in [-30, 30] deg tracking errors stay small.",
            f"largest steady-state mean error over {len(angles)} angles < 0.02 m",
            f"{100 * max(sweep_ss):.3f} cm at {angles[int(np.argmax(sweep_ss))]:+d} deg",
            max(sweep_ss) < _SMALL_ERROR,
        ),
        Claim(
            "4.4",
            "With a stuck fin the other fins move more than in the nominal run.",
            "mean |d delta/dt| over the run, smallest of cases 4-7 vs nominal (rad/s)",
            f"{tv_stuck:.4f} vs {tv_nom:.4f}",
            tv_stuck > tv_nom,
        ),
    ]
    return out + _claims_case8(log, max(css.values()))


def _claims_case8(log, worst_one_fin: float) -> list[Claim]:
    """Section 4.4: two stuck fins (case 8) with xi = 0.5 and xi = 1."""
    c8 = {0.5: log("case8"), 1.0: log("case8_xi1")}
    c8ss = {xi: steady_state_statistics(c8[xi])["AVE"] for xi in c8}
    e8 = {xi: effort(c8[xi])["fin_effort"] for xi in c8}
    return [
        Claim(
            "4.4",
            "Two stuck fins (case 8, xi = 0.5) degrade tracking compared with cases 4-7.",
            "steady-state mean error of case 8 > the largest of cases 4-7",
            f"{100 * c8ss[0.5]:.3f} cm vs {100 * worst_one_fin:.3f} cm",
            c8ss[0.5] > worst_one_fin,
        ),
        Claim(
            "4.4",
            "xi = 1 greatly improves case 8 over xi = 0.5.",
            "steady-state mean error at xi = 1 below half of that at xi = 0.5",
            f"{100 * c8ss[1.0]:.3f} cm vs {100 * c8ss[0.5]:.3f} cm",
            c8ss[1.0] < 0.5 * c8ss[0.5],
        ),
        Claim(
            "4.4",
            "xi = 1 moves the fins harder and costs more energy.",
            "fin effort integral delta^T delta dt, xi = 1 vs xi = 0.5",
            f"{e8[1.0]:.3f} vs {e8[0.5]:.3f} rad^2 s",
            e8[1.0] > e8[0.5],
        ),
    ]
