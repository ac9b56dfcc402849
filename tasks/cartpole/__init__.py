"""The cart-pole task: swing-up, minimum-time swing-up and swing-up between soft walls.

Besides the task contract (see :mod:`toolkit.task` and ``tasks.pendulum``), the package holds
the estimation of cart mass, pole mass and wall stiffness from data (``estimation``, data from
``walls_data`` and ``walls_scene``; runner ``estimation_cli``).
"""

from tasks.cartpole.dynamics import CartPoleParams, SoftWalls, mass_matrix_rhs
from tasks.cartpole.model import CartPoleModel, load_model
from tasks.cartpole.problem import build, plan
from tasks.cartpole.scenarios import SCENARIOS, Scenario
from tasks.cartpole.validate import validate

__all__ = [
    "SCENARIOS",
    "CartPoleModel",
    "CartPoleParams",
    "Scenario",
    "SoftWalls",
    "build",
    "load_model",
    "mass_matrix_rhs",
    "plan",
    "validate",
]
