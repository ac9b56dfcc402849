"""The arm-belt plan in two stages: the belt's hand paths, then both arms' joint paths on them."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from tasks.arm_belt import clearance as cl
from tasks.arm_belt.ik import GraspIK
from tasks.arm_belt.model import ArmBeltModel
from tasks.arm_belt.problem import PHASE, TILT_MAX, build_tracking, solve_options
from tasks.arm_belt.reference import Reference, reference
from tasks.arm_belt.scenarios import Scenario
from tasks.belt_drive import RoutingStage, keypoint_belt
from tasks.belt_drive import plan as plan_routing
from toolkit.errors import InfeasibleError, ProblemError, SolverError
from toolkit.plan import Plan
from toolkit.task import TaskProblem

#: Rounds of re-linearising the clearance rows at the last solution.
MAX_ROUNDS = 4
#: A round's plan is accepted when every Coal clearance is within this of its margin [m].
CLEARANCE_TOL = 5e-4


def check(scenario: Scenario, model: ArmBeltModel) -> None:
    """Refuse a model that was not loaded for the scenario."""
    if not isinstance(model, ArmBeltModel) or model.scenario != scenario:
        raise ProblemError("arm_belt: the model was not loaded for this scenario (load_model)")


#: Hand radii [m] the routing is tried with, in turn: the fingers with room to spare (the
#: closed fingers' widest part, 11 mm, and 5 mm of the belt planner's hand margin), then
#: the pads' half width (layouts where the wider hands leave the belt no way round), then
#: the belt planner's own mocap hands (8 mm: the pads keep 4.25 mm of its margin; the
#: tracking's Coal rows keep the fingers 2 mm clear in any case).
HAND_RADII = (0.011, 0.00875, 0.008)
#: The routing's coarse grid step [s] (the belt planner's default, the first of its schedule).
ROUTING_DT = RoutingStage().dt


def route(scenario: Scenario, model: ArmBeltModel) -> tuple[Plan, float]:
    """Stage 1: the belt routing with the first hand radius of HAND_RADII that solves.

    Returns:
        The routing plan (the last one tried if none solved) and its hand radius [m].

    Raises:
        InfeasibleError: The layout is out of the belt's reach with the narrowest hands.
    """
    for i, radius in enumerate(HAND_RADII):
        # the wider hands on the coarse grid only: where they do not route there, the
        # narrower ones get the belt planner's whole grid schedule
        last = i == len(HAND_RADII) - 1
        grid = {} if last else {"dt_schedule": (ROUTING_DT,)}
        try:
            routing = plan_routing(scenario.belt, replace(model.belt, hand_radius=radius), **grid)
        except InfeasibleError:  # e.g. the wider hands' strand needs more belt than there is
            if last:
                raise
            continue
        if routing.success:
            break
    return routing, radius


def check_reach(model: ArmBeltModel) -> None:
    """Refuse a layout the arms cannot reach, before any solve.

    Each arm must reach its grasp vertex at rest and the point beside pulley 2 on its side
    where its hand releases (the belt planner's hand spread off the line of centres, at the
    flange's mid-height), with the gripper down.

    Raises:
        InfeasibleError: Naming the arm, the point and its distance from the arm's base.
    """
    belt = model.belt
    kb = keypoint_belt(belt)
    p2 = belt.pulleys[1]
    c2 = p2.center - belt.pulleys[0].center
    ew = np.array([-c2[1], c2[0]]) / np.linalg.norm(c2)
    spread = p2.flange_radius + belt.hand_radius + 0.011
    for arm in model.arms:
        side = 1.0 if arm.hand == 0 else -1.0
        release = np.r_[p2.center + side * spread * ew, belt.table_z + p2.flange_mid]
        start = belt.rest_vertices[kb.grasp_vertices[arm.hand]]
        ik = GraspIK(arm, ew)
        for what, point in (("its grasp vertex", start), ("pulley 2", release)):
            if ik.solve(point) is None:
                dist = float(np.linalg.norm(point[:2] - arm.base[:2]))
                raise InfeasibleError(
                    f"{what} at {np.round(point, 3).tolist()} is beyond the {arm.name} arm's "
                    f"reach ({dist:.3f} m from its base at {np.round(arm.base[:2], 3).tolist()})"
                )


#: Turns [rad] of the hand's long axis off the line of centres tried for the grasp, in order.
START_TURNS = np.radians([0.0, 20.0, -20.0, 40.0, -40.0, 60.0, -60.0, 90.0])


def _start_candidates(model: ArmBeltModel, i: int, ik: GraspIK, point) -> list:
    """(turn, q, obstacle clearance [m]) of each turn of START_TURNS the arm can take."""
    pairs = [p for p in cl.all_pairs(model) if p.arm == i and not p.arm_arm]
    out = []
    for turn in START_TURNS:
        q = ik.solve(point, turn=turn)
        if q is not None:
            out.append((abs(turn), q, float(cl.minimum(model, [q[None], q[None]], pairs)[0])))
    if not out:
        dist = float(np.linalg.norm(point[:2] - model.arms[i].base[:2]))
        raise InfeasibleError(
            f"the {model.arms[i].name} arm cannot reach its grasp vertex at "
            f"{np.round(point, 3).tolist()} ({dist:.3f} m from its base)"
        )
    return out


def start_poses(model: ArmBeltModel, iks: list[GraspIK], points) -> list[np.ndarray]:
    """Both arms' joint angles at the grasp.

    The pair of hand turns (START_TURNS, smallest first) whose fingers clear the pulleys and
    the table by the obstacle margin and the arms each other by the arm margin (1 mm more
    each); else the pair with the largest shortfall-free clearance.
    """
    sc = model.scenario
    cands = [_start_candidates(model, i, iks[i], points[i]) for i in range(2)]
    arm_pairs = [p for p in cl.all_pairs(model) if p.arm_arm]
    best, best_score = None, -np.inf
    for tl, ql, dl in cands[0]:
        for tr, qr, dr in cands[1]:
            da = float(cl.minimum(model, [ql[None], qr[None]], arm_pairs)[0])
            score = min(dl - sc.obstacle_margin, dr - sc.obstacle_margin, da - sc.arm_margin)
            if score >= 1e-3:
                score = 1.0 - (tl + tr)  # all clear: the smallest turns
            if score > best_score:
                best, best_score = [ql, qr], score
    return best


def ik_guess(model: ArmBeltModel, ref: Reference) -> list[np.ndarray]:
    """Both arms' joint angles (N+1, 7) along the grasp paths (InfeasibleError if unreachable)."""
    iks = [GraspIK(arm, ref.ew) for arm in model.arms]
    starts = start_poses(model, iks, [ref.grasp[0, arm.hand] for arm in model.arms])
    return [ik.path(ref.grasp[:, arm.hand], q0)
            for ik, arm, q0 in zip(iks, model.arms, starts, strict=True)]  # fmt: skip


def _signals(model: ArmBeltModel, ref: Reference, Qs, pairs, rows) -> dict:
    sig = {}
    for arm, Q in zip(model.arms, Qs, strict=True):
        n, h = arm.name, arm.hand
        sig |= {f"grasp_{n}": ref.grasp[:, h], f"pull_{n}": ref.pull[:, h], f"posture_{n}": Q}
    lin = cl.signals(rows, len(ref.times))
    return sig | {f"clr_{j}": lin[j] for j in range(len(pairs))}


def _guess(model: ArmBeltModel, ref: Reference, Qs) -> dict:
    h = np.diff(ref.times)
    out = {}
    for arm, Q in zip(model.arms, Qs, strict=True):
        V = np.vstack([np.zeros((1, 7)), np.diff(Q, axis=0) / h[:, None]])
        out |= {f"q_{arm.name}": Q, f"v_{arm.name}": V,
                f"a_{arm.name}": np.diff(V, axis=0) / h[:, None]}  # fmt: skip
    return out


def tracking_problem(model: ArmBeltModel, ref: Reference, Qs, pairs=None,
                     tilt: float = 0.0) -> tuple:  # fmt: skip
    """The tracking TaskProblem linearised at joint paths Qs, and its clearance pairs."""
    everything = cl.all_pairs(model)
    rows_all = cl.measure(model, Qs, everything)
    if pairs is None:
        pairs = cl.screened(rows_all, everything)
    rows = [rows_all[everything.index(p)] for p in pairs]
    prob = build_tracking(model, ref, [Q[0] for Q in Qs], pairs, tilt)
    tp = TaskProblem(prob, _guess(model, ref, Qs), _signals(model, ref, Qs, pairs, rows),
                     solve_options(expand=tilt > 0.0))  # fmt: skip
    return tp, pairs


def joint_paths(plan: Plan, model: ArmBeltModel) -> list[np.ndarray]:
    """The planned joint angles (N+1, 7) of the left and the right arm."""
    return [plan.x(f"q_{arm.name}") for arm in model.arms]


def clearances(model: ArmBeltModel, Qs) -> dict[str, float]:
    """Smallest Coal clearance [m] on joint paths Qs: ``obstacles`` and ``arm_arm``."""
    pairs = cl.all_pairs(model)
    low = {}
    for key, arm_arm in (("obstacles", False), ("arm_arm", True)):
        low[key] = float(cl.minimum(model, Qs, [p for p in pairs if p.arm_arm == arm_arm]).min())
    return low


def _shortfall(model: ArmBeltModel, low: dict[str, float]) -> float:
    """How far [m] the clearances fall short of their margins (<= 0: kept within tolerance)."""
    sc = model.scenario
    return (
        max(sc.obstacle_margin - low["obstacles"], sc.arm_margin - low["arm_arm"]) - CLEARANCE_TOL
    )


def clearance_kept(model: ArmBeltModel, low: dict[str, float]) -> bool:
    """Whether :func:`clearances` meets the scenario's margins (within CLEARANCE_TOL)."""
    sc = model.scenario
    return (low["obstacles"] >= sc.obstacle_margin - CLEARANCE_TOL
            and low["arm_arm"] >= sc.arm_margin - CLEARANCE_TOL)  # fmt: skip


def _rounds(model: ArmBeltModel, ref: Reference, Qs, tilt: float, log: list) -> tuple:
    """Solve and re-linearise (MAX_ROUNDS at most); (plan, its joint paths, its shortfall)."""
    pairs, result, last_gap, gap = None, None, np.inf, np.inf
    for _ in range(MAX_ROUNDS):
        tp, pairs = tracking_problem(model, ref, Qs, pairs, tilt)
        result = tp.solve()
        Qs_new = joint_paths(result, model)
        low = clearances(model, Qs_new)
        log.append({"status": result.status, "iterations": result.stats.get("iterations"),
                    "pairs": len(pairs), "tilt_deg": float(np.degrees(tilt)),
                    "min_clearance_m": min(low.values())} | {
                    f"min_{k}_m": v for k, v in low.items()})  # fmt: skip
        if not result.success:
            break
        Qs, gap = Qs_new, _shortfall(model, low)
        if gap <= 0.0 or gap > last_gap - CLEARANCE_TOL:  # kept, or no longer improving
            break
        last_gap = gap
        pairs = None  # re-screen at the new solution
    return result, Qs, gap


def track(model: ArmBeltModel, ref: Reference) -> Plan:
    """Solve the tracking problem, re-linearising the clearances until Coal agrees.

    With the grippers vertical first; if that leaves a clearance short of its margin, again
    from there with the grippers free to tilt by TILT_MAX (kept if it falls shorter less).
    """
    t0, log = time.process_time(), []
    result, Qs, gap = _rounds(model, ref, ik_guess(model, ref), 0.0, log)
    if result.success and gap > 0.0:
        tilted, _, tgap = _rounds(model, ref, Qs, TILT_MAX, log)
        if tilted.success and tgap < gap:
            result = tilted
    result.stats["rounds"] = log
    result.stats["tracking_cpu_s"] = time.process_time() - t0
    return result


def plan(scenario: Scenario, model: ArmBeltModel) -> Plan:
    """The two-stage plan: the belt routing (hand paths), then both arms' joint paths on them.

    Stage 1 is :func:`tasks.plan` on the belt model whose hands are the fingertips'
    size; stage 2 tracks its hand paths in joint space (:func:`track`). The returned plan is
    the joint plan (phase "carry", states ``q_<arm>``, ``v_<arm>``), ``meta["routing"]``
    holding the routing's status and figures and ``meta["reference"]`` the grasp paths; if the
    routing fails, the routing plan itself (``meta["stage"] == "routing"``).

    Raises:
        ProblemError: The model was not loaded for the scenario.
        InfeasibleError: The belt or the arms cannot reach the layout (before stage 2 solves).
    """
    check(scenario, model)
    check_reach(model)
    t0 = time.process_time()
    routing, hand = route(scenario, model)
    route_cpu = time.process_time() - t0
    info = {"status": routing.status, "solve_time_s": routing.stats.get("solve_time_s"),
            "iterations": routing.stats.get("iterations"), "cpu_s": route_cpu,
            "max_complementarity_residual": routing.stats.get("max_complementarity_residual"),
            "grasp_vertices": routing.meta.get("grasp_vertices"),
            "hand_radius_m": hand}  # fmt: skip
    if not routing.success:
        routing.meta.update(stage="routing", routing=info, task="arm_belt")
        return routing
    # the keypoint belt (its grasp offset) depends on the hand radius the routing used
    ref = reference(routing, replace(model.belt, hand_radius=hand), scenario.dt)
    result = track(model, ref)
    result.meta.update(
        task="arm_belt", stage="tracking", scenario=scenario.name, routing=info,
        formulation="two-stage: belt hand paths, then joint-space tracking",
        reference={"times": ref.times.tolist(), "grasp": ref.grasp.tolist(),
                   "pull": ref.pull.tolist(), "grasp_vertices": list(ref.grasp_vertices),
                   "plan_times": ref.plan_times.tolist(), "plan_hands": ref.plan_hands.tolist(),
                   "ew": ref.ew.tolist()},
    )  # fmt: skip
    result.stats["plan_cpu_s"] = time.process_time() - t0
    return result


def plan_reference(plan: Plan) -> Reference:
    """The grasp paths a joint plan tracks (from its metadata)."""
    r = plan.meta.get("reference")
    if r is None or PHASE not in plan.phases:
        raise ProblemError("not an arm_belt joint plan (no reference in its metadata)")
    a = {k: np.asarray(v, dtype=float) for k, v in r.items() if k != "grasp_vertices"}
    return Reference(a["times"], a["grasp"], a["pull"], tuple(r["grasp_vertices"]),
                     a["plan_times"], a["plan_hands"], a["ew"])  # fmt: skip


def build(scenario: Scenario, model: ArmBeltModel) -> TaskProblem:
    """The task contract's builder: the joint-space tracking problem of the routed hand paths.

    Solves the belt routing (stage 1, :func:`tasks.plan`) for its hand paths,
    makes the IK guess along them and returns stage 2 linearised there (one round of
    :func:`track`; :func:`plan` re-linearises until the Coal clearances agree).

    Raises:
        ProblemError: The model was not loaded for the scenario.
        InfeasibleError: The belt or the arms cannot reach the layout.
        SolverError: The routing did not solve (there are no hand paths to track).
    """
    check(scenario, model)
    check_reach(model)
    routing, hand = route(scenario, model)
    if not routing.success:
        raise SolverError(f"arm_belt: the belt routing did not solve ({routing.status})")
    # the keypoint belt (its grasp offset) depends on the hand radius the routing used
    ref = reference(routing, replace(model.belt, hand_radius=hand), scenario.dt)
    return tracking_problem(model, ref, ik_guess(model, ref))[0]
