"""The task contract: what a task's builder returns, and the shape every task package follows.

A task package (``tasks/<name>/``) exposes five names, the same in every task:

- ``Scenario``: a frozen dataclass describing one instance of the task (goal, obstacles,
  horizon, ...); ``SCENARIOS``: ``{name: Scenario}`` of the built-in ones.
- ``load_model(scenario) -> model``: reads the task's physical numbers from its MJCF under
  ``models/<name>/`` (through MuJoCo's compiler); never constants in code.
- ``build(scenario, model) -> TaskProblem``: the :class:`toolkit.problem.Problem` with its
  guess, signals and solve options.
- ``plan(scenario, model) -> Plan``: the recommended way to solve it (``build(...).solve()``
  for most tasks; staged solves where a task needs them).
- ``validate(plan, scenario, model) -> dict``: runs the plan in MuJoCo and returns the report
  (JSON-serialisable), so that every plan is checked in physics it was not derived from.

:func:`check_task` verifies that a module has these names; the benchmark and the tests loop
over tasks through them instead of matching names.
"""

from __future__ import annotations

from dataclasses import dataclass, field, is_dataclass
from types import ModuleType
from typing import Any

from toolkit.errors import ProblemError
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.solve import SolveOptions, solve

#: The names every task package defines.
CONTRACT = ("Scenario", "SCENARIOS", "load_model", "build", "plan", "validate")


@dataclass(frozen=True)
class TaskProblem:
    """A task's problem, ready to solve.

    Attributes:
        problem: the problem statement.
        guess: initial guess (a dict of trajectories, a Plan, or None for the declared ones).
        signals: values of the problem's signals (NLP parameters), or None.
        solve_options: the options the task was tuned with.
    """

    problem: Problem
    guess: dict | Plan | None = None
    signals: dict | None = None
    solve_options: SolveOptions = field(default_factory=SolveOptions)

    def __post_init__(self) -> None:
        if not isinstance(self.problem, Problem):
            raise ProblemError(f"TaskProblem needs a toolkit Problem, got {type(self.problem)}")
        if not isinstance(self.solve_options, SolveOptions):
            raise ProblemError("TaskProblem.solve_options must be a toolkit SolveOptions")

    def solve(self, **kwargs: Any) -> Plan:
        """Solve with the task's guess, signals and options (kwargs go to Solver.solve)."""
        kwargs.setdefault("guess", self.guess)
        if self.signals is not None:
            kwargs.setdefault("signals", self.signals)
        return solve(self.problem, self.solve_options, **kwargs)


def check_task(module: ModuleType) -> None:
    """Check that a module follows the task contract.

    Args:
        module: a task package.

    Raises:
        ProblemError: naming the missing or malformed part.
    """
    name = getattr(module, "__name__", repr(module))
    missing = [n for n in CONTRACT if not hasattr(module, n)]
    if missing:
        raise ProblemError(f"task {name} lacks {', '.join(missing)} (see toolkit.task)")
    scen = module.Scenario
    params = getattr(scen, "__dataclass_params__", None)
    if not (is_dataclass(scen) and params is not None and params.frozen):
        raise ProblemError(f"task {name}: Scenario must be a frozen dataclass")
    bad = [k for k, v in module.SCENARIOS.items() if not isinstance(v, scen)]
    if not module.SCENARIOS or bad:
        raise ProblemError(f"task {name}: SCENARIOS must map names to Scenario ({bad})")
