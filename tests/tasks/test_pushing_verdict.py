"""The verdict of a pushing run: exit code and the reason in words."""

import numpy as np

from tasks.pushing.summary import HEADING_TOL_DEG, POSITION_TOL, verdict
from toolkit.plan import Plan


def plan(status="solved") -> Plan:
    return Plan("p", status, ["push"], {"push": 2}, {"push": 1.0}, {}, {})


def closed(pos=0.004, head_deg=0.9, pen=0.0) -> dict:
    return {"final_position_error_m": pos, "final_heading_error_rad": np.radians(head_deg),
            "max_penetration_m": pen}  # fmt: skip


def test_a_closed_loop_on_target_exits_0():
    code, why = verdict(plan(), {"audit": {"passed": True}, "closed_loop": closed()}, "solved")
    assert code == 0 and why == "solved, audit passed, closed loop on target"


def test_a_closed_loop_off_target_exits_1_saying_by_how_much():
    rep = {"audit": {"passed": True}, "closed_loop": closed(pos=2.48, pen=0.0041)}
    code, why = verdict(plan(), rep, "solved")
    assert code == 1 and why.startswith("closed loop off target: it ends 248.0 cm")
    assert f"target {POSITION_TOL * 100:g} cm / {HEADING_TOL_DEG:g} deg" in why
    assert "penetrates an obstacle by 4.1 mm" in why


def test_a_failed_solve_and_a_failed_audit_exit_1_with_their_reason():
    code, why = verdict(plan("infeasible"), {}, "infeasible")
    assert code == 1 and why.startswith("not solved (infeasible): Ipopt found no feasible point")
    rep = {"audit": {"passed": False, "reason": "the slider enters obstacle_1 by 1.1 mm"}}
    code, why = verdict(plan("unsafe_between_nodes"), rep, "solved")
    assert code == 1 and why == "unsafe_between_nodes: the slider enters obstacle_1 by 1.1 mm"
