"""Estimation data: experiments, results and the nRMSE score."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from toolkit.errors import DataError, ProblemError
from toolkit.plan import Plan


@dataclass
class Experiment:
    """One experiment: time stamps, observed states and applied inputs.

    Attributes:
        t: Uniform time stamps (K,) [s].
        observed: Observed states: a state block name (all its entries, (K, n) or (K,)) or
            ``"name[i]"`` (one entry, (K,)) -> measured values at ``t``. Keys the estimator
            does not select are ignored; keys that are not model states are an error.
        inputs: Applied inputs: control block name -> (K-1, m) (or (K-1,)) values held on
            each interval ``[t_k, t_k+1]``.
        name: Label used in messages and plan names.
    """

    t: np.ndarray
    observed: dict[str, np.ndarray]
    inputs: dict[str, np.ndarray] = field(default_factory=dict)
    name: str = "experiment"


@dataclass
class EstimationResult:
    """Outcome of an estimation.

    Attributes:
        parameters: Estimated parameters, name -> (n,) array.
        nrmse: Per-experiment nRMSE (see the module docstring) [-].
        nrmse_signals: Per experiment, observed signal key -> nRMSE of that signal.
        residuals: Per experiment, observed key -> (K, n) observed minus model.
        plans: One Plan per experiment (states, algebraics, inputs under the model's names).
        plan: The Plan of the joint NLP.
        status: Solver status ("solved" or what went wrong).
    """

    parameters: dict[str, np.ndarray]
    nrmse: list[float]
    nrmse_signals: list[dict[str, float]]
    residuals: list[dict[str, np.ndarray]]
    plans: list[Plan]
    plan: Plan
    status: str

    @property
    def success(self) -> bool:
        """Whether the joint NLP solved (including the complementarity homotopy)."""
        return self.status == "solved"

    def value(self, name: str) -> float:
        """A scalar parameter's estimate."""
        return float(np.asarray(self.parameters[name]).reshape(-1)[0])


def nrmse(observed: np.ndarray, model: np.ndarray) -> np.ndarray:
    """Per-column nRMSE: RMS of ``model - observed`` over rows divided by the observed range.

    Args:
        observed: (K,) or (K, n) measured values.
        model: Same shape, model values.

    Returns:
        (n,) normalised RMS errors [-].

    Raises:
        DataError: on shape mismatch, non-finite values or a constant observed column.
    """
    y = _as_2d(observed, "observed")
    m = _as_2d(model, "model")
    if y.shape != m.shape:
        raise DataError(f"nrmse: observed {y.shape} and model {m.shape} differ in shape")
    span = np.ptp(y, axis=0)
    if np.any(span <= 0):
        raise DataError("nrmse: an observed signal is constant (zero range)")
    return np.sqrt(np.mean((m - y) ** 2, axis=0)) / span


def _as_2d(a, what: str) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise DataError(f"{what}: expected a (K,) or (K, n) array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DataError(f"{what}: contains NaN or inf")
    return arr


def check_experiment(est, ex: Experiment) -> np.ndarray:
    """Validate one experiment against an estimator's layout; the observed matrix (K, n_obs).

    Raises:
        DataError: wrong shapes, NaNs, non-uniform time stamps, missing or unknown signals.
    """
    t = np.asarray(ex.t, dtype=float)
    if t.ndim != 1 or t.size != est.K:
        raise DataError(f"experiment {ex.name!r}: t must be ({est.K},), got {t.shape}")
    if not np.all(np.isfinite(t)):
        raise DataError(f"experiment {ex.name!r}: time stamps contain NaN or inf")
    steps = np.diff(t)
    if np.any(np.abs(steps - est.dt) > 1e-9 * max(1.0, est.dt) + 1e-12):
        raise DataError(f"experiment {ex.name!r}: time stamps not uniform with dt={est.dt}")
    for key in set(ex.observed) - {k for k, _, _ in est.keys}:  # unselected: ignored
        try:
            est.parse_key(key)
        except ProblemError as exc:
            raise DataError(f"experiment {ex.name!r}: {exc}") from exc
    cols = []
    for key, blk, idx in est.keys:
        if key in ex.observed:
            a = np.asarray(ex.observed[key], dtype=float)
            a = a[:, None] if a.ndim == 1 else a
        elif blk in ex.observed and np.ndim(ex.observed[blk]) == 2:  # "v[1]" from "v"
            a = np.asarray(ex.observed[blk], dtype=float)
            if a.shape[1] != est.template.blocks[blk].size:
                raise DataError(f"experiment {ex.name!r}: {blk!r} has {a.shape[1]} columns")
            a = a[:, idx]
        else:
            raise DataError(f"experiment {ex.name!r}: no data for observed key {key!r}")
        if a.shape != (est.K, len(idx)):
            raise DataError(
                f"experiment {ex.name!r}: {key!r} must be ({est.K}, {len(idx)}), got {a.shape}"
            )
        if not np.all(np.isfinite(a)):
            raise DataError(f"experiment {ex.name!r}: {key!r} contains NaN or inf")
        cols.append(a)
    for n in est.template.names("control"):
        size = est.template.blocks[n].size
        if n not in ex.inputs:
            raise DataError(f"experiment {ex.name!r}: no applied input for control {n!r}")
        u = np.asarray(ex.inputs[n], dtype=float)
        if u.shape not in ((est.K - 1, size),) + (((est.K - 1,),) if size == 1 else ()):
            raise DataError(
                f"experiment {ex.name!r}: input {n!r} must be ({est.K - 1}, {size}), got {u.shape}"
            )
        if not np.all(np.isfinite(u)):
            raise DataError(f"experiment {ex.name!r}: input {n!r} contains NaN or inf")
    extra = set(ex.inputs) - set(est.template.names("control"))
    if extra:
        raise DataError(f"experiment {ex.name!r}: inputs for unknown controls {sorted(extra)}")
    return np.hstack(cols)
