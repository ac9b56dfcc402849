"""Toolkit for planning contact-rich robot manipulation with complementarity constraints.

Quick start::

    import casadi as ca
    import numpy as np
    from toolkit import Problem, solve

    prob = Problem("swing")                       # state the problem first ...
    th = prob.state("theta", 1, initial=0.0)      # [rad]
    om = prob.state("omega", 1, initial=0.0)      # [rad/s]
    u = prob.control("u", 1, lb=-10, ub=10)       # [N m]
    ph = prob.phase("swing", N=150, duration=7.5)
    ph.ode(th, om)
    ph.dae(prob.der(om) + 9.81 * ca.sin(th) - u)  # implicit rows f(xdot, x, u) = 0
    ph.running_cost(u**2)
    prob.final_state(th, np.pi)
    plan = solve(prob)                            # ... the method after (SolveOptions)
    print(plan.summary())

Contact is a complementarity pair between bounded algebraic variables
(``ph.complementarity(("lam", "lower"), ("s", "lower"))``), solved through a relaxation
homotopy. Robots: ``Robot.from_mjcf(path)``. Ready-made tasks are packages under ``tasks``
with one contract (``toolkit.task``).

The names here are what a first program needs; everything else lives in the submodules
(``toolkit.geometry``, ``toolkit.sim``, ``toolkit.control``, ``toolkit.viz``, ...). Apart from
the solver, names are imported on first use, so ``import toolkit`` stays light (no meshcat, no
matplotlib).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

# Bound eagerly: the function ``solve`` shares its name with the module ``toolkit.solve``, and
# a lazily bound name would be shadowed by the submodule once anything imports it.
from toolkit.solve import SolveOptions, Solver, solve

#: public name -> module that defines it
_EXPORTS = {
    "Problem": "toolkit.problem",
    "Phase": "toolkit.problem",
    "Homotopy": "toolkit.complementarity",
    "Plan": "toolkit.plan",
    "TaskProblem": "toolkit.task",
    "TaskModule": "toolkit.task",
    "WarmStart": "toolkit.options",
    "Replanning": "toolkit.control.replanning",
    "Deadline": "toolkit.control.replanning",
    "Robot": "toolkit.robot",
    "Obstacle": "toolkit.geometry.shapes",
    "distance_function": "toolkit.geometry.distance",
    "RecedingHorizon": "toolkit.control.mpc",
    "LinearFeedback": "toolkit.control.feedback",
    "Experiment": "toolkit.estimation",
    "estimate": "toolkit.estimation",
    "ToolkitError": "toolkit.errors",
}

__all__ = [
    "Deadline",
    "Experiment",
    "Homotopy",
    "LinearFeedback",
    "Obstacle",
    "Phase",
    "Plan",
    "Problem",
    "RecedingHorizon",
    "Replanning",
    "Robot",
    "SolveOptions",
    "Solver",
    "TaskModule",
    "TaskProblem",
    "ToolkitError",
    "WarmStart",
    "distance_function",
    "estimate",
    "solve",
]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from toolkit.complementarity import Homotopy
    from toolkit.control.feedback import LinearFeedback
    from toolkit.control.mpc import RecedingHorizon
    from toolkit.control.replanning import Deadline, Replanning
    from toolkit.errors import ToolkitError
    from toolkit.estimation import Experiment, estimate
    from toolkit.geometry.distance import distance_function
    from toolkit.geometry.shapes import Obstacle
    from toolkit.options import WarmStart
    from toolkit.plan import Plan
    from toolkit.problem import Phase, Problem
    from toolkit.robot import Robot
    from toolkit.task import TaskModule, TaskProblem


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'toolkit' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
