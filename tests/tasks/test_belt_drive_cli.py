"""The belt-drive runner: report, exit codes and outputs."""

import json

import pytest

import tasks.belt_drive.cli as cli
from toolkit.errors import ModelError, ProblemError


def test_too_far_layout_gives_a_clear_infeasibility_report_and_exit_code_2(tmp_path, capsys):
    assert cli.main(["--layout", "too_far", "--out", str(tmp_path)]) == 2
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["status"] == "infeasible" and "too far" in rep["message"]
    assert rep["task"] == "belt_drive" and rep["scenario"] == "too_far"
    assert rep["layout"]["x2"] == pytest.approx(0.40)
    assert rep["sim"] is None and rep["solve_time_s"] == 0.0
    assert not (tmp_path / "plan.npz").exists()
    err = capsys.readouterr().err
    assert err.startswith("error: too_far: infeasible: layout 'too_far'") and err.count("\n") == 1


def test_bad_input_prints_one_error_line_and_exits_2(tmp_path, capsys, monkeypatch):
    def broken(scenario):
        raise ModelError("belt scene has no geom 'hand'")

    monkeypatch.setattr(cli, "load_model", broken)
    assert cli.main(["--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err == "error: belt scene has no geom 'hand'\n"
    assert cli.main(["--layout", "nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: argument --layout: invalid choice")


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--out", "/proc/nope/b"], "cannot write to /proc/nope/b"),
        (["--layout", "nominal", "--x2", "0.2"], "either --layout or the layout's numbers"),
        (["--r1", "abc"], "invalid float value"),
    ],
)
def test_careless_input_is_one_error_line_and_exit_2_before_any_solve(args, words, capsys):
    assert cli.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and words in err[0], err


def test_debug_shows_the_traceback_and_the_help_gives_units(capsys):
    with pytest.raises(ProblemError):
        cli.main(["--layout", "nominal", "--x2", "0.2", "--debug"])
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "[m]" in text and "--debug" in text and "--no-html" in text and "--out DIR" in text


@pytest.mark.slow
def test_runner_writes_plan_report_playback_and_plots_for_the_planned_nominal_routing(
    tmp_path, capsys
):
    from toolkit.plan import Plan
    from toolkit.viz import read_html_commands

    assert cli.main(["--out", str(tmp_path)]) == 0  # the default layout: nominal
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == "result: achieved (solved, audit passed, the belt routed in MuJoCo)"
    assert out[-2].startswith(f"wrote {tmp_path}/{{plan.npz, report.json, playback.html, "
                              "plots.png} in ")  # fmt: skip
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["plan.npz", "playback.html", "plots.png", "report.json"]
    assert "ratio=" not in "\n".join(out) and "transmission ratio 2.0" in "\n".join(out)
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["task"] == "belt_drive" and rep["scenario"] == "nominal"
    assert rep["status"] == "solved" and rep["accepted"]
    assert rep["max_complementarity_residual"] <= 1e-6 and rep["max_dynamics_defect"] <= 1e-6
    assert rep["min_clearance_m"] > 0 and rep["homotopy_steps"] >= 1 and rep["iterations"] > 0
    # the routing's grid: solved on the coarse one, the attempts listed
    assert rep["grid_dt_s"] == rep["routing_attempts"][-1]["dt_s"] == 0.2
    assert rep["routing_attempts"][-1]["status"] == "solved"
    sim = rep["sim"]
    assert sim["path_source"] == "plan" and sim["success"] and sim["on_both_pulleys"]
    assert min(sim["wrap_angle_deg"]) >= 120
    assert abs(sim["transmission_ratio"] / sim["expected_ratio"] - 1) <= 0.10
    assert rep["model_vs_sim"]["keypoint_vertices"] == rep["keypoint_vertices"]
    # how the guess was made, the layout's numbers, the subtasks as phases, the end's contacts
    assert rep["guess"] == "geometry"
    nums = rep["layout_numbers"]
    assert nums["center_distance_m"] == pytest.approx(0.18) and nums["r1_m"] == 0.05
    lo, hi = nums["belt_span_m"]
    assert lo <= nums["belt_length_m"] <= hi
    assert [p["name"] for p in rep["phases"]][:2] == ["over", "wrap"]
    assert all(p["subtask"] for p in rep["phases"])
    # the seated belt: phase "seat" solved, the tensioner's force on both pulleys
    assert len(rep["planned_contact_force_n"]) == 2 and rep["seat"]["status"] == "solved"
    assert rep["planned_contact_force_source"] == "the end of phase seat"
    assert max(rep["contact_force_error"]) <= 0.20
    # the figure's pulley curves end on the contacts the console reports (their sum of
    # normal force sizes is at least the size of their resultant, and not zero)
    from tasks.belt_drive.model import load_model
    from tasks.belt_drive.outputs import plan_forces
    from tasks.belt_drive.scenarios import SCENARIOS
    from tasks.belt_drive.validate import plan_belt

    saved = Plan.load(tmp_path / "plan.npz")
    forces = plan_forces(plan_belt(saved, load_model(SCENARIOS["nominal"])), saved)
    for q, resultant in enumerate(rep["planned_contact_force_n"]):
        end = forces[f"pulley {q + 1}: sum of normal forces"][1][-1]
        assert resultant > 1.0 and end >= resultant - 1e-6
    plan = Plan.load(tmp_path / "plan.npz")
    # the saved plan is "solved" only with its phase "seat"; the routing is what was replayed
    assert plan.stats.get("routing", {}).get("status", plan.status) == "solved"
    assert plan.status == rep["seat"]["status"] and plan.x("hand_a").shape[1] == 3
    assert len(read_html_commands(tmp_path / "playback.html")) > 10
    assert (tmp_path / "plots.png").stat().st_size > 10_000


def test_a_routing_without_seat_and_html_runs_end_to_end_and_lists_its_files(tmp_path, capsys):
    assert cli.main(["--no-seat", "--no-html", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.npz", "plots.png", "report.json"]
    assert out[-2].startswith(f"wrote {tmp_path}/{{plan.npz, report.json, plots.png}} in ")
    assert out[-1] == "result: achieved (solved, audit passed, the belt routed in MuJoCo)"
    assert out[0].startswith("planning the belt routing of nominal")
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["sim"]["success"] and "playback" not in rep
    steps = [line for line in out if line.lstrip().startswith("homotopy step")]
    assert len(steps) == rep["homotopy_steps"] >= 1  # one line per routing homotopy step
    assert sum(int(line.split(" it ")[0].split()[-1]) for line in steps) == rep["iterations"]
