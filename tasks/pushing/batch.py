"""Pushes in bulk: one seeded random push task per item, planned and validated in MuJoCo."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from tasks.pushing.model import load_model
from tasks.pushing.outputs import plan_meta, report
from tasks.pushing.scenarios import Scenario, random_tasks
from tasks.pushing.solve import plan as plan_push
from tasks.pushing.validate import run_validation
from toolkit.batch import Item, Outcome, make_items
from toolkit.errors import ProblemError

#: A plan counts as solved only with complementarity this small (as the pushing benchmark).
COMPLEMENTARITY_TOL = 1e-6


@dataclass(frozen=True)
class PushBatch:
    """Settings of a batch of random pushes (the same for every item; the seed draws the task).

    Attributes:
        closed_loop: Validate in closed loop (re-planning at 10 Hz) instead of open loop.
        half_size: Goals and obstacle centres in a square of this half side [m].
        n_obstacles: Square obstacles per task.
        duration: Push duration [s].
        N: Grid intervals of the plan.
        position_tol: Closed loop: final slider position error to count as a success [m].
        heading_tol: Closed loop: final heading error to count as a success [rad].
    """

    closed_loop: bool = False
    half_size: float = 0.3
    n_obstacles: int = 2
    duration: float = 10.0
    N: int = 100
    position_tol: float = 0.02
    heading_tol: float = float(np.radians(5.0))

    def check(self) -> None:
        """Refuse settings no push can use.

        Raises:
            ProblemError: naming the setting.
        """
        if not (self.half_size >= 0.1 and self.duration > 0 and self.N >= 2):
            raise ProblemError("need half_size >= 0.1 m, duration > 0 s and N >= 2")
        if self.n_obstacles < 0 or not (self.position_tol > 0 and self.heading_tol > 0):
            raise ProblemError("need n_obstacles >= 0 and positive tolerances")


def draw_task(seed: int, settings: PushBatch) -> Scenario:
    """The random push of a seed, drawn as :func:`tasks.pushing.random_tasks` draws them."""
    task = random_tasks(1, seed, half_size=settings.half_size, n_obstacles=settings.n_obstacles,
                        duration=settings.duration)[0]  # fmt: skip
    return replace(task, name=f"push_{seed}", N=settings.N)


def push_items(n: int, seed: int, settings: PushBatch) -> list[Item]:
    """``n`` items (ids ``000000``...) whose seeds derive from ``seed``, each with the settings."""
    settings.check()
    return make_items(n, seed, asdict(settings))


def batch_config(seed: int, settings: PushBatch) -> dict:
    """What a dataset folder records of the batch (a re-run must match it; n may grow)."""
    return {"task": "pushing", "seed": int(seed), **asdict(settings)}


def _errors(block: dict | None, prefix: str) -> dict:
    if not block:
        return {}
    return {
        f"{prefix}_position_error_m": block["final_position_error_m"],
        f"{prefix}_heading_error_rad": block["final_heading_error_rad"],
        f"{prefix}_max_penetration_m": block["max_penetration_m"],
    }


def succeeded(solved: bool, clearance: float | None, closed: dict | None, settings: PushBatch):
    """A solved plan clear of the obstacles, and in closed loop within the tolerances."""
    ok = solved and (clearance is None or clearance >= 0.0)
    if settings.closed_loop:
        ok = ok and bool(closed) and closed["final_position_error_m"] <= settings.position_tol
        ok = ok and closed["final_heading_error_rad"] <= settings.heading_tol
    return bool(ok)


def push_item(item: Item) -> Outcome:
    """Draw, plan and validate one push; the plan and its report as the item's files.

    Success: a solved plan (complementarity residual <= 1e-6) clear of the obstacles, and in
    closed loop a final pose within the tolerances.

    Returns:
        An Outcome with files ``plan`` (the Plan, meta as plan_pushing writes it) and
        ``report`` (the fields of plan_pushing's report.json), and a record of the figures.
    """
    settings = PushBatch(**item.params)
    task = draw_task(item.seed, settings)
    scene = load_model(task)
    plan = plan_push(task, scene)
    plan.meta.update(plan_meta(task, scene.params))
    val = run_validation(plan, task, scene, open_loop=not settings.closed_loop,
                         closed_loop=settings.closed_loop)  # fmt: skip
    rep = report(plan, task, None, val.report)
    st = plan.stats
    solved = plan.success and st.get("max_complementarity_residual", np.inf) <= COMPLEMENTARITY_TOL
    clear, cl = rep["min_clearance_m"], rep["closed_loop"]
    success = succeeded(bool(solved), clear, cl, settings)
    record = {"name": task.name, "face": task.faces[0], "goal": list(task.goal),
              "plan_status": plan.status, "solved": bool(solved),
              "iterations": st.get("iterations"), "min_clearance_m": clear,
              **_errors(rep["sim"], "open_loop"), **_errors(cl, "closed_loop")}  # fmt: skip
    return Outcome(bool(success), record, {"plan": plan, "report": rep}, st.get("solve_time_s"))
