"""Validation of a belt-routing plan: its hand path replayed in MuJoCo, plan vs simulated belt."""

from __future__ import annotations

import numpy as np

from tasks.belt_drive.keypoints import KeypointBelt, hand_path, keypoint_belt
from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.problem import check_model
from tasks.belt_drive.replay import BeltReplayReport, replay_gripper_path
from tasks.belt_drive.scenarios import Scenario
from toolkit.errors import ProblemError
from toolkit.plan import Plan

#: Hold after the release before the replay's settling starts [s].
HOLD = 0.2


def plan_belt(plan: Plan, model: BeltModel) -> KeypointBelt:
    """The keypoint belt a plan was made with (checked against the plan's metadata).

    Raises:
        ProblemError: The plan's keypoint vertices are not the default keypoint belt's.
    """
    belt = keypoint_belt(model)
    meta = plan.meta.get("keypoint_vertices")
    if meta is not None and list(meta) != belt.vertices:
        raise ProblemError(f"plan keypoints {list(meta)} are not the belt's {belt.vertices}")
    return belt


def replay_path(
    model: BeltModel,
    times: np.ndarray,
    hands: np.ndarray,
    grasp_vertices: tuple[int, ...],
    record_dt: float | None = None,
) -> tuple[BeltReplayReport, float]:
    """Replay a hand path that ends at the release, holding HOLD after it.

    Args:
        model: The belt model.
        times: (T,) times [s]; the hands release at ``times[-1]``.
        hands: (T, H, 3) hand positions [m].
        grasp_vertices: Vertex held by each hand.
        record_dt: Record body poses every record_dt [s] (for playback), or None.

    Returns:
        The replay report and the release time [s].
    """
    rel = float(times[-1])
    rt = np.append(times, rel + HOLD)
    rh = np.concatenate([hands, hands[-1:]], axis=0)
    rep = replay_gripper_path(model, rt, rh, rel, tuple(grasp_vertices), record_dt=record_dt)
    return rep, rel


def sim_entry(rep: BeltReplayReport, source: str, release: float) -> dict:
    """The report's ``sim`` entry: the replay report, what path it replayed, its release time."""
    return rep.to_dict() | {"path_source": source, "release_time_s": release}


def validate(plan: Plan, scenario: Scenario, model: BeltModel) -> dict:
    """Replay a plan's hand path in MuJoCo: release, tension, one revolution of pulley 1.

    Returns:
        The replay report (wrap angles, transmission ratio, ``success``, ...), as the
        ``sim`` entry of the runner's report.json.

    Raises:
        ProblemError: The model was not loaded for the scenario, or the plan is not a belt plan.
    """
    check_model(scenario, model)
    belt = plan_belt(plan, model)
    times, hands = hand_path(plan)
    rep, rel = replay_path(model, times, hands, belt.grasp_vertices)
    return sim_entry(rep, "plan", rel)


def keypoint_agreement(belt: KeypointBelt, times, keypoints, recording: dict) -> dict:
    """Distance [m] between the planned keypoints and their MuJoCo belt vertices over the plan.

    Args:
        belt: The keypoint belt of the plan.
        times: (T,) plan node times [s].
        keypoints: (T, K, 3) planned keypoints [m].
        recording: ``BeltReplayReport.recording`` of the replay of the same hand path.

    Returns:
        max/final distance of the grasped strand's middle keypoint, max distance over the other
        free keypoints (the slack long side), per-keypoint maxima [m].
    """
    names = recording["body_names"]
    rt, xpos = recording["times"], recording["xpos"]
    times = np.asarray(times, dtype=float)
    sim = np.stack(
        [
            np.stack(
                [np.interp(times, rt, xpos[:, names.index(f"belt_{v}"), j]) for j in range(3)], 1
            )
            for v in belt.vertices
        ],
        1,
    )
    err = np.linalg.norm(sim - keypoints, axis=2)
    others = [j for j in belt.free if j != belt.middle]
    return {
        "strand_middle_max_m": float(err[:, -1].max()),
        "strand_middle_final_m": float(err[-1, -1]),
        "long_side_max_m": float(err[:, others].max()),
        "per_keypoint_max_m": err.max(axis=0).tolist(),
        "keypoint_vertices": list(belt.vertices),
    }
