"""What a plan_pushing command asks for: checked arguments, the variant's name, its folder."""

from __future__ import annotations

import argparse
import math

import numpy as np

from tasks.pushing.geometry import as_row
from tasks.pushing.model import TABLE_GEOM, PushingScene
from tasks.pushing.scenarios import Scenario
from toolkit.cli import ArgParser, RequestError, check_out  # noqa: F401 (the runners import them here)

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
    for ob in args.obstacle or ():
        _finite("--obstacle", ("X", "Y", "HALF_SIZE"), ob)
        if ob[2] <= 0:
            raise RequestError(f"HALF_SIZE is {ob[2]:g} m; give a size > 0", "--obstacle")
    if args.N is not None and args.N < MIN_N:
        raise RequestError(f"N = {args.N}: a plan needs at least {MIN_N} intervals", "--N")
    if args.no_obstacles and args.obstacle:
        raise RequestError("--obstacle and --no-obstacles contradict each other", "--obstacle")
    if args.no_sim and (args.open_loop or args.closed_loop):
        which = "--open-loop" if args.open_loop else "--closed-loop"
        raise RequestError(f"--no-sim runs no MuJoCo, {which} asks for one", which)
    check_conditions(args)


CONDITIONS = {"pose_noise": (0.0, 0.0), "latency": 0.0, "friction_scale": 1.0,
              "mass_scale": 1.0, "seed": 0}  # fmt: skip
"""Closed-loop conditions of the command line at their defaults (a clean simulation)."""


def check_conditions(args: argparse.Namespace) -> None:
    """Refuse noise, latency or scales that are not finite, negative or zero where needed.

    Raises:
        RequestError: Naming the flag.
    """
    noise = getattr(args, "pose_noise", None)
    if noise is not None:
        _finite("--pose-noise", ("SIGMA_M", "SIGMA_RAD"), noise)
        if min(noise) < 0:
            raise RequestError(f"noise {noise[0]:g} m, {noise[1]:g} rad: give sigmas >= 0",
                               "--pose-noise")  # fmt: skip
    lat = getattr(args, "latency", None)
    if lat is not None:
        _finite("--latency", ("SECONDS",), [lat])
        if lat < 0:
            raise RequestError(f"latency {lat:g} s: give a delay >= 0", "--latency")
    for flag, key in (("--friction-scale", "friction_scale"), ("--mass-scale", "mass_scale")):
        v = getattr(args, key, None)
        if v is not None:
            _finite(flag, ("F",), [v])
            if v <= 0:
                raise RequestError(f"scale {v:g}: give a factor > 0", flag)
    if getattr(args, "seed", None) is not None and args.seed < 0:
        raise RequestError(f"seed {args.seed}: give an integer >= 0", "--seed")


def add_condition_flags(ap: argparse.ArgumentParser) -> None:
    """Add --pose-noise, --latency, --friction-scale, --mass-scale and --seed to a parser.

    Any runner with a pushing closed loop can share them (with :func:`check_conditions` and
    :func:`conditions`, whose keys are :class:`tasks.pushing.ClosedLoopOptions` fields).
    """
    cl = ap.add_argument_group("closed-loop conditions (a real cell)")
    cl.add_argument(
        "--pose-noise",
        nargs=2,
        type=float,
        metavar=("SIGMA_M", "SIGMA_RAD"),
        help="Gaussian noise of the measured slider position (each axis) and "
        "heading; the controller plans from a Kalman filter's estimate",
    )
    cl.add_argument(
        "--latency",
        type=float,
        metavar="SECONDS",
        help="age of a slider pose measurement when it reaches the controller",
    )
    cl.add_argument(
        "--friction-scale",
        type=float,
        metavar="F",
        help="MuJoCo's slider friction (table and pusher) over the planner's",
    )
    cl.add_argument(
        "--mass-scale", type=float, metavar="F", help="MuJoCo's slider mass over the planner's"
    )
    cl.add_argument("--seed", type=int, metavar="S", help="seed of the measurement noise (0)")


def conditions(args: argparse.Namespace) -> dict:
    """The closed-loop conditions asked for, defaults filled in (keys of CONDITIONS)."""
    out = {}
    for key, default in CONDITIONS.items():
        v = getattr(args, key, None)
        out[key] = default if v is None else (tuple(float(x) for x in v) if key == "pose_noise"
                                              else v)  # fmt: skip
    return out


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
    if args.face is not None:
        parts.append(f"face_{args.face}")
    if args.N is not None:
        parts.append(f"N{args.N}")
    for key, default in defaults.items():
        val = getattr(args, key)
        if val != default:
            parts.append(key if isinstance(val, bool) else f"{key}_{val}")
    cond = conditions(args)
    short = {"latency": "latency", "friction_scale": "friction", "mass_scale": "mass"}
    if cond["pose_noise"] != CONDITIONS["pose_noise"]:
        parts.append("noise_" + "_".join(_num(v) for v in cond["pose_noise"]))
    for key, word in short.items():
        if cond[key] != CONDITIONS[key]:
            parts.append(f"{word}_{_num(cond[key])}")
    if cond["seed"] != CONDITIONS["seed"]:
        parts.append(f"seed_{cond['seed']}")
    return "-".join([args.scenario, *parts])


def check_on_table(task: Scenario, scene: PushingScene) -> None:
    """Refuse a start or goal whose slider footprint is not on the table.

    Raises:
        RequestError: Naming --goal.
    """
    half = scene.model.geom(TABLE_GEOM).size[:2]
    reach = float(np.hypot(scene.params.half_x, scene.params.half_y))
    for what, pose in (("goal", task.goal), ("start", task.start)):
        if abs(pose[0]) + reach > half[0] or abs(pose[1]) + reach > half[1]:
            raise RequestError(
                f"the {what} ({pose[0]:g}, {pose[1]:g}) m puts the slider off the table "
                f"(|x| <= {half[0] - reach:.2f} m, |y| <= {half[1] - reach:.2f} m)",
                "--goal",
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
        **{k: list(v) if k == "pose_noise" else v for k, v in conditions(args).items()},
    }
