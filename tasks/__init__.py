"""Task packages, one per task, all of the same shape (see :mod:`toolkit.task`).

Each ``tasks/<name>/`` holds ``scenarios.py`` (frozen ``Scenario``, ``SCENARIOS``),
``model.py`` (``load_model``: physical numbers read from ``models/<name>/``), ``problem.py``
(``build(scenario, model) -> TaskProblem``), ``validate.py`` (MuJoCo replay -> report dict)
and ``outputs.py`` (figures, playback). :func:`get` imports one by name; :data:`TASKS` lists
them in the order the benchmark runs them.
"""

from __future__ import annotations

import dataclasses
import importlib
from types import ModuleType

from toolkit.errors import ProblemError

#: Task package names.
TASKS = (
    "pendulum",
    "acrobot",
    "cartpole",
    "pushing",
    "reach",
    "belt_drive",
    "arm_pushing",
    "arm_belt",
)


def get(name: str) -> ModuleType:
    """Import a task package by name.

    Raises:
        ProblemError: unknown task (the message lists the known ones).
    """
    if name not in TASKS:
        raise ProblemError(f"unknown task {name!r}; choose from {', '.join(TASKS)}")
    return importlib.import_module(f"tasks.{name}")


def scenario(task: str | ModuleType, name: str, **overrides):
    """A built-in scenario of a task, with fields replaced.

    Raises:
        ProblemError: unknown scenario or field.
    """
    mod = get(task) if isinstance(task, str) else task
    if name not in mod.SCENARIOS:
        raise ProblemError(f"unknown scenario {name!r}; choose from {sorted(mod.SCENARIOS)}")
    base = mod.SCENARIOS[name]
    fields = {f.name for f in dataclasses.fields(base)}
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise ProblemError(f"scenario {name!r} has no field(s) {unknown}; fields: {sorted(fields)}")
    return dataclasses.replace(base, **overrides)
