"""The belt_drive task: route a belt over a second pulley with two hands (see toolkit.task).

Beyond the contract: :class:`RoutingStage` and :func:`build_stage` (the routing problem with
other settings than :func:`build`'s), :func:`layout` (a layout from its numbers) and
:func:`default_belt_length` (the belt a layout gets by default) [m]; for tasks that carry the
belt with robots: :func:`scene_xml` (the scene), :func:`hand_path`, :func:`keypoint_belt`,
:func:`keypoint_path` (a plan's hands and keypoints), :func:`drive_test`, :func:`stretch` and
the replay's thresholds (the checks of a routed belt).
"""

from tasks.belt_drive.keypoints import hand_path, keypoint_belt, keypoint_path
from tasks.belt_drive.model import BeltModel, load_model
from tasks.belt_drive.problem import RoutingStage, build, build_stage
from tasks.belt_drive.replay import (
    MAX_LENGTH_STRETCH,
    MAX_RATIO_ERROR,
    MIN_WRAP_DEG,
    RETRACT_FORCE,
    drive_test,
    stretch,
)
from tasks.belt_drive.scenarios import (
    SCENARIOS,
    Scenario,
    default_belt_length,
    layout,
    random_layouts,
)
from tasks.belt_drive.scene import scene_xml
from tasks.belt_drive.solve import plan
from tasks.belt_drive.validate import validate

__all__ = [
    "MAX_LENGTH_STRETCH",
    "MAX_RATIO_ERROR",
    "MIN_WRAP_DEG",
    "RETRACT_FORCE",
    "SCENARIOS",
    "BeltModel",
    "RoutingStage",
    "Scenario",
    "build",
    "build_stage",
    "default_belt_length",
    "drive_test",
    "hand_path",
    "keypoint_belt",
    "keypoint_path",
    "layout",
    "random_layouts",
    "load_model",
    "plan",
    "scene_xml",
    "stretch",
    "validate",
]
