"""Receding-horizon control: re-solve from the measured state, warm starts and fallback."""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from time import process_time

import numpy as np

from toolkit.control.fallback import FallbackSolver
from toolkit.control.interior import InteriorSolver
from toolkit.control.realtime import RealTimeSolver
from toolkit.control.replanning import Deadline, Replanning, ReplanReason
from toolkit.errors import ProblemError
from toolkit.plan import Plan
from toolkit.problem import Problem
from toolkit.solve import Solver


@dataclass
class HorizonRequest:
    """What to solve at one re-planning instant (returned by the user's builder).

    Attributes:
        key: identifies the problem structure; a Solver is built once per key and reused.
        problem: callable returning the Problem for this key (called only for new keys).
        initial: measured initial state per state block (overrides the declared initial).
        constants: constant values (goal, remaining horizon, obstacle positions, ...).
        signals: signal values, if the problem has signals.
        guess: optional guess dict overriding the shifted previous plan.
        delta_start: with a guess, the δ to start the homotopy at (None: the full homotopy);
            without one, the previous plan's final δ is used.
    """

    key: Hashable
    problem: Callable[[], Problem]
    initial: dict
    constants: dict = field(default_factory=dict)
    signals: dict | None = None
    guess: dict | None = None
    delta_start: float | None = None


@dataclass
class ReplanRecord:
    """One re-planning event.

    Attributes:
        t: time of the re-plan [s].
        status: the solve's status ("solved", "time_limit", ...).
        solve_time_s: wall time of the solve [s].
        iterations: Ipopt iterations (all homotopy steps).
        fallback: True when the previous plan was kept at the deadline (failed or late).
        reason: why the result was not followed at its deadline
            (:attr:`ReplanReason.FOLLOWED` when it was).
        deadline_miss: the solve did not finish within the budget (it ran over it, or was
            stopped by its wall-time limit).
        overrun_s: wall time past the budget [s] (0 when on time).
        ready_t: simulated time from which the result is followed [s] (None: not used).
        available_t: simulated time at which the result exists, t + overrun_s [s] (None:
            no usable result).
        cpu_time_s: CPU time of the solve [s] (this process; on a loaded machine the wall
            time exceeds it by the share of the cores the process got).
        solver: which path produced the result: "ipopt" (the full MPCC), "realtime" (the
            held contact mode, :mod:`toolkit.control.realtime`) or "interior"
            (:mod:`toolkit.control.interior`).
    """

    t: float
    status: str
    solve_time_s: float
    iterations: int
    fallback: bool
    reason: ReplanReason = ReplanReason.FOLLOWED
    deadline_miss: bool = False
    overrun_s: float = 0.0
    ready_t: float | None = None
    cpu_time_s: float = 0.0
    available_t: float | None = None
    solver: str = "ipopt"


class RecedingHorizon:
    """Re-plans every control period from the measured state; falls back to the last plan.

    Each call to :meth:`replan` solves the problem given by ``builder(t, state)`` warm-started
    from the last iterate (``replanning.warm_start``; multipliers too with
    ``SolveOptions(warm_start_duals=True)``). Controls between re-plans come from the current
    plan (:meth:`control`), so the caller may re-plan every k simulation steps. When a solve
    fails or misses its deadline, the previous plan is kept and its next controls are
    applied; the event is recorded in :attr:`records`.

    Hard deadlines, on the caller's simulated timeline (:class:`Deadline`): a re-plan at time
    t is due at t, so the command at t never waits for a solve. A solve that runs ``o``
    seconds over its budget missed its deadline (``deadline_miss``); with
    ``late_policy="next_period"`` its plan becomes available at t + o and :meth:`adopt_late`
    installs it at the caller's first control tick at or after that, unless a plan of a
    later re-plan is followed by then (the newest available plan wins; each re-plan is taken
    to run on its own, as on a solver thread per re-plan); with ``"drop"`` it is never used.
    Either way the command at t comes from the plan already held, and :attr:`plan_ready_t`
    (when the followed plan became available) never exceeds the time of a command taken from
    it: a caller can count late commands against it. The simulated timeline depends on the
    machine only through which re-plans miss and by how much.

    Args:
        builder: ``builder(t, state) -> HorizonRequest``; ``state`` maps state-block names to
            measured values.
        replanning: how every re-plan is solved (solve options, warm start, deadline; None:
            ``Replanning()``, shifted warm starts and no budget).
        control_names: control blocks returned by :meth:`control` (default: all).
    """

    def __init__(
        self,
        builder: Callable[[float, dict], HorizonRequest],
        replanning: Replanning | None = None,
        control_names: list[str] | None = None,
    ):
        replanning = Replanning() if replanning is None else replanning
        if not isinstance(replanning, Replanning):
            raise ProblemError("replanning must be a toolkit.control.Replanning")
        self.replanning = replanning
        self.deadline: Deadline = replanning.deadline
        self._last_solve_t: float | None = None
        self.plan_ready_t = -np.inf
        self.pending: list[tuple[Plan, float, Hashable, ReplanRecord]] = []
        self.builder = builder
        self.control_names = control_names
        self.solvers: dict[Hashable, Solver | FallbackSolver] = {}
        self.recorded: list[tuple[Hashable, dict]] | None = None
        """With a list here, every timed re-plan appends (key, the solve's keyword arguments)."""
        self.plan: Plan | None = None
        self.plan_t0 = 0.0
        self.plan_key: Hashable | None = None
        self.records: list[ReplanRecord] = []
        # the last iterate of any re-plan (converged or not): the next warm start
        self.warm: tuple[Plan, float, Hashable] | None = None

    # ------------------------------------------------------------------ solving
    def _now(self) -> float:
        clock = self.deadline.clock
        return clock() if clock is not None else time.perf_counter()

    def _solver(self, req: HorizonRequest) -> Solver | FallbackSolver:
        if req.key not in self.solvers:
            rp, problem = self.replanning, req.problem()
            if rp.replan_solver == "realtime":
                solver = RealTimeSolver(problem, rp.solver_options(), rp.realtime)
            elif rp.replan_solver == "interior":
                solver = InteriorSolver(problem, rp.solver_options(), rp.interior)
            else:
                solver = Solver(problem, rp.solver_options())
            self.solvers[req.key] = solver
        return self.solvers[req.key]

    def ipopt_options(self) -> list[dict]:
        """The Ipopt options of the re-plan Solvers' instances ("cold", "warm"), each set once.

        Every structure (key) has its own Solver; those built with the same options give one
        entry.
        """
        out: list[dict] = []
        for solver in self.solvers.values():
            opts = {k: dict(v) for k, v in solver.instance_options.items()}
            if opts not in out:
                out.append(opts)
        return out

    def prepare(self, key: Hashable, problem: Callable, initial: dict | None = None) -> None:
        """Build the Solver of a problem structure now, outside the timed re-plans.

        A real-time path also builds its own statement (its ``prepare``) for the initial
        state given, or the problem's declared one: which state entries are fixed is part of
        that statement, so a state as the re-plans will measure it prepares theirs.

        Args:
            key: the structure's key (as a :class:`HorizonRequest` would name it).
            problem: callable returning its Problem.
            initial: an initial state as the re-plans will give it (None: the declared one).
        """
        solver = self._solver(HorizonRequest(key=key, problem=problem, initial={}))
        if isinstance(solver, FallbackSolver):
            solver.prepare(initial)

    def set_plan(self, plan: Plan, t0: float = 0.0, key: Hashable | None = None) -> None:
        """Install a plan (e.g. the nominal one) to follow and to warm start from."""
        self.plan, self.plan_t0, self.plan_key = plan, float(t0), key
        self.plan_ready_t = float(t0)
        self.warm = (plan, float(t0), key)

    def prime(self, t: float, state: dict) -> Plan:
        """Solve once before the loop starts, outside the timed re-plans, and follow the result.

        The first re-plan of a new structure starts from a plan of another grid (the nominal);
        priming it off-line keeps the timed re-plans warm. The homotopy runs to the end (no
        loop budget); each Ipopt call keeps the solver's ``max_wall_time``. Not counted in
        :attr:`records`.
        """
        plan, _ = self._solve(t, state, budget=False)
        if plan.success:
            key = self.warm[2]
            self.set_plan(plan, t, key)
        return plan

    def _solve(self, t: float, state: dict, budget: bool = True) -> tuple[Plan, float]:
        req = self.builder(float(t), state)
        solver = self._solver(req)
        guess = req.guess if req.guess is not None else self._shifted_guess(solver, req, t)
        self._last_solve_t = float(t)
        src = self.warm[0] if self.warm is not None else None
        delta_start, duals = req.delta_start, None
        if src is not None and req.guess is None:
            delta_start = src.stats.get("final_delta")
            if src.signature == solver.signature and src.lam_x is not None:
                duals = (src.lam_x, src.lam_g)
        t0 = self._now()
        limit = self.deadline.time_budget_s if budget else None
        kwargs = {"guess": guess, "initial": req.initial, "constants": req.constants,
                  "signals": req.signals, "delta_start": delta_start, "time_budget_s": limit,
                  "duals": duals}  # fmt: skip
        if budget and self.recorded is not None:
            self.recorded.append((req.key, dict(kwargs)))
        plan = solver.solve(**kwargs)
        usable = plan.success or (
            self.replanning.warm_from_unfinished
            and plan.status
            in ("time_limit", "max_iterations", "complementarity_not_reached", "acceptable")
        )
        if usable and plan.w is not None and np.all(np.isfinite(plan.w)):
            self.warm = (plan, float(t), req.key)  # an unfinished iterate still warms the next
        return plan, self._now() - t0

    def replan(self, t: float, state: dict) -> ReplanRecord:
        """Solve from the measured state at time t [s], its deadline; keep the old plan else.

        A failed solve or a missed deadline keeps the plan held (see the class notes for what
        becomes of a late result).
        """
        cpu0 = process_time()
        plan, wall = self._solve(t, state)
        cpu = process_time() - cpu0
        key = self.warm[2] if self.warm is not None else None
        budget = self.deadline.time_budget_s
        overrun = max(0.0, wall - budget) if budget is not None else 0.0
        miss = budget is not None and (overrun > 0 or plan.status == "time_limit")
        ok = plan.success and overrun == 0
        reason = _reason(ok, plan)
        fallback = not ok and self.plan is not None
        rec = ReplanRecord(float(t), plan.status, wall, int(plan.stats.get("iterations", 0)),
                           fallback, reason, miss, overrun, cpu_time_s=cpu,
                           solver=plan.stats.get("replan_solver", "ipopt"))  # fmt: skip
        if plan.success:
            rec.available_t = float(t) + overrun
        if ok or self.plan is None:
            self._install(plan, float(t), key, rec, float(t))
        elif plan.success and self.deadline.late_policy == "next_period":
            self.pending.append((plan, float(t), key, rec))
        self.records.append(rec)
        return rec

    def _install(self, plan: Plan, t0: float, key, rec: ReplanRecord, t: float) -> None:
        """Follow a plan from time t [s]; late plans of earlier re-plans are then superseded."""
        self.plan, self.plan_t0, self.plan_key = plan, t0, key
        self.plan_ready_t = rec.ready_t = t
        self.pending = [p for p in self.pending if p[1] > t0]

    def adopt_late(self, t: float) -> bool:
        """At a control tick at time t [s]: install a late plan that is available by now.

        Returns True when one was installed (it is then followed from t on, on its own clock).
        """
        ready = [p for p in self.pending if p[3].available_t <= t + 1e-9]
        if not ready:
            return False
        plan, t0, key, rec = max(ready, key=lambda p: p[1])  # the newest available
        self._install(plan, t0, key, rec, float(t))
        return True

    def _shifted_guess(self, solver: Solver, req: HorizonRequest, t: float):
        """Last iterate moved to the new start time, on the new problem's grid.

        With ``warm_start="previous"`` and the same problem structure: the last iterate itself.
        """
        if self.warm is None:
            return None
        prev, prev_t0, _ = self.warm
        warm_start = self.replanning.warm_start
        if (
            warm_start == "previous"
            and prev.signature == solver.signature
            and prev_t0 == self._last_solve_t
        ):
            return prev  # the solution of the solve just before, as it is
        tau0 = t - prev_t0
        pv = solver.tr.parameters(req.constants, req.signals)
        dur = solver.tr.durations(solver.tr.default_guess(), pv)
        for name in solver.tr.layout.free_T:
            dur[name] = prev.durations.get(name, dur[name])
        total = sum(dur.values())
        n_total = sum(solver.tr.layout.grid.values())
        t_new = tau0 + np.linspace(0.0, total, n_total + 1)
        t_prev_nodes, t_prev_int = prev.t(), prev.t_intervals()
        guess: dict = {"durations": dur}
        lay = solver.tr.layout
        for name, kind in prev.kinds.items():
            blk = solver.problem.blocks.get(name)
            if name.startswith("_") or blk is None or blk.kind != kind:
                continue
            if blk.phase is not None and len(lay.phases) > 1:
                continue  # local to one phase of the new problem
            vals = {"state": prev.x, "control": prev.u, "algebraic": prev.y}[kind](name)
            if vals.shape[1] != blk.size:
                continue  # same name, another size: a problem of another structure
            src_t = t_prev_nodes if kind == "state" else t_prev_int
            at = t_new if kind == "state" else t_new[1:]
            guess[name] = _resample(at, src_t, vals, warm_start == "nearest")
        for key, val in prev.arrays.items():
            if key.startswith("p/"):
                guess[key[2:]] = val
        for name, val in req.initial.items():
            if name in guess:
                val = np.asarray(val, dtype=float).reshape(-1)
                known = np.isfinite(val)  # NaN marks a free initial entry
                guess[name][0, known] = val[known]
        return guess

    # ------------------------------------------------------------------ controls
    def control(self, t: float) -> dict[str, np.ndarray]:
        """Controls of the current plan at time t [s] (held piecewise constant; last held)."""
        if self.plan is None:
            raise ProblemError("no plan yet: call replan() or set_plan() first")
        return plan_controls(self.plan, t - self.plan_t0, self.control_names)

    # ------------------------------------------------------------------ report
    def summary(self) -> dict:
        """Counts and times of the re-plans.

        Returns:
            replans, replan_time_median_s, replan_time_max_s, replan_cpu_time_median_s,
            replan_iterations_median and replan_iterations_total (Ipopt's, all homotopy
            steps), fallbacks, failed_solves,
            deadline_misses, late_plans_used (followed from a later tick), late_plans_dropped,
            replan_cpu_time_p95_s, replan_cpu_time_max_s, replan_solver (the configured path:
            "ipopt", "realtime" or "interior") and realtime_solved (re-plans the configured
            real-time or interior-point path solved without falling back to the full MPCC).
        """
        times = [r.solve_time_s for r in self.records]
        its = [r.iterations for r in self.records]
        cpus = [r.cpu_time_s for r in self.records]
        late = [r for r in self.records if r.overrun_s > 0 and r.available_t is not None]
        return {
            "replans": len(self.records),
            "replan_time_median_s": float(np.median(times)) if times else 0.0,
            "replan_time_max_s": float(np.max(times)) if times else 0.0,
            "replan_cpu_time_median_s": float(np.median([r.cpu_time_s for r in self.records]))
            if times
            else 0.0,
            "replan_iterations_median": float(np.median(its)) if times else 0.0,
            "replan_iterations_total": int(sum(its)),
            "fallbacks": sum(r.fallback for r in self.records),
            "failed_solves": sum(r.status != "solved" for r in self.records),
            "deadline_misses": sum(r.deadline_miss for r in self.records),
            "late_plans_used": sum(r.ready_t is not None for r in late),
            "late_plans_dropped": sum(r.ready_t is None for r in late),
            "replan_cpu_time_p95_s": float(np.percentile(cpus, 95)) if cpus else 0.0,
            "replan_cpu_time_max_s": float(np.max(cpus)) if cpus else 0.0,
            "replan_solver": self.replanning.replan_solver,
            "realtime_solved": sum(
                r.solver != "ipopt" and r.status == "solved" for r in self.records
            ),  # fmt: skip
        }


class SolveTimeClock:
    """A wall clock under which every solve of :class:`RecedingHorizon` takes ``wall`` seconds.

    Pass it as ``clock`` to make a run with a time budget deterministic (e.g. to test what
    happens when every re-plan misses its deadline): the horizon reads the clock twice per
    solve, before and after, and this clock answers ``wall`` seconds apart.

    Args:
        wall: the apparent wall time of each solve [s].
    """

    def __init__(self, wall: float):
        if not (np.isfinite(wall) and wall >= 0):
            raise ProblemError(f"wall must be a finite number >= 0, got {wall}")
        self.wall, self.start, self.started = float(wall), 0.0, False

    def __call__(self) -> float:
        """The time [s]: alternately a new start and that start plus ``wall``."""
        self.started = not self.started
        if self.started:
            self.start += 100.0 + self.wall
            return self.start
        return self.start + self.wall


def _reason(ok: bool, plan: Plan) -> ReplanReason:
    """Why a re-plan's result is not followed at its deadline (FOLLOWED when it is)."""
    if ok:
        return ReplanReason.FOLLOWED
    if plan.success:
        return ReplanReason.OVER_BUDGET
    return ReplanReason.TIME_LIMIT if plan.status == "time_limit" else ReplanReason.FAILED


def _resample(at: np.ndarray, src_t: np.ndarray, vals: np.ndarray, nearest: bool) -> np.ndarray:
    """Values of ``vals`` (rows at times ``src_t`` [s]) at the times ``at`` [s].

    Linear interpolation, or with ``nearest`` the row of the nearest source time (every row
    of the result is a row of ``vals``: a node's complementarity pairs stay complementary).
    """
    if nearest:
        k = np.clip(np.searchsorted(src_t, at), 1, src_t.size - 1)
        k -= (at - src_t[k - 1]) < (src_t[k] - at)
        return vals[k].copy()
    return np.column_stack([np.interp(at, src_t, vals[:, j]) for j in range(vals.shape[1])])


def plan_controls(plan: Plan, tau: float, names: list[str] | None = None) -> dict:
    """Piecewise-constant controls of a plan at time tau [s] from its start.

    Control sample k acts on the interval (t_k, t_{k+1}]; before the first node the first
    sample holds and after the end the last one.
    """
    t_nodes = plan.t()
    k = int(np.searchsorted(t_nodes, tau, side="right")) - 1
    k = min(max(k, 0), t_nodes.size - 2)
    names = names or [n for n, kind in plan.kinds.items() if kind == "control"]
    return {n: plan.u(n)[k].copy() for n in names}
