"""The --quick reproduction: every figure and the report exist, numbers are finite, claims come from runs."""

import json
import math
import pathlib
import re

import numpy as np
import pytest

from xauv_mj.experiments import executor
from xauv_mj.experiments.reproduction import reproduce
from xauv_mj.experiments.reproduction.claims import claims
from xauv_mj.experiments.reproduction.report import write_report
from xauv_mj.experiments.reproduction.scenarios import Run, paper_runs, paper_scenarios, with_horizontal


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduction")
    result = reproduce(out, jobs=2, quick=True, progress=False)
    return out, result


def test_every_figure_and_the_report_exist(quick):
    out, result = quick
    figures = [pathlib.Path(f) for f in result["figures"]]
    # 20 figures: Figs. 4-23 grouped as in make_figures, the xi trade-off and four plant overlays;
    # 2 more of the 6-DOF fault section (the quick map has no pairs, so no pairs figure).
    assert len(figures) == 22
    for f in figures:
        assert f.exists() and f.stat().st_size > 10_000, f  # a PNG with axes and lines, not an empty canvas
    report = (out / "REPORT.md").read_text()
    for heading in (
        "## Claims of Section 4",
        "## Paper model against rigid-body physics",
        "## The xi trade-off",
        "## Errata, measured on the closed loop (paper ODE)",
        "## 6-DOF faults: the trim map and the trim-scheduled controller",
    ):
        assert heading in report
    for f in figures:
        assert f.name in report  # every figure is linked from the report


def test_numbers_in_the_report_are_finite(quick):
    out, _ = quick
    report = (out / "REPORT.md").read_text()
    assert not re.search(r"\bnan\b|\binf\b", report, re.IGNORECASE)
    claims = json.loads((out / "claims.json").read_text())
    assert len(claims) == 17
    for c in claims:
        assert isinstance(c["confirmed"], bool)
        numbers = [float(x) for x in re.findall(r"-?\d+\.\d+", c["value"])]
        assert numbers and all(math.isfinite(x) for x in numbers), c


def test_claims_are_computed_from_the_runs(quick, tmp_path):
    """Doctor one cached episode: the verdict that depends on it must flip when re-rendered."""
    out, _ = quick
    scenarios = paper_scenarios(quick=True)
    key = Run(scenarios["nominal"], "pid", "paper").key
    assert (out / "cache" / f"{key}.npz").is_file()  # one entry per episode, named by it
    store = executor.Store(out / "cache", compress=False)
    results = {r.key: with_horizontal(store.load(r.episode)) for r in paper_runs(scenarios)}
    before = {c.text: c.confirmed for c in claims(results, scenarios)}
    doctored = dict(results[key])
    doctored["error"] = np.asarray(doctored["error"]) * 1e-3  # PID now tracks a thousand times better
    results[key] = doctored
    after = {c.text: c.confirmed for c in claims(results, scenarios)}
    claim = "The proposed controller has the smallest steady-state AVE error."
    smallest_before = before[claim]
    assert after[claim] is False
    # And the report written from the doctored results says so in its table.
    text = write_report(tmp_path / "R.md", results, scenarios, [], {"test": "doctored"})
    row = next(line for line in text.splitlines() if claim in line)
    assert row.rstrip().endswith("NOT confirmed |")
    assert isinstance(smallest_before, bool)


def test_second_run_uses_the_cache(quick, capfd):
    out, first = quick
    capfd.readouterr()
    again = reproduce(out, jobs=1, quick=True, progress=False)
    assert capfd.readouterr().err == ""  # no entry refused: nothing recomputed
    assert first["ran"] == first["episodes"] > 0
    # Every episode and the errata runs come from the cache: only rendering remains.
    assert again["episodes"] == first["episodes"] and again["ran"] == 0
    assert again["text"].split("## Errata")[1] == first["text"].split("## Errata")[1]


def test_cli_rejects_bad_input_with_a_named_value(tmp_path, capsys):
    from xauv_mj import cli

    assert cli.main(["reproduce", "--jobs", "0", "--out", str(tmp_path / "r")]) == 2
    assert "jobs must be a positive integer, got 0" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert cli.main(["reproduce", "--out", str(blocker / "sub")]) == 2
    assert str(blocker / "sub") in capsys.readouterr().err
    assert not (tmp_path / "r").exists()  # nothing half-made behind the error


def test_code_version_hashes_the_simulation_code_only():
    from xauv_mj.experiments.cache import _simulation_sources, code_version

    names = set(_simulation_sources())
    for name in (
        "experiments/episode.py",
        "experiments/simulate.py",
        "experiments/measures.py",
        "experiments/logs.py",
        "vehicle/physics.py",
        "control/paper/controllers.py",
        "control/registry.py",
    ):
        assert name in names, name
    assert any(n.startswith("tasks/") for n in names) and any(n.startswith("models/") for n in names)
    # The report, figure and claims code only read the logs: editing them keeps the cache.
    assert not any("report" in n or "figures" in n or "claims" in n or "cli" in n for n in names)
    # So do the executor and the reports' own modules, unless a report's measure lives there.
    assert "experiments/executor.py" not in names and "experiments/reproduction/faults.py" not in names
    faults = "xauv_mj.experiments.reproduction.faults"
    assert "experiments/reproduction/faults.py" in set(
        _simulation_sources(("experiments/reproduction/faults.py",))
    )
    assert code_version(faults) != code_version() and code_version(faults) == code_version(faults)


_REPRODUCE_PAPER = (
    "import sys; from xauv_mj.experiments.reproduction import reproduce; "
    "reproduce(sys.argv[1], jobs=1, quick=True, plants=('paper',), progress=False)"
)


def test_two_concurrent_reproductions_leave_a_consistent_cache_and_report(quick, tmp_path, capfd):
    """Both write the same three episodes and every figure and report file at once; neither fails."""
    import shutil
    import subprocess
    import sys

    out, _ = quick
    # every entry of the paper plant: its episodes, the errata readings and any other section's that
    # runs there (the fault and 6-DOF sections need the MuJoCo plants)
    entries = sorted(p for p in (out / "cache").rglob("*_paper.*") if p.is_file())
    assert any(f.parent.name == "errata" for f in entries)
    for f in entries:
        (tmp_path / f.relative_to(out)).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(f, tmp_path / f.relative_to(out))
    for f in sorted((tmp_path / "cache").glob("*_proposed_paper.npz"))[:3]:
        f.unlink()  # both processes compute these and write them concurrently
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _REPRODUCE_PAPER, str(tmp_path)], stderr=subprocess.PIPE, text=True
        )
        for _ in range(2)
    ]
    errors = [p.communicate(timeout=120)[1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], errors
    assert errors == ["", ""]  # no warning: nobody read a half-written entry
    assert sorted(p.name for p in tmp_path.rglob("*tmp*")) == []
    written = sorted(str(p.relative_to(tmp_path)) for p in (tmp_path / "cache").rglob("*") if p.is_file())
    assert written == sorted(str(f.relative_to(out)) for f in entries)
    claims_after = json.loads((tmp_path / "claims.json").read_text())
    report_after = (tmp_path / "REPORT.md").read_text()
    again = reproduce(tmp_path, jobs=1, quick=True, plants=("paper",), progress=False)
    assert again["ran"] == 0 and capfd.readouterr().err == ""  # every entry is whole and valid
    assert json.loads((tmp_path / "claims.json").read_text()) == claims_after
    # The report is the one these entries give: only its header (wall time, episodes run) differs.
    body = "## Claims of Section 4"
    assert report_after.split(body, 1)[1] == again["text"].split(body, 1)[1]


def test_an_empty_out_is_a_usage_error(tmp_path, monkeypatch, capsys):
    from xauv_mj import cli

    monkeypatch.chdir(tmp_path)  # Path("") is the current folder: nothing may land there
    assert cli.main(["reproduce", "--quick", "--out", ""]) == 2
    assert "output folder must be a name, got ''" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
