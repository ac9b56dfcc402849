"""The arm-belt runner: refusals with one error line, and the nominal run end to end (slow)."""

import json

import pytest

from tasks.arm_belt.cli import main


def _error_lines(capsys) -> list[str]:
    return [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]


def test_a_name_and_numbers_together_are_refused_with_one_error_line(capsys, tmp_path):
    assert main(["--layout", "nominal", "--x2", "0.2", "--out", str(tmp_path)]) == 2
    lines = _error_lines(capsys)
    assert len(lines) == 1 and lines[0].startswith("error: ") and "--layout" in lines[0]


def test_a_layout_beyond_the_arms_reach_exits_2_naming_the_arm(capsys, tmp_path):
    assert main(["--x2", "0.1", "--y2", "0.5", "--out", str(tmp_path)]) == 2
    lines = _error_lines(capsys)
    assert len(lines) == 1 and "beyond the left arm's reach" in lines[0]


@pytest.mark.slow
def test_the_nominal_routes_and_turns_in_mujoco_with_no_arm_collision_through_main(tmp_path):
    assert main(["--out", str(tmp_path)]) == 0
    for name in ("plan.npz", "report.json", "plots.png", "playback.html"):
        assert (tmp_path / name).stat().st_size > 0
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["status"] == "solved" and rep["routed"]
    assert min(rep["sim"]["wrap_angle_after_revolution_deg"]) >= 120.0
    assert rep["sim"]["ratio_error"] <= 0.10
    arms = rep["arms"]
    assert arms["arm_collisions"] == 0
    assert arms["max_joint_limit_violation_rad"] <= 1e-3
    assert arms["max_torque_ratio"] <= 1.0
    assert arms["max_grasp_tracking_error_m"] <= 5e-3
