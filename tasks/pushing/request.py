"""What a plan_pushing command asks for: checked arguments, the variant's name, its folder."""

from __future__ import annotations

import argparse
import math

from tasks.pushing import checks
from tasks.pushing.checks import reach_reason  # noqa: F401 (the runner imports it here)
from tasks.pushing.closed_loop_options import closed_loop_defaults
from tasks.pushing.estimation import Sensing
from tasks.pushing.geometry import as_row
from tasks.pushing.model import PushingScene
from tasks.pushing.scenarios import SCENARIOS, Scenario
from tasks.pushing.sim import Mismatch
from toolkit.cli import ArgParser, RequestError, check_out  # noqa: F401 (the runners import them here)
from toolkit.cli_planar import REPLAN_RATE_HZ, replan_options
from toolkit.errors import InfeasibleError, ToolkitError

MIN_N = 2
"""Fewest grid intervals per phase the runner accepts (the plan and its figures need 2)."""


def _finite(flag: str, names: tuple[str, ...], values) -> None:
    for name, v in zip(names, values, strict=True):
        if not math.isfinite(v):
            raise RequestError(f"{name} is {v}; give a finite number", flag)


def check_args(args: argparse.Namespace) -> None:
    """Refuse non-finite numbers, too small grids and flags that contradict each other.

    Raises:
        RequestError: Naming the argument.
    """
    if args.goal is not None:
        _finite("--goal", ("X", "Y", "THETA"), args.goal)
    for flag, rows in (("--obstacle", args.obstacle), ("--add-obstacle", args.add_obstacle)):
        for ob in rows or ():
            _finite(flag, ("X", "Y", "HALF_SIZE"), ob)
            if ob[2] <= 0:
                raise RequestError(f"HALF_SIZE is {ob[2]:g} m; give a size > 0", flag)
    if args.duration is not None:
        _finite("--duration", ("SECONDS",), (args.duration,))
        if args.duration <= 0:
            raise RequestError(f"{args.duration:g} s; give a duration > 0", "--duration")
        base = SCENARIOS[args.scenario]
        if base.duration is None or len(base.faces) > 1:
            raise RequestError(
                f"scenario {base.name} has a free duration (bounds "
                f"{list(base.duration_bounds)} s); --duration fixes a single-phase push's",
                "--duration",
            )
    if args.N is not None and args.N < MIN_N:
        raise RequestError(f"N = {args.N}: a plan needs at least {MIN_N} intervals", "--N")
    if args.no_obstacles and (args.obstacle or args.add_obstacle):
        raise RequestError("--obstacle and --no-obstacles contradict each other", "--obstacle")
    if args.no_sim and (args.open_loop or args.closed_loop):
        which = "--open-loop" if args.open_loop else "--closed-loop"
        raise RequestError(f"--no-sim runs no MuJoCo, {which} asks for one", which)
    check_conditions(args)
    replan_options(closed_loop_defaults(), args.replan_rate)


CONDITION_FLAGS = {"pose_noise": "--pose-noise", "latency": "--latency",
                   "friction_scale": "--friction-scale", "mass_scale": "--mass-scale",
                   "seed": "--seed"}  # fmt: skip
"""The closed-loop condition flags by the field they set (of Sensing or Mismatch)."""


def check_conditions(args: argparse.Namespace) -> None:
    """Refuse noise, latency, scales or seeds that their settings refuse.

    Raises:
        RequestError: Naming the flag.
    """
    conditions(args)


def _given(args: argparse.Namespace, key: str):
    v = getattr(args, key, None)
    if v is not None and key == "pose_noise":
        return tuple(float(x) for x in v)
    return v


def conditions(args: argparse.Namespace) -> tuple[Sensing, Mismatch]:
    """The closed-loop conditions asked for: what the controller senses, what MuJoCo simulates.

    Each value is checked once, by the dataclass it belongs to (:class:`Sensing`,
    :class:`Mismatch`); flags not given keep their defaults.

    Raises:
        RequestError: Naming the flag whose value is refused.
    """
    parts = {Sensing: ("pose_noise", "latency", "seed"), Mismatch: ("friction_scale", "mass_scale")}
    out = []
    for kind, keys in parts.items():
        given = {k: v for k in keys if (v := _given(args, k)) is not None}
        for key, v in given.items():  # one at a time: the error names its flag
            try:
                kind(**{key: v})
            except ToolkitError as exc:
                raise RequestError(str(exc), CONDITION_FLAGS[key]) from exc
        out.append(kind(**given))
    return out[0], out[1]


def add_condition_flags(ap: argparse.ArgumentParser) -> None:
    """Add --pose-noise, --latency, --friction-scale, --mass-scale and --seed to a parser.

    Any runner with a pushing closed loop can share them (with :func:`check_conditions` and
    :func:`conditions`, which turns them into a :class:`Sensing` and a :class:`Mismatch`).
    """
    cl = ap.add_argument_group("closed-loop conditions (a real cell)")
    cl.add_argument(
        "--pose-noise",
        nargs=2,
        type=float,
        metavar=("SIGMA_M", "SIGMA_RAD"),
        help="Gaussian noise (standard deviations) of the measured slider position, each "
        "axis [m], and heading [rad]; the controller plans from a Kalman filter's estimate",
    )
    cl.add_argument(
        "--latency",
        type=float,
        metavar="SECONDS",
        help="age of a slider pose measurement when it reaches the controller [s]",
    )
    cl.add_argument(
        "--friction-scale",
        type=float,
        metavar="F",
        help="MuJoCo's slider friction (table and pusher) over the planner's [-]",
    )
    cl.add_argument(
        "--mass-scale", type=float, metavar="F", help="MuJoCo's slider mass over the planner's [-]"
    )
    cl.add_argument("--seed", type=int, metavar="S", help="seed of the measurement noise (0)")


def check_scenario(task: Scenario, base: Scenario) -> None:
    """Refuse a face override on a mode sequence (its faces are the sequence).

    Raises:
        RequestError: Naming --face.
    """
    if len(base.faces) > 1 and task.faces != base.faces:
        raise RequestError(
            f"scenario {base.name} pushes on {', '.join(base.faces)} in sequence; --face "
            "applies to single-face scenarios",
            "--face",
        )


def _num(v: float) -> str:
    return f"{v:g}".replace("-", "m")


def variant_name(args: argparse.Namespace, defaults: dict) -> str:
    """``<scenario>`` for the built-in request, else ``<scenario>-<what changed>``.

    Args:
        args: The parsed command line.
        defaults: Default values of the options that are not scenario fields
            (``reformulation``, ``calibration``).
    """
    parts = []
    if args.goal is not None:
        parts.append("goal_" + "_".join(_num(v) for v in args.goal))
    if args.no_obstacles:
        parts.append("no_obstacles")
    elif args.obstacle:
        parts.append("obstacles_" + "_".join(_num(v) for ob in args.obstacle for v in ob))
    if getattr(args, "add_obstacle", None):
        parts.append("add_" + "_".join(_num(v) for ob in args.add_obstacle for v in ob))
    if getattr(args, "duration", None) is not None:
        parts.append(f"duration_{_num(args.duration)}")
    if args.face is not None:
        parts.append(f"face_{args.face}")
    if args.N is not None:
        parts.append(f"N{args.N}")
    for key, default in defaults.items():
        val = getattr(args, key)
        if val != default:
            parts.append(key if isinstance(val, bool) else f"{key}_{val}")
    sensing, world = conditions(args)
    base_sensing, base_world = Sensing(), Mismatch()
    if sensing.pose_noise != base_sensing.pose_noise:
        parts.append("noise_" + "_".join(_num(v) for v in sensing.pose_noise))
    if sensing.latency != base_sensing.latency:
        parts.append(f"latency_{_num(sensing.latency)}")
    for key, word in (("friction_scale", "friction"), ("mass_scale", "mass")):
        if getattr(world, key) != getattr(base_world, key):
            parts.append(f"{word}_{_num(getattr(world, key))}")
    if sensing.seed != base_sensing.seed:
        parts.append(f"seed_{sensing.seed}")
    rate = getattr(args, "replan_rate", REPLAN_RATE_HZ)
    if rate != REPLAN_RATE_HZ:
        parts.append(f"replan_{_num(rate)}hz")
    return "-".join([args.scenario, *parts])


def check_on_table(task: Scenario, scene: PushingScene) -> None:
    """Refuse a start or goal whose slider footprint is not on the table.

    Raises:
        RequestError: Naming --goal (the words of :func:`tasks.pushing.checks.check_on_table`).
    """
    try:
        checks.check_on_table(task, scene)
    except InfeasibleError as exc:
        raise RequestError(str(exc), "--goal") from exc


def request_record(task: Scenario, args: argparse.Namespace) -> dict:
    """What defines a result (compared with an existing report before overwriting it)."""
    return {
        "scenario": args.scenario,
        "goal": [float(v) for v in task.goal],
        "start": [float(v) for v in task.start],
        "obstacles": [as_row(ob) for ob in task.obstacles],
        "faces": list(task.faces),
        "N": task.N,
        "reformulation": args.reformulation,
        "calibration": args.calibration,
        "repair": not getattr(args, "no_repair", False),
        **_condition_record(*conditions(args)),
        "duration": task.duration,
        "replan_rate_hz": float(getattr(args, "replan_rate", REPLAN_RATE_HZ)),
    }


def _condition_record(sensing: Sensing, world: Mismatch) -> dict:
    """The conditions as the request records them: pose_noise, latency, scales, seed."""
    return {"pose_noise": list(sensing.pose_noise), "latency": sensing.latency,
            "friction_scale": world.friction_scale, "mass_scale": world.mass_scale,
            "seed": sensing.seed}  # fmt: skip
