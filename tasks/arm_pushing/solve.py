"""Planning an arm push: solve, re-linearise the Coal clearances at the plan, re-solve warm."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from tasks.arm_pushing.clearance import EXACT_BELOW, MARGIN, all_pairs, distances, linearise
from tasks.arm_pushing.model import ArmPushingModel
from tasks.arm_pushing.problem import build_parts, planned_torques, push_task
from tasks.arm_pushing.scenarios import Scenario
from tasks.pushing import pusher_reference
from toolkit.plan import Plan
from toolkit.solve import Solver

MAX_ROUNDS = 6
"""Solves at most (the first from the guess's linearisation, then warm re-solves)."""
TORQUE_SCREEN = 0.9
"""Planned |torque| / limit above which the torque rows are added and the plan re-solved."""
TOLERANCE = 1e-4
MAX_REPAIRS = 2
"""Re-solves with a grown margin when the arm cuts a corner between nodes."""
REPAIR_EXTRA = 0.002
"""Added to the depth found between nodes when growing the margin [m]."""
"""Shortfall of a Coal distance at a node below the margin still accepted [m]."""


def node_clearance(model: ArmPushingModel, plan_: Plan, pairs) -> float:
    """Smallest Coal distance [m] of the constrained pairs at the nodes (bound > EXACT_BELOW)."""
    if not pairs:
        return float("inf")
    dist = distances(model, plan_.x("q"), plan_.x("x"), pairs, cutoff=EXACT_BELOW)
    return float(min(d[1:].min() for d in dist.values()))


def trajectories(plan_: Plan) -> dict:
    """A plan's named trajectories as a guess dict (for a problem of another structure)."""
    out = {}
    for name, kind in plan_.kinds.items():
        get = {"state": plan_.x, "control": plan_.u, "algebraic": plan_.y}.get(kind)
        if get is not None and not name.startswith("_"):
            out[name] = get(name)
    return out


def between_nodes(plan_: Plan, model: ArmPushingModel, pairs) -> float:
    """Smallest Coal distance [m] of the constrained pairs 10x finer than the grid."""
    t, q, x = plan_.t(), plan_.x("q"), plan_.x("x")
    ts = np.linspace(t[0], t[-1], 10 * (len(t) - 1) + 1)
    Q = np.column_stack([np.interp(ts, t, q[:, j]) for j in range(q.shape[1])])
    X = np.column_stack([np.interp(ts, t, x[:, j]) for j in range(3)])
    return float(min(d.min() for d in distances(model, Q, X, pairs, EXACT_BELOW).values()))


def _inactive(sig: np.ndarray) -> np.ndarray:
    """Signals of inactive clearance rows (n = 0, offset 1) of the same shape."""
    out = np.zeros_like(sig)
    out[:, 6] = 1.0
    return out


def torque_ratio(plan_: Plan, sc: Scenario, model: ArmPushingModel) -> float:
    """Largest planned |torque| / limit over the joints and intervals (inf for no plan)."""
    if plan_.w is None or "a" not in plan_.kinds:
        return float("inf")
    return float(np.max(np.abs(planned_torques(plan_, sc, model)) / model.effort))


def _new_pairs(sc: Scenario, model: ArmPushingModel, plan_: Plan, pairs) -> list:
    """Pairs without rows that come within the margin (plus 5 mm) at a node of the plan."""
    if not sc.link_clearance:
        return []
    rest = [p for p in all_pairs(model) if p not in pairs]
    dist = distances(model, plan_.x("q"), plan_.x("x"), rest, cutoff=sc.margin + 0.005)
    return [p for p, d in dist.items() if d[1:].min() < sc.margin + 0.005]


def _repair(sc: Scenario, model: ArmPushingModel, solver: Solver, out: Plan, pairs, done: list):
    """Re-solve with the margin grown by the depth of a corner cut between nodes.

    At most :data:`MAX_REPAIRS` times; the final plan's status tells whether it holds.

    Returns:
        The last plan and the margin it was solved with [m].
    """
    margin = sc.margin
    for _ in range(MAX_REPAIRS):
        gap = between_nodes(out, model, pairs) if out.success and pairs else np.inf
        if gap >= 0:
            break
        margin += -gap + REPAIR_EXTRA
        sig = linearise(model, pairs, out.x("q"), out.x("x"), sc.screen_distance)
        for _ in range(3):
            out = solver.solve(guess=out, signals=sig, constants={MARGIN: margin})
            done.append(out)
            if not out.success or node_clearance(model, out, pairs) >= margin - TOLERANCE:
                break
            sig = linearise(model, pairs, out.x("q"), out.x("x"), sc.screen_distance)
    out.stats["margin_m"] = margin
    if out.success and pairs:
        if node_clearance(model, out, pairs) < margin - TOLERANCE:
            out.status = "clearance_not_met"
        elif between_nodes(out, model, pairs) < 0:
            out.status = "unsafe_between_nodes"
    return out, margin


def slider_clearance(plan_: Plan, sc: Scenario, model: ArmPushingModel) -> float | None:
    """Smallest slider-obstacle Coal distance [m] 10x finer than the grid (None: no obstacle)."""
    from tasks.pushing import clearance

    push = push_task(sc)
    return clearance(pusher_reference(plan_, push, model.params), push, model.params)


def _repair_slider(sc: Scenario, model: ArmPushingModel, out: Plan, pairs, done: list,
                   torque_rows: bool) -> Plan:  # fmt: skip
    """Re-solve with the slider's margin grown by the depth of its corner cut between nodes.

    As :func:`_repair` for the slider's obstacle rows (a margin of the slider-level problem:
    rebuilt, warm from the plan), at most :data:`MAX_REPAIRS` times; a plan whose slider
    still cuts a corner gets the status "unsafe_between_nodes".
    """
    margin = out.stats.get("margin_m", sc.margin)
    for _ in range(MAX_REPAIRS):
        gap = slider_clearance(out, sc, model) if out.success else None
        if gap is None or gap >= 0:
            return out
        sc = replace(sc, slider_margin=sc.slider_margin - gap + REPAIR_EXTRA)
        task, _ = build_parts(sc, model, pairs, guess=trajectories(out), torque_rows=torque_rows)
        sig = (linearise(model, pairs, out.x("q"), out.x("x"), sc.screen_distance)
               if pairs else None)  # fmt: skip
        out = Solver(task.problem, task.solve_options).solve(
            guess=task.guess, signals=sig, constants={MARGIN: margin} if pairs else None
        )
        out.stats.update(margin_m=margin, slider_margin_m=sc.slider_margin)
        done.append(out)
        if out.success and pairs and node_clearance(model, out, pairs) < margin - TOLERANCE:
            out.status = "clearance_not_met"
    gap = slider_clearance(out, sc, model) if out.success else None
    if gap is not None and gap < 0:
        out.status = "unsafe_between_nodes"
    return out


def plan(scenario: Scenario, model: ArmPushingModel, *, pairs: list | None = None) -> Plan:
    """Build and solve a push (the recommended way; runners and benchmarks use it).

    The torque-limit rows (casadi RNEA of the arm plus J^T f) triple the build and solve
    times and are inactive on slow pushes, so the first solve leaves them out; a plan whose
    torques reach :data:`TORQUE_SCREEN` of a limit is re-solved with them. The clearance
    rows are Coal's signed distance linearised at a path (see
    :func:`tasks.arm_pushing.clearance.add_clearance_rows`): inactive in the first solve
    (the straight-line guess crosses the obstacles); after each solve they are linearised
    at the plan and the problem re-solved from it (the same NLP, new signals: no rebuild),
    until Coal's distances at the nodes are within :data:`TOLERANCE` of the margin; then
    corner cuts between nodes are repaired (:func:`_repair`). ``plan.stats`` gain ``rounds``,
    ``node_clearance_m`` (Coal at the nodes, constrained pairs), ``total_time_s`` (build and
    all solves, wall) and ``total_cpu_s`` (its CPU time: on a loaded machine the fairer
    figure), and sum ``solve_time_s`` and ``iterations`` over the rounds; a plan that
    still violates the margin at a node after :data:`MAX_ROUNDS` solves gets the status
    "clearance_not_met" (not solved).

    Args:
        scenario: the push.
        model: its model.
        pairs: clearance pairs (None: those within ``screen_distance`` on the guess).
    """
    if scenario.sequence is not None:
        from tasks.arm_pushing.sequence import plan_sequence

        return plan_sequence(scenario, model)
    t0, c0 = time.perf_counter(), time.process_time()
    torque_rows = False
    task, pairs = build_parts(scenario, model, pairs, torque_rows=torque_rows)
    solver = Solver(task.problem, task.solve_options)
    free = None if task.signals is None else {k: _inactive(v) for k, v in task.signals.items()}
    out = solver.solve(guess=task.guess, signals=free)
    done, builds = [out], solver.build_time_s
    clear = node_clearance(model, out, pairs)
    while out.success and len(done) < MAX_ROUNDS:
        new = _new_pairs(scenario, model, out, pairs)
        ratio = torque_ratio(out, scenario, model)
        if new or (ratio > TORQUE_SCREEN and not torque_rows):
            # a pair left out came close, or the torques near their limits: rebuild with rows
            torque_rows = torque_rows or ratio > TORQUE_SCREEN
            pairs = sorted({*pairs, *new}, key=lambda p: (p.body, p.other))
            task, pairs = build_parts(scenario, model, pairs, guess=trajectories(out),
                                      torque_rows=torque_rows)  # fmt: skip
            solver = Solver(task.problem, task.solve_options)
            builds += solver.build_time_s
            sig, guess = linearise(model, pairs, out.x("q"), out.x("x"),
                                   scenario.screen_distance), task.guess  # fmt: skip
        elif clear < scenario.margin - TOLERANCE:
            sig, guess = linearise(model, pairs, out.x("q"), out.x("x"),
                                   scenario.screen_distance), out  # fmt: skip
        else:
            break
        out = solver.solve(guess=guess, signals=sig)
        done.append(out)
        clear = node_clearance(model, out, pairs)
    if out.success and clear < scenario.margin - TOLERANCE:
        out.status = "clearance_not_met"
    out, margin = _repair(scenario, model, solver, out, pairs, done)
    out = _repair_slider(scenario, model, out, pairs, done, torque_rows)
    if out.success and pairs:
        clear = node_clearance(model, out, pairs)
    for key in ("solve_time_s", "iterations"):
        out.stats[key] = float(sum(p.stats.get(key, 0) for p in done))
    out.stats["build_time_s"] = builds
    out.stats["clearance_pairs"] = [f"{p.body}|{p.other}" for p in pairs]
    out.stats["rounds"] = len(done)
    out.stats["torque_rows"] = torque_rows
    out.stats["max_planned_torque_ratio"] = torque_ratio(out, scenario, model)
    out.stats["node_clearance_m"] = clear if np.isfinite(clear) else None
    out.stats["total_time_s"] = time.perf_counter() - t0
    out.stats["total_cpu_s"] = time.process_time() - c0
    return out
