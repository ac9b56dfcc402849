"""The pendulum task: the smallest task package, and the one to copy for a new task.

A task package has the same six names in every task (see :mod:`toolkit.task`)::

    from tasks import pendulum
    scenario = pendulum.SCENARIOS["swing_up"]
    model = pendulum.load_model(scenario)        # numbers read from models/pendulum/*.xml
    plan = pendulum.plan(scenario, model)        # build(scenario, model).solve()
    report = pendulum.validate(plan, scenario, model)   # the plan tracked in MuJoCo

To make a new task, copy this folder to ``tasks/<name>/`` and ``models/pendulum/`` to
``models/<name>/``, then change the physics:

- ``models/<name>/*.xml`` + ``README.md``: the MJCF and where each of its numbers comes from;
- ``scenarios.py``: the fields that describe one problem instance and the built-in ones;
- ``model.py``: read the numbers the equations need from MuJoCo's compiled model;
- ``problem.py``: state the problem (states, controls, dynamics, costs, contact pairs);
- ``validate.py``: run the plan in MuJoCo and report how far physics ends from the plan
  (:mod:`toolkit.sim.tracking` holds the generic tracking loop it uses);
- add the name to ``tasks.TASKS`` and a ``tests/tasks/test_<name>.py`` that goes through
  these names.
"""

from tasks.pendulum.model import PendulumModel, load_model
from tasks.pendulum.problem import build, plan
from tasks.pendulum.scenarios import SCENARIOS, Scenario
from tasks.pendulum.validate import validate

__all__ = ["SCENARIOS", "PendulumModel", "Scenario", "build", "load_model", "plan", "validate"]
