"""Where results go: one default root for every command, ignored by git; and what a log's
metadata says of its episode."""

from pathlib import Path

import pytest

from xauv_mj import cli
from xauv_mj.experiments import files
from xauv_mj.experiments import montecarlo as mc
from xauv_mj.experiments.episode import Episode
from xauv_mj.experiments.simulate import simulate

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(
    "argv", [["run", "nominal"], ["demo"], ["reproduce"], ["compare", "nominal"], ["conditions"]]
)
def test_every_command_writes_under_the_one_output_root_by_default(argv):
    out = Path(cli.build_parser().parse_args(argv).out)
    assert out.parts[0] == files.OUTPUT_ROOT


def test_the_monte_carlo_default_is_a_folder_of_the_task_under_the_root():
    assert Path(mc.DEFAULT_OUT).parts == (files.OUTPUT_ROOT, "montecarlo")


def test_git_ignores_the_output_root_but_its_readme():
    ignored = (ROOT / ".gitignore").read_text().splitlines()
    assert f"{files.OUTPUT_ROOT}/*" in ignored and f"!{files.OUTPUT_ROOT}/README.md" in ignored


def test_a_fault_tasks_log_describes_its_fault():
    log = simulate(Episode("fin_jam", "paper", "auto", duration=61.0), record="log").log
    assert log.meta["description"] == "fin 1 jams at t = 60 s at whatever angle it has (unannounced)"
    assert log.meta["faults"] == [{"kind": "jam", "time": 60.0, "fin": 1, "value": 1.0}]
    assert "no fault" not in str(log.meta)
