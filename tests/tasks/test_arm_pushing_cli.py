"""The arm-pushing runner through its main(): files, verdict, console, flags, bad input."""

import json

import pytest

from tasks.arm_pushing.cli import main, parse, scenario_of
from tasks.arm_pushing.scenarios import SCENARIOS

TINY = ["--scenario", "free", "--goal", "0.12", "0.04", "0", "--duration", "3", "--N", "15"]
FILES = ["plan.npz", "playback.html", "plots.png", "report.json"]


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    err = [e for e in err if not e.startswith("WARNING: Attaching") and e]
    assert len(err) == 1, err
    assert err[0].startswith("error: ") and "Traceback" not in err[0]
    return err[0]


def test_a_tiny_push_writes_every_file_it_lists_and_ends_in_a_verdict(tmp_path, capsys):
    # the default command crashed writing its playback: this path writes it too
    assert main([*TINY, "--replan-rate", "5", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    out = captured.out.splitlines()
    assert "s simulated" in captured.err and "re-plans" in captured.err  # the closed-loop bar
    assert sorted(p.name for p in tmp_path.iterdir()) == FILES
    assert out[-1] == "result: achieved (solved, audit passed, closed loop on target)"
    assert out[-2].startswith(f"wrote {tmp_path}/{{plan.npz, report.json, playback.html, "
                              "plots.png} in ")  # fmt: skip
    assert any(line.startswith("re-plans: ") and " at 5 Hz" in line for line in out)
    assert "closed loop: re-planning at 5 Hz in MuJoCo ..." in out
    assert not any(".0 iterations" in line for line in out)
    rep = json.loads((tmp_path / "report.json").read_text())
    cl = rep["closed_loop"]
    assert cl["replan_rate_hz"] == 5.0 and cl["control_rate_hz"] == 5.0
    assert cl["time_budget_s"] == pytest.approx(0.875 / 5)  # the budget fits the period
    assert 10 <= cl["replans"] <= 17  # 3 s at 5 Hz (less the last min_horizon)
    assert rep["status"] == "solved" and cl["final_position_error_m"] < 0.01
    assert "arm pushing" in (tmp_path / "playback.html").read_text()


def test_robot_menagerie_runs_the_push_on_the_menagerie_panda_and_says_so(
    tmp_path, capsys, monkeypatch
):
    import tasks.arm_pushing.cli as cli

    asked = []
    real = cli.load_model

    def spy(sc, **kw):
        asked.append(kw)
        return real(sc, **kw)

    monkeypatch.setattr(cli, "load_model", spy)
    args = [*TINY, "--replan-rate", "5", "--robot", "menagerie", "--open-loop", "--no-html"]
    code = main([*args, "--out", str(tmp_path)])
    assert asked == [{"robot": "menagerie"}]
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["robot"] == "menagerie" and rep["status"] == "solved"
    assert code in (0, 1)  # open loop only: the verdict judges the plan and its audit
    assert capsys.readouterr().out.splitlines()[-1].startswith("result: ")
    assert parse([]).robot == "example-robot-data"


def test_replan_solver_realtime_runs_the_closed_loop_on_the_real_time_path(tmp_path, capsys):
    args = [*TINY, "--replan-rate", "5", "--replan-solver", "realtime", "--closed-loop"]
    main([*args, "--no-html", "--out", str(tmp_path)])
    cl = json.loads((tmp_path / "report.json").read_text())["closed_loop"]
    assert cl["replan_solver"] == "realtime" and cl["replans"] >= 10
    assert cl["final_position_error_m"] < 0.01
    assert 0 <= cl["realtime_solved"] <= cl["replans"]
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("re-plans: "))
    assert f"{cl['realtime_solved']} of {cl['replans']} by the realtime path" in line
    assert parse([]).replan_solver == "ipopt"


def test_a_goal_beyond_the_tools_speed_is_out_of_reach_names_the_limit_and_a_duration(
    tmp_path, capsys
):
    args = ["--scenario", "free", "--duration", "2", "--no-html", "--out", str(tmp_path)]
    assert main(args) == 1
    out = capsys.readouterr().out.splitlines()
    assert "at most 0.08 m/s x 2 s = 0.16 m" in out[-1] and "--duration 8" in out[-1]
    assert out[-1].startswith("result: not achieved (out of reach: the goal is 0.38 m")
    assert out[-2].startswith(f"wrote {tmp_path}/report.json")
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["status"] == "out_of_reach" and "0.16 m" in rep["reason"]


def test_obstacle_replaces_the_scenarios_obstacles_and_add_obstacle_adds_to_them():
    base = SCENARIOS["corridor"].obstacles
    sc = scenario_of(parse(["--obstacle", "0.2", "0.1", "0.03"]))
    assert sc.obstacles == ((0.2, 0.1, 0.03, 0.1),)
    sc = scenario_of(parse(["--add-obstacle", "0.2", "0.1", "0.03"]))
    assert sc.obstacles == (*base, (0.2, 0.1, 0.03, 0.1))
    assert sc.name == "corridor-add_obstacles_1"


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--out", "/proc/nope/a"], "cannot write to /proc/nope/a"),
        (["--replan-rate", "0"], "(--replan-rate)"),
        (["--replan-rate", "1000"], "above the command rate"),
        (["--duration", "-1"], "(--duration)"),
        (["--scenario", "mode_sequence", "--duration", "5"], "free phase durations"),
        (["--N", "1"], "(--N)"),
        (["--no-obstacles", "--obstacle", "0", "0", "0.1"], "contradict"),
        (["--goal", "0.1", "0.1"], "command line; see --help"),
    ],
)
def test_bad_input_is_one_error_line_and_exit_2_before_any_solve(args, words, capsys):
    assert main(args) == 2
    assert words in one_error_line(capsys)


def test_debug_shows_the_traceback_of_bad_input():
    from toolkit.errors import ToolkitError

    with pytest.raises(ToolkitError):
        main(["--replan-rate", "0", "--debug"])


def test_the_help_gives_every_unit_and_says_obstacle_replaces(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "THETA [rad]" in text and "REPLACES the scenario's obstacles" in text
    assert "[Hz]" in text and "horizon) [s]" in text and "--debug" in text


@pytest.mark.slow
def test_the_default_command_runs_end_to_end_and_writes_every_file(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main([])
    out = capsys.readouterr().out.splitlines()
    folder = tmp_path / "out/arm_pushing/corridor"
    assert sorted(p.name for p in folder.iterdir()) == FILES
    assert out[-1].startswith("result: ") and code in (0, 1)
    assert (code == 0) == out[-1].startswith("result: achieved")
    rep = json.loads((folder / "report.json").read_text())
    assert rep["closed_loop"]["replan_rate_hz"] == 10.0
    cl = rep["closed_loop"]
    if cl["fallbacks"] or cl["failed_solves"] or cl["deadline_misses"]:
        assert any("WARNING: " in line for line in out)


def test_the_verdict_names_each_miss_of_the_closed_loop_and_a_longer_horizon():
    from tasks.arm_pushing.cli import verdict

    cl = {"final_position_error_m": 0.0097, "final_heading_error_rad": 0.018,
          "arm_collisions": 0, "max_joint_limit_violation_rad": 0.0036}  # fmt: skip
    assert verdict({"status": "solved", "closed_loop": cl}) == (
        1,
        "the closed loop missed its target: it passes a joint limit by 3.6 mrad (target none)",
    )
    cl.update(final_position_error_m=0.02, max_joint_limit_violation_rad=0.0, arm_collisions=3)
    code, why = verdict({"status": "solved", "closed_loop": cl})
    assert code == 1 and "ends 2.00 cm / 1.03 deg from the goal (target 1 cm / 3 deg)" in why
    assert "arm contacts in 3 steps" in why
    cl.update(final_position_error_m=0.005, arm_collisions=0, max_torque_ratio=2.9)
    assert verdict({"status": "solved", "closed_loop": cl})[1].endswith(
        "asks for 2.90 x a torque limit (MuJoCo clips it; target within the limits)"
    )
    # an in-workspace goal 0.70 m away at 0.08 m/s in 10 s: the limit and a duration
    sc = scenario_of(parse(["--goal", "0.411", "0.562", "-1.5708", "--no-obstacles"]))
    code, why = verdict({"status": "infeasible", "audit": None}, sc)
    assert code == 1 and why == (
        "plan status infeasible; the goal is 0.70 m from the start and the tool covers at most "
        "0.08 m/s x 10 s = 0.80 m; try --duration 14 (a longer horizon)"
    )
