"""The minimum-effort reach as a toolkit Problem, in either obstacle formulation."""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from tasks.reach.guess import guess_path
from tasks.reach.model import EE, ReachModel
from tasks.reach.scenarios import Scenario
from toolkit.complementarity import Homotopy
from toolkit.geometry.capsule_box import capsule_box_2d
from toolkit.geometry.polytope import add_polytope_separation, kkt_point
from toolkit.problem import Problem
from toolkit.solve import SolveOptions
from toolkit.task import TaskProblem

if TYPE_CHECKING:
    from toolkit.problem import Phase

PHASE = "reach"


def solve_options(formulation: str, progress=None) -> SolveOptions:
    """Solver settings per formulation (measured on this machine).

    The polytope form uses the summed relaxation per time step (2b) from δ = 1e-2 with warm-
    started multipliers: from δ = 1 (2a, cold) it needed ~4x the time and often stalled.
    """
    if formulation == "polytope":
        return SolveOptions(
            reformulation="per_step",
            homotopy=Homotopy(delta0=1e-2, factor=0.1),
            warm_start_duals=True,
            ipopt={"max_iter": 500},
            progress=progress,
        )
    return SolveOptions(ipopt={"max_iter": 500}, progress=progress)


def _dynamics(prob: Problem, scenario: Scenario, model: ReachModel) -> tuple[Phase, ca.SX]:
    """States, torques, dynamics, effort cost and the goal at rest; returns (phase, q)."""
    sc, robot = scenario, model.robot
    q = prob.state("q", 3, lb=model.q_lo, ub=model.q_hi, initial=sc.q_start)
    v = prob.state("v", 3, lb=-sc.v_max, ub=sc.v_max, initial=np.zeros(3))
    tau = prob.control("tau", 3, lb=-model.tau_max, ub=model.tau_max)
    ph = prob.phase(PHASE, N=sc.N, duration=sc.duration)
    ph.ode(q, v)
    ph.dae(robot.rnea(q, v, prob.der(v)) - tau)
    ph.running_cost(ca.sumsqr(tau))
    # The third row (q3 within its limits) is inactive at the optimum; it was added to work
    # around an engine bug (since fixed) and kept because the measured figures were made with
    # it: without it Ipopt follows another path (96 instead of 40 iterations, another local
    # optimum of cost 0.369 instead of 0.363).
    ee = robot.frame_position(EE, q)
    goal = np.asarray(sc.goal, dtype=float)
    prob.terminal(ca.vertcat(ee[:2], q[2]), np.r_[goal, model.q_lo[2]], np.r_[goal, model.q_hi[2]])
    prob.final_state(v, np.zeros(3))
    return ph, q


def _signed_distance_rows(ph: Phase, q, scenario: Scenario, model: ReachModel) -> None:
    """``capsule_box_2d(link, box) >= margin`` for every pair that can come close."""
    segs = model.segments(q)
    d = []
    for i, oname in model.pairs(scenario.margin):
        (a, b), (c, th, h) = segs[i], model.boxes[oname]
        d.append(capsule_box_2d(a, b, model.links[i].radius, c, th, h))
    ph.path(scenario.margin - ca.vertcat(*d))


def _polytope_rows(ph: Phase, q, scenario: Scenario, model: ReachModel, qg) -> dict:
    """Segment–box KKT separation for every pair that can come close; returns its guesses."""
    segs, guess = model.segments(q), {}
    numeric = [model.segments(qk) for qk in qg[1:]]
    obstacles = {ob.name: ob for ob in model.obstacles}
    for i, oname in model.pairs(scenario.margin):
        lk, (a, b) = model.links[i], segs[i]
        # vertices relative to the box centre (distances are translation invariant; this keeps
        # the simplex multipliers lam of order |w| * size instead of |w| * |position|)
        c = model.boxes[oname][0]
        V1 = ca.vertcat(ca.reshape(a - c, 1, 2), ca.reshape(b - c, 1, 2))
        V2 = np.unique(np.round(obstacles[oname].vertices()[:, :2], 12), axis=0) - c
        name = f"{lk.name}_{oname}"
        kkt = add_polytope_separation(ph, V1, V2, d_min=lk.radius + scenario.margin, name=name)
        pts = [kkt_point(np.array(sg[i]) - c, V2, kkt.scale) for sg in numeric]
        for k in ("a", "nu", "lam", "dsq"):
            guess[f"{PHASE}_{name}_{k}"] = np.array([p[k] for p in pts])
    return guess


def build(scenario: Scenario, model: ReachModel) -> TaskProblem:
    """The task contract's builder: :func:`build_with_guess` from the scenario's waypoints.

    Args:
        scenario: the reach.
        model: its model (``load_model(scenario)``).
    """
    return build_with_guess(scenario, model)


def build_with_guess(
    scenario: Scenario,
    model: ReachModel,
    *,
    q_guess: np.ndarray | None = None,
    tau_guess: np.ndarray | None = None,
) -> TaskProblem:
    """The minimum-effort reach, its guess and solve options.

    States q [rad], v [rad/s]; controls tau [N m]; implicit dynamics rnea(q, v, v̇) = tau
    (damping and armature included, as in MuJoCo); cost ∫ |tau|² dt; end effector at the goal
    at rest at the final time; obstacle avoidance in ``scenario.formulation``:

    * ``"signed_distance"``: the exact capsule–rectangle signed distance
      (:func:`toolkit.geometry.capsule_box.capsule_box_2d`, pure casadi SX, equal to Coal's in
      separation and penetration), ``d >= margin`` per link, obstacle and node. SX keeps the
      NLP expandable with exact Hessians; a Coal callback would force an MX graph and a
      zero-curvature Hessian for the same numbers.
    * ``"polytope"``: each link's core segment (2 vertices) against the box corners (4) through
      the KKT conditions of the distance QP, ``dist >= radius + margin`` (PyRoboCOP style; 6
      pairs per link–obstacle–node, solved through the complementarity homotopy).

    Pairs that can never come within the margin (:meth:`ReachModel.pairs`) are left out of the
    NLP; the Coal clearance audit checks every pair.

    Args:
        scenario: the reach.
        model: its model (``load_model(scenario)``).
        q_guess: (N+1, 3) joint path of the guess (default: through the scenario's waypoints),
            e.g. a signed-distance plan to start the polytope form from.
        tau_guess: (N, 3) torques of the guess [N m] (default: none).

    Raises:
        ProblemError: a model loaded for other obstacles.
    """
    model.check(scenario)
    sc = scenario
    prob = Problem(f"reach_{sc.name}_{sc.formulation}")
    ph, q = _dynamics(prob, sc, model)
    qg = guess_path(sc, model) if q_guess is None else np.asarray(q_guess, dtype=float)
    guess = {"q": qg, "v": np.gradient(qg, sc.duration / sc.N, axis=0)}
    if sc.formulation == "signed_distance":
        _signed_distance_rows(ph, q, sc, model)
    else:
        guess.update(_polytope_rows(ph, q, sc, model, qg))
    if tau_guess is not None:
        guess["tau"] = np.asarray(tau_guess, dtype=float)
    return TaskProblem(prob, guess, solve_options=solve_options(sc.formulation))
