"""Belt-drive plan: the routing on the coarse grid first, then the seat from the release."""

from __future__ import annotations

from collections.abc import Callable

from tasks.belt_drive.keypoints import keypoint_belt
from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.problem import RoutingStage, build_stage
from tasks.belt_drive.scenarios import Scenario
from tasks.belt_drive.seat import solve_seat
from tasks.belt_drive.tuning import DT_SCHEDULE, MAX_ITER, SEAT_MAX_ITER, TOL
from toolkit.plan import Plan


def _route(scenario: Scenario, model: BeltModel, max_iter: int, guess: str, dts,
           progress: Callable[[dict], None] | None = None) -> Plan:  # fmt: skip
    """The routing solved on the grids ``dts`` [s] in turn, until one solves to TOL.

    The plan's statistics add up the attempts' times and iterations; ``stats["attempts"]``
    lists each grid step with its status, iterations and times, ``stats["dt_s"]`` the step
    of the returned plan.
    """
    attempts, result = [], None
    for dt in dts:
        stage = RoutingStage(dt=dt, max_iter=max_iter, guess=guess)
        tp = build_stage(scenario, model, stage)
        result = (tp if progress is None else tp.with_progress(progress)).solve()
        st = result.stats
        attempts.append({"dt_s": dt, "status": result.status} | {
            k: st.get(k) for k in ("iterations", "solve_time_s", "build_time_s")})  # fmt: skip
        if result.success and st["max_complementarity_residual"] <= TOL:
            break
    for key in ("iterations", "solve_time_s", "build_time_s"):
        result.stats[key] = sum(a[key] or 0 for a in attempts)
    result.stats.update(attempts=attempts, dt_s=attempts[-1]["dt_s"])
    return result


def plan(
    scenario: Scenario,
    model: BeltModel,
    *,
    max_iter: int = MAX_ITER,
    guess: str = "geometry",
    seat: bool = False,
    dt_schedule: tuple[float, ...] = DT_SCHEDULE,
    progress: Callable[[dict], None] | None = None,
) -> Plan:
    """Build and solve the routing (homotopy from the initial guess); metadata for replay.

    The routing is solved on the coarse grid first and on the finer ones of DT_SCHEDULE only
    if that does not solve (:func:`_route`).

    The keywords are the settings a user picks per run (the runner's flags); the defaults
    are the recommended ones.

    Args:
        scenario: The scenario.
        model: ``load_model(scenario)``.
        max_iter: Ipopt iterations per homotopy step (phase "seat": SEAT_MAX_ITER at most).
        guess: How the initial guess is made (``"geometry"`` or ``"mujoco_trace"``).
        seat: Then solve phase "seat" from the release (:func:`tasks.belt_drive.seat.
            solve_seat`: the hands let go, the tensioner seats the belt) and join the two: the
            plan ends with the belt seated, its pulley contacts carrying the load.
        dt_schedule: Grid steps [s] tried in turn until the routing solves.
        progress: called with one dict per homotopy step of the routing (delta, status,
            iterations, residual, time_s), e.g. :func:`toolkit.cli.homotopy_printer`.

    Returns:
        The plan, ``meta`` holding the layout, keypoint model, keypoint and grasp vertices.

    Raises:
        InfeasibleError: The layout is out of the belt's reach (before any solve).
    """
    result = _route(scenario, model, max_iter, guess, dt_schedule, progress)
    belt = keypoint_belt(model)
    if seat and result.success:
        result = solve_seat(model, result, max_iter=min(max_iter, SEAT_MAX_ITER))
    result.meta.update(
        task="belt_drive",
        guess=guess,
        layout=scenario.to_dict(),
        keypoint_params=model.keypoints.to_dict(),
        keypoint_vertices=belt.vertices,
        grasp_vertices=list(belt.grasp_vertices),
    )
    return result
