"""Tasks with faults that strike during the run, unannounced: fin jam, runaway, lift loss, thrust loss, DVL failure.

Each runs the paper's nominal sinusoid (Section 4.2) and takes the shared keywords (time_limit,
random, observe_velocities, trajectory, params, environment_kwargs, sensors, current, uncertainty,
fin_stall) plus its own:

- ``fault_time`` (s, default 60): when the fault strikes; ``"random"`` draws it uniformly in
  [30 s, 0.8 time limit] from the task's seed (Monte Carlo runs pass ``random=seed``);
- ``fin`` (1..4, fin tasks): the faulty fin.

The scenario holds no stuck fins: the controller is not told (a detector must find the fault).
"""

from __future__ import annotations

import numpy as np

from xauv_mj.errors import check_fin_number
from xauv_mj.tasks.scenarios import SCENARIOS, Scenario, with_conditions
from xauv_mj.vehicle.faults import Fault, check_fault_time

DEFAULT_FAULT_TIME = 60.0  # s, the fin 1 jam "at t = 60 s"
_RANDOM_FAULT_START = 30.0  # s, earliest drawn fault time: the start transient has settled
_DVL_DROPOUTS = 4  # intermittent DVL dropouts before the permanent failure
_DVL_DROPOUT_SECONDS = (0.5, 3.0)  # s, range of a dropout's length (bottom lock lost, then regained)
_DVL_DROPOUT_WINDOW = (10.0, 55.0)  # s, when the dropouts start


def _random_state(random) -> np.random.RandomState:
    return random if isinstance(random, np.random.RandomState) else np.random.RandomState(random)


def _fault_time(fault_time, time_limit: float, rng: np.random.RandomState) -> float:
    if isinstance(fault_time, str):
        if fault_time != "random":
            raise ValueError(f"fault_time must be a number (s) or 'random', got {fault_time!r}")
        latest = 0.8 * time_limit
        if latest <= _RANDOM_FAULT_START:
            raise ValueError(
                f"fault_time='random' draws in [{_RANDOM_FAULT_START:g}, 0.8 time_limit] s and needs a "
                f"time_limit above {_RANDOM_FAULT_START / 0.8:g} s, got time_limit={time_limit!r}"
            )
        return float(rng.uniform(_RANDOM_FAULT_START, latest))
    return fault_time


def dvl_outages(fail_time: float, rng: np.random.RandomState) -> tuple[tuple[float, float], ...]:
    """Intermittent dropouts drawn from ``rng`` before ``fail_time``, then the permanent failure."""
    lo, hi = _DVL_DROPOUT_WINDOW
    starts = np.sort(rng.uniform(lo, min(hi, fail_time), _DVL_DROPOUTS)) if fail_time > lo else []
    lengths = rng.uniform(*_DVL_DROPOUT_SECONDS, len(starts))
    out = [(float(s), float(min(s + d, fail_time))) for s, d in zip(starts, lengths) if s < fail_time]
    return (*out, (float(fail_time), float("inf")))


def register_fault_tasks(suite, make_environment) -> None:
    """Add fin_jam, fin_runaway, fin_loss, thrust_loss and dvl_failure to ``suite`` (tag 'fault')."""
    nominal: Scenario = SCENARIOS["nominal"]

    def build(kind, value, doc, default_sensors="ideal", default_fin=1):
        def factory(
            fault_time=DEFAULT_FAULT_TIME,
            fin=default_fin,
            time_limit=None,
            random=None,
            observe_velocities=False,
            trajectory=None,
            params=None,
            environment_kwargs=None,
            sensors=default_sensors,
            current=None,
            uncertainty=None,
            fin_stall=None,
            scenery=True,
        ):
            rng = _random_state(random)
            limit = nominal.time_limit if time_limit is None else time_limit
            t_f = _fault_time(fault_time, limit, rng)
            faults, outages = (), ()
            if kind == "dvl":
                outages = dvl_outages(check_fault_time(t_f, limit), rng)
            else:
                faults = (Fault(kind, t_f, check_fin_number(fin), value),)
            return make_environment(
                with_conditions(nominal, current=current, uncertainty=uncertainty, fin_stall=fin_stall),
                time_limit=time_limit,
                random=rng,
                observe_velocities=observe_velocities,
                trajectory=trajectory,
                params=params,
                environment_kwargs=environment_kwargs,
                sensors=sensors,
                faults=faults,
                dvl_outages=outages,
                scenery=scenery,
            )

        factory.__doc__ = doc
        return factory

    tasks = {
        "fin_jam": build("jam", 1.0, "fin 1 jams at t = 60 s at whatever angle it has (unannounced)"),
        "fin_runaway": build(
            "runaway", 1.0, "fin 1 runs away to +30 deg hard-over at t = 60 s (unannounced)"
        ),
        "fin_loss": build("loss", 0.5, "fin 1 loses half its lift at t = 60 s (unannounced)"),
        "thrust_loss": build(
            "thrust_loss", 0.5, "the thruster loses half its thrust at t = 60 s (unannounced)"
        ),
        "dvl_failure": build(
            "dvl",
            0.0,
            "realistic sensors; the DVL drops out 4 times, then fails for good at t = 60 s",
            "realistic",
        ),
    }
    for name, factory in tasks.items():
        factory.__name__ = factory.__qualname__ = name
        suite.add("fault")(factory)
