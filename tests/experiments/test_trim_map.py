"""The trim map's grid and `xauv trim`: output, exit codes, bad input named."""

import math

import pytest

from xauv_mj import cli
from xauv_mj.control.paper.trajectory import Sinusoid
from xauv_mj.experiments.trim_map import (
    PAIRS,
    describe,
    entry,
    parse_stuck,
    sinusoid_entry,
    stuck_sets,
    to_radians,
)
from xauv_mj.vehicle.trim import TrimSolver


def test_grid_is_every_single_fin_in_5_deg_steps_and_the_pairs_on_the_coarse_grid():
    sets = stuck_sets()
    singles = [s for s in sets if len(s) == 1]
    pairs = [s for s in sets if len(s) == 2]
    assert len(singles) == 4 * 13  # fins 1-4, -30..30 deg in 5 deg steps
    assert len(pairs) == len(PAIRS) * 25 == 150  # 6 pairs, 5 x 5 angles
    assert {a for s in singles for a in s.values()} == set(range(-30, 31, 5))


def test_parse_stuck_reads_fin_colon_degrees():
    assert parse_stuck(["1:10", "2:-5"]) == {1: 10.0, 2: -5.0}
    assert to_radians({1: 10.0}) == {1: pytest.approx(math.radians(10.0))}


@pytest.mark.parametrize(
    "items, match",
    [
        (["5:0"], "fin number"),
        (["0:0"], "fin number"),
        (["1:3", "1:4"], "fin 1 is stuck twice"),
        (["1:31"], "31 deg, beyond the limit"),
        (["1:nan"], "nan deg, beyond the limit"),
        (["1"], "FIN:DEG"),
        (["a:1"], "FIN:DEG"),
    ],
)
def test_parse_stuck_names_bad_input(items, match):
    with pytest.raises(ValueError, match=match):
        parse_stuck(items)


def test_entry_reports_the_trim_or_the_binding_constraint():
    solver = TrimSolver()
    ok = entry(solver, {2: 30.0}, 1.0)
    assert ok["feasible"] and ok["fins"][1] == pytest.approx(30.0)
    assert ok["branch"] == "upright" and "upright trim: roll" in describe(ok)
    case5 = entry(solver, {1: 10.0}, 1.0)  # no upright trim (5.17 deg of fin short): the inverted one
    assert case5["feasible"] and case5["branch"] == "inverted" and abs(case5["roll"]) > 170.0
    assert case5["margin"] == pytest.approx(8.68, abs=0.01)
    bad = entry(solver, dict.fromkeys((1, 2, 3, 4), 30.0), 1.0)
    assert (
        not bad["feasible"] and bad["binding"] == "yaw moment N" and "inverted: yaw moment N" in bad["detail"]
    )


def test_cli_prints_the_trim_and_exits_0(capsys):
    assert cli.main(["trim", "1:10", "--speed", "1.5"]) == 0
    out = capsys.readouterr().out
    assert "stuck 1:+10 deg at 1.5 m/s: upright trim" in out and "fin margin 6.34 deg" in out


def test_cli_prints_the_binding_constraint_and_exits_1(capsys):
    assert cli.main(["trim", "1:-30", "2:-30", "3:-30"]) == 1
    assert "no trim:" in capsys.readouterr().out


def test_cli_case7_has_an_inverted_trim_along_the_sinusoid(capsys):
    """Fin 1 at +30 deg (case 7, the limit itself: 30 parses): inverted, 12.89 deg of margin level
    and 11.26 deg along the sinusoid (the solver's numbers to 0.01 deg)."""
    assert cli.main(["trim", "1:30", "--sinusoid"]) == 0
    out = capsys.readouterr().out
    assert "inverted trim: roll -176.10 deg" in out and "fin margin 12.89 deg" in out
    assert "(inverted): a trim at every phase; least fin margin 11.26 deg" in out


@pytest.mark.parametrize(
    "argv, match",
    [
        (["trim", "5:0"], "fin number"),
        (["trim", "1:2", "1:3"], "stuck twice"),
        (["trim", "1:45"], "beyond the limit"),
        (["trim", "--speed", "nan"], "speed"),
        (["trim", "--speed", "-1"], "speed"),
    ],
)
def test_cli_bad_input_is_a_usage_error_naming_the_value(argv, match, capsys):
    assert cli.main(argv) == 2
    assert match in capsys.readouterr().err


def test_a_level_trim_can_be_lost_on_the_sinusoids_climb(capsys):
    """Fin 2 stuck at -5 deg: a straight-and-level trim with 1.77 deg of fin margin, but on the
    sinusoid's climb (omega t = 180 deg, path angle 5.7 deg up) the free fins would need 3.39 deg
    beyond the limit (the solver's numbers, pinned to 0.01 deg: its SLSQP tolerance is far finer)."""
    assert cli.main(["trim", "2:-5", "--sinusoid"]) == 1
    out = capsys.readouterr().out
    assert "fin margin 1.77 deg" in out
    assert "no trim at some phase; least fin margin -3.39 deg" in out and "omega t = 180 deg" in out


def test_sinusoid_verdict_keeps_a_margin_where_the_path_allows_it():
    """Fin 1 at -5 deg (today's negative-angle case): 9.8 deg level, 5.3 deg at the climb."""
    path = sinusoid_entry(TrimSolver(), {1: -5.0}, Sinusoid())
    assert path["sinusoid_feasible"] and path["sinusoid_phase"] == 180.0
    assert path["sinusoid_margin"] == pytest.approx(5.30, abs=0.01)
