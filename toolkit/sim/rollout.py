"""Step a MuJoCo model at a control period with a controller callback, recording as it goes."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import mujoco
import numpy as np

from toolkit.errors import SimulationError

Command = TypeVar("Command")


def steps_per(period: float, timestep: float) -> int:
    """Number of simulation steps in a period [s] at a time step [s] (rounded)."""
    return int(round(period / timestep))


def run(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    duration: float,
    control: Callable[[], Command],
    apply: Callable[[Command, float], None],
    record: Callable[[Command, float], Any] | None = None,
    control_period: float = 0.01,
    record_period: float = 0.01,
) -> list:
    """Run a controller in closed loop with MuJoCo for a given time.

    ``control()`` is called at the start and every ``control_period`` (not at the final
    time); its command is handed to ``apply(command, elapsed)`` before every step, with the
    time elapsed since the command was issued [s], so that the callback can hold it (e.g.
    first order) and write ``data.ctrl``. ``record(command, elapsed)`` is called at the start,
    every ``record_period`` and at the final time, before the step; its rows are returned.

    Args:
        model: The compiled model.
        data: Its data, already reset to the initial state.
        duration: Simulated time [s].
        control: Returns the next command from the current ``data``.
        apply: Writes a command into ``data`` before a step.
        record: Returns one recorded row (None: record nothing).
        control_period: Time between ``control`` calls [s], a multiple of the time step.
        record_period: Time between recorded rows [s], a multiple of the time step.

    Returns:
        The recorded rows, in time order.

    Raises:
        SimulationError: On bad periods or a diverging simulation.
    """
    dt = model.opt.timestep
    k_ctrl, k_rec = steps_per(control_period, dt), steps_per(record_period, dt)
    if k_ctrl < 1 or k_rec < 1 or not duration > 0:
        raise SimulationError(
            f"bad rollout timing: duration {duration}, control period {control_period}, "
            f"record period {record_period} (time step {dt})"
        )
    n_steps = steps_per(duration, dt)
    rows: list = []
    cmd, t_cmd = None, 0.0
    for k in range(n_steps + 1):
        if k % k_ctrl == 0 and k < n_steps:
            cmd = control()
            t_cmd = data.time
        if record is not None and (k % k_rec == 0 or k == n_steps):
            rows.append(record(cmd, data.time - t_cmd))
        if k == n_steps:
            break
        apply(cmd, data.time - t_cmd)
        mujoco.mj_step(model, data)
        if not np.all(np.isfinite(data.qpos)):
            raise SimulationError(f"MuJoCo diverged at t = {data.time:.3f} s")
    return rows
