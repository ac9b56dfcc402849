"""The benchmark systems of REFERENCE.md by name (used by the benchmark and the tests)."""

from __future__ import annotations

from collections.abc import Callable

from tasks.acrobot import problem as acrobot
from tasks.cartpole import problem as cartpole
from tasks.pendulum import problem as pendulum
from toolkit.problem import Problem

#: name -> builder of the Problem with the reference settings.
BENCHMARK_TASKS: dict[str, Callable[[], Problem]] = {
    "pendulum_swing_up": pendulum.swing_up,
    "pendulum_min_time": pendulum.swing_up_min_time,
    "pendulum_soft_walls": pendulum.soft_walls,
    "acrobot_swing_up": acrobot.swing_up,
    "cartpole_swing_up": cartpole.swing_up,
    "cartpole_min_time": cartpole.swing_up_min_time,
    "cartpole_soft_walls_lcs": lambda: cartpole.soft_walls("lcs"),
    "cartpole_soft_walls_light": lambda: cartpole.soft_walls("light"),
}
