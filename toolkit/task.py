"""The task contract: what a task's builder returns, and the shape every task package follows.

A task package (``tasks/<name>/``) exposes six names, the same in every task
(:class:`TaskModule`):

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

Settings a task has beyond these belong in its ``Scenario`` or in a settings dataclass passed
to a builder of its own (a staged task's ``build_stage(scenario, model, stage)``), not in
extra ``build`` parameters; a function may take further keyword-only parameters with
defaults (the run settings of ``plan``), never ``*args`` or ``**kwargs``. :func:`check_task`
verifies the names and these signatures; the benchmark and the tests loop over tasks through
them instead of matching names.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, is_dataclass, replace
from types import ModuleType
from typing import Any, Protocol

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

    def with_progress(self, progress: Callable[[dict], None] | None) -> TaskProblem:
        """The same problem with ``progress`` in its solve options (a dict per homotopy step)."""
        return replace(self, solve_options=replace(self.solve_options, progress=progress))

    def solve(self, **kwargs: Any) -> Plan:
        """Solve with the task's guess, signals and options (kwargs go to Solver.solve)."""
        kwargs.setdefault("guess", self.guess)
        if self.signals is not None:
            kwargs.setdefault("signals", self.signals)
        return solve(self.problem, self.solve_options, **kwargs)


class TaskModule(Protocol):
    """The task contract as a type: what ``tasks.get(name)`` returns.

    Attributes:
        Scenario: A frozen dataclass describing one instance of the task.
        SCENARIOS: The built-in scenarios by name.
    """

    Scenario: type
    SCENARIOS: Mapping[str, Any]

    def load_model(self, scenario: Any) -> Any:
        """The task's physical numbers for a scenario, read from its MJCF."""

    def build(self, scenario: Any, model: Any) -> TaskProblem:
        """The scenario's problem, guess, signals and solve options."""

    def plan(self, scenario: Any, model: Any) -> Plan:
        """The recommended solve of the scenario."""

    def validate(self, plan: Plan, scenario: Any, model: Any) -> dict:
        """The plan run in MuJoCo: a JSON-serialisable report."""


def _contract_parameters() -> dict[str, tuple[str, ...]]:
    """The positional parameters of each function of :class:`TaskModule`, ``self`` left out."""
    out = {}
    for fname in CONTRACT:
        fn = getattr(TaskModule, fname, None)
        if inspect.isfunction(fn):
            out[fname] = tuple(inspect.signature(fn).parameters)[1:]
    return out


#: Function name -> the names of its contract parameters, in order.
SIGNATURES = _contract_parameters()


def _signature_problems(fname: str, fn: Any) -> list[str]:
    """What is wrong with the signature of a task's function ``fname`` (empty: nothing)."""
    want = SIGNATURES[fname]
    if not callable(fn):
        return [f"{fname} is not callable"]
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return [f"{fname} has no inspectable signature"]
    params = list(sig.parameters.values())
    head = params[: len(want)]
    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    expected = f"{fname}({', '.join(want)})"
    if [p.name for p in head] != list(want) or any(p.kind not in positional for p in head):
        return [f"{fname}{sig} does not start with the contract's {expected}"]
    out = []
    for p in params[len(want) :]:
        if p.kind is inspect.Parameter.VAR_POSITIONAL:
            out.append(f"{fname}{sig}: *{p.name} is not allowed")
        elif p.kind is inspect.Parameter.VAR_KEYWORD:
            out.append(f"{fname}{sig}: **{p.name} is not allowed (name each setting)")
        elif p.kind is not inspect.Parameter.KEYWORD_ONLY:
            out.append(f"{fname}{sig}: {p.name} beyond {expected} must be keyword-only")
        elif p.default is inspect.Parameter.empty:
            out.append(f"{fname}{sig}: keyword-only {p.name} needs a default")
    return out


def check_task(module: ModuleType) -> None:
    """Check that a module follows the task contract (:class:`TaskModule`).

    The six names exist; ``Scenario`` is a frozen dataclass and ``SCENARIOS`` maps names to
    instances of it; ``load_model``, ``build``, ``plan`` and ``validate`` take the contract's
    parameters first, by name and in order, and any further parameter is keyword-only with a
    default (no ``*args``, no ``**kwargs``).

    Args:
        module: a task package.

    Raises:
        ProblemError: naming every missing or malformed part.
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
    problems = [msg for f in SIGNATURES for msg in _signature_problems(f, getattr(module, f))]
    if problems:
        raise ProblemError(f"task {name}: " + "; ".join(problems) + " (see toolkit.task)")
