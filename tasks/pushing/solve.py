"""Planning a push: time-dilated first stage for free durations, then the direct solve, retry."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from tasks.pushing.model import PushingScene, SliderParams
from tasks.pushing.problem import build_problem, solve_options
from tasks.pushing.scenarios import Scenario
from toolkit.plan import Plan
from toolkit.solve import SolveOptions, solve


def plan(
    scenario: Scenario,
    model: PushingScene,
    options: SolveOptions | None = None,
    retry: bool = True,
) -> Plan:
    """Build and solve a scenario (the recommended way; the scripts and benchmark use it).

    Free durations are solved in two stages: first with per-interval time dilation (see
    :func:`tasks.pushing.problem.build_problem`; Ipopt's monotone barrier from mu 0.01, which
    solved it 2-20x faster than the adaptive one), whose plan is resampled onto a uniform
    physical-time grid as the guess of the plain problem, which then returns the plan
    (physical time). Straight from the straight-line guess, min_time ended in local optima
    with T = 22-48 s depending on the barrier settings; through the dilated stage it gives
    T = 13.2 s. A failed solve is retried once from the straight-line guess with the monotone
    barrier from mu 0.1 (it moves the guess further, which rescued pushes whose straight line
    crosses an obstacle). ``plan.stats`` count every solve (``solve_time_s``,
    ``iterations``) and ``attempts`` lists them ("dilated", "direct", "retry").

    Args:
        scenario: The scenario.
        model: Its scene (from :func:`tasks.pushing.model.load_model`); the planner uses
            ``model.params``.
        options: Solve options (default :func:`tasks.pushing.problem.solve_options`).
        retry: Retry a failed solve.

    Returns:
        The :class:`toolkit.plan.Plan` (check ``plan.success``).

    Raises:
        ProblemError, InfeasibleError: As :func:`tasks.pushing.problem.build_problem`.
    """
    return plan_with(scenario, model.params, options, retry)


def plan_with(
    task: Scenario,
    params: SliderParams,
    options: SolveOptions | None = None,
    retry: bool = True,
) -> Plan:
    """:func:`plan` for given slider parameters (e.g. a nominal model's in a perturbed scene)."""
    options = options or solve_options()
    prob, guess = build_problem(task, params)
    done = []
    if task.duration is not None:
        done.append(("direct", solve(prob, _named(options, "direct"), guess=guess)))
    else:
        dil, dguess = build_problem(task, params, time_dilation=True)
        mono = {**options.ipopt, "mu_strategy": "monotone", "mu_init": 1e-2}
        first = solve(dil, _named(replace(options, ipopt=mono), "dilated"), guess=dguess)
        done.append(("dilated", first))
        if first.success:
            done.append(("direct", solve(prob, _named(options, "direct"),
                                         guess=undilate(first, task))))  # fmt: skip
    if not done[-1][1].success and retry:
        again = replace(options, ipopt={**options.ipopt, "mu_strategy": "monotone", "mu_init": 0.1})
        done.append(("retry", solve(prob, _named(again, "retry"), guess=guess)))
    out = done[-1][1]
    for key in ("solve_time_s", "iterations", "eval_time_s", "build_time_s"):
        out.stats[key] = sum(p.stats.get(key, 0) for _, p in done)
    out.stats["attempts"] = [name for name, _ in done]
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
