"""Closed-loop pushing in MuJoCo: re-plan the remaining push from the simulated slider pose.

Every ``replan_period`` the controller measures the slider pose and the contact coordinate of
the pusher on the pushed face in MuJoCo, re-solves the pushing MPCC from there with a
shrinking horizon (the remaining plan time on ``N`` intervals, fewer as it shrinks, warm
started from the previous solution and resumed at its final δ), and commands the pusher along
the new plan's contact point. Between re-plans it follows the latest plan. When a solve fails
or runs over its time budget it keeps following the previous plan (a "fallback").

As a real cell meets it (``ClosedLoopOptions``): the controller sees the slider pose only
through a camera model (Gaussian noise, latency; :class:`tasks.pushing.estimation.Sensing`)
and plans from a Kalman filter's estimate; every control tick gets its command at once: a
re-plan that overruns its wall budget misses its deadline, and its plan is used from the
tick it would have been ready (``late_policy="next_period"``) or dropped (see
:class:`toolkit.control.Deadline`). MuJoCo's slider may have other friction and mass than
the planner assumes (:class:`tasks.pushing.sim.Mismatch`, a property of the simulated world
given to :func:`run_closed_loop`). The controller reads of MuJoCo only the pusher's position
(the robot's joints) and the simulated time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from functools import partial

import numpy as np

from tasks.pushing.closed_loop_options import (
    ClosedLoopOptions,
    closed_loop_defaults,
    mpc_solve_options,
)
from tasks.pushing.estimation import SliderEstimator
from tasks.pushing.geometry import face
from tasks.pushing.model import PushingScene, SliderParams
from tasks.pushing.problem import GOAL_ROWS, build_problem
from tasks.pushing.reference import PushReference, pusher_reference
from tasks.pushing.replay import OpenLoopController, replay_report
from tasks.pushing.scenarios import Scenario
from tasks.pushing.sim import (
    Mismatch,
    PusherCommand,
    PushingSim,
    Rollout,
    SimState,
    mismatched_scene,
)
from toolkit.control.mpc import HorizonRequest, RecedingHorizon, ReplanRecord
from toolkit.control.replanning import Deadline
from toolkit.plan import Plan

__all__ = ["ClosedLoopOptions", "PushMPC", "contact_coordinate", "mpc_solve_options",
           "run_closed_loop"]  # fmt: skip


def contact_coordinate(state_pose, pusher_xy, face_name: str, params: SliderParams) -> float:
    """Contact coordinate s [m] along a face of a round pusher centred at ``pusher_xy``.

    The pusher centre is the contact point moved out by its radius along the face normal.
    """
    fc = face(face_name, params)
    c, s = np.cos(state_pose[2]), np.sin(state_pose[2])
    local = np.array([[c, s], [-s, c]]) @ (np.asarray(pusher_xy) - np.asarray(state_pose[:2]))
    contact = local + params.pusher_radius * fc.n
    return float(np.dot(contact - fc.center, fc.t))


class PushMPC:
    """Receding-horizon pushing controller for :meth:`PushingSim.rollout`.

    A task with several faces (a mode sequence) runs in stages, one per face: during stage i
    the re-plans cover faces i, i+1, ... (free durations); when the followed plan's phase i
    ends the pusher relocates to the next face open loop, as planned, and stage i+1 starts
    from the measured state. The mode sequence itself stays the plan's.

    Args:
        task: the pushing task (one face with fixed or free duration, or a mode sequence).
        params: slider parameters of the planner's model.
        nominal: the nominal plan of ``task`` (the first reference and warm start).
        options: controller settings (None: :func:`closed_loop_defaults`).
        on_tick: called at every control tick with (simulated time [s], :meth:`summary`).

    What a caller may read (the public seams): :attr:`options`, :attr:`records` (one
    :class:`~toolkit.control.ReplanRecord` per re-plan), :attr:`reference` and
    :attr:`reference_t0` (the followed pusher reference and the simulated time it starts
    at), :attr:`deadline`, :meth:`ipopt_options`, :meth:`summary` and :attr:`estimator`.
    """

    def __init__(
        self,
        task: Scenario,
        params: SliderParams,
        nominal: Plan,
        options: ClosedLoopOptions | None = None,
        on_tick: Callable[[float, dict], None] | None = None,
    ):
        self.task, self.params = task, params
        self.on_tick = on_tick
        self.options = closed_loop_defaults() if options is None else options
        self.grid = self.options.grid
        self.nominal_duration = nominal.duration
        self.stages = [self._stage_task(i) for i in range(len(task.faces))]
        self.stage = 0
        self.stage_heading0 = float(task.start[2])
        self.rh = RecedingHorizon(self._request, self.options.replanning)
        self.rh.set_plan(nominal, 0.0, key=(0, None))
        self.levels = self.grid.levels()
        self.estimator = SliderEstimator(params, task.start, self.options.sensing)
        self._ready = -np.inf  # simulated time the followed plan became available [s]
        self.commands = self.late_commands = 0
        self._follow(nominal, task, 0.0)
        self._next_replan = self.grid.replan_period
        self._switch_guess: tuple[dict, float] | None = None
        self._primed = False

    # ------------------------------------------------------------------ public seams
    @property
    def records(self) -> list[ReplanRecord]:
        """One record per timed re-plan, in order (the priming solve is not one)."""
        return self.rh.records

    @property
    def deadline(self) -> Deadline:
        """The re-plans' deadline (budget, late policy)."""
        return self.options.deadline

    def ipopt_options(self) -> list[dict]:
        """The Ipopt options the re-plan Solvers ran with ("cold" and "warm" per set)."""
        return self.rh.ipopt_options()

    # ------------------------------------------------------------------ problems
    def _stage_task(self, i: int) -> Scenario:
        t, N = self.task, self.grid.N
        if t.duration is not None:
            return replace(t, N=N, horizon_constant=True)
        if len(t.faces) == 1:
            # minimum time: track the nominal's end time (re-minimising the time from every
            # measured state costs 2-4x more per re-plan and changes the goal time each step)
            return replace(
                t,
                N=N,
                duration=self.nominal_duration,
                minimize_time=False,
                horizon_constant=True,
            )
        bounds = tuple((min(lo, 0.2), hi) for lo, hi in t.duration_bounds[i:])
        turns = None if t.phase_turns is None else t.phase_turns[i:]
        return replace(t, N=N, faces=t.faces[i:], duration_bounds=bounds, phase_turns=turns)

    def intervals(self, t: float) -> int:
        """Grid intervals of a re-plan at time t [s] (the current stage's).

        A horizon of fixed end takes the fewest of :attr:`levels` whose interval is no
        longer than ``coarsest_interval_s`` (``N`` while none is); others keep ``N``.
        """
        if not self.stages[self.stage].horizon_constant:
            return self.grid.N
        h, dt = self._horizon(t), self.grid.coarsest_interval_s
        return next((n for n in self.levels if h / n <= dt * (1 + 1e-9)), self.grid.N)

    def _horizon(self, t: float) -> float:
        """The remaining plan time a re-plan at time t [s] covers [s]."""
        return max(self.t_end - t, self.grid.min_horizon)

    def _request(self, t: float, state: dict) -> HorizonRequest:
        constants = {}
        if self.stages[self.stage].horizon_constant:
            constants["H"] = self._horizon(t)
        guess, delta = self._switch_guess or (None, None)
        self._switch_guess = None
        n = self.intervals(t)
        return HorizonRequest(
            key=(self.stage, n),
            problem=partial(self._problem, self.stage, n),
            initial=state,
            constants=constants,
            guess=guess,
            delta_start=delta,
        )

    def _prepare(self, state: dict) -> None:
        """Build the Solver of every level of the first stage ahead of the timed re-plans.

        ``state`` is the measured start state: the re-plans fix what it fixes.
        """
        if self.stages[0].horizon_constant:
            for n in self.levels:
                self.rh.prepare((0, n), partial(self._problem, 0, n), state)

    def _problem(self, stage: int, n: int):
        prob, _ = build_problem(replace(self.stages[stage], N=n), self.params)
        if self.grid.goal_weight is not None:  # the goal's rows weighed, the others dropped
            prob.soften_terminal({GOAL_ROWS: self.grid.goal_weight})
        return prob

    # ------------------------------------------------------------------ following
    def _follow(self, plan: Plan, task: Scenario, t0: float) -> None:
        """Follow a plan of ``task`` that starts at sim time t0 [s]."""
        self.reference: PushReference = pusher_reference(plan, task, self.params)
        """The pusher reference followed now (its time runs from :attr:`reference_t0`)."""
        self.reference_t0 = t0
        """Simulated time at which :attr:`reference` starts [s]."""
        self.ol = OpenLoopController(self.reference, press=self.options.execution.press)
        self.followed, self.followed_task = plan, task
        later = sum(plan.durations[p] for p in plan.phases[1:])
        self.phase_end = t0 + plan.durations[plan.phases[0]]
        self.next_stage_start = t0 + self.reference.t[-1] - later
        self.t_end = t0 + self.reference.t[-1]
        self._ready = self.rh.plan_ready_t if plan is self.rh.plan else self._ready

    def measured_state(self, st: SimState) -> dict:
        """The planner's states from the simulator.

        ``x`` = (x, y, θ, s on the current face, NaN (free) for later faces); with per-phase
        turn bounds also ``turn`` = (heading change since the stage began, 0 for later phases).
        """
        task = self.stages[self.stage]
        faces = list(dict.fromkeys(task.faces))
        s = contact_coordinate(st.slider_pose, st.pusher_xy, faces[0], self.params)
        out = {"x": np.array([*st.slider_pose, s] + [np.nan] * (len(faces) - 1))}
        if task.phase_turns is not None:
            turn = np.zeros(len(task.faces))
            turn[0] = st.slider_pose[2] - self.stage_heading0
            out["turn"] = turn
        return out

    def _next_stage_guess(self) -> tuple[dict, float]:
        """Warm start of stage i+1 from the followed plan's later phases (complementary)."""
        plan = self.followed
        old = list(dict.fromkeys(self.followed_task.faces))
        new_task = self.stages[self.stage]
        new = list(dict.fromkeys(new_task.faces))
        cols = [0, 1, 2] + [3 + old.index(f) for f in new]
        names = new_task.phase_names
        phases, durations = {}, {}
        for old_ph, new_ph in zip(plan.phases[1:], names, strict=True):
            vals = {"x": plan.x("x", old_ph)[:, cols]}
            if "turn" in plan.kinds:
                vals["turn"] = plan.x("turn", old_ph)[:, len(plan.phases) - len(names) :]
            for name, kind in plan.kinds.items():
                if kind in ("control", "algebraic") and not name.startswith("_"):
                    vals[name] = (plan.u if kind == "control" else plan.y)(name, old_ph)
            phases[new_ph] = vals
            durations[new_ph] = plan.durations[old_ph]
        return {"phases": phases, "durations": durations}, plan.stats.get("final_delta", 1e-8)

    def __call__(self, st: SimState) -> PusherCommand:
        """Pusher command at a control tick (re-planning when due).

        Of the simulated state only the time and the pusher's position are read; the slider
        pose goes to the sensor, and the controller works on the estimate (:meth:`seen`).
        """
        cmd = self._command(self.seen(st))
        cmd = replace(cmd, ready_t=self._ready)
        self.commands += 1
        self.late_commands += int(cmd.ready_t > st.t + 1e-9)
        if self.on_tick is not None:
            self.on_tick(st.t, self.summary())
        return cmd

    def seen(self, st: SimState) -> SimState:
        """What the controller knows at a tick: time, pusher position, estimated slider pose.

        The slider's velocity and the contact force are not sensed (NaN, no contact).
        """
        pose = self.estimator.step(st.t, st.slider_pose, st.pusher_xy)
        nan3, nan2 = np.full(3, np.nan), np.full(2, np.nan)
        return SimState(st.t, pose, nan3, np.asarray(st.pusher_xy, float), nan2, False, nan2)

    def _command(self, st: SimState) -> PusherCommand:
        t = st.t
        if not self._primed:
            # one untimed solve on the re-planning grid before the loop starts
            self._primed = True
            start = self.measured_state(st)
            self._prepare(start)
            plan = self.rh.prime(t, start)
            if plan.success:
                self._follow(plan, self.stages[0], t)
        last = self.stage == len(self.stages) - 1
        if not last and t >= self.phase_end - 1e-9:
            if t < self.next_stage_start - 1e-9:
                return self.ol(replace(st, t=t - self.reference_t0))  # relocating to the next face
            self.stage += 1
            self.stage_heading0 = float(st.slider_pose[2])
            self._switch_guess = self._next_stage_guess()
            self._next_replan = t  # re-plan right away on the new face
        if self.rh.adopt_late(t) and self.rh.plan_key[0] == self.stage:
            self._follow(self.rh.plan, self.stages[self.stage], self.rh.plan_t0)
        end = self.t_end if last else self.phase_end
        if t >= self._next_replan - 1e-9 and end - t > self.grid.min_horizon:
            self._next_replan = t + self.grid.replan_period
            rec = self.rh.replan(t, self.measured_state(st))
            if not rec.fallback and self.rh.plan_key[0] == self.stage:
                self._follow(self.rh.plan, self.stages[self.stage], t)
        return self.ol(replace(st, t=t - self.reference_t0))

    def summary(self) -> dict:
        """The re-plan counts of :meth:`RecedingHorizon.summary`, commands, late_commands."""
        return {**self.rh.summary(), "commands": self.commands,
                "late_commands": self.late_commands}  # fmt: skip


def run_closed_loop(
    task: Scenario,
    scene: PushingScene,
    nominal: Plan,
    options: ClosedLoopOptions | None = None,
    params: SliderParams | None = None,
    progress: Callable[[float, float, dict], None] | None = None,
    world: Mismatch | None = None,
    record: bool = False,
) -> tuple[Rollout, dict, PushMPC]:
    """Roll the push out in MuJoCo under the re-planning controller.

    Args:
        task: the pushing task.
        scene: the MuJoCo scene (it may differ from the planner's model, e.g. perturbed).
        nominal: the nominal plan of the task.
        options: controller settings (None: :func:`closed_loop_defaults`).
        params: the planner's slider parameters (default: the scene's).
        progress: called at every control tick with (simulated time [s], the rollout's
            length [s], the re-plan summary: replans, fallbacks, ...).
        world: how MuJoCo's slider differs from the planner's (None: ``Mismatch()``, not at
            all); scales other than 1 change a copy of ``scene``.
        record: keep every timed re-plan's problem in ``controller.rh.recorded`` (for
            :func:`toolkit.control.compare.replay_recorded`).

    Returns:
        The rollout, the report (the fields of the open-loop ``sim`` report against the nominal
        plan's goal, plus replans, replan_time_median_s, replan_time_max_s, fallbacks,
        deadline_misses, late_plans_used, late_plans_dropped, commands, late_commands
        (counted by the rollout), the settings of :meth:`ClosedLoopOptions.report`, the
        world's friction_scale and mass_scale, ``replan_ipopt_options`` (the options of
        every re-plan Ipopt instance) and the estimate's errors of
        :meth:`SliderEstimator.report`) and the controller.
    """
    params = params or scene.params
    opt = closed_loop_defaults() if options is None else options
    world = Mismatch() if world is None else world
    scene = mismatched_scene(scene, world)
    ref = pusher_reference(nominal, task, params)
    length = ref.duration + opt.execution.settle_s
    tick = None if progress is None else (lambda t, summ: progress(t, length, summ))
    ctrl = PushMPC(task, params, nominal, opt, on_tick=tick)
    if record:
        ctrl.rh.recorded = []
    sim = PushingSim(scene)
    sim.reset(ref.slider_pose[0], ref.pusher_xy[0])
    rollout = sim.rollout(ctrl, length, control_period=opt.execution.control_period)
    report = replay_report(ref, rollout)
    report.update(ctrl.summary())
    report["late_commands"] = rollout.late_commands
    report.update(opt.report())
    report.update(world.report())
    report["replan_ipopt_options"] = ctrl.ipopt_options()
    report.update(ctrl.estimator.report())
    return rollout, report, ctrl
