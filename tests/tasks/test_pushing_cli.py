"""The pushing runners (plan_pushing, playback): outputs, report fields, exit codes."""

import json

from tasks.pushing.cli import main
from tasks.pushing.playback_cli import main as playback_main
from toolkit.plan import Plan

REPORT_FIELDS = [
    "task", "scenario", "status", "solve_time_s", "iterations", "homotopy_steps", "attempts",
    "max_dynamics_defect", "max_complementarity_residual", "min_clearance_m", "calibration",
    "sim", "closed_loop",
]  # fmt: skip


def test_plan_only_run_writes_plan_and_report_with_its_fields(tmp_path, capsys):
    args = ["--scenario", "straight", "--goal", "0.1", "0", "0", "--N", "20", "--no-sim",
            "--no-html", "--obstacle", "0.05", "0.15", "0.03", "--out", str(tmp_path)]  # fmt: skip
    assert main(args) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[-5].startswith("straight: solved in ")
    assert out[-3:-1] == ["MuJoCo open loop: not run", "MuJoCo closed loop: not run"]
    rep = json.loads((tmp_path / "report.json").read_text())
    assert list(rep) == REPORT_FIELDS
    assert rep["status"] == "solved" and rep["sim"] is None and rep["min_clearance_m"] > 0
    meta = Plan.load(tmp_path / "plan.npz").meta
    assert meta["obstacles"] == [[0.05, 0.15, 0.03]] and meta["goal"] == [0.1, 0.0, 0.0]
    assert (tmp_path / "plots.png").is_file()
    # the playback runner rebuilds the scenario from the plan file
    assert playback_main([str(tmp_path / "plan.npz"), "--no-sim"]) == 0
    assert (tmp_path / "playback.html").is_file()


def test_bad_requests_exit_2_with_one_error_line(tmp_path, capsys):
    args = ["--scenario", "corridor", "--goal", "0.5", "0.62", "0", "--no-sim", "--out",
            str(tmp_path)]  # fmt: skip
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "goal" in err[0]
    assert playback_main([str(tmp_path / "missing.npz")]) == 2
    assert capsys.readouterr().err.startswith("error: cannot replay")
