"""The benchmark systems of REFERENCE.md by name, built through the task contract."""

from __future__ import annotations

from collections.abc import Callable

import tasks
from toolkit.problem import Problem

#: Tasks whose scenarios are the benchmark systems (name ``f"{task}_{scenario}"``).
BENCHMARK_TASK_NAMES = ("pendulum", "acrobot", "cartpole")


def build_problem(task: str, scenario: str) -> Problem:
    """The Problem of a task's scenario: ``build(sc, load_model(sc)).problem``."""
    mod = tasks.get(task)
    sc = mod.SCENARIOS[scenario]
    return mod.build(sc, mod.load_model(sc)).problem


def _builder(task: str, scenario: str) -> Callable[[], Problem]:
    return lambda: build_problem(task, scenario)


#: name -> zero-argument builder of the Problem with the reference settings.
BENCHMARK_TASKS: dict[str, Callable[[], Problem]] = {
    f"{task}_{key}": _builder(task, key)
    for task in BENCHMARK_TASK_NAMES
    for key in tasks.get(task).SCENARIOS
}
