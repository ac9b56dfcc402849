"""The arm's obstacle rows as polytope separation (KKT complementarity), measured against Coal."""

from __future__ import annotations

import time

import coal
import numpy as np

from tasks.arm_pushing.clearance import (
    ClearancePair,
    arm_bodies,
    distances,
    geom_placements,
    objects,
)
from tasks.arm_pushing.model import ArmPushingModel
from tasks.arm_pushing.problem import build_parts
from tasks.arm_pushing.scenarios import Scenario
from tasks.arm_pushing.solve import between_nodes
from toolkit.errors import ProblemError
from toolkit.geometry.polytope import add_polytope_separation, kkt_point, transform_vertices
from toolkit.plan import Plan
from toolkit.solve import Solver

_SIGNS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)


def geom_polytope(shape) -> tuple[np.ndarray, float]:
    """A Coal shape as local vertices (n, 3) [m] and a radius [m] added to the distance.

    A sphere is its centre and radius, a capsule its segment and radius, a box its 8
    corners; any other shape (the links' convex meshes) its local bounding box's corners (a
    conservative polytope).
    """
    if isinstance(shape, coal.Sphere):
        return np.zeros((1, 3)), float(shape.radius)
    if isinstance(shape, coal.Capsule):
        h = float(shape.halfLength)
        return np.array([[0.0, 0.0, -h], [0.0, 0.0, h]]), float(shape.radius)
    if isinstance(shape, coal.Box):
        return _SIGNS * np.asarray(shape.halfSide, dtype=float), 0.0
    shape.computeLocalAABB()
    lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    return (lo + hi) / 2 + _SIGNS * (hi - lo) / 2, 0.0


def add_polytope_rows(prob, model: ArmPushingModel, pairs, q_guess, margin: float) -> dict:
    """KKT separation ``dist >= radius + margin`` of each arm geom-obstacle pair at every node.

    Vertices are taken relative to the obstacle's centre (distances do not change; the
    simplex multipliers stay of the obstacles' size). Only pairs against obstacles: the
    table and slider pairs have no polytope form here.

    Returns:
        The guesses of the KKT variables at the guess path's nodes 1..N (kkt_point).

    Raises:
        ProblemError: on a pair that is not against an obstacle.
    """
    ph = prob.phases[0]
    place = geom_placements(model, prob.blocks["q"].sym)
    bodies = {b.name: b for b in arm_bodies(model)}
    objs = objects(model)
    poses = {n: [b.pose_numeric(q) for q in q_guess[1:]] for n, b in bodies.items()
             if n in {p.body for p in pairs}}  # fmt: skip
    guess = {}
    for pr in pairs:
        if pr.other not in model.obstacle_names():
            raise ProblemError(f"{pr.body}|{pr.other}: polytope rows only against obstacles")
        ob = objs[pr.other]
        local, radius = geom_polytope(bodies[pr.body].shape)
        p, R = place(pr.body)
        V1 = transform_vertices(local, p - ob.position, R)
        V2 = (_SIGNS * np.asarray(ob.shape.halfSide, dtype=float)) @ ob.rotation.T
        name = f"{pr.body}_{pr.other}"
        kkt = add_polytope_separation(ph, V1, V2, d_min=radius + margin, name=name)
        pts = [kkt_point(local @ Rk.T + Pk - ob.position, V2, kkt.scale)
               for Pk, Rk in poses[pr.body]]  # fmt: skip
        for k in ("a", "nu", "lam", "dsq"):
            guess[f"{ph.name}_{name}_{k}"] = np.array([pt[k] for pt in pts])
    return guess


def plan_polytope(sc: Scenario, model: ArmPushingModel, pairs: list[ClearancePair]) -> Plan:
    """Solve a push with polytope rows for ``pairs`` instead of Coal's linearised rows.

    One solve from the straight-line IK guess (no torque rows, as the signed-distance
    plan's first solve); ``plan.stats`` gain ``total_time_s`` and ``total_cpu_s`` (build
    and solve), ``node_clearance_m`` and ``between_nodes_m`` (Coal, the pairs' true
    geometry).
    """
    t0, c0 = time.perf_counter(), time.process_time()
    task, _ = build_parts(sc, model, pairs=[], torque_rows=False)
    task.guess.update(add_polytope_rows(task.problem, model, pairs, task.guess["q"], sc.margin))
    solver = Solver(task.problem, task.solve_options)
    out = solver.solve(guess=task.guess)
    out.stats.update(total_time_s=time.perf_counter() - t0, total_cpu_s=time.process_time() - c0,
                     build_time_s=solver.build_time_s)  # fmt: skip
    if out.w is not None:
        dist = distances(model, out.x("q"), out.x("x"), pairs)
        out.stats["node_clearance_m"] = float(min(d[1:].min() for d in dist.values()))
        out.stats["between_nodes_m"] = between_nodes(out, model, pairs)
    return out
