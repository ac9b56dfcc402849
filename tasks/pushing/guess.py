"""Initial guesses of the pushing problem: straight line, separating lines, phase durations."""

from __future__ import annotations

import numpy as np

from tasks.pushing.geometry import box_vertices, footprint
from tasks.pushing.model import SliderParams
from tasks.pushing.scenarios import Scenario
from toolkit.geometry.shapes import Obstacle


def separating_lines(path: np.ndarray, ob: Obstacle, params: SliderParams, n_dir: int = 72):
    """Per-node separating-line guess (angle [rad], offset [m]) between slider and obstacle.

    For each slider pose of `path` (rows x, y, theta), the direction among `n_dir` that
    separates the footprint from the obstacle best (largest gap, least overlap), with the
    line half way between them: the same parametrisation as the planner's `sep_<j>` variables.

    Args:
        path: Slider poses, shape (K, >= 3).
        ob: The obstacle.
        params: Slider size.
        n_dir: Number of candidate directions.

    Returns:
        Array (K, 2).
    """
    phi = np.linspace(-np.pi, np.pi, n_dir, endpoint=False)
    nrm = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    theirs = (footprint(ob) @ nrm.T).min(axis=0)
    out = np.zeros((len(path), 2))
    for k, q in enumerate(np.asarray(path, dtype=float)):
        mine = (box_vertices(tuple(q[:3]), params.half_x, params.half_y) @ nrm.T).max(axis=0)
        a = int(np.argmax(theirs - mine))
        out[k] = phi[a], 0.5 * (theirs[a] + mine[a])
    return out


def guess_durations(task: Scenario) -> list[float]:
    """Guess of free phase durations [s]: 10 s in all, within each phase's bounds."""
    n = len(task.faces)
    return [float(np.clip(10.0 / n, *b)) for b in task.duration_bounds]


def _turn_guess(q: np.ndarray, task: Scenario) -> np.ndarray:
    """Heading change within each phase along a guessed path: 0 before it, held after it."""
    n_ph = len(task.faces)
    turn = np.zeros((len(q), n_ph))
    for i in range(n_ph):
        d = q[:, 2] - q[i * task.N, 2]
        d[: i * task.N] = 0.0
        d[(i + 1) * task.N :] = d[(i + 1) * task.N]
        turn[:, i] = d
    return turn


def straight_guess(task: Scenario, params: SliderParams) -> dict:
    """Straight-line guess from start to goal; separating lines fitted to it node by node."""
    K = task.N * len(task.faces) + 1
    lam = np.linspace(0.0, 1.0, K)[:, None]
    q = (1 - lam) * np.array(task.start) + lam * np.array(task.goal)
    x = np.hstack([q, np.zeros((K, len(dict.fromkeys(task.faces))))])
    guess = {"x": x, "fn": np.full((K - 1, 1), 0.5 * params.f_max)}
    for j, ob in enumerate(task.obstacles):
        guess[f"sep_{j}"] = separating_lines(q[1:], ob, params)
    if task.phase_turns is not None:
        guess["turn"] = _turn_guess(q, task)
    if task.duration is None:
        guess["durations"] = dict(zip(task.phase_names, guess_durations(task), strict=True))
    return guess


def dilated_guess(task: Scenario, params: SliderParams) -> dict:
    """Guess of the time-dilated problem: the straight line in pseudo time, clocks, dilations."""
    guess = straight_guess(task, params)
    n_ph = len(task.faces)
    guess.pop("durations", None)
    tg = guess_durations(task)
    k = np.arange(task.N * n_ph + 1)
    guess["clock"] = np.column_stack(
        [np.clip(k - i * task.N, 0, task.N) / task.N * tg[i] for i in range(n_ph)]
    )
    guess["sig"] = np.repeat(tg, task.N)[:, None]
    return guess
