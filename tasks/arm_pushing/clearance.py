"""Clearances of the arm and tool (Coal, on the model's collision geometry): rows and audits."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from tasks.arm_pushing.model import HAND, TIP_SITE, ArmPushingModel
from tasks.pushing import PUSHER_GEOM, SLIDER_GEOM, TABLE_GEOM
from toolkit.geometry.distance import distance_request, query
from toolkit.geometry.shapes import CollisionBody, Obstacle, sphere

SLIDER = "slider"
EXCLUDED = {(PUSHER_GEOM, SLIDER), ("tool_rod", SLIDER), (PUSHER_GEOM, TABLE_GEOM),
            ("tool_rod", TABLE_GEOM)}  # fmt: skip
"""Pairs not given clearance rows: the tip pushes the slider; the rod (thinner than the tip,
held vertical) cannot touch a vertical face the tip does not touch; tip and rod stand above
the table by the tip's planned height less its radius (an equality of the plan). The audit
still measures the tool against the table."""


@dataclass(frozen=True)
class ClearancePair:
    """An arm geom and an object: ``other`` is an obstacle's name, "table" or "slider"."""

    body: str
    other: str


def arm_bodies(model: ArmPushingModel) -> list[CollisionBody]:
    """The moving arm and tool geoms as Coal bodies, the tip sphere included."""
    robot = model.robot

    def tip_pose(q):
        return robot.frame_position(TIP_SITE, q), robot.frame_rotation(HAND, q)

    tip = CollisionBody(PUSHER_GEOM, sphere(model.params.pusher_radius), tip_pose, robot.nq)
    return [*model.bodies, tip]


def objects(model: ArmPushingModel) -> dict[str, Obstacle]:
    """The fixed objects the arm keeps clear of: obstacles (by name) and the table."""
    obs = {n: ob for n, ob in zip(model.obstacle_names(), model.obstacles, strict=True)}
    obs[TABLE_GEOM] = model.table
    return obs


def slider_pose(model: ArmPushingModel, pose) -> tuple[np.ndarray, np.ndarray]:
    """World position and rotation of the slider box at a planar pose (x, y, theta)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.array([pose[0], pose[1], model.slider_z]), R


def all_pairs(model: ArmPushingModel, constrained: bool = True) -> list[ClearancePair]:
    """Every arm geom against every object and the slider.

    Less :data:`EXCLUDED`, or with ``constrained`` False less only the pushing tool on the
    slider (the audit's set).
    """
    names = [b.name for b in arm_bodies(model)]
    skip = EXCLUDED if constrained else {(PUSHER_GEOM, SLIDER), ("tool_rod", SLIDER)}
    return [ClearancePair(b, o) for b in names for o in [*objects(model), SLIDER]
            if (b, o) not in skip]  # fmt: skip


EXACT_BELOW = 0.05
"""Checks of clearance against margins measure with Coal only distances their bounding
spheres cannot put above this [m] (:func:`distances` ``cutoff``)."""


def bounding_sphere(shape) -> tuple[np.ndarray, float]:
    """Centre (in the shape's frame) [m] and radius [m] of a Coal shape's bounding sphere."""
    shape.computeLocalAABB()
    return np.asarray(shape.aabb_center, dtype=float), float(shape.aabb_radius)


def geom_poses(model: ArmPushingModel, names, q_path) -> dict:
    """World poses of arm geoms along a path: name -> (P (K, 3), R (K, 3, 3)).

    One casadi Function for every arm geom (built once per model), mapped over the K
    configurations.
    """
    cached = model.__dict__.get("_geom_poses")
    if cached is None:
        bodies = arm_bodies(model)
        q = ca.SX.sym("q", model.robot.nq)
        cols = []
        for b in bodies:
            p, R = b.pose_function()(q)
            cols.append(ca.vertcat(p, ca.reshape(R, 9, 1)))
        fn = ca.Function("arm_geom_poses", [q], [ca.vertcat(*cols)], {"cse": True})
        cached = model.__dict__["_geom_poses"] = (fn, {b.name: i for i, b in enumerate(bodies)})
    fn, index = cached
    Q = np.asarray(q_path, dtype=float)
    K = len(Q)
    out = np.asarray(fn(Q[0]) if K == 1 else fn.map(K)(Q.T)).reshape(len(index), 12, K)
    return {n: (out[index[n], :3].T,
                out[index[n], 3:].reshape(3, 3, K, order="F").transpose(2, 0, 1))
            for n in names}  # fmt: skip


def distances(model: ArmPushingModel, q_path, x_path, pairs=None,
              cutoff: float | None = None) -> dict:  # fmt: skip
    """Coal signed distances [m] of every (or the given) pair at each configuration.

    Args:
        model: the model.
        q_path: joint angles (K, 7) [rad].
        x_path: slider poses (K, >= 3) [m, m, rad].
        pairs: ClearancePairs (None: all arm geoms against all objects and the slider, minus
            :data:`EXCLUDED`).
        cutoff: distances known from bounding spheres (the table: from its top plane) to
            be at least this [m] are not measured; a lower bound above it is returned
            (None: every distance is Coal's).

    Returns:
        ClearancePair -> (K,) distances.
    """
    bodies = {b.name: b for b in arm_bodies(model)}
    objs = objects(model)
    if pairs is None:
        pairs = all_pairs(model)
    K = len(q_path)
    poses = geom_poses(model, sorted({p.body for p in pairs}), q_path)
    sl = model.slider_shape()
    r_sl = bounding_sphere(sl)[1]
    req = distance_request(1e-8)
    out = {}
    for pr in pairs:
        P, R = poses[pr.body]
        shape = bodies[pr.body].shape
        c, r = bounding_sphere(shape)
        W = P + np.einsum("kij,j->ki", R, c)  # bounding sphere centres (K, 3)
        if pr.other == SLIDER:
            xy = np.asarray(x_path, dtype=float)[:, :2]
            lower = np.linalg.norm(W - np.c_[xy, np.full(K, model.slider_z)], axis=1) - r - r_sl
        elif pr.other == TABLE_GEOM:
            lower = W[:, 2] - r
        else:
            ob = objs[pr.other]
            lower = np.linalg.norm(W - ob.position, axis=1) - r - bounding_sphere(ob.shape)[1]
        d = lower.copy()
        for k in range(K):
            if cutoff is not None and lower[k] >= cutoff:
                continue
            if pr.other == SLIDER:
                p2, R2 = slider_pose(model, x_path[k])
                d[k] = query(shape, P[k], R[k], sl, p2, R2, req).distance
            else:
                ob = objs[pr.other]
                d[k] = query(shape, P[k], R[k], ob.shape, ob.position, ob.rotation, req).distance
        out[pr] = d
    return out


def screen_pairs(model: ArmPushingModel, sc, q_path, x_path) -> list[ClearancePair]:
    """The pairs that come within ``sc.screen_distance`` [m] anywhere along a path."""
    dist = distances(model, q_path, x_path, cutoff=sc.screen_distance)
    return sorted((p for p, d in dist.items() if d.min() < sc.screen_distance),
                  key=lambda p: (p.body, p.other))  # fmt: skip


MARGIN = "clearance_margin"
"""Name of the problem constant holding the clearance margin [m]."""
LIN = 7
"""Signal entries per pair and node: normal n (3), witness point on the arm geom in its own
frame c1 (3), offset b (n . w2 for obstacles, 0 for the slider, 1 for an inactive row); the
slider's pairs add its witness point in the slider frame (3)."""


def _rot_z(th):
    c, s = ca.cos(th), ca.sin(th)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def add_clearance_rows(prob, ph, model: ArmPushingModel, pairs, place, xs, margin: float) -> list:
    """Linearised Coal clearance rows ``d(pair) >= margin`` at every node, one signal per pair.

    Each row is the signed distance written with the witness points and normal Coal found at
    the last plan (TrajOpt style): ``n . (w2 - p(q) - R(q) c1) >= margin``, with the arm
    geom's witness point fixed in its frame and the object's fixed in its own (the slider's
    moves with the slider's pose). At the linearisation point it equals Coal's distance and
    its gradient ``n^T (J_w2 - J_w1)`` the exact one; the rows are pure SX, so the NLP keeps
    its expansion and exact Hessian, and the plan re-linearises them between solves
    (:func:`linearise`). A pair far from contact gets ``n = 0``, ``b = 1``: an inactive row.
    ``place`` is :func:`geom_placements` of the problem's q. The margin is the problem
    constant :data:`MARGIN` (changeable between solves, e.g. grown by a depth found
    between nodes).

    Returns:
        The signal names, in the order of ``pairs``.
    """
    poses = {n: place(n) for n in {p.body for p in pairs}}
    names = []
    if pairs:
        margin = prob.constant(MARGIN, 1, value=margin)
    for i, pr in enumerate(pairs):
        sig = prob.signal(f"lin_{i}", LIN + (3 if pr.other == SLIDER else 0))
        n, c1 = sig[0:3], sig[3:6]
        p, R = poses[pr.body]
        w1 = ca.reshape(p, 3, 1) + R @ c1
        if pr.other == SLIDER:
            w2 = ca.vertcat(xs[0], xs[1], model.slider_z) + _rot_z(xs[2]) @ sig[7:10]
            row = sig[6] + ca.dot(n, w2 - w1)
        else:
            row = sig[6] - ca.dot(n, w1)
        ph.constraint(row - margin, 0.0, np.inf)
        names.append(f"lin_{i}")
    return names


def geom_placements(model: ArmPushingModel, q):
    """World pose (p, R) of an arm geom as a function of its name, sharing one kinematics pass.

    The world placements of all links are computed once (casadi) and each geom's placement
    relative to its joint (Pinocchio's collision model) composed with its link's; the tip
    sphere sits at the tip site.
    """
    robot = model.robot
    tree, world = robot.tree, robot.tree.world_placements(q)
    objs = {o.name: o for o in robot.collision_model.geometryObjects}

    def pose(name: str):
        if name == PUSHER_GEOM:
            frame = robot.model.frames[robot.frame_id(TIP_SITE)]
            joint, M = frame.parentJoint, frame.placement
        else:
            joint, M = objs[name].parentJoint, objs[name].placement
        R, p = world[tree.last_link[joint]]
        return p + R @ ca.DM(M.translation), R @ ca.DM(M.rotation)

    return pose


def linearise(model: ArmPushingModel, pairs, q_path, x_path, active: float) -> dict:
    """Signals of :func:`add_clearance_rows` from Coal at each node of a path.

    Args:
        model: the model.
        pairs: the ClearancePairs of the rows.
        q_path: joint angles at the nodes (N+1, 7) [rad].
        x_path: slider poses at the nodes (N+1, >= 3).
        active: pairs farther apart than this [m] at a node get an inactive row there.
    """
    bodies = {b.name: b for b in arm_bodies(model)}
    objs = objects(model)
    Q = np.asarray(q_path, dtype=float)
    K = len(Q)
    poses = {}
    for name in {p.body for p in pairs}:
        P, R = bodies[name].pose_function().map(K)(Q.T)
        poses[name] = (np.asarray(P).T, np.asarray(R).reshape(3, K, 3).transpose(1, 0, 2))
    sl, req = model.slider_shape(), distance_request(1e-8)
    out = {}
    for i, pr in enumerate(pairs):
        P, R = poses[pr.body]
        shape = bodies[pr.body].shape
        val = np.zeros((K, LIN + (3 if pr.other == SLIDER else 0)))
        for k in range(K):
            if pr.other == SLIDER:
                p2, R2 = slider_pose(model, x_path[k])
                r = query(shape, P[k], R[k], sl, p2, R2, req)
            else:
                ob = objs[pr.other]
                p2, R2 = ob.position, ob.rotation
                r = query(shape, P[k], R[k], ob.shape, p2, R2, req)
            if r.distance > active:
                val[k, 6] = 1.0
                continue
            val[k, 0:3] = r.normal
            val[k, 3:6] = R[k].T @ (r.point1 - P[k])
            if pr.other == SLIDER:
                val[k, 7:10] = R2.T @ (r.point2 - p2)
            else:
                val[k, 6] = float(r.normal @ r.point2)
        out[f"lin_{i}"] = val
    return out


def tip_clearance(model: ArmPushingModel, q) -> float:
    """Smallest Coal distance [m] of the tool tip to the obstacles at q (inf without any)."""
    tip = arm_bodies(model)[-1]
    dist = distances(model, np.atleast_2d(q), np.zeros((1, 3)),
                     [ClearancePair(tip.name, n) for n in model.obstacle_names()])  # fmt: skip
    return min((float(d.min()) for d in dist.values()), default=float("inf"))


def audit(model: ArmPushingModel, t, q, x, factor: int = 10) -> dict:
    """Coal audit of a joint plan between its nodes (``factor`` samples per interval).

    Returns:
        ``min_clearance_m`` (smallest distance of any constrained pair kind), ``worst_pair``,
        ``worst_time_s``, ``per_object`` (object -> smallest distance of any arm geom).
    """
    t = np.asarray(t, dtype=float)
    sub = np.linspace(0, 1, factor, endpoint=False)
    ts = np.r_[(t[:-1, None] + np.diff(t)[:, None] * sub).ravel(), t[-1]]
    Qs = np.column_stack([np.interp(ts, t, q[:, j]) for j in range(q.shape[1])])
    Xs = np.column_stack([np.interp(ts, t, x[:, j]) for j in range(3)])
    dist = distances(model, Qs, Xs, all_pairs(model, constrained=False))
    worst = min(dist, key=lambda p: dist[p].min())
    per = {}
    for p, d in dist.items():
        per[p.other] = min(per.get(p.other, np.inf), float(d.min()))
    return {
        "min_clearance_m": float(dist[worst].min()),
        "worst_pair": [worst.body, worst.other],
        "worst_time_s": float(ts[int(np.argmin(dist[worst]))]),
        "per_object": per,
        "samples": int(len(ts)),
    }


def clearance_slider_geom() -> str:
    """MuJoCo name of the slider's box geom."""
    return SLIDER_GEOM
