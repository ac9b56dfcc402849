"""The flags plan_pushing shares with plan_arm_pushing: --duration, --replan-rate, obstacles."""

import json

import pytest

from tasks.pushing.cli import main, make_scenario, parse
from tasks.pushing.scenarios import SCENARIOS


def test_obstacle_replaces_and_add_obstacle_adds_to_the_scenarios_obstacles():
    base = SCENARIOS["corridor"].obstacles
    only = make_scenario(parse(["--obstacle", "0.2", "0.1", "0.03"]))
    assert [o.planar_footprint()[0].tolist() for o in only.obstacles] == [[0.2, 0.1]]
    more = make_scenario(parse(["--add-obstacle", "0.2", "0.1", "0.03"]))
    assert len(more.obstacles) == len(base) + 1
    assert more.obstacles[-1].planar_footprint()[0].tolist() == [0.2, 0.1]


def test_duration_sets_the_horizon_and_names_the_variant(tmp_path, capsys):
    args = ["--scenario", "straight", "--goal", "0.1", "0", "0", "--N", "10", "--duration",
            "3", "--no-sim", "--no-html", "--out", str(tmp_path)]  # fmt: skip
    assert main(args) == 0
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["durations_s"] == {"push": 3.0} and rep["request"]["duration"] == 3.0
    assert rep["variant"] == "straight-goal_0.1_0_0-duration_3-N10"


def test_a_goal_out_of_reach_proposes_a_duration_that_covers_it(tmp_path, capsys):
    args = ["--scenario", "straight", "--goal", "0.6", "0", "0", "--out", str(tmp_path)]
    assert main(args) == 1
    last = capsys.readouterr().out.splitlines()[-1]
    assert "at most 0.08 m/s x 6 s = 0.48 m" in last
    assert last.endswith("--duration 12 (a longer horizon))")


def test_replan_rate_sets_the_closed_loops_period_and_is_reported(tmp_path, capsys):
    args = ["--scenario", "straight", "--N", "2", "--closed-loop", "--replan-rate", "5",
            "--no-html", "--out", str(tmp_path)]  # fmt: skip
    assert main(args) in (0, 1)
    cl = json.loads((tmp_path / "report.json").read_text())["closed_loop"]
    assert cl["replan_rate_hz"] == 5.0 and cl["control_rate_hz"] == 5.0
    assert cl["time_budget_s"] == pytest.approx(0.875 / 5)  # the budget fits the period
    assert 20 <= cl["replans"] <= 30  # 6 s at 5 Hz, less the last min_horizon
    out = capsys.readouterr().out
    assert "at 5 Hz" in out and out.splitlines()[-1].startswith("result: ")


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--replan-rate", "0"], "(--replan-rate)"),
        (["--replan-rate", "nan"], "(--replan-rate)"),
        (["--duration", "0"], "(--duration)"),
        (["--scenario", "min_time", "--duration", "5"], "free duration"),
        (["--add-obstacle", "0", "0", "-1"], "(--add-obstacle)"),
        (["--no-obstacles", "--add-obstacle", "0", "0", "0.1"], "contradict"),
    ],
)
def test_bad_flag_values_are_one_error_line_and_exit_2(args, words, tmp_path, capsys):
    assert main([*args, "--no-sim", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and words in err[0]
    assert not (tmp_path / "o").exists()


def test_the_help_gives_units_and_says_obstacle_replaces(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "THETA [rad]" in text and "REPLACES the scenario's obstacles" in text
    for words in ("[Hz]", "horizon) [s]", "--debug", "--no-html", "--out DIR"):
        assert words in text
