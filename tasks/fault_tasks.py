"""Tasks with faults that strike during the run, unannounced: fin jam, runaway, lift loss, thrust loss, DVL failure.

Each runs the paper's nominal sinusoid (Section 4.2) and takes every task's options (xauv_mj/tasks/common.py)
plus its own:

- ``fault_time`` (s, default 60): when the fault strikes; ``"random"`` draws it uniformly in
  [30 s, 0.8 time limit] from the task's random state at every episode (Monte Carlo runs pass
  ``random=seed``; Gymnasium's ``reset(seed=...)`` reseeds it);
- ``fin`` (1..4, fin tasks): the faulty fin.

The scenario holds no stuck fins: the controller is not told (a detector must find the fault).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from xauv_mj.errors import check_fin_number
from xauv_mj.vehicle.faults import Fault, check_fault_time

DEFAULT_FAULT_TIME = 60.0  # s, the fin 1 jam "at t = 60 s"
_RANDOM_FAULT_START = 30.0  # s, earliest drawn fault time: the start transient has settled
_DVL_DROPOUTS = 4  # intermittent DVL dropouts before the permanent failure
_DVL_DROPOUT_SECONDS = (0.5, 3.0)  # s, range of a dropout's length (bottom lock lost, then regained)
_DVL_DROPOUT_WINDOW = (10.0, 55.0)  # s, when the dropouts start
DVL = "dvl"  # the schedule kind of the DVL failure (no actuator fault)


def dvl_outages(fail_time: float, rng: np.random.RandomState) -> tuple[tuple[float, float], ...]:
    """Intermittent dropouts drawn from ``rng`` before ``fail_time``, then the permanent failure."""
    lo, hi = _DVL_DROPOUT_WINDOW
    starts = np.sort(rng.uniform(lo, min(hi, fail_time), _DVL_DROPOUTS)) if fail_time > lo else []
    lengths = rng.uniform(*_DVL_DROPOUT_SECONDS, len(starts))
    out = [(float(s), float(min(s + d, fail_time))) for s, d in zip(starts, lengths) if s < fail_time]
    return (*out, (float(fail_time), float("inf")))


@dataclasses.dataclass(frozen=True)
class FaultSchedule:
    """The fault an episode of a fault task strikes: its kind (a :data:`~xauv_mj.vehicle.faults.FAULT_KINDS`
    entry, or :data:`DVL`), its time (s, or ``"random"``), fin and value (xauv_mj/vehicle/faults.py)."""

    kind: str
    time: float | str
    fin: int = 1
    value: float = 1.0

    def check(self, time_limit: float) -> FaultSchedule:
        """The schedule if it fits an episode of ``time_limit`` (s); else ValueError naming the value."""
        check_fin_number(self.fin)
        if isinstance(self.time, str):
            if self.time != "random":
                raise ValueError(f"fault_time must be a number (s) or 'random', got {self.time!r}")
            if 0.8 * time_limit <= _RANDOM_FAULT_START:
                raise ValueError(
                    f"fault_time='random' draws in [{_RANDOM_FAULT_START:g}, 0.8 time_limit] s and needs a "
                    f"time_limit above {_RANDOM_FAULT_START / 0.8:g} s, got time_limit={time_limit!r}"
                )
        else:
            check_fault_time(self.time, time_limit)
        return self

    def draw(self, rng: np.random.RandomState, time_limit: float):
        """(faults, DVL outages) of one episode: the fault time drawn from ``rng`` if random, then
        (DVL failure) the dropouts before it."""
        t = self.time
        if t == "random":
            t = float(rng.uniform(_RANDOM_FAULT_START, 0.8 * time_limit))
        if self.kind == DVL:
            return (), dvl_outages(t, rng)
        return (Fault(self.kind, t, self.fin, self.value),), ()


# name: (kind, value, description, default sensors)
FAULT_TASKS = {
    "fin_jam": ("jam", 1.0, "fin 1 jams at t = 60 s at whatever angle it has (unannounced)", "ideal"),
    "fin_runaway": (
        "runaway",
        1.0,
        "fin 1 runs away to +30 deg hard-over at t = 60 s (unannounced)",
        "ideal",
    ),
    "fin_loss": ("loss", 0.5, "fin 1 loses half its lift at t = 60 s (unannounced)", "ideal"),
    "thrust_loss": (
        "thrust_loss",
        0.5,
        "the thruster loses half its thrust at t = 60 s (unannounced)",
        "ideal",
    ),
    "dvl_failure": (
        DVL,
        0.0,
        "realistic sensors; the DVL drops out 4 times, then fails for good at t = 60 s",
        "realistic",
    ),
}
FIN_FAULT_KINDS = ("jam", "runaway", "loss")  # the kinds that strike a fin (the ``fin`` option)


def fault_options(kind: str) -> dict:
    """The options of a fault task of ``kind`` and their defaults: ``fault_time`` and, for a fin
    fault, ``fin``."""
    return {"fault_time": DEFAULT_FAULT_TIME, **({"fin": 1} if kind in FIN_FAULT_KINDS else {})}
