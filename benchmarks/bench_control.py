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
from xauv_mj.control.controllers import CONTROLLERS, ControlOptions, Measurement, make_controller
from xauv_mj.control.policy import ControllerPolicy
from xauv_mj.errors import DivergenceError
from xauv_mj.experiments import runner
from xauv_mj.tasks.base import CONTROL_TIMESTEP
from xauv_mj.vehicle.params import VehicleParams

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
    "nominal": "nominal",
    "case 1": "case1",
    "case 2": "case2",
    "case 3": "case3",
    "case 4": "case4",
    "case 5": "case5",
    "case 6": "case6",
    "case 7": "case7",
    "case 8, xi 0.5": "case8",
    "case 8, xi 1": "case8_xi1",
}


def _row(log) -> str:
    s = log.statistics()
    e = log["error"]
    settle = log["t"][np.argmax(e < 0.05)] if np.any(e < 0.05) else float("nan")
    return f"{100 * s['AVE']:8.3f} {100 * s['MAX']:8.3f} {100 * s['STDEV']:8.3f} {settle:8.1f}"


def _paper_run(task: str = "nominal", controller: str = "proposed", **kwargs):
    """The log of ``task`` on the paper plant through the runner (keywords of runner.run)."""
    return runner.run(task, controller, "paper", **kwargs).log


def _paper_run_at(control_timestep: float):
    """The nominal run on the paper plant with another control step (erratum 11)."""
    env = runner.make_environment(
        "nominal", "paper", environment_kwargs={"control_timestep": control_timestep}
    )
    return runner.run_episode(env, ControllerPolicy.for_environment(env, "proposed"))


def errata_table() -> None:
    """Closed-loop AVE/MAX/STDEV (cm, t >= 50 s) and settling time for each reading and case."""
    head = f"{'':46s} {'AVE cm':>8s} {'MAX cm':>8s} {'STD cm':>8s} {'t<5cm s':>8s}"
    for name in ("proposed", "smc"):
        print(f"\n{name}: Section 4.2 nominal run under each reading\n{head}")
        for label, opts in ERRATA_VARIANTS.items():
            print(f"{label:46s} {_row(_paper_run(controller=name, control_options=ControlOptions(**opts)))}")
    label = "proposed, E1+E2 as printed (plant + model)"
    try:
        print(f"{label:46s} {_row(_paper_run(params=VehicleParams.as_printed()))}")
    except DivergenceError as exc:
        print(f"{label:46s} diverged: {exc}")
    for name in CONTROLLERS:
        print(f"\n{name}: Table 2 and Section 4.3 cases\n{head}")
        for label, task in TABLE2.items():
            print(f"{label:46s} {_row(_paper_run(task, name))}")
    print(f"\nproposed, fin angles in degrees inside the cost (39) (unit-slip experiment)\n{head}")
    for label in ("nominal", "case 4", "case 8, xi 0.5", "case 8, xi 1"):
        log = _paper_run(TABLE2[label], control_options=ControlOptions(allocation_units="deg"))
        print(f"{label:46s} {_row(log)}")
    print()
    for dt in (0.01, 0.05):
        print(f"{f'E11 proposed, dt = {dt:g} s':46s} {_row(_paper_run_at(dt))}")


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
    log = _paper_run(time_limit=CONTROL_TIMESTEP * (args.steps - 1))
    n = log.n_steps
    meas = [
        Measurement(
            float(log["t"][k]), log["x"][k], log["z"][k], log["theta"][k], log["q"][k], log["fins"][k]
        )
        for k in range(n)
    ]
    taus = log["tau_qd"]
    us = log["u_hat"]
    out = {}

    for name in CONTROLLERS:
        c = make_controller(name)

        def replay(c=c):
            c.reset(meas[0])
            t0 = time.perf_counter()
            for m in meas:
                c.step(m)
            return (time.perf_counter() - t0) / n

        out[f"step_{name}_us"] = 1e6 * _best_of(replay, args.repeats)

    c = make_controller("proposed")

    def replay_with_measurement():
        c.reset(meas[0])
        t0 = time.perf_counter()
        for k in range(n):
            c.step(
                Measurement(
                    float(log["t"][k]), log["x"][k], log["z"][k], log["theta"][k], log["q"][k], log["fins"][k]
                )
            )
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

    print(f"control steps replayed: {n} (a {log['t'][-1]:.0f} s nominal run), median of {args.repeats}")
    for name in CONTROLLERS:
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
