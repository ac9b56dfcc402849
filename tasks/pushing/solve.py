"""Solving pushing tasks: solve options, time-dilated first stage for free durations, retry."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from tasks.pushing.problem import PushTask, _phase_names, build_problem
from tasks.pushing.scene import SliderParams
from toolkit.complementarity import Homotopy
from toolkit.plan import Plan
from toolkit.solve import SolveOptions, solve


def solve_options(progress=None, reformulation: str = "penalty", **ipopt) -> SolveOptions:
    """Solve options that suit the pushing problems (used by the scripts and benchmark).

    The penalty form (cost += sum a*b / delta) reaches the complementarity tolerance in one
    to three homotopy steps where the per-pair relaxation needs nine or ten steps of 30-200
    Ipopt iterations each (corridor: 0.1 s instead of 3-5 s). The barrier update is stated
    (adaptive) rather than taken from the toolkit's default; :func:`plan_push` changes it
    where another one works better.

    Args:
        progress: Callable receiving one dict per homotopy step.
        reformulation: "penalty" (default), "per_pair" or "per_step".
        **ipopt: Ipopt options overriding the defaults.
    """
    opts = {"max_iter": 3000, "mu_strategy": "adaptive", "print_level": 0, "sb": "yes"}
    opts.update(ipopt)
    return SolveOptions(reformulation=reformulation, homotopy=Homotopy(), ipopt=opts,
                        progress=progress)  # fmt: skip


def plan_push(task: PushTask, params: SliderParams, options: SolveOptions | None = None,
              retry: bool = True) -> Plan:  # fmt: skip
    """Build and solve a task (the recommended way; the scripts and benchmark use it).

    Free durations are solved in two stages: first with per-interval time dilation (see
    :func:`build_problem`; Ipopt's monotone barrier from mu 0.01, which solved it 2-20x
    faster than the adaptive one), whose plan is resampled onto a uniform physical-time grid
    as the guess of the plain problem, which then returns the plan (physical time, the same
    layout as :func:`build_problem`). Straight from the straight-line guess, min_time ended in
    local optima with T = 22-48 s depending on the barrier settings; through the dilated
    stage it gives T = 13.2 s. A failed solve is retried once from the straight-line guess
    with the monotone barrier from mu 0.1 (it moves the guess further, which rescued pushes
    whose straight line crosses an obstacle). ``plan.stats`` count every solve
    (``solve_time_s``, ``iterations``) and ``attempts`` lists them ("dilated", "direct",
    "retry").

    Args:
        task: The task.
        params: Slider parameters of the planner.
        options: Solve options (default :func:`solve_options`).
        retry: Retry a failed solve.

    Returns:
        The :class:`toolkit.plan.Plan` (check ``plan.success``).

    Raises:
        ProblemError, InfeasibleError: As :func:`build_problem`.
    """
    options = options or solve_options()
    prob, guess = build_problem(task, params)
    done = []
    if task.duration is not None:
        plan = solve(prob, options, guess=guess)
        done.append(("direct", plan))
    else:
        dil, dguess = build_problem(task, params, time_dilation=True)
        mono = {**options.ipopt, "mu_strategy": "monotone", "mu_init": 1e-2}
        first = solve(dil, replace(options, ipopt=mono), guess=dguess)
        done.append(("dilated", first))
        if first.success:
            plan = solve(prob, options, guess=_undilate(first, task))
            done.append(("direct", plan))
    if not done[-1][1].success and retry:
        again = replace(options, ipopt={**options.ipopt, "mu_strategy": "monotone", "mu_init": 0.1})
        done.append(("retry", solve(prob, again, guess=guess)))
    plan = done[-1][1]
    for key in ("solve_time_s", "iterations", "eval_time_s", "build_time_s"):
        plan.stats[key] = sum(p.stats.get(key, 0) for _, p in done)
    plan.stats["attempts"] = [name for name, _ in done]
    return plan


def _undilate(plan: Plan, task: PushTask) -> dict:
    """Guess for the physical-time problem from a time-dilated plan (uniform resampling)."""
    states = {"x": [], "turn": []} if task.phase_turns is not None else {"x": []}
    algs = {n: [] for n in ("fn", "ft", "dsp", "dsm", "gp", "gm")}
    algs.update({f"sep_{j}": [] for j in range(len(task.obstacles))})
    durations = {}
    for i, ph in enumerate(_phase_names(task)):
        tk = plan.x("clock", ph)[:, i]
        T = float(tk[-1])
        durations[ph] = T
        tt = np.linspace(0.0, T, task.N + 1)
        for name, rows in states.items():
            x = plan.x(name, ph)
            new = np.column_stack([np.interp(tt, tk, x[:, j]) for j in range(x.shape[1])])
            rows.append(new if i == 0 else new[1:])
        idx = np.clip(np.searchsorted(tk, 0.5 * (tt[:-1] + tt[1:])) - 1, 0, task.N - 1)
        sig = plan.u("sig", ph)[idx]
        for name, rows in algs.items():
            get = plan.u if name in ("fn", "ft") else plan.y
            scale = 1.0 if name.startswith("sep") else sig  # physical rates = pseudo / sig
            rows.append(get(name, ph)[idx] / scale)
    guess = {n: np.vstack(r) for n, r in {**states, **algs}.items()}
    guess["durations"] = durations
    return guess
