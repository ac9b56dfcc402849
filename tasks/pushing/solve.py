"""Planning a push: checks, a time-dilated first stage for free durations, retry, audit, repair."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from tasks.pushing.audit import audit
from tasks.pushing.checks import check_request
from tasks.pushing.model import PushingScene, SliderParams
from tasks.pushing.problem import build_problem, check_feasible, solve_options
from tasks.pushing.reference import pusher_reference
from tasks.pushing.scenarios import Scenario
from toolkit.errors import InfeasibleError
from toolkit.plan import Plan
from toolkit.solve import SolveOptions, solve

MAX_REPAIRS = 2
"""Re-solves with a larger margin of a plan whose slider enters an obstacle between nodes."""
REPAIR_SLACK = 0.002
"""Margin [m] added to the depth the audit found when re-solving."""


def plan(
    scenario: Scenario,
    model: PushingScene,
    *,
    options: SolveOptions | None = None,
    retry: bool = True,
    repair: bool = True,
    log: Callable[[str], None] | None = None,
) -> Plan:
    """Check, plan and audit a push (the recommended way; the runner and the benchmarks use it).

    1. The request is checked (:func:`tasks.pushing.checks.check_request`: on the table,
       start and goal clear of the obstacles, the goal within reach).
    2. It is solved by :func:`plan_with` (free durations in two stages, a failed solve
       retried once).
    3. A solved plan is audited (:func:`tasks.pushing.audit.audit`: clearance between the
       grid nodes, residuals, bounds); one that fails it is not "solved" (``plan.status`` is
       the audit's). A plan whose slider enters an obstacle between nodes is re-solved with
       the margin grown by the depth found plus :data:`REPAIR_SLACK`, at most
       :data:`MAX_REPAIRS` times (``repair=False``: never); a repair that does not solve
       keeps the plan before it.

    ``plan.stats`` add ``solver_status`` (the status before the audit), ``task_audit`` (the
    audit of the plan returned, None if it did not solve), ``repairs`` (``margin_m``,
    ``found``, ``outcome`` of each) and ``margin_m`` (the margin it was solved with [m]).

    Args:
        scenario: The scenario.
        model: Its scene (from :func:`tasks.pushing.model.load_model`); the planner uses
            ``model.params``.
        options: Solve options (default :func:`tasks.pushing.problem.solve_options`).
        retry: Retry a failed solve.
        repair: Re-solve a plan unsafe between nodes with a larger margin.
        log: Called with a line of words at each audit failure and repair.

    Returns:
        The :class:`toolkit.plan.Plan` (check ``plan.success``).

    Raises:
        InfeasibleError: The start or goal is off the table or too near an obstacle.
        OutOfReachError: The goal is out of reach in the allowed time.
    """
    check_request(scenario, model)
    say = log or (lambda _line: None)
    task, repairs, last = scenario, [], None
    while True:
        out = _audited(plan_with(task, model.params, options, retry), task, model.params)
        if last is not None and out.stats["solver_status"] != "solved":
            repairs[-1]["outcome"] = out.status
            say(f"repair not solved ({out.status}); keeping the previous plan")
            out = last
            break
        if repairs:
            repairs[-1]["outcome"] = out.status
        last, check = out, out.stats["task_audit"]
        if check is None or check["passed"]:
            break
        say(f"audit failed: {check['reason']}")
        margin = task.margin - check["min_clearance_m"] + REPAIR_SLACK
        if check["status"] != "unsafe_between_nodes" or not repair:
            break
        if len(repairs) == MAX_REPAIRS or not _fits(task, margin, model, say):
            break
        repairs.append({"margin_m": margin, "found": check["reason"]})
        say(f"re-solving with a {margin * 1e3:.1f} mm margin (repair {len(repairs)} of "
            f"{MAX_REPAIRS})")  # fmt: skip
        task = replace(task, margin=margin)
    out.stats["repairs"] = repairs
    return out


def _audited(p: Plan, task: Scenario, params: SliderParams) -> Plan:
    """The plan with its audit in ``stats`` and, if it fails, the audit's status."""
    p.stats["solver_status"] = p.status
    p.stats["margin_m"] = task.margin
    p.stats["task_audit"] = None
    if p.success:
        check = audit(p, pusher_reference(p, task, params), task, params)
        p.stats["task_audit"] = check
        if not check["passed"]:
            p.status = check["status"]
    return p


def _fits(task: Scenario, margin: float, model: PushingScene, say) -> bool:
    """Whether the start and goal keep ``margin`` [m] from the obstacles (else say so)."""
    try:
        check_feasible(replace(task, margin=margin), model.params)
    except InfeasibleError as exc:
        say(f"no repair: a {margin * 1e3:.1f} mm margin does not fit ({exc})")
        return False
    return True


def plan_with(
    task: Scenario,
    params: SliderParams,
    options: SolveOptions | None = None,
    retry: bool = True,
) -> Plan:
    """Solve a push for given slider parameters (no checks, no audit: :func:`plan` adds them).

    Free durations are solved in two stages: first with per-interval time dilation (see
    :func:`tasks.pushing.problem.build_problem`; Ipopt's monotone barrier from mu 0.01),
    whose plan is resampled onto a uniform physical-time grid as the guess of the plain
    problem, which then returns the plan (physical time): straight from the straight-line
    guess, minimum-time pushes end in worse local optima. A failed solve is retried once
    from the straight-line guess with the monotone barrier from mu 0.1 (it moves the guess
    further, which rescues pushes whose straight line crosses an obstacle). ``plan.stats``
    count every solve (``solve_time_s``, ``iterations``); ``attempts`` lists them
    ("dilated", "direct", "retry") and ``ipopt_options_by_attempt`` the Ipopt options each
    ran with.
    """
    options = options or solve_options()
    prob, guess = build_problem(task, params)
    done = []
    if task.duration is not None:
        done.append(("direct", solve(prob, _named(options, "direct"), guess=guess)))
    else:
        dil, dguess = build_problem(task, params, time_dilation=True)
        mono = options.with_ipopt(mu_strategy="monotone", mu_init=1e-2)
        first = solve(dil, _named(mono, "dilated"), guess=dguess)
        done.append(("dilated", first))
        if first.success:
            done.append(("direct", solve(prob, _named(options, "direct"),
                                         guess=undilate(first, task))))  # fmt: skip
    if not done[-1][1].success and retry:
        again = options.with_ipopt(mu_strategy="monotone", mu_init=0.1)
        done.append(("retry", solve(prob, _named(again, "retry"), guess=guess)))
    out = done[-1][1]
    for key in ("solve_time_s", "iterations", "eval_time_s", "build_time_s"):
        out.stats[key] = sum(p.stats.get(key, 0) for _, p in done)
    out.stats["attempts"] = [name for name, _ in done]
    out.stats["ipopt_options_by_attempt"] = {n: p.stats.get("ipopt_options") for n, p in done}
    return out


def _named(options: SolveOptions, attempt: str) -> SolveOptions:
    """The options with a progress callback that adds ``attempt`` to every homotopy entry."""
    if options.progress is None:
        return options
    inner = options.progress
    return replace(options, progress=lambda entry: inner({**entry, "attempt": attempt}))


def undilate(dilated: Plan, task: Scenario) -> dict:
    """Guess for the physical-time problem from a time-dilated plan (uniform resampling)."""
    states = {"x": [], "turn": []} if task.phase_turns is not None else {"x": []}
    algs = {n: [] for n in ("fn", "ft", "dsp", "dsm", "gp", "gm")}
    algs.update({f"sep_{j}": [] for j in range(len(task.obstacles))})
    durations = {}
    for i, ph in enumerate(task.phase_names):
        tk = dilated.x("clock", ph)[:, i]
        T = float(tk[-1])
        durations[ph] = T
        tt = np.linspace(0.0, T, task.N + 1)
        for name, rows in states.items():
            x = dilated.x(name, ph)
            new = np.column_stack([np.interp(tt, tk, x[:, j]) for j in range(x.shape[1])])
            rows.append(new if i == 0 else new[1:])
        idx = np.clip(np.searchsorted(tk, 0.5 * (tt[:-1] + tt[1:])) - 1, 0, task.N - 1)
        sig = dilated.u("sig", ph)[idx]
        for name, rows in algs.items():
            get = dilated.u if name in ("fn", "ft") else dilated.y
            scale = 1.0 if name.startswith("sep") else sig  # physical rates = pseudo / sig
            rows.append(get(name, ph)[idx] / scale)
    guess = {n: np.vstack(r) for n, r in {**states, **algs}.items()}
    guess["durations"] = durations
    return guess
