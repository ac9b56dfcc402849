"""The pushing runners (plan_pushing, playback): outputs, report fields, exit codes, messages."""

import json

import numpy as np
import pytest

from tasks.pushing.cli import main
from tasks.pushing.playback_cli import main as playback_main
from toolkit.plan import Plan

REPORT_FIELDS = [
    "task", "scenario", "status", "solve_time_s", "iterations", "homotopy_steps", "attempts",
    "max_dynamics_defect", "max_complementarity_residual", "min_clearance_m", "calibration",
    "sim", "closed_loop",
    # added by issue 14: what was asked and what produced it
    "goal", "start", "obstacles", "faces", "N", "durations_s", "audit", "variant",
    "solver_status", "verdict", "request", "margin_m", "repairs", "command", "versions",
    # added by issue 23: the options every Ipopt instance of each solve attempt ran with
    "ipopt_options",
]  # fmt: skip

STRAIGHT = ["--scenario", "straight", "--goal", "0.1", "0", "0", "--N", "20"]


def one_error_line(capsys) -> str:
    """The only line on stderr (asserted), which starts with "error: "."""
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("error: ") and "Traceback" not in err[0]
    return err[0]


def test_plan_only_run_writes_plan_and_report_with_its_fields(tmp_path, capsys):
    args = [*STRAIGHT, "--no-sim", "--no-html", "--obstacle", "0.05", "0.15", "0.03",
            "--out", str(tmp_path)]  # fmt: skip
    assert main(args) == 0
    out = capsys.readouterr().out.splitlines()
    name = "straight-goal_0.1_0_0-obstacles_0.05_0.15_0.03-N20"
    assert out[-6].startswith(f"{name}: solved in ")
    assert out[-4:-2] == ["MuJoCo open loop: not run", "MuJoCo closed loop: not run"]
    assert out[-1] == "result: achieved (solved, audit passed (closed loop not run))"
    rep = json.loads((tmp_path / "report.json").read_text())
    assert list(rep) == REPORT_FIELDS
    assert rep["status"] == "solved" and rep["sim"] is None and rep["min_clearance_m"] > 0
    assert rep["goal"] == [0.1, 0.0, 0.0] and rep["start"] == [0.0, 0.0, 0.0]
    assert rep["obstacles"] == [[0.05, 0.15, 0.03]] and rep["scenario"] == "straight"
    assert rep["variant"] == name and rep["verdict"]["exit_code"] == 0
    assert rep["durations_s"] == {"push": 6.0}
    assert rep["command"].startswith("plan_pushing --scenario straight --goal 0.1 0 0")
    for lib in ("toolkit", "casadi", "ipopt", "pinocchio", "mujoco"):
        assert isinstance(rep["versions"][lib], str) and rep["versions"][lib][0].isdigit()
    meta = Plan.load(tmp_path / "plan.npz").meta
    assert meta["obstacles"] == [[0.05, 0.15, 0.03]] and meta["goal"] == [0.1, 0.0, 0.0]
    assert (tmp_path / "plots.png").is_file()
    # --no-html: no playback is written and none is claimed
    assert not (tmp_path / "playback.html").exists()
    assert "playback.html" not in "\n".join(out)
    # the playback runner rebuilds the scenario from the plan file, writes replay.html
    assert playback_main([str(tmp_path / "plan.npz"), "--no-sim"]) == 0
    assert (tmp_path / "replay.html").is_file() and not (tmp_path / "playback.html").exists()


def test_bad_requests_exit_2_with_one_error_line(tmp_path, capsys):
    args = ["--scenario", "corridor", "--goal", "0.5", "0.62", "0", "--no-sim", "--out",
            str(tmp_path)]  # fmt: skip
    assert main(args) == 2
    line = one_error_line(capsys)
    assert "goal pose (0.5, 0.62, 0)" in line and "np.float64" not in line
    assert line.endswith("(--goal / --obstacle)")
    assert playback_main([str(tmp_path / "missing.npz")]) == 2
    assert one_error_line(capsys).startswith("error: cannot replay")


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--goal", "nan", "0.5", "0"], "X is nan; give a finite number (--goal)"),
        (["--goal", "0.5", "inf", "0"], "Y is inf; give a finite number (--goal)"),
        (["--obstacle", "0.3", "0.3", "nan"], "HALF_SIZE is nan; give a finite number"),
        (["--goal", "-0.3", "0.2", "inf"], "THETA is inf; give a finite number"),
        (["--obstacle", "0.3", "0.3", "0"], "HALF_SIZE is 0 m; give a size > 0"),
        (["--N", "1"], "N = 1: a plan needs at least 2 intervals (--N)"),
        (["--N", "two"], "argument --N: invalid int value: 'two'"),
        (["--open-loop"], "--no-sim runs no MuJoCo, --open-loop asks for one"),
        (["--no-obstacles", "--obstacle", "0.3", "0.3", "0.02"], "contradict each other"),
        (["--scenario", "mode_sequence", "--face", "top"], "applies to single-face scenarios"),
        (["--goal", "3", "3", "0"], "puts the slider off the table"),
    ],
)
def test_bad_arguments_are_named_on_one_line_before_solving(tmp_path, capsys, args, words):
    assert main([*args, "--no-sim", "--out", str(tmp_path / "o")]) == 2
    line = one_error_line(capsys)
    assert words in line and "np.float64" not in line
    assert capsys.readouterr().out == ""  # nothing was planned
    assert not (tmp_path / "o").exists()


def test_an_unwritable_out_folder_is_one_line_before_solving(capsys):
    assert main([*STRAIGHT, "--no-sim", "--out", "/proc/x"]) == 2
    assert one_error_line(capsys) == (
        "error: cannot write to /proc/x: No such file or directory (--out)"
    )


def test_debug_shows_the_traceback_of_a_bad_request(tmp_path):
    with pytest.raises(Exception, match="X is nan"):
        main(["--goal", "nan", "0", "0", "--debug", "--out", str(tmp_path)])


def test_a_plan_whose_slider_crosses_an_obstacle_between_nodes_is_not_solved_and_exits_1(
    tmp_path, capsys
):
    # N = 2: the nodes keep their margin, the slider jumps the 4 cm obstacle between them
    args = ["--scenario", "straight", "--N", "2", "--obstacle", "0.15", "0", "0.02",
            "--out", str(tmp_path), "--no-html"]  # fmt: skip
    assert main(args) == 1
    out = capsys.readouterr().out
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["solver_status"] == "solved" and rep["status"] == "unsafe_between_nodes"
    assert rep["min_clearance_m"] < -0.01 and rep["audit"]["worst_obstacle"] == "obstacle_0"
    assert rep["sim"] is None and rep["closed_loop"] is None  # not run on an unsafe plan
    assert Plan.load(tmp_path / "plan.npz").status == "unsafe_between_nodes"
    last = out.strip().splitlines()[-1]
    assert last.startswith("result: not achieved (unsafe_between_nodes: the slider enters")
    assert "between grid nodes" in last and "larger --N" in last
    assert (tmp_path / "plots.png").is_file()
    # the repair (a larger margin) was tried and did not solve: the unsafe plan is kept
    assert [r["outcome"] for r in rep["repairs"]] == ["infeasible"]


def test_a_plan_unsafe_between_nodes_is_re_solved_with_a_margin_until_its_audit_passes(
    tmp_path, capsys
):
    args = ["--scenario", "min_time", "--N", "20", "--no-sim", "--no-html"]
    assert main([*args, "--no-repair", "--out", str(tmp_path / "kept")]) == 1
    first = json.loads((tmp_path / "kept/report.json").read_text())
    assert first["status"] == "unsafe_between_nodes" and first["repairs"] == []
    capsys.readouterr()
    assert main([*args, "--out", str(tmp_path / "fixed")]) == 0
    out = capsys.readouterr().out
    rep = json.loads((tmp_path / "fixed/report.json").read_text())
    depth = -first["min_clearance_m"]
    assert rep["status"] == "solved" and rep["audit"]["passed"] and rep["min_clearance_m"] >= 0
    assert rep["margin_m"] == pytest.approx(0.005 + depth + 0.002)
    assert [r["outcome"] for r in rep["repairs"]] == ["solved"]
    assert f"re-solving with a {rep['margin_m'] * 1e3:.1f} mm margin (repair 1 of 2" in out
    assert (
        out.strip()
        .splitlines()[-1]
        .endswith(f"after 1 re-solve(s) with a {rep['margin_m'] * 1e3:.1f} mm margin)")
    )
    assert "; duration " in out  # the minimum time found is printed


def test_a_goal_out_of_reach_is_not_solved_and_says_why(tmp_path, capsys):
    # 0.6 m in 6 s at 0.08 m/s (0.48 m at most)
    args = ["--scenario", "straight", "--goal", "0.6", "0", "0", "--out", str(tmp_path)]
    assert main(args) == 1
    out = capsys.readouterr().out
    assert "0.60 m from the start but the pusher covers at most 0.08 m/s x 6 s = 0.48 m" in out
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["status"] == "out_of_reach" and "0.48 m" in rep["reason"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]


def test_variants_get_their_own_folder_and_a_replaced_result_is_announced(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    assert main([*STRAIGHT, "--no-sim", "--no-html"]) == 0
    assert main([*STRAIGHT, "--face", "bottom", "--no-sim", "--no-html"]) in (0, 1)
    folders = sorted(p.name for p in (tmp_path / "out/pushing").iterdir())
    assert folders == ["straight-goal_0.1_0_0-N20", "straight-goal_0.1_0_0-face_bottom-N20"]
    rep = json.loads((tmp_path / "out/pushing" / folders[1] / "report.json").read_text())
    assert rep["scenario"] == "straight" and rep["faces"] == ["bottom"]
    capsys.readouterr()
    # a different request into an existing folder says so
    out = tmp_path / "out/pushing" / folders[0]
    main(["--scenario", "straight", "--N", "20", "--no-sim", "--no-html", "--out", str(out)])
    assert f"note: {out} holds the result of a different request" in capsys.readouterr().out
    # the same request again does not
    main(["--scenario", "straight", "--N", "20", "--no-sim", "--no-html", "--out", str(out)])
    assert "note:" not in capsys.readouterr().out


def test_a_two_interval_plan_runs_in_mujoco_and_writes_its_playback_and_progress(tmp_path, capsys):
    args = ["--scenario", "straight", "--N", "2", "--closed-loop", "--out", str(tmp_path)]
    assert main(args) == 0
    cap = capsys.readouterr()
    assert "direct solve, homotopy step  1/" in cap.out  # the attempt is named
    assert "no obstacles" in cap.out and "nan" not in cap.out
    assert "closed loop: 100%" in cap.err and "s simulated" in cap.err
    assert "re-plans" in cap.err and "fallbacks" in cap.err
    html = (tmp_path / "playback.html").read_text()
    assert "goal pose (ghost and outline)" in html and "MuJoCo closed loop (solid" in html
    assert "plan (ghost)" in html
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["closed_loop"]["final_position_error_m"] < 0.02


@pytest.mark.parametrize("kind", ["empty", "truncated", "text"])
def test_playback_of_a_corrupt_plan_file_is_one_line_naming_it(tmp_path, capsys, kind):
    assert main([*STRAIGHT, "--no-sim", "--no-html", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    path = tmp_path / "plan.npz"
    data = path.read_bytes()
    path.write_bytes({"empty": b"", "truncated": data[: len(data) // 2],
                      "text": b"not a plan\n"}[kind])  # fmt: skip
    assert playback_main([str(path), "--no-sim"]) == 2
    line = one_error_line(capsys)
    assert str(path) in line and "is not a plan file" in line


def test_playback_writes_replay_json_and_says_so(tmp_path, capsys):
    assert main([*STRAIGHT, "--no-sim", "--no-html", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    assert playback_main([str(tmp_path / "plan.npz")]) == 0
    out = capsys.readouterr().out
    assert f"wrote {tmp_path}/{{replay.html, replay.json}}" in out
    rep = json.loads((tmp_path / "replay.json").read_text())
    assert rep["final_position_error_m"] < 0.01
    assert np.isfinite(rep["final_heading_error_rad"])


def test_a_missing_calibration_file_is_one_line_before_solving(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main([*STRAIGHT, "--calibration", "file", "--no-sim"]) == 2
    line = one_error_line(capsys)
    assert "calibration.json" in line and line.endswith("(--calibration file)")


def test_playback_never_replaces_the_runs_playback_and_asks_before_replacing_its_own(
    tmp_path, capsys
):
    assert main([*STRAIGHT, "--no-sim", "--out", str(tmp_path)]) == 0
    kept = (tmp_path / "playback.html").read_bytes()
    assert playback_main([str(tmp_path / "plan.npz"), "--no-sim"]) == 0
    assert (tmp_path / "playback.html").read_bytes() == kept
    assert (tmp_path / "replay.html").is_file()
    capsys.readouterr()
    assert playback_main([str(tmp_path / "plan.npz"), "--no-sim"]) == 2
    line = one_error_line(capsys)
    assert "replay.html exists; --force replaces it" in line
    assert playback_main([str(tmp_path / "plan.npz"), "--no-sim", "--force"]) == 0
    other = tmp_path / "elsewhere"
    assert playback_main([str(tmp_path / "plan.npz"), "--no-sim", "--out", str(other)]) == 0
    assert sorted(p.name for p in other.iterdir()) == ["replay.html"]
    assert capsys.readouterr().out.splitlines()[-1].startswith("result: achieved (")


@pytest.mark.slow
def test_the_default_command_and_its_playback_run_end_to_end(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main([])
    out = capsys.readouterr().out.splitlines()
    folder = tmp_path / "out/pushing/corridor"
    files = ["estimate.npz", "plan.npz", "playback.html", "plots.png", "report.json"]
    assert sorted(p.name for p in folder.iterdir()) == files
    assert out[-2].startswith(f"wrote {folder.relative_to(tmp_path)}/{{plan.npz, report.json")
    assert all(name in out[-2] for name in files)
    assert (code == 0) == out[-1].startswith("result: achieved (") and code in (0, 1)
    rep = json.loads((folder / "report.json").read_text())
    assert rep["closed_loop"]["replan_rate_hz"] == 10.0
    kept = (folder / "playback.html").read_bytes()
    assert playback_main([str(folder / "plan.npz")]) == 0
    assert (folder / "playback.html").read_bytes() == kept and (folder / "replay.html").is_file()
