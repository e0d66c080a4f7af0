"""Cost of one physics step: bare mj_step against the full hydrodynamic step, same model.

Run: ``python benchmarks/bench_physics.py``. Prints microseconds per physics step for both
variants and the ratio full / bare (issue target: <= 4x). "full" is one step(n) call;
"per ctrl" calls step(4) once per 0.02 s control step with set_control in between, as
dm_control's Environment does, and includes each call's fixed cost. Both runs start from the same
cruising state with the same controls; the bare run has no hydrodynamics, so it drifts away from
the cruise, which does not change MuJoCo's cost per step. ``--stuck`` adds a row per variant
with fin 1 stuck at 10 deg (case 5): a locked fin is held in every physics step.
"""

from __future__ import annotations

import argparse
import math
import time

import mujoco

from xauv_mj.vehicle.disturbances import case2
from xauv_mj.vehicle.physics import VARIANTS, load_physics

_START = [0.0, 10.0, 0.05, 1.5, 0.05, 0.01]  # [x, z, theta, u, w, q], paper frame
_CONTROL = [3.0, -0.1, 0.1, -0.1, 0.1]  # thrust N, fins rad


def _best_of(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        best = min(best, fn())
    return best


def bench(variant: str, n: int, repeats: int, **kwargs) -> tuple[float, float, float]:
    """(bare, full, full with step(4) per control step) in us per physics step for ``variant``."""
    physics = load_physics(variant, **kwargs)
    m, d = physics.model.ptr, physics.data.ptr

    def bare() -> float:
        physics.set_planar_state(_START)
        physics.set_control(_CONTROL)
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, n)
        return (time.perf_counter() - t0) / n * 1e6

    def full() -> float:
        physics.set_planar_state(_START)
        physics.set_control(_CONTROL)
        t0 = time.perf_counter()
        physics.step(n)
        return (time.perf_counter() - t0) / n * 1e6

    def per_control() -> float:
        physics.set_planar_state(_START)
        t0 = time.perf_counter()
        for _ in range(n // 4):
            physics.set_control(_CONTROL)
            physics.step(4)
        return (time.perf_counter() - t0) / (4 * (n // 4)) * 1e6

    return _best_of(bare, repeats), _best_of(full, repeats), _best_of(per_control, repeats)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=20000, help="physics steps per timing run")
    ap.add_argument("--repeats", type=int, default=5, help="timing runs; the fastest is reported")
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    ap.add_argument("--stuck", action="store_true", help="add rows with fin 1 stuck at 10 deg")
    args = ap.parse_args()
    print(f"mujoco {mujoco.__version__}; {args.n} steps, best of {args.repeats}")
    print(f"{'variant':28s} {'bare us':>8s} {'full us':>8s} {'ratio':>6s} {'per ctrl':>9s} {'ratio':>6s}")
    for variant in args.variants:
        rows = [("", {}), (" + case-2 disturbance", {"disturbance": case2})]
        if args.stuck:
            rows.append((" + fin 1 stuck", {"stuck_fins": {1: math.radians(10.0)}}))
        for label, kw in rows:
            b, f, c = bench(variant, args.n, args.repeats, **kw)
            print(f"{variant + label:28s} {b:8.2f} {f:8.2f} {f / b:6.2f} {c:9.2f} {c / b:6.2f}")


if __name__ == "__main__":
    main()
