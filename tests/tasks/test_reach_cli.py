"""The reach runner: report, plan, playback and plots written; bad input is one error line."""

import json
from pathlib import Path

import pytest

from tasks.reach.cli import main
from tasks.reach.scenarios import FORMULATIONS
from toolkit.plan import Plan
from toolkit.viz.session import read_html_commands


def test_the_runner_writes_report_plan_html_and_plots(tmp_path, capsys):
    assert main(["--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "reach/two_boxes (signed_distance): solved" in out and "MuJoCo: final ee error" in out
    lines = out.strip().splitlines()
    assert lines[-1] == "result: achieved (solved, audit passed)"
    assert lines[-2].startswith(f"wrote {tmp_path}/{{plan.npz, report.json, playback.html, "
                                "plots.png} in ")  # fmt: skip
    assert "0 homotopy steps" not in out and "homotopy step 1" not in out
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "plan.npz", "playback.html", "plots.png", "report.json"]  # fmt: skip
    r = json.loads((tmp_path / "report.json").read_text())
    keys = ("task", "scenario", "formulation", "status", "solve_time_s", "build_time_s",
            "iterations", "homotopy_steps", "max_dynamics_defect",
            "max_complementarity_residual", "min_clearance_m", "objective", "start_xy",
            "goal_xy", "planned_margin_m", "audit", "sim", "command", "versions")  # fmt: skip
    assert list(r) == list(keys)
    assert r["command"] == f"plan_reach.py --out {tmp_path}"
    assert all(r["versions"][lib][0].isdigit() for lib in ("casadi", "mujoco", "pinocchio"))
    assert r["status"] == "solved" and r["min_clearance_m"] >= 0
    for key in ("final_position_error_m", "rms_position_error_m", "max_penetration_m"):
        assert key in r["sim"]
    saved = Plan.load(tmp_path / "plan.npz")
    assert saved.meta["task"] == "reach" and saved.x("q").shape == (41, 3)
    for f in ("plan.npz", "playback.html", "plots.png"):
        assert (tmp_path / f).stat().st_size > 1000
    paths = {c.get("path", "") for c in read_html_commands(tmp_path / "playback.html")}
    for name in ("obstacle_1", "obstacle_2", "link3", "ghosts/plan"):
        assert any(name in p for p in paths), name


def test_an_unwritable_output_path_is_one_error_line_and_exit_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    assert main(["--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:")


def test_an_unknown_scenario_exits_2_with_one_line_naming_the_choices(capsys):
    assert main(["--scenario", "nowhere"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        len(err) == 1 and err[0].startswith("error: argument --scenario") and "two_boxes" in err[0]
    )


def test_proc_as_output_folder_is_one_line_before_solving(capsys):
    assert main(["--out", "/proc/x"]) == 2
    cap = capsys.readouterr()
    assert cap.err.strip() == "error: cannot write to /proc/x: No such file or directory (--out)"
    assert cap.out == ""  # nothing was solved


def test_the_default_folder_names_the_scenario_and_a_changed_formulation(tmp_path, monkeypatch):
    from tasks.reach.cli import parse

    monkeypatch.chdir(tmp_path)
    assert parse([]).out == Path("out/reach/two_boxes")
    other = [f for f in FORMULATIONS if f != "signed_distance"][0]
    assert parse(["--formulation", other]).out == Path(f"out/reach/two_boxes-{other}")


@pytest.mark.slow
def test_no_html_skips_the_playback_and_does_not_list_it(tmp_path, capsys):
    assert main(["--no-html", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-2].startswith(f"wrote {tmp_path}/{{plan.npz, report.json, plots.png}} in ")
    assert not (tmp_path / "playback.html").exists()


def test_debug_shows_the_traceback_of_bad_input(tmp_path):
    from toolkit.errors import ToolkitError

    with pytest.raises(ToolkitError):
        main(["--out", "/proc/x", "--debug"])
