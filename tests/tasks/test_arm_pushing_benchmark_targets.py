"""The arm benchmark's target table counts deadline misses over every timed run."""

import numpy as np

from tasks.arm_pushing.benchmark import targets


def _run(err_m: float, misses: int, replans: int) -> dict:
    return {"final_position_error_m": err_m, "final_heading_error_rad": np.radians(1.0),
            "arm_collisions": 0, "deadline_misses": misses, "replans": replans,
            "max_joint_limit_violation_rad": 0.0, "max_torque_ratio": 0.5,
            "replan_time_median_s": 0.02, "replan_time_max_s": 0.07,
            "replan_cpu_time_p95_s": 0.05}  # fmt: skip


def test_the_targets_count_misses_over_the_corridor_and_every_random_goal():
    res = {"corridor": {"closed_loop": _run(0.003, 10, 100), "plan_time_s": 1.0},
           "random": [{"closed_loop": _run(0.01, 5, 200)}, {"closed_loop": _run(0.05, 0, 100)},
                      {"closed_loop": None}],
           "link_obstacle": None}  # fmt: skip
    t = targets(res)
    assert t["deadline_misses_all_runs"] == "15 / 400 (3.8 %, target <= 2 %)"
    assert t["random_within_2cm_5deg"].startswith("1 / 3")  # 5 cm off and no run are misses
    assert t["corridor_replan_cpu_p95_s"] == 0.05
    assert t["corridor_closed_loop_1cm_3deg"] and not t["random_target_met"]
