"""Phase "seat", solved after the routing: the hands let go and the tensioner seats the belt."""

from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np

from tasks.belt_drive.geometry import belt_pulley_gap
from tasks.belt_drive.guess import _assemble as assemble
from tasks.belt_drive.keypoints import KeypointBelt, keypoint_belt, keypoint_path
from tasks.belt_drive.model import BeltModel
from tasks.belt_drive.path_guess import Frame, seat_radii, seated_keypoints
from tasks.belt_drive.problem import SEAT, SEAT_DURATION, solve_options
from tasks.belt_drive.problem import _declare as declare
from tasks.belt_drive.problem import _goal as goal
from tasks.belt_drive.problem import _phase as add_phase
from tasks.belt_drive.problem import _signals as signals
from toolkit.complementarity import Homotopy
from toolkit.errors import ProblemError
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.task import TaskProblem

#: Grid step of phase "seat" [s] (the belt only settles: a coarse grid is enough). 0.2 s (5
#: intervals) instead of 0.1: the runner test's three layouts seat in 1.5-2.1 s instead of
#: 2.4-4.0 s (433-627 iterations), solved, 3.0 / 3.0 N on both pulleys as before.
SEAT_DT = 0.2
#: First and last δ of phase "seat"'s homotopy, and its factor. From δ = 1: at the routing's
#: 1e-2 Ipopt stalls in a bent, slack polygon (infeasible). Below ~2e-3 it reported local
#: infeasibility on two of three routings (keypoint and midpoint contacts side by side on a
#: pulley share its force in any proportion: degenerate pairs); products there were 3-5e-6.
#: Factor 0.5, not 0.3: with 0.3 the nominal seat went infeasible at δ = 8.1e-3 and never
#: got below 9.4e-3 (residual 1.1e-5); with 0.5 it solves to 2e-3 (2.7e-6, 399 iterations),
#: as do the r1 != 2 r2 (3.1e-6) and off-axis (4.0e-6) layouts. Down to 5e-4 the nominal and
#: off-axis seats reach 6.7e-7 and 5.1e-7, the r1 != 2 r2 one is infeasible below 1.8e-3.
SEAT_DELTAS, SEAT_FACTOR = (1.0, 2e-3), 0.5
#: Complementarity residual of an accepted phase "seat" (the routing's is TOL).
SEAT_TOL = 1e-5
#: States that phase "seat" continues from the routing's last node.
CONTINUED = ("p", "hand_a", "hand_b", "vel_a", "vel_b", "slide")
#: Statistics that add up over the two solves, and those whose worst value counts.
SUMMED = ("solve_time_s", "build_time_s", "iterations", "homotopy_steps", "eval_time_s")
WORST = (
    "max_complementarity_residual",
    "max_complementarity_product",
    "max_dynamics_defect",
    "max_constraint_violation",
)


def polygon_extension(
    model: BeltModel, belt: KeypointBelt, radii: tuple[float, float] | None = None
) -> float:
    """Tensioner extension [m] at which the seated keypoint polygon is as long as the belt.

    The keypoints lie on a path round both pulleys (:func:`seated_keypoints`, on circles of
    ``radii``) at their shares of the belt; the polygon of their chords is shorter than the
    path, so it is taut a little farther out.
    """
    travel, length = model.scenario.tensioner_travel, float(belt.segment_length.sum())

    def perimeter(ext: float) -> float:
        k = seated_keypoints(model, belt, ext, radii)
        return float(np.linalg.norm(np.roll(k, -1, axis=0) - k, axis=1).sum())

    lo, hi = 0.0, travel
    if perimeter(hi) <= length:
        return hi
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if perimeter(mid) < length else (lo, mid)
    return 0.5 * (lo + hi)


def seat_guess(prob: Problem, model: BeltModel, belt: KeypointBelt, start: np.ndarray) -> dict:
    """Guess of phase "seat": the released keypoints blend into the taut seated polygon.

    Args:
        prob: The problem of phase "seat" alone.
        model: The belt model.
        belt: The keypoint belt.
        start: (K, 3) keypoints at the release [m].
    """
    n = prob.phases[0].N
    radii = seat_radii(model, belt)
    ext = polygon_extension(model, belt, radii)
    seated = seated_keypoints(model, belt, ext, radii)
    e = 0.5 * (1 - np.cos(np.pi * np.linspace(0, 1, n + 1)))[:, None, None]
    keys = (1 - e) * start[None] + e * seated[None]
    return assemble(prob, model, belt, keys, ext * e[:, 0, 0])


def build_seat(
    model: BeltModel, routing: Plan, dt: float = SEAT_DT, max_iter: int = 400
) -> tuple[TaskProblem, dict]:
    """Phase "seat" alone, starting from the routing plan's release (its last node).

    The hands let go: their keypoints balance like the others; the tensioner's force reaches
    the scenario's ``tensioner_force`` at the end, pulley 2 sliding out along the line of
    centres until the belt pushes it back as hard (see :func:`tasks.belt_drive.build`).

    Returns:
        The task problem and the initial states (the routing's last node) for its solve.
    """
    if routing.phases[-1:] != ["wrap"]:
        raise ProblemError(f"phase 'seat' follows a routing plan, got phases {routing.phases}")
    belt = keypoint_belt(model)
    prob = Problem(f"belt_drive_{model.scenario.name}_seat")
    var = declare(prob, model, belt)
    add_phase(prob, SEAT, SEAT_DURATION, False, dt, model, var)
    goal(prob, var)
    start = {name: routing.x(name)[-1] for name in CONTINUED}
    keys = keypoint_path(belt, routing)[-1]
    guess = seat_guess(prob, model, belt, keys)
    opts = replace(
        solve_options(max_iter),
        homotopy=Homotopy(
            delta0=SEAT_DELTAS[0], factor=SEAT_FACTOR, delta_min=SEAT_DELTAS[1], tol=SEAT_TOL
        ),
    )
    return TaskProblem(prob, guess, signals(prob, model), opts), start


def join(routing: Plan, seat: Plan) -> Plan:
    """One plan of the phases "over", "wrap" and "seat" from the two solves.

    The seat's first node is the routing's last (its initial state), so the states run on.
    The status is the routing's if it is not "solved", else the seat's; the statistics add up
    (times, iterations) or take the worse (residuals); ``stats["seat"]`` keeps the seat's own.
    """
    arrays = dict(routing.arrays)
    arrays.update({k: v for k, v in seat.arrays.items() if k.startswith(f"{SEAT}/")})
    stats = dict(routing.stats)
    for key in SUMMED:
        stats[key] = (routing.stats.get(key) or 0) + (seat.stats.get(key) or 0)
    for key in WORST:
        vals = [p.stats.get(key) for p in (routing, seat) if p.stats.get(key) is not None]
        stats[key] = max(vals) if vals else None
    stats[SEAT] = {k: v for k, v in seat.stats.items() if k != "homotopy_log"}
    stats["routing"] = {k: routing.stats.get(k) for k in WORST} | {"status": routing.status}
    return Plan(
        problem=routing.problem,
        status=routing.status if not routing.success else seat.status,
        phases=[*routing.phases, SEAT],
        grid=routing.grid | {SEAT: seat.grid[SEAT]},
        durations=routing.durations | {SEAT: seat.durations[SEAT]},
        kinds=routing.kinds | seat.kinds,
        arrays=arrays,
        stats=stats,
        meta=dict(routing.meta),
    )


def solve_seat(model: BeltModel, routing: Plan, max_iter: int = 400) -> Plan:
    """Solve phase "seat" from a routing plan's release and join the two (:func:`join`)."""
    task, start = build_seat(model, routing, max_iter=max_iter)
    seat = task.solve(initial=start)
    return join(routing, seat)


def _normal(p: np.ndarray, model: BeltModel, pulley, center: np.ndarray) -> np.ndarray:
    """Unit normal (3,) of the planner's pulley gap at keypoint p (out of the pulley)."""
    x = ca.SX.sym("x", 3)
    g = belt_pulley_gap(x, model, pulley, center=center)
    n = np.asarray(ca.Function("n", [x], [ca.gradient(g, x)])(p)).ravel()
    return n / np.linalg.norm(n)


def seat_forces(plan: Plan, model: BeltModel) -> dict:
    """Planned contact forces at the end of phase "seat" against the seated belt's balance.

    Pulley 2 stands still on its slide when the belt pushes it back along the line of centres
    as hard as the tensioner pushes it out, F; the table's forces are vertical, so the belt
    as a whole balances when pulley 1 takes the same F the other way. Each strand then carries
    T = F / (2 cos b), b = asin((r1 - r2) / D) the strands' angle to the line of centres.

    Returns:
        ``planned_contact_force_n`` (size of the resultant of the planned pulley forces, per
        pulley, at its keypoints and its segments' midpoints) [N],
        ``planned_push_along_slide_n`` (their components along the line of centres, from
        pulley 1 towards pulley 2: the belt pulls the pulleys together) [N],
        ``expected_contact_force_n`` (F, per pulley) [N],
        ``contact_force_error`` (relative, per pulley), the planned strand tension [N] (mean
        of the segments) and the expected T [N], the planned slide extension [m].
    """
    belt = keypoint_belt(model)
    W, last = belt.force_unit, plan.phases[-1]
    keys = sorted(belt.free + [0, belt.hand_b]) if last == SEAT else belt.free
    kp = keypoint_path(belt, plan)[-1]
    pos, fn = kp[keys], plan.y(f"f_n_{last}", last)[-1].reshape(-1, 2) * W
    if f"{last}/f_c_{last}" in plan.arrays:  # and the segments' midpoint contacts
        pos = np.vstack([pos, 0.5 * (kp + np.roll(kp, -1, axis=0))])
        fn = np.vstack([fn, plan.y(f"f_c_{last}", last)[-1].reshape(-1, 2) * W])
    slide = float(plan.x("slide")[-1, 0])
    fr = Frame(model)
    centers = [model.pulleys[0].center, model.pulleys[1].center + slide * fr.eu]
    res = []
    for q, c in enumerate(centers):
        normals = np.array([_normal(p, model, model.pulleys[q], c) for p in pos])
        # the belt's force on the pulley, in the table plane (the hinge takes the rest)
        res.append(-(fn[:, q, None] * normals).sum(axis=0)[:2])
    F = model.scenario.tensioner_force if last == SEAT else 0.0
    ra, rb = (p.radius + model.vertex_radius for p in model.pulleys)
    beta = math.asin((ra - rb) / (fr.D + slide))
    mag = [float(np.linalg.norm(r)) for r in res]
    tension = plan.y(f"f_el_{last}", last)[-1] * W
    return {
        "planned_contact_force_n": mag,
        "planned_push_along_slide_n": [float(r @ fr.eu) for r in res],
        "expected_contact_force_n": [F, F],
        "contact_force_error": [abs(m / F - 1.0) if F > 0 else None for m in mag],
        "planned_strand_tension_n": float(np.mean(tension)),
        "expected_strand_tension_n": F / (2.0 * math.cos(beta)),
        "planned_final_tension_n": tension.tolist(),
        "planned_slide_extension_m": slide,
    }
