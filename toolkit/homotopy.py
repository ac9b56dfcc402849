"""The δ homotopy: warm-started Ipopt solves with δ driven down, backtracking on a failure."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from toolkit.complementarity import Homotopy
from toolkit.errors import SolverOptionError

_STATUS = {
    "Solve_Succeeded": "solved",
    "Solved_To_Acceptable_Level": "acceptable",
    "Infeasible_Problem_Detected": "infeasible",
    "Maximum_Iterations_Exceeded": "max_iterations",
    "Maximum_CpuTime_Exceeded": "time_limit",
    "Maximum_WallTime_Exceeded": "time_limit",
    "Restoration_Failed": "restoration_failed",
    "Search_Direction_Becomes_Too_Small": "step_too_small",
    "Diverging_Iterates": "diverging",
    "Invalid_Number_Detected": "invalid_number",
    "Error_In_Step_Computation": "step_error",
    "User_Requested_Stop": "stopped",
}
_EVAL_KEYS = (
    "t_wall_nlp_f",
    "t_wall_nlp_g",
    "t_wall_nlp_grad_f",
    "t_wall_nlp_jac_g",
    "t_wall_nlp_hess_l",
    "t_wall_nlp_grad",
)


#: Step statuses the homotopy continues from (the iterate is a usable warm start).
STEP_OK = ("solved", "acceptable")


def status_name(raw: str) -> str:
    """The toolkit's status for an Ipopt return status ("solved", "acceptable", ...).

    "Solved_To_Acceptable_Level" is "acceptable": Ipopt met only its ``acceptable_*``
    tolerances; :class:`toolkit.solve.Solver` calls such a plan "solved" only when its own
    audit passes.
    """
    return _STATUS.get(raw, raw if raw.startswith("error") else str(raw).lower())


@dataclass
class Best:
    """The iterate a homotopy returns: the last success, else the first failed iterate.

    Attributes:
        w: Decision vector.
        lam_x: Bound multipliers (None when no Ipopt call returned).
        lam_g: Constraint multipliers.
        delta: The δ it was solved at.
        res: Complementarity residuals (``residual``, ``max_abs_product``, ``max_min``).
        f: Objective as Ipopt saw it (with the penalty term, if any).
    """

    w: np.ndarray
    lam_x: np.ndarray | None
    lam_g: np.ndarray | None
    delta: float
    res: dict
    f: float


@dataclass
class HomotopyRun:
    """One run of the homotopy over a δ schedule (see :meth:`toolkit.solve.Solver.solve`).

    Args:
        nlpsol: ``nlpsol(warm) -> casadi Function`` (the dual warm-start instance for True).
        step_data: ``step_data(δ) -> (NLP parameters, constraint upper bounds)``.
        residual: ``residual(w, p) -> dict`` of complementarity residuals.
        homotopy: The δ schedule and tolerances.
        pairs: Whether the NLP has complementarity pairs (else a single solve).
        exact: The reformulation is exact (the penalty form): the homotopy may stop as
            soon as a step meets the stop test (``homotopy.stop_early``). A relaxation (2a,
            2b) meets it at δ = tol already while its optimum still moves by O(δ), so it
            runs its schedule down to ``delta_min`` and is only extended below it.
        warm_duals: Warm start the multipliers once they are known.
        progress: Callable receiving one dict per step, or None.
        ipopt_given: The user's Ipopt options (named when Ipopt refuses one).
    """

    nlpsol: Callable[[bool], ca.Function]
    step_data: Callable[[float], tuple]
    residual: Callable[[np.ndarray, np.ndarray], dict]
    homotopy: Homotopy
    pairs: bool
    exact: bool = False
    warm_duals: bool = False
    progress: Callable[[dict], None] | None = None
    ipopt_given: dict = field(default_factory=dict)
    log: list = field(default_factory=list)
    t_total: float = 0.0
    t_eval: float = 0.0
    iterations: int = 0
    backtracks: int = 0
    best: Best | None = None
    status: str = "error: no solve"

    @property
    def ipopt_statuses(self) -> list[str]:
        """Ipopt's raw return status of every step, in order."""
        return [e["ipopt_status"] for e in self.log]

    def run(
        self,
        w0: np.ndarray,
        lam_x: np.ndarray | None,
        lam_g: np.ndarray | None,
        lbx: np.ndarray,
        ubx: np.ndarray,
        lbg: np.ndarray,
        deltas: list[float],
        time_budget_s: float | None = None,
    ) -> None:
        """Solve at each δ of ``deltas`` from ``w0`` (and multipliers), warm-starting each step.

        Stops early once the stop-test residual is below the tolerance (``stop_early``, exact
        reformulations only), extends the
        schedule below ``delta_min`` while they are not, and on a failure retries from the
        last success at the geometric midpoint δ (``max_backtracks`` times in all). Sets
        :attr:`best`, :attr:`status`, :attr:`log` and the counters.
        """
        hom = self.homotopy
        queue, extension = list(deltas), hom.extension() if self.pairs else []
        last_ok = None
        while queue:
            last = self.log[-1]["time_s"] if self.log else 0.0
            if time_budget_s is not None and self.t_total + last > time_budget_s:
                self.status = "time_limit"  # a step like the last would end past the budget
                break
            delta = queue.pop(0)
            sol, status, pv = self._call(delta, w0, lam_x, lam_g, lbx, ubx, lbg, len(deltas))
            if sol is not None and status in STEP_OK:
                w0, lam_x, lam_g = self.best.w, self.best.lam_x, self.best.lam_g
                last_ok = delta
                self.status = status
                converged = self.best.res["residual"] <= hom.tol
                if self.pairs and self.exact and hom.stop_early and converged:
                    break
                if self.pairs and not queue and not converged and extension:
                    queue.append(extension.pop(0))
                continue
            self.status = status
            if last_ok is not None and self.backtracks < hom.max_backtracks and self.pairs:
                self.backtracks += 1
                queue.insert(0, float(np.sqrt(last_ok * delta)))
                continue
            break

    def _call(self, delta, w0, lam_x, lam_g, lbx, ubx, lbg, planned: int):
        """One Ipopt solve at δ; logs it and updates :attr:`best`. Returns (sol, status, p)."""
        pv, ubg = self.step_data(delta)
        warm = self.warm_duals and lam_x is not None
        solver = self.nlpsol(warm)
        args = {"x0": w0, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg, "p": pv}
        if warm:
            args.update(lam_x0=lam_x, lam_g0=lam_g)
        t0 = time.perf_counter()
        try:
            sol = solver(**args)
            st = solver.stats()
            raw_status = st.get("return_status", "unknown")
        except RuntimeError as exc:
            sol, st, raw_status = None, {}, f"error: {str(exc).splitlines()[0][:200]}"
        wall = time.perf_counter() - t0
        self.t_total += wall
        self.t_eval += sum(float(st.get(k, 0.0)) for k in _EVAL_KEYS)
        it = int(st.get("iter_count", 0))
        self.iterations += it
        if raw_status == "Invalid_Option":
            raise SolverOptionError(f"Ipopt refused an option in {sorted(self.ipopt_given)}")
        status = status_name(raw_status)
        entry = {
            "delta": delta,
            "status": status,
            "ipopt_status": raw_status,
            "iterations": it,
            "time_s": wall,
        }
        if sol is not None:
            w = np.array(sol["x"]).ravel()
            res = self.residual(w, pv)
            entry.update(
                residual=res["residual"],
                max_abs_product=res["max_abs_product"],
                max_min=res["max_min"],
                objective=float(sol["f"]),
            )
            if status in STEP_OK or self.best is None:
                lx, lg = np.array(sol["lam_x"]).ravel(), np.array(sol["lam_g"]).ravel()
                self.best = Best(w, lx, lg, delta, res, float(sol["f"]))
        self.log.append(entry)
        if self.progress is not None:
            self.progress(dict(entry, step=len(self.log), steps_planned=planned))
        return sol, status, pv
