"""Benchmark: one control step (controller + allocation) and PIQP against SLSQP for eq. (39).

Targets (issue 3): <= 50 us per control step; PIQP >= 10x faster than SLSQP, measured in the
same run. Inputs are recorded from a closed-loop run on the paper plant, so the solver sees the
fin requests of a real trajectory (including the saturated start-up).

    python benchmarks/bench_control.py [--seconds S]
    python benchmarks/bench_control.py --errata     # the closed-loop table of docs/errata_control.md
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from xauv_mj import tasks
from xauv_mj.control.paper.allocation import FinAllocator
from xauv_mj.control.paper.controllers import CONTROLLERS, Measurement, make_controller
from xauv_mj.control.registry import make_policy
from xauv_mj.errors import DivergenceError
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.simulate import run_episode, simulate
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

TABLE2 = ("nominal", "case1", "case2", "case3", "case4", "case5", "case6", "case7", "case8", "case8_xi1")


def paper_run(
    task: str = "nominal", controller: str = "proposed", *, environment_kwargs=None, **policy_kwargs
):
    """The log of a 150 s run of ``task`` on the paper plant (the loop every episode runs)."""
    env = tasks.load("paper", task, task_kwargs={"time_limit": 150.0}, environment_kwargs=environment_kwargs)
    return run_episode(env, make_policy(controller, env, **policy_kwargs))


def _row(log) -> str:
    s = log.statistics()
    e = log["error"]
    settle = log["t"][np.argmax(e < 0.05)] if np.any(e < 0.05) else float("nan")
    return f"{100 * s['AVE']:8.3f} {100 * s['MAX']:8.3f} {100 * s['STDEV']:8.3f} {settle:8.1f}"


def _as_printed_row() -> str:
    """E1 + E2: the plant and the controller's model both with the printed Table 1 values."""
    try:
        episode = Episode("nominal", "paper", "proposed", options={"params": VehicleParams.as_printed()})
        return _row(simulate(episode).log)
    except DivergenceError as exc:
        return f"diverged: {exc}"


def errata_table() -> None:
    """Closed-loop AVE/MAX/STDEV (cm, t >= 50 s) and settling time for each reading and case."""
    head = f"{'':46s} {'AVE cm':>8s} {'MAX cm':>8s} {'STD cm':>8s} {'t<5cm s':>8s}"
    for name in ("proposed", "smc"):
        print(f"\n{name}: Section 4.2 nominal run under each reading\n{head}")
        for label, opts in ERRATA_VARIANTS.items():
            print(f"{label:46s} {_row(paper_run(controller=name, **opts))}")
    print(f"{'proposed, E1+E2 as printed (plant + model)':46s} {_as_printed_row()}")
    for name in CONTROLLERS:
        print(f"\n{name}: Table 2 and Section 4.3 cases\n{head}")
        for task in TABLE2:
            print(f"{task:46s} {_row(paper_run(task, name))}")
    print(f"\nproposed, fin angles in degrees inside the cost (39) (unit-slip experiment)\n{head}")
    for task in ("nominal", "case4", "case8", "case8_xi1"):
        print(f"{task:46s} {_row(paper_run(task, allocation_units='deg'))}")
    print()
    for dt in (0.01, 0.05):
        log = paper_run(environment_kwargs={"control_timestep": dt})
        print(f"{f'E11 proposed, dt = {dt:g} s':46s} {_row(log)}")


def _per_item(run, items, repeats: int, setup=None) -> float:
    """Median over ``repeats`` of the time per item (us) of ``run(item)`` over ``items``;
    ``setup()`` runs untimed before each pass."""

    def once():
        if setup is not None:
            setup()
        t0 = time.perf_counter()
        for item in items:
            run(item)
        return (time.perf_counter() - t0) / len(items)

    return 1e6 * statistics.median(once() for _ in range(repeats))


def record_nominal(seconds: float) -> dict:
    """Measurements and allocation requests of the nominal run on the paper plant."""
    env = tasks.load("paper", "nominal", task_kwargs={"time_limit": seconds})
    log = run_episode(env, make_policy("proposed", env))
    fields = list(zip(*(log[k].tolist() for k in ("t", "x", "z", "theta", "q")), log["fins"]))
    return {
        "duration": float(log["t"][-1]),
        "fields": fields,  # (t, x, z, theta, q, fins) per step
        "measurements": [Measurement(t, x, z, theta, q, fins) for t, x, z, theta, q, fins in fields],
        "requests": list(zip(log["tau_qd"].tolist(), log["u_hat"].tolist())),
    }


def time_steps(rec: dict, repeats: int) -> dict:
    """One control step (controller + allocation) of each controller, us."""
    out = {}
    meas = rec["measurements"]
    for name in CONTROLLERS:
        c = make_controller(name)
        out[f"step_{name}_us"] = _per_item(c.step, meas, repeats, setup=lambda c=c: c.reset(meas[0]))
    c = make_controller("proposed")

    def build_and_step(f):
        c.step(Measurement(t=f[0], x=f[1], z=f[2], theta=f[3], q=f[4], fins=f[5]))

    out["step_with_measurement_us"] = _per_item(
        build_and_step, rec["fields"], repeats, setup=lambda: c.reset(meas[0])
    )
    return out


def _piqp_solve(alloc: FinAllocator, tau_qd: float, u: float) -> None:
    """The allocator's PIQP path alone, as it runs where a bound binds."""
    alloc._fill_linear(tau_qd, u)
    alloc._solve_piqp(u)


def time_allocation(pairs: list, repeats: int) -> dict:
    """The allocator (closed form where no bound binds, else PIQP), PIQP alone, the exact one-axis
    formula and SLSQP on the same requests, in the same run, us."""
    alloc = FinAllocator(xi=0.5)
    sub = pairs[:: max(1, len(pairs) // 500)]  # SLSQP is slow: 500 requests spread over the run
    n_piqp = 0
    for p in pairs:
        alloc.allocate(*p)
        n_piqp += alloc.last_piqp_status is not None
    out = {
        "allocate_us": _per_item(lambda p: alloc.allocate(*p), pairs, repeats),
        "piqp_share": n_piqp / len(pairs),
        "piqp_us": _per_item(lambda p: _piqp_solve(alloc, *p), pairs, repeats),
        "exact_us": _per_item(lambda p: alloc.allocate_exact(*p), pairs, repeats),
        "slsqp_us": _per_item(lambda p: alloc.allocate_slsqp(*p), sub, 3),
        "slsqp_default_ftol_us": _per_item(lambda p: alloc.allocate_slsqp(*p, ftol=1e-6), sub, 3),
        "n_requests": len(pairs),
        "n_slsqp": len(sub),
    }
    out["slsqp_over_piqp"] = out["slsqp_us"] / out["piqp_us"]
    out["max_objective_diff"] = max(
        abs(alloc.cost(alloc.allocate(t, u)[0], t, u) - alloc.cost(alloc.allocate_slsqp(t, u), t, u))
        for t, u in sub
    )
    return out


def report(out: dict, n: int, duration: float, repeats: int) -> None:
    print(f"control steps replayed: {n} (a {duration:.0f} s nominal run), median of {repeats}")
    for name in CONTROLLERS:
        us = out[f"step_{name}_us"]
        print(f"  {name:>8s} step (controller + allocation): {us:7.1f} us   target <= 50 us")
    print(f"  proposed step incl. building the Measurement: {out['step_with_measurement_us']:7.1f} us")
    print(f"allocation of eq. (39), xi = 0.5, {out['n_requests']} requests from the run:")
    print(
        f"  the allocator (closed form if interior): {out['allocate_us']:7.1f} us; "
        f"PIQP solved {100 * out['piqp_share']:.1f} % of the requests"
    )
    print(f"  PIQP dense (setup once, update+solve): {out['piqp_us']:7.1f} us")
    print(f"  exact one-axis formula (Python):       {out['exact_us']:7.1f} us")
    print(f"  scipy SLSQP ({out['n_slsqp']} requests):         {out['slsqp_us']:7.1f} us")
    print(f"  scipy SLSQP, default ftol 1e-6:        {out['slsqp_default_ftol_us']:7.1f} us")
    print(
        f"  SLSQP / PIQP = {out['slsqp_over_piqp']:.1f}x (ftol 1e-14), "
        f"{out['slsqp_default_ftol_us'] / out['piqp_us']:.1f}x (ftol 1e-6)   target >= 10x"
    )
    print(f"  max |J_piqp - J_slsqp(ftol 1e-14)| = {out['max_objective_diff']:.2e}")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=150.0, help="length of the nominal run to replay, s")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--errata", action="store_true", help="print the closed-loop errata table instead")
    args = ap.parse_args(argv)
    if args.errata:
        errata_table()
        return {}
    rec = record_nominal(args.seconds)
    out = time_steps(rec, args.repeats) | time_allocation(rec["requests"], args.repeats)
    report(out, len(rec["measurements"]), rec["duration"], args.repeats)
    return out


if __name__ == "__main__":
    main()
