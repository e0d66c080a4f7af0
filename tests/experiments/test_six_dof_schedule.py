"""The 6-DOF section's scheduling: episodes started longest first, results in the specs' order."""

import concurrent.futures as futures

from xauv_mj.experiments.reproduction import six_dof


class _RecordingPool:
    """An executor that runs nothing: it records the order of submission and returns done futures."""

    def __init__(self):
        self.submitted = []

    def submit(self, fn, args):
        self.submitted.append(args[1])
        done = futures.Future()
        done.set_result(args[1]["time_limit"])
        return done


def test_runs_start_longest_first_and_return_in_the_specs_order():
    """Costs: the simulated time, 1.7 times over inverted: 600 s inverted (1020), 600 s (600),
    150 s (150), 100 s inverted (170), 100 s (100). Started in that cost order, the ties in the
    specs' order (a stable sort); the futures come back in the specs' order."""
    specs = [
        {"time_limit": 100.0},
        {"time_limit": 150.0},
        {"time_limit": 100.0, "inverted": True},
        {"time_limit": 600.0},
        {"time_limit": 100.0, "tag": "second"},
        {"time_limit": 600.0, "inverted": True},
    ]
    pool = _RecordingPool()
    results = six_dof._submit_runs(pool, "cache", specs)
    assert pool.submitted == [specs[i] for i in (5, 3, 2, 1, 0, 4)]
    assert [f.result() for f in results] == [s["time_limit"] for s in specs]


def test_one_job_is_one_thread_of_this_process_and_more_are_processes():
    with six_dof.worker_pool(1) as one, six_dof.worker_pool(2) as two:
        assert isinstance(one, futures.ThreadPoolExecutor)
        assert isinstance(two, futures.ProcessPoolExecutor)
        assert one.submit(sum, [1, 2]).result() == 3


def test_the_grid_is_the_map_decided_runs_then_the_fixed_ones():
    """grid_specs keeps its order (the report's): the map's singles and pairs, then the rest; the
    fixed part does not read the map (16 runs in full, the nominal and case-2 ones in --quick)."""
    rows = [
        {"stuck": {"1": 10.0}, "speed": 1.0, "feasible": True, "branch": "upright"},
        {"stuck": {"1": 30.0}, "speed": 1.0, "feasible": True, "branch": "inverted"},
        {"stuck": {"1": 0.0, "2": 15.0}, "speed": 1.0, "feasible": True, "branch": "upright"},
        {"stuck": {"1": 30.0, "2": 30.0}, "speed": 1.0, "feasible": False},
        {"stuck": {"1": 10.0}, "speed": 1.5, "feasible": True, "branch": "upright"},
    ]
    decided = six_dof.map_specs(rows, quick=False)
    assert [s["stuck"] for s in decided] == [{"1": 10.0}, {"1": 30.0}, {"1": 0.0, "2": 15.0}]
    assert [s.get("inverted", False) for s in decided] == [False, True, False]
    assert six_dof.grid_specs(rows, False) == decided + six_dof.fixed_specs(False)
    assert len(six_dof.fixed_specs(False)) == 16
    assert [s.get("disturbance") for s in six_dof.fixed_specs(True)] == [0, 2]
