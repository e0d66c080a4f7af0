"""Benchmark: one control step (controller + allocation) and PIQP against SLSQP for eq. (39).

Targets (issue 3): <= 50 us per control step; PIQP >= 10x faster than SLSQP, measured in the
same run. Inputs are recorded from a closed-loop run on the paper plant, so the solver sees the
fin requests of a real trajectory (including the saturated start-up).

    python benchmarks/bench_control.py [--steps N]
    python benchmarks/bench_control.py --errata     # the closed-loop table of docs/errata_control.md
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from xauv_mj.control.allocation import FinAllocator
from xauv_mj.control.controllers import ControlOptions, Measurement, make_controller
from xauv_mj.errors import DivergenceError
from xauv_mj.experiments.closed_loop import run_paper_closed_loop, steady_state_stats
from xauv_mj.vehicle.disturbances import disturbance_case
from xauv_mj.vehicle.params import VehicleParams

_DEG = np.pi / 180.0

ERRATA_VARIANTS = {
    "default (paper's reading)": {},
    "E5 f corrected": dict(f_los="corrected"),
    "E5 f printed, tol 0 (exact 0 branch only)": dict(f_tol=0.0),
    "E5 f printed, tol 1e-4 rad": dict(f_tol=1e-4),
    "E5 f printed, tol 1e-2 rad": dict(f_tol=1e-2),
    "E7 varsigma not fed back": dict(varsigma_coupling="none"),
    "E7 leaky dead zone in (33)": dict(awc_inner="leaky"),
    "E8 s(0) = 0 instead of z(0)": dict(s0="zero"),
    "DOBs fed measured fins": dict(dob_fins="measured"),
    "conditional surge integral (extension)": dict(surge_integral="conditional"),
    "conditional integral + f tol 1e-2": dict(surge_integral="conditional", f_tol=1e-2),
}

TABLE2 = {
    "nominal": (0, None, 0.5),
    "case 1": (1, None, 0.5),
    "case 2": (2, None, 0.5),
    "case 3": (3, None, 0.5),
    "case 4": (0, {1: 0.0}, 0.5),
    "case 5": (0, {1: 10 * _DEG}, 0.5),
    "case 6": (0, {1: 20 * _DEG}, 0.5),
    "case 7": (0, {1: 30 * _DEG}, 0.5),
    "case 8, xi 0.5": (0, {1: 0.0, 2: 0.0}, 0.5),
    "case 8, xi 1": (0, {1: 0.0, 2: 0.0}, 1.0),
}


def _row(c, log) -> str:
    s = steady_state_stats(log)
    e = log.position_error
    settle = log.t[np.argmax(e < 0.05)] if np.any(e < 0.05) else float("nan")
    return f"{100 * s.ave:8.3f} {100 * s.max:8.3f} {100 * s.stdev:8.3f} {settle:8.1f}"


def errata_table() -> None:
    """Closed-loop AVE/MAX/STDEV (cm, t >= 50 s) and settling time for each reading and case."""
    head = f"{'':46s} {'AVE cm':>8s} {'MAX cm':>8s} {'STD cm':>8s} {'t<5cm s':>8s}"
    for name in ("proposed", "smc"):
        print(f"\n{name}: Section 4.2 nominal run under each reading\n{head}")
        for label, opts in ERRATA_VARIANTS.items():
            c = make_controller(name, options=ControlOptions(**opts))
            print(f"{label:46s} {_row(c, run_paper_closed_loop(c))}")
    p = VehicleParams.as_printed()
    c = make_controller("proposed", params=p)
    try:
        print(
            f"{'proposed, E1+E2 as printed (plant + model)':46s} {_row(c, run_paper_closed_loop(c, params=p))}"
        )
    except DivergenceError as exc:
        print(f"{'proposed, E1+E2 as printed (plant + model)':46s} diverged: {exc}")
    for name in ("proposed", "pid", "smc"):
        print(f"\n{name}: Table 2 and Section 4.3 cases\n{head}")
        for label, (dist, stuck, xi) in TABLE2.items():
            c = make_controller(name, xi=xi, stuck_fins=stuck)
            log = run_paper_closed_loop(c, disturbance=disturbance_case(dist), stuck_fins=stuck)
            print(f"{label:46s} {_row(c, log)}")
    print(f"\nproposed, fin angles in degrees inside the cost (39) (unit-slip experiment)\n{head}")
    for label in ("nominal", "case 4", "case 8, xi 0.5", "case 8, xi 1"):
        dist, stuck, xi = TABLE2[label]
        c = make_controller(
            "proposed", xi=xi, stuck_fins=stuck, options=ControlOptions(allocation_units="deg")
        )
        print(f"{label:46s} {_row(c, run_paper_closed_loop(c, stuck_fins=stuck))}")
    print()
    for dt in (0.01, 0.05):
        c = make_controller("proposed", dt=dt)
        print(f"{f'E11 proposed, dt = {dt:g} s':46s} {_row(c, run_paper_closed_loop(c, dt=dt))}")


def _best_of(fn, repeats: int) -> float:
    """Median over ``repeats`` of one call of fn() that returns its own per-item time (s)."""
    return statistics.median(fn() for _ in range(repeats))


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=7501, help="control steps to replay (default: a 150 s run)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--errata", action="store_true", help="print the closed-loop errata table instead")
    args = ap.parse_args(argv)
    if args.errata:
        errata_table()
        return {}

    # record measurements and allocation requests from the nominal closed loop
    ctrl = make_controller("proposed")
    log = run_paper_closed_loop(ctrl, t_final=0.02 * (args.steps - 1))
    n = len(log.t)
    meas = [
        Measurement(float(log.t[k]), *log.states[k, :3], log.states[k, 5], log.applied_fins[k])
        for k in range(n)
    ]
    taus = log.diagnostics["tau_qd"]
    us = log.diagnostics["u_hat"]
    out = {}

    for name in ("proposed", "pid", "smc"):
        c = make_controller(name)

        def replay():
            c.reset(meas[0])
            t0 = time.perf_counter()
            for m in meas:
                c.step(m)
            return (time.perf_counter() - t0) / n

        out[f"step_{name}_us"] = 1e6 * _best_of(replay, args.repeats)

    c = make_controller("proposed")
    states = log.states

    def replay_with_measurement():
        c.reset(meas[0])
        t0 = time.perf_counter()
        for k in range(n):
            s = states[k]
            c.step(Measurement(float(log.t[k]), s[0], s[1], s[2], s[5], log.applied_fins[k]))
        return (time.perf_counter() - t0) / n

    out["step_with_measurement_us"] = 1e6 * _best_of(replay_with_measurement, args.repeats)

    # PIQP against SLSQP on the same requests, in the same run
    alloc = FinAllocator(xi=0.5)
    pairs = list(zip(taus.tolist(), us.tolist()))

    def piqp_run():
        t0 = time.perf_counter()
        for tau, u in pairs:
            alloc.allocate(tau, u)
        return (time.perf_counter() - t0) / len(pairs)

    def exact_run():
        t0 = time.perf_counter()
        for tau, u in pairs:
            alloc.allocate_exact(tau, u)
        return (time.perf_counter() - t0) / len(pairs)

    sub = pairs[:: max(1, len(pairs) // 500)]  # SLSQP is slow: 500 requests spread over the run

    def slsqp_run():
        t0 = time.perf_counter()
        for tau, u in sub:
            alloc.allocate_slsqp(tau, u)
        return (time.perf_counter() - t0) / len(sub)

    def slsqp_loose_run():
        t0 = time.perf_counter()
        for tau, u in sub:
            alloc.allocate_slsqp(tau, u, ftol=1e-6)
        return (time.perf_counter() - t0) / len(sub)

    out["piqp_us"] = 1e6 * _best_of(piqp_run, args.repeats)
    out["slsqp_default_ftol_us"] = 1e6 * _best_of(slsqp_loose_run, 3)
    out["exact_us"] = 1e6 * _best_of(exact_run, args.repeats)
    out["slsqp_us"] = 1e6 * _best_of(slsqp_run, 3)
    out["slsqp_over_piqp"] = out["slsqp_us"] / out["piqp_us"]
    # agreement on the sampled requests: objective difference
    dJ = max(
        abs(alloc.cost(alloc.allocate(t, u)[0], t, u) - alloc.cost(alloc.allocate_slsqp(t, u), t, u))
        for t, u in sub
    )
    out["max_objective_diff"] = dJ

    print(f"control steps replayed: {n} (a {log.t[-1]:.0f} s nominal run), median of {args.repeats}")
    for name in ("proposed", "pid", "smc"):
        print(
            f"  {name:>8s} step (controller + allocation): {out[f'step_{name}_us']:7.1f} us   target <= 50 us"
        )
    print(f"  proposed step incl. building the Measurement: {out['step_with_measurement_us']:7.1f} us")
    print(f"allocation of eq. (39), xi = 0.5, {len(pairs)} requests from the run:")
    print(f"  PIQP dense (setup once, update+solve): {out['piqp_us']:7.1f} us")
    print(f"  exact one-axis formula (Python):       {out['exact_us']:7.1f} us")
    print(f"  scipy SLSQP ({len(sub)} requests):         {out['slsqp_us']:7.1f} us")
    print(f"  scipy SLSQP, default ftol 1e-6:        {out['slsqp_default_ftol_us']:7.1f} us")
    print(
        f"  SLSQP / PIQP = {out['slsqp_over_piqp']:.1f}x (ftol 1e-14), "
        f"{out['slsqp_default_ftol_us'] / out['piqp_us']:.1f}x (ftol 1e-6)   target >= 10x"
    )
    print(f"  max |J_piqp - J_slsqp(ftol 1e-14)| = {dJ:.2e}")
    return out


if __name__ == "__main__":
    main()
