"""What a push must satisfy before it is planned: on the table, clear of obstacles, in reach."""

from __future__ import annotations

import numpy as np

from tasks.pushing.model import TABLE_GEOM, PushingScene
from tasks.pushing.problem import check_feasible
from tasks.pushing.scenarios import Scenario
from toolkit.errors import InfeasibleError


class OutOfReachError(InfeasibleError):
    """The goal is farther from the start than the pusher can push it in the allowed time."""


def check_on_table(task: Scenario, scene: PushingScene) -> None:
    """Refuse a start or goal whose slider footprint is not on the table.

    Raises:
        InfeasibleError: Naming the pose and the table's limits.
    """
    half = scene.model.geom(TABLE_GEOM).size[:2]
    reach = float(np.hypot(scene.params.half_x, scene.params.half_y))
    for what, pose in (("goal", task.goal), ("start", task.start)):
        if abs(pose[0]) + reach > half[0] or abs(pose[1]) + reach > half[1]:
            raise InfeasibleError(
                f"the {what} ({pose[0]:g}, {pose[1]:g}) m puts the slider off the table "
                f"(|x| <= {half[0] - reach:.2f} m, |y| <= {half[1] - reach:.2f} m)"
            )


def reach_reason(task: Scenario) -> str | None:
    """Why the goal cannot be reached in the allowed time at the pusher's speed, or None.

    The slider moves no faster than the pusher, so it travels at most v_max times the
    longest allowed duration.
    """
    dist = float(np.hypot(task.goal[0] - task.start[0], task.goal[1] - task.start[1]))
    longest = (
        task.duration if task.duration is not None else sum(hi for _, hi in task.duration_bounds)
    )
    most = task.v_max * longest
    if dist <= most:
        return None
    return (
        f"the goal is {dist:.2f} m from the start but the pusher covers at most "
        f"{task.v_max:g} m/s x {longest:g} s = {most:.2f} m"
    )


def check_request(task: Scenario, scene: PushingScene) -> None:
    """Refuse a push that cannot be planned: off the table, into an obstacle, out of reach.

    Raises:
        InfeasibleError: The start or goal is off the table or nearer an obstacle than the
            margin.
        OutOfReachError: The goal is out of reach (:func:`reach_reason` says why).
    """
    check_on_table(task, scene)
    check_feasible(task, scene.params)
    why = reach_reason(task)
    if why is not None:
        raise OutOfReachError(why)
